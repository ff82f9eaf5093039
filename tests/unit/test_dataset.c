/* test_dataset.c: views.txt and view EXRs: exact round trip, and each kind of corruption gives its
 * own error code and a message naming the file (and line). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "data/dataset.h"
#include "core/alloc.h"
#include "core/checksum.h"
#include "core/fsutil.h"
#include "synth_dataset.h"

#define W 6
#define H 5
#define NV 3

static char tmpdir[256];
static char dsdir[512];

/* Pixel values that encode view, x and y (exposes flips, transposes, view mix-ups). */
static void fill_pixels(dataset_pixels *p, int view)
{
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++) {
            size_t k = (size_t)y * W + (size_t)x;
            int valid = !(x == 5 && y < 2) && !(x == 0 && y == 4);
            p->valid[k] = (unsigned char)valid;
            if (!valid) continue;
            p->rgb[3 * k] = (float)x / 7.0f;
            p->rgb[3 * k + 1] = (float)y / 9.0f;
            p->rgb[3 * k + 2] = (float)view / 3.0f + 0.01f;
            p->depth[k] = 1.0f + 0.1f * (float)x + 0.013f * (float)y + (float)view;
            p->pos[3 * k] = -0.3f + 0.01f * (float)x;
            p->pos[3 * k + 1] = 1e-3f * (float)y;
            p->pos[3 * k + 2] = 2.5f + (float)view;
            if (p->nrm) {
                p->nrm[3 * k] = 0.6f;
                p->nrm[3 * k + 1] = -0.8f;
                p->nrm[3 * k + 2] = 0.0f;
            }
        }
}

/* synth_fill_fn: fill_pixels for the view's id. */
static void fill_view(dataset_pixels *px, const dataset_view *v, const void *ctx)
{
    (void)ctx;
    fill_pixels(px, v->id);
}

/* A dataset of NV views on one circle, sparse every 2nd, awkward azimuths. */
static void make_dataset(const char *dir, int with_normals)
{
    const synth_opts o = {.nv = NV, .w = W, .h = H, .radius = 2.7182818284590451,
                          .height = 0.123456789012345678, .fov = 37.1, .sparse_every = 2,
                          .az_turn = 7.0, .az0 = 1.0 / 3.0, .normals = with_normals,
                          .fill = fill_view};
    synth_dataset_write(dir, &o);
}

static int setup(void **st)
{
    (void)st;
    return synth_tmpdir("dataset", tmpdir, sizeof tmpdir, dsdir, sizeof dsdir);
}

static int teardown(void **st)
{
    (void)st;
    fs_remove_tree(tmpdir);
    return 0;
}

static char *read_text(const char *path)
{
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    static char buf[65536];
    size_t n = fread(buf, 1, sizeof buf - 1, f);
    fclose(f);
    buf[n] = 0;
    return strdup(buf);
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    fputs(text, f);
    fclose(f);
}

/* 1-based line of the first line starting with prefix. */
static int line_of(const char *text, const char *prefix)
{
    int line = 1;
    for (const char *p = text; *p;) {
        if (strncmp(p, prefix, strlen(prefix)) == 0) return line;
        const char *nl = strchr(p, '\n');
        if (!nl) break;
        p = nl + 1;
        line++;
    }
    fail_msg("no line starts with '%s'", prefix);
    return 0;
}

/* Write dsdir's views.txt again, summing the view files as they are now: a test that replaces a
 * view on purpose reaches the checks behind the checksum. */
static void restamp(void)
{
    ldir_err e = {0};
    dataset ds;
    char path[1024];
    snprintf(path, sizeof path, "%s/views.txt", dsdir);
    assert_int_equal(dataset_read_index(path, DATASET_MAGIC, &ds, &e), 0);
    assert_int_equal(dataset_write_index(path, DATASET_MAGIC, &ds, &e), 0);
    dataset_close(&ds);
}

/* Turn dsdir's views.txt into a version 1 index (an older ldir's): no CRC after the file names,
 * no checksum line. */
