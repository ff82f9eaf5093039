/* test_frame.c: the per-frame driver (render/frame.h): the LDI schedule is a pure function of the
 * path (a frame range alone renders the same pixels as the whole path), the regeneration
 * thresholds, and dense mode reproducing a view from its own camera. The dataset is synthetic: a
 * CPU ray-cast sphere written by synth_dataset.h into a temp folder. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fsutil.h"
#include "core/vmath.h"
#include "render/frame.h"
#include "render/select.h"
#include "helpers_frame.h"
#include "synth_dataset.h"
#include "synth_render.h"

#define W 40
#define H 30
#define NV 16        /* 22.5 degrees apart */
#define SPARSE_K 4
#define RAD 3.0
#define HGT 0.5
#define FOV 30.0
#define SPH_R 0.5    /* sphere at (0, HGT, 0) */

static char tmpdir[256], dsdir[512];
static dataset ds;

/* The sphere of radius SPH_R at (0, HGT, 0): synth_cast_fn. */
static double sphere_cast(v3 o, v3 d)
{
    v3 oc = v3_sub(o, v3_make(0, HGT, 0));
    double b = v3_dot(oc, d), cc = v3_dot(oc, oc) - SPH_R * SPH_R, disc = b * b - cc;
    if (disc < 0) return -1;
    return -b - sqrt(disc);
}

/* Smooth colour: a function of the world normal, so half-pixel LDI resampling changes it little. */
static void sphere_colour(v3 x, float *rgb)
{
    v3 n = v3_scale(v3_sub(x, v3_make(0, HGT, 0)), 1.0 / SPH_R);
    rgb[0] = (float)(0.5 + 0.5 * n.x);
    rgb[1] = (float)(0.5 + 0.5 * n.y);
    rgb[2] = (float)(0.5 + 0.5 * n.z);
}

