/* ldi.h: Layered Depth Image generation (thesis 3.4.2; Shade et al. 1998).
 *
 * An LDI is one camera (cam, its resolution w x h) with, per pixel, a short list of samples along that
 * pixel's centre ray, sorted near to far (layer 0 = nearest). Reference depth images (or rectangular
 * patches cut from them) are warped into it with T = C_L * C_i^-1 (eq. 3.4).
 *
 * Usage:
 *     ldi L = {0};
 *     ldi_view v = { .c = &view_cam, .rgb = rgb, .depth = depth, .valid = NULL };  // whole image
 *     ldi_opts o = {0};                                   // 0 = defaults below
 *     if (ldi_build(&L, &ldi_cam, &v, 1, &o, &e)) ...     // e.code, e.msg
 *     ... warp_frame(&L, &out_cam, &frame, NULL, &e) (render/warp.h) as often as wanted ...
 *     ldi_free(&L);                                       // L owns every array below
 * ldi_build on an already built L replaces its content (L must be zeroed or built). Build after
 * build, L keeps its arrays and the build's working memory (L->s, private) and only grows them,
 * so a renderer rebuilding its LDI every few frames pays no allocation or page faults once warm;
 * ldi_free releases everything. On error L is freed (off = NULL, n = 0).
 *
 * Layout (structure of arrays, no linked lists): the samples of LDI pixel p = y * w + x are
 * k = off[p] .. off[p + 1] - 1, near to far; depth[k] is camera z in the LDI camera (metres, > 0),
 * disp[k] = 1 / depth[k] (McMillan's generalised disparity, what the warp's eq. 3.6 multiplies),
 * rgb[3k .. 3k + 2] the colour. n = off[w * h] samples in all.
 *
 * The build, stage by stage (ldi.c drives them; ldi_int.h is their shared, private state):
 *   1. checks (ldi.c): options, resolutions, rectangles, source ids; the shared-pixel map.
 *   2. landing (ldi_land.c): every valid input pixel through eq. 3.4 into the LDI, back-face cull,
 *      duplicates of shared pixels skipped; one raw sample per landed input.
 *   3. merge (ldi_merge.c): per LDI pixel a counting sort by depth, then the near-to-far sweep
 *      into layers, exact inputs and the carve, the layer cap, normals and disparity gradients.
 *   4. footprints (ldi_foot.c, ldi_surf.c): the boxes of the samples next to an empty LDI pixel,
 *      occlusion edges, colour gradients.
 *   5. the view cone (ldi_cone.c) lets a renderer skip a patch that faces away as a whole.
 *
 * Landing: each valid input pixel (i, j) is mapped through its centre (i + 0.5, j + 0.5) and lands
 * in the LDI pixel that contains the projected point ([x, x+1) x [y, y+1)); the sample is then
 * stored on that LDI pixel's centre ray at its LDI depth (the usual LDI resampling: a lateral move
 * of up to half an LDI pixel). Samples landing outside the LDI image or behind the LDI camera are
 * dropped and counted; to keep them, give the LDI a guard band (ldi_cam_guard).
 *
 * Merging (3.4.2, pixels a, b, c, d): the samples of one LDI pixel are sorted by depth and swept
 * near to far; a sample whose depth is within merge_rel of the current layer's mean depth
 * (|d - mean| <= merge_rel * mean) is averaged into it, otherwise it starts a new layer behind.
 * Depth and normal are equal-weight means of the inputs. Colour is a weighted mean, the weight of
 * an input (1 - r^2 / 0.6)^2 for r the distance in LDI pixels from the pixel centre to where the
 * input landed (LDI_MERGE_FILTER_R2 in ldi_land.c): a reconstruction filter round the sample's own
 * ray instead of a box over its pixel, since the sample stands for the surface on that ray and
 * every frame that reuses the LDI resamples it again. Inputs that land on the centre, as a view
 * built in its own camera, keep their colour exactly. Sorting first makes the result independent
 * of the order of the inputs. Layer cap: at most max_layers layers per pixel; the farthest ones
 * are dropped (counted in stats.dropped_cap): the nearest layers are the ones a nearby output
 * view sees.
 *
 * Exact inputs: an input whose point lies on its LDI pixel's centre ray (it lands within
 * LDI_EXACT_TOL of the centre) is the surface on that ray: a layer holding such inputs takes their
 * colour (their mean), whatever else merges into it. When the input's view also shares the LDI
 * camera's centre of projection, its ray is that centre ray and the view saw nothing in front of
 * the input along it: every layer nearer than the nearest such input is dropped (the carve,
 * stats.dropped_free). An invalid pixel of such a view carves nothing (no surface, or a scanner
 * dropout: the format does not tell them apart). So an LDI built in the camera of a captured view
 * (a frame on a view, frame.h) holds that view's pixels as its nearest layers, unresampled, and
 * the point warp into the same camera gives the view back.
 *
 * Centre-ray colour (centre_colour; off by default, docs/decisions.md): instead of the
 * landing-weighted mean, a layer's colour is its surface's on the pixel's centre ray. For each
 * input, the ray meets the input's tangent plane (its normal through its point); that point
 * projected into the input's own view is interpolated bilinearly over the four source pixels round
 * it that lie on the input's surface (the slope test of LDI_FOOT_MAX_SLANT_DEG per pixel step),
 * renormalised over those present; the inputs' estimates are averaged with the weights
 * 1 / (r^2 + LDI_CENTRE_EPS2), r the point's distance in source pixels from the input's pixel
 * centre. Exact inputs above still win. One resampling of each view instead of a nearest sample
 * shifted by up to half an LDI pixel; with many views the nearest of their samples dominates. An
 * input with no estimate (grazing, or the point more than a pixel from its own) is left out; a
 * layer none of whose inputs gives one keeps the mean.
 *
 * Shared pixels: views cut from one image may overlap (the adaptive store's patches are rectangles
 * of their chosen view, and rectangles of different patches chosen from one view overlap). A view
 * with src_id > 0 names its image; a valid pixel that an earlier view (in the order given) of the
 * same src_id already offered is skipped (stats.dropped_dup), so each captured sample enters the
 * LDI once: the merge's means do not count it twice, and the build does not land it twice.
 *
 * Per-sample surface data: nrm[3k .. 3k + 2] is the sample's unit world normal (the view's normal
 * where given, else estimated from the source pixel's neighbours, facing the source camera), and
 * foot[LDI_FOOT_N k ..] = (ex, ey, gx, gy, ox, oy) its footprint, what render/recon.h splats:
 * - The source cell: P plus half a step toward each source neighbour along both source axes (a
 *   neighbour counts when its depth step is no steeper than LDI_FOOT_MAX_SLANT_DEG); where one is
 *   missing the surface ends in this pixel and the cell ends half a pixel out at the same depth
 *   (the pixel's own half-width). Its LDI bounding box, placed around the point's exact projection
 *   (not the LDI pixel centre it is stored on), is the sample's box: no rounding to whole pixels,
 *   so boxes contain their cells (they cover a surface where its cells tile it) and a silhouette
 *   sample ends where its source pixel does.
 * - Stored relative to the LDI pixel centre (x + 1/2, y + 1/2): the box is
 *   [x + 1/2 + ox - ex, x + 1/2 + ox + ex] x [y + 1/2 + oy - ey, y + 1/2 + oy + ey]; each side
 *   reaches at least 1/2 from the centre (the LDI pixel itself, as the point warp) and at most
 *   LDI_FOOT_MAX_HALF, so ex >= 1/2 and |ox| <= ex - 1/2 (oy likewise), except a side toward a
 *   farther surface at an occlusion edge with edge_cover (below), which may be as small as
 *   LDI_EDGE_SIDE_MIN (then ex < 1/2 is possible; the box still holds the centre). ex = 1/2,
 *   ox = 0 is the LDI pixel (the 1-pixel fast path).
 * - gx, gy: the disparity gradient per LDI pixel (disparity is affine on a plane) of the layer's
 *   tangent plane: through its point (its LDI pixel centre's ray at its depth) with its normal
 *   nrm, so parallax is part of the warp's Jacobian. One per layer, from the merged normal.
 * - Merged samples average the sides of the boxes of their first LDI_BOX_INPUTS inputs in depth
 *   order (as depth and colour are averaged); a sample whose two LDI neighbours along an axis hold
 *   its surface gets ex = 1/2, ox = 0 on that axis (its LDI cell tiles with theirs): only samples
 *   next to an empty LDI pixel keep a larger box.
 *
 * Colour gradients (color_grad; render/recon.h, RECON_BLEND): cgrad[12k .. 12k + 11] = the forward
 * and the backward difference of (r, g, b) along x (the neighbour at x + 1 minus sample k, sample k
 * minus the neighbour at x - 1), then the same along y, per LDI pixel, from its LDI neighbours on
 * its surface: along each axis the nearest-to-the-camera layer of each 4-neighbour pixel whose
 * depth is within the neighbour slope of LDI_FOOT_MAX_SLANT_DEG (the test that gives ex = 1/2
 * above); a difference whose neighbour is missing is 0 (no extrapolation past the surface's edge).
 * A warp that lands the sample off an output pixel centre evaluates its colour there by stepping
 * along the difference toward the side the centre lies on: the linear interpolation between the
 * sample and that neighbour, on each axis. Why: the LDI is a resampling of its inputs, and each
 * frame that reuses it resamples it again; one-sided differences keep fine texture (stripes a few
 * pixels apart) that a central difference would flatten.
 *
 * Occlusion edges (edge_cover): an LDI pixel claims every surface some input lands in, so where a
 * near surface ends inside the pixel, left of or above its centre, the pixel shows it although its
 * centre sees the surface behind (wrong-surface pixels at the inner edges of thin parts). With
 * edge_cover, in a pixel with more than one layer, a layer none of whose inputs covers the pixel
 * centre (LDI_EDGE_DEPTH_REL) is dropped when an input of a layer behind it does: the pixel is
 * point-sampled at its centre like the truth. A layer with nothing behind it is kept (a silhouette
 * against nothing stays covered, so no hole opens), and so is every layer whose inputs cover the
 * centre; the test runs only in pixels with two or more layers.
 * The same option places such edges inside the pixel for the frames that reuse the LDI: a near
 * sample kept in an edge pixel stands for a surface that may end anywhere between its centre and
 * the next pixel's, and a reuse frame's pixel centre in between (the near surface slides over the
 * far one by parallax) would take the near colour from it. So in the footprint (see "Per-sample
 * surface data"), a neighbour counts as on a sample's surface only if no other layer of the
 * sample's own pixel lies nearer the neighbour's depth (else the neighbour's surface goes on behind
 * or before the sample: an occlusion edge, however gentle the depth step, even one within the
 * slant test); and a side toward a pixel that shows only a farther surface is the union of the
 * cells of the sample's first LDI_EDGE_INPUTS inputs, down to LDI_EDGE_SIDE_MIN instead of 1/2:
 * the inputs are surface points from views denser or offset from the LDI, their cells end where
 * the surface was last seen. The kernels draw such a box without the containing pixel except as
 * weak coverage (render/recon.h).
 *
 * Back-face cull (cull_back; docs/adaptive-quality.md, "Back-face cull"): an input pixel with a
 * known normal n (ldi_view.normal non-zero) is dropped when n . (eye - P) < 0, P its world point:
 * its surface faces away from eye. Patches of a closed surface seen from the far side would
 * otherwise show through the 1-pixel seams between front-facing patches. Pixels without a normal
 * are never culled (the normal ldi_surf.c estimates from a patch's neighbours falls back to
 * "facing the source camera" for isolated pixels, which says nothing). The test runs in the
 * landing pass, so culled pixels cost no footprint work. eye is the LDI camera's centre, although
 * output frames that reuse the LDI see from up to the regeneration threshold away: a back face
 * seen from there is a sliver at a silhouette, and keeping what faces any such eye opens fewer
 * holes than it adds wrong surface (docs/decisions.md).
 *
 * Tolerances below: each says what it bounds and why it has its value.
 */
