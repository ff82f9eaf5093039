/* prep.c: the adaptive sampling driver (prep.h has the passes; docs/prep-pipeline.md the why). */
#include "prep/prep.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "capture/dataset.h"
#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/interrupt.h"
#include "core/log.h"
#include "image/image.h"
#include "prep/arc.h"
#include "prep/contour.h"
#include "prep/lookup.h"
#include "prep/merge.h"
#include "prep/normals.h"
#include "prep/patch.h"
#include "prep/rect.h"
#include "prep/select_view.h"
#include "prep/sgraph.h"
#include "prep/store.h"
#include "prep/vcache.h"
#include "prep/vpipe.h"

/* A segment shorter than this many voxels has no reliable direction (a one-column rectangle): it is
 * replaced by one voxel across the view direction. */
#define PREP_MIN_SEG_VOXELS 0.5
/* Re-found rectangles grow by this many pixels: the sample grid skips pixels between its points. */
#define PREP_REFIND_MARGIN 1
/* Incidence weight of a pixel without a normal when ranking the views that see a voxel. */
#define PREP_NO_NORMAL_COS 0.05f
/* A mean normal whose horizontal part is shorter than this (within about 78 degrees of vertical)
 * does not give a reliable top-view direction. */
#define PREP_MIN_HORIZONTAL_NORMAL 0.2
/* The lookup's direction bound of a stored pixel (lookup.h) comes from its own normal and those of
 * its neighbours on the same surface (depth within PREP_BORROW_DEPTH of its own, relative): within
 * PREP_BORROW_RADIUS pixels with a normal of its own, PREP_BORROW_RADIUS_NONE without. A range-data
 * normal is least sure where it matters, at creases and box edges (a top-face pixel next to an
 * edge gets a normal halfway to the side face's, 30 degrees and more off); the true normal there is
 * one of the neighbours'. Silhouettes and one-pixel coverage patches often lack a normal, their
 * neighbours do not. A pixel with none at all makes its patch visible from everywhere. */
#define PREP_BORROW_RADIUS 1
#define PREP_BORROW_RADIUS_NONE 2
#define PREP_BORROW_DEPTH 0.03
/* A neighbour's normal this close to one the pixel already has adds nothing (cos of 0.5 degrees;
 * the lookup's normal tolerance absorbs it). */
#define PREP_NORMAL_SAME_COS 0.99996

typedef struct kpatch {
    int view, circle;       /* found in */
    rect r;                 /* in the found view */
    double y_min, y_max;
    size_t pt0;             /* sample points in pts[3 * pt0 ..] */
    int npts;
    contour_patch cp;
    sg_arc arc;
    int has_arc;
    int chosen;             /* sampling graph's view, -1 none */
    select_track trk;
    int final_view;
    unsigned flags;
    int done;
} kpatch;

typedef struct prep_ctx {
    const prep_params *p;
    const char *debug;
    dataset ds;
    prep_report *r;
    double voxel;
    merge_index held, dense, cover;
    kpatch *kp;
    size_t nkp, capkp;
    float *pts;
    size_t npts, cappts;
    int *circle_first;      /* first view of each circle */
    /* per stored patch, for the lookup (lookup_set_add_points): its points with normals */
    lookup_patch *slp;
    int *scircle;
    size_t nstored, capstored, capscircle;
    lookup_point *lpts;
    size_t nlpts, caplpts;
    /* normals of the view passes 2 and 3 are cutting from (stage 1 again, once per view) */
    int nrm_view;
    float *nrm;
    uint8_t *has_n;
    size_t nrm_cap;
    int walk_has_y;         /* the scene's walk gives camera heights */
    double walk_ymin, walk_ymax;
    store_writer sw;
    int sw_open;
    /* the passes over views (vpipe.h): the views of the current pass, the cache of pass 1's views */
    vpipe_opts vo;
    int *items;
    vcache vc;
    progress pg;
    struct prep_pending *pend; /* pass 2's candidate cuts, 2 per kept patch */
} prep_ctx;

_Static_assert(PREP_MAX_THREADS <= VPIPE_MAX_THREADS, "prep threads exceed vpipe's");

static int prep_grow(void **a, size_t *cap, size_t need, size_t elem, ldir_err *e)
{
    if (need <= *cap) return 0;
    size_t nc = *cap ? *cap : 64;
    while (nc < need) nc *= 2;
    void *n = ldir_realloc(*a, nc * elem);
    if (!n) return err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
    *a = n;
    *cap = nc;
    return 0;
}

static prep_view prep_view_of(const dataset_view *dv, const dataset_pixels *px)
{
    prep_view v = {.w = px->w, .h = px->h, .c = dv->cam, .pos = px->pos, .valid = px->valid,
                   .depth = px->depth, .rgb = px->rgb};
    return v;
}

/* Contour patch of a rectangle: y-range snapped outward to the voxel grid (the samples stand for
 * the surface +- half a footprint, and snapping bounds the number of bands). The top-view segment
 * runs across the mean normal's horizontal part, with the extent of the measured end columns: the
 * end columns of a narrow rectangle seen at a grazing angle differ mostly by depth noise, so their
 * own direction is not the surface's. Without a usable normal (top faces, coverage patches) the
 * measured segment is kept and the facing direction is the way to the camera that saw it, which is
 * on the front side; a segment shorter than PREP_MIN_SEG_VOXELS becomes one voxel across the view. */
static contour_patch prep_contour_patch(int id, double y_min, double y_max, double ax, double az,
                                        double bx, double bz, v3 n, v3 eye, double voxel)
{
    contour_patch c = {.id = id};
    c.ymin = floor(y_min / voxel) * voxel;
    c.ymax = ceil(y_max / voxel) * voxel;
    if (c.ymax - c.ymin < voxel) c.ymax = c.ymin + voxel;
    const double mx = 0.5 * (ax + bx), mz = 0.5 * (az + bz);
    const double nh = hypot(n.x, n.z);
    if (nh >= PREP_MIN_HORIZONTAL_NORMAL) {
        const double fx = n.x / nh, fz = n.z / nh, dx = fz, dz = -fx;
        double ext = fmax(fabs((ax - mx) * dx + (az - mz) * dz), fabs((bx - mx) * dx + (bz - mz) * dz));
        ext = fmax(ext, 0.5 * voxel);
        c.seg = (contour_seg){mx - ext * dx, mz - ext * dz, mx + ext * dx, mz + ext * dz};
        c.nx = fx;
        c.nz = fz;
        return c;
    }
    double fx = eye.x - mx, fz = eye.z - mz;
    const double fl = hypot(fx, fz);
    if (fl > 0) fx /= fl, fz /= fl;
    else fx = 0, fz = 1;
    if (hypot(bx - ax, bz - az) < PREP_MIN_SEG_VOXELS * voxel) {
        ax = mx - 0.5 * voxel * fz;
        az = mz + 0.5 * voxel * fx;
        bx = mx + 0.5 * voxel * fz;
        bz = mz - 0.5 * voxel * fx;
    }
    c.seg = (contour_seg){ax, az, bx, bz};
    c.nx = fx;
    c.nz = fz;
    return c;
}

/* y-range and top-view edge of a rectangle of valid pixels (rect_geometry without normals). */
static void prep_rect_extent(const dataset_pixels *px, const rect *r, double *ymin, double *ymax,
                             double *ax, double *az, double *bx, double *bz)
{
    *ymin = 1e300;
    *ymax = -1e300;
    double sa[2] = {0, 0}, sb[2] = {0, 0};
    long na = 0, nb = 0;
    for (int j = r->y0; j < r->y1; j++)
        for (int i = r->x0; i < r->x1; i++) {
            const size_t k = (size_t)j * px->w + i;
            if (!px->valid[k]) continue;
            const float *q = px->pos + 3 * k;
            *ymin = fmin(*ymin, q[1]);
            *ymax = fmax(*ymax, q[1]);
            if (i == r->x0) sa[0] += q[0], sa[1] += q[2], na++;
            if (i == r->x1 - 1) sb[0] += q[0], sb[1] += q[2], nb++;
        }
    LDIR_ASSERT(na > 0 && nb > 0);
    *ax = sa[0] / na;
    *az = sa[1] / na;
    *bx = sb[0] / nb;
    *bz = sb[1] / nb;
}

