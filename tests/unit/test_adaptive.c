/* test_adaptive.c: the adaptive renderer (render/adaptive.h, render/cache.h, frame.h's adaptive
 * mode) on a small synthetic dataset prepped in the test: a box and two rods in front of a wall
 * (synth_dataset.h's CPU ray cast, 32 views at 96x72, the scene of test_prep.c). Selection keeps
 * every patch the camera sees and drops some it cannot; the schedule is pure (a frame range
 * renders the pixels of the whole path); a tiny cache limit renders the same pixels with more
 * loads; the cache's LRU and pinning rules; from a captured view's own camera most of its surface
 * comes back. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "data/dataset.h"
#include "core/fsutil.h"
#include "prep/prep.h"
#include "render/adaptive.h"
#include "render/cache.h"
#include "render/frame.h"
#include "helpers_frame.h"
#include "synth_dataset.h"
#include "synth_render.h"

#define NV 32
#define W SYNTH_RODS_W
#define H SYNTH_RODS_H

static char tmpdir[256], dsdir[512];
static dataset ds;

/* synth_dataset.h's box and rods in front of a wall, in smooth colours. */
static const synth_scene rods = {synth_rods_cast, synth_rods_rgb_smooth};

static int setup(void **st)
{
    (void)st;
    const synth_opts so = synth_rods_capture(NV, &rods);
    return synth_dataset_setup("adaptive", &so, tmpdir, sizeof tmpdir, dsdir, sizeof dsdir, &ds);
}

static int teardown(void **st)
{
    (void)st;
    return synth_dataset_done(&ds, tmpdir);
}

static int has_id(const uint32_t *ids, uint32_t n, uint32_t id)
{
    for (uint32_t i = 0; i < n; i++)
        if (ids[i] == id) return 1;
    return 0;
}

/* The lookup's own lists at the camera's cell over every band (no y-range, no cull). */
static uint32_t raw_lookup(const adaptive_set *a, const cam *c, uint32_t *ids)
{
    v3 o = cam_center(c);
    lookup_result q;
    lookup_query_xz(&a->lut, -1e30, 1e30, o.x, o.z, &q);
    uint32_t n = 0;
    for (uint32_t b = q.band0; b < q.band1; b++) {
        uint32_t m;
        const uint32_t *l = lookup_list(&a->lut, &q, b, &m);
        for (uint32_t i = 0; i < m; i++)
            if (!has_id(ids, n, l[i])) ids[n++] = l[i];
    }
    return n;
}

/* Selection: from cameras on the walk annulus, every patch with a pixel the camera sees (inside
 * its image, not hidden: the ray cast from the camera hits that very point) that the lookup table
 * lists for the camera's cell is selected (the y-range and the frustum cull are conservative);
 * patches wholly behind the camera are not; ids ascend. The lookup's own recall (visible patches
 * it lists at all: prep's business) is printed. */
