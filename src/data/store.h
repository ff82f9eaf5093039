/* store.h: the adaptive patch store on disk, DATASET/adaptive/patches.bin (written by `ldir prep`,
 * read by the renderer). One patch loads alone: the header and index are read once, then each
 * patch is one pread of its own bytes.
 *
 * Reading (render):
 *     store s; ldir_err e = {0};
 *     if (store_open("DATASET/adaptive", &s, &e)) ...      // validates header, views, whole index
 *     for (uint32_t i = 0; i < s.npatch; i++) {
 *         store_patch p;                                   // s.index[i] is its index record
 *         if (store_load_patch(&s, i, &p, &e)) ...         // validates the pixels too
 *         // pixel (a, b) of the patch, 0 <= a < p.w, 0 <= b < p.h, is pixel (p.x0 + a, p.y0 + b)
 *         // of view p.view (camera: views.txt of the dataset). Index k = b * p.w + a:
 *         // p.valid[k] 1 = a surface; p.rgb[3k..3k+2] colour in [0, 1]; p.depth[k] camera depth
 *         // (metres, > 0 where valid; 0 and rgb 0 where not); p.normal (if the file has normals,
 *         // else NULL) p.normal[3k..3k+2] the unit world normal, (0, 0, 0) where unknown or !valid
 *         store_patch_free(&p);
 *     }
 *     store_close(&s);
 * Writing (prep):
 *     store_writer w;
 *     store_writer_open(&w, "tmp/patches.bin", nview, view_w, view_h, &e);  // view_w/h[nview]
 *     store_writer_add(&w, &meta, rgb, depth, valid, &id, &e);  // rgb 3 floats/pixel; returns the id
 *                                            // meta.normal: 3 floats/pixel or NULL (all unknown)
 *     store_writer_close(&w, &e);            // writes views + index, patches header; or _abort
 *
 * File format, version 1 (integers little-endian, doubles IEEE-754 binary64 little-endian):
 *   header, 64 bytes: magic "LDIRPST\0" (8) | u32 version = 1 | u32 flags | u32 nview |
 *       u32 npatch | u64 file size | u64 off_data (= 64) | u64 off_views | u64 off_index |
 *       u64 checksum: FNV-1a (64 bits) of every byte after the header (data, views, index),
 *       verified by store_open; 0 = none (files written before it existed; still read)
 *       flags: 0 = colour RGB 8-bit, no normals (files written before normals were stored; still
 *       read) or STORE_FLAG_NORMALS (every file the writer makes); any other bit is refused.
 *   data: the patches' bytes, from off_data up to off_views; patch i at its record's offset:
 *       w*h*3 bytes RGB (row-major, 0..255) | w*h f32 depth | w*h bytes valid (0 or 1)
 *       and with STORE_FLAG_NORMALS then | w*h x (i16 u, i16 v) the unit world normal, octahedral
 *       (Cigolle et al. 2014, "A Survey of Efficient Representations for Independent Unit
 *       Vectors", oct with snorm16: u, v in [-32767, 32767] stand for [-1, 1]; -32768 clamps to
 *       -1). (INT16_MIN, INT16_MIN) = no normal, also written on every pixel with valid 0.
 *       Worst-case angle between a unit vector and its decoded code: STORE_NORMAL_MAX_ERR_DEG.
 *   views, at off_views: nview x (u32 w, u32 h), the resolution of every view of the dataset
 *   index, at off_index = off_views + 8 nview: npatch records of 64 bytes:
 *       u32 id (= its position) | u32 view (the view the pixels are cut from) | u32 found_view (where
 *       prep found the surface) | u32 x0 | u32 y0 | u32 x1 | u32 y1 (half-open pixel rectangle) |
 *       u32 flags (STORE_F_*) | f64 y_min | f64 y_max (world y-range) | u64 offset | u64 size
 *   and the file ends right after the index (file size = off_index + 64 npatch).
 * store_open checks, before allocating: magic, version, flags, the size field against the real
 * size, counts against STORE_MAX_*, the block layout; then every record: id, view ids < nview,
 * 0 <= x0 < x1 <= w and 0 <= y0 < y1 <= h of that view, finite y_min <= y_max, size = 12 w h with
 * normals (8 w h without) and the bytes inside [off_data, off_views). store_load_patch checks
 * valid in {0, 1} and depth finite and > 0 where valid; every normal code decodes to a finite unit
 * vector, and a code on a pixel with valid 0 is ignored (read as unknown). Errors: LDIR_EFORMAT
 * "FILE: what is wrong" (LDIR_EIO, LDIR_EMISSING, LDIR_ENOMEM), never a crash.
 * Memory: a loaded patch holds 4 floats + 1 byte a pixel, 7 floats + 1 byte with normals.
 */
