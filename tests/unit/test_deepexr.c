/* test_deepexr.c: LDIs as deep scanline EXR (render/deepexr.h): exact round trips (a hand-made LDI
 * with 0..3 layers per pixel, and one from ldi_build), ZIPS in the header and smaller than NONE,
 * oiiotool sees a deep file, tidy order and OpenEXR's merge of coincident samples, the deep image at
 * a frame's camera against warp_frame, corrupt (raw and compressed), truncated, flat and foreign
 * files are rejected with the file's name, and allocation failures leak nothing. */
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
#include "render/warp.h"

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

/* L in its camera, uncompressed: the count tables lie in the file as they are. */
static int write_none(const char *f, const ldi *L, ldir_err *e)
{
    deepexr_image d;
    int rc = deepexr_from_ldi(L, &d, e);
    if (!rc) rc = deepexr_write(f, &d, DEEPEXR_NONE, e);
    deepexr_free(&d);
    return rc;
}

static exr_compression_t file_compression(const char *f)
{
    exr_context_t ctx;
    exr_compression_t c = EXR_COMPRESSION_LAST_TYPE;
    assert_int_equal(exr_start_read(&ctx, f, NULL), EXR_ERR_SUCCESS);
    assert_int_equal(exr_get_compression(ctx, 0, &c), EXR_ERR_SUCCESS);
    exr_finish(&ctx);
    return c;
}

static long file_size(const char *f)
{
    FILE *fp = fopen(f, "rb");
    assert_non_null(fp);
    fseek(fp, 0, SEEK_END);
    long n = ftell(fp);
    fclose(fp);
    return n;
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
    assert_int_equal(write_none(f, &L, &e), 0);
    uint64_t t = table_offset(f, 2);
    patch_u32(f, t, 3);
    patch_u32(f, t + 4, 1);
    expect_reject(f, LDIR_EFORMAT, "sample count table");
    /* a huge count: rejected before anything that size is allocated */
    assert_int_equal(write_none(f, &L, &e), 0);
    patch_u32(f, table_offset(f, 1) + 4 * 6, 0x40000000u);
    expect_reject(f, LDIR_EFORMAT, NULL);
    /* counts that do not match the chunk's data size */
    assert_int_equal(write_none(f, &L, &e), 0);
    patch_u32(f, table_offset(f, 4) + 4 * 6, L.off[5 * 7] - L.off[4 * 7] + 1);
    expect_reject(f, LDIR_EFORMAT, "scanline 4");
    /* truncated */
    assert_int_equal(write_none(f, &L, &e), 0);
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

/* A two-layer LDI from ldi_build: a near plane over the left half, a far one everywhere. */
static void built_ldi(ldi *L, int w, int h)
{
    cam c;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&c, 2.0, 0.0, 0.0, 45.0, w, h, &e), 0);
    size_t np = (size_t)w * h;
    float *rgb = malloc(3 * np * sizeof(float)), *near = malloc(np * sizeof(float)),
          *far = malloc(np * sizeof(float)), *rgb2 = malloc(3 * np * sizeof(float));
    unsigned char *valid = malloc(np);
    for (size_t p = 0; p < np; p++) {
        int x = (int)(p % (size_t)w), y = (int)(p / (size_t)w);
        near[p] = 1.2f + 0.003f * (float)y;
        far[p] = 2.4f + 0.01f * (float)x;
        valid[p] = x < w / 2;
        for (int k = 0; k < 3; k++) {
            rgb[3 * p + k] = (float)((x * 7 + y * 3 + k * 5) % 13) / 13.0f;
            rgb2[3 * p + k] = (float)((x * 3 + y * 11 + k) % 7) / 7.0f;
        }
    }
    ldi_view v[2] = {{.c = &c, .rgb = rgb, .depth = near, .valid = valid},
                     {.c = &c, .rgb = rgb2, .depth = far}};
    memset(L, 0, sizeof *L);
    assert_int_equal(ldi_build(L, &c, v, 2, NULL, &e), 0);
    assert_true(L->stats.max_layers_seen == 2);
    free(rgb);
    free(rgb2);
    free(near);
    free(far);
    free(valid);
}

/* The file says ZIPS (OpenEXRCore's header), is smaller than the same image uncompressed, reads back
 * exactly, and a damaged compressed chunk is refused. */