static uint32_t prep_colour(int id)
{
    uint32_t h = (uint32_t)id * 2654435761u;
    h ^= h >> 15;
    h *= 2246822519u;
    h ^= h >> 13;
    return h | 0x404040u;
}

static int prep_debug_patch_map(const prep_ctx *c, int view, const patch_set *ps, ldir_err *e)
{
    img im = {0};
    const char *names[] = {"R", "G", "B"};
    if (img_alloc(&im, ps->w, ps->h, 3, names, e)) return e->code;
    for (long k = 0; k < (long)ps->w * ps->h; k++) {
        const int l = ps->label[k];
        const uint32_t col = l < 0 ? 0 : prep_colour(l);
        for (int ch = 0; ch < 3; ch++) im.px[3 * k + ch] = ((col >> (8 * ch)) & 255) / 255.0f;
    }
    char name[64], path[2048];
    snprintf(name, sizeof name, "patches_%04d.png", view);
    int rc = fs_join(path, sizeof path, c->debug, name, e);
    if (!rc) rc = img_write(path, &im, NULL, e);
    img_free(&im);
    return rc;
}

/* ---- pass 1: normals, patches, rectangles, merging; dense voxels ---- */

/* What pass 1's per-view stages (run in a worker, vpipe.h) leave for the in-order step. */
typedef struct prep_p1_slot {
    dataset_pixels px;
    float *nrm;
    uint8_t *has_n;
    patch_set ps;
    rect_list rl;
    double t_load, t_normals, t_patches, t_rects;
} prep_p1_slot;

/* Stages 1-3 of one view: they read only the view, the dataset index and the parameters, so views
 * can go through them in parallel. */
static int prep_p1_work(void *ctx, int vi, void *slot, ldir_err *e)
{
    const prep_ctx *c = ctx;
    prep_p1_slot *s = slot;
    const dataset_view *dv = &c->ds.views[vi];
    double t = now_seconds();
    if (dataset_load_view(&c->ds, vi, &s->px, e)) return e->code;
    s->t_load = now_seconds() - t;
    const prep_view v = prep_view_of(dv, &s->px);
    const size_t n = (size_t)s->px.w * s->px.h;
    s->nrm = ldir_malloc(3 * n * sizeof *s->nrm);
    s->has_n = ldir_malloc(n);
    if (!s->nrm || !s->has_n) return err_set(e, LDIR_ENOMEM, dv->path, 0, "out of memory");
    t = now_seconds();
    if (normals_compute(&v, c->p, s->nrm, s->has_n, e)) return e->code;
    s->t_normals = now_seconds() - t;
    t = now_seconds();
    if (patch_categorise(&v, s->nrm, s->has_n, c->p, &s->ps, e)) return e->code;
    s->t_patches = now_seconds() - t;
    t = now_seconds();
    if (rect_patches(&s->ps, c->p, &s->rl, e)) return e->code;
    s->t_rects = now_seconds() - t;
    return 0;
}

static void prep_p1_clear(void *ctx, void *slot)
{
    (void)ctx;
    prep_p1_slot *s = slot;
    dataset_pixels_free(&s->px);
    ldir_free(s->nrm);
    ldir_free(s->has_n);
    patch_set_free(&s->ps);
    rect_list_free(&s->rl);
    memset(s, 0, sizeof *s);
}

/* The order-dependent rest of pass 1, in capture order: the dense voxels, merging (3.2.4: each
 * view against everything kept before it), the kept patches and their sample points. */
static int prep_p1_done(void *ctx, int vi, void *slot, ldir_err *e)
{
    prep_ctx *c = ctx;
    prep_p1_slot *s = slot;
    prep_report *r = c->r;
    const dataset_view *dv = &c->ds.views[vi];
    const dataset_pixels px = s->px;
    const float *nrm = s->nrm;
    const uint8_t *has_n = s->has_n;
    rect_list kept = {0};
    int rc = 0;
    r->t_load += s->t_load;
    r->t_normals += s->t_normals;
    r->t_patches += s->t_patches;
    r->t_rects += s->t_rects;
    r->view_loads++;
    r->patches += s->ps.n;
    r->rects += s->rl.n;
    const prep_view v = prep_view_of(dv, &px);
    const size_t n = (size_t)px.w * px.h;
    double t = now_seconds();
    /* the dense set's surface, with the view that samples each voxel best (most frontal and
     * nearest: the finest footprint), for completeness and the coverage pass */
    const v3 eye = cam_center(&dv->cam);
    for (size_t k = 0; k < n; k++) {
        if (!px.valid[k]) continue;
        r->dense_pixels++;
        const float *q = px.pos + 3 * k;
        uint64_t key;
        long slotk;
        if (merge_voxel_key(&c->dense, q[0], q[1], q[2], &key)) continue;
        if (merge_index_put(&c->dense, key, &slotk, e) < 0) { rc = e->code; goto done; }
        float cosi = PREP_NO_NORMAL_COS;
        if (has_n[k]) {
            v3 ray = v3_norm(v3_sub(eye, v3_make(q[0], q[1], q[2])));
            cosi = (float)fabs(v3_dot(ray, v3_make(nrm[3 * k], nrm[3 * k + 1], nrm[3 * k + 2])));
        }
        const float score = cosi / px.depth[k];
        if (score > c->dense.score[slotk]) {
            c->dense.score[slotk] = score;
            c->dense.val[slotk] = (uint32_t)vi + 1;
        }
    }
    merge_stats st = {0};
    if ((rc = merge_view(&v, &s->rl, &c->held, c->p, &kept, &st, e))) goto done;
    r->merge_dropped += st.rects_dropped;
    r->merge_whole += st.rects_whole;
    r->merge_split += st.rects_split;
    r->kept_rects += st.rects_out;
    r->px_redundant += st.px_redundant;
    r->px_kept += st.px_kept;
    for (int k = 0; k < kept.n; k++) {
        const rect *kr = &kept.r[k];
        if ((rc = prep_grow((void **)&c->kp, &c->capkp, c->nkp + 1, sizeof *c->kp, e))) goto done;
        kpatch *kp = &c->kp[c->nkp];
        memset(kp, 0, sizeof *kp);
        kp->view = vi;
        kp->circle = dv->circle;
        kp->r = *kr;
        rect_geom g;
        rect_geometry(&v, nrm, kr, &g);
        kp->y_min = g.y_min;
        kp->y_max = g.y_max;
        kp->cp = prep_contour_patch((int)c->nkp, g.y_min, g.y_max, g.ax, g.az, g.bx, g.bz, g.mean_n, eye,
                                    c->voxel);
        kp->chosen = -1;
        /* sample grid including the first and last rows and columns */
        const int bw = kr->x1 - kr->x0, bh = kr->y1 - kr->y0;
        const int na = bw < PREP_PATCH_GRID ? bw : PREP_PATCH_GRID;
        const int nb = bh < PREP_PATCH_GRID ? bh : PREP_PATCH_GRID;
        if ((rc = prep_grow((void **)&c->pts, &c->cappts, 3 * (c->npts + (size_t)na * nb),
                            sizeof *c->pts, e)))
            goto done;
        kp->pt0 = c->npts;
        for (int b = 0; b < nb; b++)
            for (int a = 0; a < na; a++) {
                const int i = kr->x0 + (na > 1 ? (int)lround((double)a * (bw - 1) / (na - 1)) : 0);
                const int j = kr->y0 + (nb > 1 ? (int)lround((double)b * (bh - 1) / (nb - 1)) : 0);
                memcpy(c->pts + 3 * c->npts, px.pos + 3 * ((size_t)j * px.w + i), 3 * sizeof(float));
                c->npts++;
            }
        kp->npts = na * nb;
        c->nkp++;
    }
    r->t_merge += now_seconds() - t;
    if (c->debug && (rc = prep_debug_patch_map(c, vi, &s->ps, e))) goto done;
    /* passes 2 and 3 read this view again: keep its valid pixels while the budget lasts */
    vcache_put(&c->vc, vi, &px);
    progress_step(&c->pg, 1);
done:
    rect_list_free(&kept);
    return rc;
}

