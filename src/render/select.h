/* select.h: reference selection for the baseline renderers (sparse, splat, dense): the original
 * LDI system's "proximal" reference images (thesis 3.4.1, 5.2; docs/render-cli.md).
 *
 *     int ids[SELECT_MAX]; int n;
 *     if (select_refs(&ds, SELECT_SPARSE, &frame_cam, 30.0, ids, SELECT_MAX, &n, &e)) ...
 *     // ids[0 .. n-1]: view ids (indices into ds.views), ascending
 *
 * Rule, a pure function of the camera's position and the dataset:
 *  1. the circle: the dataset circle nearest the camera in the (radial distance, height) plane,
 *     |(hypot(x, z) - R, y - H)|; ties go to the lower circle index;
 *  2. the camera's azimuth a = atan2(x, z) in degrees (azimuth 0 on +Z growing toward +X,
 *     docs/conventions.md); a camera on the axis has azimuth 0;
 *  3. every view of the set (SELECT_SPARSE: sparse flag set; SELECT_DENSE: all) on that circle
 *     whose nominal azimuth is within window degrees of a, measured round the circle (so 359 and 1
 *     are 2 apart), inclusive up to SELECT_EPS_DEG;
 *  4. at least SELECT_MIN_VIEWS: if fewer passed, the nearest ones by angular distance (ties: lower
 *     id) are added until there are that many (or the set on that circle is exhausted).
 * Errors: LDIR_EUSAGE for bad arguments, LDIR_EMISSING if the set has no view on the circle,
 * LDIR_ERANGE if more than cap views qualify.
 */
#ifndef LDIR_SELECT_H
#define LDIR_SELECT_H

#include "data/dataset.h"
#include "core/camera.h"
#include "core/err.h"

enum { SELECT_SPARSE = 0, SELECT_DENSE = 1 };

/* At least the two nearest views: an LDI needs views from both sides of the camera. */
#define SELECT_MIN_VIEWS 2
/* Default half window (degrees) round the camera azimuth. */
#define SELECT_WINDOW_DEG 30.0
/* Slack on the window edge: nominal azimuths are i * 360 / n, printed with %.17g; a view exactly
 * on the edge must not flip in or out with the last bit of rounding. */
#define SELECT_EPS_DEG 1e-9
/* Most views one selection may return (a whole dense circle of the largest rig fits). */
#define SELECT_MAX 4096

/* The camera's azimuth atan2(x, z) in degrees, in [0, 360). */
double select_cam_azimuth(const cam *c);
/* The circle nearest the camera (rule 1), or -1 if the dataset has none. */
int select_circle(const dataset *ds, const cam *c);
int select_refs(const dataset *ds, int set, const cam *c, double window_deg, int *ids, int cap,
                int *n, ldir_err *e);

#endif
