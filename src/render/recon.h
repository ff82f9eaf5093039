/* recon.h: crack-free reconstruction of a warped LDI (issue 4): every sample is drawn as the
 * footprint of its source pixel, projected through the local Jacobian of the LDI -> output warp, in
 * McMillan's order (no z-buffer, later samples overwrite). RECON_POINTS is the thesis's point warp;
 * RECON_BLEND (issue 4) blends the footprints of one surface instead of overwriting.
 *
 * Usage (L built by ldi_build, which always fills the footprints L->foot; f from warp_out_init):
 *     int mode;
 *     if (recon_mode_parse("foot", &mode, &e)) ...           // "points" | "foot" | "blend"
 *     if (warp_frame_recon(&L, &out_cam, mode, &f, &e)) ...  // f: rgb, a, z, src as warp_frame
 *     recon_zref_frame(&L, &out_cam, &f, &e);                // the same footprints, z-buffered (tests)
 * RECON_BLEND needs per-pixel scratch (w * h * 5 bytes). warp_frame_recon allocates and frees it
 * on every call; a renderer that warps frame after frame keeps one recon_buf instead:
 *     recon_buf b = {0};
 *     warp_frame_recon_buf(&L, &out_cam, RECON_BLEND, &f, &b, &e);  // per frame: grows b if needed
 *     recon_buf_free(&b);                                           // b owns its arrays
 * A recon_buf serves frames of any size (it only grows), one frame at a time (not shared between
 * threads). The other modes only reset its span_h to 0.
 * After a successful RECON_BLEND call, b.span_h = f.h and b.span describes the frame's covered
 * rows (the row spans of warp.h): every pixel of row y outside [b.span[2y], b.span[2y + 1]) is a
 * hole, and the two bounds are the first covered pixel and one past the last ([0, 0): no covered
 * pixel). Consumers (crack_fill_rows, render/crack.h) can then skip the empty part of each row; the
 * spans are valid for f as the call left it, until the next call with b (or a change to f that
 * covers pixels outside them). Every other outcome sets span_h = 0 (no description).
 *
 * The footprint (docs/render.md, "Crack-free reconstruction"): sample k at LDI pixel centre
 * (x, y), disparity delta, footprint (ex, ey, gx, gy, ox, oy) (render/ldi.h) lies on the plane
 * delta(x + dx, y + dy) = delta + gx dx + gy dy. The warp maps (dx, dy) to the output by
 *     Jx = d(u, v)/dx = (T[:,0] + gx T[:,3] - (u, v) (T[2][0] + gx T[2][3])) / h2,  Jy likewise
 * (T = C_out C_L^-1, h the homogeneous output of eq. 3.6). The LDI box [x + ox +- ex] x
 * [y + oy +- ey] (asymmetric about the sample) becomes the output box (uc +- hu) x (vc +- hv):
 * centre (uc, vc) = (u, v) + Jx ox + Jy oy, hu = |Jx.u| ex + |Jy.u| ey + RECON_PAD (hv likewise),
 * capped at RECON_MAX_FOOT / 2 (the centre then moves at most hu - RECON_PAD from (u, v)). The
 * sample is written to every pixel whose centre lies in [uc - hu, uc + hu) x [vc - hv, vc + hv),
 * and always to the pixel containing (u, v) (so RECON_FOOT covers a superset of RECON_POINTS). All
 * pixels of a footprint take the sample's own output depth. A footprint of one pixel takes the
 * point kernel's path. RECON_BLEND's tents are centred on (uc, vc).
 *
 * Colour step (RECON_BLEND with L->cgrad, ldi.h "Colour gradients"; docs/render.md,
 * "The colour step"): the colour sample k adds at output pixel (i, j) is its colour moved to where
 * the pixel centre lies on the LDI, c + Gx dx + Gy dy, (dx, dy) = J^-1 (i + 0.5 - u, j + 0.5 - v)
 * (J the Jacobian above, (u, v) the sample's landing), each of dx, dy clamped to
 * +-RECON_CG_MAX_STEP and the colour to [0, 1] (reflectances); Gx is the forward difference when
 * dx > 0 and the backward one otherwise (Gy likewise): a linear interpolation toward the LDI
 * neighbour on the centre's side, exact on a colour affine between two samples (a kink or an edge
 * at a sample stays sharp, where a central difference blurs it). A pixel the sample lands on the
 * centre of gets c itself (a key frame, where the LDI and output grids coincide, is unchanged up
 * to the rounding of the incremental warp). Without cgrad, c everywhere.
 *
 * RECON_BLEND (docs/render.md, "Blended reconstruction"): the same footprint boxes decide coverage,
 * but sample k adds its colour and output depth with a weight to every pixel (i, j) of its support:
 *     w = (1 - |du| / ru) (1 - |dv| / rv),   du = i + 0.5 - uc, dv = j + 0.5 - vc   (a tent, > 0)
 *     ru = RECON_BLEND_SPREAD * hu  when hu > RECON_BLEND_MAG_HALF (a magnified axis), else hu + 0.5
 * (rv likewise). The support is the footprint box plus, on a magnified axis, every pixel centre with
 * |du| < ru (the "fringe", which reaches the neighbouring samples' centres so that normalised tents
 * interpolate between them). A footprint of one pixel adds weight 1 to that pixel only. McMillan's
 * order stays the visibility rule: a contribution whose depth is within RECON_BLEND_REL of the
 * pixel's accumulated mean depth is added to it; otherwise the later one replaces the accumulation
 * (it is in front), except that a fringe contribution never replaces a pixel some footprint box
 * covers (a fringe is interpolation support, not coverage), nor a weak one (above) a pixel a box
 * covers. At the end a pixel is covered iff a footprint box or a weak contribution (not only a
 * fringe) of its final accumulation reached it: rgb and z are the
 * weighted means, a = 1, src the contributing sample of largest weight (ties: the later). So the
 * covered pixels are those of RECON_FOOT (up to depth ties and weak pixels, which RECON_FOOT gives the
 * near sample), and on an unmagnified warp every pixel
 * one box covers is RECON_FOOT's pixel exactly; pixels two or more boxes cover are averaged.
 */