/* ---- later passes: a view from the cache, or from its file ---- */

typedef struct prep_px_slot {
    dataset_pixels px;
    int loaded;             /* 1: read from the file (not the cache) */
    double t_load;
} prep_px_slot;

static int prep_px_work(void *ctx, int item, void *slot, ldir_err *e)
{
    const prep_ctx *c = ctx;
    prep_px_slot *s = slot;
    const int vi = c->items[item];
    const double t = now_seconds();
    const int hit = vcache_get(&c->vc, vi, &s->px, e);
    if (hit < 0) return e->code;
    if (!hit) {
        if (dataset_load_view(&c->ds, vi, &s->px, e)) return e->code;
        s->loaded = 1;
    }
    s->t_load = now_seconds() - t;
    return 0;
}

static void prep_px_clear(void *ctx, void *slot)
{
    (void)ctx;
    prep_px_slot *s = slot;
    dataset_pixels_free(&s->px);
    memset(s, 0, sizeof *s);
}

/* The views with need[v] set, ascending, into c->items; returns how many. */
static int prep_need_items(prep_ctx *c, const unsigned char *need)
{
    int n = 0;
    for (int v = 0; v < c->ds.nviews; v++)
        if (need[v]) c->items[n++] = v;
    return n;
}

static void prep_px_account(prep_ctx *c, const prep_px_slot *s)
{
    c->r->t_load += s->t_load;
    if (s->loaded) c->r->view_loads++;
    else c->r->cache_hits++;
}

/* ---- contours, arcs, sampling graph per circle ---- */

static void prep_arc_of(const prep_ctx *c, kpatch *kp)
{
    const dataset_view *dv = &c->ds.views[kp->view];
    const double R = c->ds.circles[kp->circle].radius, f = dv->cam.fx;
    const contour_seg *s = &kp->cp.seg;
    arc_result ar;
    ldir_err e2 = {0};
    kp->has_arc = 0;
    /* docs/prep-graph.md: s = z, t = x makes arc.h's angles our azimuths */
    if (arc_solve(R, f, s->z0, s->x0, s->z1, s->x1, &ar, &e2)) return;
    /* side +1's normal (-(t2 - t1), s2 - s1) in (s, t) is (z1 - z0, -(x1 - x0)) in (x, z) */
    const double px = s->z1 - s->z0, pz = -(s->x1 - s->x0);
    const arc_side *as = &ar.side[px * kp->cp.nx + pz * kp->cp.nz > 0 ? 0 : 1];
    if (as->empty) return;
    kp->arc.from_rad = DEG2RAD(as->from_deg);
    kp->arc.to_rad = kp->arc.from_rad + DEG2RAD(as->extent_deg);
    kp->has_arc = 1;
}

static void prep_svg_band(const prep_ctx *c, int circle, size_t b, const contour_set *cs,
                          const sg_arc *arcs, const sg_samples *sm)
{
    char name[96], path[2048];
    ldir_err e2 = {0};
    snprintf(name, sizeof name, "band_c%d_%04zu.svg", circle, b);
    if (fs_join(path, sizeof path, c->debug, name, &e2)) return;
    if (fs_check_writable(path, &e2)) {
        log_warn("prep: %s", e2.msg);
        return;
    }
    FILE *f = fopen(path, "w");
    if (!f) {
        log_warn("prep: cannot write %s", path);
        return;
    }
    const double R = c->ds.circles[circle].radius, S = 200.0 / (1.2 * R);
    const contour_band *bd = &cs->bands[b];
    /* top view, x to the right, z down the page */
    fprintf(f, "<svg xmlns='http://www.w3.org/2000/svg' viewBox='-200 -200 400 400'>\n"
               "<title>circle %d band %zu y [%.4f, %.4f)</title>\n"
               "<circle cx='0' cy='0' r='%.2f' fill='none' stroke='#bbb'/>\n",
            circle, b, bd->y0, bd->y1, R * S);
    for (size_t k = 0; k < bd->count; k++) {
        const contour_edge *ed = &cs->edges[cs->band_edges[bd->first + k]];
        const uint32_t col = prep_colour(ed->id) & 0xffffff;
        fprintf(f, "<line x1='%.2f' y1='%.2f' x2='%.2f' y2='%.2f' stroke='#%06x' stroke-width='2'/>\n",
                ed->seg.x0 * S, ed->seg.z0 * S, ed->seg.x1 * S, ed->seg.z1 * S, col);
        const sg_arc a = arcs[k];
        const double len = sg_arc_length(a);
        if (len > 0) {
            const double rr = R * S * (1.0 + 0.01 * (double)(k % 16));
            fprintf(f, "<polyline fill='none' stroke='#%06x' points='", col);
            for (int q = 0; q <= 32; q++) {
                const double az = a.from_rad + len * q / 32.0;
                fprintf(f, "%.2f,%.2f ", rr * sin(az), rr * cos(az));
            }
            fprintf(f, "'/>\n");
        }
        const int vv = sm->edge_view[k];
        if (vv >= 0) {
            const double az = DEG2RAD(c->ds.views[c->circle_first[circle] + vv].azimuth);
            fprintf(f, "<circle cx='%.2f' cy='%.2f' r='4' fill='#%06x'/>\n", R * S * sin(az),
                    R * S * cos(az), col);
        }
    }
    fprintf(f, "</svg>\n");
    if (fclose(f) != 0) log_warn("prep: cannot write %s", path);
}

static int prep_graph_circle(prep_ctx *c, int circle, ldir_err *e)
{
    prep_report *r = c->r;
    const int nv = c->ds.circles[circle].dense, first = c->circle_first[circle];
    contour_patch *cps = NULL;
    size_t ncp = 0;
    double *az = NULL;
    sg_arc *arcs = NULL;
    contour_set cs = {0};
    int rc = 0;
    cps = ldir_malloc((c->nkp ? c->nkp : 1) * sizeof *cps);
    az = ldir_malloc((size_t)nv * sizeof *az);
    arcs = ldir_malloc((c->nkp ? c->nkp : 1) * sizeof *arcs);
    if (!cps || !az || !arcs) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
        goto done;
    }
    for (int k = 0; k < nv; k++) az[k] = DEG2RAD(c->ds.views[first + k].azimuth);
    double t = now_seconds();
    for (size_t k = 0; k < c->nkp; k++)
        if (c->kp[k].circle == circle) {
            prep_arc_of(c, &c->kp[k]);
            cps[ncp++] = c->kp[k].cp;
        }
    r->t_arcs += now_seconds() - t;
    t = now_seconds();
    if ((rc = contour_form(cps, ncp, &cs, e))) goto done;
    r->bands += (long)cs.nband;
    r->edges += (long)cs.nedge;
    r->skipped_edges += (long)cs.nskip;
    r->t_contours += now_seconds() - t;
    t = now_seconds();
    for (size_t b = 0; b < cs.nband; b++) {
        const contour_band *bd = &cs.bands[b];
        for (size_t k = 0; k < bd->count; k++) {
            const kpatch *kp = &c->kp[cs.edges[cs.band_edges[bd->first + k]].id];
            arcs[k] = kp->has_arc ? kp->arc : (sg_arc){0, 0};
        }
        sg_graph g = {0};
        sg_samples sm = {0};
        if ((rc = sg_build(arcs, bd->count, &g, e)) ||
            (rc = sg_sample(&g, arcs, az, (size_t)nv, &sm, e))) {
            sg_graph_free(&g);
            sg_samples_free(&sm);
            goto done;
        }
        r->sample_views += (long)sm.nviews;
        for (size_t k = 0; k < bd->count; k++) {
            kpatch *kp = &c->kp[cs.edges[cs.band_edges[bd->first + k]].id];
            /* a patch spanning several bands takes the choice of its lowest band */
            if (kp->chosen < 0 && sm.edge_view[k] >= 0) kp->chosen = first + sm.edge_view[k];
        }
        if (c->debug) prep_svg_band(c, circle, b, &cs, arcs, &sm);
        sg_graph_free(&g);
        sg_samples_free(&sm);
    }
    r->t_sgraph += now_seconds() - t;
