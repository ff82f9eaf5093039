/* frame.c: per-frame driver (frame.h): selection, the deterministic LDI schedule, view cache,
 * LDI (re)generation and warping (thesis 3.4.1-3.4.3). */
#include "render/frame.h"

#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "core/log.h"
#include "core/vmath.h"
#include "render/select.h"

int frame_camera(const frame_renderer *r, long k, cam *c, ldir_err *e)
{
    return path_camera(r->path, k, r->o.w, r->o.h, c, e);
}

/* wide: adaptive mode, the set of an LDI built at c (frame.h step 2); else c's own set. */
static int frame_refs_sel(frame_renderer *r, const cam *c, int wide, frame_ref *refs, int cap,
                          int *n, adaptive_cover *cov, ldir_err *e)
{
    if (r->o.mode == FRAME_ADAPTIVE) {
        /* thesis 3.4.1: the lookup table's patches, culled to the LDI camera's frustum */
        uint32_t m;
        double wd = wide && r->o.regen_angle_deg > 0.0 ? r->o.regen_angle_deg : 0.0;
        double wr = wide && r->o.regen_angle_deg > 0.0 ? r->o.regen_dist_ratio : 1.0;
        if (adaptive_select_cover(r->ad, c, r->o.guard, wd, wr, r->pids, r->ad->st.npatch, &m,
                                  &r->ad_last, cov, e))
            return e ? e->code : 1;
        if (m > (uint32_t)cap) return err_set(e, LDIR_ERANGE, NULL, 0, "%u references, at most %d", m, cap);
        for (uint32_t i = 0; i < m; i++) {
            const store_entry *en = &r->ad->st.index[r->pids[i]];
            refs[i] = (frame_ref){.view = (int)en->view, .x0 = (int)en->x0, .y0 = (int)en->y0,
                                  .x1 = (int)en->x1, .y1 = (int)en->y1, .patch = (int)r->pids[i]};
        }
        *n = (int)m;
        return 0;
    }
    int *ids = ldir_malloc(SELECT_MAX * sizeof *ids);
    if (!ids) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory selecting references");
    int m = 0;
    int set = r->o.mode == FRAME_DENSE ? SELECT_DENSE : SELECT_SPARSE;
    int rc = select_refs(r->ds, set, c, r->o.window_deg, ids, SELECT_MAX, &m, e);
    if (!rc && m > cap) rc = err_set(e, LDIR_ERANGE, NULL, 0, "%d references, at most %d", m, cap);
    /* Baseline modes use whole views. */
    for (int i = 0; !rc && i < m; i++) refs[i] = (frame_ref){.view = ids[i], .patch = -1};
    ldir_free(ids);
    if (!rc) *n = m;
    return rc;
}

int frame_refs(frame_renderer *r, const cam *c, frame_ref *refs, int cap, int *n, ldir_err *e)
{
    return frame_refs_sel(r, c, 0, refs, cap, n, NULL, e);
}

/* The selection of frame k (wide as in frame_refs_sel), through the memo: copied into
 * refs[r->maxrefs], *n of them; *as (may be NULL) gets the adaptive stats. One frame's sets are
 * asked for up to three times per run (frame_run_start's candidates and checks, frame_key, the
 * build), each lookup costs a selection, so this keeps the scan at about one selection per frame
 * and one wide selection per run; the sets, hence the schedule and the pixels, are unchanged. */
static int frame_sel(frame_renderer *r, long k, int wide, frame_ref *refs, int *n, adaptive_stats *as,
                     adaptive_cover *cov, ldir_err *e)
{
    const int want_cov = wide && r->o.mode == FRAME_ADAPTIVE;
    frame_memo *m = NULL, *old = &r->memo[0];
    for (int i = 0; i < FRAME_MEMO && !m; i++) {
        if (r->memo[i].k == k && r->memo[i].wide == wide) m = &r->memo[i];
        else if (r->memo[i].stamp < old->stamp) old = &r->memo[i];
    }
    if (!m) {
        cam c;
        int got;
        m = old;
        m->k = -1;
        if (frame_camera(r, k, &c, e)) return e ? e->code : 1;
        if (frame_refs_sel(r, &c, wide, refs, r->maxrefs, &got, want_cov ? &m->cov : NULL, e))
            return e ? e->code : 1;
        if (got > m->cap) {
            frame_ref *g = ldir_malloc((size_t)got * sizeof *g);
            if (!g) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory remembering a selection");
            ldir_free(m->refs);
            m->refs = g;
            m->cap = got;
        }
        if (got) memcpy(m->refs, refs, (size_t)got * sizeof *refs);
        m->k = k;
        m->wide = wide;
        m->n = got;
        m->as = r->ad_last;
    } else if (m->n) {
        memcpy(refs, m->refs, (size_t)m->n * sizeof *refs);
    }
    m->stamp = ++r->memo_clock;
    *n = m->n;
    if (as) *as = m->as;
    if (cov && want_cov) return adaptive_cover_copy(cov, &m->cov, e);
    return 0;
}

