/* prep_int.h: what the files of the prep driver share (prep.c the passes, prep_cut.c cutting and
 * storing, prep_lut.c the lookup table, prep_debug.c debug drawing, prep_report.c the report).
 * Private to src/prep/prep*.c: prep.h is the manual. */
#ifndef LDIR_PREP_INT_H
#define LDIR_PREP_INT_H

#include <stddef.h>
#include <stdint.h>

#include "prep/prep.h"
#include "data/dataset.h"
#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/interrupt.h"
#include "core/log.h"
#include "image/image.h"
#include "prep/arc.h"
#include "prep/contour.h"
#include "prep/lookup.h"
#include "prep/merge.h"
#include "prep/normals.h"
#include "prep/patch.h"
#include "prep/rect.h"
#include "prep/select_view.h"
#include "prep/sgraph.h"
#include "data/store.h"
#include "prep/vcache.h"
#include "prep/vpipe.h"

/* A segment shorter than this many voxels has no reliable direction (a one-column rectangle): it is
 * replaced by one voxel across the view direction. */
#define PREP_MIN_SEG_VOXELS 0.5
/* Re-found rectangles grow by this many pixels: the sample grid skips pixels between its points. */
#define PREP_REFIND_MARGIN 1
/* Incidence weight of a pixel without a normal when ranking the views that see a voxel. */
#define PREP_NO_NORMAL_COS 0.05f
/* A mean normal whose horizontal part is shorter than this (within about 78 degrees of vertical)
 * does not give a reliable top-view direction. */
#define PREP_MIN_HORIZONTAL_NORMAL 0.2
/* The lookup's normal tolerance (lookup_opts.normal_tol_deg) for points that carry the very normal
 * and position the renderer's back-face cull tests (prep_cut.c, prep_lookup_points): the table and
 * the cull compute n . (eye - P) from the same float depth and the same decoded normal code, in
 * world and in camera coordinates, so they differ by double rounding of the camera transforms
 * (~1e-15 relative). 1e-3 degrees (1.7e-5 rad) covers that a billion times over and is far below a
 * cell's azimuth span (360 / lookup_nth degrees), so the margin lists no patch a cell cannot use. */
#define PREP_LOOKUP_TOL_DEG 1e-3

typedef struct kpatch {
    int view, circle;       /* found in */
    rect r;                 /* in the found view */
    double y_min, y_max;
    size_t pt0;             /* sample points in pts[3 * pt0 ..] */
    int npts;
    contour_patch cp;
    sg_arc arc;
    int has_arc;
    int chosen;             /* sampling graph's view, -1 none */
    select_track trk;
    int final_view;
    unsigned flags;
    int done;
} kpatch;

typedef struct prep_ctx {
    const prep_params *p;
    const char *debug;
    dataset ds;
    prep_report *r;
    double voxel;
    voxset held, dense, cover;
    kpatch *kp;
    size_t nkp, capkp;
    float *pts;
    size_t npts, cappts;
    int *circle_first;      /* first view of each circle */
    /* per stored patch, for the lookup (lookup_set_add_points): its points with normals */
    lookup_patch *slp;
    int *scircle;
    size_t nstored, capstored, capscircle;
    lookup_point *lpts;
    size_t nlpts, caplpts;
    /* normals of the view passes 2 and 3 are cutting from (stage 1 again, once per view) */
    int nrm_view;
    float *nrm;
    uint8_t *has_n;
    size_t nrm_cap;
    int walk_has_y;         /* the scene's walk gives camera heights */
    double walk_ymin, walk_ymax;
    store_writer sw;
    int sw_open;
    /* the passes over views (vpipe.h): the views of the current pass, the cache of pass 1's views */
    vpipe_opts vo;
    int *items;
    vcache vc;
    progress pg;
    struct prep_pending *pend; /* pass 2's candidate cuts, 2 per kept patch */
} prep_ctx;

_Static_assert(PREP_MAX_THREADS <= VPIPE_MAX_THREADS, "prep threads exceed vpipe's");

/* prep.c */
prep_view prep_view_of(const dataset_view *dv, const dataset_pixels *px);
int prep_grow(void **a, size_t *cap, size_t need, size_t elem, ldir_err *e);

/* prep_cut.c: cutting the chosen views' pixels into the store; pass 2's candidate cuts. */
/* A candidate cut kept in memory until the sweep has seen every view of the patch's arc. */
typedef struct prep_pending {
    int view;               /* -1: none */
    rect vr;                /* rectangle in that view */
    double share;
    dataset_pixels px;      /* the rectangle's pixels, vr.x1 - vr.x0 by vr.y1 - vr.y0 */
    float *nrm;             /* their normals (stage 1 on the whole view) */
    uint8_t *has_n;
} prep_pending;
int prep_store_rect(prep_ctx *c, const dataset_pixels *px, const float *nrm,
                           const uint8_t *has_n, int view, int found, const rect *rr,
                           const rect *vr, unsigned flags, double y_min, double y_max, ldir_err *e);
int prep_azimuth_in_arc(const kpatch *kp, double az_deg);
void prep_pending_free(prep_pending *pd);
int prep_view_normals(prep_ctx *c, int vi, const dataset_pixels *px, ldir_err *e);
int prep_pending_set(prep_pending *pd, const dataset_pixels *px, const float *nrm,
                            const uint8_t *has_n, int view, const rect *vr, double share, ldir_err *e);
int prep_pending_store(prep_ctx *c, const kpatch *kp, const prep_pending *pd, unsigned flags,
                              ldir_err *e);

/* prep_lut.c: the lookup table of every stored patch; the walk annulus. */
int prep_lookup(prep_ctx *c, const char *path, ldir_err *e);
void prep_walk(prep_ctx *c);

/* prep_debug.c: debug drawings (--debug DIR). */
int prep_debug_patch_map(const prep_ctx *c, int view, const patch_set *ps, ldir_err *e);
void prep_svg_band(const prep_ctx *c, int circle, size_t b, const contour_set *cs,
                          const sg_arc *arcs, const sg_samples *sm);

#endif
