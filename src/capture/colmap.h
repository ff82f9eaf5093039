/* colmap.h: a COLMAP text model with depth maps as an import source (import.h; docs/import.md).
 *
 *     char model[DATASET_PATH_MAX];
 *     if (colmap_find_model("in", model, sizeof model)) ...     // in, in/sparse or in/sparse/0
 *     import_set s;
 *     if (colmap_read("in", &s, &e)) ...   // e: "in/sparse/images.txt:7: ..."
 *
 * SRC is COLMAP's dense workspace (or any folder laid out like it):
 *   cameras.txt, images.txt   the text model, in SRC, SRC/sparse or SRC/sparse/0
 *   images/NAME               colour (sRGB; linear if NAME is an EXR)
 *   stereo/depth_maps/NAME.geometric.bin   COLMAP's binary depth map (planar depth), or else
 *   depth/NAME.exr or depth/STEM.exr       a depth EXR (import.h)
 * cameras.txt: CAMERA_ID MODEL WIDTH HEIGHT PARAMS; models PINHOLE (fx fy cx cy), SIMPLE_PINHOLE
 * (f cx cy), and SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV whose distortion parameters are all 0.
 * images.txt: per image a line IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME (world-to-camera,
 * OpenCV camera axes, which are ldir's) and a line of 2D points (ignored; may be empty).
 * COLMAP's pixel centres are at i + 0.5 like ldir's: the intrinsics are taken as they are.
 */
#ifndef LDIR_COLMAP_H
#define LDIR_COLMAP_H

#include <stddef.h>

#include "capture/import.h"
#include "core/err.h"

/* A quaternion whose length is off 1 by more than this is not a rotation. */
#define COLMAP_QUAT_EPS 1e-3

/* 1 (model_dir = the folder holding cameras.txt and images.txt) or 0. */
int colmap_find_model(const char *dir, char *model_dir, size_t n);
/* Parse cameras.txt and images.txt held in memory (named by their paths cameras and images; not
 * NUL-terminated) into *s, with image files looked up under root. On failure *s is empty. */
int colmap_parse(const char *cam_text, size_t cam_len, const char *cameras, const char *img_text,
                 size_t img_len, const char *images, const char *root, import_set *s, ldir_err *e);
/* Find the model under dir, read it and pick each image's depth map (see above). */
int colmap_read(const char *dir, import_set *s, ldir_err *e);

/* Write n cameras (ldir camera axes = OpenCV's, any world) as a COLMAP text model in dir:
 * cameras.txt (one PINHOLE camera per distinct intrinsics), images.txt (image k + 1 named
 * frame_NNNN.png, an empty points line), points3D.txt (empty). Atomic per file. */
int colmap_write_cams(const char *dir, const cam *cams, long n, ldir_err *e);
/* The unit quaternion (w, x, y, z), w >= 0, of the rotation block of m (Shepperd's method). */
void colmap_quat_of(const m4 *m, double q[4]);

#endif