#ifndef LDIR_LDI_H
#define LDIR_LDI_H

#include <stddef.h>
#include <stdint.h>

#include "core/camera.h"
#include "core/err.h"

/* Default relative depth tolerance for merging: 1% of depth (thesis: "almost same z"). */
#define LDI_MERGE_REL 0.01
/* Default layer cap per LDI pixel. */
#define LDI_MAX_LAYERS 16
/* Hard bound on max_layers (a layer count fits comfortably in any loop counter). */
#define LDI_MAX_LAYERS_LIMIT 1024
/* Neighbouring source pixels are on one surface when their depth step is no steeper than a surface
 * this far from the line of sight (the same test as prep's normal estimation, normals.h). */
#define LDI_FOOT_MAX_SLANT_DEG 85.0
/* Bound on |gx|, |gy| relative to the disparity: a depth change of 25% per LDI pixel (a surface
 * within ~1 degree of edge-on in the LDI at 300 px focal length). Keeps footprints finite. */
#define LDI_FOOT_MAX_DGRAD 0.25
/* Bound on each side of a footprint box in LDI pixels (a source pixel magnified 8x); render caps
 * footprints again. */
#define LDI_FOOT_MAX_HALF 4.0
/* A merged sample's box is the mean of the boxes of this many of its inputs, the nearest first. Every
 * input's box is two dozen flops and two cache misses on its surface data, and an LDI sample merges
 * several inputs; the nearest two give the same boxes, to the pixel, as all of them, one gives
 * more holes (docs/decisions.md, "Footprint inputs"). */
