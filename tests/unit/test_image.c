/* test_image.c: the OpenImageIO wrapper: channel names, row order, NaN, bad files, atomicity. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <signal.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/fsutil.h"
#include "image/image.h"

static char tmpdir[256];

static int setup(void **st)
{
    (void)st;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/ldir_test_image_XXXXXX");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **st)
{
    (void)st;
    fs_remove_tree(tmpdir);
    return 0;
}

/* The 6x5 asymmetric "F" (STYLE.md): exposes flips and transposes. 1 = ink. */
static const char *F_ROWS[5] = {"#####.", "#.....", "####..", "#.....", "#....."};

static void make_f(img *im)
{
    const char *names[] = {"R", "G", "B", "A", "Z"};
    ldir_err e = {0};
    assert_int_equal(img_alloc(im, 6, 5, 5, names, &e), 0);
    for (int j = 0; j < 5; j++)
        for (int i = 0; i < 6; i++) {
            float *p = im->px + (j * 6 + i) * 5;
            int ink = F_ROWS[j][i] == '#';
            p[0] = ink ? 1.0f : 0.0f;      /* R = ink */
            p[1] = (float)i / 8.0f;        /* G encodes x */
            p[2] = (float)j / 8.0f;        /* B encodes y */
            p[3] = 1.0f;
            p[4] = 1.0f + (float)(j * 6 + i);
        }
}

static void test_exr_roundtrip_names_and_rows(void **st)
{
    (void)st;
    img im, back;
    ldir_err e = {0};
    make_f(&im);
    char path[512];
    snprintf(path, sizeof path, "%s/sub/f.exr", tmpdir);
    assert_int_equal(img_write(path, &im, NULL, &e), 0);
    assert_int_equal(img_read(path, &back, 0, &e), 0);
    assert_int_equal(back.w, 6);
    assert_int_equal(back.h, 5);
    assert_int_equal(back.nch, 5);
    /* channel names survive (order may differ: look them up by name) */
    int r = img_channel(&back, "R"), g = img_channel(&back, "G"), b = img_channel(&back, "B"),
        z = img_channel(&back, "Z");
    assert_true(r >= 0 && g >= 0 && b >= 0 && z >= 0 && img_channel(&back, "A") >= 0);
    for (int j = 0; j < 5; j++)
        for (int i = 0; i < 6; i++) {
            const float *p = back.px + (j * 6 + i) * back.nch;
            assert_true(p[r] == (F_ROWS[j][i] == '#' ? 1.0f : 0.0f));
            assert_true(p[g] == (float)i / 8.0f);
            assert_true(p[b] == (float)j / 8.0f);
            assert_true(p[z] == 1.0f + (float)(j * 6 + i));
        }
    img_free(&im);
    img_free(&back);
}

static void test_exr_keeps_nan(void **st)
{
    (void)st;
    img im, back;
    ldir_err e = {0};
    make_f(&im);
    im.px[4] = NAN; /* Z of pixel (0,0) */
    char path[512];
    snprintf(path, sizeof path, "%s/nan.exr", tmpdir);
    assert_int_equal(img_write(path, &im, NULL, &e), 0);
    assert_int_equal(img_read(path, &back, 0, &e), 0);
    assert_true(isnan(back.px[img_channel(&back, "Z")]));
    img_free(&im);
    img_free(&back);
}

