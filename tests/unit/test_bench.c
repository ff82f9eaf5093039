/* test_bench.c: the building blocks of `ldir bench` and of completeness: the log-log growth fit on
 * exact power laws, the SVG plot writer (well-formed, escaped, every point inside the plot area),
 * completeness on a synthetic voxel plane with a known share missing, hole maps, the built-in
 * bitmap font (glyphs, drawing, clipping, line breaks), the contact sheet's layout with and
 * without labels, frame-time mean and median, the report's Targets verdicts from a synthetic result,
 * and the warp-loop bench's synthetic LDI. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "core/alloc.h"
#include "bench/bench.h"
#include "eval/complete.h"
#include "render/warp.h"

/* the fit works in double on exact data: only rounding of log/exp remains */
#define FIT_EPS 1e-12

static void test_fit_exact_power_laws(void **st)
{
    (void)st;
    const double x[5] = {1, 2, 4, 8, 16};
    double y[5], slope, coef, r2;
    for (int i = 0; i < 5; i++) y[i] = 3.0 * pow(x[i], 1.5);
    assert_int_equal(bench_fit_loglog(x, y, 5, &slope, &coef, &r2), 0);
    assert_true(fabs(slope - 1.5) < FIT_EPS);
    assert_true(fabs(coef - 3.0) < 1e-11);
    assert_true(fabs(r2 - 1.0) < FIT_EPS);
    /* resolutions (pixels) spanning decades, a falling law */
    const double px[4] = {296.0 * 222, 640.0 * 480, 1280.0 * 720, 1920.0 * 1080};
    double py[4];
    for (int i = 0; i < 4; i++) py[i] = 0.5 * pow(px[i], -0.75);
    assert_int_equal(bench_fit_loglog(px, py, 4, &slope, NULL, NULL), 0);
    assert_true(fabs(slope + 0.75) < FIT_EPS);
    /* unusable points are skipped, not fitted */
    const double xs[5] = {-1, 0, 10, 100, NAN};
    const double ys[5] = {5, 5, 20, 200, 7};
    assert_int_equal(bench_fit_loglog(xs, ys, 5, &slope, NULL, NULL), 0);
    assert_true(fabs(slope - 1.0) < FIT_EPS);
    /* fewer than two usable points, or no spread in x: no fit */
    assert_int_equal(bench_fit_loglog(xs, ys, 3, &slope, NULL, NULL), -1);
    const double xe[3] = {4, 4, 4}, ye[3] = {1, 2, 3};
    assert_int_equal(bench_fit_loglog(xe, ye, 3, &slope, NULL, NULL), -1);
}

static int count_str(const char *s, const char *sub)
{
    int n = 0;
    for (const char *p = strstr(s, sub); p; p = strstr(p + 1, sub)) n++;
    return n;
}

static void check_svg(const bench_plot *pl, int want_points)
{
    char *t;
    size_t len;
    ldir_err e = {0};
    assert_int_equal(bench_svg(pl, &t, &len, &e), 0);
    assert_int_equal(strlen(t), len);
    assert_non_null(strstr(t, "<?xml"));
    assert_non_null(strstr(t, "<svg "));
    assert_non_null(strstr(t, "viewBox=\"0 0 720 420\""));
    assert_string_equal(t + len - 7, "</svg>\n");
    assert_int_equal(count_str(t, "<"), count_str(t, ">")); /* text is escaped: every < is a tag's */
    assert_int_equal(count_str(t, "<circle"), want_points);
    assert_int_equal(count_str(t, "<circle"), count_str(t, "</circle>"));
    assert_int_equal(count_str(t, "<text"), count_str(t, "</text>"));
    for (const char *p = strstr(t, "<circle"); p; p = strstr(p + 1, "<circle")) {
        double cx, cy;
        assert_int_equal(sscanf(p, "<circle cx=\"%lf\" cy=\"%lf\"", &cx, &cy), 2);
        assert_true(cx >= BENCH_SVG_LEFT && cx <= BENCH_SVG_W - BENCH_SVG_RIGHT);
        assert_true(cy >= BENCH_SVG_TOP && cy <= BENCH_SVG_H - BENCH_SVG_BOTTOM);
    }
    assert_null(strstr(t, "a<b"));
    assert_non_null(strstr(t, "a&lt;b &amp; c"));
    ldir_free(t);
}

/* The y tick labels of an SVG (text-anchor end) into v[], their count returned. */
static int svg_yticks(const char *t, double *v, int max)
{
    int n = 0;
    for (const char *p = strstr(t, "text-anchor=\"end\">"); p && n < max; p = strstr(p + 1, "text-anchor=\"end\">")) {
        char *end;
        v[n] = strtod(p + strlen("text-anchor=\"end\">"), &end);
        if (*end == 'k') v[n] *= 1e3;
        n++;
    }
    return n;
}

