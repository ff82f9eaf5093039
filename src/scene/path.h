/* path.h: camera paths, as `paths/NAME.path` describes them (docs/path-format.md).
 *
 *     campath p; ldir_err e = {0};
 *     if (path_load("paths/orbit.path", &p, &e)) { fprintf(stderr, "%s\n", e.msg); ... }
 *     for (long k = 0; k < p.nframes; k++) { cam c; path_camera(&p, k, 0, 0, &c, &e); ... }
 *     path_free(&p);
 * Frame k is the k-th camera over all segments (orbit, line, spline). Every frame's camera is
 * validated at load (no camera looks straight up or down or at its own position, fov in (0, 180)),
 * so path_camera only fails for k out of range or a bad override resolution.
 * A failed load leaves nothing allocated; the campath owns `frames` until path_free.
 */
#ifndef LDIR_PATH_H
#define LDIR_PATH_H

#include "core/camera.h"
#include "core/err.h"

#define PATH_MAX_FRAMES 1000000L

typedef struct path_frame {
    v3 eye, look;
    double fov;        /* horizontal, degrees */
    int segment;       /* index of the segment it came from (0-based, file order) */
    int line;          /* line of that segment's directive in the path file */
} path_frame;

typedef struct campath {
    char path[1024];
    int w, h;          /* `res W H` */
    int res_line;      /* its line, for messages about sizes derived from it */
    double fov;        /* header `fov DEG` */
    int nsegments;
    long nframes;
    path_frame *frames; /* expanded at load: cheap (a few doubles per frame) */
    cam *cams;          /* path_from_cams: frame k is cams[k] as given (frames is NULL) */
} campath;

int path_load(const char *file, campath *p, ldir_err *e);
int path_parse(const char *file, const char *text, size_t len, campath *p, ldir_err *e);
/* Camera of frame k at the path's resolution, or at w x h if both are > 0 (same horizontal fov);
 * if only w (or only h) is > 0 the other follows the path's aspect ratio (rounded, >= 1). */
int path_camera(const campath *p, long k, int w, int h, cam *c, ldir_err *e);
void path_free(campath *p);
/* A path of n given cameras (copied; any pose, intrinsics and resolution: cameras from other
 * tools, capture/srcpath.h). w, h and fov are camera 0's; path_camera scales a camera's
 * intrinsics to an override resolution. name names the path in messages. */
int path_from_cams(const char *name, const cam *cams, long n, campath *p, ldir_err *e);

#endif
