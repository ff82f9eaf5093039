/* metrics.c: frame metrics against the ground truth and the golden comparison (see metrics.h).
 * The thesis judges its renders by eye (chapter 5: "holes", "quality"); these are the measurable
 * versions of those words: holes, the wrong layer showing through a disocclusion, PSNR and SSIM. */
#include "eval/metrics.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "eval/ivpsnr.h"

/* Named channels of one image, -1 where absent. */
typedef struct metrics_chan {
    int r, g, b, a, z;
} metrics_chan;

static int metrics_find(const img *im, const char *who, metrics_chan *c, ldir_err *e)
{
    c->r = img_channel(im, "R");
    c->g = img_channel(im, "G");
    c->b = img_channel(im, "B");
    c->a = img_channel(im, "A");
    c->z = img_channel(im, "Z");
    const char *miss = c->r < 0 ? "R" : c->g < 0 ? "G" : c->b < 0 ? "B" : NULL;
    if (miss) return err_set(e, LDIR_EFORMAT, NULL, 0, "%s image has no channel %s", who, miss);
    return 0;
}

static int metrics_pixel_finite(const float *p, int nch)
{
    for (int c = 0; c < nch; c++)
        if (!isfinite(p[c])) return 0;
    return 1;
}

/* No A channel: the image covers every pixel (an RGB PNG is a full frame). */
static int metrics_covered(const float *p, int a)
{
    return a < 0 || p[a] > EVAL_COVER_THRESH;
}

static double metrics_luma(const float *p, const metrics_chan *c)
{
    return EVAL_LUMA_R * p[c->r] + EVAL_LUMA_G * p[c->g] + EVAL_LUMA_B * p[c->b];
}

double metrics_psnr(double mse)
{
    if (isnan(mse)) return NAN;
    if (mse <= 0) return INFINITY;
    return 10.0 * log10(EVAL_PSNR_PEAK * EVAL_PSNR_PEAK / mse);
}

static double metrics_ratio(long num, long den)
{
    return den > 0 ? (double)num / (double)den : NAN;
}

/* Sums of the six SSIM moments (mask, x, y, xx, yy, xy) over a window, separable: a horizontal
 * pass into tmp, the vertical pass done per pixel in metrics_ssim. Pixels outside the image or
 * masked out weigh 0, so the window shrinks at the borders instead of reading padding. */
#define SSIM_NQ 6

int metrics_ssim(const float *ya, const float *yb, const unsigned char *mask, int w, int h,
                 double *out, ldir_err *e)
{
    LDIR_ASSERT(w > 0 && h > 0);
    size_t npx = (size_t)w * (size_t)h, bytes;
    if (alloc_size3(npx, SSIM_NQ, sizeof(double), &bytes))
        return err_set(e, LDIR_ERANGE, NULL, 0, "%dx%d image too large for SSIM", w, h);
    double *tmp = ldir_malloc(bytes);
    if (!tmp) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for SSIM of %dx%d", w, h);

    double g[2 * EVAL_SSIM_RADIUS + 1];
    for (int k = -EVAL_SSIM_RADIUS; k <= EVAL_SSIM_RADIUS; k++)
        g[k + EVAL_SSIM_RADIUS] = exp(-(double)(k * k) / (2.0 * EVAL_SSIM_SIGMA * EVAL_SSIM_SIGMA));

    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            double s[SSIM_NQ] = {0};
            for (int k = -EVAL_SSIM_RADIUS; k <= EVAL_SSIM_RADIUS; k++) {
                int x = i + k;
                if (x < 0 || x >= w) continue;
                size_t q = (size_t)j * (size_t)w + (size_t)x;
                if (mask && !mask[q]) continue;
                double wt = g[k + EVAL_SSIM_RADIUS], a = ya[q], b = yb[q];
                s[0] += wt;
                s[1] += wt * a;
                s[2] += wt * b;
                s[3] += wt * a * a;
                s[4] += wt * b * b;
                s[5] += wt * a * b;
            }
            memcpy(tmp + ((size_t)j * (size_t)w + (size_t)i) * SSIM_NQ, s, sizeof s);
        }

    const double c1 = (EVAL_SSIM_K1 * EVAL_SSIM_L) * (EVAL_SSIM_K1 * EVAL_SSIM_L);
    const double c2 = (EVAL_SSIM_K2 * EVAL_SSIM_L) * (EVAL_SSIM_K2 * EVAL_SSIM_L);
    double sum = 0;
    long n = 0;
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            size_t p = (size_t)j * (size_t)w + (size_t)i;
            if (mask && !mask[p]) continue;
            double s[SSIM_NQ] = {0};
            for (int k = -EVAL_SSIM_RADIUS; k <= EVAL_SSIM_RADIUS; k++) {
                int y = j + k;
                if (y < 0 || y >= h) continue;
                const double *t = tmp + ((size_t)y * (size_t)w + (size_t)i) * SSIM_NQ;
                double wt = g[k + EVAL_SSIM_RADIUS];
                for (int q = 0; q < SSIM_NQ; q++) s[q] += wt * t[q];
            }
            LDIR_ASSERT(s[0] > 0); /* the centre pixel itself is masked in */
            double mx = s[1] / s[0], my = s[2] / s[0];
            double vx = s[3] / s[0] - mx * mx, vy = s[4] / s[0] - my * my;
            double cxy = s[5] / s[0] - mx * my;
            sum += ((2 * mx * my + c1) * (2 * cxy + c2)) /
                   ((mx * mx + my * my + c1) * (vx + vy + c2));
            n++;
        }
    ldir_free(tmp);
    *out = n > 0 ? sum / (double)n : NAN;
    return 0;
}