static void test_select_visible(void **st)
{
    (void)st;
    ldir_err e = {0};
    adaptive_set a;
    assert_int_equal(adaptive_open(&a, &ds, &e), 0);
    assert_true(a.st.npatch > 10);
    uint32_t *ids = calloc(a.st.npatch, sizeof *ids), *raw = calloc(a.st.npatch, sizeof *raw);
    assert_non_null(ids);
    assert_non_null(raw);
    static const double az[] = {0, 37, 200, 300};
    long seen_total = 0, dropped_total = 0, visible_total = 0;
    for (size_t t = 0; t < sizeof az / sizeof *az; t++) {
        cam c;
        assert_int_equal(cam_turntable(&c, 3.0, 0.5, az[t], 35, 80, 60, &e), 0);
        uint32_t n, nraw = raw_lookup(&a, &c, raw);
        adaptive_stats as;
        assert_int_equal(adaptive_select(&a, &c, 0, ids, a.st.npatch, &n, &as, &e), 0);
        for (uint32_t i = 1; i < n; i++) assert_true(ids[i - 1] < ids[i]);
        for (uint32_t i = 0; i < n; i++) assert_true(has_id(raw, nraw, ids[i]));
        assert_true(as.y_lo <= as.y_hi);
        const v3 o = cam_center(&c);
        for (uint32_t pid = 0; pid < a.st.npatch; pid++) {
            store_patch p;
            assert_int_equal(store_load_patch(&a.st, pid, &p, &e), 0);
            const cam *vc = &ds.views[p.view].cam;
            int visible = 0, any_in_front = 0;
            for (int y = 0; y < p.h && !visible; y++)
                for (int x = 0; x < p.w && !visible; x++) {
                    size_t k = (size_t)y * (size_t)p.w + (size_t)x;
                    if (!p.valid[k]) continue;
                    v3 wpt = cam_unproject(vc, p.x0 + x + 0.5, p.y0 + y + 0.5, p.depth[k]);
                    double u, v, z = cam_project(&c, wpt, &u, &v);
                    if (z > 0) any_in_front = 1;
                    if (!(z > 0 && u >= 0 && u < c.w && v >= 0 && v < c.h)) continue;
                    v3 d = v3_sub(wpt, o);
                    double dist = v3_len(d), hit = synth_rods_cast(o, v3_scale(d, 1.0 / dist));
                    /* 1 cm: the stored depth is float, the box's edges graze */
                    if (hit > 0 && fabs(hit - dist) < 0.01) visible = 1;
                }
            int sel = has_id(ids, n, pid), listed = has_id(raw, nraw, pid);
            visible_total += visible;
            if (visible && listed) {
                assert_true(sel);
                seen_total++;
            }
            if (!any_in_front) assert_false(sel);
            dropped_total += listed && !sel;
            store_patch_free(&p);
        }
    }
    print_message("lookup recall: %ld of %ld visible patches listed; the cull dropped %ld listed\n",
                  seen_total, visible_total, dropped_total);
    /* the test means something only if patches were both seen and culled */
    assert_true(seen_total > 20);
    assert_true(dropped_total > 5);
    /* (prep's lookup recall is not asserted here: test_prep.c owns the table) */
    /* the widened set holds the plain one */
    cam c;
    assert_int_equal(cam_turntable(&c, 3.0, 0.5, 45, 35, 80, 60, &e), 0);
    uint32_t n0, n1, *wide = calloc(a.st.npatch, sizeof *wide);
    assert_non_null(wide);
    assert_int_equal(adaptive_select(&a, &c, 4, ids, a.st.npatch, &n0, NULL, &e), 0);
    assert_int_equal(adaptive_select_wide(&a, &c, 4, 10, 1.1, wide, a.st.npatch, &n1, NULL, &e), 0);
    assert_true(n1 >= n0);
    for (uint32_t i = 0; i < n0; i++) assert_true(has_id(wide, n1, ids[i]));
    /* errors */
    assert_int_equal(adaptive_select(&a, &c, 0, ids, a.st.npatch - 1, &n0, NULL, &e), LDIR_EUSAGE);
    assert_int_equal(adaptive_select_wide(&a, &c, 0, 5, 0.5, ids, a.st.npatch, &n0, NULL, &e), LDIR_EUSAGE);
    free(wide);
    free(ids);
    free(raw);
    adaptive_close(&a);
}

/* 3 degrees a frame, then a radius jump. */
static const char *PATH12 =
    "res 96 72\nfov 40\n"
    "orbit radius 2.8 height 0.45 from 20 step 3 frames 6\n"
    "orbit radius 3.3 height 0.5 from 38 step 3 frames 3\n";

static void render_all(const frame_opts *o, const campath *p, shot *all, long n)
{
    ldir_err e = {0};
    frame_renderer r;
    warp_out f = {0};
    assert_int_equal(frame_init(&r, &ds, p, o, &e), 0);
    assert_int_equal(warp_out_init(&f, r.w, r.h, &e), 0);
    for (long k = 0; k < n; k++) render_into(&r, k, &f, &all[k]);
    warp_out_free(&f);
    frame_free(&r);
}

/* Any frame range (and order) renders the whole path's pixels; some frames reuse an LDI; a cache
 * of 1 byte renders the same pixels, loading more. */