/* PNG holds sRGB codes (IEC 61966-2-1) with straight alpha; img_read_linear undoes both. */
static void test_png_rows_and_values(void **st)
{
    (void)st;
    img im, back, codes;
    ldir_err e = {0};
    make_f(&im);
    /* coverage: the last column is a hole, (1, 1) half covered (associated colour) */
    for (int j = 0; j < 5; j++) {
        float *p = im.px + (j * 6 + 5) * 5;
        p[0] = p[1] = p[2] = p[3] = 0.0f;
    }
    float *half = im.px + (1 * 6 + 1) * 5;
    half[0] = 0.25f, half[1] = 0.0803f * 0.5f, half[2] = 0.0f, half[3] = 0.5f;
    char path[512];
    snprintf(path, sizeof path, "%s/f.png", tmpdir);
    assert_int_equal(img_write(path, &im, NULL, &e), 0);
    assert_int_equal(img_read(path, &codes, 0, &e), 0);
    assert_int_equal(img_read_linear(path, &back, 0, &e), 0);
    assert_int_equal(back.w, 6);
    assert_int_equal(back.h, 5);
    assert_int_equal(back.nch, 4);
    assert_string_equal(back.ch[3], "A");
    /* stored codes (IEC 61966-2-1): straight colour 0.25 / 0.5 = 0.5 -> 188, 0.0803 -> 80 (not
     * 20, linear times 255), alpha 0.5 -> 128 as it is; a covered pixel's G = 1/8 -> 99 */
    const float *h = codes.px + (1 * 6 + 1) * 4; /* img_read associates: divide the alpha out */
    assert_int_equal((int)lroundf(h[3] * 255.0f), 128);
    assert_true(fabsf(h[0] / h[3] * 255.0f - 188.0f) <= 1.0f); /* 94 / 128: one code of rounding */
    assert_true(fabsf(h[1] / h[3] * 255.0f - 80.0f) <= 1.0f);
    assert_int_equal((int)lroundf(codes.px[(0 * 6 + 1) * 4 + 1] * 255.0f), 99);
    assert_int_equal((int)lroundf(codes.px[(0 * 6 + 5) * 4 + 3] * 255.0f), 0); /* hole: transparent */
    img_free(&codes);
    for (int j = 0; j < 5; j++)
        for (int i = 0; i < 5; i++) {
            if (i == 1 && j == 1) continue;
            const float *p = back.px + (j * 6 + i) * back.nch;
            const float *q = im.px + (j * 6 + i) * 5;
            /* half a code step of sRGB is at most 0.5 / 255 * 2.28 = 0.0045 in linear (at 1) */
            for (int c = 0; c < 3; c++) assert_true(fabsf(p[c] - q[c]) <= 4.5e-3f);
            assert_true(p[3] == 1.0f);
        }
    for (int j = 0; j < 5; j++) assert_true(back.px[(j * 6 + 5) * 4 + 3] == 0.0f);
    const float *b = back.px + (1 * 6 + 1) * 4;
    assert_true(fabsf(b[3] - 0.5f) <= 0.5f / 255.0f + 1e-6f);
    assert_true(fabsf(b[0] - 0.25f) <= 3.5e-3f); /* associated again: colour and alpha rounding */
    assert_true(fabsf(b[1] - 0.0803f * 0.5f) <= 1e-3f);
    img_free(&im);
    img_free(&back);
}

static int count_entries(const char *dir);

/* 16 bits a channel: the same encoding, 257 times finer. */
static void test_png16(void **st)
{
    (void)st;
    img im, codes, back;
    ldir_err e = {0};
    make_f(&im);
    char path[512];
    snprintf(path, sizeof path, "%s/f16.png", tmpdir);
    img_write_opts o = {.png_bits = 16};
    assert_int_equal(img_write(path, &im, &o, &e), 0);
    assert_int_equal(img_read(path, &codes, 0, &e), 0);
    /* G of pixel (1, 0) is 1/8: sRGB 0.388573 -> 25465 of 65535 */
    assert_int_equal((int)lroundf(codes.px[(0 * 6 + 1) * 4 + 1] * 65535.0f), 25465);
    assert_int_equal(img_read_linear(path, &back, 0, &e), 0);
    for (int p = 0; p < 30; p++)
        for (int c = 0; c < 3; c++) assert_true(fabsf(back.px[p * 4 + c] - im.px[p * 5 + c]) <= 4e-5f);
    img_free(&codes);
    img_free(&back);
    o.png_bits = 12;
    snprintf(path, sizeof path, "%s/f12.png", tmpdir);
    assert_int_equal(img_write(path, &im, &o, &e), LDIR_EUSAGE);
    img_free(&im);
}

/* A failed write (here: the file-size limit, as a full disk would) reaches the caller and
 * leaves no file, neither under the final name nor a temporary one. */