static double frame_angle_deg(v3 a, v3 b)
{
    double la = v3_len(a), lb = v3_len(b);
    if (la == 0.0 || lb == 0.0) return 0.0;
    double c = v3_dot(a, b) / (la * lb);
    if (c > 1.0) c = 1.0;
    if (c < -1.0) c = -1.0;
    return acos(c) * 180.0 / LDIR_PI;
}

static double frame_ratio(double a, double b)
{
    if (a <= 0.0 || b <= 0.0) return a == b ? 1.0 : INFINITY;
    return a > b ? a / b : b / a;
}

int frame_moved(const frame_opts *o, v3 centre, const cam *a, const cam *b)
{
    if (o->regen_angle_deg < 0.0) return 1;
    v3 pa = v3_sub(cam_center(a), centre), pb = v3_sub(cam_center(b), centre);
    if (frame_angle_deg(pa, pb) > o->regen_angle_deg) return 1;
    if (frame_ratio(v3_len(pa), v3_len(pb)) > o->regen_dist_ratio) return 1;
    /* optical axes: camera +z in world = third row of w2c's rotation */
    v3 za = v3_make(a->w2c.m[2][0], a->w2c.m[2][1], a->w2c.m[2][2]);
    v3 zb = v3_make(b->w2c.m[2][0], b->w2c.m[2][1], b->w2c.m[2][2]);
    if (frame_angle_deg(za, zb) > o->regen_angle_deg) return 1;
    if (frame_ratio(a->fx, b->fx) > o->regen_dist_ratio) return 1;
    return 0;
}

static int frame_refs_equal(const frame_ref *a, int na, const frame_ref *b, int nb)
{
    if (na != nb) return 0;
    for (int i = 0; i < na; i++)
        if (a[i].view != b[i].view || a[i].x0 != b[i].x0 || a[i].y0 != b[i].y0 ||
            a[i].x1 != b[i].x1 || a[i].y1 != b[i].y1 || a[i].patch != b[i].patch)
            return 0;
    return 1;
}

static v3 frame_centre(const frame_renderer *r, const cam *c)
{
    int ci = select_circle(r->ds, c);
    return v3_make(0.0, ci >= 0 ? r->ds->circles[ci].height : 0.0, 0.0);
}

/* Does the LDI of key camera kc (reference set W, nw of them; adaptive: its cover) draw frame i
 * (camera c)? Baseline modes: i's references are W; adaptive: a subset (frame.h), decided from the
 * cover (adaptive_covers: the same answer as selecting i's set and comparing, without the
 * selection). *yes = the answer. */
static int frame_covers(frame_renderer *r, const cam *kc, const frame_ref *W, int nw,
                        const adaptive_cover *cov, long i, const cam *c, int *yes, ldir_err *e)
{
    *yes = 0;
    if (frame_moved(&r->o, frame_centre(r, kc), kc, c)) return 0;
    if (r->o.mode == FRAME_ADAPTIVE) return adaptive_covers(r->ad, cov, c, r->o.guard, yes, e);
    int n;
    if (frame_sel(r, i, 0, r->tmp_refs, &n, NULL, NULL, e)) return e ? e->code : 1;
    *yes = frame_refs_equal(r->tmp_refs, n, W, nw);
    return 0;
}

