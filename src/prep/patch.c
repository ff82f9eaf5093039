/* patch.c: patch categorisation by region growing under constraints a-d, thesis 3.2.2 (the rules
 * are stated in patch.h). */
#include "prep/patch.h"

#include <limits.h>
#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "core/vmath.h"

/* An edge shorter than this (metres, top view) has no direction worth a bisector; its length is
 * below any bound eq. 3.1 can give, so the size test passes it. */
#define PATCH_MIN_EDGE 1e-9
/* Bounds are compared with this slack (metres) so that float positions on an edge exactly d long
 * do not flicker with rounding. */
#define PATCH_SIZE_EPS 1e-6

typedef struct patch_work {
    float *theta, *phi, *sin_t; /* per pixel, degrees; sin_t = sin(theta) */
    int *queue;
    int *row_lo, *row_hi;       /* per row: the current patch's first and last column, -1 = none */
    int *rows;                  /* rows the current patch touches (to reset row_lo/hi) */
} patch_work;

typedef struct patch_grow {
    const prep_view *v;
    const prep_params *p;
    patch_work *wk;
    v3 eye;                     /* camera centre */
    double radius;              /* sampling circle */
    double tan_h, tan_v;        /* tan(fov / 2) of eq. 3.1 */
    /* the patch being grown */
    double t_min, t_max, f_min, f_max, phi_seed, y_min, y_max, bound_v;
    int nrows;
} patch_grow;

double patch_circle_distance(double mx, double mz, double bx, double bz, double r)
{
    double len = sqrt(bx * bx + bz * bz);
    LDIR_ASSERT(len > 0);
    bx /= len;
    bz /= len;
    /* |m + t b| = r:  t^2 + 2 (m.b) t + |m|^2 - r^2 = 0; the far root is the exit point */
    double mb = mx * bx + mz * bz, disc = mb * mb - (mx * mx + mz * mz - r * r);
    if (disc < 0) return -1;
    double t = -mb + sqrt(disc);
    return t >= 0 ? t : -1;
}

/* D of eq. 3.1 from top-view point m along bisector b turned to face the camera. */
static double patch_distance(const patch_grow *g, double mx, double mz, double bx, double bz)
{
    double cx = g->eye.x - mx, cz = g->eye.z - mz;
    if (bx * cx + bz * cz < 0) bx = -bx, bz = -bz;
    double d = (bx != 0 || bz != 0) ? patch_circle_distance(mx, mz, bx, bz, g->radius) : -1;
    return d >= 0 ? d : sqrt(cx * cx + cz * cz);
}

static const float *patch_pos(const patch_grow *g, int idx) { return g->v->pos + 3 * (long)idx; }

/* Constraint (d) horizontally: would the row's edge from pixel a to pixel b (same row) fit? */
static int patch_edge_fits(const patch_grow *g, int a, int b)
{
    const float *pa = patch_pos(g, a), *pb = patch_pos(g, b);
    double ex = (double)pb[0] - pa[0], ez = (double)pb[2] - pa[2];
    double len = sqrt(ex * ex + ez * ez);
    if (len < PATCH_MIN_EDGE) return 1;
    double mx = 0.5 * ((double)pa[0] + pb[0]), mz = 0.5 * ((double)pa[2] + pb[2]);
    double d = 2.0 * patch_distance(g, mx, mz, -ez, ex) * g->tan_h; /* eq. 3.1 */
    return len <= d + PATCH_SIZE_EPS;
}

/* Start a patch at seed s: extremes, D_v for the vertical bound, first row. */
static void patch_begin(patch_grow *g, int s)
{
    patch_work *wk = g->wk;
    const float *ps = patch_pos(g, s);
    g->t_min = g->t_max = wk->theta[s];
    g->phi_seed = wk->phi[s];
    g->f_min = g->f_max = 0;
    g->y_min = g->y_max = ps[1];
    g->nrows = 0;
    int j = s / g->v->w, i = s % g->v->w;
    wk->row_lo[j] = wk->row_hi[j] = i;
    wk->rows[g->nrows++] = j;
}

static void patch_bound_v(patch_grow *g, int s, const float *nrm)
{
    const float *ps = patch_pos(g, s);
    const float *n = nrm + 3 * (long)s;
    double bx = n[0], bz = n[2];
    if (sqrt(bx * bx + bz * bz) < sin(DEG2RAD(PATCH_VERTICAL_NORMAL_DEG))) {
        bx = g->eye.x - ps[0];
        bz = g->eye.z - ps[2];
    }
    g->bound_v = 2.0 * patch_distance(g, ps[0], ps[2], bx, bz) * g->tan_v; /* eq. 3.1, vertical */
}

