/* test_metrics.c: frame metrics (PSNR, SSIM, holes, wrong surface, non-finite pixels), the golden
 * comparison, and the frame discovery / summary / JSON of eval. Tiny analytic images only. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "eval/eval.h"
#include "eval/metrics.h"

/* float storage of the test values: 1e-6 relative is far below any effect tested */
#define DB_EPS 1e-4
#define VAL_EPS 1e-6

static const char *const RGBAZ[] = {"R", "G", "B", "A", "Z"};

/* An 8x4 frame whose colour encodes x and y (so swaps and flips change it), A = 1, Z = 2 + x/8. */
static void make_xy(img *im, int w, int h)
{
    ldir_err e = {0};
    assert_int_equal(img_alloc(im, w, h, 5, RGBAZ, &e), 0);
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            float *p = im->px + (j * w + i) * 5;
            p[0] = 0.1f + 0.6f * (float)i / (float)w;
            p[1] = 0.1f + 0.6f * (float)j / (float)h;
            p[2] = 0.5f;
            p[3] = 1.0f;
            p[4] = 2.0f + (float)i / 8.0f;
        }
}

static void copy_img(img *dst, const img *src)
{
    ldir_err e = {0};
    const char *names[IMG_MAX_CH];
    for (int c = 0; c < src->nch; c++) names[c] = src->ch[c];
    assert_int_equal(img_alloc(dst, src->w, src->h, src->nch, names, &e), 0);
    memcpy(dst->px, src->px, sizeof(float) * (size_t)src->w * (size_t)src->h * (size_t)src->nch);
}

static float *px(img *im, int i, int j)
{
    return im->px + (j * im->w + i) * im->nch;
}

static void test_psnr_constant_offset_is_20db(void **st)
{
    (void)st;
    img t, r;
    make_xy(&t, 8, 4);
    copy_img(&r, &t);
    for (int p = 0; p < 32; p++)
        for (int c = 0; c < 3; c++) r.px[p * 5 + c] += 0.1f;
    metrics m;
    ldir_err e = {0};
    assert_int_equal(metrics_frame(&r, &t, &m, &e), 0);
    /* mse = 0.1^2 -> 10 log10(1 / 0.01) = 20 dB */
    assert_true(fabs(m.psnr_covered - 20.0) < DB_EPS);
    assert_true(fabs(m.psnr_frame - 20.0) < DB_EPS);
    assert_true(fabs(metrics_psnr(0.01) - 20.0) < 1e-12);
    assert_int_equal(m.nonfinite, 0);
    img_free(&t);
    img_free(&r);
}

static void test_identical_images(void **st)
{
    (void)st;
    img t, r;
    make_xy(&t, 8, 4);
    px(&t, 7, 0)[3] = 0; /* one background pixel, so that extra is defined */
    copy_img(&r, &t);
    metrics m;
    ldir_err e = {0};
    assert_int_equal(metrics_frame(&r, &t, &m, &e), 0);
    assert_true(isinf(m.psnr_covered) && m.psnr_covered > 0);
    assert_true(isinf(m.psnr_frame) && m.psnr_frame > 0);
    assert_true(fabs(m.ssim - 1.0) < 1e-9);
    assert_true(m.holes == 0.0 && m.wrong_surface == 0.0 && m.extra == 0.0);
    assert_int_equal(m.n_covered, 31);
    img_free(&t);
    img_free(&r);
}

static void test_ssim_perturbed_below_one_and_symmetric(void **st)
{
    (void)st;
    img t, r;
    make_xy(&t, 16, 12);
    copy_img(&r, &t);
    for (int j = 0; j < 12; j++)
        for (int i = 0; i < 16; i++) px(&r, i, j)[1] += ((i * 7 + j * 3) % 5) * 0.03f;
    metrics a, b;
    ldir_err e = {0};
    assert_int_equal(metrics_frame(&r, &t, &a, &e), 0);
    assert_int_equal(metrics_frame(&t, &r, &b, &e), 0);
    assert_true(a.ssim < 0.999 && a.ssim > 0.0);
    assert_true(fabs(a.ssim - b.ssim) < 1e-12);
    img_free(&t);
    img_free(&r);
}