static void test_adaptive_schedule_and_cache(void **st)
{
    (void)st;
    campath p;
    load_path(&p, PATH12);
    const long N = 9;
    shot *all = shots_new(N, W, H), *tiny = shots_new(N, W, H), *part = shots_new(1, W, H);
    frame_opts o = {.mode = FRAME_ADAPTIVE};
    render_all(&o, &p, all, N);
    int nregen = 0, nkeep = 0;
    long loads_all = 0, loads_tiny = 0;
    for (long k = 0; k < N; k++) {
        nregen += all[k].regen;
        nkeep += !all[k].regen;
        loads_all += all[k].loaded;
        /* 3 degrees a frame, threshold 5 (frame.h): a frame is at most one step from its key */
        assert_true(labs(all[k].key - k) <= 1);
        assert_int_equal(all[all[k].key].key, all[k].key); /* the key is in its own run */
    }
    assert_true(all[0].regen);
    assert_true(nregen >= 2);
    assert_true(nkeep >= 2);
    size_t cov = 0;
    for (int i = 0; i < W * H; i++) cov += all[5].a[i] > 0;
    assert_true(cov > W * H / 10);

    static const long orders[2][4] = {{5, 6, 7, 8}, {8, 3, 7, 1}};
    ldir_err e = {0};
    for (int t = 0; t < 2; t++) {
        frame_renderer r;
        warp_out f = {0};
        assert_int_equal(frame_init(&r, &ds, &p, &o, &e), 0);
        assert_int_equal(warp_out_init(&f, r.w, r.h, &e), 0);
        for (int i = 0; i < 4; i++) {
            long k = orders[t][i];
            render_into(&r, k, &f, part);
            assert_int_equal(part->key, all[k].key);
            shot_assert_same(part, &all[k]);
        }
        warp_out_free(&f);
        frame_free(&r);
    }

    frame_opts ot = o;
    ot.cache_bytes = 1; /* every reference set is reloaded */
    render_all(&ot, &p, tiny, N);
    for (long k = 0; k < N; k++) {
        loads_tiny += tiny[k].loaded;
        shot_assert_same(&tiny[k], &all[k]);
    }
    assert_true(loads_tiny > loads_all);
    shots_free(all, N);
    shots_free(tiny, N);
    shots_free(part, 1);
    path_free(&p);
}

/* From a captured view's camera the adaptive frame gives back that view's surface: nearly every
 * valid pixel covered, with the view's depth (patches may come from other views: same surface). */
static void test_adaptive_reproduces_view(void **st)
{
    (void)st;
    campath p;
    load_path(&p, "res 96 72\nfov 40\norbit radius 2.5 height 0.4 from 0 step 45 frames 8\n");
    frame_opts o = {.mode = FRAME_ADAPTIVE};
    ldir_err e = {0};
    frame_renderer r;
    warp_out f = {0};
    assert_int_equal(frame_init(&r, &ds, &p, &o, &e), 0);
    assert_int_equal(warp_out_init(&f, r.w, r.h, &e), 0);
    static const long ks[] = {0, 1, 7}; /* azimuth 0, 45, 315: the wall faces them */
    for (size_t t = 0; t < 3; t++) {
        const long k = ks[t];
        frame_stats fs;
        assert_int_equal(frame_render(&r, k, &f, &fs, &e), 0);
        assert_true(fs.refs > 0);
        dataset_pixels px;
        assert_int_equal(dataset_load_view(&ds, (int)(k * NV / 8), &px, &e), 0);
        int nvalid = 0, covered = 0, zok = 0;
        for (int i = 0; i < W * H; i++) {
            if (!px.valid[i]) continue;
            nvalid++;
            if (!(f.a[i] > 0)) continue;
            covered++;
            zok += fabs(f.z[i] - px.depth[i]) < 0.03 * px.depth[i];
        }
        assert_true(nvalid > 1000);
        print_message("view %ld: %d of %d valid pixels covered, depth within 3%%: %d\n", k * NV / 8,
                      covered, nvalid, zok);
        /* the default crack-free reconstruction closes magnification cracks; what stays open is
         * surface the lookup does not list (test_select_visible prints its recall) */
        assert_true(covered >= nvalid * 90 / 100);
        /* rods in front of the wall: footprints and LDI resampling blur silhouettes (sparse mode
         * with points keeps 97.8% here, dense 95.4%); a flipped or misplaced patch is far off */
        assert_true(zok >= covered * 90 / 100);
        dataset_pixels_free(&px);
    }
    warp_out_free(&f);
    frame_free(&r);
    path_free(&p);
}

