/* image.h: float images with named channels, read and written through OpenImageIO (oiio.cpp is the
 * only C++ in ldir). Pixels are interleaved, row 0 at the top, px[(y * w + x) * nch + c].
 *
 *     img im = {0};
 *     const char *names[] = {"R", "G", "B", "A", "Z"};
 *     if (img_alloc(&im, w, h, 5, names, &e)) ...
 *     img_write("out/f.0001.exr", &im, NULL, &e);   // atomic: temp name, then rename
 *     img_free(&im);
 * Formats go by extension: .exr (32-bit float channels, ZIP) and .png (8-bit R, G, B[, A]; values
 * clamped to [0, 1] and rounded). img_read and img_probe accept any format OpenImageIO has a reader
 * for, but only the one the extension names (a PNG named .exr fails as "cannot read as openexr"),
 * and only a regular file or a symlink to one (a FIFO or a device fails with LDIR_EIO, see
 * fs_open_regular).
 */
#ifndef LDIR_IMAGE_H
#define LDIR_IMAGE_H

#include <stddef.h>

#include "core/err.h"

#ifdef __cplusplus
extern "C" {
#endif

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
} img_write_opts;

int img_alloc(img *im, int w, int h, int nch, const char *const *names, ldir_err *e);
void img_free(img *im);
/* Index of the named channel, or -1. */
int img_channel(const img *im, const char *name);
int img_write(const char *path, const img *im, const img_write_opts *opts, ldir_err *e);
/* Read every channel as float. Refuses images with more than max_pixels pixels or IMG_MAX_CH
 * channels before allocating (0 = default limit of CAM_MAX_RES^2 / 4). */
int img_read(const char *path, img *out, size_t max_pixels, ldir_err *e);
/* Resolution and channel names only (no pixel allocation). */
int img_probe(const char *path, img *out, ldir_err *e);

#ifdef __cplusplus
}
#endif

#endif