static void test_ssim_flat_offset_is_luminance_term(void **st)
{
    (void)st;
    img t, r;
    ldir_err e = {0};
    assert_int_equal(img_alloc(&t, 8, 4, 5, RGBAZ, &e), 0);
    assert_int_equal(img_alloc(&r, 8, 4, 5, RGBAZ, &e), 0);
    for (int p = 0; p < 32; p++) {
        float tv[5] = {0.4f, 0.4f, 0.4f, 1, 1}, rv[5] = {0.5f, 0.5f, 0.5f, 1, 1};
        memcpy(t.px + p * 5, tv, sizeof tv);
        memcpy(r.px + p * 5, rv, sizeof rv);
    }
    metrics m;
    assert_int_equal(metrics_frame(&r, &t, &m, &e), 0);
    /* Flat: sigma = 0, the contrast-structure term is C2 / C2 = 1; Y = grey (weights sum to 1). */
    double c1 = 0.01 * 0.01, x = 0.5, y = 0.4;
    double want = (2 * x * y + c1) / (x * x + y * y + c1);
    assert_true(fabs(m.ssim - want) < VAL_EPS);
    assert_true(m.ssim < 1.0);
    img_free(&t);
    img_free(&r);
}

/* Plain reference: the 2-D window summed directly per pixel, clipped and masked (metrics.h). */
static double ssim_reference(const float *a, const float *b, const unsigned char *mask, int w, int h)
{
    double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03, sum = 0;
    long n = 0;
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            if (!mask[j * w + i]) continue;
            double s0 = 0, sa = 0, sb = 0, saa = 0, sbb = 0, sab = 0;
            for (int dy = -5; dy <= 5; dy++)
                for (int dx = -5; dx <= 5; dx++) {
                    int x = i + dx, y = j + dy;
                    if (x < 0 || y < 0 || x >= w || y >= h || !mask[y * w + x]) continue;
                    double g = exp(-(dx * dx + dy * dy) / (2 * 1.5 * 1.5));
                    double va = a[y * w + x], vb = b[y * w + x];
                    s0 += g, sa += g * va, sb += g * vb;
                    saa += g * va * va, sbb += g * vb * vb, sab += g * va * vb;
                }
            double ma = sa / s0, mb = sb / s0;
            double va = saa / s0 - ma * ma, vb = sbb / s0 - mb * mb, cab = sab / s0 - ma * mb;
            sum += (2 * ma * mb + c1) * (2 * cab + c2) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
            n++;
        }
    return sum / (double)n;
}

static void test_ssim_separable_matches_reference(void **st)
{
    (void)st;
    enum { W = 17, H = 13 };
    float a[W * H], b[W * H];
    unsigned char mask[W * H];
    unsigned s = 12345;
    for (int p = 0; p < W * H; p++) {
        s = s * 1103515245u + 12345u;
        a[p] = (float)((s >> 8) & 0xffff) / 65535.0f;
        s = s * 1103515245u + 12345u;
        b[p] = 0.7f * a[p] + 0.3f * (float)((s >> 8) & 0xffff) / 65535.0f;
        mask[p] = (p % 7) != 3; /* scattered masked-out pixels */
    }
    double got, want = ssim_reference(a, b, mask, W, H);
    ldir_err e = {0};
    assert_int_equal(metrics_ssim(a, b, mask, W, H, &got, &e), 0);
    assert_true(fabs(got - want) < 1e-12);
    assert_true(want > 0.1 && want < 0.99);
    /* no mask = all pixels */
    memset(mask, 1, sizeof mask);
    want = ssim_reference(a, b, mask, W, H);
    assert_int_equal(metrics_ssim(a, b, NULL, W, H, &got, &e), 0);
    assert_true(fabs(got - want) < 1e-12);
}