static void strip_sums(void)
{
    char path[1024];
    snprintf(path, sizeof path, "%s/views.txt", dsdir);
    char *text = read_text(path), *out = malloc(strlen(text) + 1), *o = out;
    for (char *line = text; *line;) {
        char *nl = strchr(line, '\n');
        size_t n = nl ? (size_t)(nl - line) : strlen(line);
        if (strncmp(line, "ldir-views 2", 12) == 0) {
            o += sprintf(o, "ldir-views 1");
        } else if (strncmp(line, "checksum ", 9) == 0) {
            n = 0;
        } else {
            size_t keep = n;
            if (strncmp(line, "view ", 5) == 0)
                while (keep > 0 && line[keep - 1] != ' ') keep--; /* drop " CRC" */
            if (strncmp(line, "view ", 5) == 0) keep--;
            memcpy(o, line, keep);
            o += keep;
        }
        if (n || strncmp(line, "checksum ", 9) != 0) *o++ = '\n';
        if (!nl) break;
        line = nl + 1;
    }
    *o = 0;
    write_text(path, out);
    free(text);
    free(out);
}

static void test_roundtrip_exact(void **st)
{
    (void)st;
    ldir_err e = {0};
    make_dataset(dsdir, 0);
    dataset ds;
    assert_int_equal(dataset_open(dsdir, &ds, &e), 0);
    assert_int_equal(ds.nviews, NV);
    assert_int_equal(ds.nsparse, 2);
    assert_int_equal(ds.ncircles, 1);
    assert_true(ds.circles[0].radius == 2.7182818284590451);
    assert_true(ds.circles[0].height == 0.123456789012345678);
    assert_int_equal(ds.circles[0].dense, NV);
    assert_int_equal(ds.circles[0].sparse_every, 2);
    for (int i = 0; i < NV; i++) {
        const dataset_view *v = &ds.views[i];
        cam want;
        double az = i * 360.0 / 7.0 + 1.0 / 3.0;
        assert_int_equal(cam_turntable(&want, 2.7182818284590451, 0.123456789012345678, az, 37.1,
                                       W, H, &e), 0);
        assert_int_equal(v->id, i);
        assert_int_equal(v->sparse, i % 2 == 0);
        assert_true(v->azimuth == az); /* %.17g: exact */
        assert_int_equal(v->cam.w, W);
        assert_int_equal(v->cam.h, H);
        assert_true(v->cam.fx == want.fx && v->cam.fy == want.fy);
        assert_true(v->cam.cx == want.cx && v->cam.cy == want.cy);
        for (int r = 0; r < 4; r++)
            for (int c = 0; c < 4; c++) assert_true(v->cam.w2c.m[r][c] == want.w2c.m[r][c]);
        dataset_pixels px, ref;
        assert_int_equal(dataset_load_view(&ds, i, &px, &e), 0);
        assert_null(px.nrm);
        assert_int_equal(dataset_pixels_alloc(&ref, W, H, 0, &e), 0);
        fill_pixels(&ref, i);
        size_t n = (size_t)W * H;
        assert_memory_equal(px.valid, ref.valid, n);
        assert_memory_equal(px.rgb, ref.rgb, n * 3 * sizeof(float));
        assert_memory_equal(px.depth, ref.depth, n * sizeof(float));
        assert_memory_equal(px.pos, ref.pos, n * 3 * sizeof(float));
        dataset_pixels_free(&px);
        dataset_pixels_free(&ref);
    }
    /* the sparse set's size is that of its own files */
    struct stat s0, s2;
    assert_int_equal(stat(ds.views[0].path, &s0), 0);
    assert_int_equal(stat(ds.views[2].path, &s2), 0);
    assert_true(dataset_bytes(&ds, 1) == (int64_t)(s0.st_size + s2.st_size));
    assert_true(dataset_bytes(&ds, 0) > dataset_bytes(&ds, 1));
    dataset_close(&ds);
}

