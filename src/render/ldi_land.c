/* ldi_land.c: the landing pass of LDI generation (ldi.h; thesis eq. 3.4): every valid pixel of
 * every view warped into the LDI camera, back faces culled, shared pixels skipped, and its raw
 * sample written in input order. */
#include "render/ldi_int.h"

#include <math.h>

/* The merge's colour weight of an input landing (ox, oy) LDI pixels from its pixel's centre
 * (ldi.h, "Merging"): (1 - r^2 / R2)^2, r^2 = ox^2 + oy^2, a smooth bump round the sample's ray. A
 * landing inside the pixel has r^2 <= 1/2 < R2, so every weight is positive (>= 1/36). The bump
 * is a Gaussian of sigma about 0.3 px without the exp; R2 = 0.6 is docs/decisions.md's choice
 * ("Merge colour weight"). */
#define LDI_MERGE_FILTER_R2 0.6
static inline float ldi_centre_weight(double ox, double oy)
{
    double t = 1.0 - (ox * ox + oy * oy) / LDI_MERGE_FILTER_R2;
    return (float)(t * t);
}

/* Where input pixel (i, j) at depth d lands: eq. 3.4 with the homogeneous input (u d, v d, d, 1).
 * Returns the LDI pixel index, -1 outside the image, -2 behind the LDI camera; *dl = LDI depth. */
static long ldi_land(const m4 *T, const ldi *L, int i, int j, double d, double *dl, float *w, int *centre)
{
    double u = i + 0.5, v = j + 0.5;
    double x = u * d, y = v * d;
    double hx = T->m[0][0] * x + T->m[0][1] * y + T->m[0][2] * d + T->m[0][3];
    double hy = T->m[1][0] * x + T->m[1][1] * y + T->m[1][2] * d + T->m[1][3];
    double hz = T->m[2][0] * x + T->m[2][1] * y + T->m[2][2] * d + T->m[2][3];
    *dl = hz;
    if (!(hz > 0)) return -2;
    /* one divide: within an ulp of hx / hz, which moves a landing only for a point within an ulp
     * of a pixel edge */
    const double iz = 1.0 / hz;
    double ul = hx * iz, vl = hy * iz;
    /* Half-open pixel [x, x+1): the comparisons also reject NaN and inf. */
    if (!(ul >= 0 && ul < L->w && vl >= 0 && vl < L->h)) return -1;
    long qx = (long)ul, qy = (long)vl;
    const double ox = ul - (double)qx - 0.5, oy = vl - (double)qy - 0.5;
    *w = ldi_centre_weight(ox, oy);
    *centre = fabs(ox) <= LDI_EXACT_TOL && fabs(oy) <= LDI_EXACT_TOL;
    return qy * L->w + qx;
}

/* The back-face test of ldi.h in source camera space: E is the eye there, R the world -> camera
 * rotation. n . (E - P) < 0 with P = d K^-1 (u, v, 1); a zero or non-finite normal never culls. */
static int ldi_is_back(const ldi_view *v, const m4 *R, v3 E, double rx, double ry, size_t p, double d)
{
    const float *nw = v->normal + 3 * p;
    v3 n = ldi_mdir(R, v3_make(nw[0], nw[1], nw[2]));
    v3 P = v3_make(rx * d, ry * d, d); /* rx = (i + 1/2 - cx) / fx, ry likewise: the ray at depth 1 */
    return v3_dot(n, v3_sub(E, P)) < 0; /* NaN compares false: kept */
}

/* Eq. 3.4's T = C_L C_i^-1 for the LDI camera lc and view camera c, each C = K4 w2c with
 * K4 = [[fx, 0, cx, 0], [0, fy, cy, 0], [0, 0, 1, 0], [0, 0, 0, 1]] (cam_proj_matrix): C_i^-1 =
 * c2w K4^-1, so T = K4_L M K4_i^-1 with M = w2c_L c2w_i, the source -> LDI rigid motion the
 * footprints use anyway (ldi_geo.M). Written out, a row and a column operation instead of a
 * general 4x4 inverse and two products per view: an adaptive build has a thousand or more views
 * (patches), so the per-view setup counts. c's focal lengths are nonzero (checked by the caller). */
