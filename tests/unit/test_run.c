/* test_run.c: the threaded frame-range runner (render/run.h): for every thread count and for a
 * frame list with gaps, every frame bit-identical to one renderer drawing the path in order (the
 * sparse, dense, splat and adaptive modes, the patch set shared or not); the split (contiguous ranges, the thread clamp); the hooks
 * (skipping, a failing hook stops the run and is named); a renderer that cannot start. The
 * dataset is synthetic: a CPU ray-cast sphere, prepped (synth_dataset.h). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "render/frame.h"
#include "render/run.h"
#include "synth_dataset.h"

#define W 40
#define H 30
#define NV 16
#define NF 10        /* frames of PATH */
#define SPH_R 0.5    /* sphere at (0, 0.5, 0) */

static char tmpdir[256], dsdir[512];
static dataset ds;
static campath path;

/* An orbit whose frames build several LDIs (3-degree steps, a radius jump). */
static const char *PATH =
    "res 40 30\nfov 30\n"
    "orbit radius 3.2 height 0.5 from 10 step 3 frames 6\n"
    "orbit radius 3.6 height 0.6 from 28 step 3 frames 4\n";

static double sphere_cast(v3 o, v3 d)
{
    v3 oc = v3_sub(o, v3_make(0, 0.5, 0));
    double b = v3_dot(oc, d), cc = v3_dot(oc, oc) - SPH_R * SPH_R, disc = b * b - cc;
    if (disc < 0) return -1;
    return -b - sqrt(disc);
}

static void sphere_colour(v3 x, float *rgb)
{
    rgb[0] = (float)(0.5 + 0.4 * sin(7 * x.x));
    rgb[1] = (float)(0.5 + 0.4 * sin(5 * x.y));
    rgb[2] = (float)(0.5 + 0.4 * sin(3 * x.z));
}

static int setup(void **st)
{
    (void)st;
    static const synth_scene sphere = {sphere_cast, sphere_colour};
    const synth_opts so = {.nv = NV, .w = W, .h = H, .radius = 3.0, .height = 0.5, .fov = 30.0,
                           .sparse_every = 4, .normals = 1, .fill = synth_fill_raycast, .ctx = &sphere};
    if (synth_dataset_setup("run", &so, tmpdir, sizeof tmpdir, dsdir, sizeof dsdir, &ds)) return -1;
    ldir_err e = {0};
    if (path_parse("test.path", PATH, strlen(PATH), &path, &e)) {
        fprintf(stderr, "%s\n", e.msg);
        return -1;
    }
    return 0;
}

static int teardown(void **st)
{
    (void)st;
    path_free(&path);
    return synth_dataset_done(&ds, tmpdir);
}

/* One frame's pixels, bit for bit. */
typedef struct frame_px {
    float rgb[3 * W * H], a[W * H], z[W * H];
} frame_px;

static void copy_px(frame_px *p, const warp_out *f)
{
    assert_int_equal(f->w, W);
    assert_int_equal(f->h, H);
    memcpy(p->rgb, f->rgb, sizeof p->rgb);
    memcpy(p->a, f->a, sizeof p->a);
    memcpy(p->z, f->z, sizeof p->z);
}

/* The reference: one renderer drawing every frame of the path in order. */
static void render_reference(int mode, frame_px *ref)
{
    frame_opts fo = {.mode = mode};
    frame_renderer r;
    warp_out f = {0};
    ldir_err e = {0};
    if (frame_init(&r, &ds, &path, &fo, &e)) fprintf(stderr, "%s\n", e.msg);
    assert_int_equal(e.code, 0);
    assert_int_equal(warp_out_init(&f, r.w, r.h, &e), 0);
    for (long k = 0; k < NF; k++) {
        assert_int_equal(frame_render(&r, k, &f, NULL, &e), 0);
        copy_px(&ref[k], &f);
        long covered = 0; /* the sphere is in every frame: equal frames are not empty ones */
        for (int p = 0; p < W * H; p++) covered += f.a[p] > 0;
        assert_true(covered > W * H / 20);
    }
    warp_out_free(&f);
    frame_free(&r);
}