/* The cache: hits do not load, the least recently used unpinned entry goes first, pinned entries
 * (asked for since the last epoch) stay even over the limit. */
static void test_cache_rules(void **st)
{
    (void)st;
    ldir_err e = {0};
    const size_t view_bytes = (size_t)W * H * 17;
    cache c;
    assert_int_equal(cache_init(&c, ds.nviews, 0, 2 * view_bytes, &e), 0);
    const dataset_pixels *px, *p0;
    int loaded = 0;
    cache_epoch(&c);
    assert_int_equal(cache_view(&c, &ds, 0, &p0, &loaded, &e), 0);
    assert_int_equal(cache_view(&c, &ds, 1, &px, &loaded, &e), 0);
    assert_int_equal(cache_view(&c, &ds, 0, &px, &loaded, &e), 0); /* hit */
    assert_ptr_equal(px, p0);
    assert_int_equal(loaded, 2);
    assert_int_equal(c.bytes, 2 * view_bytes);
    /* a third in the same epoch: both pinned, so it goes over the limit */
    assert_int_equal(cache_view(&c, &ds, 2, &px, &loaded, &e), 0);
    assert_int_equal(loaded, 3);
    assert_int_equal(c.bytes, 3 * view_bytes);
    assert_null(px->pos); /* dropped: the warp does not need them */
    /* new epoch: touching 0 and loading 3 evicts the least recent unpinned ones (1, then 2) */
    cache_epoch(&c);
    assert_int_equal(cache_view(&c, &ds, 0, &px, &loaded, &e), 0);
    assert_int_equal(loaded, 3);
    assert_int_equal(cache_view(&c, &ds, 3, &px, &loaded, &e), 0);
    assert_int_equal(loaded, 4);
    assert_true(c.bytes <= 2 * view_bytes);
    assert_true(c.ent[0].resident && c.ent[3].resident && !c.ent[1].resident && !c.ent[2].resident);
    assert_int_equal(c.evictions, 2);
    assert_int_equal(cache_view(&c, &ds, NV, &px, &loaded, &e), LDIR_ERANGE);
    cache_free(&c);
}

/* The test's own frustum cull (adaptive.h step 3, from camera.h's projection u = fx x / z + cx):
 * the box is out if all 8 corners are on the outer side of one of the five planes. */
static int box_out(const adaptive_set *a, const cam *c, int g, uint32_t id)
{
    const double *b = a->box + 6 * (size_t)id;
    if (!(b[0] <= b[3])) return 1;
    int out[5] = {1, 1, 1, 1, 1};
    for (int k = 0; k < 8; k++) {
        v3 q = m4_mul_point(c->w2c, v3_make(b[k & 1 ? 3 : 0], b[k & 2 ? 4 : 1], b[k & 4 ? 5 : 2]));
        out[0] &= c->fx * q.x + (c->cx + g) * q.z < 0;
        out[1] &= -c->fx * q.x + (c->w + g - c->cx) * q.z < 0;
        out[2] &= c->fy * q.y + (c->cy + g) * q.z < 0;
        out[3] &= -c->fy * q.y + (c->h + g - c->cy) * q.z < 0;
        out[4] &= q.z - ADAPTIVE_NEAR < 0;
    }
    return out[0] | out[1] | out[2] | out[3] | out[4];
}

/* Hide (on = 0) or restore (on = 1) a's band additions, so that a test runs the selection both
 * with them and with the id lists alone (adaptive.h: the two must agree). */