/* Constraints a-d for neighbour q of patch pixel p; on success q's row and extremes are updated. */
static int patch_accept(patch_grow *g, int p, int q)
{
    const patch_work *wk = g->wk;
    const prep_params *pp = g->p;
    const float *dep = g->v->depth;
    /* (c) */
    if (fabs((double)dep[q] - dep[p]) > pp->patch_dz * dep[p]) return 0;
    /* (a) */
    double tq = wk->theta[q];
    if (fabs(tq - wk->theta[p]) > pp->patch_dn_theta_deg) return 0;
    double s_min = wk->sin_t[q] < wk->sin_t[p] ? wk->sin_t[q] : wk->sin_t[p];
    if (fabs(ang_wrap_signed((double)wk->phi[q] - wk->phi[p], 360.0)) * s_min > pp->patch_dn_phi_deg)
        return 0;
    /* (b) */
    double t_min = tq < g->t_min ? tq : g->t_min, t_max = tq > g->t_max ? tq : g->t_max;
    if (t_max - t_min > pp->patch_spread_theta_deg) return 0;
    /* phi' = the signed azimuth step from the seed; phi is atan2's, so the step lies in [-360, 360].
     * A step of exactly a half turn keeps its sign (ang_wrap_signed would make -180 into +180, and
     * f_min, f_max depend on the sign). */
    double dphi = (double)wk->phi[q] - g->phi_seed;
    double fq = (fabs(dphi) == 180.0 ? dphi : ang_wrap_signed(dphi, 360.0)) * wk->sin_t[q];
    double f_min = fq < g->f_min ? fq : g->f_min, f_max = fq > g->f_max ? fq : g->f_max;
    if (f_max - f_min > pp->patch_spread_phi_deg) return 0;
    /* (d) vertical */
    double yq = patch_pos(g, q)[1];
    double y_min = yq < g->y_min ? yq : g->y_min, y_max = yq > g->y_max ? yq : g->y_max;
    if (y_max - y_min > g->bound_v + PATCH_SIZE_EPS) return 0;
    /* (d) horizontal, on q's row */
    const int w = g->v->w, j = q / w, i = q % w;
    int lo = wk->row_lo[j], hi = wk->row_hi[j];
    if (lo >= 0) {
        if (i < lo && !patch_edge_fits(g, q, j * w + hi)) return 0;
        if (i > hi && !patch_edge_fits(g, j * w + lo, q)) return 0;
    }
    /* accepted */
    if (lo < 0) {
        wk->row_lo[j] = wk->row_hi[j] = i;
        wk->rows[g->nrows++] = j;
    } else {
        if (i < lo) wk->row_lo[j] = i;
        if (i > hi) wk->row_hi[j] = i;
    }
    g->t_min = t_min;
    g->t_max = t_max;
    g->f_min = f_min;
    g->f_max = f_max;
    g->y_min = y_min;
    g->y_max = y_max;
    return 1;
}

static void patch_work_free(patch_work *wk)
{
    ldir_free(wk->theta);
    ldir_free(wk->phi);
    ldir_free(wk->sin_t);
    ldir_free(wk->queue);
    ldir_free(wk->row_lo);
    ldir_free(wk->row_hi);
    ldir_free(wk->rows);
    memset(wk, 0, sizeof *wk);
}

void patch_set_free(patch_set *ps)
{
    ldir_free(ps->label);
    ldir_free(ps->p);
    memset(ps, 0, sizeof *ps);
}

/* Append a zeroed patch_info; -1 on out of memory. */
static int patch_push(patch_set *ps, int *cap)
{
    size_t c = (size_t)*cap;
    if (ps->n == INT_MAX || ldir_grow((void **)&ps->p, &c, (size_t)ps->n + 1, sizeof *ps->p, 64)) return -1;
    *cap = (int)c;
    memset(&ps->p[ps->n], 0, sizeof ps->p[0]);
    return ps->n++;
}