static void ldi_warp_matrix(const cam *lc, const cam *c, const m4 *M, m4 *T)
{
    m4 A; /* K4_L M */
    for (int j = 0; j < 4; j++) {
        A.m[0][j] = lc->fx * M->m[0][j] + lc->cx * M->m[2][j];
        A.m[1][j] = lc->fy * M->m[1][j] + lc->cy * M->m[2][j];
        A.m[2][j] = M->m[2][j];
        A.m[3][j] = M->m[3][j];
    }
    const double ifx = 1.0 / c->fx, ify = 1.0 / c->fy;
    for (int i = 0; i < 4; i++) { /* A K4_i^-1 */
        T->m[i][0] = A.m[i][0] * ifx;
        T->m[i][1] = A.m[i][1] * ify;
        T->m[i][2] = A.m[i][2] - A.m[i][0] * c->cx * ifx - A.m[i][1] * c->cy * ify;
        T->m[i][3] = A.m[i][3];
    }
}

/* Landing pass (eq. 3.4) over every valid input pixel: counts per LDI pixel in L->s->cnt, one raw
 * sample per landed pixel in input order (*nin of them: depth, colour, normal, where from and to),
 * geo[view] for every view not dropped whole, drop statistics. Validation happens here, once. The
 * normal is the view's own, made unit as ldi_surface_src makes it, read from the 12-byte normal
 * array; only where there is none the cell's normal is computed on the spot. */
/* Do cameras a and b share their centre of projection (ldi.h, "Exact inputs")? Within
 * CAM_GRID_REL of the larger distance from the origin (at least 1 m), as cam_same_grid: two
 * cameras built from the same pose by different routes (a view read from its dataset, a path
 * frame from its azimuth) differ by rounding only. */
static int ldi_cocentred(const cam *a, const cam *b)
{
    v3 ca = v3_make(a->c2w.m[0][3], a->c2w.m[1][3], a->c2w.m[2][3]);
    v3 cb = v3_make(b->c2w.m[0][3], b->c2w.m[1][3], b->c2w.m[2][3]);
    double s = sqrt(ldi_fmax(ldi_fmax(v3_dot(ca, ca), v3_dot(cb, cb)), 1.0));
    v3 dlt = v3_sub(ca, cb);
    return sqrt(v3_dot(dlt, dlt)) <= CAM_GRID_REL * s;
}