#define LDI_BOX_INPUTS 2
/* Occlusion edges in the footprint (edge_cover, "Occlusion edges" above): a side toward an LDI
 * pixel that shows only a farther surface is the union of the cells of the sample's first
 * LDI_EDGE_INPUTS inputs in depth order, and may be as small as LDI_EDGE_SIDE_MIN. */
#define LDI_EDGE_INPUTS 6
#define LDI_EDGE_SIDE_MIN 0.05
/* Floats per sample in ldi.foot: (ex, ey, gx, gy, ox, oy), see "Per-sample surface data". */
#define LDI_FOOT_N 6
/* Occlusion edges (edge_cover): an input covers its LDI pixel's centre when the centre ray meets
 * the input's tangent plane (its disparity gradient) within LDI_EDGE_DEPTH_REL of its depth, at a
 * point whose projection into the input's own view lies within LDI_EDGE_CELL_HALF source pixels
 * of the input's pixel centre on both axes (inside its own pixel). */
#define LDI_EDGE_DEPTH_REL 0.05
#define LDI_EDGE_CELL_HALF 0.5
/* "Exact inputs": an input lands on its LDI pixel's centre when it lands within LDI_EXACT_TOL LDI
 * pixels of it on both axes (a view on the LDI camera's pixel grid lands within ~1e-12: rounding);
 * its own pixel centre is on a layer's centre ray when the ray's point is within LDI_EXACT_TOL
 * source pixels of it. */