/* Is camera c on the pixel grid of a view the mode draws from (cam_same_grid: the sparse set for
 * sparse and splat, every view for dense and adaptive, whose patches are cut from any view)? Such
 * a frame is a key of its own (frame.h step 2): its LDI camera is then the view's, whose pixels
 * land on LDI pixel centres and come back unresampled (ldi.h, "Exact inputs"). */
static int frame_on_view(const frame_renderer *r, const cam *c)
{
    if (r->o.mode == FRAME_MESH) return 0;
    int sparse_only = r->o.mode == FRAME_SPARSE || r->o.mode == FRAME_SPLAT;
    for (int v = 0; v < r->ds->nviews; v++)
        if ((!sparse_only || r->ds->views[v].sparse) && cam_same_grid(&r->ds->views[v].cam, c)) return 1;
    return 0;
}

/* Start a run at frame s (frame.h step 2): its key is the last frame m in s..s +
 * FRAME_LOOKAHEAD_MAX such that the LDI at m's camera draws every frame s..m; frames s..m are then
 * assigned (scan_j = m). Looking ahead
 * centres the key in its run, so a run spans up to twice the thresholds while every frame stays
 * within them of its LDI camera: at 3 degrees a frame and 5 degrees, runs of 3 frames instead of 2.
 * Only cameras and selections are computed here. */
static int frame_run_start(frame_renderer *r, long s, ldir_err *e)
{
    long m = s;
    cam cm; /* the key's camera */
    if (frame_camera(r, s, &cm, e)) return e ? e->code : 1;
    int look = r->o.regen_angle_deg >= 0.0 && !frame_on_view(r, &cm); /* a view frame is its run's key */
    for (long j = s + 1; j < r->path->nframes && j - s <= FRAME_LOOKAHEAD_MAX && look; j++) {
        cam cj, ci;
        if (frame_camera(r, j, &cj, e)) return e ? e->code : 1;
        const int view = frame_on_view(r, &cj); /* if it fits, the key; else it starts a run */
        int ok = 1;
        for (long i = s; i <= j && ok; i++) { /* cameras first: cheap */
            if (frame_camera(r, i, &ci, e)) return e ? e->code : 1;
            ok = !frame_moved(&r->o, frame_centre(r, &cj), &cj, &ci);
        }
        if (!ok) break;
        int nw;
        if (frame_sel(r, j, 1, r->cand_refs, &nw, NULL, &r->cand_cov, e)) return e ? e->code : 1;
        for (long i = s; i <= j && ok; i++) {
            if (frame_camera(r, i, &ci, e)) return e ? e->code : 1;
            if (frame_covers(r, &cj, r->cand_refs, nw, &r->cand_cov, i, &ci, &ok, e)) return e ? e->code : 1;
        }
        if (!ok) break;
        m = j;
        cm = cj;
        if (view) break;
    }
    /* the key's set (the last candidate's, usually still in the memo) */
    if (frame_sel(r, m, 1, r->scan_refs, &r->scan_n, NULL, &r->scan_cov, e)) return e ? e->code : 1;
    r->scan_cam = cm;
    r->run_s = s;
    r->scan_key = m;
    r->scan_key_view = frame_on_view(r, &cm);
    r->scan_j = m;
    return 0;
}

int frame_key(frame_renderer *r, long k, long *key, ldir_err *e)
{
    if (k < 0 || k >= r->path->nframes)
        return err_set(e, LDIR_ERANGE, r->path->path, 0, "frame %ld outside 0..%ld", k,
                       r->path->nframes - 1);
    /* Restart the scan when asked for a frame before the current run: the result is the same
     * either way. */
    if (r->scan_j < 0 || k < r->run_s)
        if (frame_run_start(r, 0, e)) return e ? e->code : 1;
    while (r->scan_j < k) {
        long j = r->scan_j + 1;
        cam c;
        int yes;
        if (frame_camera(r, j, &c, e)) return e ? e->code : 1;
        if (frame_covers(r, &r->scan_cam, r->scan_refs, r->scan_n, &r->scan_cov, j, &c, &yes, e))
            return e ? e->code : 1;
        /* a view frame is a key of its own: the frames after it start the next run, whose
         * key lies among them again (frame_run_start) */
        if (yes && !frame_on_view(r, &c) && !r->scan_key_view) {
            r->scan_j = j;
        } else if (frame_run_start(r, j, e)) {
            return e ? e->code : 1;
        }
    }
    *key = r->scan_key;
    return 0;
}