int ldi_land_all(ldi *L, const cam *lcam, const ldi_view *views, int n, const ldi_opts *o,
                        size_t *nin, ldir_err *e)
{
    ldi_raw *raw = L->s->raw;
    ldi_geo *geo = L->s->geo;
    uint32_t *cnt = L->s->cnt;
    const double slant = tan(LDI_FOOT_MAX_SLANT_DEG * LDIR_PI / 180.0);
    size_t m = 0;
    for (int vi = 0; vi < n; vi++) {
        const ldi_view *v = &views[vi];
        int r[4] = {0, 0, 0, 0}, rc = ldi_view_rect(v, vi, r, e);
        if (rc) return rc;
        if (!(v->c->fx != 0 && v->c->fy != 0 && isfinite(1.0 / v->c->fx) && isfinite(1.0 / v->c->fy)))
            return err_set(e, LDIR_EDEGENERATE, NULL, 0, "ldi_build: view %d: singular camera", vi);
        int cull = o && o->cull_back && v->normal;
        if (cull && v->cone && ldi_cone_back(v->cone, v->c, o->eye)) { /* the whole view faces away */
            L->stats.in_valid += v->cone->nvalid;
            L->stats.dropped_back += v->cone->nvalid;
            continue;
        }
        /* the whole view faces the eye: the per-pixel test would keep every pixel */
        if (cull && v->cone && ldi_cone_front(v->cone, v->c, o->eye)) cull = 0;
        geo[vi] = (ldi_geo){.src = v->c, .lc = lcam, .M = m4_mul(lcam->w2c, v->c->c2w),
                            .slope_x = slant / v->c->fx, .slope_y = slant / v->c->fy,
                            .ifx = 1.0 / lcam->fx, .ify = 1.0 / lcam->fy};
        geo[vi].Minv = m4_mul(v->c->w2c, lcam->c2w);
        const int cocentred = ldi_cocentred(v->c, lcam);
        const ldi_geo *G = &geo[vi];
        /* shared pixels (ldi.h): this view's bits, and the offset of its rows in them */
        uint64_t *seen = NULL;
        size_t sw = 0, s0 = 0;
        if (v->src_id) {
            const ldi_src_slot *sl = &((const ldi_src_slot *)L->s->srcmap)[v->src_id];
            seen = L->s->seen + sl->base;
            sw = (size_t)sl->w;
            s0 = (size_t)v->src_y0 * sw + (size_t)v->src_x0;
        }
        m4 T;
        ldi_warp_matrix(lcam, v->c, &G->M, &T);
        const v3 E = ldi_mpoint(&v->c->w2c, v3_make(o ? o->eye[0] : 0, o ? o->eye[1] : 0,
                                                    o ? o->eye[2] : 0));
        /* the cull's rays per column and row, so no pixel divides (the same doubles as dividing
         * per pixel) */
        double *rx = L->s->colx - r[0];
        for (int i = r[0]; cull && i < r[2]; i++) rx[i] = (i + 0.5 - v->c->cx) / v->c->fx;
        for (int j = r[1]; j < r[3]; j++) {
            const double ry = (j + 0.5 - v->c->cy) / v->c->fy;
            for (int i = r[0]; i < r[2]; i++) {
                int ok = 0;
                if ((rc = ldi_pixel_valid(v, vi, i, j, &ok, e))) return rc;
                if (!ok) continue;
                size_t p = (size_t)j * (size_t)v->c->w + (size_t)i;
                L->stats.in_valid++;
                if (seen) {
                    const size_t b = s0 + (size_t)j * sw + (size_t)i;
                    const uint64_t bit = (uint64_t)1 << (b & 63);
                    if (seen[b >> 6] & bit) {
                        L->stats.dropped_dup++;
                        continue;
                    }
                    seen[b >> 6] |= bit;
                }
                if (cull && ldi_is_back(v, &v->c->w2c, E, rx[i], ry, p, v->depth[p])) {
                    L->stats.dropped_back++;
                    continue;
                }
                double dl;
                float wc = 0;
                int centre = 0;
                long q = ldi_land(&T, L, i, j, v->depth[p], &dl, &wc, &centre);
                if (q == -1) L->stats.dropped_outside++;
                if (q == -2) L->stats.dropped_behind++;
                if (q < 0) continue;
                if (cnt[q] == UINT32_MAX - 1)
                    return err_set(e, LDIR_ERANGE, NULL, 0, "ldi_build: too many samples");
                cnt[q]++;
                ldi_raw *sm = &raw[m++];
                sm->d = (float)dl;
                sm->r = v->rgb[3 * p];
                sm->g = v->rgb[3 * p + 1];
                sm->b = v->rgb[3 * p + 2];
                v3 nw = v3_make(0, 0, 0);
                if (v->normal) nw = ldi_norm(v3_make(v->normal[3 * p], v->normal[3 * p + 1], v->normal[3 * p + 2]));
                if (v3_dot(nw, nw) > 0) {
                    sm->nx = (float)nw.x;
                    sm->ny = (float)nw.y;
                    sm->nz = (float)nw.z;
                } else { /* no normal given: the cell's (rare in adaptive data, every pixel in sparse) */
                    ldi_src_full f;
                    ldi_surf_full(v, G, p, &f);
                    sm->nx = (float)f.nw.x;
                    sm->ny = (float)f.nw.y;
                    sm->nz = (float)f.nw.z;
                }
                sm->view = vi;
                sm->pix = (uint32_t)p;
                sm->q = (uint32_t)q;
                sm->w = wc;
                sm->exact = centre ? LDI_RAW_POINT | (cocentred ? LDI_RAW_RAY : 0) : 0;
            }
        }
    }
    *nin = m;
    return 0;
}