#define LDI_EXACT_TOL 1e-3
/* "Centre-ray colour": an input's estimate at r source pixels from its own pixel centre weighs
 * 1 / (r^2 + LDI_CENTRE_EPS2): inverse squared distance, so the inputs nearest the ray dominate
 * (many views: the union of their samples is far denser than one view's grid), softened so that
 * two estimates a few hundredths of a pixel off still average. */
#define LDI_CENTRE_EPS2 0.003
/* Floats per sample in ldi.cgrad: the forward and backward differences of (r, g, b) along x, then
 * along y (see "Colour gradients"). */
#define LDI_CGRAD_N 12

/* Per source pixel, the part of its footprint (ldi.h, "Per-sample surface data") that depends only
 * on the source image and its camera, not on the LDI, read only for the few samples that keep a
 * box (the occlusion-edge test reads only P). The build computes it for those (ldi_view.surf NULL,
 * what the renderer does) or reads it precomputed (ldi_src_surface_compute; render/cache.h says
 * why the renderer does not cache it). One 64-byte cache line, in source camera space; the normal
 * comes from the view's own array, not from here. Stored in float, computed and used in double:
 * each coordinate is within 2^-24 of its double (P: 0.25 um at 4 m; q: a fraction of a
 * micrometre), which moves a box side by about 1e-6 LDI pixel (test_ldi checks P). */