static int frame_build(frame_renderer *r, long key, frame_stats *st, ldir_err *e)
{
    double t0 = now_seconds();
    cam kc, lc;
    int n;
    adaptive_stats as;
    if (frame_camera(r, key, &kc, e)) return e ? e->code : 1;
    if (frame_sel(r, key, 1, r->tmp_refs, &n, &as, NULL, e)) return e ? e->code : 1;
    if (r->o.mode == FRAME_ADAPTIVE) {
        st->listed = as.listed;
        st->culled = as.culled;
    }
    double t1 = now_seconds();
    /* the renderer's own arrays (n <= maxrefs): every entry used below is assigned first */
    ldi_view *views = r->bviews;
    cam *pcams = r->bpcams;
    int rc = 0;
    cache_epoch(&r->cache); /* this reference set stays resident until the LDI is built */
    for (int i = 0; i < n && !rc; i++) {
        const frame_ref *f = &r->tmp_refs[i];
        const cam *vc = &r->ds->views[f->view].cam;
        if (f->patch < 0) {
            const dataset_pixels *px = NULL;
            if ((rc = cache_view(&r->cache, r->ds, f->view, &px, &st->loaded, e))) break;
            views[i] = (ldi_view){.c = vc, .rgb = px->rgb, .depth = px->depth, .valid = px->valid,
                                  .x0 = f->x0, .y0 = f->y0, .x1 = f->x1, .y1 = f->y1,
                                  .normal = r->o.mode == FRAME_SPLAT ? px->nrm : NULL,
                                  .src_id = (uint32_t)f->view + 1, .src_w = vc->w, .src_h = vc->h};
            continue;
        }
        const store_patch *p = NULL;
        if ((rc = cache_patch(&r->cache, &r->ad->st, (uint32_t)f->patch, &p, &st->loaded, e))) break;
        /* The patch as a depth image of its own: patch pixel (a, b) is view pixel (x0 + a, y0 + b),
         * so its camera is the view's with the principal point moved by (-x0, -y0) (eq. 3.4). */
        pcams[i] = *vc;
        pcams[i].w = p->w;
        pcams[i].h = p->h;
        pcams[i].cx -= p->x0;
        pcams[i].cy -= p->y0;
        /* patches chosen from one view overlap: a view pixel in several lands once (ldi.h,
         * "Shared pixels") */
        views[i] = (ldi_view){.c = &pcams[i], .rgb = p->rgb, .depth = p->depth, .valid = p->valid,
                              .normal = p->normal, .src_id = (uint32_t)f->view + 1, .src_x0 = p->x0,
                              .src_y0 = p->y0, .src_w = vc->w, .src_h = vc->h};
        /* the patch's back-face bound, computed once per load (cache.h): a patch stays cached
         * across builds. Its surface data the build computes for the few pixels that need it
         * (cache.h: not cached). */
        if (r->cull && views[i].normal)
            if ((rc = cache_patch_cone(&r->cache, (uint32_t)f->patch, &views[i], &views[i].cone, e))) break;
    }
    double t2 = now_seconds();
    if (!rc) {
        int g = r->o.guard;
        rc = g > 0 ? ldi_cam_guard(&kc, g, &lc, e) : (lc = kc, 0);
    }
    ldi_opts lo = r->o.ldi;
    lo.cull_back = r->cull;
    /* the colour gradients only serve the blend kernel (splat draws with its own) */
    lo.color_grad = r->grad && r->recon == RECON_BLEND && r->o.mode != FRAME_SPLAT;
    lo.edge_cover = r->edge;
    lo.centre_colour = r->centre;
    lo.eye[0] = kc.c2w.m[0][3]; /* the key camera's centre */
    lo.eye[1] = kc.c2w.m[1][3];
    lo.eye[2] = kc.c2w.m[2][3];
    if (!rc) rc = ldi_build(&r->L, &lc, views, n, &lo, e);
    double t3 = now_seconds();
    r->ldi_key = rc ? -1 : key;
    r->ldi_nrefs = rc ? 0 : n;
    st->ms_select += (t1 - t0) * 1e3;
    st->ms_load += (t2 - t1) * 1e3;
    st->ms_ldi += (t3 - t2) * 1e3;
    return rc;
}