static int metrics_frame_rgb(const img *render, const img *truth, metrics *out, float *rgb, ldir_err *e);

int metrics_frame(const img *render, const img *truth, metrics *out, ldir_err *e)
{
    return metrics_frame_rgb(render, truth, out, NULL, e);
}

int metrics_frame_iv(const img *render, const img *truth, metrics *out, ldir_err *e)
{
    size_t bytes;
    if (alloc_size3((size_t)render->w * (size_t)render->h, 6, sizeof(float), &bytes))
        return err_set(e, LDIR_ERANGE, NULL, 0, "%dx%d image too large", render->w, render->h);
    float *rgb = ldir_malloc(bytes);
    if (!rgb) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for a %dx%d frame", render->w, render->h);
    int rc = metrics_frame_rgb(render, truth, out, rgb, e);
    if (!rc) {
        const size_t n3 = 3 * (size_t)out->w * (size_t)out->h;
        rc = ivpsnr_frame(rgb, rgb + n3, out->w, out->h, 3, 3, &out->iv_psnr, e);
    }
    ldir_free(rgb);
    return rc;
}

/* metrics_frame; rgb (6 w h floats, or NULL): the render's and the truth's R G B packed, one
 * after the other, 0 where a pixel is not finite. */
static int metrics_frame_rgb(const img *render, const img *truth, metrics *out, float *rgb, ldir_err *e)
{
    memset(out, 0, sizeof *out);
    out->iv_psnr = NAN;
    metrics_chan cr, ct;
    if (render->w != truth->w || render->h != truth->h)
        return err_set(e, LDIR_ERANGE, NULL, 0, "render is %dx%d but truth is %dx%d", render->w,
                       render->h, truth->w, truth->h);
    if (metrics_find(render, "render", &cr, e) || metrics_find(truth, "truth", &ct, e))
        return e ? e->code : LDIR_EFORMAT;
    int w = render->w, h = render->h;
    size_t npx = (size_t)w * (size_t)h, bytes;
    out->w = w;
    out->h = h;
    out->has_z = cr.z >= 0 && ct.z >= 0;

    if (alloc_size3(npx, 2 * sizeof(float) + 1, 1, &bytes))
        return err_set(e, LDIR_ERANGE, NULL, 0, "%dx%d image too large", w, h);
    float *ya = ldir_malloc(bytes);
    if (!ya) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for a %dx%d frame", w, h);
    float *yb = ya + npx;
    unsigned char *ok = (unsigned char *)(yb + npx);

    double se_cov = 0, se_all = 0;
    long n_all = 0;
    for (size_t p = 0; p < npx; p++) {
        const float *pr = render->px + p * (size_t)render->nch;
        const float *pt = truth->px + p * (size_t)truth->nch;
        int fr = metrics_pixel_finite(pr, render->nch), ft = metrics_pixel_finite(pt, truth->nch);
        if (!fr) out->nonfinite++;
        if (!ft) out->truth_nonfinite++;
        ok[p] = (unsigned char)(fr && ft);
        ya[p] = yb[p] = 0;
        if (rgb) {
            float *qa = rgb + 3 * p, *qb = rgb + 3 * (npx + p);
            const int ia[3] = {cr.r, cr.g, cr.b}, ib[3] = {ct.r, ct.g, ct.b};
            for (int c = 0; c < 3; c++) {
                qa[c] = fr ? pr[ia[c]] : 0.0f;
                qb[c] = ft ? pt[ib[c]] : 0.0f;
            }
        }
        if (!ok[p]) continue;
        ya[p] = (float)metrics_luma(pr, &cr);
        yb[p] = (float)metrics_luma(pt, &ct);

        double se = 0;
        const int ir[3] = {cr.r, cr.g, cr.b}, it[3] = {ct.r, ct.g, ct.b};
        for (int c = 0; c < 3; c++) {
            double d = (double)pr[ir[c]] - (double)pt[it[c]];
            se += d * d;
        }
        se_all += se;
        n_all++;

        int covr = metrics_covered(pr, cr.a), covt = metrics_covered(pt, ct.a);
        if (covt) {
            out->n_covered++;
            se_cov += se;
            if (!covr) out->n_holes++;
        } else {
            out->n_empty++;
            if (covr) out->n_extra++;
        }
        if (covr && covt) {
            out->n_both++;
            if (out->has_z) {
                double zr = pr[cr.z], zt = pt[ct.z];
                const double dz = fabs(zr - zt);
                if (dz > EVAL_WRONG_SURFACE_REL * fabs(zt)) out->n_wrong++;
                if (dz > EVAL_WRONG_TIGHT_REL * fabs(zt)) out->n_wrong_tight++;
            }
        }
    }
    out->mse_covered = out->n_covered > 0 ? se_cov / (3.0 * (double)out->n_covered) : NAN;
    out->mse_frame = n_all > 0 ? se_all / (3.0 * (double)n_all) : NAN;
    out->psnr_covered = metrics_psnr(out->mse_covered);
    out->psnr_frame = metrics_psnr(out->mse_frame);
    out->holes = metrics_ratio(out->n_holes, out->n_covered);
    out->wrong_surface = out->has_z ? metrics_ratio(out->n_wrong, out->n_both) : NAN;
    out->wrong_surface_tight = out->has_z ? metrics_ratio(out->n_wrong_tight, out->n_both) : NAN;
    out->extra = metrics_ratio(out->n_extra, out->n_empty);
    int rc = metrics_ssim(ya, yb, ok, w, h, &out->ssim, e);
    ldir_free(ya);
    return rc;
}

