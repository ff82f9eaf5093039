/* lookup.h: prep stage 9, visibility regions and the patch lookup table (thesis 3.3.5, Table 3.2;
 * several sampling circles: 3.5.2, 4.3.3).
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
 * Usage (render):
 *     lookup_read("out/prep/lookup.bin", npatch, &L, &e); // validates everything, see below
 *     lookup_result q;
 *     lookup_query(&L, y_lo, y_hi, r, az, &q);         // or lookup_query_xz(&L, y_lo, y_hi, x, z, &q)
 *     for (uint32_t b = q.band0; b < q.band1; b++) {
 *         uint32_t n; const uint32_t *ids = lookup_list(&L, &q, b, &n); ... }
 *
 * Circle choice (3.5.2): a camera at distance d from the axis uses the table of the largest radius
 * <= d (the circle whose samples are at least as dense as the camera needs); closer than every
 * circle, the smallest (flag LOOKUP_F_CIRCLE_CLAMPED). Prep keeps a surface in an outer circle's
 * set only where the inner circles' sets do not hold it, so a renderer also queries every circle
 * inside the chosen one (lookup_query_in; render/adaptive.h). Then r is clamped into that table's annulus
 * (flag LOOKUP_F_R_CLAMPED) and the cell is found by two multiplications.
 *
 * File format, version 2 (what lookup_write writes; every integer little-endian, doubles IEEE-754
 * binary64 little-endian; varint = unsigned LEB128, at most 10 bytes):
 *   header, 32 bytes: magic "LDIRLUT\0" (8) | u32 version = 2 | u32 npatch | u32 ncircle |
 *                     u32 reserved = 0 | u64 file size in bytes
 *   ncircle circle records, 88 bytes each:
 *       f64 radius | f64 r_in | f64 r_out | u32 nband | u32 nr | u32 nth | u32 nlist | u64 nids |
 *       u64 off_bands  -> nband x (f64 y0, f64 y1), sorted, y0 < y1 <= next y0
 *       u64 off_cells  (= off_bands + 16 nband) -> nband*nr*nth varints, cell (b, i, j) the
 *                         ((b*nr + i)*nth + j)-th, i radial (0 at r_in), j angular (0 at azimuth 0):
 *                         zigzag delta of its list index from the previous cell's (0 before the
 *                         first); every index < nlist
 *       u64 off_lists  (= end of the cells) -> nlist lists in order, list k: varint back
 *                         (0, or 1..min(k, LOOKUP_REF_WINDOW): the list k - back), varint nd, nd
 *                         varints d: ids a_0 = d_0, a_m = a_(m-1) + 1 + d_m, strictly ascending,
 *                         each < npatch. List k = list (k - back) XOR {a} (back = 0: just {a}):
 *                         neighbouring cells' lists differ by a few patches.
 *       u64 end_lists  -> the end of the lists; the lists hold nids ids in all
 *       u64 reserved = 0
 *   Offsets are from the start of the file; every block lies after the records and inside the file.
 *   nids is at most nlist * npatch and LOOKUP_MAX_EXPANSION times the file size (so a small file
 *   cannot ask for a huge allocation through references).
 * Version 1 (still read): the same header and records, but fixed-size blocks: off_cells ->
 *   nband*nr*nth x u32 list index; off_lists -> (nlist + 1) x u32 offsets into ids (0 first,
 *   non-decreasing, last = nids); then off_ids -> nids x u32 patch ids, each list strictly
 *   ascending. Version 2 is about a tenth of its size (mannequin_rods: 0.20 MB instead of 3.7 MB).
 * The reader checks all of that before it trusts a number, so hostile files give
 * "FILE: what is wrong" (LDIR_EFORMAT; LDIR_EIO, LDIR_ENOMEM), never a crash.
 */
#ifndef LDIR_PREP_LOOKUP_H
#define LDIR_PREP_LOOKUP_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"
#include "prep/contour.h"