static void test_normals_roundtrip(void **st)
{
    (void)st;
    ldir_err e = {0};
    make_dataset(dsdir, 1);
    dataset ds;
    assert_int_equal(dataset_open(dsdir, &ds, &e), 0);
    dataset_pixels px;
    assert_int_equal(dataset_load_view(&ds, 1, &px, &e), 0);
    assert_non_null(px.nrm);
    assert_true(px.nrm[3 * 7] == 0.6f && px.nrm[3 * 7 + 1] == -0.8f);
    /* an invalid pixel (5, 0) comes back all zero */
    assert_int_equal(px.valid[5], 0);
    assert_true(px.nrm[15] == 0 && px.pos[15] == 0 && px.depth[5] == 0);
    dataset_pixels_free(&px);
    dataset_close(&ds);
}

/* Replace the first occurrence of from by to in views.txt, then dataset_open must fail with code
 * and a message "views.txt:LINE:" (LINE where want_prefix starts; 0 = no line check). */
static void expect_index_error(const char *from, const char *to, int code, const char *line_prefix)
{
    make_dataset(dsdir, 0);
    char path[1024];
    snprintf(path, sizeof path, "%s/views.txt", dsdir);
    char *text = read_text(path);
    char *hit = strstr(text, from);
    assert_non_null(hit);
    size_t out_len = strlen(text) - strlen(from) + strlen(to) + 1;
    char *mod = malloc(out_len);
    snprintf(mod, out_len, "%.*s%s%s", (int)(hit - text), text, to, hit + strlen(from));
    write_text(path, mod);
    ldir_err e = {0};
    dataset ds;
    assert_int_equal(dataset_open(dsdir, &ds, &e), code);
    assert_int_equal(e.code, code);
    char want[1200];
    snprintf(want, sizeof want, "%s:%d:", path, line_of(mod, line_prefix));
    if (strncmp(e.msg, want, strlen(want)) != 0) fail_msg("message '%s' does not start with '%s'", e.msg, want);
    free(text);
    free(mod);
}

static void test_corrupt_index(void **st)
{
    (void)st;
    expect_index_error("ldir-views 2", "ldir-views 3", LDIR_EFORMAT, "ldir-views");
    expect_index_error("ldir-views 2", "lidr-views 2", LDIR_EFORMAT, "lidr-views");
    /* version 1 has no checksum column: a version 2 view line is one token too long for it */
    expect_index_error("ldir-views 2", "ldir-views 1", LDIR_ESYNTAX, "view 0 ");
    /* counts: the views line disagrees with the circles; a view line is missing */
    expect_index_error("views 3", "views 4", LDIR_ERANGE, "views 4");
    expect_index_error("\nview 2 ", "\n# view 2 ", LDIR_EFORMAT, "views 3");
}

static void test_corrupt_numbers(void **st)
{
    (void)st;
    /* fx of view 1 becomes nan: its 8th token (views share fx, so replace within its line) */
    make_dataset(dsdir, 0);
    char path[1024];
    snprintf(path, sizeof path, "%s/views.txt", dsdir);
    char *text = read_text(path);
    char *v1 = strstr(text, "\nview 1 ") + 1;
    char *t = v1;
    for (int k = 0; k < 7; k++) t = strchr(t, ' ') + 1; /* start of token 7 (fx) */
    char *end = strchr(t, ' ');
    char from[512], to[512];
    snprintf(from, sizeof from, "%.*s", (int)(end - v1), v1);
    snprintf(to, sizeof to, "%.*snan", (int)(t - v1), v1);
    free(text);
    expect_index_error(from, to, LDIR_ESYNTAX, "view 1 ");
    expect_index_error("view 1 dense", "view 1 medium", LDIR_ESYNTAX, "view 1 ");
    expect_index_error("view 2 sparse", "view 7 sparse", LDIR_ERANGE, "view 7 ");
}