/* A multiple of a 1, 2 or 5 step: what a reader takes in at a glance. */
static int is_round(double v, double step)
{
    const double q = v / step;
    return fabs(q - round(q)) < 1e-6;
}

/* Round ticks, axes clamped to the data (no negative holes), a legend that fits, labels that do
 * not overlap. */
static void test_svg_axes(void **st)
{
    (void)st;
    bench_plot pl;
    memset(&pl, 0, sizeof pl);
    snprintf(pl.title, sizeof pl.title, "holes");
    /* the issue's data: holes 0 .. 2.23 %%; a long series name */
    const double ys[] = {0.0, 0.127, 0.9, 2.23};
    for (int i = 0; i < 4; i++) bench_plot_add(&pl, 0, "a series with a rather long name in the legend", 1 + i, ys[i], "same");
    char *t;
    size_t len;
    ldir_err e = {0};
    assert_int_equal(bench_svg(&pl, &t, &len, &e), 0);
    double v[32];
    int n = svg_yticks(t, v, 32);
    assert_true(n >= 3 && n <= 12);
    const double step = v[1] - v[0];
    assert_true(step > 0);
    for (int i = 0; i < n; i++) {
        assert_true(v[i] >= 0.0);                 /* clamped: nothing below the data's 0 */
        assert_true(is_round(v[i], step));
        if (i) assert_true(fabs(v[i] - v[i - 1] - step) < 1e-9);
    }
    const double m = step / pow(10, floor(log10(step) + 1e-9));
    assert_true(fabs(m - 1) < 1e-9 || fabs(m - 2) < 1e-9 || fabs(m - 5) < 1e-9);
    assert_true(v[0] <= 0.0 && v[n - 1] >= 2.23 && v[n - 1] - step < 2.23); /* the data, not more */
    /* the canvas grows until the legend entry fits */
    int w = 0;
    assert_int_equal(sscanf(strstr(t, "viewBox=\"0 0 "), "viewBox=\"0 0 %d", &w), 1);
    assert_true(w > BENCH_SVG_W);
    assert_true(w >= BENCH_SVG_W - BENCH_SVG_RIGHT + 27 + 6 * (int)strlen(pl.s[0].name));
    /* four points labelled "same" one unit apart on x: the labels fit, all four drawn */
    assert_int_equal(count_str(t, ">same</text>"), 4);
    ldir_free(t);
    /* ten points on top of each other: ten dots, a label right and one left of them, no more */
    bench_plot q;
    memset(&q, 0, sizeof q);
    for (int i = 0; i < 10; i++) bench_plot_add(&q, 0, "s", 5.0, 5.0, "crowded");
    bench_plot_add(&q, 0, "s", 1.0, 1.0, NULL);
    bench_plot_add(&q, 0, "s", 9.0, 9.0, NULL);
    assert_int_equal(bench_svg(&q, &t, &len, &e), 0);
    assert_int_equal(count_str(t, ">crowded</text>"), 2);
    assert_int_equal(count_str(t, "<circle"), 12);
    ldir_free(t);
    /* a log axis: 1-2-5 ticks from just below the least datum to just above the greatest */
    memset(&q, 0, sizeof q);
    q.logy = 1;
    bench_plot_add(&q, 0, "s", 1, 0.0006, NULL);
    bench_plot_add(&q, 0, "s", 2, 0.35, NULL);
    assert_int_equal(bench_svg(&q, &t, &len, &e), 0);
    n = svg_yticks(t, v, 32);
    assert_true(n >= 2);
    assert_true(fabs(v[0] - 0.0005) < 1e-12 && fabs(v[n - 1] - 0.5) < 1e-12);
    for (int i = 0; i < n; i++) {
        const double mm = v[i] / pow(10, floor(log10(v[i]) + 1e-9));
        assert_true(fabs(mm - 1) < 1e-6 || fabs(mm - 2) < 1e-6 || fabs(mm - 5) < 1e-6);
    }
    ldir_free(t);
}