static void test_zips(void **st)
{
    (void)st;
    ldi L;
    built_ldi(&L, 48, 32);
    char f[512], g[512];
    file_in(f, sizeof f, "zips.exr");
    file_in(g, sizeof g, "none.exr");
    ldir_err e = {0};
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);
    assert_int_equal(write_none(g, &L, &e), 0);
    assert_int_equal(file_compression(f), EXR_COMPRESSION_ZIPS);
    assert_int_equal(file_compression(g), EXR_COMPRESSION_NONE);
    assert_true(file_size(f) < file_size(g));
    deepexr_image d;
    assert_int_equal(deepexr_read(f, &d, &e), 0);
    check_same(&L, &d);
    deepexr_free(&d);
    /* damage the middle of a compressed data block */
    exr_context_t ctx;
    exr_chunk_info_t ci;
    assert_int_equal(exr_start_read(&ctx, f, NULL), EXR_ERR_SUCCESS);
    assert_int_equal(exr_read_scanline_chunk_info(ctx, 0, 10, &ci), EXR_ERR_SUCCESS);
    exr_finish(&ctx);
    assert_true(ci.packed_size < ci.unpacked_size); /* really compressed */
    patch_u32(f, ci.data_offset + ci.packed_size / 2, 0xdeadbeefu);
    patch_u32(f, ci.data_offset + 2, 0x01234567u);
    expect_reject(f, LDIR_EFORMAT, "scanline 10");
    /* a compressed count table that claims more bytes than the raw table has */
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);
    assert_int_equal(exr_start_read(&ctx, f, NULL), EXR_ERR_SUCCESS);
    assert_int_equal(exr_read_scanline_chunk_info(ctx, 0, 3, &ci), EXR_ERR_SUCCESS);
    exr_finish(&ctx);
    /* chunk layout: int32 y, uint64 table size, uint64 packed size, uint64 unpacked size */
    patch_u32(f, ci.sample_count_data_offset - 24, 48 * 4 + 1);
    expect_reject(f, LDIR_EFORMAT, NULL);
    /* a data block that claims to inflate past deflate's 1032:1: refused as a bad chunk before the
     * sample counts are compared with it (or anything is sized from it) */
    assert_int_equal(deepexr_write_ldi(f, &L, &e), 0);
    assert_int_equal(exr_start_read(&ctx, f, NULL), EXR_ERR_SUCCESS);
    assert_int_equal(exr_read_scanline_chunk_info(ctx, 0, 12, &ci), EXR_ERR_SUCCESS);
    exr_finish(&ctx);
    assert_true(ci.packed_size < ci.unpacked_size);
    patch_u32(f, ci.sample_count_data_offset - 8, (uint32_t)(ci.packed_size * 1040));
    expect_reject(f, LDIR_EFORMAT, "scanline 12: bad chunk");
    ldi_free(&L);
}

/* A deep image by hand: pixel 0 unsorted with two coincident opaque samples, pixel 1 two
 * coincident half-transparent ones, pixel 2 empty, pixel 3 one sample. */
static void test_tidy(void **st)
{
    (void)st;
    deepexr_image d = {0};
    d.w = 4;
    d.h = 1;
    uint32_t count[4] = {4, 2, 0, 1}, off[5] = {0, 4, 6, 6, 7};
    float z[7] = {3.0f, 1.0f, 2.0f, 1.0f, 5.0f, 5.0f, 7.0f};
    float a[7] = {1, 1, 1, 1, 0.5f, 0.5f, 1};
    float rgb[21] = {0.3f, 0.3f, 0.3f, 0.1f, 0.2f, 0.3f, 0.2f, 0.2f, 0.2f, 0.3f, 0.4f, 0.5f,
                     0.5f, 0.25f, 0.0f, 0.1f, 0.25f, 0.4f, 0.9f, 0.8f, 0.7f};
    d.count = count;
    d.off = off;
    d.z = z;
    d.a = a;
    d.rgb = rgb;
    d.n = 7;
    assert_true(deepexr_untidy_pixel(&d) == 0);
    deepexr_tidy(&d);
    assert_true(deepexr_untidy_pixel(&d) == -1);
    assert_int_equal(d.n, 5);
    assert_int_equal(count[0], 3);
    assert_int_equal(count[1], 1);
    assert_int_equal(count[2], 0);
    assert_int_equal(count[3], 1);
    assert_int_equal(off[4], 5);
    /* pixel 0: Z 1 (the mean of the two opaque samples there), 2, 3 */
    assert_true(z[0] == 1.0f && z[1] == 2.0f && z[2] == 3.0f);
    assert_true(fabsf(rgb[0] - 0.2f) < 1e-7f && fabsf(rgb[1] - 0.3f) < 1e-7f && fabsf(rgb[2] - 0.4f) < 1e-7f);
    assert_true(rgb[3] == 0.2f && rgb[6] == 0.3f && a[0] == 1 && a[1] == 1 && a[2] == 1);
    /* pixel 1: two 50 % layers at one depth are one 75 % layer (OpenEXR's merge), colours
     * premultiplied: 0.75 times the mean of their unpremultiplied colours */
    assert_true(z[3] == 5.0f && fabsf(a[3] - 0.75f) < 1e-6f);
    assert_true(fabsf(rgb[9] - 0.75f * (1.0f + 0.2f) / 2) < 1e-6f);
    assert_true(fabsf(rgb[10] - 0.75f * (0.5f + 0.5f) / 2) < 1e-6f);
    assert_true(fabsf(rgb[11] - 0.75f * (0.0f + 0.8f) / 2) < 1e-6f);
    assert_true(z[4] == 7.0f && rgb[12] == 0.9f);
}