static void test_non_rigid(void **st)
{
    (void)st;
    /* view 0 at azimuth 1/3 deg: its first matrix entry is cos(az) ~ 0.99998; scale it */
    make_dataset(dsdir, 0);
    char path[1024];
    snprintf(path, sizeof path, "%s/views.txt", dsdir);
    char *text = read_text(path);
    char *v0 = strstr(text, "\nview 0 ") + 1;
    char *t = v0;
    for (int k = 0; k < 11; k++) t = strchr(t, ' ') + 1; /* token 11: m00 */
    char *end = strchr(t, ' ');
    char m00[64], twice[64];
    snprintf(m00, sizeof m00, " %.*s ", (int)(end - t), t);
    double v = atof(t);
    snprintf(twice, sizeof twice, " %.17g ", 2 * v);
    free(text);
    expect_index_error(m00, twice, LDIR_EDEGENERATE, "view 0 ");
}

static void test_missing_file(void **st)
{
    (void)st;
    make_dataset(dsdir, 0);
    char path[1024], exr[1024];
    snprintf(path, sizeof path, "%s/views.txt", dsdir);
    snprintf(exr, sizeof exr, "%s/dense/0001.exr", dsdir);
    assert_int_equal(unlink(exr), 0);
    ldir_err e = {0};
    dataset ds;
    assert_int_equal(dataset_open(dsdir, &ds, &e), LDIR_EMISSING);
    char *text = read_text(path);
    char want[1200];
    snprintf(want, sizeof want, "%s:%d:", path, line_of(text, "view 1 "));
    assert_true(strncmp(e.msg, want, strlen(want)) == 0);
    assert_non_null(strstr(e.msg, "dense/0001.exr"));
    free(text);
    /* an index pointing outside its folder is refused */
    expect_index_error("dense/0002.exr", "../0002.exr", LDIR_ERANGE, "view 2 ");
}

static void write_img(const char *path, int w, int h, const char *const *names, int nch, float a)
{
    img im;
    ldir_err e = {0};
    assert_int_equal(img_alloc(&im, w, h, nch, names, &e), 0);
    for (int k = 0; k < w * h; k++) {
        for (int c = 0; c < nch; c++) im.px[k * nch + c] = 0.5f;
        im.px[k * nch + 3] = a;
    }
    assert_int_equal(img_write(path, &im, NULL, &e), 0);
    img_free(&im);
}

static void expect_view_error(int code, const char *what)
{
    restamp(); /* the view was replaced on purpose: its new checksum, to reach the check behind */
    ldir_err e = {0};
    dataset ds;
    assert_int_equal(dataset_open(dsdir, &ds, &e), 0);
    dataset_pixels px;
    assert_int_equal(dataset_load_view(&ds, 1, &px, &e), code);
    assert_non_null(strstr(e.msg, "0001.exr"));
    if (!strstr(e.msg, what)) fail_msg("'%s' does not mention '%s'", e.msg, what);
    assert_null(px.rgb);
    /* the neighbours still load */
    assert_int_equal(dataset_load_view(&ds, 0, &px, &e), 0);
    dataset_pixels_free(&px);
    dataset_close(&ds);
}