#ifndef LDIR_DATA_STORE_H
#define LDIR_DATA_STORE_H

#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

#include "core/err.h"
#include "data/layout.h"

#define STORE_MAGIC "LDIRPST"
#define STORE_VERSION 1u
#define STORE_HEADER_BYTES 64u
#define STORE_RECORD_BYTES 64u
/* Header flags. */
#define STORE_FLAG_NORMALS 1u /* every patch carries per-pixel octahedral normals */
/* Worst-case angle (degrees) between a unit vector and the decoded snorm16 octahedral code of it.
 * Rounding moves u and v by at most h = 0.5 / 32767 each; the decoded vector before normalising,
 * p = (u, v, 1 - |u| - |v|) (folded below z = 0), has |p|_1 = 1, so |p| >= 1/sqrt(3), and moves by
 * at most sqrt(6) h: the angle is at most 3 sqrt(2) h = 6.47e-5 rad = 0.00371 degrees. */
#define STORE_NORMAL_MAX_ERR_DEG 0.0038
/* Limits a file may not exceed (a hostile header cannot ask for absurd allocations). */
#define STORE_MAX_VIEWS (1u << 16)
#define STORE_MAX_PATCHES (1u << 24)

enum {
    STORE_F_MOVED = 1,    /* cut from another view than the sampling graph chose (occlusion) */
    STORE_F_FOUND = 2,    /* cut from the view where it was found (last resort of the selection) */
    STORE_F_COVERAGE = 4, /* added by the coverage pass (beyond the thesis) */
};

typedef struct store_entry {
    uint32_t id, view, found_view;
    uint32_t x0, y0, x1, y1;
    uint32_t flags;
    double y_min, y_max;
    uint64_t offset, size;
} store_entry;

typedef struct store {
    char path[1024];
    int fd;
    uint32_t flags;            /* the header's: 0 or STORE_FLAG_NORMALS */
    uint32_t nview, npatch;
    uint32_t *view_w, *view_h; /* [nview] */
    store_entry *index;        /* [npatch] */
    uint64_t file_size;
} store;

typedef struct store_patch {
    uint32_t id, view, found_view, flags;
    int x0, y0, x1, y1;        /* rectangle in the view */
    int w, h;                  /* x1 - x0, y1 - y0 */
    double y_min, y_max;
    float *rgb;                /* 3 w h */
    float *depth;              /* w h */
    uint8_t *valid;            /* w h */
    float *normal;             /* 3 w h unit world normals, (0,0,0) where unknown or not valid;
                                  NULL when the file has no normals (flags 0) */
} store_patch;

/* The normal code (store.h's format). encode: n finite and nonzero (need not be unit) gives its
 * octahedral code, anything else (zero, NaN, inf) STORE_NORMAL_NONE. decode: the unit vector of
 * a code, (0, 0, 0) for STORE_NORMAL_NONE; every other code decodes to a finite unit vector. */
#define STORE_NORMAL_NONE INT16_MIN
void store_normal_encode(const float n[3], int16_t q[2]);
void store_normal_decode(const int16_t q[2], float n[3]);

/* Open DIR/patches.bin. On error *s is empty (store_close is still safe). */
int store_open(const char *dir, store *s, ldir_err *e);
/* Open a file by its path (tests, fuzzers). */
int store_open_file(const char *path, store *s, ldir_err *e);
int store_load_patch(const store *s, uint32_t i, store_patch *p, ldir_err *e);
void store_patch_free(store_patch *p);
void store_close(store *s);

typedef struct store_writer {
    char path[1024];
    FILE *f;
    uint32_t nview, npatch;
    size_t cap;              /* entries index holds */
    uint32_t *view_w, *view_h;
    store_entry *index;
    uint64_t pos;
    uint64_t sum;            /* FNV-1a of the bytes written after the header */
    uint8_t *buf;
    size_t buf_cap;
} store_writer;

typedef struct store_meta {
    uint32_t view, found_view, flags;
    int x0, y0, x1, y1;
    double y_min, y_max;
    const float *normal; /* 3 w h unit world normals in the patch's pixel order, (0,0,0) or
                            non-finite = unknown; NULL = all unknown */
} store_meta;

int store_writer_open(store_writer *w, const char *path, uint32_t nview, const int *view_w,
                      const int *view_h, ldir_err *e);
/* Append one patch (pixels as in store_patch, w*h = rectangle area); *id its index. */
int store_writer_add(store_writer *w, const store_meta *m, const float *rgb, const float *depth,
                     const uint8_t *valid, uint32_t *id, ldir_err *e);
/* Write views and index, then the header. Frees the writer (also on failure). */
int store_writer_close(store_writer *w, ldir_err *e);
/* Close and delete the file. */
void store_writer_abort(store_writer *w);

#endif