/* Holes and the covered pixels' bounding box in one pass: every covered pixel lies in the box,
 * so the holes inside it are its area minus the covered count. span (may be NULL: every pixel):
 * the warp's row spans (warp.h) from before the crack fill; every pixel covered after the fill lies
 * in its row's crack_rows_reach (crack.h), so the rest of each row is not read. */
static void frame_count(const frame_renderer *r, const warp_out *f, const int32_t *span, frame_stats *st)
{
    int i0 = f->w, i1 = -1, j0 = f->h, j1 = -1;
    size_t covered = 0;
    for (int j = 0; j < f->h; j++) {
        int x0, x1;
        crack_rows_reach(span, f->w, f->h, j, &x0, &x1);
        const float *a = f->a + (size_t)j * (size_t)f->w;
        int lo = -1, hi = -1;
        size_t c = 0;
        for (int i = x0; i < x1; i++)
            if (a[i] > 0.0f) {
                if (lo < 0) lo = i;
                hi = i;
                c++;
            }
        if (!c) continue;
        covered += c;
        if (lo < i0) i0 = lo;
        if (hi > i1) i1 = hi;
        if (j < j0) j0 = j;
        j1 = j;
    }
    st->holes = (size_t)f->w * (size_t)f->h - covered;
    st->holes_bbox = covered ? (size_t)(i1 - i0 + 1) * (size_t)(j1 - j0 + 1) - covered : 0;
    size_t used = r->L.stats.pixels_used; /* counted by ldi_build: no pass over the LDI a frame */
    st->samples = r->L.n;
    st->layers_max = r->L.stats.max_layers_seen;
    st->layers_mean = used ? (double)r->L.n / (double)used : 0.0;
}

/* FRAME_MESH (frame.h): the frame's own proximal views through the mesh renderer. */
static int frame_render_mesh(frame_renderer *r, long k, warp_out *f, frame_stats *st, double t0,
                             ldir_err *e)
{
    cam c;
    int n, rc = 0;
    if (k < 0 || k >= r->path->nframes)
        return err_set(e, LDIR_ERANGE, r->path->path, 0, "frame %ld outside 0..%ld", k,
                       r->path->nframes - 1);
    if (frame_camera(r, k, &c, e)) return e ? e->code : 1;
    if (frame_refs(r, &c, r->tmp_refs, r->maxrefs, &n, e)) return e ? e->code : 1;
    if (n > MESHMODE_MAX_VIEWS) n = MESHMODE_MAX_VIEWS; /* the nearest are first only by id: rare */
    const dataset_pixels *px[MESHMODE_MAX_VIEWS];
    const cam *cams[MESHMODE_MAX_VIEWS];
    int ids[MESHMODE_MAX_VIEWS];
    double t1 = now_seconds();
    cache_epoch(&r->cache);
    for (int i = 0; i < n && !rc; i++) {
        ids[i] = r->tmp_refs[i].view;
        cams[i] = &r->ds->views[ids[i]].cam;
        rc = cache_view(&r->cache, r->ds, ids[i], &px[i], &st->loaded, e);
    }
    if (rc) return rc;
    double t2 = now_seconds();
    if ((rc = meshmode_render(r->mesh, px, cams, ids, n, &c, f, e))) return rc;
    double t3 = now_seconds();
    st->ms_select = (t1 - t0) * 1e3;
    st->ms_load = (t2 - t1) * 1e3;
    st->ms_warp = (t3 - t2) * 1e3;
    st->regenerated = 1;
    st->key = k;
    st->refs = n;
    st->cache_bytes = r->cache.bytes;
    size_t holes = 0;
    for (size_t p = 0; p < (size_t)f->w * (size_t)f->h; p++) holes += !(f->a[p] > 0.0f);
    st->holes = holes;
    st->ms_total = (now_seconds() - t0) * 1e3;
    return 0;
}

