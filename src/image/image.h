/* image.h: float images with named channels, read and written through OpenEXRCore (.exr files:
 * exr_core.h) and OpenImageIO (everything else: oiio.h, oiio.cpp is the only C++ in ldir; img_io.c
 * decides by file). Pixels are interleaved, row 0 at the top, px[(y * w + x) * nch + c].
 *
 *     img im = {0};
 *     const char *names[] = {"R", "G", "B", "A", "Z"};
 *     if (img_alloc(&im, w, h, 5, names, &e)) ...
 *     img_write("out/f.0001.exr", &im, NULL, &e);   // atomic: temp name, then rename
 *     img_free(&im);
 * Formats go by extension: .exr (32-bit float channels, ZIP; linear, colour associated with A) and
 * .png (R, G, B[, A], 8 or 16 bits: colour sRGB-encoded and tagged so (an sRGB chunk), alpha the
 * coverage A as it is, straight: colour is divided by A where 0 < A < 1). Both are encoded in memory
 * and written with fs_write_atomic, so every write error (a full disk) comes back as LDIR_EIO and
 * no file appears under the final name. The path "-" writes a PNG to the standard output. Anything OpenImageIO reads is accepted by img_read, which
 * returns the stored values (PNG codes / 255: what textures want); img_read_linear undoes the PNG
 * encoding, so frames written by img_write read back as they were (to quantisation).
 * img_read and img_probe accept any format OpenImageIO has a reader for, but only the one the
 * extension names (a PNG named .exr fails as "cannot read as openexr"), and only a regular file or
 * a symlink to one (a FIFO or a device fails with LDIR_EIO, see fs_open_regular). EXR channels come
 * back in the order OpenImageIO presents them (R, G, B, A, Z, then layers: exrc_channel_order),
 * whichever path reads the file.
 */
#ifndef LDIR_IMAGE_H
#define LDIR_IMAGE_H

#include <stddef.h>

#include "core/err.h"

#ifdef __cplusplus
extern "C" {
#endif

/* The image library's plugin (img_load.c), looked for beside the executable. */
#define IMG_PLUGIN_NAME "ldir-oiio.so"

#define IMG_MAX_CH 16
#define IMG_CHNAME 32

typedef struct img {
    int w, h, nch;
    char ch[IMG_MAX_CH][IMG_CHNAME];
    float *px;
} img;

typedef struct img_write_opts {
    int half_color;   /* EXR: store R, G, B, A as 16-bit half (default 0: float) */
    int compression;  /* EXR: 0 = zip (default), 1 = none, 2 = piz */
    int png_bits;     /* PNG: 8 (default, also 0) or 16 bits a channel; else LDIR_EUSAGE */
    /* EXR: the standard worldToCamera and worldToNDC attributes (m44f, cam_exr_matrices), or
     * NULL for none */
    const double *world_to_camera, *world_to_ndc;
} img_write_opts;

int img_alloc(img *im, int w, int h, int nch, const char *const *names, ldir_err *e);
void img_free(img *im);
/* Index of the named channel, or -1. */
int img_channel(const img *im, const char *name);
int img_write(const char *path, const img *im, const img_write_opts *opts, ldir_err *e);
/* Read every channel as float. Refuses images with more than max_pixels pixels or IMG_MAX_CH
 * channels before allocating (0 = default limit of CAM_MAX_RES^2 / 4). */
int img_read(const char *path, img *out, size_t max_pixels, ldir_err *e);
/* img_read, then colour as linear light associated with A: a PNG's (or any integer-coded image's)
 * R, G, B are decoded from sRGB unless its header declares a linear colour space, and multiplied by
 * its straight alpha. Float images (EXR) come back as img_read gives them. */
int img_read_linear(const char *path, img *out, size_t max_pixels, ldir_err *e);
/* The matrix attribute name (e.g. "worldToCamera") of an image file into m[16] (row-major, as
 * stored). LDIR_EMISSING if the file has no such 4x4 matrix. */
int img_read_matrix(const char *path, const char *name, double m[16], ldir_err *e);
/* Resolution and channel names only (no pixel allocation). */
int img_probe(const char *path, img *out, ldir_err *e);

/* "OpenImageIO A.B.C, OpenEXR X.Y.Z" (the OpenImageIO library, loaded for this) into out[n]. */
void img_library_versions(char *out, size_t n);
/* The sRGB transfer function (IEC 61966-2-1), clamped to [0, 1] (NaN -> 0). */
float img_srgb_encode(float linear);
float img_srgb_decode(float code);
/* One pixel R, G, B[, A] (has_alpha) in place: linear associated -> sRGB straight (what PNG stores),
 * and back. A is clamped to [0, 1]; colour where A = 0 is encoded as it is. */
void img_to_display(float *rgba, int has_alpha);
void img_from_display(float *rgba, int has_alpha);

#ifdef __cplusplus
}
#endif

#endif
