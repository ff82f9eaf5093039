/* test_vcache.c: prep's view cache (vcache.h) gives back exactly what dataset_load_view read, and
 * keeps views only up to its byte budget. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "data/dataset.h"
#include "core/fsutil.h"
#include "prep/vcache.h"
#include "synth_dataset.h"

#define W 7
#define H 5

static char tmpdir[256];

/* An asymmetric view: pixel (i, j) valid unless (i + 2 j) % 3 == 0, values encode i, j, channel. */
static void fill(dataset_pixels *px, float salt)
{
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            const int k = j * W + i;
            if ((i + 2 * j) % 3 == 0) continue;
            px->valid[k] = 1;
            px->depth[k] = 1.0f + i + 10.0f * j + salt;
            for (int c = 0; c < 3; c++) {
                px->rgb[3 * k + c] = 0.01f * (float)(i + W * j) + 0.1f * c + 0.25f * salt; /* <= 1 */
                px->pos[3 * k + c] = -0.5f * i + 0.25f * j + (float)c + salt;
            }
        }
}

static void assert_same(const dataset_pixels *a, const dataset_pixels *b)
{
    assert_int_equal(a->w, b->w);
    assert_int_equal(a->h, b->h);
    const size_t n = (size_t)a->w * a->h;
    assert_memory_equal(a->valid, b->valid, n);
    assert_memory_equal(a->depth, b->depth, n * sizeof(float));
    assert_memory_equal(a->rgb, b->rgb, 3 * n * sizeof(float));
    assert_memory_equal(a->pos, b->pos, 3 * n * sizeof(float));
}

/* synth_dataset_write's fill: view v salted by 0.5 v, with normals in the file (not cached). */
static void fill_view(dataset_pixels *px, const dataset_view *v, const void *ctx)
{
    (void)ctx;
    fill(px, 0.5f * (float)v->id);
    for (int k = 0; k < W * H; k++)
        if (px->valid[k]) px->nrm[3 * k + 2] = 1.0f;
}

/* Written to an EXR, read back by dataset_load_view, cached and expanded: the same bytes. */
static void test_roundtrip_matches_load(void **st)
{
    (void)st;
    ldir_err e = {0};
    dataset ds;
    char dir[512];
    snprintf(dir, sizeof dir, "%s/ds", tmpdir);
    const synth_opts o = {.nv = 2, .w = W, .h = H, .radius = 2.0, .height = 0.5, .fov = 40.0,
                          .sparse_every = 1, .normals = 1, .fill = fill_view};
    synth_dataset_write(dir, &o);

    assert_int_equal(dataset_open(dir, &ds, &e), 0);
    vcache vc;
    assert_int_equal(vcache_init(&vc, 2, 1 << 20, &e), 0);
    dataset_pixels got;
    assert_int_equal(vcache_get(&vc, 1, &got, &e), 0); /* nothing cached yet */
    assert_null(got.valid);
    for (int v = 0; v < 2; v++) {
        dataset_pixels px;
        assert_int_equal(dataset_load_view(&ds, v, &px, &e), 0);
        assert_non_null(px.nrm);
        assert_int_equal(vcache_put(&vc, v, &px), 1);
        assert_int_equal(vcache_get(&vc, v, &got, &e), 1);
        assert_same(&px, &got);
        assert_null(got.nrm);
        dataset_pixels_free(&got);
        dataset_pixels_free(&px);
    }
    /* 2 of 3 pixels are valid; each costs VCACHE_PIXEL_BYTES */
    long nvalid = 0;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) nvalid += (i + 2 * j) % 3 != 0;
    assert_int_equal(vc.bytes, 2 * vcache_view_bytes((size_t)nvalid));
    assert_int_equal(vc.kept, 2);
    vcache_free(&vc);
    dataset_close(&ds);
}

/* The budget holds two views, not three: the third is refused and reads as a miss; budget 0 keeps
 * nothing. */
static void test_budget(void **st)
{
    (void)st;
    ldir_err e = {0};
    dataset_pixels px, got;
    assert_int_equal(dataset_pixels_alloc(&px, W, H, 0, &e), 0);
    fill(&px, 0.0f);
    size_t nvalid = 0;
    for (int k = 0; k < W * H; k++) nvalid += px.valid[k];
    const size_t one = vcache_view_bytes(nvalid);
    vcache vc;
    assert_int_equal(vcache_init(&vc, 3, 2 * one + one / 2, &e), 0);
    assert_int_equal(vcache_put(&vc, 0, &px), 1);
    assert_int_equal(vcache_put(&vc, 1, &px), 1);
    assert_int_equal(vcache_put(&vc, 2, &px), 0);
    assert_int_equal(vc.refused, 1);
    assert_true(vc.bytes <= vc.budget);
    assert_int_equal(vcache_get(&vc, 2, &got, &e), 0);
    assert_int_equal(vcache_get(&vc, 1, &got, &e), 1);
    assert_same(&px, &got);
    dataset_pixels_free(&got);
    vcache_free(&vc);
    assert_int_equal(vcache_init(&vc, 1, 0, &e), 0);
    assert_int_equal(vcache_put(&vc, 0, &px), 0);
    assert_int_equal(vcache_get(&vc, 0, &got, &e), 0);
    vcache_free(&vc);
    dataset_pixels_free(&px);
}

static int setup(void **st)
{
    (void)st;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/ldir_test_vcache_XXXXXX");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **st)
{
    (void)st;
    fs_remove_tree(tmpdir);
    return 0;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip_matches_load),
        cmocka_unit_test(test_budget),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
