/* splat.h: splatting an LDI (Shade et al., SIGGRAPH 1998, "splat size computation"; thesis 2.1, the
 * `splat` baseline): each sample is drawn as a square sized from its normal and distances, in
 * McMillan's order (no z-buffer, later splats overwrite).
 *
 * Usage:
 *     splat_lut lut = {0};
 *     per frame:  if (splat_lut_update(&lut, &L, &out_cam, &e)) ...   // after any ldi_build too
 *                 if (warp_frame_splat(&L, &lut, &out_cam, &f, &e)) ... // f as warp_frame's
 *     splat_lut_free(&lut);
 * splat_lut_update quantises every sample (a key and an LDI extent per sample, owned by lut) when L
 * is new (L->serial differs), then recomputes the table for out_cam (SPLAT_NKEYS entries).
 * warp_frame_splat refuses (LDIR_EUSAGE) a lut not updated for this L and this camera.
 *
 * Size (linear, output pixels per LDI pixel) from Shade's projected area of one LDI pixel's surface
 * patch, (d1 / d2)^2 (cos th2 / cos th1) (fx2 / fx1)^2: the patch's axes are (d1 / d2)(fx2 / fx1)
 * across the tilt and that times cos th2 / cos th1 along it, and the square's side is the longer:
 *     size = (d1 / d2) * max(1, cos th2 / cos th1) * (fx2 / fx1)
 * (Shade's square root of the area, the axes' geometric mean, under-covers the longer axis: cracks
 * along it wherever the output sees a surface less obliquely than the LDI; docs/render.md.)
 * d1, d2: distance of the point from the LDI / output camera centre; th1, th2: angle between the
 * normal and the line of sight to each; fx = (w / 2) / tan(fov / 2), so fx2 / fx1 is Shade's
 * res2 tan(fov1 / 2) / (res1 tan(fov2 / 2)) with res = width. splat_size_direct evaluates it exactly.
 * The table (Shade's approximation): th -> phi, the angle between the normal and each camera's
 * optical axis, and d2 -> Z2, the output depth, so that size = lut[key] / Z2, with
 *     lut[key] = d1 * max(1, max(cos phi2, 0) / max(cos phi1, SPLAT_COS_MIN)) * fx2 / fx1
 * at the key's cell centre. Key = (nx bin, ny bin, depth bin): the normal in the LDI camera frame,
 * nx, ny in SPLAT_NQ uniform bins over [-1, 1] (nz from unit length, facing the LDI camera), and the
 * LDI depth in SPLAT_ND bins uniform in log depth between the LDI's smallest and largest depth
 * (relative depth error <= (dmax / dmin)^(1 / (2 SPLAT_ND)) - 1, 3.7% for a 1:10 range).
 *
 * Sample extent (our extension, docs/render.md): Shade's size is for a sample that stands for one
 * LDI pixel. Our LDIs are fed from views at other angles, so a sample next to an empty LDI pixel
 * stands for more: its footprint box (ldi.h foot: half-widths ex, ey >= 1/2 and centre offsets ox,
 * oy, in LDI pixels from the LDI pixel centre; ex = 1/2, ox = 0 where the LDI is dense), each side
 * capped at SPLAT_SIDE_MAX LDI pixels, kept in lut->box. Drawn: the output box centred at
 * (u + s ox, v + s oy) with half-widths (s ex, s ey), s = size * SPLAT_SIZE_SLACK (below), i.e.
 * Shade's square of side s where the LDI is dense.
 *
 * Footprint (splat_span per axis): the pixels whose centres lie in (c - h, c + h] (half-open), and
 * always the pixel holding (u, v) (the point warp's). A half-width of 1/2 is the point warp; samples
 * spaced exactly 2h apart tile a row with no gap and no double cover, whatever their phase (the
 * earlier rounding to 1x1 below 1.25 left every crack of a 1.0-1.25x magnification open). Sides
 * are capped at SPLAT_SIZE_MAX pixels. All pixels take the sample's colour and output depth (flat
 * splats, no alpha kernel: the frame has binary coverage); the box's pixels other than (u, v)'s do
 * not cover a sample more than SPLAT_FRINGE_REL nearer (splat.c).
 */
#ifndef LDIR_SPLAT_H
#define LDIR_SPLAT_H

#include <stddef.h>
#include <stdint.h>

#include "core/camera.h"
#include "core/err.h"
#include "render/ldi.h"
#include "render/warp.h"

#define SPLAT_NQ 16 /* bins per normal component (4 bits each) */
#define SPLAT_ND 32 /* depth bins (5 bits) */
#define SPLAT_NKEYS (SPLAT_NQ * SPLAT_NQ * SPLAT_ND)
/* cos phi1 floor: a surface seen within ~84 degrees of edge-on in the LDI (its patch would splat
 * without bound; the 5x5 cap applies anyway). */
#define SPLAT_COS_MIN 0.1
/* Largest footprint side (output px): Shade's largest kernel; a bigger size is a surface seen
 * edge-on in the output or a camera much closer than the LDI's, where a splat would smear anyway. */
#define SPLAT_SIZE_MAX 5.0
/* Slack on the table's size for what it does not model: off axis the perspective footprint is
 * anisotropic even for a surface tilted with the camera, by up to tan(beta) tan(alpha) (beta: the
 * output camera turned against the LDI camera, <= 5 degrees, the regeneration threshold of
 * render/frame.h; alpha: off the optical axis, <= 19 degrees, half the diagonal of a 30-degree
 * frame): 3%. At the bare size neighbours 1% too far apart leave a pixel (test_fills_cracks: 94
 * interior holes at 1.67x, 2 degrees off axis; 0 with the slack). */
#define SPLAT_SIZE_SLACK 1.03

typedef struct splat_lut {
    uint64_t serial;        /* L->serial the keys belong to (0 = none) */
    size_t n;               /* keys */
    uint16_t *key;          /* n per-sample keys */
    float *box;             /* 4 n: per-sample LDI extent (ex, ey, ox, oy; above), sides capped */
    double dmin, dmax;      /* LDI depth range of the depth bins */
    cam out;                /* the camera the table is for */
    float val[SPLAT_NKEYS]; /* size * Z2 */
} splat_lut;

int splat_lut_update(splat_lut *lut, const ldi *L, const cam *out_cam, ldir_err *e);
void splat_lut_free(splat_lut *lut);

int warp_frame_splat(const ldi *L, const splat_lut *lut, const cam *out_cam, warp_out *f, ldir_err *e);

/* Shade's size (linear, output px) evaluated exactly for world point p with unit world normal n. */
double splat_size_direct(const cam *ldi_cam, const cam *out_cam, v3 p, v3 n);
/* The table's size for sample k at output depth z2 (> 0): without the extent and the slack. */
double splat_size_lut(const splat_lut *lut, uint32_t k, double z2);
/* The footprint along one axis of a splat of half-width `half` at coordinate u (output px): the
 * pixels i0..i1 (inclusive) whose centres i + 0.5 lie in (u - h, u + h], h = half clamped to
 * [1/2, SPLAT_SIZE_MAX / 2]. Returns i1 - i0 + 1; 0 (i0 = 0, i1 = -1) for NaN or |u| >= 1e8. */
int splat_span(double u, double half, int *i0, int *i1);

#endif