static void test_svg_points_inside(void **st)
{
    (void)st;
    bench_plot pl;
    memset(&pl, 0, sizeof pl);
    snprintf(pl.title, sizeof pl.title, "a<b & c");
    snprintf(pl.xlabel, sizeof pl.xlabel, "ms");
    snprintf(pl.ylabel, sizeof pl.ylabel, "dB");
    for (int i = 0; i < 6; i++) bench_plot_add(&pl, 0, "line", i * 1.5, 20 + i * i, "p");
    bench_plot_add(&pl, 1, "scatter", 100, -5, "far");
    bench_plot_add(&pl, 1, "scatter", NAN, 3, "nan");       /* left out */
    bench_plot_add(&pl, 1, "scatter", 4, INFINITY, "inf");  /* left out */
    check_svg(&pl, 7);
    /* log axes drop non-positive values; a single point still gets a valid range */
    pl.logx = pl.logy = 1;
    check_svg(&pl, 5); /* x = 0 and y = -5 go */
    bench_plot one;
    memset(&one, 0, sizeof one);
    snprintf(one.title, sizeof one.title, "a<b & c");
    bench_plot_add(&one, 0, "only", 7, 7, NULL);
    check_svg(&one, 1);
    one.logx = one.logy = 1;
    check_svg(&one, 1);
}

/* A 10 x 11 truth frame over a plane of unit voxels: pixel (i, j < 10) shows the centre of voxel
 * (i, 0, j); row 10 is background with garbage positions, which must be ignored. */
static void make_plane_truth(img *im)
{
    static const char *const ch[] = {"R", "G", "B", "A", "Z", "P.X", "P.Y", "P.Z"};
    ldir_err e = {0};
    assert_int_equal(img_alloc(im, 10, 11, 8, ch, &e), 0);
    for (int j = 0; j < 11; j++)
        for (int i = 0; i < 10; i++) {
            float *p = im->px + 8 * (j * 10 + i);
            p[3] = j < 10 ? 1.0f : 0.0f;
            p[4] = 1.0f;
            p[5] = j < 10 ? i + 0.5f : 50.5f;
            p[6] = 0.5f;
            p[7] = j < 10 ? j + 0.5f : 50.5f;
        }
}

static void test_completeness_known_share(void **st)
{
    (void)st;
    ldir_err e = {0};
    voxset t;
    assert_int_equal(voxset_init(&t, 1.0, &e), 0);
    img truth = {0};
    make_plane_truth(&truth);
    assert_int_equal(compl_add_truth(&t, &truth, "plane", &e), 0);
    assert_int_equal(t.n, 100);
    /* samples over columns 0..4 only (two per voxel, plus one far away): columns 0..4 hold a
     * sample and column 5 has one next door; columns 6..9 (40 voxels) are missing */
    compl_sampler s;
    assert_int_equal(compl_sampler_init(&s, 1.0, &e), 0);
    for (int j = 0; j < 10; j++)
        for (int i = 0; i < 5; i++) {
            assert_int_equal(compl_sampler_add(&s, i + 0.25, 0.5, j + 0.25, &e), 0);
            assert_int_equal(compl_sampler_add(&s, i + 0.75, 0.5, j + 0.75, &e), 0);
        }
    assert_int_equal(compl_sampler_add(&s, 50.5, 0.5, 50.5, &e), 0);
    compl_set cs;
    compl_sampler_score(&s, &t, &cs);
    assert_int_equal(cs.available, 1);
    assert_int_equal(cs.samples, 101);
    assert_int_equal(cs.voxels, 51);
    assert_int_equal(cs.present, 60);
    assert_true(fabs(cs.share - 0.6) < 1e-15);
    compl_sampler_free(&s);
    /* no sample at all: nothing present */
    assert_int_equal(compl_sampler_init(&s, 1.0, &e), 0);
    compl_sampler_score(&s, &t, &cs);
    assert_int_equal(cs.present, 0);
    assert_true(cs.share == 0.0);
    compl_sampler_free(&s);
    /* an empty truth gives NaN, not a share */
    voxset t0;
    assert_int_equal(voxset_init(&t0, 1.0, &e), 0);
    assert_int_equal(compl_sampler_init(&s, 1.0, &e), 0);
    compl_sampler_score(&s, &t0, &cs);
    assert_true(isnan(cs.share));
    compl_sampler_free(&s);
    voxset_free(&t0);
    /* a truth frame without P.* is refused, with its name */
    static const char *const rgbaz[] = {"R", "G", "B", "A", "Z"};
    img bad = {0};
    assert_int_equal(img_alloc(&bad, 2, 2, 5, rgbaz, &e), 0);
    assert_int_equal(compl_add_truth(&t, &bad, "t.0003.exr", &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "t.0003.exr"));
    assert_non_null(strstr(e.msg, "P.X"));
    img_free(&bad);
    img_free(&truth);
    voxset_free(&t);
}

static void set_px(img *im, int i, float r, float a, float z)
{
    float *p = im->px + (size_t)im->nch * (size_t)i;
    p[0] = p[1] = p[2] = r;
    p[3] = a;
    p[4] = z;
}