typedef struct ldi_src_surface {
    float P[3];    /* the pixel centre's point d K^-1 (i + 1/2, j + 1/2, 1) */
    float q[4][3]; /* the cell's corners minus P: q[2 sa + sb] = (sa ? af/2 : -ab/2) + (sb ? bf/2 : -bb/2) */
    float pad;
} ldi_src_surface;

/* A bound on a view's back-face test (ldi_opts.cull_back), so that a patch whose every pixel faces
 * away from the eye is dropped without visiting its pixels (a closed surface's far side is a
 * good share of the patches an adaptive frame lists). In the view's camera space: every valid
 * pixel's point lies in the ball (c, r), and its unit normal within the angle acos(cos_t) of the
 * unit axis a. usable = 0: no bound (a valid pixel without a normal, which the cull keeps, or a
 * cone of 90 degrees or more). nvalid: the view's valid pixels in its rectangle. */
typedef struct ldi_cone {
    double c[3], r;
    double a[3], cos_t, sin_t;
    int usable;
    size_t nvalid;
} ldi_cone;

/* A reference depth image, or the rectangle [x0, x1) x [y0, y1) of one (a patch). */
typedef struct ldi_view {
    const cam *c;               /* its camera; the image is c->w x c->h, row 0 at the top */
    const float *rgb;           /* 3 * w * h, interleaved RGB */
    const float *depth;         /* w * h camera z (metres) */
    const unsigned char *valid; /* w * h, nonzero = a surface; NULL: valid where depth is finite > 0 */
    int x0, y0, x1, y1;         /* pixel rectangle; all four 0 = the whole image */
    const float *normal;        /* optional 3 * w * h unit world normals (0,0,0 = none); NULL = none */
    const ldi_src_surface *surf; /* optional w * h, from ldi_src_surface_compute of this same view
                                    (camera, depth, valid, normal): the build then reads each valid
                                    pixel's entry instead of computing it (same bits); NULL = compute */
    const ldi_cone *cone;       /* optional, from ldi_cone_compute of this same view: with cull_back,
                                   a view ldi_cone_back says faces away is skipped whole (its pixels
                                   counted in in_valid and dropped_back, as the per-pixel test would) */
    /* optional ("Shared pixels" above): src_id > 0 names the image this view was cut from, which is
       src_w x src_h; its pixel (i, j) is that image's (src_x0 + i, src_y0 + j). 0 = not shared. */
    uint32_t src_id;
    int src_x0, src_y0, src_w, src_h;
} ldi_view;

typedef struct ldi_opts {
    double merge_rel; /* 0 = LDI_MERGE_REL; < 0 = never merge */
    int max_layers;   /* 0 = LDI_MAX_LAYERS; at most LDI_MAX_LAYERS_LIMIT */
    int cull_back;    /* 1: back-face cull against eye (below) */
    double eye[3];    /* world point the cull tests against (the LDI camera's centre, usually) */
    int color_grad;   /* 1: also fill ldi.cgrad (below: the blend kernel's colour gradients) */
    int edge_cover;   /* 1: at occlusion edges a layer yields to one behind that covers the pixel
                         centre (above, "Occlusion edges") */
    int centre_colour; /* 1: a layer's colour is its surface's on the pixel's centre ray
                          ("Centre-ray colour" above); 0: the landing-weighted mean ("Merging") */
} ldi_opts;

typedef struct ldi_stats {
    size_t in_valid;        /* valid input pixels seen */
    size_t dropped_outside; /* landed outside the LDI image */
    size_t dropped_behind;  /* behind the LDI camera (LDI depth <= 0) */
    size_t merged;          /* input samples averaged into an existing layer */
    size_t dropped_cap;     /* input samples lost to the layer cap */
    size_t dropped_back;    /* back-facing input samples removed by the cull (cull_back) */
    size_t dropped_edge;    /* input samples of layers that yielded at occlusion edges (edge_cover) */
    size_t dropped_dup;     /* valid input pixels an earlier view of the same src_id already offered */
    size_t dropped_free;    /* input samples in front of an input whose ray is the pixel's centre ray */
    int max_layers_seen;    /* most layers in one pixel (after the cap) */
    size_t pixels_used;     /* LDI pixels holding at least one layer */
} ldi_stats;

