/* ivpsnr.h: IV-PSNR (Dziembowski, Mieloch, Stankowski, Grzelka, "IV-PSNR - the objective quality
 * metric for immersive video applications", IEEE TCSVT 32(11), 2022) with the defaults of MPEG's
 * reference software: Y'CbCr (BT.709) components weighted 4:1:1, corresponding pixel shift within
 * +-2 pixels (a 5x5 window), global component difference clipped to 1 % of the peak, the lower of
 * the two directions (render against truth, truth against render).
 *
 *     double iv;
 *     if (ivpsnr_frame(ra, ta, w, h, 3, 3, &iv, &e)) ...   // ra, ta: interleaved R G B, stride 3
 *
 * Inputs are ldir's linear colours with peak EVAL_PSNR_PEAK (1); non-finite values must have been
 * replaced by the caller (metrics.c passes 0 for them). Pixels outside the frame are its nearest
 * edge pixel (the reference software's margins). +INFINITY for identical frames.
 */
#ifndef LDIR_IVPSNR_H
#define LDIR_IVPSNR_H

#include "core/err.h"

#define IVPSNR_SEARCH_RANGE 2    /* +-2 pixels: the 5x5 window */
#define IVPSNR_UNNOTICEABLE 0.01 /* largest global shift a component may get, share of the peak */
#define IVPSNR_W_Y 4             /* component weights Y':Cb:Cr, for the search and the average */
#define IVPSNR_W_CB 1
#define IVPSNR_W_CR 1
/* A component without error would make the weighted mean infinite whatever the others say (a
 * grey scene has Cb = Cr = 0.5 in both frames); it counts this many dB instead. Only frames equal
 * in every component get +INFINITY. A deviation from the reference software, which prints inf. */
#define IVPSNR_MAX_DB 100.0

/* a, b: w*h pixels with stride sa, sb floats, R G B first. LDIR_ENOMEM is the only failure. */
int ivpsnr_frame(const float *a, const float *b, int w, int h, int sa, int sb, double *out, ldir_err *e);

#endif