static void bands_use(adaptive_set *a, int on, adaptive_bands *keep[LOOKUP_MAX_CIRCLES])
{
    for (uint32_t c = 0; c < LOOKUP_MAX_CIRCLES; c++) {
        if (!on) {
            keep[c] = a->bands[c];
            a->bands[c] = NULL;
        } else {
            a->bands[c] = keep[c];
        }
    }
}

/* adaptive_select is exactly the union of the lists of every band its y-range touches at the
 * camera's cell, every list counted however often it repeats, minus the test's own cull; the
 * cameras are chosen so that lists repeat across bands (the selection reads each list once). */
static void test_select_union(void **st)
{
    (void)st;
    ldir_err e = {0};
    adaptive_set a;
    assert_int_equal(adaptive_open(&a, &ds, &e), 0);
    const uint32_t np = a.st.npatch;
    uint32_t *ids = calloc(np, sizeof *ids);
    unsigned char *in = calloc(np, 1);
    assert_non_null(ids);
    assert_non_null(in);
    long repeats = 0, culled = 0;
    adaptive_bands *keep[LOOKUP_MAX_CIRCLES];
    assert_non_null(a.bands[0]);
    for (int t = 0; t < 24; t++) {
        if (t == 12) bands_use(&a, 0, keep); /* the second dozen: the id lists alone */
        cam c;
        const int g = t % 3 * 4;
        assert_int_equal(cam_turntable(&c, 2.6 + 0.1 * (t % 5), 0.3 + 0.05 * (t % 4), 30.0 * (t % 12),
                                       t % 2 ? 25 : 45, 80, 60, &e), 0);
        uint32_t n;
        adaptive_stats as;
        assert_int_equal(adaptive_select(&a, &c, g, ids, np, &n, &as, &e), 0);
        memset(in, 0, np);
        const v3 o = cam_center(&c);
        lookup_result q;
        lookup_query_xz(&a.lut, as.y_lo, as.y_hi, o.x, o.z, &q);
        const uint32_t *prev[1024];
        uint32_t nprev = 0;
        for (uint32_t b = q.band0; b < q.band1; b++) {
            uint32_t m;
            const uint32_t *l = lookup_list(&a.lut, &q, b, &m);
            for (uint32_t i = 0; i < nprev; i++) repeats += m && prev[i] == l;
            if (nprev < 1024) prev[nprev++] = l;
            for (uint32_t i = 0; i < m; i++) in[l[i]] = 1;
        }
        uint32_t k = 0;
        for (uint32_t p = 0; p < np; p++) {
            if (!in[p]) continue;
            if (box_out(&a, &c, g, p)) {
                culled++;
                continue;
            }
            assert_true(k < n);
            assert_int_equal(ids[k], p);
            k++;
        }
        assert_int_equal(k, n);
        assert_int_equal(as.listed - as.culled, n);
    }
    bands_use(&a, 1, keep);
    print_message("lists repeated across bands: %ld; culled %ld\n", repeats, culled);
    assert_true(repeats > 0);
    assert_true(culled > 0);
    free(ids);
    free(in);
    adaptive_close(&a);
}

/* Is every id of a[0..na) in b[0..nb)? Both ascending (adaptive.h). */
static int subset(const uint32_t *a, uint32_t na, const uint32_t *b, uint32_t nb)
{
    uint32_t j = 0;
    for (uint32_t i = 0; i < na; i++) {
        if (i) assert_true(a[i - 1] < a[i]);
        while (j < nb && b[j] < a[i]) j++;
        if (j == nb || b[j] != a[i]) return 0;
    }
    return 1;
}

/* adaptive_covers gives the answer of selecting and comparing, for key cameras with and without
 * widening (and one zoomed in, so its cull removes listed patches) against cameras near and far,
 * both with the lookup and with frustum_only. */
