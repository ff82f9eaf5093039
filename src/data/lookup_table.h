/* lookup_table.h: the patch lookup table in memory, its query and its file DATASET/adaptive/lookup.bin
 * (thesis 3.3.5, Table 3.2; several sampling circles: 3.5.2, 4.3.3). `ldir prep` builds the table
 * (prep/lookup.h says which patches a cell lists and why); the renderer reads and queries it
 * (render/adaptive.h). This file is the contract between the two: the layout, what a query
 * returns, and what the reader guarantees.
 *
 * The table: one lookup_table per sampling circle, radii strictly ascending. A table covers the
 * walk annulus r_in <= r <= r_out, cut into nr x nth cells, annular sectors of equal dr and equal
 * azimuth span (azimuth as in docs/conventions.md: a point at (r, az) is x = r sin az, z = r cos az),
 * and the height into nband bands [y0, y1), in order and disjoint. Each (band, cell) names a list of
 * patch ids, strictly ascending, each < npatch (an id is an index into DATASET/adaptive/patches.bin,
 * data/store.h). Identical lists are stored once, so a lookup is O(1) in the number of patches.
 *
 * Usage (render):
 *     lookup_set L;
 *     lookup_read("out/prep/lookup.bin", npatch, &L, &e); // validates everything, see below
 *     lookup_result q;
 *     lookup_query(&L, y_lo, y_hi, r, az, &q);         // or lookup_query_xz(&L, y_lo, y_hi, x, z, &q)
 *     for (uint32_t b = q.band0; b < q.band1; b++) {
 *         uint32_t n; const uint32_t *ids = lookup_list(&L, &q, b, &n); ... }
 *     lookup_set_free(&L);
 *
 * Query: the bands served are those with y1 > y_lo and y0 <= y_hi. Circle choice (3.5.2): a camera
 * at distance d from the axis uses the table of the largest radius <= d (the circle whose samples
 * are at least as dense as the camera needs); closer than every circle, the smallest (flag
 * LOOKUP_F_CIRCLE_CLAMPED). Prep keeps a surface in an outer circle's set only where the inner
 * circles' sets do not hold it, so a renderer also queries every circle inside the chosen one
 * (lookup_query_in; render/adaptive.h). Then r is clamped into that table's annulus (flag
 * LOOKUP_F_R_CLAMPED) and the cell is found by two multiplications.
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
 *   ascending. Version 2 is the smaller (varint deltas, lists stored as a difference from a recent
 *   list); docs/prep-graph.md has the figures.
 * The reader checks all of that before it trusts a number, so hostile files give
 * "FILE: what is wrong" (LDIR_EFORMAT; LDIR_EIO, LDIR_ENOMEM), never a crash.
 */
#ifndef LDIR_DATA_LOOKUP_TABLE_H
#define LDIR_DATA_LOOKUP_TABLE_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"

#define LOOKUP_MAGIC "LDIRLUT"
#define LOOKUP_VERSION 2u
/* Version 2 lists name one of this many lists before them as a reference. */
#define LOOKUP_REF_WINDOW 4u
/* Version 2: a file's lists may not decode to more than this many ids per byte of file. */
#define LOOKUP_MAX_EXPANSION 64u
/* Bounds a file may not exceed (they keep a hostile header from asking for absurd work). */
#define LOOKUP_MAX_CIRCLES 64u
#define LOOKUP_MAX_CELLS_PER_BAND (1u << 22)

/* The table of one sampling circle. Owned arrays, freed by lookup_table_free. */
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

/* An empty set for ids < npatch (the builder appends circles to it). */
void lookup_set_init(lookup_set *L, uint32_t npatch);
/* Frees every table and leaves *L empty; safe on an empty or zeroed set. */
void lookup_set_free(lookup_set *L);
/* Frees one table's arrays and zeroes it. */
void lookup_table_free(lookup_table *t);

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

/* Written atomically (core/fsutil.h fs_write_atomic): a reader never sees half a table. */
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
