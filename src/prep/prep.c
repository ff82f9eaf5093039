/* prep.c: the adaptive sampling driver and its passes (prep.h has them; docs/prep-pipeline.md the
 * why). prep_cut.c cuts and stores, prep_lut.c builds the lookup table, prep_debug.c draws,
 * prep_report.c reports; prep_int.h is what they share. */
#include "prep/prep.h"

#include "prep/prep_int.h"
#include "data/prep_source.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int prep_grow(void **a, size_t *cap, size_t need, size_t elem, ldir_err *e)
{
    if (ldir_grow(a, cap, need, elem, 64)) return err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
    return 0;
}

prep_view prep_view_of(const dataset_view *dv, const dataset_pixels *px)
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
        if (voxset_key(&c->dense, q[0], q[1], q[2], &key)) continue;
        if (voxset_put(&c->dense, key, &slotk, e) < 0) { rc = e->code; goto done; }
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
        if (c->dense.keys[s] && voxset_find(&c->cover, c->dense.keys[s]) >= 0) hit++;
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
        if (voxset_key(&c->dense, q[0], q[1], q[2], &key)) continue;
        const long sl = voxset_find(&c->dense, key);
        if (sl >= 0 && c->dense.val[sl] == (uint32_t)vi + 1 && voxset_find(&c->cover, key) < 0)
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
        if (c->dense.keys[s] && c->dense.val[s] && voxset_find(&c->cover, c->dense.keys[s]) < 0)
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

/* ---- report ---- */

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
    if ((rc = voxset_init(&c.held, c.voxel, e)) || (rc = voxset_init(&c.dense, c.voxel, e)) ||
        (rc = voxset_init(&c.cover, c.voxel, e)) ||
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
    if ((rc = prep_source_write(tmp, &c.ds, e))) goto done;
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
    voxset_free(&c.held);
    voxset_free(&c.dense);
    voxset_free(&c.cover);
    dataset_close(&c.ds);
    return rc;
}
