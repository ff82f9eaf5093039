/* turntable.h: sampling circles found in a set of posed cameras (an imported RGB-D turntable), and
 * the rigid map that puts them into ldir's frame (docs/import.md).
 *
 *     turntable t;
 *     if (turntable_fit(cams, names, n, "in/transforms.json", &o, &t, &e)) ...  // refusal in e
 *     ... t.source, t.circles[c], t.order[k] (dataset view k = source view t.order[k]),
 *         t.azimuth[k], t.circle[k], t.sparse[k] ...
 *     turntable_free(&t);
 *
 * Input: n cameras in the source's world with ldir's camera axes (x right, y down, z forward;
 * camera.h), names[i] naming camera i in messages ("frames[3]", "image 7 'a.png'").
 * Method:
 *   1. the axis direction is the mean of the cameras' up vectors (-y of each camera): over a
 *      full turn the inward tilt of cameras looking down at the object cancels;
 *   2. views are grouped into circles by their height along the axis (a gap of more than
 *      TURNTABLE_RING_GAP times the rig's size starts a new circle), at most SCENE_MAX_RIGS;
 *   3. each circle's centre is a least-squares circle fit of its camera centres in the plane
 *      normal to the axis; the circles must share one axis;
 *   4. ldir's frame: Y along the axis, origin the axis point nearest the source's origin, +Z
 *      chosen so that circle 0's views sit at azimuths k * 360 / n on average, with the first
 *      source view of circle 0 in slot 0;
 *   5. each circle's views are ordered by azimuth (growing from +Z toward +X), slot k at nominal
 *      azimuth phase_c + k * 360 / n.
 * Refusals (LDIR_EDEGENERATE, message "WHAT: NAME ..." with the measured error and the
 * tolerance; the worst view of each kind is named): a view off its circle or off its height, not
 * looking at the axis, rolled about its optical axis, off its azimuth slot, or two views in one
 * slot (these per-view ones are waived with opts.views_only); fewer than TURNTABLE_MIN_VIEWS on
 * a circle; more than SCENE_MAX_RIGS circles; circles with different axes; a camera looking
 * along the axis.
 */
#ifndef LDIR_TURNTABLE_H
#define LDIR_TURNTABLE_H

#include "data/dataset.h"
#include "core/camera.h"
#include "core/err.h"

/* Tolerances. Positions are relative to the circle's radius. */
#define TURNTABLE_TOL_RADIAL 5e-3    /* |r - R| / R: a camera off its circle */
#define TURNTABLE_TOL_HEIGHT 5e-3    /* |h - H| / R: a camera above or below its circle */
#define TURNTABLE_TOL_AXIS 5e-3      /* a circle's centre off the shared axis, / R */
#define TURNTABLE_TOL_LOOK_DEG 0.5   /* the forward direction, in the circle's plane, vs the axis */
#define TURNTABLE_TOL_ROLL_DEG 0.5   /* the camera's x axis out of the circle's plane */
#define TURNTABLE_TOL_SPACING 0.1    /* azimuth off its slot, as a fraction of 360 / n */
#define TURNTABLE_RING_GAP 0.05      /* height gap that separates two circles, / the rig's size */
#define TURNTABLE_MIN_VIEWS 3
/* turntable_opts.tolerance above this would let two views share an azimuth slot's half-width */
#define TURNTABLE_MAX_TOLERANCE 4.0
#define TURNTABLE_SPARSE_DEFAULT 4
/* A forward direction within this angle of the axis has no azimuth to look along. */
#define TURNTABLE_MIN_TILT_DEG 1.0

typedef struct turntable_opts {
    int sparse_every; /* the sparse set: every K-th view of each circle; 0 = TURNTABLE_SPARSE_DEFAULT */
    double tolerance; /* every TURNTABLE_TOL_* times this (0 = 1), at most
                       * TURNTABLE_MAX_TOLERANCE: for noisy poses (SfM) */
    int views_only;   /* the per-view refusals (circle, height, axis, roll, azimuth slot) are not
                       * errors: the first is kept in turntable.note, the views get their measured
                       * azimuths, and the set is for the view-based modes only */
} turntable_opts;

typedef struct turntable {
    m4 source;                            /* source world -> ldir world, rigid */
    int ncircles;
    dataset_circle circles[SCENE_MAX_RIGS]; /* radius, height in ldir's frame; ascending height */
    int n;
    int *order;        /* n: dataset view k (circle 0's views first, by slot) = source view order[k] */
    int *circle;       /* n: circle of dataset view k */
    int *sparse;       /* n: 1 = in the sparse set */
    double *azimuth;   /* n: nominal azimuth of dataset view k, degrees in [0, 360) */
    int views_only;    /* 1: a refusal was waived (opts.views_only); note says which */
    char note[512];
    /* The largest measured errors (within the tolerances unless views_only). */
    double worst_radial, worst_height, worst_look_deg, worst_roll_deg, worst_spacing;
} turntable;

/* Fit (see the top of this file). what names the source in messages. On failure *t is empty. */
int turntable_fit(const cam *cams, const char *const *names, int n, const char *what,
                  const turntable_opts *o, turntable *t, ldir_err *e);
void turntable_free(turntable *t);

#endif
