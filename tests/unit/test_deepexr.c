/* test_deepexr.c: LDIs as deep scanline EXR (render/deepexr.h): exact round trips (a hand-made LDI
 * with 0..3 layers per pixel, and one from ldi_build), oiiotool sees a deep file, corrupt, truncated,
 * flat and foreign files are rejected with the file's name, and allocation failures leak nothing. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <openexr.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "image/image.h"
#include "render/deepexr.h"

static char dir[256];

static int setup(void **st)
{
    (void)st;
    snprintf(dir, sizeof dir, "/tmp/test_deepexr.XXXXXX");
    return mkdtemp(dir) ? 0 : -1;
}

static int teardown(void **st)
{
    (void)st;
    fs_remove_tree(dir);
    return 0;
}

static void file_in(char *out, size_t n, const char *name) { snprintf(out, n, "%s/%s", dir, name); }

/* A w x h LDI where pixel p = y w + x has (x + 2 y) % 4 layers, with values no half could hold. */
static void hand_ldi(ldi *L, int w, int h)
{
    ldir_err e = {0};
    memset(L, 0, sizeof *L);
    assert_int_equal(cam_turntable(&L->c, 2.5, 0.7, 33.0, 50.0, w, h, &e), 0);
    L->w = w;
    L->h = h;
    size_t npx = (size_t)w * h, n = 0;
    L->off = ldir_calloc(npx + 1, sizeof *L->off);
    for (size_t p = 0; p < npx; p++) {
        int x = (int)(p % (size_t)w), y = (int)(p / (size_t)w);
        L->off[p + 1] = L->off[p] + (uint32_t)((x + 2 * y) % 4);
    }
    n = L->off[npx];
    L->n = n;
    L->depth = ldir_malloc(n * sizeof(float));
    L->disp = ldir_malloc(n * sizeof(float));
    L->rgb = ldir_malloc(3 * n * sizeof(float));
    for (size_t k = 0; k < n; k++) {
        L->depth[k] = 1.0f + (float)k * 0.0123457f; /* increasing: near to far within each pixel */
        L->disp[k] = 1.0f / L->depth[k];
        for (int c = 0; c < 3; c++) L->rgb[3 * k + c] = (float)(0.1 + 0.001 * k + 0.3 * c) + 1e-7f;
    }
}

static void check_same(const ldi *L, const deepexr_image *d)
{
    assert_int_equal(d->w, L->w);
    assert_int_equal(d->h, L->h);
    assert_int_equal(d->n, L->n);
    size_t npx = (size_t)L->w * L->h;
    for (size_t p = 0; p < npx; p++) {
        assert_int_equal(d->count[p], L->off[p + 1] - L->off[p]);
        assert_int_equal(d->off[p], L->off[p]);
    }
    assert_int_equal(d->off[npx], L->n);
    if (L->n) {
        assert_memory_equal(d->rgb, L->rgb, 3 * L->n * sizeof(float));
        assert_memory_equal(d->z, L->depth, L->n * sizeof(float));
    }
    for (size_t k = 0; k < L->n; k++) assert_true(d->a[k] == 1.0f);
    assert_int_equal(d->has_cam, 1);
    assert_true(d->c.fx == L->c.fx && d->c.fy == L->c.fy && d->c.cx == L->c.cx && d->c.cy == L->c.cy);
    assert_memory_equal(&d->c.w2c, &L->c.w2c, sizeof L->c.w2c);
}

static void test_roundtrip_hand(void **st)
{
    (void)st;
    ldi L;
    hand_ldi(&L, 7, 5);
    char f[512];
    file_in(f, sizeof f, "sub/hand.exr"); /* the folder is made */
    ldir_err e = {0};
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);
    deepexr_image d;
    assert_int_equal(deepexr_read(f, &d, &e), 0);
    check_same(&L, &d);
    /* a sample unprojects with the stored camera to where the LDI camera puts it */
    v3 p = cam_unproject(&d.c, 3 + 0.5, 2 + 0.5, d.z[d.off[2 * 7 + 3]]);
    v3 q = cam_unproject(&L.c, 3 + 0.5, 2 + 0.5, L.depth[L.off[2 * 7 + 3]]);
    assert_true(v3_len(v3_sub(p, q)) == 0);
    deepexr_free(&d);
    assert_null(d.count);
    /* nothing left behind but the file */
    char tmp[600];
    assert_int_equal(fs_tmp_name(f, tmp, sizeof tmp, &e), 0);
    assert_false(fs_exists(tmp));
    ldi_free(&L);
}

