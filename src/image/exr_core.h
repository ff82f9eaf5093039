/* exr_core.h: plain EXR files read and written with OpenEXRCore (OpenEXR's C API), the path every
 * .exr of ldir takes so that a command need not load OpenImageIO (img_io.c, img_load.c).
 *
 * Written: one scanline part, the image's channels in the file's (sorted) channel list, 32-bit
 * float, or 16-bit half for R, G, B, A with half_color; ZIP (16 lines a chunk), none or PIZ; the
 * attributes OpenImageIO's EXR writer puts in such a file (capDate "YYYY:MM:DD HH:MM:SS" local
 * time, the required ones with their defaults) plus worldToCamera and worldToNDC (m44f) when
 * given. The pixels are those OpenImageIO writes for the same image, bit for bit
 * (tests/unit/test_exr_core.c), and OpenImageIO reads the file back as its own.
 *
 * Read: a single-part flat scanline or one-level tiled file whose channels are all half or float
 * and unsubsampled, any compression OpenEXRCore decodes. Channels come back in the order
 * OpenImageIO presents them (exrc_channel_order), half converted to float exactly. Anything else
 * that is an EXR (multi-part, deep, mipmapped, integer or subsampled channels, luminance-chroma,
 * a channel name longer than IMG_CHNAME - 1) is EXRC_OTHER: the caller hands it to OpenImageIO.
 * A file that is not an EXR at all, or a malformed one, is refused here: "FILE: cannot read as
 * openexr: ..." (LDIR_EFORMAT); sizes are checked before anything is allocated (the header walk
 * exr_header_sane, then the data window against max_pixels). */
#ifndef LDIR_IMAGE_EXR_CORE_H
#define LDIR_IMAGE_EXR_CORE_H

#include <openexr.h>
#include <stdio.h>

#include "image/image.h"

#ifdef __cplusplus
extern "C" {
#endif

/* OpenEXRCore's error handler for every context ldir opens (exr_read.c, exr_write.c,
 * render/deepexr.c): the library's last message on this thread goes to exrc_why(), "" if none.
 * OpenEXRCore calls the handler with the context locked, so it asks the context for nothing
 * (exr_get_user_data would wait on that lock for ever). */
void exrc_on_error(exr_const_context_t ctxt, exr_result_t code, const char *msg);
#define EXRC_WHY_BYTES 256
char *exrc_why(void); /* this thread's message buffer (EXRC_WHY_BYTES); clear with exrc_why()[0] = 0 */

/* Not an error: the file is an EXR this path does not read; ask OpenImageIO (oiio.h). */
#define EXRC_OTHER (-1)
/* No side of an image read is longer (no camera of ldir is wider: camera.h CAM_MAX_RES). */
#define EXRC_MAX_SIDE 16384

/* The image.h contracts, for .exr paths only. exrc_write handles every image img_write accepts;
 * the readers return EXRC_OTHER (out zeroed, e untouched) for files they leave to OpenImageIO. */
int exrc_write(const char *path, const img *im, const img_write_opts *opts, ldir_err *e);
int exrc_read(const char *path, img *out, size_t max_pixels, ldir_err *e);
int exrc_probe(const char *path, img *out, ldir_err *e);
int exrc_read_matrix(const char *path, const char *name, double m[16], ldir_err *e);

/* The walk of an EXR header's attributes before any EXR library sees the file (f at any
 * position; rewound): refuses an attribute larger than what is left of the file and a dataWindow
 * with a side above EXRC_MAX_SIDE or more than max_pixels pixels (0: no pixel limit). A file that
 * does not start with the EXR magic number passes (the reader decides). Shared with oiio.cpp. */
int exr_header_sane(const char *path, FILE *f, size_t max_pixels, ldir_err *e);

/* The order OpenImageIO presents n EXR channels in (its exrinput.cpp): grouped by layer (the name
 * up to its last '.'), within a layer R, G, B, then Y, A, Z and the other reserved names (X, Y, Z
 * right after B in a layer that has X and Y or Z), the rest by name. order[k] = index into names
 * of the k-th channel presented. */
void exrc_channel_order(const char *const *names, int n, int *order);

#ifdef __cplusplus
}
#endif

#endif