static void test_holemap_and_sheet(void **st)
{
    (void)st;
    static const char *const rgbaz[] = {"R", "G", "B", "A", "Z"};
    ldir_err e = {0};
    img t = {0}, r = {0}, hm = {0};
    assert_int_equal(img_alloc(&t, 5, 1, 5, rgbaz, &e), 0);
    assert_int_equal(img_alloc(&r, 5, 1, 5, rgbaz, &e), 0);
    /* pixel: 0 hole, 1 extra, 2 covered right, 3 covered at the wrong depth, 4 empty in both */
    set_px(&t, 0, 0.5f, 1, 2);
    set_px(&r, 0, 0, 0, 0);
    set_px(&t, 1, 0, 0, 0);
    set_px(&r, 1, 0.5f, 1, 2);
    set_px(&t, 2, 0.5f, 1, 2);
    set_px(&r, 2, 0.4f, 1, 2.01f);
    set_px(&t, 3, 0.5f, 1, 2);
    set_px(&r, 3, 0.5f, 1, 2.5f);
    assert_int_equal(bench_holemap(&r, &t, &hm, &e), 0);
    const float want[5][3] = {{1, 0, 0}, {0, 0.4f, 1}, {0.6f, 0.6f, 0.6f}, {1, 1, 0}, {0, 0, 0}};
    for (int i = 0; i < 5; i++)
        for (int c = 0; c < 3; c++) assert_true(fabsf(hm.px[3 * i + c] - want[i][c]) < 1e-6f);
    img_free(&hm);
    const img *cols[3] = {&t, &r, &r};
    img sh = {0};
    assert_int_equal(bench_sheet(cols, NULL, 3, &sh, &e), 0);
    assert_int_equal(sh.w, 3 * 5 + 4 * BENCH_SHEET_GAP);
    assert_int_equal(sh.h, 2 * 1 + 3 * BENCH_SHEET_GAP);
    /* column 1, frame row: the render's pixel 1; hole-map row: blue (extra) */
    const int x = BENCH_SHEET_GAP + 5 + BENCH_SHEET_GAP + 1;
    assert_true(fabsf(sh.px[3 * (BENCH_SHEET_GAP * sh.w + x)] - 0.5f) < 1e-6f);
    assert_true(fabsf(sh.px[3 * ((2 * BENCH_SHEET_GAP + 1) * sh.w + x) + 2] - 1.0f) < 1e-6f);
    assert_true(fabsf(sh.px[0] - BENCH_SHEET_BG) < 1e-6f);
    img_free(&sh);
    /* sizes must agree */
    img small = {0};
    assert_int_equal(img_alloc(&small, 4, 1, 5, rgbaz, &e), 0);
    cols[1] = &small;
    assert_int_equal(bench_sheet(cols, NULL, 2, &sh, &e), LDIR_ERANGE);
    img_free(&small);
    img_free(&t);
    img_free(&r);
}


/* Ink pixels of an RGB image: R == 1 (the background is 0). */
static long ink_count(const img *im, int x0, int y0, int x1, int y1)
{
    long n = 0;
    for (int y = y0; y < y1; y++)
        for (int x = x0; x < x1; x++) n += im->px[3 * ((size_t)y * im->w + x)] == 1.0f;
    return n;
}

static long glyph_bits(int ch)
{
    long n = 0;
    for (int c = 0; c < BENCH_FONT_W; c++)
        for (int r = 0; r < BENCH_FONT_H; r++) n += bench_glyph_bit(ch, c, r);
    return n;
}