#ifndef LDIR_RECON_H
#define LDIR_RECON_H

#include "core/camera.h"
#include "core/err.h"
#include "render/ldi.h"
#include "render/warp.h"

enum { RECON_POINTS = 0, RECON_FOOT = 1, RECON_BLEND = 2, RECON_NMODES = 3 };

/* Widest footprint side in output pixels (4 x 4): a sample magnified further is a gross
 * mis-sampling (a grazing source surface), better left as a hole than smeared. */
#define RECON_MAX_FOOT 4
/* Margin added to each half-extent (px): the warp's second-order terms over one cell and float
 * rounding must not open hairline cracks between neighbouring footprints that touch exactly. */
#define RECON_PAD 0.02
/* RECON_BLEND: two contributions are one surface when their output depths differ by at most this
 * (relative to the accumulated mean): the tight wrong-surface test of `ldir eval` (1.8 cm at 3.6 m),
 * which separates the front and the back of a thin part: eval's loose 2 % blends the back sides of
 * limbs and rods into the front (docs/decisions.md, "Blend tolerance"). */
#define RECON_BLEND_REL 0.005
/* An axis is magnified when the footprint's half-extent exceeds this (px): a box at least 1.5 px
 * wide. Unmagnified footprints (hu = 0.5 |J| + RECON_PAD, about 0.52) get no fringe, so RECON_BLEND
 * on an unmagnified warp differs from RECON_FOOT only where boxes overlap. */
#define RECON_BLEND_MAG_HALF 0.75
/* Tent radius on a magnified axis, in half-extents: 2 hu is the distance to the neighbouring
 * sample's centre when footprints tile (ex = 1/2), and tents whose radius is the sample spacing sum
 * to a linear interpolation (bilinear over the two axes) once normalised. */
#define RECON_BLEND_SPREAD 2.0

/* Colour step (L->cgrad): the LDI offset of a pixel centre from a sample is clamped to this many
 * LDI pixels (the gradients are differences over one pixel: no extrapolation beyond), and the
 * warp's Jacobian must have a determinant at least RECON_CG_DET_MIN (output pixels per LDI pixel
 * squared; far below any footprint that is drawn, RECON_MAX_FOOT) for the step to be taken. */
#define RECON_CG_MAX_STEP 1.0
#define RECON_CG_DET_MIN 1e-6

/* Per-pixel scratch of RECON_BLEND (see Usage). */
typedef struct recon_buf {
    size_t cap;         /* pixels wmax and cov hold */
    float *wmax;        /* the largest weight of the pixel's accumulation */
    unsigned char *cov; /* coverage of the accumulation: 2 a footprint box, 1 weak, 0 fringes only */
    size_t cap_rows;    /* rows span holds */
    int32_t *span;      /* 2 per row: the last RECON_BLEND frame's covered span (see Usage) */
    int span_h;         /* rows span describes; 0: none (see Usage) */
} recon_buf;

/* "points" -> RECON_POINTS, "foot" -> RECON_FOOT, "blend" -> RECON_BLEND; LDIR_EUSAGE for anything
 * else. recon_mode_name is the inverse ("?" for an unknown mode). */
int recon_mode_parse(const char *name, int *mode, ldir_err *e);
const char *recon_mode_name(int mode);

/* Warp L into out_cam with reconstruction `mode`. f must be out_cam->w x out_cam->h. Errors:
 * LDIR_EUSAGE (bad arguments or mode), LDIR_EDEGENERATE, LDIR_ENOMEM (RECON_BLEND's scratch). */
int warp_frame_recon(const ldi *L, const cam *out_cam, int mode, warp_out *f, ldir_err *e);
/* The same with caller-owned scratch b (zeroed or used before; may be NULL for the other modes). */
int warp_frame_recon_buf(const ldi *L, const cam *out_cam, int mode, warp_out *f, recon_buf *b, ldir_err *e);
void recon_buf_free(recon_buf *b);

/* RECON_BLEND's weight of a pixel at offset (du, dv) from a sample's projection with half-extents
 * (hu, hv) (the formula above; 1 is not special-cased). For tests. */
double recon_blend_weight(double du, double dv, double hu, double hv);

/* The oracle: each sample re-projected in full (double 4x4s), the same footprint rule, drawn with a
 * z-buffer on the sample's output depth (strictly nearer wins). */
int recon_zref_frame(const ldi *L, const cam *out_cam, warp_out *f, ldir_err *e);

/* For tests: sample k's footprint in the output as the pixel box [box[0], box[1]) x [box[2], box[3])
 * (unclipped; the containing pixel included; all 0 when farther than 4 * CAM_MAX_RES pixels out).
 * Returns 0, or 1 when the sample is behind the camera. */
int recon_footprint(const ldi *L, const cam *out_cam, uint32_t k, long box[4], ldir_err *e);

#endif