/* The hooks' state: frames by list index; skip: leave out odd frame numbers; fail_at: the after
 * hook fails on this frame (-1 never). */
typedef struct hook_ctx {
    frame_px *px;
    int skip_odd;
    long fail_at;
    int calls_before;  /* single-threaded runs only */
} hook_ctx;

static int before(void *user, const run_frame *f, int *skip, ldir_err *e)
{
    (void)e;
    hook_ctx *h = user;
    assert_null(f->out);
    assert_null(f->st);
    h->calls_before++;
    *skip = h->skip_odd && f->k % 2;
    return 0;
}

static int after(void *user, const run_frame *f, ldir_err *e)
{
    hook_ctx *h = user;
    if (f->k == h->fail_at) return err_set(e, LDIR_EIO, "out.exr", 0, "write failed");
    assert_non_null(f->st);
    copy_px(&h->px[f->i], f->out);
    return 0;
}

/* Every thread count, the whole path and a list with gaps, each frame equal to the reference.
 * shared (adaptive): one patch set for every thread, as `ldir render` opens it; else each
 * renderer opens its own. */
static void check_mode(int mode, const adaptive_set *shared)
{
    frame_px *ref = calloc(NF, sizeof *ref), *got = calloc(NF, sizeof *got);
    assert_non_null(ref);
    assert_non_null(got);
    render_reference(mode, ref);
    static const long all[NF] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9}, gaps[] = {1, 4, 5, 8, 9};
    const struct { const long *k; long n; } lists[2] = {{all, NF}, {gaps, 5}};
    for (int li = 0; li < 2; li++)
        for (int nt = 1; nt <= 4; nt++) {
            memset(got, 0xff, NF * sizeof *got);
            hook_ctx h = {.px = got, .fail_at = -1};
            run_rec rec[NF];
            run_result res;
            ldir_err e = {0};
            const run_opts o = {.ds = &ds, .path = &path, .fo = {.mode = mode, .adaptive = shared},
                                .frames = lists[li].k, .n = lists[li].n, .threads = nt, .after = after,
                                .user = &h};
            if (run_frames(&o, rec, &res, &e)) fprintf(stderr, "%s\n", e.msg);
            assert_int_equal(e.code, 0);
            assert_int_equal(res.fail, RUN_OK);
            assert_int_equal(res.threads, nt);
            assert_int_equal(res.rendered, lists[li].n);
            for (long i = 0; i < lists[li].n; i++) {
                assert_int_equal(rec[i].state, RUN_RENDERED);
                /* thread t takes list indices [n t / T, n (t + 1) / T) */
                assert_true(i >= lists[li].n * rec[i].thread / nt && i < lists[li].n * (rec[i].thread + 1) / nt);
                const long k = lists[li].k[i];
                assert_memory_equal(&got[i], &ref[k], sizeof ref[k]);
            }
        }
    free(ref);
    free(got);
}

static void test_sparse(void **st)
{
    (void)st;
    check_mode(FRAME_SPARSE, NULL);
}

static void test_dense(void **st)
{
    (void)st;
    check_mode(FRAME_DENSE, NULL);
}

static void test_splat(void **st)
{
    (void)st;
    check_mode(FRAME_SPLAT, NULL);
}

static void test_adaptive(void **st)
{
    (void)st;
    check_mode(FRAME_ADAPTIVE, NULL);
    adaptive_set ad;
    memset(&ad, 0, sizeof ad);
    ldir_err e = {0};
    assert_int_equal(adaptive_open(&ad, &ds, &e), 0);
    check_mode(FRAME_ADAPTIVE, &ad);
    adaptive_close(&ad);
}

/* More threads than frames: one a frame; mesh mode: one (its GL context). */
static void test_thread_clamp(void **st)
{
    (void)st;
    assert_int_equal(run_threads(8, 3, FRAME_SPARSE), 3);
    assert_int_equal(run_threads(0, 3, FRAME_SPARSE), 1);
    assert_int_equal(run_threads(4, 0, FRAME_DENSE), 1);
    assert_int_equal(run_threads(4, 10, FRAME_MESH), 1);
    assert_int_equal(run_threads(1000, 1000, FRAME_DENSE), RUN_MAX_THREADS);
}