static void test_bad_view_exr(void **st)
{
    (void)st;
    static const char *const all[] = {"R", "G", "B", "A", "Z", "P.X", "P.Y", "P.Z"};
    static const char *const no_py[] = {"R", "G", "B", "A", "Z", "P.X", "P.Z"};
    char exr[1024];
    make_dataset(dsdir, 0);
    snprintf(exr, sizeof exr, "%s/dense/0001.exr", dsdir);
    /* larger than views.txt says: refused before the pixels are read; smaller: after */
    char want[64];
    write_img(exr, W + 1, H, all, 8, 1.0f);
    snprintf(want, sizeof want, "resolution %dx%d, views.txt says %dx%d", W + 1, H, W, H);
    expect_view_error(LDIR_EFORMAT, want);
    write_img(exr, W, H - 1, all, 8, 1.0f);
    snprintf(want, sizeof want, "resolution %dx%d, views.txt says %dx%d", W, H - 1, W, H);
    expect_view_error(LDIR_EFORMAT, want);
    write_img(exr, W, H, no_py, 7, 1.0f);
    expect_view_error(LDIR_EFORMAT, "P.Y");
    write_img(exr, W, H, all, 8, 0.5f);
    expect_view_error(LDIR_ERANGE, "A = 0.5");
    /* NaN in a valid pixel */
    img im;
    ldir_err e = {0};
    write_img(exr, W, H, all, 8, 1.0f);
    assert_int_equal(img_read(exr, &im, 0, &e), 0);
    im.px[(2 * W + 3) * 8 + img_channel(&im, "P.Y")] = NAN;
    assert_int_equal(img_write(exr, &im, NULL, &e), 0);
    img_free(&im);
    expect_view_error(LDIR_ERANGE, "(3, 2)");
    /* outside the physical ranges: a flipped exponent bit in R, a point 1e6 m out, a depth of 1e30 */
    static const struct { const char *ch; float v; const char *what; } out[] = {
        {"R", 2.9e38f, "R = 2.9e+38 is not in [0, 1]"},
        {"B", -0.5f, "B = -0.5 is not in [0, 1]"},
        {"P.X", 1e6f, "P.X = 1e+06 is more than"},
        {"Z", 1e30f, "depth 1e+30 is not in"},
    };
    for (size_t k = 0; k < sizeof out / sizeof out[0]; k++) {
        write_img(exr, W, H, all, 8, 1.0f);
        assert_int_equal(img_read(exr, &im, 0, &e), 0);
        im.px[(1 * W + 2) * 8 + img_channel(&im, out[k].ch)] = out[k].v;
        assert_int_equal(img_write(exr, &im, NULL, &e), 0);
        img_free(&im);
        expect_view_error(LDIR_ERANGE, out[k].what);
    }
}

/* Token k (0-based) of the line that starts with prefix in views.txt, as from/to strings for
 * expect_index_error: the line up to and including the token, and the same with it replaced. */
static void edit_token(const char *prefix, int k, const char *(*edit)(const char *tok), char *from,
                       char *to, size_t n)
{
    make_dataset(dsdir, 0);
    char path[1024];
    snprintf(path, sizeof path, "%s/views.txt", dsdir);
    char *text = read_text(path);
    char *line = strstr(text, prefix);
    assert_non_null(line);
    char *t = line;
    for (int i = 0; i < k; i++) t = strchr(t, ' ') + 1;
    char *end = strpbrk(t, " \n");
    char tok[256];
    snprintf(tok, sizeof tok, "%.*s", (int)(end - t), t);
    snprintf(from, n, "%.*s", (int)(end - line), line);
    snprintf(to, n, "%.*s%s", (int)(t - line), line, edit(tok));
    free(text);
}

static const char *edit_file1(const char *tok)
{
    (void)tok;
    return "dense/0001.exr";
}

/* The index's redundant fields that hold for every dataset are cross-checked (issue 21 item 7):
 * a set flag against sparse_every, two views naming one EXR. Each is refused at its line. */
static void test_redundant_fields(void **st)
{
    (void)st;
    char from[2048], to[2048];
    expect_index_error("view 1 dense", "view 1 sparse", LDIR_ERANGE, "view 1 ");
    expect_index_error("view 2 sparse", "view 2 dense", LDIR_ERANGE, "view 2 ");
    edit_token("\nview 2 ", 27, edit_file1, from, to, sizeof from); /* its file */
    expect_index_error(from, to, LDIR_ERANGE, "view 2 ");
}

/* edit_token edits: the number plus one; a comment line in front of the line. */
static const char *edit_plus1(const char *tok)
{
    static char out[64];
    snprintf(out, sizeof out, "%.17g", atof(tok) + 1.0);
    return out;
}

static const char *edit_comment(const char *tok)
{
    static char out[300];
    snprintf(out, sizeof out, "# a comment\n%s", tok);
    return out;
}