int frame_render(frame_renderer *r, long k, warp_out *f, frame_stats *stp, ldir_err *e)
{
    frame_stats st0, *st = stp ? stp : &st0;
    memset(st, 0, sizeof *st);
    if (!f || f->w != r->w || f->h != r->h)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "frame_render: output frame is not %dx%d", r->w, r->h);
    double t0 = now_seconds();
    long key;
    cam c;
    if (r->o.mode == FRAME_MESH) return frame_render_mesh(r, k, f, st, t0, e);
    if (r->o.mode == FRAME_ADAPTIVE) st->store_patches = r->ad->st.npatch;
    if (frame_key(r, k, &key, e)) return e ? e->code : 1;
    if (frame_camera(r, k, &c, e)) return e ? e->code : 1;
    st->ms_select = (now_seconds() - t0) * 1e3;
    if (key != r->ldi_key) {
        if (frame_build(r, key, st, e)) return e ? e->code : 1;
        st->regenerated = 1;
    }
    double t1 = now_seconds();
    int rc;
    if (r->o.mode == FRAME_SPLAT) {
        if ((rc = splat_lut_update(&r->lut, &r->L, &c, e)) ||
            (rc = warp_frame_splat(&r->L, &r->lut, &c, f, e)))
            return rc;
    } else if (r->recon == RECON_POINTS) {
        if ((rc = warp_frame(&r->L, &c, f, NULL, e))) return rc;
    } else if ((rc = warp_frame_recon_buf(&r->L, &c, r->recon, f, &r->rb, e))) {
        return rc;
    }
    /* the blend kernel's row spans (recon.h): the fill and the count skip the empty part of rows */
    const int32_t *span = r->o.mode != FRAME_SPLAT && r->recon == RECON_BLEND && r->rb.span_h == f->h
                              ? r->rb.span : NULL;
    if (r->fill) {
        crack_stats cs;
        crack_fill_rows(f, &r->crack, 0, span, &cs);
        st->filled = cs.filled;
        st->replaced = cs.replaced;
    }
    double t2 = now_seconds();
    st->ms_warp = (t2 - t1) * 1e3; /* the crack fill counts as part of the warp */
    st->key = key;
    st->refs = r->ldi_nrefs;
    st->cache_bytes = r->cache.bytes;
    frame_count(r, f, span, st);
    st->ms_total = (now_seconds() - t0) * 1e3;
    return 0;
}

void frame_free(frame_renderer *r)
{
    if (!r) return;
    cache_free(&r->cache);
    ldir_free(r->scan_refs);
    ldir_free(r->tmp_refs);
    ldir_free(r->cand_refs);
    ldir_free(r->bviews);
    ldir_free(r->bpcams);
    ldir_free(r->pids);
    for (int i = 0; i < FRAME_MEMO; i++) {
        ldir_free(r->memo[i].refs);
        adaptive_cover_free(&r->memo[i].cov);
    }
    adaptive_cover_free(&r->scan_cov);
    adaptive_cover_free(&r->cand_cov);
    adaptive_close(&r->own_ad);
    if (r->mesh) meshmode_destroy(r->mesh);
    splat_lut_free(&r->lut);
    ldi_free(&r->L);
    crack_buf_free(&r->crack);
    recon_buf_free(&r->rb);
    memset(r, 0, sizeof *r);
}

