/* ivpsnr.c: IV-PSNR (see ivpsnr.h): per pixel the best match within the search window, the
 * squared error of that match per component, a PSNR per component, their weighted mean. */
#include "eval/ivpsnr.h"

#include <math.h>
#include <stddef.h>

#include "core/alloc.h"
#include "eval/metrics.h"

/* BT.709 YCbCr from R G B in [0, 1] (Cb, Cr centred on 0.5, full range). ldir's colours are
 * linear, and so is its IV-PSNR, like its PSNR (MPEG's material is gamma-coded Y'CbCr). */
static void ivpsnr_ycbcr(const float *rgb, float *o)
{
    const double r = rgb[0], g = rgb[1], b = rgb[2];
    const double y = EVAL_LUMA_R * r + EVAL_LUMA_G * g + EVAL_LUMA_B * b;
    o[0] = (float)y;
    o[1] = (float)((b - y) / (2.0 * (1.0 - EVAL_LUMA_B)) + 0.5);
    o[2] = (float)((r - y) / (2.0 * (1.0 - EVAL_LUMA_R)) + 0.5);
}

/* One direction: each pixel of tst, shifted by gcd, against its best match in ref's window.
 * Returns the weighted mean of the per-component PSNRs. */
static double ivpsnr_one_way(const float *tst, const float *ref, int w, int h, const double gcd[3])
{
    static const double wt[3] = {IVPSNR_W_Y, IVPSNR_W_CB, IVPSNR_W_CR};
    double sse[3] = {0, 0, 0};
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++) {
            const float *t = tst + 3 * ((size_t)y * (size_t)w + (size_t)x);
            const double v[3] = {t[0] + gcd[0], t[1] + gcd[1], t[2] + gcd[2]};
            double best = INFINITY, bd[3] = {0, 0, 0};
            for (int dy = -IVPSNR_SEARCH_RANGE; dy <= IVPSNR_SEARCH_RANGE; dy++)
                for (int dx = -IVPSNR_SEARCH_RANGE; dx <= IVPSNR_SEARCH_RANGE; dx++) {
                    int xx = x + dx, yy = y + dy;
                    xx = xx < 0 ? 0 : xx >= w ? w - 1 : xx;
                    yy = yy < 0 ? 0 : yy >= h ? h - 1 : yy;
                    const float *r = ref + 3 * ((size_t)yy * (size_t)w + (size_t)xx);
                    double d[3], s = 0;
                    for (int c = 0; c < 3; c++) {
                        d[c] = v[c] - r[c];
                        s += wt[c] * d[c] * d[c];
                    }
                    if (s < best) { /* the first of equal matches: the window's scan order */
                        best = s;
                        for (int c = 0; c < 3; c++) bd[c] = d[c] * d[c];
                    }
                }
            for (int c = 0; c < 3; c++) sse[c] += bd[c];
        }
    if (sse[0] == 0 && sse[1] == 0 && sse[2] == 0) return INFINITY;
    double q = 0;
    const double npx = (double)w * (double)h;
    for (int c = 0; c < 3; c++) {
        const double p = metrics_psnr(sse[c] / npx);
        q += wt[c] * (p < IVPSNR_MAX_DB ? p : IVPSNR_MAX_DB);
    }
    return q / (wt[0] + wt[1] + wt[2]);
}

int ivpsnr_frame(const float *a, const float *b, int w, int h, int sa, int sb, double *out, ldir_err *e)
{
    const size_t npx = (size_t)w * (size_t)h;
    size_t bytes;
    float *ya = NULL, *yb = NULL;
    if (alloc_size3(npx, 3, sizeof(float), &bytes) || !(ya = ldir_malloc(bytes)) || !(yb = ldir_malloc(bytes))) {
        ldir_free(ya);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for IV-PSNR of a %dx%d frame", w, h);
    }
    double mean[3] = {0, 0, 0};
    for (size_t p = 0; p < npx; p++) {
        ivpsnr_ycbcr(a + p * (size_t)sa, ya + 3 * p);
        ivpsnr_ycbcr(b + p * (size_t)sb, yb + 3 * p);
        for (int c = 0; c < 3; c++) mean[c] += (double)yb[3 * p + c] - (double)ya[3 * p + c];
    }
    /* global component difference: the mean offset truth - render, at most 1 % of the peak */
    double gcd[3], ngcd[3];
    const double lim = IVPSNR_UNNOTICEABLE * EVAL_PSNR_PEAK;
    for (int c = 0; c < 3; c++) {
        double g = mean[c] / (double)npx;
        gcd[c] = g < -lim ? -lim : g > lim ? lim : g;
        ngcd[c] = -gcd[c];
    }
    const double r2t = ivpsnr_one_way(ya, yb, w, h, gcd), t2r = ivpsnr_one_way(yb, ya, w, h, ngcd);
    *out = r2t < t2r ? r2t : t2r;
    ldir_free(ya);
    ldir_free(yb);
    return 0;
}