/* Flip one bit of byte k of the file. */
static void flip_byte(const char *path, long k)
{
    FILE *f = fopen(path, "r+b");
    assert_non_null(f);
    assert_int_equal(fseek(f, k, SEEK_SET), 0);
    int c = fgetc(f);
    assert_true(c >= 0);
    assert_int_equal(fseek(f, k, SEEK_SET), 0);
    fputc(c ^ 0x10, f);
    fclose(f);
}

/* The integrity layer (issue 21 item 7): every view's CRC-32 in views.txt, verified when it is read
 * and by dataset_check_views; the index's own checksum catches an edit that still parses. */
static void test_checksums(void **st)
{
    (void)st;
    ldir_err e = {0};
    dataset ds;
    char exr[1024], path[1024];
    make_dataset(dsdir, 0);
    snprintf(exr, sizeof exr, "%s/dense/0001.exr", dsdir);
    snprintf(path, sizeof path, "%s/views.txt", dsdir);
    assert_int_equal(dataset_open(dsdir, &ds, &e), 0);
    assert_int_equal(ds.has_sums, 1);
    uint32_t crc = 0;
    assert_int_equal(cksum_file(exr, &crc, NULL, &e), 0);
    assert_true(ds.views[1].crc == crc);
    assert_int_equal(dataset_check_views(&ds, 0, &e), 0);
    dataset_close(&ds);
    /* one bit of a view (inside its compressed pixels, where the EXR still decodes) */
    struct stat sb;
    assert_int_equal(stat(exr, &sb), 0);
    flip_byte(exr, (long)sb.st_size - 20);
    assert_int_equal(dataset_open(dsdir, &ds, &e), 0); /* open reads no view */
    dataset_pixels px;
    assert_int_equal(dataset_load_view(&ds, 1, &px, &e), LDIR_EFORMAT);
    char want[1400];
    snprintf(want, sizeof want, "%s: checksum mismatch (index says %08x, file has ", exr, (unsigned)crc);
    if (strncmp(e.msg, want, strlen(want)) != 0) fail_msg("'%s' does not start with '%s'", e.msg, want);
    assert_null(px.rgb);
    /* before a job: the dense set holds view 1, the sparse set (views 0, 2) does not */
    assert_int_equal(dataset_check_views(&ds, 0, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "0001.exr: checksum mismatch"));
    assert_int_equal(dataset_check_views(&ds, 1, &e), 0);
    dataset_close(&ds);
    /* edits of views.txt that keep every rule: a focal length, an azimuth by a degree, the
     * circle's radius, a comment line */
    static const struct { const char *prefix; int tok; const char *(*edit)(const char *); } edits[] = {
        {"\nview 1 ", 7, edit_plus1}, {"\nview 1 ", 4, edit_plus1}, {"\ncircle 0 ", 2, edit_plus1},
        {"circles ", 0, edit_comment}};
    for (size_t k = 0; k < sizeof edits / sizeof edits[0]; k++) {
        char from[2048], to[2048];
        edit_token(edits[k].prefix, edits[k].tok, edits[k].edit, from, to, sizeof from);
        char *text = read_text(path), *hit = strstr(text, from);
        assert_non_null(hit);
        char *mod = malloc(strlen(text) + strlen(to) + 1);
        sprintf(mod, "%.*s%s%s", (int)(hit - text), text, to, hit + strlen(from));
        write_text(path, mod);
        free(mod);
        free(text);
        assert_int_equal(dataset_open(dsdir, &ds, &e), LDIR_EFORMAT);
        snprintf(want, sizeof want, "%s: checksum mismatch (index says ", path);
        if (strncmp(e.msg, want, strlen(want)) != 0) fail_msg("'%s' does not start with '%s'", e.msg, want);
    }
    /* the checksum line: cut off, not last, not hex */
    make_dataset(dsdir, 0);
    char *text = read_text(path);
    *strstr(text, "\nchecksum ") = 0; /* cut before its last line */
    write_text(path, text);
    free(text);
    assert_int_equal(dataset_open(dsdir, &ds, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "views.txt: file ends before its 'checksum' line"));
    expect_index_error("\nchecksum ", "\nchecksum zz", LDIR_ESYNTAX, "checksum");
    expect_index_error("\nview 2 ", "\nchecksum 00000000\nview 2 ", LDIR_EFORMAT, "views 3");
}