static void test_font_glyphs(void **st)
{
    (void)st;
    static const char set[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789%.,:/()+-=_";
    const int n = (int)strlen(set);
    /* every label character has ink, and no two are the same bitmap (a shifted or duplicated row
     * of the table would make two glyphs equal) */
    for (int i = 0; i < n; i++) {
        assert_true(glyph_bits(set[i]) > 0);
        for (int j = i + 1; j < n; j++) {
            int same = 1;
            for (int c = 0; c < BENCH_FONT_W && same; c++)
                for (int r = 0; r < BENCH_FONT_H && same; r++)
                    same = bench_glyph_bit(set[i], c, r) == bench_glyph_bit(set[j], c, r);
            if (same) fail_msg("glyphs '%c' and '%c' are identical", set[i], set[j]);
        }
    }
    assert_int_equal(glyph_bits(' '), 0);
    /* shapes that are known without the table: H, O, X, 8 are mirror-symmetric left to right; '-'
     * and '_' are one full row, '_' the lowest; 'I' and 'T' have a full middle column; 'L' a full
     * left column and bottom row */
    static const char mirror[] = "HOX8AMTUVWY";
    for (const char *p = mirror; *p; p++)
        for (int c = 0; c < BENCH_FONT_W; c++)
            for (int r = 0; r < BENCH_FONT_H; r++)
                if (bench_glyph_bit(*p, c, r) != bench_glyph_bit(*p, BENCH_FONT_W - 1 - c, r))
                    fail_msg("'%c' is not symmetric at column %d row %d", *p, c, r);
    for (int c = 0; c < BENCH_FONT_W; c++) {
        assert_int_equal(bench_glyph_bit('_', c, BENCH_FONT_H - 1), 1);
        assert_int_equal(bench_glyph_bit('L', c, BENCH_FONT_H - 1), 1);
    }
    assert_int_equal(glyph_bits('_'), BENCH_FONT_W);
    assert_int_equal(glyph_bits('-'), BENCH_FONT_W);
    for (int r = 0; r < BENCH_FONT_H; r++) {
        assert_int_equal(bench_glyph_bit('I', BENCH_FONT_W / 2, r), 1);
        assert_int_equal(bench_glyph_bit('T', BENCH_FONT_W / 2, r), 1);
        assert_int_equal(bench_glyph_bit('L', 0, r), 1);
    }
    /* outside the glyph: no ink; outside the font: drawn as '?' */
    assert_int_equal(bench_glyph_bit('H', -1, 0), 0);
    assert_int_equal(bench_glyph_bit('H', 0, BENCH_FONT_H), 0);
    for (int c = 0; c < BENCH_FONT_W; c++)
        for (int r = 0; r < BENCH_FONT_H; r++)
            assert_int_equal(bench_glyph_bit(0xB0, c, r), bench_glyph_bit('?', c, r));
}

static void test_text_draw(void **st)
{
    (void)st;
    static const char *const rgb[] = {"R", "G", "B"};
    const float ink[3] = {1, 1, 1};
    ldir_err e = {0};
    img im = {0};
    assert_int_equal(img_alloc(&im, 40, 40, 3, rgb, &e), 0); /* two lines at scale 2 fit */
    /* scale 1 at (2, 3): every pixel is exactly the glyph's bit */
    bench_text(&im, 2, 3, 1, "Hi", ink);
    for (int y = 0; y < im.h; y++)
        for (int x = 0; x < im.w; x++) {
            int want = 0;
            const int gx = x - 2, gy = y - 3;
            if (gy >= 0 && gy < BENCH_FONT_H && gx >= 0) {
                const int k = gx / BENCH_FONT_ADV, c = gx % BENCH_FONT_ADV;
                if (k < 2) want = bench_glyph_bit("Hi"[k], c, gy);
            }
            assert_int_equal(im.px[3 * (y * im.w + x)] == 1.0f, want);
            assert_true(im.px[3 * (y * im.w + x) + 2] == (float)want); /* all three channels */
        }
    /* scale 2: four image pixels per font pixel; a second line BENCH_FONT_LINE * 2 below */
    memset(im.px, 0, (size_t)im.w * im.h * 3 * sizeof(float));
    bench_text(&im, 0, 0, 2, "L\nL", ink);
    assert_int_equal(ink_count(&im, 0, 0, im.w, BENCH_FONT_LINE * 2), 4 * glyph_bits('L'));
    assert_int_equal(ink_count(&im, 0, BENCH_FONT_LINE * 2, im.w, im.h), 4 * glyph_bits('L'));
    assert_int_equal(bench_text_lines("L\nL"), 2);
    assert_int_equal(bench_text_lines("L\n"), 1);
    assert_int_equal(bench_text_lines(""), 0);
    assert_int_equal(bench_text_width("ab\nabc", 1), 3 * BENCH_FONT_ADV - 1);
    assert_int_equal(bench_text_width("ab\nabc", 2), 2 * (3 * BENCH_FONT_ADV - 1));
    /* clipped at every edge: only the part inside is drawn (ASan checks the rest) */
    memset(im.px, 0, (size_t)im.w * im.h * 3 * sizeof(float));
    bench_text(&im, -2, -3, 1, "H", ink);
    long inside = 0;
    for (int c = 2; c < BENCH_FONT_W; c++)
        for (int r = 3; r < BENCH_FONT_H; r++) inside += bench_glyph_bit('H', c, r);
    assert_int_equal(ink_count(&im, 0, 0, im.w, im.h), inside);
    bench_text(&im, im.w - 2, im.h - 2, 3, "WWW\nWWW", ink);
    bench_text(&im, 1000, -1000, 1, "far away", ink);
    img_free(&im);
}

static void test_sheet_labels(void **st)
{
    (void)st;
    static const char *const rgbaz[] = {"R", "G", "B", "A", "Z"};
    ldir_err e = {0};
    const int w = 40, h = 6;
    img t = {0}, r = {0};
    assert_int_equal(img_alloc(&t, w, h, 5, rgbaz, &e), 0);
    assert_int_equal(img_alloc(&r, w, h, 5, rgbaz, &e), 0);
    for (int i = 0; i < w * h; i++) {
        set_px(&t, i, 0.5f, 1, 2);
        set_px(&r, i, 0.5f, 1, 2);
    }
    const img *cols[2] = {&t, &r};
    /* "truth" fits 40 px at scale 1 only (5 * 6 * 2 - 2 = 58 > 40 - 2 * PAD) */
    const char *lab[2] = {"truth", "x\ny"};
    img sh = {0};
    assert_int_equal(bench_sheet(cols, lab, 2, &sh, &e), 0);
    const int lh = bench_sheet_label_h(lab, 2, w), g = BENCH_SHEET_GAP;
    assert_int_equal(lh, 2 * BENCH_FONT_LINE + 2 * BENCH_SHEET_PAD); /* two lines, scale 1 */
    assert_int_equal(sh.w, 2 * w + 3 * g);
    assert_int_equal(sh.h, lh + 2 * h + 3 * g);
    /* ink only inside each column's strip, none in the gaps or over the frames */
    const long a = ink_count(&sh, g, g, g + w, g + lh), b = ink_count(&sh, 2 * g + w, g, 2 * g + 2 * w, g + lh);
    long want_a = 0;
    for (const char *p = "truth"; *p; p++) want_a += glyph_bits(*p);
    assert_int_equal(a, want_a);
    assert_int_equal(b, glyph_bits('x') + glyph_bits('y'));
    assert_int_equal(ink_count(&sh, 0, 0, sh.w, sh.h), a + b);
    /* the frames moved down by the strip: column 0's first frame row is the truth's grey */
    assert_true(fabsf(sh.px[3 * ((size_t)(g + lh) * sh.w + g)] - 0.5f) < 1e-6f);
    assert_true(fabsf(sh.px[3 * ((size_t)(g + lh - 1) * sh.w + g)] - BENCH_SHEET_BG) < 1e-6f);
    img_free(&sh);
    /* wide columns take the larger scale; a NULL label is an empty strip */
    assert_int_equal(bench_sheet_label_h((const char *const[]){"ab", NULL}, 2, 200),
                     BENCH_FONT_LINE * BENCH_SHEET_TEXT_SCALE + 2 * BENCH_SHEET_PAD);
    assert_int_equal(bench_sheet_label_h((const char *const[]){NULL, NULL}, 2, 200), 0);
    img_free(&t);
    img_free(&r);
}

/* ---- frame-time statistics, the Targets table, the warp-loop LDI ---- */

static void test_time_stats_mean_and_median(void **st)
{
    (void)st;
    /* a path of 4 frames: one LDI build (10 ms) and three reuses; the mean pays for the build */
    double ms[4] = {10, 1, 3, 5};
    bench_run_result q;
    memset(&q, 0, sizeof q);
    bench_time_stats(ms, 4, &q);
    assert_true(fabs(q.ms_mean - 19.0 / 4.0) < 1e-12);
    assert_true(fabs(q.ms_median - 4.0) < 1e-12); /* even count: mean of the middle two */
    assert_true(q.ms_min == 1 && q.ms_max == 10);
    double odd[5] = {2, 9, 2, 2, 100};
    bench_time_stats(odd, 5, &q);
    assert_true(q.ms_median == 2);
    assert_true(fabs(q.ms_mean - 23.0) < 1e-12);
    double one[1] = {0.5};
    bench_time_stats(one, 1, &q);
    assert_true(q.ms_mean == 0.5 && q.ms_median == 0.5 && q.ms_min == 0.5 && q.ms_max == 0.5);
}

static void set_run(bench_run_result *q, double mean, double median)
{
    memset(q, 0, sizeof *q);
    q->ok = 1;
    q->frames = 10;
    q->ms_mean = mean;
    q->ms_median = median;
    q->ms_min = q->ms_max = median;
    q->psnr = q->psnr_frame = q->ssim = q->holes = q->wrong = q->wrong_tight = q->extra = q->refs = NAN;
}

/* The row of the report whose first cell is `what` (the text up to the end of the line). */
static char *report_row(const char *text, const char *what, char *out, size_t n)
{
    char key[160];
    snprintf(key, sizeof key, "\n| %s |", what);
    const char *p = strstr(text, key);
    if (!p) return NULL;
    p++;
    const size_t len = strcspn(p, "\n");
    snprintf(out, n, "%.*s", (int)len, p);
    return out;
}

/* The report has a row `what` that contains `cells`. */
static void assert_row(const char *text, const char *what, const char *cells)
{
    char row[512];
    assert_non_null(report_row(text, what, row, sizeof row));
    assert_non_null(strstr(row, cells));
}

/* bench_report_write r to path (in dir), read it back into text (n bytes at most, NUL-terminated),
 * then remove the file and dir. */
static void write_report(const bench_results *r, const char *path, const char *dir, char *text, size_t n)
{
    ldir_err e = {0};
    assert_int_equal(bench_report_write(r, path, &e), 0);
    FILE *f = fopen(path, "rb");
    assert_non_null(f);
    const size_t got = fread(text, 1, n - 1, f);
    fclose(f);
    text[got] = 0;
    remove(path);
    rmdir(dir);
}

static void test_report_targets_follow_numbers(void **st)
{
    (void)st;
    bench_results *r = ldir_calloc(1, sizeof *r);
    assert_non_null(r);
    snprintf(r->out, sizeof r->out, "/tmp");
    r->w = 296;
    r->h = 222;
    r->comp.dense.share = r->comp.sparse.share = r->comp.adaptive.share = NAN;
    for (int m = 0; m < BENCH_NMODES; m++) {
        r->mode[m].name = m == BENCH_ADAPTIVE ? "adaptive" : "other";
        r->mode[m].bytes = 1000;
        r->mode[m].completeness = NAN;
    }
    /* ms per frame (mean, median): adaptive 4, 2, i.e. 250 fps over the path, 500 by median */
    set_run(&r->mode[BENCH_ADAPTIVE].run, 4, 2);
    set_run(&r->mode[BENCH_SPARSE].run, 5, 1);  /* ratios 1.25 (met), 0.5 (not met) */
    set_run(&r->mode[BENCH_SPLAT].run, 5, 4);   /* 1.25 (< 1.5: not), 2.0 (met) */
    set_run(&r->mode[BENCH_DENSE].run, 40, 19); /* exactly 10 (met: at least), 9.47 (not) */
    set_run(&r->mode[BENCH_MESH].run, 4, 3);    /* exactly 1 (not met: faster than), 1.5 (met) */
    /* 1280x720 only in the growth run: median 25 ms (40 fps, met), mean 50 ms (20 fps, not) */
    r->ngrowth = 1;
    bench_growth *g = &r->growth[0];
    snprintf(g->name, sizeof g->name, "render adaptive");
    snprintf(g->xname, sizeof g->xname, "output pixels");
    snprintf(g->unit, sizeof g->unit, "ms/frame");
    g->n = 2;
    g->x[0] = 296.0 * 222;
    g->t[0] = g->tmean[0] = 1000; /* must not be used: the Table 5.1 run is at 296x222 */
    g->x[1] = 1280.0 * 720;
    g->t[1] = 25;
    g->tmean[1] = 50;
    r->growth_first = 0;
    r->growth_frames = 30;
    /* warp loop: 260 M samples/s by the median (met), 240 by the mean (not met) */
    r->warp.ok = 1;
    r->warp.samples = 1000;
    r->warp.msps_loop = 260;
    r->warp.msps_loop_mean = 240;
    r->warp.w = 480;
    r->warp.h = 360;

    char dir[] = "/tmp/ldir_test_bench_XXXXXX", path[64];
    assert_non_null(mkdtemp(dir));
    snprintf(path, sizeof path, "%s/report.md", dir);
    static char text[1 << 17];
    write_report(r, path, dir, text, sizeof text);
    assert_non_null(strstr(text, "\n## Targets\n"));
    assert_row(text, "adaptive at least as fast as sparse", "| 1.25× | met | 0.50× | **not met** |");
    assert_row(text, "adaptive ≥ 1.5× sparse + splatting", "| 1.25× | **not met** | 2.00× | met |");
    assert_row(text, "adaptive ≥ 10× dense", "| 10.00× | met | 9.50× | **not met** |");
    assert_row(text, "adaptive faster than mesh", "| 1.00× | **not met** | 1.50× | met |");
    assert_row(text, "adaptive at 296x222", "| 250.0 fps | **not met** | 500.0 fps | met | Table 5.1 run");
    assert_row(text, "adaptive at 1280x720",
               "| 20.0 fps | **not met** | 40.0 fps | met | growth run from the 296x222 capture, frames 0–29 |");
    assert_non_null(strstr(text, "\n## At 0x0 from a capture at that size\n\nNot measured.\n"));
    assert_row(text, "bare warp loop within 3× of 750 M samples/s", "| 240 M/s | **not met** | 260 M/s | met |");
    /* the frame-rate rows give both measures; the ratio table labels both */
    assert_row(text, "fps: over the path (1000 / mean ms), by median frame", "| 250.0 fps, 500.0 fps | 200.0 fps, 1000.0 fps |");
    assert_row(text, "mean frame time / adaptive's", "| 1.00× | 1.25× | 1.25× | 10.00× | 1.00× |");
    assert_non_null(strstr(text, "| ratio | thesis, mannequin | thesis, bear | this run, throughput (mean) | this run, median frame |"));
    assert_row(text, "frame rate adaptive / dense", "| 8.23 | 4.42 | 10.00 | 9.50 |");
    assert_non_null(strstr(text, "\n## Warp loop\n"));
    /* a capture at 1280x720 (bench_hd) decides that target instead of the growth run: adaptive
     * mean 40 ms (25 fps, not met), median 20 ms (50 fps, met); sparse and splat beside it */
    r->hd.ok = 1;
    r->hd.w = 1280;
    r->hd.h = 720;
    r->hd.views = 128;
    set_run(&r->hd.run[0], 40, 20);
    set_run(&r->hd.run[1], 50, 10);
    set_run(&r->hd.run[2], 60, 15);
    write_report(r, path, dir, text, sizeof text);
    assert_row(text, "adaptive at 1280x720", "| 25.0 fps | **not met** | 50.0 fps | met | 1280x720 capture, ");
    assert_non_null(strstr(text, "\n## At 1280x720 from a capture at that size\n"));
    assert_row(text, "sparse + splatting", "| 15.00 ms (15.00–15.00); mean 60.00 ms | 16.7 fps | 66.7 fps | 0 / 10 | 1.50× |");
    assert_row(text, "sparse", "| 10.00 ms (10.00–10.00); mean 50.00 ms | 20.0 fps | 100.0 fps | 0 / 10 | 1.25× |");
    r->hd.ok = 0;
    /* a mode without numbers gives n/a, not a verdict */
    r->mode[BENCH_MESH].run.ok = 0;
    r->warp.ok = 0;
    r->w = 64;
    r->ngrowth = 0;
    write_report(r, path, dir, text, sizeof text);
    assert_row(text, "adaptive faster than mesh", "| n/a | n/a | n/a | n/a |");
    assert_row(text, "adaptive at 296x222", "| n/a | n/a | n/a | n/a | not measured at 296x222 |");
    assert_row(text, "bare warp loop within 3× of 750 M samples/s", "| n/a | n/a | n/a | n/a |");
    ldir_free(r);
}

/* The warp-loop LDI: every sample of the views kept (no merging), an empty twin, and an output
 * camera that sees the scene; small frames here (the bench uses 480x360). */
static void test_warp_ldi(void **st)
{
    (void)st;
    ldir_err e = {0};
    ldi L = {0}, E = {0};
    cam oc;
    assert_int_equal(bench_warp_ldi(96, 72, &L, &E, &oc, &e), 0);
    assert_true(L.n > 3000); /* the central sphere alone fills a good part of each view */
    assert_int_equal(L.stats.merged, 0);
    assert_int_equal(L.n + L.stats.dropped_outside + L.stats.dropped_behind + L.stats.dropped_cap +
                     L.stats.dropped_free, L.stats.in_valid);
    assert_true(L.stats.max_layers_seen >= 2); /* views disagree: several layers somewhere */
    assert_int_equal(E.n, 0);
    assert_int_equal(oc.w, 96);
    warp_out f = {0};
    assert_int_equal(warp_out_init(&f, oc.w, oc.h, &e), 0);
    warp_stats ws;
    assert_int_equal(warp_frame(&L, &oc, &f, &ws, &e), 0);
    assert_true(ws.written > 96 * 72 / 5);
    assert_int_equal(warp_frame(&E, &oc, &f, &ws, &e), 0);
    assert_int_equal(ws.written, 0);
    warp_out_free(&f);
    ldi_free(&L);
    ldi_free(&E);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fit_exact_power_laws),
        cmocka_unit_test(test_svg_points_inside),
        cmocka_unit_test(test_svg_axes),
        cmocka_unit_test(test_completeness_known_share),
        cmocka_unit_test(test_holemap_and_sheet),
        cmocka_unit_test(test_font_glyphs),
        cmocka_unit_test(test_text_draw),
        cmocka_unit_test(test_sheet_labels),
        cmocka_unit_test(test_time_stats_mean_and_median),
        cmocka_unit_test(test_report_targets_follow_numbers),
        cmocka_unit_test(test_warp_ldi),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