/* An LDI from ldi_build (two views, merging, several layers), and an empty-sample one. */
static void test_roundtrip_built(void **st)
{
    (void)st;
    int w = 16, h = 12;
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, 2.0, 0.0, 0.0, 45.0, w, h, &e), 0);
    float rgb[3 * 16 * 12], depth[16 * 12], depth2[16 * 12];
    for (int p = 0; p < w * h; p++) {
        depth[p] = 1.5f + 0.01f * (float)(p % w);
        depth2[p] = 2.5f + 0.02f * (float)(p / w);
        for (int k = 0; k < 3; k++) rgb[3 * p + k] = (float)((p * 7 + k * 3) % 11) / 11.0f;
    }
    ldi_view v[2] = {{.c = &c, .rgb = rgb, .depth = depth}, {.c = &c, .rgb = rgb, .depth = depth2}};
    ldi L = {0};
    assert_int_equal(ldi_build(&L, &c, v, 2, NULL, &e), 0);
    assert_true(L.stats.max_layers_seen == 2);
    char f[512];
    file_in(f, sizeof f, "built.exr");
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);
    deepexr_image d;
    assert_int_equal(deepexr_read(f, &d, &e), 0);
    check_same(&L, &d);
    deepexr_free(&d);
    ldi_free(&L);

    assert_int_equal(ldi_build(&L, &c, v, 0, NULL, &e), 0); /* no samples at all */
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);     /* overwrites */
    assert_int_equal(deepexr_read(f, &d, &e), 0);
    check_same(&L, &d);
    deepexr_free(&d);
    ldi_free(&L);
}

/* Run cmd, its output into out[n]; the exit status must be 0. */
static void run(const char *cmd, char *out, size_t n)
{
    FILE *pp = popen(cmd, "r");
    assert_non_null(pp);
    size_t got = fread(out, 1, n - 1, pp);
    out[got] = 0;
    assert_int_equal(pclose(pp), 0);
}

/* oiiotool (openimageio-tools) reads the file as a deep image with our channels and counts. */
static void test_oiiotool(void **st)
{
    (void)st;
    if (system("command -v oiiotool >/dev/null 2>&1") != 0) skip();
    ldi L;
    hand_ldi(&L, 6, 4);
    char f[512], cmd[1200], out[8192], want[64];
    file_in(f, sizeof f, "oiio.exr");
    ldir_err e = {0};
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);
    snprintf(cmd, sizeof cmd, "oiiotool --info -v '%s' 2>&1", f);
    run(cmd, out, sizeof out);
    assert_non_null(strstr(out, "deep float openexr"));
    assert_non_null(strstr(out, "channel list: R, G, B, A, Z"));
    assert_non_null(strstr(out, "ldirWorldToCamera"));
    assert_non_null(strstr(out, "worldToCamera: "));
    assert_non_null(strstr(out, "worldToNDC: "));
    snprintf(cmd, sizeof cmd, "oiiotool --stats '%s' 2>&1", f);
    run(cmd, out, sizeof out);
    snprintf(want, sizeof want, "Total deep samples in all pixels: %zu", L.n);
    assert_non_null(strstr(out, want));
    snprintf(want, sizeof want, "Max deep samples in any pixel : 3");
    assert_non_null(strstr(out, want));
    /* and what oiiotool writes back (uncompressed) reads the same */
    char g[512];
    file_in(g, sizeof g, "oiio-copy.exr");
    snprintf(cmd, sizeof cmd, "oiiotool '%s' --compression none -o '%s' 2>&1", f, g);
    run(cmd, out, sizeof out);
    deepexr_image d;
    assert_int_equal(deepexr_read(g, &d, &e), 0);
    assert_int_equal(d.n, L.n);
    assert_memory_equal(d.z, L.depth, L.n * sizeof(float));
    assert_memory_equal(d.rgb, L.rgb, 3 * L.n * sizeof(float));
    deepexr_free(&d);
    ldi_free(&L);
}

/* Byte offset of scanline y's sample count table, from OpenEXR's own chunk table. */
static uint64_t table_offset(const char *f, int y)
{
    exr_context_t ctx;
    assert_int_equal(exr_start_read(&ctx, f, NULL), EXR_ERR_SUCCESS);
    exr_chunk_info_t ci;
    assert_int_equal(exr_read_scanline_chunk_info(ctx, 0, y, &ci), EXR_ERR_SUCCESS);
    exr_finish(&ctx);
    return ci.sample_count_data_offset;
}

static void patch_u32(const char *f, uint64_t at, uint32_t v)
{
    FILE *fp = fopen(f, "r+b");
    assert_non_null(fp);
    unsigned char b[4] = {(unsigned char)v, (unsigned char)(v >> 8), (unsigned char)(v >> 16),
                          (unsigned char)(v >> 24)};
    assert_int_equal(fseek(fp, (long)at, SEEK_SET), 0);
    assert_int_equal(fwrite(b, 1, 4, fp), 4);
    fclose(fp);
}

static void expect_reject(const char *f, int code, const char *what)
{
    deepexr_image d;
    ldir_err e = {0};
    assert_int_equal(deepexr_read(f, &d, &e), code);
    assert_non_null(strstr(e.msg, f));
    if (what) assert_non_null(strstr(e.msg, what));
    assert_null(d.count);
    assert_null(d.rgb);
}