static int setup(void **st)
{
    (void)st;
    if (synth_tmpdir("frame", tmpdir, sizeof tmpdir, dsdir, sizeof dsdir)) return -1;
    static const synth_scene sphere = {sphere_cast, sphere_colour};
    const synth_opts so = {.nv = NV, .w = W, .h = H, .radius = RAD, .height = HGT, .fov = FOV,
                           .sparse_every = SPARSE_K, .fill = synth_fill_raycast, .ctx = &sphere};
    synth_dataset_write(dsdir, &so);
    ldir_err e = {0};
    if (dataset_open(dsdir, &ds, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        return -1;
    }
    return 0;
}

static int teardown(void **st)
{
    (void)st;
    return synth_dataset_done(&ds, tmpdir);
}

/* An orbit at 3 degrees a frame with a radius step: runs of 2 (5-degree threshold), reference
 * changes as views leave the window, and a distance jump. */
static const char *PATH10 =
    "res 40 30\nfov 30\n"
    "orbit radius 3.2 height 0.5 from 10 step 3 frames 6\n"
    "orbit radius 3.6 height 0.6 from 28 step 3 frames 4\n";

static void test_schedule_pure(void **st)
{
    (void)st;
    for (int mode = FRAME_SPARSE; mode <= FRAME_DENSE; mode++) {
        campath p;
        load_path(&p, PATH10);
        frame_opts o = {.mode = mode};
        ldir_err e = {0};
        shot *all = shots_new(10, W, H), *part = shots_new(1, W, H);
        frame_renderer r;
        warp_out f = {0};
        assert_int_equal(frame_init(&r, &ds, &p, &o, &e), 0);
        assert_int_equal(warp_out_init(&f, r.w, r.h, &e), 0);
        int nregen = 0, nkeep = 0;
        for (long k = 0; k < 10; k++) {
            render_into(&r, k, &f, &all[k]);
            /* 3 degrees a frame, threshold 5: a frame is at most one step from its key */
            assert_true(labs(all[k].key - k) <= 1);
            nregen += all[k].regen;
            nkeep += !all[k].regen;
        }
        frame_free(&r);
        /* the test means something only if some frames reuse an earlier frame's LDI */
        assert_true(nregen >= 2);
        assert_true(nkeep >= 2);
        assert_true(all[0].regen);
        /* frames 5-9 alone, and then in a scrambled order, with fresh renderers */
        static const long orders[2][5] = {{5, 6, 7, 8, 9}, {9, 6, 8, 5, 7}};
        for (int t = 0; t < 2; t++) {
            assert_int_equal(frame_init(&r, &ds, &p, &o, &e), 0);
            for (int i = 0; i < 5; i++) {
                long k = orders[t][i];
                render_into(&r, k, &f, part);
                assert_int_equal(part->key, all[k].key);
                shot_assert_same(part, &all[k]);
            }
            frame_free(&r);
        }
        /* something was drawn */
        size_t cov = 0;
        for (int i = 0; i < W * H; i++) cov += all[7].a[i] > 0;
        assert_true(cov > W * H / 10);
        warp_out_free(&f);
        shots_free(all, 10);
        shots_free(part, 1);
        path_free(&p);
    }
}

static void test_key_runs(void **st)
{
    (void)st;
    campath p;
    load_path(&p, PATH10);
    frame_opts o = {.mode = FRAME_SPARSE};
    ldir_err e = {0};
    frame_renderer r;
    assert_int_equal(frame_init(&r, &ds, &p, &o, &e), 0);
    long key[10];
    for (long k = 9; k >= 0; k--) assert_int_equal(frame_key(&r, k, &key[k], &e), 0); /* backwards */
    /* 3 degrees a frame, threshold 5: every frame within one step of its key, the key in its own
     * run, runs contiguous (keys never decrease) */
    int run3 = 0;
    for (long k = 0; k < 10; k++) {
        assert_true(labs(key[k] - k) <= 1);
        assert_int_equal(key[key[k]], key[k]);
        if (k > 0) assert_true(key[k] >= key[k - 1]);
        if (k > 0 && k < 9) run3 |= key[k - 1] == key[k] && key[k + 1] == key[k];
    }
    /* looking ahead centres the key: some run holds 3 frames (-3, 0, +3 degrees round its key) */
    assert_true(run3);
    /* the radius jump at frame 6 (3.2 -> 3.6: ratio 1.125 > 1.05) starts a run */
    assert_true(key[5] <= 5);
    assert_true(key[6] >= 6);
    /* within a run the reference set is the key frame's */
    frame_ref a[SELECT_MAX], b[SELECT_MAX];
    for (long k = 0; k < 10; k++) {
        cam ck, cf;
        int na, nb;
        assert_int_equal(frame_camera(&r, k, &cf, &e), 0);
        assert_int_equal(frame_camera(&r, key[k], &ck, &e), 0);
        assert_int_equal(frame_refs(&r, &cf, a, SELECT_MAX, &na, &e), 0);
        assert_int_equal(frame_refs(&r, &ck, b, SELECT_MAX, &nb, &e), 0);
        assert_int_equal(na, nb);
        assert_memory_equal(a, b, (size_t)na * sizeof *a);
    }
    frame_free(&r);
    path_free(&p);
}

enum { SCHED_REFS = 64 }; /* frame_refs capacity per frame in test_schedule_definition */

/* What schedule_covers needs: frame k's camera cs[k] and references refs[k] (n[k] of them). */
typedef struct schedule_ctx {
    const frame_renderer *r;
    v3 centre;
    const cam *cs;
    frame_ref (*refs)[SCHED_REFS];
    const int *n;
} schedule_ctx;

/* synth_covers_fn: the LDI of frame m draws frame i (i within m's thresholds, the same references). */
static int schedule_covers(long m, long i, const void *ctx)
{
    const schedule_ctx *c = ctx;
    return !frame_moved(&c->r->o, c->centre, &c->cs[m], &c->cs[i]) && c->n[m] == c->n[i] &&
           !memcmp(c->refs[m], c->refs[i], (size_t)c->n[i] * sizeof c->refs[i][0]);
}

/* Frames 0..nf-1 of r: cameras cs[k] and references refs[k] (n[k]), and the covers context. */
static schedule_ctx schedule_frames(frame_renderer *r, long nf, frame_ref (*refs)[SCHED_REFS], int *n, cam *cs)
{
    ldir_err e = {0};
    for (long k = 0; k < nf; k++) {
        assert_int_equal(frame_camera(r, k, &cs[k], &e), 0);
        assert_int_equal(frame_refs(r, &cs[k], refs[k], SCHED_REFS, &n[k], &e), 0);
    }
    return (schedule_ctx){r, v3_make(0, ds.circles[select_circle(&ds, &cs[0])].height, 0), cs, refs, n};
}

/* The baseline schedule (frame.h step 2) rebuilt from its definition with frame_refs and
 * frame_moved, on a slow orbit whose runs are longer than the renderer's memo of selections
 * (FRAME_MEMO) and whose dense reference set changes: frame_key agrees, in order and backwards. */
static void test_schedule_definition(void **st)
{
    (void)st;
    campath p;
    load_path(&p, "res 40 30\nfov 30\norbit radius 3.2 height 0.5 from 10 step 0.75 frames 48\n");
    int changes = 0;
    for (int mode = FRAME_SPARSE; mode <= FRAME_DENSE; mode++) {
        frame_opts o = {.mode = mode};
        ldir_err e = {0};
        frame_renderer r;
        assert_int_equal(frame_init(&r, &ds, &p, &o, &e), 0);
        enum { N = 48 };
        static frame_ref refs[N][SCHED_REFS];
        int n[N];
        cam cs[N];
        long key[N];
        const schedule_ctx sc = schedule_frames(&r, N, refs, n, cs);
        const long longest = synth_schedule_keys(N, schedule_covers, &sc, key);
        /* a run ends where the key changes: k - 1's key m, k the next run's first frame */
        for (long k = 1; k < N; k++)
            if (key[k] != key[k - 1]) changes += !frame_moved(&r.o, sc.centre, &cs[key[k - 1]], &cs[k]);
        assert_true(longest > FRAME_MEMO); /* the memo is exercised past its size */
        synth_check_keys(&r, &ds, &p, &o, key, N);
    }
    assert_true(changes > 0); /* some run ends on a reference change (dense), not a move */
    path_free(&p);
}

/* A slow camera (a run far longer than FRAME_LOOKAHEAD_MAX): the key is the bound's frame and the
 * run then goes on to the path's end, by the definition and by frame_key, in order and backwards
 * (before the bound, finding a key was quadratic in the run: seconds before frame 0). */
static void test_schedule_slow_path(void **st)
{
    (void)st;
    campath p;
    enum { N = 3 * FRAME_LOOKAHEAD_MAX };
    load_path(&p, "res 40 30\nfov 30\norbit radius 3.2 height 0.5 from 10 step 0.01 frames 96\n");
    assert_int_equal(p.nframes, N);
    frame_opts o = {.mode = FRAME_SPARSE};
    ldir_err e = {0};
    frame_renderer r;
    assert_int_equal(frame_init(&r, &ds, &p, &o, &e), 0);
    static frame_ref refs[N][SCHED_REFS];
    int n[N];
    cam cs[N];
    long key[N];
    const schedule_ctx sc = schedule_frames(&r, N, refs, n, cs);
    assert_int_equal(synth_schedule_keys(N, schedule_covers, &sc, key), N); /* one run */
    for (long k = 0; k < N; k++) assert_int_equal(key[k], FRAME_LOOKAHEAD_MAX);
    synth_check_keys(&r, &ds, &p, &o, key, N);
    path_free(&p);
}

static void test_moved(void **st)
{
    (void)st;
    frame_opts o = {.regen_angle_deg = 5, .regen_dist_ratio = 1.05};
    cam a, b;
    ldir_err e = {0};
    v3 c = v3_make(0, HGT, 0);
    assert_int_equal(cam_turntable(&a, 3, HGT, 40, 30, W, H, &e), 0);
    assert_int_equal(frame_moved(&o, c, &a, &a), 0);
    assert_int_equal(cam_turntable(&b, 3, HGT, 44.9, 30, W, H, &e), 0);
    assert_int_equal(frame_moved(&o, c, &a, &b), 0);
    assert_int_equal(cam_turntable(&b, 3, HGT, 45.1, 30, W, H, &e), 0);
    assert_int_equal(frame_moved(&o, c, &a, &b), 1);
    assert_int_equal(cam_turntable(&b, 3.1, HGT, 40, 30, W, H, &e), 0); /* ratio 1.033 */
    assert_int_equal(frame_moved(&o, c, &a, &b), 0);
    assert_int_equal(cam_turntable(&b, 3.2, HGT, 40, 30, W, H, &e), 0); /* ratio 1.067 */
    assert_int_equal(frame_moved(&o, c, &a, &b), 1);
    assert_int_equal(cam_turntable(&b, 3, HGT, 40, 33, W, H, &e), 0);   /* zoom: fx ratio 1.1 */
    assert_int_equal(frame_moved(&o, c, &a, &b), 1);
    /* same position, turned away by 8 degrees: the optical axis test */
    v3 eye = cam_center(&a);
    double t = 8 * LDIR_PI / 180;
    v3 fwd = v3_sub(c, eye), side = v3_make(fwd.z, 0, -fwd.x);
    v3 tgt = v3_add(eye, v3_add(v3_scale(fwd, cos(t)), v3_scale(side, sin(t))));
    assert_int_equal(cam_look_at(&b, eye, tgt, 30, W, H, &e), 0);
    assert_int_equal(frame_moved(&o, c, &a, &b), 1);
    o.regen_angle_deg = -1; /* every frame */
    assert_int_equal(frame_moved(&o, c, &a, &a), 1);
}

/* From a dense view's own camera, dense mode gives back that view's colours and depths where it is
 * valid: the other views' samples that merge in come from the same smooth surface. */
static void test_dense_reproduces_view(void **st)
{
    (void)st;
    campath p;
    load_path(&p, "res 40 30\nfov 30\norbit radius 3 height 0.5 from 0 step 22.5 frames 16\n");
    frame_opts o = {.mode = FRAME_DENSE};
    ldir_err e = {0};
    frame_renderer r;
    warp_out f = {0};
    assert_int_equal(frame_init(&r, &ds, &p, &o, &e), 0);
    assert_int_equal(warp_out_init(&f, r.w, r.h, &e), 0);
    for (long k = 3; k < 16; k += 6) {
        frame_stats fs;
        assert_int_equal(frame_render(&r, k, &f, &fs, &e), 0);
        assert_int_equal(fs.refs, 3); /* 22.5 on either side, inside the 30-degree window */
        dataset_pixels px;
        assert_int_equal(dataset_load_view(&ds, (int)k, &px, &e), 0);
        int nvalid = 0, covered = 0, close = 0;
        double worst_z = 0, worst_c = 0, sum_c = 0;
        for (int i = 0; i < W * H; i++) {
            if (!px.valid[i]) continue;
            nvalid++;
            if (!(f.a[i] > 0)) continue;
            covered++;
            double dc = 0;
            for (int c = 0; c < 3; c++) dc = fmax(dc, fabs(f.rgb[3 * i + c] - px.rgb[3 * i + c]));
            close += dc < 0.03; /* the colour gradient over ~1 pixel of the 13-pixel-wide sphere */
            worst_c = fmax(worst_c, dc);
            sum_c += dc;
            worst_z = fmax(worst_z, fabs(f.z[i] - px.depth[i]) / px.depth[i]);
        }
        assert_true(nvalid > 100);
        assert_true(covered >= nvalid * 98 / 100);
        /* Merging averages in neighbours' samples up to half a pixel away; near the silhouette the
         * normal (so the colour) turns fast. A wrong surface, flip or channel swap is off by > 0.3. */
        assert_true(close >= covered * 90 / 100);
        assert_true(sum_c / covered < 0.015);
        assert_true(worst_c < 0.25);
        /* depth: the 1% merge tolerance, more at grazing silhouette pixels */
        assert_true(worst_z < 0.05);
        dataset_pixels_free(&px);
    }
    warp_out_free(&f);
    frame_free(&r);
    path_free(&p);
}

static void test_init_errors(void **st)
{
    (void)st;
    campath p;
    load_path(&p, "res 40 30\nfov 30\norbit radius 3 height 0.5 from 0 step 10 frames 2\n");
    ldir_err e = {0};
    frame_renderer r;
    frame_opts o = {.mode = FRAME_NMODES};
    assert_int_equal(frame_init(&r, &ds, &p, &o, &e), LDIR_EUSAGE);
    o = (frame_opts){.mode = FRAME_SPARSE, .recon = 99};
    assert_int_equal(frame_init(&r, &ds, &p, &o, &e), LDIR_EUSAGE);
    /* adaptive needs ldir prep's DATASET/adaptive */
    o = (frame_opts){.mode = FRAME_ADAPTIVE};
    assert_int_equal(frame_init(&r, &ds, &p, &o, &e), LDIR_EMISSING);
    assert_non_null(strstr(e.msg, "run ldir prep"));
    o = (frame_opts){.mode = FRAME_SPARSE, .window_deg = 200};
    assert_int_equal(frame_init(&r, &ds, &p, &o, &e), LDIR_EUSAGE);
    o = (frame_opts){.mode = FRAME_SPARSE};
    assert_int_equal(frame_init(&r, &ds, &p, &o, &e), 0);
    long key;
    assert_int_equal(frame_key(&r, 2, &key, &e), LDIR_ERANGE);
    warp_out f = {0};
    assert_int_equal(warp_out_init(&f, 8, 8, &e), 0);
    assert_int_equal(frame_render(&r, 0, &f, NULL, &e), LDIR_EUSAGE); /* wrong frame size */
    warp_out_free(&f);
    frame_free(&r);
    path_free(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_schedule_pure), cmocka_unit_test(test_key_runs),
        cmocka_unit_test(test_schedule_definition), cmocka_unit_test(test_schedule_slow_path),
        cmocka_unit_test(test_moved),         cmocka_unit_test(test_dense_reproduces_view),
        cmocka_unit_test(test_init_errors),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