typedef struct ldi {
    cam c;           /* the LDI camera; w = c.w, h = c.h */
    int w, h;
    size_t n;        /* samples */
    uint32_t *off;   /* w * h + 1 offsets */
    float *depth;    /* n */
    float *disp;     /* n, 1 / depth */
    float *rgb;      /* 3 * n */
    float *nrm;      /* 3 * n unit world normals (see above) */
    float *foot;     /* LDI_FOOT_N * n footprints (ex, ey, gx, gy, ox, oy) (see above) */
    float *cgrad;    /* LDI_CGRAD_N * n colour gradients when built with ldi_opts.color_grad (see
                        "Colour gradients" above), else NULL */
    uint64_t serial; /* unique per successful ldi_build; 0 = empty */
    ldi_stats stats;
    int32_t *span;   /* 2 * h: first and last x of row y holding samples (span[2y] > span[2y+1]: none);
                        NULL = unknown, every pixel (an LDI not made by ldi_build). The kernels skip
                        the empty ends of each row (warp.h warp_row_clip). */
    /* Kept across builds (ldi.c; grow only, released by ldi_free): capacities in elements. */
    size_t cap_px;   /* off holds cap_px entries */
    size_t cap_n;    /* depth, disp, rgb, nrm, foot hold cap_n samples */
    size_t cap_rows; /* span holds 2 * cap_rows */
    struct ldi_scratch *s; /* the build's working memory, kept across builds (private: ldi_int.h);
                              NULL until the first ldi_build */
} ldi;

/* The largest ldi_view.src_id. */
#define LDI_SRC_ID_MAX (1u << 20)

/* Build L for camera lcam from n views (n may be 0: an empty LDI). Errors: LDIR_EUSAGE (NULL or
 * inconsistent arguments), LDIR_ERANGE (bad rectangle, options, or a pixel marked valid whose depth is
 * not a positive finite number: the message names view and pixel), LDIR_ENOMEM. On error L is empty. */
int ldi_build(ldi *L, const cam *lcam, const ldi_view *views, int n, const ldi_opts *o, ldir_err *e);
void ldi_free(ldi *L);

/* Fill out[j * w + i] (w * h entries, the whole image of v: the rectangle is ignored, neighbours
 * outside it count) for every valid pixel of v; invalid pixels get zeros. The result is what
 * ldi_build computes for the same view, bit for bit, so ldi_view.surf = out gives the same LDI.
 * Errors: LDIR_EUSAGE (NULL arguments), LDIR_ERANGE (resolution, or a pixel marked valid whose
 * depth is not a positive finite number). Cost: about half of a build's per-sample work. */
int ldi_src_surface_compute(const ldi_view *v, ldi_src_surface *out, ldir_err *e);

/* The cone of view v (its rectangle; v->normal as the cull reads it). Errors: LDIR_EUSAGE (NULL
 * arguments), LDIR_ERANGE (a bad rectangle, or a pixel marked valid whose depth is not a positive
 * finite number). */
int ldi_cone_compute(const ldi_view *v, ldi_cone *k, ldir_err *e);
/* 1 when every valid pixel of the view k was computed for (camera vc) faces away from world point
 * eye by the cull's test, with a margin (LDI_CONE_MARGIN): never 1 for a view the per-pixel test
 * would keep a pixel of. 0 otherwise (also when unusable or not sure). */
int ldi_cone_back(const ldi_cone *k, const cam *vc, const double eye[3]);
/* 1 when every valid pixel of that view faces eye by the cull's test, with the margin: the build
 * then skips the per-pixel test for it (same LDI). Never 1 for a view the per-pixel test would drop
 * a pixel of; 0 otherwise (also when unusable or not sure). */
int ldi_cone_front(const ldi_cone *k, const cam *vc, const double eye[3]);

/* Camera `out` enlarged by g pixels on every side, same focal length and pose (a guard band, so
 * samples just outside the output view are kept for nearby frames). LDIR_ERANGE if too large. */
int ldi_cam_guard(const cam *out, int g, cam *res, ldir_err *e);

#endif
