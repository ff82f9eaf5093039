/* warp.h: incremental warping of an LDI into an output view (thesis 3.4.3) in McMillan's
 * occlusion-compatible order: no z-buffer, a later sample simply overwrites.
 *
 * Usage:
 *     warp_out f = {0};
 *     if (warp_out_init(&f, out_cam.w, out_cam.h, &e)) ...   // f owns its four arrays
 *     warp_frame(&L, &out_cam, &f, &stats, &e);             // as often as wanted (stats may be NULL)
 *     ... f.rgb, f.a, f.z ...
 *     warp_out_free(&f);
 *
 * Frame layout (row 0 at the top, pixel p = j * w + i): rgb[3p..3p+2] colour, a[p] coverage (1 = a
 * sample landed, 0 = hole), z[p] camera depth of the output camera along its optical axis (0 in
 * holes), src[p] the LDI sample index k that won the pixel (WARP_NONE in holes). A sample whose
 * projection (u, v) lies in [i, i+1) x [j, j+1) lands in pixel (i, j): pixel centres at (i + 0.5,
 * j + 0.5), the camera.h convention. Samples behind the output camera (w <= 0) are skipped.
 *
 * Row spans (render/recon.h produces them, render/crack.h and frame.c consume them): int32_t
 * span[2 * h] describes a frame whose pixels of row y outside [span[2y], span[2y + 1]) are all holes
 * (a = 0, rgb = 0, z = 0, src = WARP_NONE); lo >= hi: the whole row. Half-open, unlike the
 * inclusive LDI spans of ldi.h. A pass that knows them can skip the empty part of every row.
 *
 * The maths (docs/render.md): with T = C_out * C_L^-1 (eq. 3.4, cam_proj_matrix in double) and the
 * generalised disparity delta = 1 / depth of a sample at LDI pixel centre (x, y),
 *     T (x, y, 1, delta) = start + delta * T[:,3]                 (eq. 3.6, exact: affine in delta)
 *     start(x + 1, y) = start(x, y) + T[:,0]                      (eq. 3.7, "Xiner")
 * and the output is u = h0 / h2, v = h1 / h2, Z = h2 / delta: one divide per sample.
 * Order: the output camera's centre projected into the LDI image is the epipole e (homogeneous
 * third component w_e = its LDI depth). w_e > 0: every sheet is walked toward e; w_e < 0: away
 * from it; w_e = 0: e at infinity, walked toward it. The epipole's row and column cut the image into
 * up to four sheets. Within one LDI pixel the layers go back to front in *output* depth.
 * Ties (Mark & Bishop 1997): the order is exact for samples on one output ray; two samples that
 * land in the same output pixel from different rays (rounding to pixels) are drawn in scan order, so
 * a farther one may win by a fraction of a pixel near silhouettes (test_warp bounds it against zref;
 * docs/render.md, "Ties").
 */
#ifndef LDIR_WARP_H
#define LDIR_WARP_H

#include <stddef.h>
#include <stdint.h>

#include "core/camera.h"
#include "core/err.h"
#include "render/ldi.h"

#define WARP_NONE UINT32_MAX

typedef struct warp_out {
    int w, h;
    float *rgb;    /* 3 * w * h */
    float *a;      /* w * h */
    float *z;      /* w * h */
    uint32_t *src; /* w * h */
} warp_out;

typedef struct warp_stats {
    double eu, ev, ew; /* epipole in LDI pixels (eu, ev) and its w (LDI depth of the output centre) */
    int toward;        /* 1: sheets walked toward the epipole, 0: away */
    int sheets;        /* non-empty sheets (1..4) */
    size_t written;    /* covered output pixels */
} warp_stats;

/* Allocate a w x h frame (LDIR_ERANGE for a bad size, LDIR_ENOMEM). */
int warp_out_init(warp_out *o, int w, int h, ldir_err *e);
void warp_out_free(warp_out *o);

/* Warp L into out_cam. o must be out_cam->w x out_cam->h (else LDIR_EUSAGE). */
int warp_frame(const ldi *L, const cam *out_cam, warp_out *o, warp_stats *st, ldir_err *e);

/* The frame set-up every LDI kernel shares (warp_frame here, render/recon.h, render/splat.h):
 * T = C_out * C_L^-1 rows 0..2 and McMillan's sheets. A kernel walks, for each sheet s:
 *     for (y = s.y0; y != s.y1; y += s.ys) { start = T * (s.x0 + 0.5, y + 0.5, 1, 0);
 *         for (x = s.x0; x != s.x1; x += s.xs, start += s.xs * T[:,0]) layers of pixel (x, y),
 *             far to near storage order when start.z > 0, near to far otherwise }          */
typedef struct warp_sheet_range {
    int y0, y1, ys, x0, x1, xs; /* rows y0, y0 + ys, ... excluding y1; columns likewise; ys, xs = +-1 */
} warp_sheet_range;

typedef struct warp_plan {
    double T[3][4];
    int ow, oh;                 /* output size */
    int nsheets;                /* 0..4 */
    warp_sheet_range sheet[4];
    warp_stats st;              /* epipole, direction, sheets (written = 0) */
} warp_plan;