/* A version 1 index (no checksums) still opens; dataset_check_views then reads every view whole,
 * so damage inside the physical ranges' reach is found before a job starts. */
static void test_without_checksums(void **st)
{
    (void)st;
    ldir_err e = {0};
    dataset ds;
    make_dataset(dsdir, 0);
    strip_sums();
    assert_int_equal(dataset_open(dsdir, &ds, &e), 0);
    assert_int_equal(ds.has_sums, 0);
    assert_int_equal(dataset_check_views(&ds, 0, &e), 0);
    dataset_close(&ds);
    /* R = 2.9e38 on a valid pixel of view 1 (a dense view): found by the check of the dense set */
    char exr[1024];
    snprintf(exr, sizeof exr, "%s/dense/0001.exr", dsdir);
    img im;
    assert_int_equal(img_read(exr, &im, 0, &e), 0);
    im.px[(1 * W + 2) * im.nch + img_channel(&im, "R")] = 2.9e38f;
    assert_int_equal(img_write(exr, &im, NULL, &e), 0);
    img_free(&im);
    assert_int_equal(dataset_open(dsdir, &ds, &e), 0);
    assert_int_equal(dataset_check_views(&ds, 1, &e), 0);
    assert_int_equal(dataset_check_views(&ds, 0, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "0001.exr: pixel (2, 1): R = 2.9e+38"));
    dataset_close(&ds);
    /* the azimuth against the matrix, which a version 1 index has no checksum to protect:
     * 3 views a circle, so half a spacing is 60 degrees; view 1 sits at 360/7 + 1/3 */
    make_dataset(dsdir, 0);
    strip_sums();
    expect_index_error("\nview 1 dense 0 ", "\nview 1 dense 0 1", LDIR_ERANGE, "view 1 ");
    assert_non_null(strstr(dataset_open(dsdir, &ds, &e) ? e.msg : "", "disagrees with the matrix"));
}

/* A writer refuses pixels a reader would refuse: a view whose checksum holds then always loads. */
static void test_write_refuses_unphysical(void **st)
{
    (void)st;
    ldir_err e = {0};
    dataset_pixels px;
    assert_int_equal(dataset_pixels_alloc(&px, W, H, 0, &e), 0);
    fill_pixels(&px, 1);
    char exr[1024];
    snprintf(exr, sizeof exr, "%s/unphysical.exr", tmpdir);
    px.rgb[3 * (1 * W + 2)] = 2.9e38f;
    assert_int_equal(dataset_write_view(exr, &px, NULL, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "pixel (2, 1): R = 2.9e+38 is not in [0, 1]"));
    assert_false(fs_exists(exr));
    px.rgb[3 * (1 * W + 2)] = 0.5f;
    px.depth[3] = -1.0f;
    assert_int_equal(dataset_write_view(exr, &px, NULL, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "pixel (3, 0): depth -1"));
    assert_false(fs_exists(exr));
    dataset_pixels_free(&px);
}