/* truth covers columns 0..5 (24 pixels); the render covers columns 0..3 (16) and pixel (7, 2). */
static void test_holes_wrong_surface_extra(void **st)
{
    (void)st;
    img t, r;
    make_xy(&t, 8, 4);
    copy_img(&r, &t);
    for (int j = 0; j < 4; j++)
        for (int i = 0; i < 8; i++) {
            if (i >= 6) px(&t, i, j)[3] = 0;
            if (i >= 4) px(&r, i, j)[3] = 0;
        }
    px(&r, 7, 2)[3] = 1;
    /* 3 pixels of the wrong layer (5% deeper), 1 within tolerance (1% deeper) */
    px(&r, 0, 0)[4] *= 1.05f;
    px(&r, 1, 1)[4] *= 1.05f;
    px(&r, 3, 3)[4] *= 0.95f;
    px(&r, 2, 2)[4] *= 1.01f;
    metrics m;
    ldir_err e = {0};
    assert_int_equal(metrics_frame(&r, &t, &m, &e), 0);
    assert_int_equal(m.n_covered, 24);
    assert_int_equal(m.n_holes, 8);
    assert_true(fabs(m.holes - 8.0 / 24.0) < 1e-12);
    assert_int_equal(m.n_both, 16);
    assert_int_equal(m.n_wrong, 3);
    assert_true(fabs(m.wrong_surface - 3.0 / 16.0) < 1e-12);
    assert_int_equal(m.n_empty, 8);
    assert_true(fabs(m.extra - 1.0 / 8.0) < 1e-12);
    assert_int_equal(m.has_z, 1);
    img_free(&t);
    img_free(&r);
}

/* The tight wrong-surface metric beside the 2 % one: depth errors of 1 % are wrong only in the
 * tight metric (0.5 %), errors of 3 % in both; 0.2 % in neither. */
static void test_wrong_surface_tight(void **st)
{
    (void)st;
    img t, r;
    make_xy(&t, 8, 4);
    copy_img(&r, &t);
    px(&r, 0, 0)[4] *= 1.01f; /* 1 %: the back of a thin part */
    px(&r, 1, 0)[4] *= 0.99f;
    px(&r, 2, 1)[4] *= 1.01f;
    px(&r, 3, 1)[4] *= 1.03f; /* 3 %: another layer */
    px(&r, 4, 2)[4] *= 0.97f;
    px(&r, 5, 3)[4] *= 1.002f; /* 0.2 %: resampling */
    metrics m;
    ldir_err e = {0};
    assert_int_equal(metrics_frame(&r, &t, &m, &e), 0);
    assert_int_equal(m.n_both, 32);
    assert_int_equal(m.n_wrong, 2);
    assert_int_equal(m.n_wrong_tight, 5);
    assert_true(fabs(m.wrong_surface - 2.0 / 32.0) < 1e-12);
    assert_true(fabs(m.wrong_surface_tight - 5.0 / 32.0) < 1e-12);
    /* the thresholds are the named ones: 1 % lies between them */
    assert_true(EVAL_WRONG_TIGHT_REL < 0.01 && 0.01 < EVAL_WRONG_SURFACE_REL);
    /* without Z in the render both are undefined */
    static const char *const rgba[] = {"R", "G", "B", "A"};
    img nz;
    assert_int_equal(img_alloc(&nz, 8, 4, 4, rgba, &e), 0);
    for (int p = 0; p < 32; p++) memcpy(nz.px + 4 * p, r.px + 5 * p, 4 * sizeof(float));
    assert_int_equal(metrics_frame(&nz, &t, &m, &e), 0);
    assert_true(isnan(m.wrong_surface) && isnan(m.wrong_surface_tight));
    img_free(&nz);
    img_free(&t);
    img_free(&r);
}