static void test_corrupt(void **st)
{
    (void)st;
    ldi L;
    hand_ldi(&L, 7, 5);
    char f[512];
    file_in(f, sizeof f, "bad.exr");
    ldir_err e = {0};
    /* a decreasing cumulative count */
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);
    uint64_t t = table_offset(f, 2);
    patch_u32(f, t, 3);
    patch_u32(f, t + 4, 1);
    expect_reject(f, LDIR_EFORMAT, "sample count table");
    /* a huge count: rejected before anything that size is allocated */
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);
    patch_u32(f, table_offset(f, 1) + 4 * 6, 0x40000000u);
    expect_reject(f, LDIR_EFORMAT, NULL);
    /* counts that do not match the chunk's data size */
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);
    patch_u32(f, table_offset(f, 4) + 4 * 6, L.off[5 * 7] - L.off[4 * 7] + 1);
    expect_reject(f, LDIR_EFORMAT, "data bytes");
    /* truncated */
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);
    assert_int_equal(truncate(f, (off_t)table_offset(f, 3)), 0);
    expect_reject(f, LDIR_EFORMAT, NULL);
    /* not an EXR */
    assert_int_equal(fs_write_atomic(f, "hello, not an EXR\n", 18, &e), 0);
    expect_reject(f, LDIR_EFORMAT, NULL);
    /* a flat EXR */
    img im;
    const char *names[5] = {"R", "G", "B", "A", "Z"};
    assert_int_equal(img_alloc(&im, 4, 3, 5, names, &e), 0);
    assert_int_equal(img_write(f, &im, NULL, &e), 0);
    img_free(&im);
    expect_reject(f, LDIR_EFORMAT, "deep");
    /* missing */
    file_in(f, sizeof f, "nothing-here.exr");
    expect_reject(f, LDIR_EMISSING, NULL);
    ldi_free(&L);
}

static void test_bad_args(void **st)
{
    (void)st;
    ldi L = {0};
    ldir_err e = {0};
    char f[512];
    file_in(f, sizeof f, "none.exr");
    assert_int_equal(deepexr_write_ldi(f, &L, &e), LDIR_EUSAGE); /* never built */
    assert_false(fs_exists(f));
    file_in(f, sizeof f, "no-such-dir-file");
    hand_ldi(&L, 3, 2);
    assert_int_equal(deepexr_write_ldi("/proc/definitely/not/writable.exr", &L, &e) != 0, 1);
    ldi_free(&L);
}

/* Every allocation of the reader and writer may fail: ENOMEM, nothing leaks (ASan checks). */
static void test_alloc_faults(void **st)
{
    (void)st;
    ldi L;
    hand_ldi(&L, 5, 4);
    char f[512];
    file_in(f, sizeof f, "faults.exr");
    ldir_err e = {0};
    int ok = 0;
    for (long n = 1; n < 50 && !ok; n++) {
        alloc_fail_at(n);
        int rc = deepexr_write_ldi(f, &L, &e);
        alloc_fail_at(0);
        if (rc == 0) ok = 1;
        else assert_int_equal(rc, LDIR_ENOMEM);
    }
    assert_true(ok);
    ok = 0;
    for (long n = 1; n < 50 && !ok; n++) {
        deepexr_image d;
        alloc_fail_at(n);
        int rc = deepexr_read(f, &d, &e);
        alloc_fail_at(0);
        if (rc == 0) {
            ok = 1;
            check_same(&L, &d);
            deepexr_free(&d);
        } else {
            assert_int_equal(rc, LDIR_ENOMEM);
            assert_null(d.count);
        }
    }
    assert_true(ok);
    ldi_free(&L);
}

/* The standard worldToNDC of the file puts every sample back on its pixel (its depth on z of
 * worldToCamera): other tools can place the LDI without ldir's own attributes. */
static void test_standard_camera(void **st)
{
    (void)st;
    ldi L;
    hand_ldi(&L, 6, 4);
    char f[512];
    file_in(f, sizeof f, "std.exr");
    ldir_err e = {0};
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);
    double wc[16], wn[16];
    assert_int_equal(img_read_matrix(f, "worldToCamera", wc, &e), 0);
    assert_int_equal(img_read_matrix(f, "worldToNDC", wn, &e), 0);
    for (size_t p = 0; p < (size_t)L.w * L.h; p++)
        for (uint32_t k = L.off[p]; k < L.off[p + 1]; k++) {
            const double u = (double)(p % (size_t)L.w) + 0.5, v = (double)(p / (size_t)L.w) + 0.5;
            v3 w = cam_unproject(&L.c, u, v, L.depth[k]);
            double q[4], z = 0;
            for (int c = 0; c < 4; c++) q[c] = w.x * wn[c] + w.y * wn[4 + c] + w.z * wn[8 + c] + wn[12 + c];
            z = w.x * wc[2] + w.y * wc[6] + w.z * wc[10] + wc[14];
            assert_true(fabs(q[0] / q[3] * L.w - u) < 1e-4 && fabs(q[1] / q[3] * L.h - v) < 1e-4);
            assert_true(fabs(z - L.depth[k]) < 1e-5);
        }
    ldi_free(&L);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip_hand),
        cmocka_unit_test(test_roundtrip_built),
        cmocka_unit_test(test_oiiotool),
        cmocka_unit_test(test_standard_camera),
        cmocka_unit_test(test_corrupt),
        cmocka_unit_test(test_bad_args),
        cmocka_unit_test(test_alloc_faults),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
