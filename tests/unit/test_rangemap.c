/* test_rangemap.c: the thesis's PPM + range-map files (4.3.1): exact round trips, every malformed
 * case rejected with its own code, and export -> import giving back the view. */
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
#include "capture/rangemap.h"
#include "core/alloc.h"
#include "core/fsutil.h"

#define ROWS 5
#define COLS 7

static char tmpdir[256];

static int setup(void **st)
{
    (void)st;
    snprintf(tmpdir, sizeof tmpdir, "/tmp/ldir_test_rangemap_XXXXXX");
    return mkdtemp(tmpdir) ? 0 : -1;
}

static int teardown(void **st)
{
    (void)st;
    fs_remove_tree(tmpdir);
    return 0;
}

static void tpath(char *out, size_t n, const char *name) { snprintf(out, n, "%s/%s", tmpdir, name); }

static void write_text(const char *path, const char *text, size_t len)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fwrite(text, 1, len, f);
    fclose(f);
}

static void make_rm(rangemap *rm)
{
    ldir_err e = {0};
    assert_int_equal(rangemap_alloc(rm, ROWS, COLS, &e), 0);
    for (int y = 0; y < ROWS; y++)
        for (int x = 0; x < COLS; x++) {
            size_t k = (size_t)y * COLS + (size_t)x;
            rm->flag[k] = (unsigned char)((x + 2 * y) % 3 != 0);
            rm->xyz[3 * k] = (float)x * 0.1f - 0.3f;
            rm->xyz[3 * k + 1] = -(float)y / 3.0f;         /* not a short decimal */
            rm->xyz[3 * k + 2] = 1.0f + 1e-7f * (float)k;  /* differences in the last bits */
        }
}

static void test_roundtrip(void **st)
{
    (void)st;
    char p[512];
    tpath(p, sizeof p, "rt.txt");
    rangemap a, b;
    ldir_err e = {0};
    make_rm(&a);
    assert_int_equal(rangemap_write(p, &a, &e), 0);
    assert_int_equal(rangemap_read(p, &b, &e), 0);
    assert_int_equal(b.rows, ROWS);
    assert_int_equal(b.cols, COLS);
    assert_memory_equal(a.flag, b.flag, ROWS * COLS);
    assert_memory_equal(a.xyz, b.xyz, ROWS * COLS * 3 * sizeof(float));
    rangemap_free(&a);
    rangemap_free(&b);
}

static void test_layout_by_hand(void **st)
{
    (void)st;
    /* 2 rows x 3 columns written by hand: the four images in order, row by row, row 0 first */
    const char *text = "ldir-rangemap 1\nrows 2\ncolumns 3\n"
                       "1 0 1\n0 1 1\n"
                       "1 2 3\n4 5 6\n"
                       "-1 -2 -3\n-4 -5 -6\n"
                       "10 20 30\n40 50 60.5\n";
    char p[512];
    tpath(p, sizeof p, "hand.txt");
    write_text(p, text, strlen(text));
    rangemap rm;
    ldir_err e = {0};
    assert_int_equal(rangemap_read(p, &rm, &e), 0);
    assert_int_equal(rm.rows, 2);
    assert_int_equal(rm.cols, 3);
    /* pixel (column 2, row 1) = index 5 */
    assert_int_equal(rm.flag[5], 1);
    assert_int_equal(rm.flag[3], 0);
    assert_true(rm.xyz[15] == 6.0f && rm.xyz[16] == -6.0f && rm.xyz[17] == 60.5f);
    assert_true(rm.xyz[3] == 2.0f && rm.xyz[4] == -2.0f && rm.xyz[5] == 20.0f);
    rangemap_free(&rm);
}

static void expect_bad(const char *name, const char *text, int code, int line)
{
    char p[512];
    tpath(p, sizeof p, name);
    write_text(p, text, strlen(text));
    rangemap rm;
    ldir_err e = {0};
    assert_int_equal(rangemap_read(p, &rm, &e), code);
    assert_null(rm.flag);
    char want[600];
    if (line > 0) snprintf(want, sizeof want, "%s:%d:", p, line);
    else snprintf(want, sizeof want, "%s:", p);
    if (strncmp(e.msg, want, strlen(want)) != 0) fail_msg("'%s' does not start with '%s'", e.msg, want);
}