static void test_nonfinite_counted_and_excluded(void **st)
{
    (void)st;
    img t, r;
    make_xy(&t, 8, 4);
    copy_img(&r, &t);
    for (int p = 0; p < 32; p++)
        for (int c = 0; c < 3; c++) r.px[p * 5 + c] += 0.1f;
    px(&r, 2, 1)[0] = NAN;
    px(&r, 5, 3)[4] = INFINITY; /* non-colour channel: still flags the pixel */
    px(&r, 6, 0)[3] = 0;        /* a hole, to see that denominators drop the NaN pixels */
    metrics m;
    ldir_err e = {0};
    assert_int_equal(metrics_frame(&r, &t, &m, &e), 0);
    assert_int_equal(m.nonfinite, 2);
    assert_int_equal(m.truth_nonfinite, 0);
    assert_true(fabs(m.psnr_covered - 20.0) < DB_EPS); /* NaN would poison it if included */
    assert_true(fabs(m.psnr_frame - 20.0) < DB_EPS);
    assert_true(isfinite(m.ssim));
    assert_int_equal(m.n_covered, 30);
    assert_true(fabs(m.holes - 1.0 / 30.0) < 1e-12);
    /* NaN in the truth is counted on its own */
    px(&t, 0, 0)[1] = NAN;
    assert_int_equal(metrics_frame(&r, &t, &m, &e), 0);
    assert_int_equal(m.truth_nonfinite, 1);
    assert_int_equal(m.nonfinite, 2);
    assert_int_equal(m.n_covered, 29);
    img_free(&t);
    img_free(&r);
}

/* The render's channels stored as Z, B, A, R, G: found by name, the result is the same. */
static void test_channels_by_name(void **st)
{
    (void)st;
    img t, r;
    ldir_err e = {0};
    make_xy(&t, 8, 4);
    const char *names[] = {"Z", "B", "A", "R", "G"};
    const int from[] = {4, 2, 3, 0, 1};
    assert_int_equal(img_alloc(&r, 8, 4, 5, names, &e), 0);
    for (int p = 0; p < 32; p++)
        for (int c = 0; c < 5; c++) r.px[p * 5 + c] = t.px[p * 5 + from[c]];
    metrics m;
    assert_int_equal(metrics_frame(&r, &t, &m, &e), 0);
    assert_true(isinf(m.psnr_frame));
    assert_true(fabs(m.ssim - 1.0) < 1e-9);
    assert_true(m.wrong_surface == 0.0);
    /* offset B only (index 1 in the render): mse = 0.2^2 / 3 */
    for (int p = 0; p < 32; p++) r.px[p * 5 + 1] += 0.2f;
    assert_int_equal(metrics_frame(&r, &t, &m, &e), 0);
    assert_true(fabs(m.mse_frame - 0.04 / 3.0) < VAL_EPS);
    assert_true(m.wrong_surface == 0.0 && m.holes == 0.0);
    img_free(&t);
    img_free(&r);
}

static void test_rgb_only_and_bad_input(void **st)
{
    (void)st;
    img t, r, small;
    ldir_err e = {0};
    const char *rgb[] = {"R", "G", "B"};
    assert_int_equal(img_alloc(&t, 8, 4, 3, rgb, &e), 0);
    assert_int_equal(img_alloc(&r, 8, 4, 3, rgb, &e), 0);
    metrics m;
    assert_int_equal(metrics_frame(&r, &t, &m, &e), 0);
    assert_int_equal(m.has_z, 0);
    assert_true(isnan(m.wrong_surface)); /* no Z: undefined, not 0 */
    assert_int_equal(m.n_covered, 32);  /* no A: every pixel covered */
    assert_true(m.holes == 0.0 && isnan(m.extra));

    assert_int_equal(img_alloc(&small, 4, 4, 3, rgb, &e), 0);
    e = (ldir_err){0};
    assert_int_equal(metrics_frame(&small, &t, &m, &e), LDIR_ERANGE);
    assert_non_null(strstr(e.msg, "4x4"));
    img_free(&small);

    const char *rg[] = {"R", "G", "Y"};
    assert_int_equal(img_alloc(&small, 8, 4, 3, rg, &e), 0);
    e = (ldir_err){0};
    assert_int_equal(metrics_frame(&small, &t, &m, &e), LDIR_EFORMAT);
    assert_non_null(strstr(e.msg, "channel B"));
    img_free(&small);
    img_free(&t);
    img_free(&r);
}

