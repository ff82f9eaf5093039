/* test_ivpsnr.c: IV-PSNR (ivpsnr.h) against its definition: identical frames, a one-pixel shift
 * and a global offset under 1 % forgiven, symmetry, and a one-pixel frame computed by hand. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "eval/ivpsnr.h"
#include "eval/metrics.h"

#define W 24
#define H 16

static void noise(float *p, int n, unsigned seed)
{
    for (int i = 0; i < n; i++) {
        seed = seed * 1103515245u + 12345u;
        p[i] = 0.1f + 0.8f * (float)(seed >> 8) / 16777216.0f;
    }
}

static double rgb_psnr(const float *a, const float *b, int n)
{
    double se = 0;
    for (int i = 0; i < n; i++) se += ((double)a[i] - b[i]) * ((double)a[i] - b[i]);
    return metrics_psnr(se / n);
}

static double iv(const float *a, const float *b, int w, int h)
{
    double v = NAN;
    ldir_err e = {0};
    assert_int_equal(ivpsnr_frame(a, b, w, h, 3, 3, &v, &e), 0);
    return v;
}

static void test_definition(void **st)
{
    (void)st;
    static float a[W * H * 3], b[W * H * 3];
    noise(a, W * H * 3, 7);
    assert_true(isinf(iv(a, a, W, H)) && iv(a, a, W, H) > 0);
    /* the content moved one pixel right: every pixel has its match in the window */
    for (int y = 0; y < H; y++)
        for (int x = 0; x < W; x++)
            for (int c = 0; c < 3; c++)
                b[3 * (y * W + x) + c] = a[3 * (y * W + (x > 0 ? x - 1 : 0)) + c];
    const double p = rgb_psnr(a, b, W * H * 3), q = iv(a, b, W, H);
    assert_true(p < 20.0);
    assert_true(q > p + 15.0);
    assert_true(fabs(iv(b, a, W, H) - q) < 1e-9); /* the lower of both directions: symmetric */
    /* a global offset of 0.5 % of the peak: the component difference takes it all */
    for (int i = 0; i < W * H * 3; i++) b[i] = a[i] + 0.005f;
    assert_true(rgb_psnr(a, b, W * H * 3) < 47.0);
    assert_true(iv(a, b, W, H) > IVPSNR_MAX_DB - 1e-6); /* float rounding only, each capped */
    /* one component exact (grey): it counts IVPSNR_MAX_DB, not infinity */
    static float g[W * H * 3], k[W * H * 3];
    for (int i = 0; i < W * H; i++) {
        g[3 * i] = g[3 * i + 1] = g[3 * i + 2] = a[3 * i];
        k[3 * i] = k[3 * i + 1] = k[3 * i + 2] = a[3 * i] * 0.9f; /* grey too: Cb, Cr equal */
    }
    const double gv = iv(g, k, W, H);
    assert_true(isfinite(gv) && gv > 2.0 * IVPSNR_MAX_DB / 6.0 && gv < IVPSNR_MAX_DB);
}

/* One pixel, R 0.5 -> 0.6: dY = 0.2126 * 0.1, dCb = -dY / (2 (1 - 0.0722)),
 * dCr = (0.1 - dY) / (2 (1 - 0.2126)); each global difference is clipped to 0.01, what is left is
 * the error; PSNRs weighted 4:1:1. */
static void test_one_pixel(void **st)
{
    (void)st;
    const float a[3] = {0.5f, 0.5f, 0.5f}, b[3] = {0.6f, 0.5f, 0.5f};
    const double dr = (double)b[0] - a[0];
    const double dy = 0.2126 * dr, dcb = -dy / (2 * (1 - 0.0722)), dcr = (dr - dy) / (2 * (1 - 0.2126));
    const double d[3] = {dy, dcb, dcr}, wt[3] = {4, 1, 1};
    double want = 0;
    for (int c = 0; c < 3; c++) {
        double left = fabs(d[c]) - 0.01;
        want += wt[c] * (-10.0 * log10(left * left));
    }
    want /= 6.0;
    assert_true(fabs(iv(a, b, 1, 1) - want) < 1e-3);
}

static void test_alloc_failure(void **st)
{
    (void)st;
    static float a[W * H * 3];
    double v;
    ldir_err e = {0};
    for (long k = 1; k <= 2; k++) {
        alloc_fail_at(k);
        int rc = ivpsnr_frame(a, a, W, H, 3, 3, &v, &e);
        alloc_fail_at(0);
        assert_int_equal(rc, LDIR_ENOMEM);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_definition),
        cmocka_unit_test(test_one_pixel),
        cmocka_unit_test(test_alloc_failure),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
