/* truth.h: ground truth: the scene itself rendered along a camera path with the same raster and
 * shading as the scanner (raster.h), so a truth frame from a view's own camera equals that view.
 *
 *     truth_opts o = {0};                 // 0 = every frame at the path's resolution
 *     long n; if (truth_run("scenes/bear.scene", "paths/orbit.path", "out/t/f.####.exr", &o, &n, &e)) ...
 * Output frames: channels R, G, B, A (coverage), Z (camera depth, 0 where A = 0), and in .exr also
 * P.X, P.Y, P.Z (world position of the surface, 0 where A = 0; completeness, eval/complete.h);
 * .exr (float, linear) or .png (sRGB R G B, alpha = coverage; o.exr.png_bits) by the pattern's
 * extension; the pattern's placeholder becomes the frame number (frames_name); writes are atomic
 * and missing folders are created.
 * For tests and other modules: truth_image fills an image from a rendered G-buffer.
 */
#ifndef LDIR_TRUTH_H
#define LDIR_TRUTH_H

#include <signal.h>

#include "capture/raster.h"
#include "core/err.h"
#include "core/frames.h"
#include "image/image.h"

typedef struct truth_opts {
    const frame_list *frames;      /* NULL: every frame of the path; else these (ascending) */
    int w, h;                      /* > 0: override the path's resolution (path_camera rules) */
    img_write_opts exr;
    volatile sig_atomic_t *cancel; /* if set and non-zero: stop with LDIR_EINTERRUPTED */
} truth_opts;

/* Frame image (R G B A Z) from a G-buffer; allocates *out (img_free). */
int truth_image(const gbuf *g, img *out, ldir_err *e);
/* The same with P.X P.Y P.Z after Z (8 channels): what truth_run writes to .exr. */
int truth_image_world(const gbuf *g, img *out, ldir_err *e);
/* Render frames of path_file into pattern; *nframes = frames written. */
int truth_run(const char *scene_file, const char *path_file, const char *pattern,
              const truth_opts *o, long *nframes, ldir_err *e);

#endif
