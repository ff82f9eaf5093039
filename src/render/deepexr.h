/* deepexr.h: an LDI (render/ldi.h) as a deep scanline OpenEXR file, and a reader for such files.
 *
 * Writing (`ldir render --dump-ldi FILE.exr`):
 *     if (deepexr_write_ldi("ldi.exr", &L, &e)) ...       // atomic: tmp sibling, then rename
 * Reading (tests, users):
 *     deepexr_image d = {0};
 *     if (deepexr_read("ldi.exr", &d, &e)) ...            // e.msg names the file
 *     for pixel p = y * d.w + x, samples k = d.off[p] .. d.off[p + 1] - 1 (d.count[p] of them):
 *         d.rgb[3k .. 3k + 2], d.a[k], d.z[k]
 *     deepexr_free(&d);                                   // d owns every array; zeroed after
 *
 * The file: one part, storage deep scanline, data window (0, 0) - (w - 1, h - 1) (row 0 = image row
 * 0, the top: the LDI's own layout), one deep sample per LDI layer, near to far. Channels, all
 * 32-bit FLOAT: R, G, B (the layer's colour), A (1: every layer is an opaque surface), Z (the layer's
 * camera depth in the LDI camera, metres: ldi.depth). Uncompressed, one scanline per chunk (deep
 * files allow only NONE, RLE, ZIPS or ZIP; NONE keeps float values exact and the reader simple).
 * The LDI camera goes into the standard worldToCamera and worldToNDC (m44f, OpenEXR's axes and
 * row-vector layout: cam_exr_matrices, docs/conventions.md), which other tools read, and, exactly,
 * into two attributes of our own that deepexr_read takes it from: ldirWorldToCamera (m44d,
 * ldir's w2c row-major, m[4 r + c] = w2c.m[r][c]: x right, y down, z forward, camera.h) and
 * ldirCamera (string "fx fy cx cy", %.17g), so a user can unproject a sample: pixel (x, y), depth Z
 * -> cam_unproject(c, x + 0.5, y + 0.5, Z).
 *
 * The reader accepts what the writer makes and any deep scanline file with channels R G B A Z
 * of type FLOAT or HALF, compression NONE (other channels are ignored); everything else is
 * LDIR_EFORMAT with a message naming the file. Sizes and sample counts are validated (the data
 * window against CAM_MAX_RES, each line's cumulative count table non-decreasing, the total within
 * DEEPEXR_MAX_SAMPLES, every chunk's byte size against its counts) before anything is allocated.
 */
#ifndef LDIR_DEEPEXR_H
#define LDIR_DEEPEXR_H

#include <stddef.h>
#include <stdint.h>

#include "core/camera.h"
#include "core/err.h"
#include "render/ldi.h"

/* Most samples a file may hold (keeps a hostile header from asking for more than 4 GiB of floats). */
#define DEEPEXR_MAX_SAMPLES ((size_t)1 << 27)

typedef struct deepexr_image {
    int w, h;
    size_t n;         /* samples in all = off[w * h] */
    uint32_t *count;  /* w * h samples per pixel */
    uint32_t *off;    /* w * h + 1 prefix sums of count */
    float *rgb;       /* 3 * n */
    float *a;         /* n */
    float *z;         /* n */
    int has_cam;      /* 1 = the file carried the ldir camera attributes (c is valid) */
    cam c;            /* the LDI camera, c.w = w, c.h = h */
} deepexr_image;

/* Errors: LDIR_EUSAGE (NULL or an empty-sized LDI), LDIR_ERANGE (too many samples), LDIR_EIO
 * (cannot write; the message names path), LDIR_ENOMEM. Nothing is left at path on failure. */
int deepexr_write_ldi(const char *path, const ldi *L, ldir_err *e);
/* Errors: LDIR_EIO / LDIR_EMISSING (cannot open), LDIR_EFORMAT (not a deep scanline EXR with R G B
 * A Z, unsupported compression, corrupt counts or chunks), LDIR_ERANGE (too large), LDIR_ENOMEM.
 * On failure *out is zeroed and nothing is allocated. */
int deepexr_read(const char *path, deepexr_image *out, ldir_err *e);
void deepexr_free(deepexr_image *d);

#endif