int frame_init(frame_renderer *r, const dataset *ds, const campath *p, const frame_opts *o,
               ldir_err *e)
{
    memset(r, 0, sizeof *r);
    if (!ds || !p || !o) return err_set(e, LDIR_EUSAGE, NULL, 0, "frame_init: NULL argument");
    r->o = *o;
    if (o->mode < 0 || o->mode >= FRAME_NMODES)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "frame_init: unknown mode %d", o->mode);
    if (r->o.window_deg == 0.0) r->o.window_deg = SELECT_WINDOW_DEG;
    if (!(r->o.window_deg > 0.0 && r->o.window_deg <= 180.0))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "window must be in (0, 180] degrees");
    if (r->o.regen_angle_deg == 0.0) r->o.regen_angle_deg = FRAME_REGEN_ANGLE_DEG;
    if (r->o.regen_dist_ratio == 0.0) r->o.regen_dist_ratio = FRAME_REGEN_DIST_RATIO;
    if (!(r->o.regen_dist_ratio >= 1.0) || isnan(r->o.regen_angle_deg))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "bad regeneration thresholds");
    if (o->recon < 0 || o->recon > RECON_NMODES)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "frame_init: unknown reconstruction %d", o->recon);
    r->recon = o->recon ? o->recon - 1 : o->mode == FRAME_ADAPTIVE ? RECON_BLEND : RECON_POINTS;
    /* the switches whose default is the mode's: on for adaptive, off for the baselines; the
     * centre-ray colour is off by default in every mode (docs/decisions.md) */
    const int sw_in[5] = {o->cull, o->fill, o->grad, o->edge, o->centre};
    static const char *const sw_name[5] = {"cull", "fill", "grad", "edge", "centre"};
    int *sw_out[5] = {&r->cull, &r->fill, &r->grad, &r->edge, &r->centre};
    for (int i = 0; i < 5; i++) {
        if (sw_in[i] < -1 || sw_in[i] > 1)
            return err_set(e, LDIR_EUSAGE, NULL, 0, "frame_init: %s %d is not -1, 0 or 1", sw_name[i], sw_in[i]);
        *sw_out[i] = sw_in[i] ? sw_in[i] > 0 : i < 4 && o->mode == FRAME_ADAPTIVE; /* centre: off */
    }
    r->ds = ds;
    r->path = p;
    r->scan_j = -1;
    r->ldi_key = -1;
    for (int i = 0; i < FRAME_MEMO; i++) r->memo[i].k = -1;
    cam c;
    if (frame_camera(r, 0, &c, e)) return e ? e->code : 1;
    r->w = c.w;
    r->h = c.h;
    if (r->o.guard == 0) {
        r->o.guard = r->w / FRAME_GUARD_DIV;
        if (r->o.guard < FRAME_GUARD_MIN) r->o.guard = FRAME_GUARD_MIN;
    }
    if (r->o.guard < 0) r->o.guard = 0;
    int rc;
    uint32_t npatch = 0;
    r->maxrefs = SELECT_MAX;
    if (r->o.mode == FRAME_ADAPTIVE) {
        if (o->adaptive) {
            r->ad = o->adaptive;
        } else {
            if ((rc = adaptive_open(&r->own_ad, ds, e))) return rc;
            r->own_ad.frustum_only = o->adaptive_frustum;
            r->ad = &r->own_ad;
        }
        npatch = r->ad->st.npatch;
        if (npatch > (uint32_t)r->maxrefs) r->maxrefs = (int)npatch;
        r->pids = ldir_calloc(npatch ? npatch : 1, sizeof *r->pids);
    }
    r->scan_refs = ldir_calloc((size_t)r->maxrefs, sizeof *r->scan_refs);
    r->tmp_refs = ldir_calloc((size_t)r->maxrefs, sizeof *r->tmp_refs);
    r->cand_refs = ldir_calloc((size_t)r->maxrefs, sizeof *r->cand_refs);
    r->bviews = ldir_calloc((size_t)r->maxrefs, sizeof *r->bviews);
    r->bpcams = ldir_calloc((size_t)r->maxrefs, sizeof *r->bpcams);
    if (!r->scan_refs || !r->tmp_refs || !r->cand_refs || !r->bviews || !r->bpcams ||
        (r->o.mode == FRAME_ADAPTIVE && !r->pids)) {
        frame_free(r);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory setting up the renderer");
    }
    rc = cache_init(&r->cache, ds->nviews, npatch, r->o.cache_bytes, e);
    if (!rc && r->fill && r->o.mode != FRAME_MESH) rc = crack_buf_init(&r->crack, r->w, e);
    if (r->o.mode == FRAME_MESH) r->fill = 0;
    r->cache.keep_normals = r->o.mode == FRAME_SPLAT;
    if (rc ||
        (r->o.mode == FRAME_MESH && (rc = meshmode_create(&r->mesh, NULL, e)))) {
        frame_free(r);
        return rc;
    }
    return 0;
}

static const char *const frame_mode_names[FRAME_NMODES] = {"sparse", "dense", "splat", "adaptive", "mesh"};

const char *frame_mode_name(int mode)
{
    return mode >= 0 && mode < FRAME_NMODES ? frame_mode_names[mode] : NULL;
}

int frame_mode_from_name(const char *name)
{
    for (int m = 0; m < FRAME_NMODES; m++)
        if (strcmp(name, frame_mode_names[m]) == 0) return m;
    return -1;
}