static void test_png_write_failure(void **st)
{
    (void)st;
    const char *names[] = {"R", "G", "B", "A"};
    img im;
    ldir_err e = {0};
    assert_int_equal(img_alloc(&im, 64, 64, 4, names, &e), 0);
    unsigned s = 12345;
    for (int i = 0; i < 64 * 64 * 4; i++) {
        s = s * 1103515245u + 12345u;
        im.px[i] = (float)(s >> 8) / 16777216.0f; /* noise: does not compress below the limit */
    }
    char dir[512], path[600];
    snprintf(dir, sizeof dir, "%s/full", tmpdir);
    snprintf(path, sizeof path, "%s/f.png", dir);
    assert_int_equal(fs_mkdirs(dir, &e), 0);
    struct rlimit old, lim;
    assert_int_equal(getrlimit(RLIMIT_FSIZE, &old), 0);
    void (*oldsig)(int) = signal(SIGXFSZ, SIG_IGN);
    lim = old;
    lim.rlim_cur = 4096;
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &lim), 0);
    for (int bits = 8; bits <= 16; bits += 8) {
        img_write_opts o = {.png_bits = bits};
        memset(&e, 0, sizeof e);
        int rc = img_write(path, &im, &o, &e);
        assert_int_equal(rc, LDIR_EIO);
        assert_non_null(strstr(e.msg, "f.png"));
        assert_int_equal(count_entries(dir), 0);
    }
    memset(&e, 0, sizeof e);
    snprintf(path, sizeof path, "%s/f.exr", dir);
    assert_int_equal(img_write(path, &im, NULL, &e), LDIR_EIO);
    assert_int_equal(count_entries(dir), 0);
    assert_int_equal(setrlimit(RLIMIT_FSIZE, &old), 0);
    signal(SIGXFSZ, oldsig);
    snprintf(path, sizeof path, "%s/f.png", dir);
    assert_int_equal(img_write(path, &im, NULL, &e), 0); /* the limit was the only obstacle */
    assert_int_equal(count_entries(dir), 1);
    img_free(&im);
}

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    int n = 0;
    for (struct dirent *de; d && (de = readdir(d));)
        if (strcmp(de->d_name, ".") && strcmp(de->d_name, "..")) n++;
    if (d) closedir(d);
    return n;
}

static void test_bad_inputs(void **st)
{
    (void)st;
    img im;
    ldir_err e = {0};
    char path[512];
    snprintf(path, sizeof path, "%s/missing.exr", tmpdir);
    assert_int_equal(img_read(path, &im, 0, &e), LDIR_EMISSING);
    assert_non_null(strstr(e.msg, "missing.exr"));
    snprintf(path, sizeof path, "%s/garbage.exr", tmpdir);
    FILE *f = fopen(path, "wb");
    fputs("v/1\x01 this is not an EXR file at all", f);
    fclose(f);
    assert_int_equal(img_read(path, &im, 0, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "garbage.exr"));
    assert_null(im.px);
    /* a size limit is enforced before allocating */
    img big;
    make_f(&big);
    snprintf(path, sizeof path, "%s/big.exr", tmpdir);
    assert_int_equal(img_write(path, &big, NULL, &e), 0);
    assert_int_equal(img_read(path, &im, 29, &e), LDIR_ERANGE);
    img_free(&big);
    /* unknown output format: an error and nothing written */
    char d2[300];
    snprintf(d2, sizeof d2, "%s/fmt", tmpdir);
    fs_mkdirs(d2, &e);
    snprintf(path, sizeof path, "%s/f.xyz", d2);
    make_f(&big);
    assert_int_equal(img_write(path, &big, NULL, &e), LDIR_EUSAGE);
    assert_int_equal(count_entries(d2), 0);
    img_free(&big);
}

/* Rewrite the dataWindow of the EXR at path to (0, 0) - (xmax, ymax); returns 1 if found. */
static int set_data_window(const char *path, int32_t xmax, int32_t ymax)
{
    FILE *f = fopen(path, "r+b");
    if (!f) return 0;
    static unsigned char buf[1 << 16];
    size_t n = fread(buf, 1, sizeof buf, f);
    static const char key[] = "dataWindow\0box2i\0";
    int found = 0;
    for (size_t i = 0; i + sizeof key - 1 + 4 + 16 <= n && !found; i++) {
        if (memcmp(buf + i, key, sizeof key - 1) != 0) continue;
        unsigned char *b = buf + i + sizeof key - 1 + 4; /* after the 4-byte size */
        const int32_t v[4] = {0, 0, xmax, ymax};
        for (int k = 0; k < 4; k++)
            for (int byte = 0; byte < 4; byte++) b[4 * k + byte] = (unsigned char)((uint32_t)v[k] >> (8 * byte));
        fseek(f, 0, SEEK_SET);
        found = fwrite(buf, 1, n, f) == n;
    }
    fclose(f);
    return found;
}

/* A header whose data window is absurd for its file is refused before OpenEXR opens it: OpenEXR
 * sizes its line buffers from the window at open (tests/fuzz/regress/exr/timeout-wide-window:
 * 47 s under the sanitizers). The limit is a side of 16384 pixels, and img_read's pixel budget. */