/* before's skip leaves frames out; a failing after stops the run at that frame and is named. */
static void test_hooks(void **st)
{
    (void)st;
    frame_px *got = calloc(NF, sizeof *got);
    assert_non_null(got);
    run_rec rec[NF];
    run_result res;
    ldir_err e = {0};
    static const long all[NF] = {0, 1, 2, 3, 4, 5, 6, 7, 8, 9};
    hook_ctx h = {.px = got, .skip_odd = 1, .fail_at = -1};
    run_opts o = {.ds = &ds, .path = &path, .fo = {.mode = FRAME_SPARSE}, .frames = all, .n = NF,
                  .threads = 1, .before = before, .after = after, .user = &h};
    assert_int_equal(run_frames(&o, rec, &res, &e), 0);
    assert_int_equal(h.calls_before, NF);
    assert_int_equal(res.rendered, NF / 2);
    assert_int_equal(res.skipped, NF / 2);
    for (long i = 0; i < NF; i++) assert_int_equal(rec[i].state, i % 2 ? RUN_SKIPPED : RUN_RENDERED);

    h = (hook_ctx){.px = got, .fail_at = 5};
    assert_int_equal(run_frames(&o, rec, &res, &e), LDIR_EIO);
    assert_int_equal(res.fail, RUN_FAIL_HOOK);
    assert_int_equal(res.fail_k, 5);
    assert_int_equal(res.fail_thread, 0);
    assert_non_null(strstr(e.msg, "write failed"));
    for (long i = 0; i < NF; i++)
        assert_int_equal(rec[i].state, i < 5 ? RUN_RENDERED : RUN_NOT_REACHED);

    /* two threads: frames 0-4 and 5-9; the second fails on its first frame and the first stops
     * after the frame it is in, so frame 9 is never reached */
    memset(&e, 0, sizeof e);
    o.threads = 2;
    o.before = NULL;
    assert_int_equal(run_frames(&o, rec, &res, &e), LDIR_EIO);
    assert_int_equal(res.fail, RUN_FAIL_HOOK);
    assert_int_equal(res.fail_thread, 1);
    assert_int_equal(res.fail_k, 5);
    for (long i = 5; i < NF; i++) assert_int_equal(rec[i].state, RUN_NOT_REACHED);
    free(got);
}

/* A renderer that cannot be set up: RUN_FAIL_INIT, frame -1, frame_init's error. */
static void test_init_failure(void **st)
{
    (void)st;
    static const long all[2] = {0, 1};
    run_rec rec[2];
    run_result res;
    ldir_err e = {0};
    const run_opts o = {.ds = &ds, .path = &path, .fo = {.mode = FRAME_NMODES}, .frames = all, .n = 2,
                        .threads = 2};
    assert_int_not_equal(run_frames(&o, rec, &res, &e), 0);
    assert_int_equal(res.fail, RUN_FAIL_INIT);
    assert_int_equal(res.fail_k, -1);
    assert_int_equal(res.rendered, 0);
    assert_int_equal(e.code, LDIR_EUSAGE);
}

/* The one mode-name table (frame.h). */
static void test_mode_names(void **st)
{
    (void)st;
    static const char *const names[FRAME_NMODES] = {"sparse", "dense", "splat", "adaptive", "mesh"};
    for (int m = 0; m < FRAME_NMODES; m++) {
        assert_string_equal(frame_mode_name(m), names[m]);
        assert_int_equal(frame_mode_from_name(names[m]), m);
    }
    assert_null(frame_mode_name(-1));
    assert_null(frame_mode_name(FRAME_NMODES));
    assert_int_equal(frame_mode_from_name("Sparse"), -1);
    assert_int_equal(frame_mode_from_name(""), -1);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sparse),       cmocka_unit_test(test_dense),
        cmocka_unit_test(test_splat),        cmocka_unit_test(test_adaptive),
        cmocka_unit_test(test_thread_clamp),
        cmocka_unit_test(test_hooks),        cmocka_unit_test(test_init_failure),
        cmocka_unit_test(test_mode_names),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