done:
    contour_free(&cs);
    ldir_free(cps);
    ldir_free(az);
    ldir_free(arcs);
    return rc;
}

/* ---- cutting and storing ---- */

/* The lookup's points of the stored pixels rr of px (normals nrm/has_n in px's layout): every
 * valid pixel with its own normal, or those it borrows (PREP_BORROW_*), or none. The y-range is
 * the pixels' own, snapped outward to the voxel grid (fewer bands, still holding every point). */
/* Append point q with normal (nx, ny, nz) (normalised here; skipped if zero or within
 * PREP_NORMAL_SAME_COS of a normal this pixel already has, those from c->lpts[own] on). */
static int prep_add_normal(prep_ctx *c, const float *q, size_t own, double nx, double ny, double nz,
                           ldir_err *e)
{
    const double l = sqrt(nx * nx + ny * ny + nz * nz);
    if (!(l > 0)) return 0;
    nx /= l, ny /= l, nz /= l;
    for (size_t u = own; u < c->nlpts; u++)
        if (c->lpts[u].nx * nx + c->lpts[u].ny * ny + c->lpts[u].nz * nz > PREP_NORMAL_SAME_COS) return 0;
    if (prep_grow((void **)&c->lpts, &c->caplpts, c->nlpts + 1, sizeof *c->lpts, e)) return e->code;
    c->lpts[c->nlpts++] = (lookup_point){q[0], q[1], q[2], nx, ny, nz};
    return 0;
}

static int prep_lookup_points(prep_ctx *c, const dataset_pixels *px, const float *nrm,
                              const uint8_t *has_n, const rect *rr, lookup_patch *lp, ldir_err *e)
{
    int rc;
    double ymin = INFINITY, ymax = -INFINITY;
    lp->first = c->nlpts;
    lp->count = 0;
    int any_unknown = 0;
    for (int j = rr->y0; j < rr->y1; j++)
        for (int i = rr->x0; i < rr->x1; i++) {
            const size_t s = (size_t)j * px->w + i;
            if (!px->valid[s]) continue;
            const float *q = px->pos + 3 * s;
            ymin = fmin(ymin, q[1]);
            ymax = fmax(ymax, q[1]);
            const size_t own = c->nlpts;
            const int rad = has_n[s] ? PREP_BORROW_RADIUS : PREP_BORROW_RADIUS_NONE;
            for (int dj = -rad; dj <= rad; dj++)
                for (int di = -rad; di <= rad; di++) {
                    const int x = i + di, y = j + dj;
                    if (x < 0 || y < 0 || x >= px->w || y >= px->h) continue;
                    const size_t t = (size_t)y * px->w + x;
                    if (!has_n[t] || !px->valid[t]) continue;
                    if (fabs(px->depth[t] - px->depth[s]) > PREP_BORROW_DEPTH * px->depth[s]) continue;
                    const float *m = nrm + 3 * t;
                    if ((rc = prep_add_normal(c, q, own, m[0], m[1], m[2], e))) return rc;
                    if (t == s || !has_n[s]) continue;
                    /* extrapolated: as far beyond the own normal as the neighbour's is before it
                     * (a silhouette pixel of a rod: its true normal lies past the estimate) */
                    const float *n0 = nrm + 3 * s;
                    if ((rc = prep_add_normal(c, q, own, 2 * n0[0] - m[0], 2 * n0[1] - m[1],
                                              2 * n0[2] - m[2], e)))
                        return rc;
                }
            if (c->nlpts == own) any_unknown = 1;
        }
    lp->count = c->nlpts - lp->first;
    if (any_unknown) { /* a point with no direction bound: the patch is visible from everywhere */
        c->nlpts = lp->first;
        lp->count = 0;
    }
    if (!(ymin <= ymax)) ymin = ymax = 0; /* no valid pixel: nothing to draw, any band will do */
    lp->ymin = floor(ymin / c->voxel) * c->voxel;
    lp->ymax = ceil(ymax / c->voxel) * c->voxel;
    /* float rounding of the snap must not cut off a point */
    if (lp->ymin > ymin) lp->ymin = ymin;
    if (lp->ymax < ymax) lp->ymax = ymax;
    return 0;
}

/* Store the pixels rr of px as a patch whose rectangle in view is vr (the same as rr, or rr is
 * all of a pending copy, see prep_pending). nrm/has_n are stage 1's normals in px's layout, of the
 * same view as px: every caller takes them from prep_view_normals of that view or from the pending
 * copy made with the pixels. */
static int prep_store_rect(prep_ctx *c, const dataset_pixels *px, const float *nrm,
                           const uint8_t *has_n, int view, int found, const rect *rr,
                           const rect *vr, unsigned flags, double y_min, double y_max, ldir_err *e)
{
    const int bw = rr->x1 - rr->x0, bh = rr->y1 - rr->y0;
    const size_t n = (size_t)bw * bh;
    float *rgb = ldir_malloc(3 * n * sizeof *rgb), *dep = ldir_malloc(n * sizeof *dep);
    float *nw = ldir_malloc(3 * n * sizeof *nw);
    uint8_t *val = ldir_malloc(n);
    int rc = 0;
    if (!rgb || !dep || !val || !nw) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
        goto done;
    }
    long nvalid = 0;
    for (int j = 0; j < bh; j++)
        for (int i = 0; i < bw; i++) {
            const size_t s = (size_t)(rr->y0 + j) * px->w + (rr->x0 + i), d = (size_t)j * bw + i;
            val[d] = px->valid[s];
            dep[d] = px->depth[s];
            memcpy(rgb + 3 * d, px->rgb + 3 * s, 3 * sizeof *rgb);
            /* stage 1's world normal of the same view's pixel, for the renderer's back-face cull
             * (docs/adaptive-quality.md, fix 1); (0, 0, 0) = unknown */
            if (px->valid[s] && has_n[s]) memcpy(nw + 3 * d, nrm + 3 * s, 3 * sizeof *nw);
            else nw[3 * d] = nw[3 * d + 1] = nw[3 * d + 2] = 0.0f;
            if (px->valid[s]) {
                nvalid++;
                if ((rc = merge_index_add_dilated(&c->cover, px->pos + 3 * s, e))) goto done;
            }
        }
    store_meta m = {.view = (uint32_t)view, .found_view = (uint32_t)found, .flags = flags,
                    .x0 = vr->x0, .y0 = vr->y0, .x1 = vr->x1, .y1 = vr->y1,
                    .y_min = y_min, .y_max = y_max, .normal = nw};
    uint32_t id;
    if ((rc = store_writer_add(&c->sw, &m, rgb, dep, val, &id, e))) goto done;
    if ((rc = prep_grow((void **)&c->slp, &c->capstored, c->nstored + 1, sizeof *c->slp, e)))
        goto done;
    if ((rc = prep_grow((void **)&c->scircle, &c->capscircle, c->nstored + 1, sizeof *c->scircle, e)))
        goto done;
    LDIR_ASSERT(id == c->nstored);
    if ((rc = prep_lookup_points(c, px, nrm, has_n, rr, &c->slp[c->nstored], e))) goto done;
    c->slp[c->nstored].id = id;
    c->scircle[c->nstored] = c->ds.views[view].circle;
    c->nstored++;
    c->r->final_pixels += (long)nvalid;