/* ---- golden ---- */

static void make_grey(img *im, int w, int h, float v)
{
    ldir_err e = {0};
    assert_int_equal(img_alloc(im, w, h, 4, RGBAZ, &e), 0);
    for (int p = 0; p < w * h * 4; p++) im->px[p] = v;
}

static void test_golden_within_tolerance(void **st)
{
    (void)st;
    img a, b;
    make_grey(&a, 64, 64, 0.5f);
    make_grey(&b, 64, 64, 0.5f + 1.0f / 255.0f);
    golden_result r;
    assert_int_equal(metrics_compare_golden(&a, &b, NULL, &r), 0);
    assert_int_equal(r.pass, 1);
    assert_int_equal(r.nfail, 0);
    assert_string_equal(r.why, "");
    /* one pixel at 0.05: beyond the per-pixel threshold, within ceiling and share */
    px(&b, 10, 20)[2] = 0.55f;
    assert_int_equal(metrics_compare_golden(&a, &b, NULL, &r), 0);
    assert_int_equal(r.nfail, 1);
    /* at 0.2 it crosses the hard ceiling */
    px(&b, 10, 20)[2] = 0.7f;
    assert_int_equal(metrics_compare_golden(&a, &b, NULL, &r), 1);
    assert_int_equal(r.pass, 0);
    assert_int_equal(r.max_x, 10);
    assert_int_equal(r.max_y, 20);
    assert_string_equal(r.max_ch, "B");
    assert_non_null(strstr(r.why, "max difference"));
    /* a looser ceiling lets it pass */
    golden_tol t = {.hard = 0.5};
    assert_int_equal(metrics_compare_golden(&a, &b, &t, &r), 0);
    img_free(&a);
    img_free(&b);
}

static void test_golden_too_many_small_failures(void **st)
{
    (void)st;
    img a, b;
    make_grey(&a, 64, 64, 0.5f);
    make_grey(&b, 64, 64, 0.5f);
    golden_result r;
    for (int k = 0; k < 4; k++) px(&b, k, 0)[0] = 0.52f; /* 4 / 4096 < 0.1% */
    assert_int_equal(metrics_compare_golden(&a, &b, NULL, &r), 0);
    assert_int_equal(r.nfail, 4);
    for (int k = 4; k < 10; k++) px(&b, k, 0)[0] = 0.52f; /* 10 / 4096 > 0.1% */
    assert_int_equal(metrics_compare_golden(&a, &b, NULL, &r), 1);
    assert_int_equal(r.nfail, 10);
    assert_non_null(strstr(r.why, "10 pixels"));
    /* exact comparison: one failing pixel is too many */
    golden_tol t = {.fail_share = -1};
    for (int k = 1; k < 10; k++) px(&b, k, 0)[0] = 0.5f;
    assert_int_equal(metrics_compare_golden(&a, &b, &t, &r), 1);
    img_free(&a);
    img_free(&b);
}