static void test_covers_exact(void **st)
{
    (void)st;
    ldir_err e = {0};
    adaptive_set a;
    assert_int_equal(adaptive_open(&a, &ds, &e), 0);
    const uint32_t np = a.st.npatch;
    uint32_t *wid = calloc(np, sizeof *wid), *own = calloc(np, sizeof *own);
    assert_non_null(wid);
    assert_non_null(own);
    long yes = 0, no = 0, with_culled = 0;
    adaptive_bands *keep[LOOKUP_MAX_CIRCLES];
    assert_non_null(a.bands[0]);
    for (int fo = 0; fo < 3; fo++) { /* lookup, frustum_only, lookup without the band additions */
        a.frustum_only = fo == 1;
        if (fo == 2) bands_use(&a, 0, keep);
        for (int t = 0; t < 6; t++) {
            cam kc;
            const double kaz = 60.0 * t + 7, kfov = t == 2 ? 12 : 35;
            assert_int_equal(cam_turntable(&kc, 3.0, 0.5, kaz, kfov, 80, 60, &e), 0);
            adaptive_cover cov = {0};
            uint32_t nw;
            const double wd = t % 2 ? 5.0 : 0.0, wr = t % 2 ? 1.05 : 1.0;
            assert_int_equal(adaptive_select_cover(&a, &kc, 4, wd, wr, wid, np, &nw, NULL, &cov, &e), 0);
            uint32_t nw2;
            assert_int_equal(adaptive_select_wide(&a, &kc, 4, wd, wr, own, np, &nw2, NULL, &e), 0);
            assert_int_equal(nw, nw2); /* the cover changes nothing */
            assert_memory_equal(wid, own, nw * sizeof *wid);
            with_culled += cov.nculled > 0;
            for (int d = -4; d <= 8; d++) {
                cam c;
                if (d <= 4) {
                    assert_int_equal(cam_turntable(&c, 3.0 + 0.04 * (d % 3), 0.5 + 0.02 * d, kaz + 2.5 * d * d,
                                                   d == 1 ? 15 : 35, 80, 60, &e), 0);
                } else { /* the key's own centre and cell, its image shifted sideways: what it culled
                          * comes into view while every list it reads was read by the key */
                    c = kc;
                    c.cx += (d % 2 ? 1 : -1) * 12.0 * (d - 4);
                }
                uint32_t n;
                assert_int_equal(adaptive_select(&a, &c, 4, own, np, &n, NULL, &e), 0);
                int want = subset(own, n, wid, nw), got = -1;
                assert_int_equal(adaptive_covers(&a, &cov, &c, 4, &got, &e), 0);
                assert_int_equal(got, want);
                yes += want;
                no += !want;
            }
            adaptive_cover_free(&cov);
        }
    }
    a.frustum_only = 0;
    bands_use(&a, 1, keep);
    print_message("covers: %ld yes, %ld no, %ld keys with culled patches\n", yes, no, with_culled);
    assert_true(yes > 5);
    assert_true(no > 5);
    assert_true(with_culled > 0);
    /* a cover of another set is refused */
    adaptive_cover bad = {0};
    int y;
    cam c;
    assert_int_equal(cam_turntable(&c, 3.0, 0.5, 0, 35, 80, 60, &e), 0);
    assert_int_equal(adaptive_covers(&a, &bad, &c, 4, &y, &e), LDIR_EUSAGE);
    free(wid);
    free(own);
    adaptive_close(&a);
}

/* What schedule_covers needs: frame k's camera cs[k], its wide (LDI) selection wide + k * np
 * (nwide[k] ids) and its own selection own + k * np (nown[k] ids). */
typedef struct schedule_ctx {
    const frame_renderer *r;
    v3 centre;
    const cam *cs;
    const uint32_t *wide, *nwide, *own, *nown;
    uint32_t np;
} schedule_ctx;

/* synth_covers_fn: the LDI of frame m draws frame i (i within m's thresholds, i's own patches
 * among m's wide set). */
static int schedule_covers(long m, long i, const void *ctx)
{
    const schedule_ctx *c = ctx;
    return !frame_moved(&c->r->o, c->centre, &c->cs[m], &c->cs[i]) &&
           subset(c->own + i * c->np, c->nown[i], c->wide + m * c->np, c->nwide[m]);
}

/* The schedule (frame.h step 2) rebuilt from its definition with the public selections, on a slow
 * orbit whose runs are longer than the renderer's memo of selections (FRAME_MEMO): frame_key
 * agrees frame by frame, asked in order and backwards. */