done:
    ldir_free(rgb);
    ldir_free(dep);
    ldir_free(val);
    ldir_free(nw);
    return rc;
}

static int prep_azimuth_in_arc(const kpatch *kp, double az_deg)
{
    return kp->has_arc && sg_arc_contains(kp->arc, DEG2RAD(az_deg));
}

/* A candidate cut kept in memory until the sweep has seen every view of the patch's arc. */
typedef struct prep_pending {
    int view;               /* -1: none */
    rect vr;                /* rectangle in that view */
    double share;
    dataset_pixels px;      /* the rectangle's pixels, vr.x1 - vr.x0 by vr.y1 - vr.y0 */
    float *nrm;             /* their normals (stage 1 on the whole view) */
    uint8_t *has_n;
} prep_pending;

static void prep_pending_free(prep_pending *pd)
{
    dataset_pixels_free(&pd->px);
    ldir_free(pd->nrm);
    ldir_free(pd->has_n);
    pd->nrm = NULL;
    pd->has_n = NULL;
}

/* Stage 1's normals of view vi (px: its pixels), computed once per view in passes 2 and 3. */
static int prep_view_normals(prep_ctx *c, int vi, const dataset_pixels *px, ldir_err *e)
{
    if (c->nrm_view == vi) return 0;
    const size_t n = (size_t)px->w * px->h;
    if (n > c->nrm_cap) {
        ldir_free(c->nrm);
        ldir_free(c->has_n);
        c->nrm = ldir_malloc(3 * n * sizeof *c->nrm);
        c->has_n = ldir_malloc(n);
        c->nrm_cap = c->nrm && c->has_n ? n : 0;
        if (!c->nrm_cap) return err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
    }
    c->nrm_view = -1;
    const prep_view v = prep_view_of(&c->ds.views[vi], px);
    const double t = now_seconds();
    if (normals_compute(&v, c->p, c->nrm, c->has_n, e)) return e->code;
    c->r->t_normals += now_seconds() - t;
    c->nrm_view = vi;
    return 0;
}

static int prep_pending_set(prep_pending *pd, const dataset_pixels *px, const float *nrm,
                            const uint8_t *has_n, int view, const rect *vr, double share, ldir_err *e)
{
    const int bw = vr->x1 - vr->x0, bh = vr->y1 - vr->y0;
    prep_pending_free(pd);
    pd->view = -1;
    if (dataset_pixels_alloc(&pd->px, bw, bh, 0, e)) return e->code;
    pd->nrm = ldir_malloc(3 * (size_t)bw * bh * sizeof *pd->nrm);
    pd->has_n = ldir_malloc((size_t)bw * bh);
    if (!pd->nrm || !pd->has_n) return err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
    for (int j = 0; j < bh; j++) {
        const size_t s = (size_t)(vr->y0 + j) * px->w + vr->x0, d = (size_t)j * bw;
        memcpy(pd->px.rgb + 3 * d, px->rgb + 3 * s, 3 * (size_t)bw * sizeof(float));
        memcpy(pd->px.pos + 3 * d, px->pos + 3 * s, 3 * (size_t)bw * sizeof(float));
        memcpy(pd->px.depth + d, px->depth + s, (size_t)bw * sizeof(float));
        memcpy(pd->px.valid + d, px->valid + s, (size_t)bw);
        memcpy(pd->nrm + 3 * d, nrm + 3 * s, 3 * (size_t)bw * sizeof(float));
        memcpy(pd->has_n + d, has_n + s, (size_t)bw);
    }
    pd->view = view;
    pd->vr = *vr;
    pd->share = share;
    return 0;
}

static int prep_pending_store(prep_ctx *c, const kpatch *kp, const prep_pending *pd, unsigned flags,
                              ldir_err *e)
{
    const rect all = {0, 0, pd->px.w, pd->px.h, -1};
    return prep_store_rect(c, &pd->px, pd->nrm, pd->has_n, pd->view, kp->view, &all, &pd->vr, flags,
                           kp->y_min, kp->y_max, e);
}

/* Pass 2, one view (in view order): re-find and check every patch that wants this view. */
static int prep_select_done(void *ctx, int item, void *slot, ldir_err *e)
{
    prep_ctx *c = ctx;
    prep_report *r = c->r;
    prep_px_slot *s = slot;
    prep_pending *pend = c->pend;
    const int vi = c->items[item];
    const dataset_view *dv = &c->ds.views[vi];
    const dataset_pixels px = s->px;
    progress_step(&c->pg, 1);
    int rc = 0;
    prep_px_account(c, s);
    const select_depth sd = {px.w, px.h, px.depth, px.valid};
    for (size_t k = 0; k < c->nkp && !rc; k++) {
        kpatch *kp = &c->kp[k];
        if (kp->done) continue;
        const float *pts = c->pts + 3 * kp->pt0;
        const int in_arc = dv->circle == kp->circle && prep_azimuth_in_arc(kp, dv->azimuth);
        if (vi != kp->chosen && vi != kp->view && !(in_arc && c->p->select_min_visible > 0))
            continue;
        double t = now_seconds();
        rect vr;
        const int refound = select_rect_in_view(&dv->cam, pts, kp->npts, PREP_REFIND_MARGIN, &vr) == 0;
        if (vi == kp->view) vr = kp->r; /* where it was found, its own rectangle */
        double share = 1.0;
        if (vi != kp->view || vi == kp->chosen)
            share = select_visible_share(&dv->cam, &sd, pts, kp->npts, c->p->select_depth_tol);
        r->t_select += now_seconds() - t;
        t = now_seconds();
        if (vi == kp->chosen || (kp->chosen < 0 && vi == kp->view)) {
            select_track_offer(&kp->trk, vi, dv->azimuth, share, 1);
            if (share >= c->p->select_min_visible && (refound || vi == kp->view)) {
                if ((rc = prep_view_normals(c, vi, &px, e))) break;
                rc = prep_store_rect(c, &px, c->nrm, c->has_n, vi, kp->view, &vr, &vr, 0, kp->y_min,
                                     kp->y_max, e);
                kp->done = 1;
                kp->final_view = vi;
                if (kp->chosen < 0) r->sel_unsampled++;
                else r->sel_chosen++;
                r->t_cut += now_seconds() - t;
                continue;
            }
            log_verbose("prep: patch %zu (found in view %d) shows %.0f%% in its sampled view %d",
                        k, kp->view, 100 * share, vi);
        } else if (in_arc && refound) {
            const int prev = kp->trk.best;
            select_track_offer(&kp->trk, vi, dv->azimuth, share, 1);
            if (kp->trk.best != prev && !(rc = prep_view_normals(c, vi, &px, e)))
                rc = prep_pending_set(&pend[2 * k], &px, c->nrm, c->has_n, vi, &vr, share, e);
        }
        if (!rc && vi == kp->view && !(rc = prep_view_normals(c, vi, &px, e)))
            rc = prep_pending_set(&pend[2 * k + 1], &px, c->nrm, c->has_n, vi, &vr, 1.0, e);
        r->t_cut += now_seconds() - t;
    }
    return rc;
}

/* Pass 2: one sweep over the views, each read once (from the view cache where it holds them). A
 * patch is cut from the sampling graph's view when enough of it is visible there (select_view.h).
 * Otherwise, while the sweep goes on, it keeps a copy of its best in-arc candidate and of its
 * pixels in the view it was found in; after the sweep select_track_decide picks between them.
 * Patches without a sample are cut where they were found. */