/* Clip one row y of a sheet walk (columns xa, xa + xs, ... excluding xb) to the row's non-empty
 * span (ldi.h L->span): the skipped pixels hold no samples, so the kernel's writes are the same.
 * Returns 0 when nothing is left. */
static inline int warp_row_clip(const ldi *L, int y, int xs, int *xa, int *xb)
{
    if (!L->span) return 1;
    int lo = L->span[2 * y], hi = L->span[2 * y + 1];
    if (lo > hi) return 0;
    if (xs > 0) {
        if (*xa < lo) *xa = lo;
        if (*xb > hi + 1) *xb = hi + 1;
        return *xa < *xb;
    }
    if (*xa > hi) *xa = hi;
    if (*xb < lo - 1) *xb = lo - 1;
    return *xa > *xb;
}

/* McMillan's walk over one sheet r of plan P (thesis 3.4.3, eqs. 3.6 and 3.7): per row one
 * matrix-row product, per pixel a vector add, the layers of a pixel far to near (the order follows
 * the sign of w). SAMPLE(k, s0, s1, s2) is the caller's per-sample code, a function-like macro, so
 * that it inlines into this loop in each kernel (recon.c, splat.c); warp.c's point kernel keeps a
 * hand-tuned copy of the same walk. */
#define WARP_WALK_SHEET(P, L, r, SAMPLE)                                                           \
    do {                                                                                           \
        const double(*ww_T)[4] = (P)->T;                                                           \
        const double ww_i0 = (r)->xs * ww_T[0][0], ww_i1 = (r)->xs * ww_T[1][0],                   \
                     ww_i2 = (r)->xs * ww_T[2][0]; /* eq. 3.7 */                                    \
        for (int ww_y = (r)->y0; ww_y != (r)->y1; ww_y += (r)->ys) {                               \
            int ww_xa = (r)->x0, ww_xb = (r)->x1;                                                  \
            if (!warp_row_clip((L), ww_y, (r)->xs, &ww_xa, &ww_xb)) continue; /* empty row ends */ \
            double ww_xc = ww_xa + 0.5, ww_yc = ww_y + 0.5;                                        \
            double ww_s0 = ww_T[0][0] * ww_xc + ww_T[0][1] * ww_yc + ww_T[0][2];                   \
            double ww_s1 = ww_T[1][0] * ww_xc + ww_T[1][1] * ww_yc + ww_T[1][2];                   \
            double ww_s2 = ww_T[2][0] * ww_xc + ww_T[2][1] * ww_yc + ww_T[2][2];                   \
            const uint32_t *ww_off = (L)->off + (size_t)ww_y * (size_t)(L)->w;                     \
            for (int ww_x = ww_xa; ww_x != ww_xb;                                                  \
                 ww_x += (r)->xs, ww_s0 += ww_i0, ww_s1 += ww_i1, ww_s2 += ww_i2) {                \
                uint32_t ww_k0 = ww_off[ww_x], ww_k1 = ww_off[ww_x + 1];                           \
                if (ww_k0 == ww_k1) continue;                                                      \
                if (ww_s2 > 0) {                                                                   \
                    for (uint32_t ww_k = ww_k1; ww_k-- > ww_k0;) SAMPLE(ww_k, ww_s0, ww_s1, ww_s2); \
                } else {                                                                           \
                    for (uint32_t ww_k = ww_k0; ww_k < ww_k1; ww_k++)                              \
                        SAMPLE(ww_k, ww_s0, ww_s1, ww_s2);                                         \
                }                                                                                  \
            }                                                                                      \
        }                                                                                          \
    } while (0)

/* Fill P for warping L into out_cam (LDIR_EUSAGE for an unbuilt LDI, LDIR_EDEGENERATE). */
int warp_plan_make(const ldi *L, const cam *out_cam, warp_plan *P, ldir_err *e);
/* Check o is an allocated out_cam->w x out_cam->h frame (LDIR_EUSAGE naming `who` otherwise). */
int warp_out_check(const warp_out *o, const cam *out_cam, const char *who, ldir_err *e);
/* The resolve every kernel ends with: for pixels with src != WARP_NONE colour from L, a = 1 and
 * z = z * depth[src] (kernels store h2 in z); holes get rgb = 0, a = 0, z = 0. Returns covered pixels. */
size_t warp_resolve(const ldi *L, warp_out *o);

/* warp_frame's first pass alone, the bare incremental loop (row start, vector add, one divide,
 * scatter: eqs. 3.6, 3.7): o->src holds each pixel's last-drawn sample (WARP_NONE: none) and o->z
 * its h2, as warp_frame has them before warp_resolve; rgb and a are not written. warp_frame is
 * this and warp_resolve. For the bench (bench/bench.h, the warp loop's samples per second) and
 * tests. */
int warp_frame_scatter(const ldi *L, const cam *out_cam, warp_out *o, warp_stats *st, ldir_err *e);

/* For tests: the (u, v) the incremental kernel computes for every sample k, in uv[2k], uv[2k + 1]
 * (NaN for samples with w <= 0). uv holds 2 * L->n doubles. */
int warp_trace_uv(const ldi *L, const cam *out_cam, double *uv, ldir_err *e);

#endif