static void test_malformed(void **st)
{
    (void)st;
    const char *H = "ldir-rangemap 1\nrows 2\ncolumns 3\n";
    char buf[1024];
    /* truncated inside the Z image */
    snprintf(buf, sizeof buf, "%s1 0 1\n0 1 1\n1 2 3\n4 5 6\n1 2 3\n4 5 6\n1 2 3\n4 5\n", H);
    expect_bad("trunc.txt", buf, LDIR_EFORMAT, 11);
    /* flag 2 on line 5 */
    snprintf(buf, sizeof buf, "%s1 0 1\n0 2 1\n1 2 3\n4 5 6\n1 2 3\n4 5 6\n1 2 3\n4 5 6\n", H);
    expect_bad("flag2.txt", buf, LDIR_ERANGE, 5);
    /* a word where a number should be, on line 7; and NaN */
    snprintf(buf, sizeof buf, "%s1 0 1\n0 1 1\n1 2 3\n4 5 6\n1 abc 3\n4 5 6\n1 2 3\n4 5 6\n", H);
    expect_bad("word.txt", buf, LDIR_ESYNTAX, 8);
    snprintf(buf, sizeof buf, "%s1 0 1\n0 1 1\n1 2 3\n4 5 6\n1 2 3\n4 5 6\n1 2 nan\n4 5 6\n", H);
    expect_bad("nan.txt", buf, LDIR_ESYNTAX, 10);
    /* one number too many */
    snprintf(buf, sizeof buf, "%s1 0 1\n0 1 1\n1 2 3\n4 5 6\n1 2 3\n4 5 6\n1 2 3\n4 5 6 7\n", H);
    expect_bad("extra.txt", buf, LDIR_EFORMAT, 11);
    /* headers: wrong magic, missing rows, rows out of range, version */
    expect_bad("magic.txt", "rangemap 1\nrows 2\ncolumns 3\n1 1 1 1 1 1\n", LDIR_EFORMAT, 1);
    expect_bad("ver.txt", "ldir-rangemap 3\nrows 2\ncolumns 3\n", LDIR_EFORMAT, 1);
    expect_bad("norows.txt", "ldir-rangemap 1\ncolumns 3\nrows 2\n", LDIR_EFORMAT, 2);
    expect_bad("zero.txt", "ldir-rangemap 1\nrows 0\ncolumns 3\n", LDIR_ERANGE, 2);
    expect_bad("huge.txt", "ldir-rangemap 1\nrows 99999999999\ncolumns 3\n", LDIR_ERANGE, 2);
    /* a header that promises more than the file holds is refused before allocating */
    expect_bad("promise.txt", "ldir-rangemap 1\nrows 16000\ncolumns 16000\n0 0\n", LDIR_EFORMAT, 0);
}

static void test_ppm(void **st)
{
    (void)st;
    char p[512];
    ldir_err e = {0};
    unsigned char px[4 * 3 * 3], *back;
    for (int k = 0; k < (int)sizeof px; k++) px[k] = (unsigned char)(k * 37 % 256);
    tpath(p, sizeof p, "a.ppm");
    assert_int_equal(rangemap_ppm_write(p, 4, 3, px, &e), 0);
    int w, h;
    assert_int_equal(rangemap_ppm_read(p, &w, &h, &back, &e), 0);
    assert_int_equal(w, 4);
    assert_int_equal(h, 3);
    assert_memory_equal(back, px, sizeof px);
    ldir_free(back);
    /* comments in the header, pixel bytes that look like whitespace */
    unsigned char hand[64];
    int n = snprintf((char *)hand, sizeof hand, "P6\n# made by hand\n2 1\n255\n");
    unsigned char pix[6] = {'\n', ' ', '#', 0, 255, 9};
    memcpy(hand + n, pix, 6);
    tpath(p, sizeof p, "hand.ppm");
    write_text(p, (const char *)hand, (size_t)n + 6);
    assert_int_equal(rangemap_ppm_read(p, &w, &h, &back, &e), 0);
    assert_int_equal(w, 2);
    assert_memory_equal(back, pix, 6);
    ldir_free(back);
    /* malformed */
    const char *bad[][2] = {{"P3\n2 1\n255\n1 2 3 4 5 6\n", "P6"},
                            {"P6\n2 1\n65535\n123456789012", "maxval"},
                            {"P6\n2 1\n255\n12345", "pixel bytes"},
                            {"P6\n2 1\n255\n1234567", "pixel bytes"},
                            {"P6\n0 1\n255\n", "size"},
                            {"P6\n2\n", "header"}};
    for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
        tpath(p, sizeof p, "bad.ppm");
        write_text(p, bad[i][0], strlen(bad[i][0]));
        back = NULL;
        int rc = rangemap_ppm_read(p, &w, &h, &back, &e);
        assert_true(rc == LDIR_EFORMAT || rc == LDIR_ERANGE);
        assert_null(back);
        if (!strstr(e.msg, bad[i][1]) || !strstr(e.msg, "bad.ppm"))
            fail_msg("case %zu: '%s'", i, e.msg);
    }
}