static int prep_select_and_cut(prep_ctx *c, ldir_err *e)
{
    prep_report *r = c->r;
    const int nv = c->ds.nviews;
    unsigned char *need = ldir_calloc((size_t)nv, 1);
    prep_pending *pend = ldir_calloc(2 * (c->nkp ? c->nkp : 1), sizeof *pend); /* best, found */
    int rc = 0;
    if (!need || !pend) {
        ldir_free(need);
        ldir_free(pend);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
    }
    for (size_t k = 0; k < 2 * c->nkp; k++) pend[k].view = -1;
    for (size_t k = 0; k < c->nkp; k++) {
        kpatch *kp = &c->kp[k];
        select_track_init(&kp->trk, kp->chosen,
                          kp->chosen >= 0 ? c->ds.views[kp->chosen].azimuth : 0.0);
        need[kp->view] = 1;
        if (kp->chosen >= 0) need[kp->chosen] = 1;
        const int first = c->circle_first[kp->circle];
        if (c->p->select_min_visible > 0)
            for (int q = 0; q < c->ds.circles[kp->circle].dense; q++)
                if (prep_azimuth_in_arc(kp, c->ds.views[first + q].azimuth)) need[first + q] = 1;
    }
    c->pend = pend;
    const int nitems = prep_need_items(c, need);
    progress_begin(&c->pg, "prep 2/3 cut", nitems);
    rc = vpipe_run(nitems, sizeof(prep_px_slot), prep_px_work, prep_select_done, prep_px_clear, c,
                   &c->vo, e);
    progress_end(&c->pg);
    c->pend = NULL;
    for (size_t k = 0; k < c->nkp && !rc; k++) {
        kpatch *kp = &c->kp[k];
        if (kp->done) continue;
        kp->final_view = select_track_decide(&kp->trk, c->p->select_min_visible, kp->view, &kp->flags);
        const prep_pending *pd = &pend[2 * k];
        if (!(kp->flags & STORE_F_MOVED) || pd->view != kp->final_view) {
            pd = &pend[2 * k + 1]; /* the view it was found in */
            kp->flags = kp->chosen == kp->view ? 0 : STORE_F_FOUND;
            kp->final_view = kp->view;
        }
        LDIR_ASSERT(pd->view == kp->final_view);
        if (kp->flags & STORE_F_MOVED) r->sel_moved++;
        else if (kp->flags & STORE_F_FOUND) r->sel_found++;
        else r->sel_chosen++;
        rc = prep_pending_store(c, kp, pd, kp->flags, e);
        kp->done = 1;
    }
    for (size_t k = 0; k < 2 * c->nkp; k++) prep_pending_free(&pend[k]);
    ldir_free(pend);
    ldir_free(need);
    return rc;
}

static double prep_completeness(const prep_ctx *c)
{
    if (!c->dense.n) return 1.0;
    long hit = 0;
    for (size_t s = 0; s < c->dense.cap; s++)
        if (c->dense.keys[s] && merge_index_find(&c->cover, c->dense.keys[s]) >= 0) hit++;
    return (double)hit / (double)c->dense.n;
}

/* Pass 3, one view: its pixels whose voxel it saw best and nothing stored covers yet. */
static int prep_coverage_done(void *ctx, int item, void *slot, ldir_err *e)
{
    prep_ctx *c = ctx;
    prep_report *r = c->r;
    prep_px_slot *s = slot;
    const int vi = c->items[item];
    const dataset_pixels px = s->px;
    rect_list rl = {0};
    int rc = 0;
    progress_step(&c->pg, 1);
    prep_px_account(c, s);
    const double t = now_seconds();
    const size_t n = (size_t)px.w * px.h;
    uint8_t *mask = ldir_calloc(n, 1);
    if (!mask) return err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
    for (size_t k = 0; k < n; k++) {
        if (!px.valid[k]) continue;
        const float *q = px.pos + 3 * k;
        uint64_t key;
        if (merge_voxel_key(&c->dense, q[0], q[1], q[2], &key)) continue;
        const long sl = merge_index_find(&c->dense, key);
        if (sl >= 0 && c->dense.val[sl] == (uint32_t)vi + 1 && merge_index_find(&c->cover, key) < 0)
            mask[k] = 1;
    }
    if (!(rc = rect_cut(mask, px.w, px.h, 1, -1, &rl, e))) {
        for (int k = 0; k < rl.n && !rc; k++) {
            double y0, y1, ax, az, bx, bz;
            prep_rect_extent(&px, &rl.r[k], &y0, &y1, &ax, &az, &bx, &bz);
            (void)ax, (void)az, (void)bx, (void)bz; /* the lookup takes the pixels, not an edge */
            const long before = r->final_pixels;
            if ((rc = prep_view_normals(c, vi, &px, e))) break;
            rc = prep_store_rect(c, &px, c->nrm, c->has_n, vi, vi, &rl.r[k], &rl.r[k], STORE_F_COVERAGE,
                                 y0, y1, e);
            r->coverage_patches++;
            r->coverage_pixels += r->final_pixels - before;
        }
    }
    r->t_coverage += now_seconds() - t;
    rect_list_free(&rl);
    ldir_free(mask);
    return rc;
}

/* Pass 3 (beyond the thesis): dense voxels that no stored pixel represents get patches from the
 * view that saw them best (pass 1's score), every remaining pixel of them: rect_cut down to area 1.
 * Views in order: a view's new patches cover voxels that later views then leave alone. */
static int prep_coverage(prep_ctx *c, ldir_err *e)
{
    const int nv = c->ds.nviews;
    unsigned char *need = ldir_calloc((size_t)nv, 1);
    if (!need) return err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
    for (size_t s = 0; s < c->dense.cap; s++)
        if (c->dense.keys[s] && c->dense.val[s] && merge_index_find(&c->cover, c->dense.keys[s]) < 0)
            need[c->dense.val[s] - 1] = 1;
    const int nitems = prep_need_items(c, need);
    progress_begin(&c->pg, "prep 3/3 coverage", nitems);
    const int rc = vpipe_run(nitems, sizeof(prep_px_slot), prep_px_work, prep_coverage_done,
                             prep_px_clear, c, &c->vo, e);
    progress_end(&c->pg);
    ldir_free(need);
    return rc;
}

/* ---- lookup ---- */

/* The conservative table (lookup.h, lookup_set_add_points) from every stored patch's own points
 * and normals, coverage patches included: what the renderer draws is what the table must list. */
static int prep_lookup(prep_ctx *c, const char *path, ldir_err *e)
{
    prep_report *r = c->r;
    lookup_set L;
    lookup_set_init(&L, (uint32_t)c->nstored);
    lookup_patch *lps = ldir_malloc((c->nstored ? c->nstored : 1) * sizeof *lps);
    int order[SCENE_MAX_RIGS];
    int rc = 0;
    double sum_list = 0, ncells = 0;
    if (!lps) return err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
    for (int k = 0; k < c->ds.ncircles; k++) order[k] = k;
    for (int a = 1; a < c->ds.ncircles; a++) /* insertion sort by radius: at most 8 circles */
        for (int b = a; b > 0 && c->ds.circles[order[b]].radius < c->ds.circles[order[b - 1]].radius; b--) {
            int tmp = order[b];
            order[b] = order[b - 1];
            order[b - 1] = tmp;
        }
    for (int a = 0; a < c->ds.ncircles && !rc;) {
        const double R = c->ds.circles[order[a]].radius;
        int b = a;
        while (b < c->ds.ncircles && c->ds.circles[order[b]].radius == R) b++;
        /* circles of equal radius share one table (lookup.h wants radii strictly ascending) */
        size_t n = 0;
        for (size_t k = 0; k < c->nstored; k++)
            for (int q = a; q < b; q++)
                if (c->scircle[k] == order[q]) lps[n++] = c->slp[k];
        const lookup_opts o = {.radius = R, .r_in = r->walk_inner, .r_out = r->walk_outer,
                               .nr = (uint32_t)c->p->lookup_nr, .nth = (uint32_t)c->p->lookup_nth,
                               .has_cam_y = c->walk_has_y, .cam_y_lo = c->walk_ymin,
                               .cam_y_hi = c->walk_ymax};
        lookup_build_stats bs;
        if (!(rc = lookup_set_add_points(&L, lps, n, c->lpts, &o, &bs, e))) {
            r->lookup_bands += (long)bs.nband;
            r->lookup_omni += (long)bs.nomni;
            sum_list += bs.mean_list * bs.nband * o.nr * o.nth;
            ncells += (double)bs.nband * o.nr * o.nth;
        }
        a = b;
    }
    r->lookup_mean_list = ncells > 0 ? sum_list / ncells : 0.0;
    if (!rc) rc = lookup_write(&L, path, e);
    lookup_set_free(&L);
    ldir_free(lps);
    return rc;
}