static void test_golden_nan_and_channels(void **st)
{
    (void)st;
    img a, b, c;
    make_grey(&a, 8, 4, 0.5f);
    make_grey(&b, 8, 4, 0.5f);
    golden_result r;
    px(&a, 3, 2)[1] = NAN;
    assert_int_equal(metrics_compare_golden(&a, &b, NULL, &r), 1);
    assert_int_equal(r.nonfinite_mismatch, 1);
    assert_non_null(strstr(r.why, "NaN"));
    px(&b, 3, 2)[1] = NAN; /* NaN in both: agree */
    assert_int_equal(metrics_compare_golden(&a, &b, NULL, &r), 0);
    px(&b, 3, 2)[1] = INFINITY; /* NaN vs inf: not the same */
    assert_int_equal(metrics_compare_golden(&a, &b, NULL, &r), 1);
    px(&b, 3, 2)[1] = NAN;

    /* same names in another order: compared by name, pass */
    ldir_err e = {0};
    const char *names[] = {"A", "B", "G", "R"};
    assert_int_equal(img_alloc(&c, 8, 4, 4, names, &e), 0);
    for (int p = 0; p < 32; p++)
        for (int k = 0; k < 4; k++) c.px[p * 4 + k] = a.px[p * 4 + (3 - k)];
    assert_int_equal(metrics_compare_golden(&a, &c, NULL, &r), 0);
    /* a value differing in one named channel is found through the mapping */
    px(&c, 0, 0)[2] = 0.9f; /* "G" */
    assert_int_equal(metrics_compare_golden(&a, &c, NULL, &r), 1);
    assert_string_equal(r.max_ch, "G");
    snprintf(c.ch[2], IMG_CHNAME, "Z"); /* now R, G, B, A vs A, B, Z, R */
    assert_int_equal(metrics_compare_golden(&a, &c, NULL, &r), 1);
    assert_int_equal(r.channels_ok, 0);
    img_free(&c);
    make_grey(&c, 4, 8, 0.5f);
    assert_int_equal(metrics_compare_golden(&a, &c, NULL, &r), 1);
    assert_int_equal(r.size_ok, 0);
    img_free(&a);
    img_free(&b);
    img_free(&c);
}

/* ---- eval: frames, summary, JSON ---- */

static void touch(const char *dir, const char *name)
{
    char p[512];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "w");
    assert_non_null(f);
    fclose(f);
}

static void test_find_frames(void **st)
{
    (void)st;
    char dir[] = "/tmp/ldir_test_metrics_XXXXXX";
    assert_non_null(mkdtemp(dir));
    touch(dir, "r.0000.exr");
    touch(dir, "r.0002.exr");
    touch(dir, "r.12345.exr"); /* wider than the run: frames_name makes it too */
    touch(dir, "r.12.exr");    /* narrower: not a name of the pattern */
    touch(dir, "r.00003.exr"); /* zero-padded beyond the run: not made by frames_name */
    touch(dir, "r.0001.png");
    touch(dir, "q.0004.exr");
    char pat[512];
    snprintf(pat, sizeof pat, "%s/r.####.exr", dir);
    long *f, n;
    ldir_err e = {0};
    assert_int_equal(eval_find_frames(pat, &f, &n, &e), 0);
    assert_int_equal(n, 3);
    assert_int_equal(f[0], 0);
    assert_int_equal(f[1], 2);
    assert_int_equal(f[2], 12345);
    ldir_free(f);
    /* no '#': NAME.####.EXT, as frames_name */
    snprintf(pat, sizeof pat, "%s/q.exr", dir);
    assert_int_equal(eval_find_frames(pat, &f, &n, &e), 0);
    assert_int_equal(n, 1);
    assert_int_equal(f[0], 4);
    ldir_free(f);
    fs_remove_tree(dir);
}

