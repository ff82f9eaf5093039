/* deepexr.h: deep images of an LDI (render/ldi.h) as deep scanline OpenEXR files, and a reader for
 * such files.
 *
 * Writing (`ldir render --dump-ldi FILE.exr [--dump-at ldi|frame]`):
 *     deepexr_write_ldi("ldi.exr", &L, &e)             // the LDI in its own camera
 *     deepexr_write_frame("f.exr", &L, &frame_cam, &e) // the LDI warped into a frame's camera
 * both atomic (tmp sibling, then rename), or in steps:
 *     deepexr_image d;
 *     deepexr_from_frame(&L, &frame_cam, &d, &e);      // or deepexr_from_ldi(&L, &d, &e): tidy
 *     deepexr_write("f.exr", &d, DEEPEXR_ZIPS, &e);
 *     deepexr_free(&d);
 * Reading (tests, users):
 *     deepexr_image d = {0};
 *     if (deepexr_read("ldi.exr", &d, &e)) ...            // e.msg names the file
 *     for pixel p = y * d.w + x, samples k = d.off[p] .. d.off[p + 1] - 1 (d.count[p] of them):
 *         d.rgb[3k .. 3k + 2], d.a[k], d.z[k]
 *     deepexr_free(&d);                                   // d owns every array; zeroed after
 *
 * The deep image: point samples (no ZBack), colour premultiplied by alpha, tidy in OpenEXR's sense
 * ("Interpreting OpenEXR Deep Pixels", ImfDeepImageState.h): each pixel's samples sorted by Z
 * front to back with no two at the same Z (coincident samples are merged by that document's rule;
 * deepexr_build.c). A pixel nothing reaches has no samples. Every sample is an opaque surface point
 * (A = 1), so compositing front to back (OpenImageIO's flatten, `oiiotool --flatten`) gives the
 * front sample: its colour, A = 1 and its Z.
 * - deepexr_from_ldi: the LDI's own camera and size (with its guard band), one sample per layer,
 *   Z = the layer's depth in the LDI camera (ldi.depth, metres).
 * - deepexr_from_frame: the frame camera's size; each frame pixel holds every LDI sample the point
 *   warp (render/warp.h, `--recon points`) lands in it, from every layer, with Z = its planar depth
 *   in the frame camera (along the optical axis, metres), computed as warp_frame computes it. The
 *   front sample is the z-buffer's answer over those samples, so the flattened image is the frame
 *   of `ldir render --recon points --fill off` (warp_frame) wherever the point warp's occlusion
 *   order is exact, bit for bit: coverage (A = 1 where a sample landed, 0 and no sample in holes),
 *   RGB and Z. It differs where warp.h's ties let a farther sample win a pixel (two samples from
 *   different LDI rays in one output pixel; warp.h "Ties") or where two samples have the same Z
 *   (merged: their mean colour); there the deep image holds the nearer surface. The other
 *   reconstructions (footprints, splats, crack fill) are not represented.
 * The frame's own Z is 0 in holes; a flattened deep image has no Z there to give (A = 0 tells).
 *
 * The file: one part, storage deep scanline, data window (0, 0) - (w - 1, h - 1) (row 0 = image row
 * 0, the top), channels R, G, B, A, Z all 32-bit FLOAT, ZIPS compression (one scanline per chunk,
 * lossless: the float values read back exact; DEEPEXR_NONE writes uncompressed). The camera goes
 * into the standard worldToCamera and worldToNDC (m44f, OpenEXR's axes and row-vector layout:
 * cam_exr_matrices, docs/conventions.md), which other tools read, and, exactly, into two
 * attributes of our own that deepexr_read takes it from: ldirWorldToCamera (m44d, ldir's w2c
 * row-major, m[4 r + c] = w2c.m[r][c]: x right, y down, z forward, camera.h) and ldirCamera
 * (string "fx fy cx cy", %.17g), so a user can unproject a sample: pixel (x, y), depth Z ->
 * cam_unproject(c, x + 0.5, y + 0.5, Z). A sample of a frame file lies within its pixel, not on its
 * centre: the warp lands it anywhere in [x, x + 1) x [y, y + 1).
 *
 * The reader accepts what the writer makes and any deep scanline file with channels R G B A Z of
 * type FLOAT or HALF, compression NONE, RLE or ZIPS (ZIP's 16-line chunks are refused; other
 * channels are ignored), tidy or not; everything else is LDIR_EFORMAT with a message naming the
 * file. Sizes and sample counts are validated before sample memory is allocated: the data window
 * against CAM_MAX_RES; every chunk's table and data sizes against the header, and a compressed
 * chunk's against deflate's 1032:1, before OpenEXRCore sizes a buffer from them; each line's
 * cumulative count table non-decreasing, the total within DEEPEXR_MAX_SAMPLES.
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
    cam c;            /* the camera (the LDI's or the frame's), c.w = w, c.h = h */
} deepexr_image;

typedef enum deepexr_comp { DEEPEXR_ZIPS = 0, DEEPEXR_NONE = 1 } deepexr_comp;

/* The LDI in its own camera (c = L->c). Errors: LDIR_EUSAGE (no LDI), LDIR_ERANGE, LDIR_ENOMEM;
 * on failure *out is zeroed. */
int deepexr_from_ldi(const ldi *L, deepexr_image *out, ldir_err *e);
/* The LDI warped into fc (c = *fc, fc->w x fc->h pixels). Errors as warp_plan_make (LDIR_EUSAGE,
 * LDIR_EDEGENERATE), LDIR_ERANGE (a frame size out of range), LDIR_ENOMEM. */
int deepexr_from_frame(const ldi *L, const cam *fc, deepexr_image *out, ldir_err *e);
/* Make d tidy in place: sort each pixel's samples by Z (stable), merge those at equal Z. */
void deepexr_tidy(deepexr_image *d);
/* -1 when d is tidy (Z strictly increasing in every pixel), else the first pixel that is not. */
long deepexr_untidy_pixel(const deepexr_image *d);

/* Write d (tidy or not: it is written as it is; has_cam = 0 writes no camera attributes).
 * Errors: LDIR_EUSAGE (NULL or an empty-sized image), LDIR_ERANGE (too many samples), LDIR_EIO
 * (cannot write; the message names path), LDIR_ENOMEM. Nothing is left at path on failure. */
int deepexr_write(const char *path, const deepexr_image *d, deepexr_comp comp, ldir_err *e);
/* deepexr_from_ldi / deepexr_from_frame, then deepexr_write with ZIPS; errors of both, naming path. */
int deepexr_write_ldi(const char *path, const ldi *L, ldir_err *e);
int deepexr_write_frame(const char *path, const ldi *L, const cam *frame_cam, ldir_err *e);
/* Errors: LDIR_EIO / LDIR_EMISSING (cannot open), LDIR_EFORMAT (not a deep scanline EXR with R G B
 * A Z, an unsupported compression, corrupt counts or chunks), LDIR_ERANGE (too large), LDIR_ENOMEM.
 * On failure *out is zeroed and nothing is allocated. */
int deepexr_read(const char *path, deepexr_image *out, ldir_err *e);
void deepexr_free(deepexr_image *d);

#endif