/* The deep image at a frame camera holds what the point warp lands in each pixel: tidy, no sample
 * in holes, and its front sample is warp_frame's pixel (colour, Z) wherever the warp's order is
 * exact; elsewhere the frame shows a farther sample than the front one. Written and read back,
 * it keeps the frame camera. */
static void test_frame(void **st)
{
    (void)st;
    ldi L;
    built_ldi(&L, 40, 30);
    cam oc;
    ldir_err e = {0};
    assert_int_equal(cam_turntable(&oc, 2.1, 0.05, 4.0, 45.0, 36, 28, &e), 0);
    warp_out f = {0};
    assert_int_equal(warp_out_init(&f, oc.w, oc.h, &e), 0);
    assert_int_equal(warp_frame(&L, &oc, &f, NULL, &e), 0);
    deepexr_image d;
    assert_int_equal(deepexr_from_frame(&L, &oc, &d, &e), 0);
    assert_int_equal(d.w, oc.w);
    assert_int_equal(d.h, oc.h);
    assert_true(deepexr_untidy_pixel(&d) == -1);
    size_t np = (size_t)oc.w * oc.h, covered = 0, same = 0, multi = 0;
    for (size_t p = 0; p < np; p++) {
        assert_int_equal(d.count[p] > 0, f.a[p] == 1.0f);
        if (!d.count[p]) continue;
        covered++;
        multi += d.count[p] > 1;
        uint32_t k = d.off[p], hit = 0;
        assert_true(d.a[k] == 1.0f);
        assert_true(d.z[k] <= f.z[p]); /* the front sample is the nearest the warp landed */
        for (uint32_t q = k; q < d.off[p + 1]; q++) hit += d.z[q] == f.z[p];
        assert_int_equal(hit, 1); /* the frame's sample is one of the pixel's (or merged into one) */
        same += d.z[k] == f.z[p] && !memcmp(d.rgb + 3 * k, f.rgb + 3 * p, 3 * sizeof(float));
    }
    assert_true(covered > np / 2);
    assert_true(multi > 0); /* both layers reach some pixels */
    /* this frame minifies the LDI (40 -> 36 pixels for the same field of view), so two samples of
     * one surface often share a pixel and the warp's scan order decides which is drawn last */
    assert_true(same * 10 >= covered * 8);
    char g[512];
    file_in(g, sizeof g, "frame.exr");
    assert_int_equal(deepexr_write_frame(g, &L, &oc, &e), 0);
    deepexr_image r;
    assert_int_equal(deepexr_read(g, &r, &e), 0);
    assert_int_equal(r.n, d.n);
    assert_memory_equal(r.z, d.z, d.n * sizeof(float));
    assert_memory_equal(r.count, d.count, np * sizeof(uint32_t));
    assert_true(r.has_cam && r.c.fx == oc.fx && r.c.cx == oc.cx && r.c.w == oc.w);
    assert_memory_equal(&r.c.w2c, &oc.w2c, sizeof oc.w2c);
    deepexr_free(&r);
    deepexr_free(&d);
    /* a frame camera of no size is refused */
    cam bad = oc;
    bad.w = 0;
    assert_int_equal(deepexr_from_frame(&L, &bad, &d, &e), LDIR_ERANGE);
    assert_null(d.count);
    warp_out_free(&f);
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
        cmocka_unit_test(test_zips),
        cmocka_unit_test(test_tidy),
        cmocka_unit_test(test_frame),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
