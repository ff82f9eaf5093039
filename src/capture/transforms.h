/* transforms.h: NeRF / Blender / nerfstudio `transforms.json` as an import source (import.h;
 * docs/import.md), parsed with cJSON.
 *
 *     import_set s;
 *     if (transforms_read("in/transforms.json", &s, &e)) ...   // e: "in/transforms.json[:L:C]: ..."
 *     import_write(&s, "out/ds", &o, NULL, &e); import_set_free(&s);
 *
 * Fields (top level, each also accepted per frame, where it wins):
 *   camera_angle_x [camera_angle_y]  horizontal [vertical] fov in radians, or
 *   fl_x [fl_y] [cx cy]              focal lengths and principal point in pixels (pixel centres
 *                                    at i + 0.5: the principal point of a centred sensor is w/2)
 *   w h                              resolution; without them, the colour image's
 *   camera_model                     absent, PINHOLE, SIMPLE_PINHOLE, OPENCV, SIMPLE_RADIAL,
 *                                    RADIAL or FULL_OPENCV; k1 k2 k3 k4 p1 p2, if present, must be 0
 *   frames[i].file_path              colour, relative to the file's folder; PNG (sRGB) or EXR
 *                                    (linear); without an extension .png, then .exr is tried
 *   frames[i].depth_file_path        planar depth EXR (import.h)
 *   frames[i].transform_matrix       4x4 camera-to-world, rows, OpenGL camera axes (x right,
 *                                    y up, looking down -z); any world up axis
 * Other fields are ignored. Syntax errors give line and column; field errors name the field
 * ("frames[3].transform_matrix: ..."). Nothing is read but the JSON itself, except the colour
 * image's header when w and h are missing.
 */
#ifndef LDIR_TRANSFORMS_H
#define LDIR_TRANSFORMS_H

#include <stddef.h>

#include "capture/import.h"
#include "core/err.h"

#define TRANSFORMS_MAX_FILE ((size_t)64 << 20)

/* The resolution of a view whose w and h the JSON lacks (the colour image's, or a camera path's
 * default); ctx is transforms_parse's. 0 or an ldir_err code. */
typedef int (*transforms_probe_fn)(void *ctx, const import_set *s, const import_view *v, int *w,
                                   int *h, ldir_err *e);

/* Parse len bytes (need not end in NUL) as the transforms.json named what, paths relative to dir.
 * probe(ctx, ...) (NULL: w and h are required) supplies a missing resolution. flags
 * TRANSFORMS_CAMERAS: a camera path, file_path and depth_file_path are not needed (and not read).
 * On failure *s is empty. */
#define TRANSFORMS_CAMERAS 1
int transforms_parse(const char *text, size_t len, const char *what, const char *dir,
                     transforms_probe_fn probe, void *ctx, int flags, import_set *s, ldir_err *e);
/* Write n cameras (ldir camera axes, any world) as DIR/transforms.json: fl_x, fl_y, cx, cy, w, h
 * and camera_angle_x per frame, transform_matrix with OpenGL camera axes, file_path
 * "frame_NNNN" (the frame a renderer of the path would write). Atomic. */
int transforms_write_cams(const char *dir, const cam *cams, long n, ldir_err *e);
/* Read the file; the colour image's header is probed for a missing resolution. */
int transforms_read(const char *path, import_set *s, ldir_err *e);

#endif