static void prep_walk(prep_ctx *c)
{
    double rmax = 0;
    for (int k = 0; k < c->ds.ncircles; k++) rmax = fmax(rmax, c->ds.circles[k].radius);
    c->r->walk_inner = rmax;
    c->r->walk_outer = 1.5 * rmax; /* scene.h's defaults without `walk` */
    char path[2048];
    ldir_err e2 = {0};
    if (fs_join(path, sizeof path, c->ds.dir, DATASET_SCENE, &e2) || !fs_exists(path)) return;
    scene s;
    if (scene_load(path, &s, &e2)) {
        log_warn("prep: %s (walk annulus: defaults %g..%g m)", e2.msg, c->r->walk_inner,
                 c->r->walk_outer);
        return;
    }
    if (s.walk.outer > s.walk.inner && s.walk.inner >= 0) {
        c->r->walk_inner = s.walk.inner;
        c->r->walk_outer = s.walk.outer;
    }
    if (s.walk.has_y && s.walk.ymin <= s.walk.ymax) { /* the cameras' heights bound the lookup */
        c->walk_has_y = 1;
        c->walk_ymin = s.walk.ymin;
        c->walk_ymax = s.walk.ymax;
    }
    scene_free(&s);
}

/* ---- report ---- */

char *prep_report_json(const prep_report *r)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    if (!f) return NULL;
    const double dense = (double)r->bytes_dense, sparse = (double)r->bytes_sparse;
    fprintf(f, "{\n  \"views\": %d,\n  \"circles\": %d,\n  \"threads\": %d,\n", r->views,
            r->circles, r->threads);
    fprintf(f, "  \"cache\": {\"views\": %ld, \"bytes\": %lld, \"hits\": %ld},\n  \"counts\": {\n",
            r->cache_views, (long long)r->cache_bytes, r->cache_hits);
    fprintf(f, "    \"view_loads\": %ld,\n", r->view_loads);
    fprintf(f, "    \"dense_pixels\": %ld,\n    \"patches\": %ld,\n    \"rects\": %ld,\n"
               "    \"merge_dropped\": %ld,\n    \"merge_whole\": %ld,\n    \"merge_split\": %ld,\n"
               "    \"kept_rects\": %ld,\n    \"redundant_pixels\": %ld,\n    \"kept_pixels\": %ld,\n"
               "    \"bands\": %ld,\n    \"edges\": %ld,\n    \"skipped_edges\": %ld,\n"
               "    \"sample_views\": %ld,\n    \"cut_chosen\": %ld,\n    \"cut_moved\": %ld,\n"
               "    \"cut_found\": %ld,\n    \"cut_unsampled\": %ld,\n    \"thesis_patches\": %ld,\n"
               "    \"thesis_pixels\": %ld,\n    \"coverage_patches\": %ld,\n"
               "    \"coverage_pixels\": %ld,\n    \"final_patches\": %ld,\n    \"final_pixels\": %ld,\n"
               "    \"dense_voxels\": %ld,\n    \"lookup_bands\": %ld,\n    \"lookup_omni\": %ld,\n"
               "    \"lookup_mean_list\": %.3f\n  },\n",
            r->dense_pixels, r->patches, r->rects, r->merge_dropped, r->merge_whole, r->merge_split,
            r->kept_rects, r->px_redundant, r->px_kept, r->bands, r->edges, r->skipped_edges,
            r->sample_views, r->sel_chosen, r->sel_moved, r->sel_found, r->sel_unsampled,
            r->thesis_patches, r->thesis_pixels, r->coverage_patches, r->coverage_pixels,
            r->final_patches, r->final_pixels, r->dense_voxels, r->lookup_bands, r->lookup_omni,
            r->lookup_mean_list);
    fprintf(f, "  \"bytes\": {\n    \"store\": %lld,\n    \"lookup\": %lld,\n    \"dense\": %lld,\n"
               "    \"sparse\": %lld,\n    \"store_over_dense\": %.6f,\n    \"store_over_sparse\": %.6f,\n"
               "    \"adaptive_over_dense\": %.6f\n  },\n",
            (long long)r->bytes_store, (long long)r->bytes_lookup, (long long)r->bytes_dense,
            (long long)r->bytes_sparse, dense > 0 ? r->bytes_store / dense : 0.0,
            sparse > 0 ? r->bytes_store / sparse : 0.0,
            dense > 0 ? (r->bytes_store + r->bytes_lookup) / dense : 0.0);
    fprintf(f, "  \"voxel_m\": %.9g,\n  \"completeness_thesis\": %.6f,\n  \"completeness\": %.6f,\n"
               "  \"walk\": [%.9g, %.9g],\n  \"seconds\": {\n",
            r->voxel, r->completeness_thesis, r->completeness, r->walk_inner, r->walk_outer);
#define PREP_STAGE_JSON(name) fprintf(f, "    \"%s\": %.4f,\n", #name, r->t_##name);
    PREP_STAGES(PREP_STAGE_JSON)
#undef PREP_STAGE_JSON
    fprintf(f, "    \"total\": %.4f\n  }\n}\n", r->t_total);
    if (fclose(f) != 0) {
        free(buf);
        return NULL;
    }
    return buf;
}

static int64_t prep_file_size(const char *dir, const char *name)
{
    char path[2048];
    struct stat st;
    if (snprintf(path, sizeof path, "%s/%s", dir, name) >= (int)sizeof path) return -1;
    return stat(path, &st) == 0 ? (int64_t)st.st_size : -1;
}

/* Swap tmp in as dir/adaptive in one step (fs_swap_dir: an atomic exchange), so an earlier
 * adaptive/ is replaced whole or kept whole, never missing. */
static int prep_swap(const char *tmp, const char *dst, ldir_err *e)
{
    return fs_swap_dir(tmp, dst, e);
}

int prep_run(const char *dataset_dir, const prep_params *p, const char *debug_dir, prep_report *r,
             ldir_err *e)
{
    return prep_run_ex(dataset_dir, p, debug_dir, NULL, r, e);
}

/* Between two stages: a signal stops the run here, so the temporary folder is removed and the
 * old adaptive/ stays; "commit" is the last chance, just before the swap (prep_opts). */
static int prep_checkpoint(const prep_opts *o, const char *name, const char *dataset_dir, ldir_err *e)
{
    if (o->on_checkpoint) o->on_checkpoint(name, o->checkpoint_arg);
    if (!interrupt_pending()) return 0;
    return err_set(e, LDIR_EINTERRUPTED, dataset_dir, 0, "interrupted before %s: adaptive/ is unchanged",
                   name);
}

