/* lookup.h: prep stage 9, visibility regions and the building of the patch lookup table (thesis
 * 3.3.5, Table 3.2; several sampling circles: 3.5.2, 4.3.3). The table's types, query and file
 * format are data/lookup_table.h; this header says which patches a cell lists.
 *
 * An edge's visibility region is the part of the walk annulus r_in <= r <= r_out in front of its
 * line: the closed half-plane n . (p - a) >= 0, with a an end of the edge and n its unit normal
 * (what the thesis's h/h' conditions describe analytically; THESIS-NOTES.md). The annulus is cut
 * into nr x nth cells, annular sectors of equal dr and equal azimuth span (azimuth as in
 * docs/conventions.md: a point at (r, az) is x = r sin az, z = r cos az). For each band and cell,
 * the table lists the patches whose region meets the cell at all (conservative: every point of the
 * cell sees at least the listed patches, occlusion and field of view ignored). Identical lists are
 * stored once (deduplicated by a hash of the sorted list), so the table is the thesis's "hash table
 * of patches" and a lookup is O(1) in the number of patches.
 *
 * Conservative tables from surface points (what `ldir prep` builds, lookup_set_add_points): a
 * patch is a set of world points with unit normals (as its stored pixels sample it). A point x
 * with true normal m can be seen from a camera centre c only if m.(c - x) >= 0 (an opaque surface
 * hides its back); the estimated normal n is trusted to within normal_tol_deg of m (prep passes
 * the normals the renderer's back-face cull reads and a rounding tolerance, PREP_LOOKUP_TOL_DEG:
 * its regions are where the cull keeps a pixel; docs/prep-graph.md, stage 9), and the
 * camera's height to [cam_y_lo, cam_y_hi] (or an elevation of at most 45 degrees seen from x). In
 * the top view that leaves a wedge of camera positions with apex x, the half-angle 90 degrees + a
 * widening sigma around n's horizontal direction: exactly the union of two half-planes through x.
 * A patch's region is the union of its points' wedges (every point, not a mean normal: a rod's
 * points face every way), a point without a normal, or one whose wedge would exceed a
 * half-angle of 180 degrees (a top face), makes the patch visible from the whole ring. A cell
 * (ring [r0, r1] x sector) lists the patch if any of the half-planes meets it: over a ring a
 * half-plane is an exact angular interval (lookup_ring_interval). The outer ring reaches to
 * infinity, so cameras beyond r_out (clamped to it at lookup) are served conservatively too;
 * cameras inside r_in are not (flag LOOKUP_F_R_CLAMPED). A patch is in every band its closed
 * y-range [ymin, ymax] touches (including the band that starts at ymax), so with lookup_query's
 * bands "y1 > y_lo and y0 <= y_hi" every y of the patch is served.
 *
 * Usage (build, one table per sampling circle, radii ascending):
 *     lookup_opts o = {.radius = 2.5, .r_in = 2.5, .r_out = 6, .nr = 8, .nth = 360};
 *     lookup_set L = {0};
 *     lookup_set_init(&L, npatch);                    // patch ids must be < npatch
 *     lookup_set_add(&L, &contours, &o, &e);          // contours from contour_form()
 *     lookup_write(&L, "out/prep/lookup.bin", &e);
 *     lookup_set_free(&L);
 */
#ifndef LDIR_PREP_LOOKUP_H
#define LDIR_PREP_LOOKUP_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "data/lookup_table.h"
#include "prep/contour.h"

/* A point this far (metres) behind an edge's line still counts as in front: the half-plane test
 * errs toward listing a patch (conservative). */
#define LOOKUP_EPS_FRONT 1e-9

/* Default angle (degrees) by which an estimated normal may miss the surface's (range-data normals,
 * eq. 4.1, carry depth noise; a grazing pixel's normal is the least sure). */
#define LOOKUP_NORMAL_TOL_DEG 10.0
/* Without a camera height range: the largest elevation of the camera seen from a point, as tan. */
#define LOOKUP_DEFAULT_TAN_ELEV 1.0
/* A point closer to the ring than this (metres) is visible from all of it (no direction bound). */
#define LOOKUP_MIN_DIST 1e-6
/* Angular intervals grow by this (radians): float rounding of the query's cell index. */
#define LOOKUP_EPS_ANGLE 1e-9

typedef struct lookup_opts {
    double radius;        /* the sampling circle this table belongs to (3.5.2) */
    double r_in, r_out;   /* walk annulus, 0 <= r_in < r_out */
    uint32_t nr, nth;     /* cells: radial and angular counts, >= 1 */
    /* lookup_set_add_points only: */
    double normal_tol_deg; /* 0 = LOOKUP_NORMAL_TOL_DEG; else in (0, 90) */
    int has_cam_y;        /* 1: camera centres have y in [cam_y_lo, cam_y_hi] */
    double cam_y_lo, cam_y_hi;
} lookup_opts;

/* One surface point of a patch: world position and unit normal ((0, 0, 0): unknown). */
typedef struct lookup_point {
    double x, y, z, nx, ny, nz;
} lookup_point;

/* A patch for lookup_set_add_points: its id, closed world y-range (must hold its points' y) and
 * its points pts[first .. first + count). count == 0: visible from everywhere. */
typedef struct lookup_patch {
    uint32_t id;
    double ymin, ymax;
    size_t first, count;
} lookup_patch;

typedef struct lookup_build_stats {
    uint32_t nband;       /* bands of the table just added */
    uint32_t nomni;       /* patches visible from every cell of their bands */
    double mean_list;     /* mean list length over the cells of all bands */
} lookup_build_stats;

/* Build the table of one sampling circle from a band's contours and append it. LDIR_EUSAGE for bad
 * options, a radius not above the previous circle's, or a patch id >= npatch; LDIR_ENOMEM. */
int lookup_set_add(lookup_set *L, const contour_set *c, const lookup_opts *o, ldir_err *e);
/* Build the conservative table of one sampling circle from surface points (see above) and append
 * it. Bands come from the patches' y-ranges (adjacent bands with the same patches are one).
 * LDIR_EUSAGE for bad options, ids >= npatch, ymin > ymax, a non-finite value or a point outside
 * its patch's y-range; LDIR_ENOMEM. st may be NULL. */
int lookup_set_add_points(lookup_set *L, const lookup_patch *p, size_t n, const lookup_point *pts,
                          const lookup_opts *o, lookup_build_stats *st, ldir_err *e);

/* The azimuths theta at which some camera r (sin theta, cos theta), r in [r0, r1] (r1 may be
 * INFINITY), lies in the half-plane u.c >= beta, u = (sin phi, cos phi): [phi - *half, phi + *half].
 * Returns 0 if there is none, 1 otherwise (*half >= pi: every azimuth). */
int lookup_ring_interval(double r0, double r1, double phi, double beta, double *half);

/* Does the closed half-plane n.(p - a) >= -LOOKUP_EPS_FRONT meet the annular sector
 * r0 <= r <= r1, t0 <= az <= t1 (t1 - t0 <= 2 pi)? Exact: the maximum of n.p over the sector is at a
 * corner or where the outer arc meets the direction of n. */
int lookup_sector_sees(double r0, double r1, double t0, double t1, double ax, double az, double nx,
                       double nz);

#endif