static void test_commit_protocol(void **st)
{
    (void)st;
    ldir_err e = {0};
    char tmp[1024], out[1024], probe[1200];
    snprintf(out, sizeof out, "%s/committed", tmpdir);
    fs_remove_tree(out);
    assert_int_equal(dataset_begin(out, 0, tmp, sizeof tmp, &e), 0);
    assert_true(fs_is_dir(tmp));
    assert_false(fs_exists(out));
    snprintf(probe, sizeof probe, "%s/a", tmp);
    assert_int_equal(fs_write_atomic(probe, "1", 1, &e), 0);
    assert_int_equal(dataset_commit(tmp, out, 0, &e), 0);
    assert_false(fs_exists(tmp));
    /* exists: refused without force, the old one stays */
    assert_int_equal(dataset_begin(out, 0, tmp, sizeof tmp, &e), LDIR_EIO);
    assert_non_null(strstr(e.msg, "--force"));
    assert_int_equal(dataset_begin(out, 1, tmp, sizeof tmp, &e), 0);
    snprintf(probe, sizeof probe, "%s/b", tmp);
    assert_int_equal(fs_write_atomic(probe, "2", 1, &e), 0);
    assert_int_equal(dataset_commit(tmp, out, 1, &e), 0);
    snprintf(probe, sizeof probe, "%s/b", out);
    assert_true(fs_exists(probe));
    snprintf(probe, sizeof probe, "%s/a", out);
    assert_false(fs_exists(probe));
    /* abort removes everything */
    assert_int_equal(dataset_begin(out, 1, tmp, sizeof tmp, &e), 0);
    dataset_abort(tmp);
    assert_false(fs_exists(tmp));
    assert_true(fs_exists(out));
}

/* A dataset replaced while it is open (capture --force swaps a new folder in with
 * dataset_commit; or views.txt is rewritten) is noticed at the next view read: LDIR_EIO, and the
 * view's pixels are not handed out. Views of two datasets never mix. */
static void test_changed_under_reader(void **st)
{
    (void)st;
    char a[1024], tmp[1024];
    snprintf(a, sizeof a, "%s/live", tmpdir);
    fs_remove_tree(a);
    make_dataset(a, 0);
    dataset ds;
    dataset_pixels px;
    ldir_err e = {0};
    assert_int_equal(dataset_open(a, &ds, &e), 0);
    assert_int_equal(dataset_load_view(&ds, 0, &px, &e), 0);
    dataset_pixels_free(&px);
    assert_int_equal(dataset_unchanged(&ds, &e), 0);
    /* another capture of the same place, committed with --force */
    assert_int_equal(dataset_begin(a, 1, tmp, sizeof tmp, &e), 0);
    fs_remove_tree(tmp);
    make_dataset(tmp, 0);
    assert_int_equal(dataset_commit(tmp, a, 1, &e), 0);
    assert_int_equal(dataset_load_view(&ds, 1, &px, &e), LDIR_EIO);
    assert_non_null(strstr(e.msg, "changed while in use"));
    assert_null(px.rgb);
    dataset_close(&ds);
    /* opened again: the new one reads; then only its views.txt is rewritten */
    assert_int_equal(dataset_open(a, &ds, &e), 0);
    assert_int_equal(dataset_load_view(&ds, 1, &px, &e), 0);
    dataset_pixels_free(&px);
    char index[1200];
    snprintf(index, sizeof index, "%s/views.txt", a);
    char *text = read_text(index);
    assert_int_equal(fs_write_atomic(index, text, strlen(text), &e), 0); /* same bytes, new file */
    free(text);
    assert_int_equal(dataset_load_view(&ds, 1, &px, &e), LDIR_EIO);
    assert_int_equal(dataset_unchanged(&ds, &e), LDIR_EIO);
    dataset_close(&ds);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_roundtrip_exact),
        cmocka_unit_test(test_normals_roundtrip),
        cmocka_unit_test(test_corrupt_index),
        cmocka_unit_test(test_corrupt_numbers),
        cmocka_unit_test(test_non_rigid),
        cmocka_unit_test(test_missing_file),
        cmocka_unit_test(test_bad_view_exr),
        cmocka_unit_test(test_commit_protocol),
        cmocka_unit_test(test_changed_under_reader),
        cmocka_unit_test(test_redundant_fields),
        cmocka_unit_test(test_checksums),
        cmocka_unit_test(test_without_checksums),
        cmocka_unit_test(test_write_refuses_unphysical),
    };
    return cmocka_run_group_tests(tests, setup, teardown);
}
