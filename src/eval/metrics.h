/* metrics.h: image metrics of one rendered frame against its ground truth, and the golden-image
 * comparison of the test suite (docs/eval.md).
 *
 * One frame (`ldir eval`, `ldir bench`):
 *     img render, truth;                     // img_read: channels are found by name, any order
 *     metrics m; ldir_err e = {0};
 *     if (metrics_frame(&render, &truth, &m, &e)) ... // e.code LDIR_ERANGE: resolutions differ,
 *                                                     // LDIR_EFORMAT: no channel R, G or B
 *     m.psnr_covered, m.ssim, m.holes, ...            // NaN = undefined (no pixel to measure)
 * Needed channels: R, G, B in both. A (coverage) is optional: an image without A covers every
 * pixel (PNG without alpha). Z is optional: without Z in both, wrong_surface and
 * wrong_surface_tight are NaN, has_z = 0.
 * Nothing is allocated in *out; metrics_frame allocates scratch and frees it before returning.
 *
 * Non-finite pixels (NaN or inf in any channel) are never averaged: they are counted
 * (nonfinite for the render, truth_nonfinite for the truth) and left out of every other metric,
 * numerators and denominators alike.
 *
 * Golden images (tests):
 *     golden_tol t = {0};                    // 0 = default for every field
 *     golden_result r;
 *     if (metrics_compare_golden(&got, &want, &t, &r)) fail(r.why);
 */
#ifndef LDIR_METRICS_H
#define LDIR_METRICS_H

#include "core/err.h"
#include "image/image.h"

/* A pixel is covered when its A exceeds this (A is 0 or 1 in our files; 0.5 splits them). */
#define EVAL_COVER_THRESH 0.5
/* Wrong surface: covered in both and |Z - Z_truth| > EVAL_WRONG_SURFACE_REL * Z_truth. 2% of the
 * depth separates a different layer from depth quantisation and warp resampling error. */
#define EVAL_WRONG_SURFACE_REL 0.02
/* Tight wrong surface, a second metric beside it (docs/adaptive-quality.md, "How quality is
 * measured"): covered in both and |Z - Z_truth| > EVAL_WRONG_TIGHT_REL * Z_truth. 2 % is 7 cm at
 * the mannequin's 3.6 m, wider than a 4 cm rod or a limb, so a render showing the back side of a
 * thin part (the other face of the same object, seen through a seam) counts as the right surface
 * under it and the damage shows only in PSNR. 0.5 % is about 1.8 cm at 3.6 m: the back of a 4 cm
 * rod counts as wrong, while the warp's depth resampling (a fraction of a 5.4 mm voxel) and float
 * depth stay well inside. */
#define EVAL_WRONG_TIGHT_REL 0.005
/* PSNR peak signal: colours are linear floats nominally in [0, 1]. */
#define EVAL_PSNR_PEAK 1.0
/* SSIM (Wang, Bovik, Sheikh, Simoncelli 2004): luminance of Rec. 709, 11x11 Gaussian window of
 * sigma 1.5, K1 = 0.01, K2 = 0.03, dynamic range L = 1. */
#define EVAL_SSIM_RADIUS 5 /* window 2 * 5 + 1 = 11 */
#define EVAL_SSIM_SIGMA 1.5
#define EVAL_SSIM_K1 0.01
#define EVAL_SSIM_K2 0.03
#define EVAL_SSIM_L 1.0
#define EVAL_LUMA_R 0.2126
#define EVAL_LUMA_G 0.7152
#define EVAL_LUMA_B 0.0722

typedef struct metrics {
    int w, h;
    int has_z;              /* both images have Z */
    double psnr_covered;    /* dB over truth-covered pixels, RGB; +INFINITY if identical there */
    double psnr_frame;      /* dB over the whole frame, RGB; +INFINITY if identical */
    double mse_covered, mse_frame; /* the mean squared errors behind them (per channel) */
    double ssim;            /* mean SSIM of luminance over the frame's pixels */
    double iv_psnr;         /* IV-PSNR over the whole frame (ivpsnr.h; metrics_frame_iv), else NaN */
    double holes;           /* truth-covered pixels the render left empty / truth-covered */
    double wrong_surface;   /* covered in both with the wrong depth / covered in both */
    double wrong_surface_tight; /* the same with EVAL_WRONG_TIGHT_REL (NaN without Z) */
    double extra;           /* render covers, truth does not / pixels the truth leaves empty */
    long nonfinite;         /* render pixels with NaN or inf in any channel */
    long truth_nonfinite;   /* truth pixels with NaN or inf in any channel */
    long n_covered;         /* truth-covered finite pixels (denominator of holes) */
    long n_holes, n_both, n_wrong, n_wrong_tight, n_empty, n_extra;
} metrics;

/* Compare render with truth (same resolution). Channels are looked up by name. */
int metrics_frame(const img *render, const img *truth, metrics *out, ldir_err *e);

/* metrics_frame, and IV-PSNR (ivpsnr.h) over the whole frame into out->iv_psnr, non-finite
 * pixels taken as 0 (`ldir eval`; the bench leaves it out: 50 window matches a pixel). */
int metrics_frame_iv(const img *render, const img *truth, metrics *out, ldir_err *e);

/* PSNR of a mean squared error: 10 log10(peak^2 / mse); +INFINITY for 0, NaN for NaN. */
double metrics_psnr(double mse);

/* Mean SSIM of the luminance planes ya and yb (w*h each, row-major). Every pixel gets the 11x11
 * window clipped to the image; the Gaussian weights are renormalised over the pixels inside the
 * image whose mask is non-zero (mask NULL = all). The mean runs over the masked-in pixels.
 * NaN when no pixel is masked in; LDIR_ENOMEM on allocation failure. */
int metrics_ssim(const float *ya, const float *yb, const unsigned char *mask, int w, int h,
                 double *out, ldir_err *e);

/* Golden comparison, idiff-like. Every field 0 = its default: */
#define GOLDEN_FAIL_DEFAULT (3.0 / 255.0) /* per-channel |a - b| above which a pixel fails */
#define GOLDEN_SHARE_DEFAULT 0.001        /* share of failing pixels allowed (0.1%) */
#define GOLDEN_HARD_DEFAULT 0.1           /* no channel of any pixel may differ by more */
typedef struct golden_tol {
    double fail;       /* 0 = default; < 0 = exact (any difference fails the pixel) */
    double fail_share; /* 0 = default; < 0 = no failing pixel allowed */
    double hard;       /* 0 = default; < 0 = no ceiling beyond the share rule */
} golden_tol;

typedef struct golden_result {
    int pass;             /* 1 = a and b agree within the tolerances */
    int size_ok;          /* same width and height */
    int channels_ok;      /* same set of channel names (order may differ) */
    long npixels;
    long nonfinite_mismatch; /* channel values where one side is NaN/inf and the other is not the
                              * same non-finite value (NaN vs finite, inf vs -inf, ...) */
    long nfail;           /* pixels with some channel beyond tol.fail */
    double fail_share;    /* nfail / npixels */
    double max_diff;      /* largest |a - b| over finite pairs */
    int max_x, max_y;     /* where it is */
    char max_ch[IMG_CHNAME];
    char why[256];        /* first reason for failing; "" on pass */
} golden_result;

/* 0 if a and b match within t (NULL = defaults), 1 if not; *r says why. Never allocates. */
int metrics_compare_golden(const img *a, const img *b, const golden_tol *t, golden_result *r);

#endif