int prep_run_ex(const char *dataset_dir, const prep_params *p, const char *debug_dir,
                const prep_opts *o, prep_report *r, ldir_err *e)
{
    static const prep_opts defaults = {0};
    if (!o) o = &defaults;
    memset(r, 0, sizeof *r);
    const double t0 = now_seconds();
    prep_ctx c = {.p = p, .debug = debug_dir, .r = r, .nrm_view = -1};
    if (o->threads < 0 || o->threads > PREP_MAX_THREADS)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "prep: %d threads is not in 1..%d", o->threads,
                       PREP_MAX_THREADS);
    if (o->cache_mb > PREP_MAX_CACHE_MB)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "prep: a view cache of %d MB is more than %d MB",
                       o->cache_mb, PREP_MAX_CACHE_MB);
    c.vo = (vpipe_opts){.threads = o->threads ? o->threads : 1, .interrupt_what = dataset_dir};
    r->threads = c.vo.threads;
    const size_t cache_bytes = o->cache_mb < 0 ? 0
                               : (size_t)(o->cache_mb ? o->cache_mb : PREP_CACHE_MB) << 20;
    char tmp[2048] = "", dst[2048], path[2048];
    int *vw = NULL, *vh = NULL;
    char *json = NULL;
    int rc = params_validate(p, "prep", e);
    if (rc) return rc;
    if ((rc = dataset_open(dataset_dir, &c.ds, e))) return rc;
    if (c.ds.views_only) {
        rc = err_set(e, LDIR_EFORMAT, dataset_dir, 0,
                     "imported for the view-based modes only (its views are off their sampling "
                     "circles, views.txt 'views-only'): adaptive sampling needs a turntable");
        goto done;
    }
    r->views = c.ds.nviews;
    r->circles = c.ds.ncircles;
    if (debug_dir && (rc = fs_mkdirs(debug_dir, e))) goto done;
    if (snprintf(dst, sizeof dst, "%s/%s", c.ds.dir, PREP_DIR) >= (int)sizeof dst ||
        snprintf(tmp, sizeof tmp, "%s/.%s.tmp%ld", c.ds.dir, PREP_DIR, (long)getpid()) >= (int)sizeof tmp) {
        tmp[0] = 0;
        rc = err_set(e, LDIR_EUSAGE, dataset_dir, 0, "path too long");
        goto done;
    }
    fs_remove_tree(tmp);
    if ((rc = fs_mkdirs(tmp, e))) goto done;
    /* the voxel is the pixel footprint at the sampling circle, 3.2.4's "sampling resolution";
     * the finest circle sets it for every circle (one grid for completeness) */
    c.circle_first = ldir_calloc((size_t)c.ds.ncircles, sizeof *c.circle_first);
    c.items = ldir_malloc((size_t)c.ds.nviews * sizeof *c.items);
    vw = ldir_malloc((size_t)c.ds.nviews * sizeof *vw);
    vh = ldir_malloc((size_t)c.ds.nviews * sizeof *vh);
    if (!c.circle_first || !c.items || !vw || !vh) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
        goto done;
    }
    double voxel = 1e300;
    for (int v = c.ds.nviews - 1; v >= 0; v--) {
        const dataset_view *dv = &c.ds.views[v];
        c.circle_first[dv->circle] = v;
        vw[v] = dv->cam.w;
        vh[v] = dv->cam.h;
        voxel = fmin(voxel, c.ds.circles[dv->circle].radius / dv->cam.fx);
    }
    c.voxel = r->voxel = voxel * p->merge_voxel_scale;
    if ((rc = merge_index_init(&c.held, c.voxel, e)) || (rc = merge_index_init(&c.dense, c.voxel, e)) ||
        (rc = merge_index_init(&c.cover, c.voxel, e)) ||
        (rc = vcache_init(&c.vc, c.ds.nviews, cache_bytes, e)))
        goto done;
    prep_walk(&c);

    progress_begin(&c.pg, "prep 1/3 views", c.ds.nviews);
    rc = vpipe_run(c.ds.nviews, sizeof(prep_p1_slot), prep_p1_work, prep_p1_done, prep_p1_clear, &c,
                   &c.vo, e);
    progress_end(&c.pg);
    if (rc) goto done;
    r->cache_views = c.vc.kept;
    r->cache_bytes = (int64_t)c.vc.bytes;
    r->dense_voxels = (long)c.dense.n;
    if ((rc = prep_checkpoint(o, "graph", dataset_dir, e))) goto done;
    for (int k = 0; k < c.ds.ncircles && !rc; k++) rc = prep_graph_circle(&c, k, e);
    if (rc) goto done;
    for (size_t k = 0; k < c.nkp; k++) r->empty_arcs += !c.kp[k].has_arc;

    if ((rc = prep_checkpoint(o, "select", dataset_dir, e))) goto done;
    if ((rc = fs_join(path, sizeof path, tmp, STORE_FILE, e)) ||
        (rc = store_writer_open(&c.sw, path, (uint32_t)c.ds.nviews, vw, vh, e)))
        goto done;
    c.sw_open = 1;
    if ((rc = prep_select_and_cut(&c, e))) goto done;
    r->thesis_patches = (long)c.nstored;
    r->thesis_pixels = r->final_pixels;
    r->completeness_thesis = prep_completeness(&c);
    if (p->coverage_pass && (rc = prep_coverage(&c, e))) goto done;
    r->completeness = prep_completeness(&c);
    r->final_patches = (long)c.nstored;
    if ((rc = prep_checkpoint(o, "write", dataset_dir, e))) goto done;
    double t = now_seconds();
    c.sw_open = 0;
    if ((rc = store_writer_close(&c.sw, e))) goto done;
    r->t_write += now_seconds() - t;
    if ((rc = prep_checkpoint(o, "lookup", dataset_dir, e))) goto done;
    t = now_seconds();
    if ((rc = fs_join(path, sizeof path, tmp, PREP_LOOKUP, e)) || (rc = prep_lookup(&c, path, e)))
        goto done;
    r->t_lookup += now_seconds() - t;
    r->bytes_store = prep_file_size(tmp, STORE_FILE);
    r->bytes_lookup = prep_file_size(tmp, PREP_LOOKUP);
    r->bytes_dense = dataset_bytes(&c.ds, 0);
    r->bytes_sparse = dataset_bytes(&c.ds, 1);
    r->t_total = now_seconds() - t0;
    json = prep_report_json(r);
    if (!json) {
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory for the report");
        goto done;
    }
    if ((rc = fs_join(path, sizeof path, tmp, PREP_REPORT, e)) ||
        (rc = fs_write_atomic(path, json, strlen(json), e)))
        goto done;
    {
        uint64_t fp;
        char src[64];
        if ((rc = dataset_fingerprint(&c.ds, &fp, e))) goto done;
        const int ns = snprintf(src, sizeof src, "%s 1 %016llx\n", PREP_SOURCE_MAGIC, (unsigned long long)fp);
        if ((rc = fs_join(path, sizeof path, tmp, PREP_SOURCE, e)) ||
            (rc = fs_write_atomic(path, src, (size_t)ns, e)))
            goto done;
    }
    if ((rc = prep_checkpoint(o, "commit", dataset_dir, e)) || (rc = prep_swap(tmp, dst, e))) goto done;
    tmp[0] = 0;
done:
    if (c.sw_open) store_writer_abort(&c.sw);
    if (tmp[0]) fs_remove_tree(tmp);
    free(json);
    ldir_free(vw);
    ldir_free(vh);
    ldir_free(c.circle_first);
    ldir_free(c.items);
    vcache_free(&c.vc);
    ldir_free(c.kp);
    ldir_free(c.pts);
    ldir_free(c.slp);
    ldir_free(c.lpts);
    ldir_free(c.nrm);
    ldir_free(c.has_n);
    ldir_free(c.scircle);
    merge_index_free(&c.held);
    merge_index_free(&c.dense);
    merge_index_free(&c.cover);
    dataset_close(&c.ds);
    return rc;
}