/* Non-finite values agree only with the identical non-finite value (NaN with NaN, +inf with
 * +inf); a NaN where the other image has a number is always a failure, whatever the tolerance. */
static int golden_nonfinite_same(float a, float b)
{
    if (isnan(a) || isnan(b)) return isnan(a) && isnan(b);
    return a == b; /* both infinite (caller checked one is) */
}

static int golden_fail(golden_result *r, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static int golden_fail(golden_result *r, const char *fmt, ...)
{
    if (r->why[0] == '\0') {
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(r->why, sizeof r->why, fmt, ap);
        va_end(ap);
    }
    r->pass = 0;
    return 1;
}

static double golden_pick(double v, double def)
{
    return v == 0 ? def : v < 0 ? 0 : v;
}

int metrics_compare_golden(const img *a, const img *b, const golden_tol *t, golden_result *r)
{
    memset(r, 0, sizeof *r);
    r->pass = 1;
    r->max_x = r->max_y = -1;
    golden_tol d = t ? *t : (golden_tol){0};
    double fail = golden_pick(d.fail, GOLDEN_FAIL_DEFAULT);
    double share = golden_pick(d.fail_share, GOLDEN_SHARE_DEFAULT);
    double hard = d.hard == 0 ? GOLDEN_HARD_DEFAULT : d.hard < 0 ? INFINITY : d.hard;

    r->size_ok = a->w == b->w && a->h == b->h;
    if (!r->size_ok)
        return golden_fail(r, "size %dx%d vs %dx%d", a->w, a->h, b->w, b->h);
    /* Same set of names: equal counts and every name of each found in the other. */
    r->channels_ok = a->nch == b->nch;
    for (int c = 0; r->channels_ok && c < a->nch; c++)
        if (img_channel(b, a->ch[c]) < 0 || img_channel(a, b->ch[c]) < 0) r->channels_ok = 0;
    if (!r->channels_ok) return golden_fail(r, "channel names differ");

    int map[IMG_MAX_CH];
    for (int c = 0; c < a->nch; c++) map[c] = img_channel(b, a->ch[c]);
    r->npixels = (long)a->w * (long)a->h;
    for (int j = 0; j < a->h; j++)
        for (int i = 0; i < a->w; i++) {
            size_t p = (size_t)j * (size_t)a->w + (size_t)i;
            const float *pa = a->px + p * (size_t)a->nch, *pb = b->px + p * (size_t)b->nch;
            int failed = 0;
            for (int c = 0; c < a->nch; c++) {
                float va = pa[c], vb = pb[map[c]];
                if (!isfinite(va) || !isfinite(vb)) {
                    if (!golden_nonfinite_same(va, vb)) {
                        r->nonfinite_mismatch++;
                        failed = 1;
                    }
                    continue;
                }
                double diff = fabs((double)va - (double)vb);
                if (diff > r->max_diff) {
                    r->max_diff = diff;
                    r->max_x = i;
                    r->max_y = j;
                    snprintf(r->max_ch, sizeof r->max_ch, "%s", a->ch[c]);
                }
                if (diff > fail) failed = 1;
            }
            if (failed) r->nfail++;
        }
    r->fail_share = r->npixels > 0 ? (double)r->nfail / (double)r->npixels : 0;
    if (r->nonfinite_mismatch > 0)
        golden_fail(r, "%ld channel values are NaN/inf in one image only", r->nonfinite_mismatch);
    if (r->max_diff > hard)
        golden_fail(r, "max difference %.6g at (%d, %d) channel %s exceeds %.6g", r->max_diff,
                    r->max_x, r->max_y, r->max_ch, hard);
    if (r->fail_share > share)
        golden_fail(r, "%ld pixels (%.4g%%) differ by more than %.6g (allowed %.4g%%)", r->nfail,
                    100.0 * r->fail_share, fail, 100.0 * share);
    return r->pass ? 0 : 1;
}