static void test_summary_and_json(void **st)
{
    (void)st;
    eval_report r = {0};
    eval_frame fr[4];
    memset(fr, 0, sizeof fr);
    const double ps[4] = {INFINITY, 40, 20, 30};
    for (int i = 0; i < 4; i++) {
        fr[i].frame = i;
        fr[i].m.psnr_covered = fr[i].m.psnr_frame = ps[i];
        fr[i].m.ssim = 0.9;
        fr[i].m.holes = 0.1 * i;
        fr[i].m.wrong_surface = NAN; /* e.g. PNG frames */
        fr[i].m.wrong_surface_tight = 0.25 * i; /* its own statistics, not wrong_surface's */
        fr[i].m.extra = 0;
    }
    fr[2].m.nonfinite = 5;
    ldir_err e = {0};
    assert_int_equal(eval_summarize(fr, 4, &r.sum, &e), 0);
    assert_int_equal(r.sum.identical_covered, 1);
    assert_int_equal(r.sum.psnr_covered.n, 3);
    assert_true(fabs(r.sum.psnr_covered.mean - 30) < 1e-12);
    assert_true(fabs(r.sum.psnr_covered.median - 30) < 1e-12);
    assert_true(r.sum.psnr_covered.min == 20 && r.sum.psnr_covered.max == 40);
    assert_true(fabs(r.sum.holes.median - 0.15) < 1e-12); /* even count: mean of the middle two */
    assert_int_equal(r.sum.wrong_surface.n, 0);
    assert_int_equal(r.sum.wrong_surface_tight.n, 4);
    assert_true(fabs(r.sum.wrong_surface_tight.mean - 0.375) < 1e-12);
    assert_true(r.sum.wrong_surface_tight.max == 0.75);
    assert_int_equal(r.sum.nonfinite, 5);
    assert_int_equal(r.sum.flagged, 1);

    snprintf(r.render, sizeof r.render, "a\"b.####.exr");
    r.frames = fr;
    r.nframes = 4;
    char *text;
    size_t len;
    assert_int_equal(eval_json(&r, &text, &len, &e), 0);
    assert_int_equal(strlen(text), len);
    assert_null(strstr(text, "nan"));
    assert_null(strstr(text, "inf"));
    assert_non_null(strstr(text, "\"render\":\"a\\\"b.####.exr\""));
    assert_non_null(strstr(text, "\"frame\":0,"));
    assert_non_null(strstr(text, "\"psnr_covered\":null,\"identical_covered\":true"));
    assert_non_null(strstr(text, "\"psnr_covered\":40,\"identical_covered\":false"));
    assert_non_null(strstr(text, "\"wrong_surface\":null"));
    assert_non_null(strstr(text, "\"wrong_surface_tight\":0.5,"));  /* frame 2 */
    assert_non_null(strstr(text, "\"wrong_surface_tight\":{\"mean\":0.375,"));
    assert_non_null(strstr(text, "\"wrong_surface_tight_rel\":0.005"));
    /* the text table has the tight column and summary row */
    char *tab = NULL;
    size_t tlen = 0;
    FILE *tf = open_memstream(&tab, &tlen);
    assert_non_null(tf);
    assert_int_equal(eval_write_table(tf, &r), 0);
    fclose(tf);
    assert_non_null(strstr(tab, " wrong_t "));
    const char *row = strstr(tab, "\nwrong_surface_tight ");
    assert_non_null(row);
    double mean, mn, mx, med;
    long nf;
    assert_int_equal(sscanf(row + 20, "%lf %lf %lf %lf %ld", &mean, &mn, &mx, &med, &nf), 5);
    assert_true(fabs(mean - 0.375) < 1e-6 && mn == 0 && fabs(mx - 0.75) < 1e-6 && nf == 4);
    free(tab);
    assert_non_null(strstr(text, "\"summary\":{\"frames\":4"));
    assert_non_null(strstr(text, "\"flagged_frames\":1"));
    ldir_free(text);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_psnr_constant_offset_is_20db),
        cmocka_unit_test(test_identical_images),
        cmocka_unit_test(test_ssim_perturbed_below_one_and_symmetric),
        cmocka_unit_test(test_ssim_flat_offset_is_luminance_term),
        cmocka_unit_test(test_ssim_separable_matches_reference),
        cmocka_unit_test(test_holes_wrong_surface_extra),
        cmocka_unit_test(test_wrong_surface_tight),
        cmocka_unit_test(test_nonfinite_counted_and_excluded),
        cmocka_unit_test(test_channels_by_name),
        cmocka_unit_test(test_rgb_only_and_bad_input),
        cmocka_unit_test(test_golden_within_tolerance),
        cmocka_unit_test(test_golden_too_many_small_failures),
        cmocka_unit_test(test_golden_nan_and_channels),
        cmocka_unit_test(test_find_frames),
        cmocka_unit_test(test_summary_and_json),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