static void test_schedule_definition(void **st)
{
    (void)st;
    campath p;
    load_path(&p, "res 96 72\nfov 40\norbit radius 2.8 height 0.45 from 20 step 0.5 frames 40\n");
    frame_opts o = {.mode = FRAME_ADAPTIVE};
    ldir_err e = {0};
    frame_renderer r;
    assert_int_equal(frame_init(&r, &ds, &p, &o, &e), 0);
    const long N = p.nframes;
    const uint32_t np = r.ad->st.npatch;
    const int g = r.o.guard;
    const double wd = r.o.regen_angle_deg, wr = r.o.regen_dist_ratio;
    uint32_t *wide = calloc((size_t)N * np, sizeof *wide), *own = calloc((size_t)N * np, sizeof *own);
    uint32_t *nwide = calloc((size_t)N, sizeof *nwide), *nown = calloc((size_t)N, sizeof *nown);
    cam *cs = calloc((size_t)N, sizeof *cs);
    long *key = calloc((size_t)N, sizeof *key);
    assert_true(wide && own && nwide && nown && cs && key);
    for (long k = 0; k < N; k++) {
        assert_int_equal(frame_camera(&r, k, &cs[k], &e), 0);
        assert_int_equal(adaptive_select_wide(r.ad, &cs[k], g, wd, wr, wide + k * np, np, &nwide[k], NULL, &e), 0);
        assert_int_equal(adaptive_select(r.ad, &cs[k], g, own + k * np, np, &nown[k], NULL, &e), 0);
    }
    const schedule_ctx sc = {&r, v3_make(0, ds.circles[0].height, 0), cs, wide, nwide, own, nown, np};
    const long longest = synth_schedule_keys(N, schedule_covers, &sc, key);
    assert_true(ds.ncircles == 1);
    assert_true(longest > FRAME_MEMO); /* the memo is exercised past its size */
    synth_check_keys(&r, &ds, &p, &o, key, N);
    free(wide);
    free(own);
    free(nwide);
    free(nown);
    free(cs);
    free(key);
    path_free(&p);
}

/* adaptive_bands_make (adaptive.h): per cell column in band order, each band's list and the ids
 * it holds that the previous band's list does not. */
static void test_band_additions(void **st)
{
    (void)st;
    ldir_err e = {0};
    /* lists: 0 = {1, 2, 3}, 1 = {2, 3, 4, 5}, 2 = {5} */
    uint32_t off[4] = {0, 3, 7, 8}, ids[8] = {1, 2, 3, 2, 3, 4, 5, 5};
    /* 3 bands x 1 ring x 2 sectors, cell[(b * nr + ir) * nth + ith]: column 0 = lists 0, 1, 1;
     * column 1 = lists 2, 0, 1 */
    uint32_t cell[6] = {0, 2, 1, 0, 1, 1};
    lookup_table t = {.nband = 3, .nr = 1, .nth = 2, .nlist = 3, .cell = cell, .list_off = off, .ids = ids};
    adaptive_bands *B = NULL;
    assert_int_equal(adaptive_bands_make(&t, &B, &e), 0);
    assert_non_null(B);
    const uint32_t li[6] = {0, 1, 1, 2, 0, 1};
    assert_memory_equal(B->li, li, sizeof li);
    const uint32_t want_off[7] = {0, 0, 2, 2, 2, 5, 7};
    assert_memory_equal(B->off, want_off, sizeof want_off);
    const uint32_t want_id[7] = {4, 5, /* col 0, band 1: 1 over 0 */ 1, 2, 3, /* col 1 band 1: 0 over 2 */ 4, 5};
    assert_memory_equal(B->id, want_id, sizeof want_id);
    adaptive_bands_free(B);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_select_visible),
        cmocka_unit_test(test_select_union),
        cmocka_unit_test(test_band_additions),
        cmocka_unit_test(test_covers_exact),
        cmocka_unit_test(test_schedule_definition),
        cmocka_unit_test(test_adaptive_schedule_and_cache),
        cmocka_unit_test(test_adaptive_reproduces_view),
        cmocka_unit_test(test_cache_rules),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