/* Synthetic views of a plane z = 0 seen by turntable cameras: export, then import, compare. */
static void make_views(const char *dir, dataset *ds, dataset_pixels px[2])
{
    ldir_err e = {0};
    assert_int_equal(fs_mkdirs(dir, &e), 0);
    assert_int_equal(dataset_alloc(ds, 2, &e), 0);
    ds->ncircles = 1;
    ds->circles[0] = (dataset_circle){3.0, 0.5, 2, 2};
    for (int i = 0; i < 2; i++) {
        dataset_view *v = &ds->views[i];
        v->id = i;
        v->sparse = i == 0;
        v->azimuth = 10.0 + 30.0 * i;
        assert_int_equal(cam_turntable(&v->cam, 3.0, 0.5, v->azimuth, 40, COLS, ROWS, &e), 0);
        snprintf(v->file, sizeof v->file, "%04d", i);
        assert_int_equal(dataset_pixels_alloc(&px[i], COLS, ROWS, 0, &e), 0);
        for (int y = 0; y < ROWS; y++)
            for (int x = 0; x < COLS; x++) {
                size_t k = (size_t)y * COLS + (size_t)x;
                if (x == y) continue; /* no return on the diagonal */
                v3 p = cam_unproject(&v->cam, x + 0.5, y + 0.5, 2.0 + 0.1 * x);
                px[i].valid[k] = 1;
                px[i].depth[k] = (float)(2.0 + 0.1 * x);
                px[i].pos[3 * k] = (float)p.x;
                px[i].pos[3 * k + 1] = (float)p.y;
                px[i].pos[3 * k + 2] = (float)p.z;
                px[i].rgb[3 * k] = (float)x / 6.0f;
                px[i].rgb[3 * k + 1] = (float)y / 4.0f;
                px[i].rgb[3 * k + 2] = 0.5f;
            }
        assert_int_equal(rangemap_export_view(dir, i, &px[i], &v->cam, &e), 0);
    }
    char poses[600];
    snprintf(poses, sizeof poses, "%s/%s", dir, RANGEMAP_POSES);
    assert_int_equal(dataset_write_index(poses, DATASET_POSES_MAGIC, ds, &e), 0);
}

static void test_export_import(void **st)
{
    (void)st;
    char dir[512], out[512];
    tpath(dir, sizeof dir, "scan");
    tpath(out, sizeof out, "imported");
    dataset src, ds;
    dataset_pixels px[2];
    make_views(dir, &src, px);
    ldir_err e = {0};
    rangemap_import_opts o = {0};
    int n = 0;
    assert_int_equal(rangemap_import(dir, out, &o, &n, &e), 0);
    assert_int_equal(n, 2);
    assert_int_equal(dataset_open(out, &ds, &e), 0);
    for (int i = 0; i < 2; i++) {
        assert_int_equal(ds.views[i].sparse, i == 0);
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++)
                assert_true(ds.views[i].cam.w2c.m[r][c] == src.views[i].cam.w2c.m[r][c]);
        dataset_pixels got;
        assert_int_equal(dataset_load_view(&ds, i, &got, &e), 0);
        for (int k = 0; k < ROWS * COLS; k++) {
            assert_int_equal(got.valid[k], px[i].valid[k]);
            if (!got.valid[k]) continue;
            for (int c = 0; c < 3; c++) {
                assert_true(fabsf(got.pos[3 * k + c] - px[i].pos[3 * k + c]) < 1e-5f);
                /* 8-bit colour: within half a step */
                assert_true(fabsf(got.rgb[3 * k + c] - px[i].rgb[3 * k + c]) <= 0.5f / 255.0f + 1e-6f);
            }
            assert_true(fabsf(got.depth[k] - px[i].depth[k]) < 1e-5f);
        }
        dataset_pixels_free(&got);
    }
    dataset_close(&ds);
    /* an existing dataset is kept without force */
    assert_int_equal(rangemap_import(dir, out, &o, &n, &e), LDIR_EIO);
    /* size mismatch between the PPM and the pose: import fails, names the file, leaves nothing */
    fs_remove_tree(out);
    unsigned char small[3 * 3 * 3] = {0};
    char ppm[600];
    snprintf(ppm, sizeof ppm, "%s/0001.ppm", dir);
    assert_int_equal(rangemap_ppm_write(ppm, 3, 3, small, &e), 0);
    assert_int_equal(rangemap_import(dir, out, &o, &n, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "0001.ppm"));
    assert_false(fs_exists(out));
    /* PPM fine, range map of another size */
    unsigned char *rgb8 = calloc(ROWS * COLS, 3);
    assert_int_equal(rangemap_ppm_write(ppm, COLS, ROWS, rgb8, &e), 0);
    free(rgb8);
    rangemap rm;
    assert_int_equal(rangemap_alloc(&rm, ROWS, COLS + 1, &e), 0);
    char txt[600];
    snprintf(txt, sizeof txt, "%s/0001.txt", dir);
    assert_int_equal(rangemap_write(txt, &rm, &e), 0);
    rangemap_free(&rm);
    assert_int_equal(rangemap_import(dir, out, &o, &n, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "0001.txt"));
    assert_false(fs_exists(out));
    for (int i = 0; i < 2; i++) dataset_pixels_free(&px[i]);
    dataset_close(&src);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip),
        cmocka_unit_test(test_layout_by_hand),
        cmocka_unit_test(test_malformed),
        cmocka_unit_test(test_ppm),
        cmocka_unit_test(test_export_import),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