static void test_exr_window_refused_early(void **st)
{
    (void)st;
    img im, f6;
    ldir_err e = {0};
    char path[512];
    snprintf(path, sizeof path, "%s/window.exr", tmpdir);
    make_f(&f6);
    assert_int_equal(img_write(path, &f6, NULL, &e), 0);
    img_free(&f6);
    assert_int_equal(img_probe(path, &im, &e), 0); /* as written: 6x5 */
    assert_int_equal(im.w, 6);
    assert_true(set_data_window(path, 1048583, 3)); /* 1048584 x 4 */
    assert_int_equal(img_probe(path, &im, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "1048584x4 image is larger than allowed"));
    assert_int_equal(img_read(path, &im, 0, &e), LDIR_ERANGE);
    assert_null(im.px);
    assert_true(set_data_window(path, 16383, 3)); /* 16384 x 4: the largest side passes the walk */
    assert_int_equal(img_probe(path, &im, &e), 0);
    assert_int_equal(im.w, 16384);
    assert_int_equal(img_read(path, &im, 16384 * 4 - 1, &e), LDIR_ERANGE); /* and the pixel budget */
    assert_non_null(strstr(e.msg, "16384x4 image is larger than allowed"));
}

/* A view that is a FIFO or a symlink to /dev/zero never reaches OpenImageIO (its IFF reader
 * seeked through /dev/zero forever; a FIFO blocked in open()), and a file that is not what its
 * extension says is read by that format's reader alone, whose name the message carries. */
static void test_read_only_regular_named_format(void **st)
{
    (void)st;
    img im;
    ldir_err e = {0};
    char path[512];
    alarm(20);
    snprintf(path, sizeof path, "%s/fifo.exr", tmpdir);
    assert_int_equal(mkfifo(path, 0600), 0);
    assert_int_equal(img_read(path, &im, 0, &e), LDIR_EIO);
    assert_non_null(strstr(e.msg, "fifo.exr: not a regular file (a FIFO)"));
    assert_int_equal(img_probe(path, &im, &e), LDIR_EIO);
    snprintf(path, sizeof path, "%s/zero.exr", tmpdir);
    assert_int_equal(symlink("/dev/zero", path), 0);
    assert_int_equal(img_read(path, &im, 0, &e), LDIR_EIO);
    assert_non_null(strstr(e.msg, "zero.exr: not a regular file (a character device)"));
    assert_null(im.px);
    alarm(0);
    /* a PNG named .exr: refused by the EXR reader, not read as a PNG */
    img f6;
    make_f(&f6);
    char png[512];
    snprintf(png, sizeof png, "%s/real.png", tmpdir);
    assert_int_equal(img_write(png, &f6, NULL, &e), 0);
    img_free(&f6);
    assert_int_equal(img_read(png, &im, 0, &e), 0);
    img_free(&im);
    snprintf(path, sizeof path, "%s/png_named.exr", tmpdir);
    assert_int_equal(rename(png, path), 0);
    assert_int_equal(img_read(path, &im, 0, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "png_named.exr: cannot read as openexr"));
    assert_null(im.px);
    snprintf(png, sizeof png, "%s/noext", tmpdir);
    assert_int_equal(rename(path, png), 0);
    assert_int_equal(img_read(png, &im, 0, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "no file extension"));
}

static void test_half_color(void **st)
{
    (void)st;
    img im, back;
    ldir_err e = {0};
    make_f(&im);
    img_write_opts o = {.half_color = 1};
    char path[512];
    snprintf(path, sizeof path, "%s/half.exr", tmpdir);
    assert_int_equal(img_write(path, &im, &o, &e), 0);
    assert_int_equal(img_read(path, &back, 0, &e), 0);
    int z = img_channel(&back, "Z"), g = img_channel(&back, "G");
    /* Z stays float exactly; G (i/8) is exact in half too */
    assert_true(back.px[(4 * 6 + 5) * back.nch + z] == 30.0f);
    assert_true(back.px[(4 * 6 + 5) * back.nch + g] == 5.0f / 8.0f);
    img_free(&im);
    img_free(&back);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_exr_roundtrip_names_and_rows),
        cmocka_unit_test(test_exr_keeps_nan),
        cmocka_unit_test(test_png_rows_and_values),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_exr_window_refused_early),
        cmocka_unit_test(test_half_color),
        cmocka_unit_test(test_png16),
        cmocka_unit_test(test_png_write_failure),
        cmocka_unit_test(test_read_only_regular_named_format),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