#define LOOKUP_MAGIC "LDIRLUT"
#define LOOKUP_VERSION 2u
/* Version 2 lists name one of this many lists before them as a reference. */
#define LOOKUP_REF_WINDOW 4u
/* Version 2: a file's lists may not decode to more than this many ids per byte of file. */
#define LOOKUP_MAX_EXPANSION 64u
/* Bounds a file may not exceed (they keep a hostile header from asking for absurd work). */
#define LOOKUP_MAX_CIRCLES 64u
#define LOOKUP_MAX_CELLS_PER_BAND (1u << 22)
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

typedef struct lookup_table {
    double radius, r_in, r_out;
    uint32_t nband, nr, nth, nlist;
    double *band_y;       /* [2 * nband]: y0, y1 of band b at 2b, 2b + 1 */
    uint32_t *cell;       /* [nband * nr * nth] list index */
    uint32_t *list_off;   /* [nlist + 1] */
    uint32_t *ids;        /* [list_off[nlist]] */
} lookup_table;

typedef struct lookup_set {
    uint32_t npatch;
    uint32_t ncircle;
    lookup_table *circles; /* radius ascending */
} lookup_set;

enum {
    LOOKUP_F_R_CLAMPED = 1,      /* r was outside the annulus: the nearest cell was used */
    LOOKUP_F_CIRCLE_CLAMPED = 2, /* closer than every sampling circle: the smallest was used */
};

typedef struct lookup_result {
    uint32_t circle;        /* index into set.circles; meaningless if the set is empty */
    uint32_t band0, band1;  /* bands [band0, band1) that the y-range touches (may be empty) */
    uint32_t ir, ith;       /* the cell */
    int flags;              /* LOOKUP_F_* */
    long ops;               /* elementary steps the query took (tests: independent of patch count) */
} lookup_result;

void lookup_set_init(lookup_set *L, uint32_t npatch);
/* Build the table of one sampling circle from a band's contours and append it. LDIR_EUSAGE for bad
 * options, a radius not above the previous circle's, or a patch id >= npatch; LDIR_ENOMEM. */
int lookup_set_add(lookup_set *L, const contour_set *c, const lookup_opts *o, ldir_err *e);
void lookup_set_free(lookup_set *L);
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

/* Query at walk position (r, az) with the y-range [y_lo, y_hi] in view (y_lo == y_hi: one scan
 * line). Never fails; flags say what was clamped. */
void lookup_query(const lookup_set *L, double y_lo, double y_hi, double r, double az_rad,
                  lookup_result *q);
/* The same query in the table of circle `circle` (< L->ncircle), whatever r: q->circle = circle
 * and LOOKUP_F_CIRCLE_CLAMPED is never set. A camera needs the samples of every circle no farther
 * out than itself (render/adaptive.h): lookup_query's circle and the circles inside it. */
void lookup_query_in(const lookup_set *L, uint32_t circle, double y_lo, double y_hi, double r, double az_rad,
                     lookup_result *q);
void lookup_query_xz(const lookup_set *L, double y_lo, double y_hi, double x, double z,
                     lookup_result *q);
/* The patch ids (ascending) visible in band b (band0 <= b < band1) of the queried cell. */
const uint32_t *lookup_list(const lookup_set *L, const lookup_result *q, uint32_t b, uint32_t *count);

int lookup_write(const lookup_set *L, const char *path, ldir_err *e);
/* Serialised bytes (caller frees with ldir_free); what lookup_write writes. */
int lookup_encode(const lookup_set *L, uint8_t **buf, size_t *len, ldir_err *e);
/* The same in an older layout (version 1 or 2; tests and compatibility). */
int lookup_encode_version(const lookup_set *L, uint32_t version, uint8_t **buf, size_t *len, ldir_err *e);
/* Read and validate. npatch_known: the patch count of the dataset (0 = take the file's); a file
 * naming another count, or any id >= it, is rejected. On error *L is left empty. */
int lookup_read(const char *path, uint32_t npatch_known, lookup_set *L, ldir_err *e);
/* Same on bytes in memory; name is the file name used in messages (fuzzers call this). */
int lookup_decode(const uint8_t *buf, size_t len, const char *name, uint32_t npatch_known,
                  lookup_set *L, ldir_err *e);

#endif
