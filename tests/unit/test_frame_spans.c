/* test_frame_spans.c: frame.c's adaptive path uses RECON_BLEND's row spans (render/recon.h) to
 * limit the crack fill and the hole count to the rows' covered parts. On a small synthetic dataset
 * prepped in the test (synth_dataset.h's box and rods, as test_adaptive.c), every frame of a path
 * must equal, bit for bit, the same LDI warped and filled over the whole frame (fresh scratch,
 * crack_fill without spans), and its hole counts must equal a count over every pixel. */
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
#include "render/crack.h"
#include "render/frame.h"
#include "render/recon.h"
#include "synth_dataset.h"
#include "synth_render.h"

#define NV 32

static char tmpdir[256], dsdir[512];
static dataset ds;

static const synth_scene rods = {synth_rods_cast, synth_rods_rgb_smooth};

static int setup(void **st)
{
    (void)st;
    const synth_opts so = synth_rods_capture(NV, &rods);
    return synth_dataset_setup("frame_spans", &so, tmpdir, sizeof tmpdir, dsdir, sizeof dsdir, &ds);
}

static int teardown(void **st)
{
    (void)st;
    return synth_dataset_done(&ds, tmpdir);
}

/* An orbit at 3 degrees a frame (LDIs reused), then closer and lower (magnified: fringes, larger
 * boxes), so frames cover the object in different shapes. */
static const char *PATH =
    "res 96 72\nfov 40\n"
    "orbit radius 2.8 height 0.45 from 20 step 3 frames 6\n"
    "orbit radius 2.2 height 0.3 from 40 step 4 frames 4\n";

static void test_spans_match_whole_frame(void **st)
{
    (void)st;
    ldir_err e = {0};
    campath p;
    assert_int_equal(path_parse("test.path", PATH, strlen(PATH), &p, &e), 0);
    frame_opts o = {.mode = FRAME_ADAPTIVE};
    frame_renderer r;
    assert_int_equal(frame_init(&r, &ds, &p, &o, &e), 0);
    assert_int_equal(r.recon, RECON_BLEND);
    assert_int_equal(r.fill, 1);
    warp_out f = {0}, g = {0};
    assert_int_equal(warp_out_init(&f, r.w, r.h, &e), 0);
    assert_int_equal(warp_out_init(&g, r.w, r.h, &e), 0);
    crack_buf cb = {0};
    assert_int_equal(crack_buf_init(&cb, r.w, &e), 0);
    size_t np = (size_t)r.w * (size_t)r.h, reused = 0, filled = 0, covered_all = 0;
    for (long k = 0; k < p.nframes; k++) {
        frame_stats fs;
        assert_int_equal(frame_render(&r, k, &f, &fs, &e), 0);
        reused += !fs.regenerated;
        filled += fs.filled;
        /* the same LDI (r.L, the one frame k was drawn from) the plain way */
        cam c;
        assert_int_equal(frame_camera(&r, k, &c, &e), 0);
        assert_int_equal(warp_frame_recon(&r.L, &c, RECON_BLEND, &g, &e), 0);
        crack_stats cs;
        crack_fill(&g, &cb, 0, &cs);
        assert_memory_equal(f.rgb, g.rgb, 3 * np * sizeof(float));
        assert_memory_equal(f.a, g.a, np * sizeof(float));
        assert_memory_equal(f.z, g.z, np * sizeof(float));
        assert_memory_equal(f.src, g.src, np * sizeof(uint32_t));
        assert_int_equal(fs.filled, cs.filled);
        assert_int_equal(fs.replaced, cs.replaced);
        /* holes and the covered bounding box, over every pixel */
        size_t covered = 0;
        int i0 = r.w, i1 = -1, j0 = r.h, j1 = -1;
        for (int j = 0; j < r.h; j++)
            for (int i = 0; i < r.w; i++)
                if (g.a[(size_t)j * (size_t)r.w + (size_t)i] > 0) {
                    covered++;
                    i0 = i < i0 ? i : i0;
                    i1 = i > i1 ? i : i1;
                    j0 = j < j0 ? j : j0;
                    j1 = j > j1 ? j : j1;
                }
        assert_int_equal(fs.holes, np - covered);
        size_t box = covered ? (size_t)(i1 - i0 + 1) * (size_t)(j1 - j0 + 1) : 0;
        assert_int_equal(fs.holes_bbox, box - covered);
        assert_true(covered > 0 && covered < np); /* the object covers part of the frame */
        covered_all += covered;
    }
    /* the path exercises the case the spans are for: reused LDIs, partial coverage, fills */
    assert_true(reused >= 3);
    printf("%ld frames, %zu reusing an LDI, %zu px covered, %zu cracks filled\n", p.nframes, reused,
           covered_all, filled);
    assert_true(filled > 0);
    crack_buf_free(&cb);
    warp_out_free(&f);
    warp_out_free(&g);
    frame_free(&r);
    path_free(&p);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_spans_match_whole_frame),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
