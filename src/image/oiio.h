/* oiio.h: the OpenImageIO back end of image.h (oiio.cpp). img_io.c hands it every image the
 * OpenEXRCore path (exr_core.h) does not handle: PNG and every other format, the standard output,
 * and EXR variants such as multi-part, deep or integer-channel files. The ldir executable reaches
 * these functions through the plugin loader (img_load.c, ldir-oiio.so); the unit tests and the
 * fuzz harnesses link oiio.cpp itself. Each has the contract of its img_* namesake in image.h. */
#ifndef LDIR_IMAGE_OIIO_H
#define LDIR_IMAGE_OIIO_H

#include "image/image.h"

#ifdef __cplusplus
extern "C" {
#endif

void oiio_library_versions(char *out, size_t n);
int oiio_write(const char *path, const img *im, const img_write_opts *opts, ldir_err *e);
int oiio_read(const char *path, img *out, size_t max_pixels, ldir_err *e);
int oiio_read_linear(const char *path, img *out, size_t max_pixels, ldir_err *e);
int oiio_read_matrix(const char *path, const char *name, double m[16], ldir_err *e);
int oiio_probe(const char *path, img *out, ldir_err *e);

#ifdef __cplusplus
}
#endif

#endif