int patch_categorise(const prep_view *v, const float *nrm, const uint8_t *has_n,
                     const prep_params *p, patch_set *out, ldir_err *e)
{
    LDIR_ASSERT(v && nrm && has_n && p && out && v->pos && v->depth);
    memset(out, 0, sizeof *out);
    int rc = params_validate(p, "prep params", e);
    if (rc) return rc;
    if (v->w < 1 || v->h < 1 || v->w != v->c.w || v->h != v->c.h)
        return err_set(e, LDIR_EFORMAT, NULL, 0, "view is %dx%d but its camera is %dx%d", v->w,
                       v->h, v->c.w, v->c.h);
    const int w = v->w, h = v->h, np = w * h;
    size_t nf, ni, nh;
    if (alloc_size3((size_t)w, (size_t)h, sizeof(float), &nf) ||
        alloc_size3((size_t)w, (size_t)h, sizeof(int), &ni) ||
        alloc_size3((size_t)h, 1, sizeof(int), &nh))
        return err_set(e, LDIR_ERANGE, NULL, 0, "view %dx%d is too large", w, h);

    patch_work wk = {0};
    patch_set ps = {.w = w, .h = h};
    int cap = 0;
    wk.theta = ldir_malloc(nf);
    wk.phi = ldir_malloc(nf);
    wk.sin_t = ldir_malloc(nf);
    wk.queue = ldir_malloc(ni);
    wk.row_lo = ldir_malloc(nh);
    wk.row_hi = ldir_malloc(nh);
    wk.rows = ldir_malloc(nh);
    ps.label = ldir_malloc(ni);
    if (!wk.theta || !wk.phi || !wk.sin_t || !wk.queue || !wk.row_lo || !wk.row_hi || !wk.rows ||
        !ps.label) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory categorising a %dx%d view", w, h);
        goto cleanup;
    }
    for (int k = 0; k < np; k++) {
        ps.label[k] = -1;
        if (!has_n[k]) continue;
        const float *n = nrm + 3 * (long)k;
        double ny = n[1] > 1 ? 1 : (n[1] < -1 ? -1 : n[1]);
        double t = acos(ny);
        wk.theta[k] = (float)RAD2DEG(t);
        wk.phi[k] = (float)RAD2DEG(atan2(n[0], n[2]));
        wk.sin_t[k] = (float)sin(t);
    }
    for (int j = 0; j < h; j++) wk.row_lo[j] = wk.row_hi[j] = -1;

    patch_grow g = {.v = v, .p = p, .wk = &wk, .eye = cam_center(&v->c)};
    g.radius = p->circle_radius > 0 ? p->circle_radius : sqrt(g.eye.x * g.eye.x + g.eye.z * g.eye.z);
    double fov_h = p->patch_fov_h_deg > 0 ? p->patch_fov_h_deg : cam_fov_h_deg(&v->c);
    double fov_v = p->patch_fov_v_deg > 0 ? p->patch_fov_v_deg : cam_fov_v_deg(&v->c);
    g.tan_h = tan(DEG2RAD(fov_h) * 0.5);
    g.tan_v = tan(DEG2RAD(fov_v) * 0.5);

    static const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (int s = 0; s < np; s++) {
        if (!has_n[s] || ps.label[s] >= 0) continue;
        int id = patch_push(&ps, &cap);
        if (id < 0) {
            rc = err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory after %d patches", ps.n);
            goto cleanup;
        }
        patch_begin(&g, s);
        patch_bound_v(&g, s, nrm);
        int head = 0, tail = 0;
        wk.queue[tail++] = s;
        ps.label[s] = id;
        while (head < tail) {
            int q0 = wk.queue[head++], i0 = q0 % w, j0 = q0 / w;
            for (int k = 0; k < 4; k++) {
                int i1 = i0 + nb[k][0], j1 = j0 + nb[k][1];
                if (i1 < 0 || j1 < 0 || i1 >= w || j1 >= h) continue;
                int q = j1 * w + i1;
                if (!has_n[q] || ps.label[q] >= 0 || !patch_accept(&g, q0, q)) continue;
                ps.label[q] = id;
                LDIR_ASSERT(tail < np);
                wk.queue[tail++] = q;
            }
        }
        /* statistics over the queue, which now lists exactly the patch's pixels */
        patch_info *pi = &ps.p[id];
        pi->seed = s;
        pi->count = tail;
        pi->x0 = w, pi->y0 = h, pi->x1 = 0, pi->y1 = 0;
        v3 sum = v3_make(0, 0, 0);
        for (int k = 0; k < tail; k++) {
            int q = wk.queue[k], i = q % w, j = q / w;
            if (i < pi->x0) pi->x0 = i;
            if (j < pi->y0) pi->y0 = j;
            if (i + 1 > pi->x1) pi->x1 = i + 1;
            if (j + 1 > pi->y1) pi->y1 = j + 1;
            const float *n = nrm + 3 * (long)q;
            sum = v3_add(sum, v3_make(n[0], n[1], n[2]));
        }
        pi->y_min = g.y_min;
        pi->y_max = g.y_max;
        pi->mean_n = v3_norm(sum);
        for (int r = 0; r < g.nrows; r++) wk.row_lo[wk.rows[r]] = wk.row_hi[wk.rows[r]] = -1;
    }
    *out = ps;
    ps.label = NULL;
    ps.p = NULL;
cleanup:
    patch_set_free(&ps);
    patch_work_free(&wk);
    return rc;
}
