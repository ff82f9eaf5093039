/* camera.h: the pinhole camera every stage shares (docs/conventions.md).
 *
 * World: Y up, turntable axis x = z = 0, azimuth 0 on +Z growing toward +X.
 * Camera space (computer-vision convention): x right, y down, z forward along the optical axis.
 * Image: continuous coordinates (u, v) with (0, 0) the top-left corner of the image; pixel (i, j)
 * (column i, row j, row 0 at the top) has its centre at (i + 0.5, j + 0.5).
 *     u = fx * xc / zc + cx,   v = fy * yc / zc + cy,   depth = zc (metres, > 0 in front)
 * fov is horizontal: fx = (w / 2) / tan(fov / 2); square pixels (fy = fx); principal point at the
 * image centre (cx = w / 2, cy = h / 2).
 */
#ifndef LDIR_CAMERA_H
#define LDIR_CAMERA_H

#include "core/err.h"
#include "core/vmath.h"

typedef struct cam {
    int w, h;               /* resolution in pixels */
    double fx, fy, cx, cy;  /* intrinsics in pixels */
    m4 w2c;                 /* world -> camera, rigid */
    m4 c2w;                 /* camera -> world, rigid */
} cam;

/* A camera limit that no scene or path may exceed (also the parsers' bound on `res`). */
#define CAM_MAX_RES 16384
/* ...and its pixel count: 2^26 (8192 x 8192, or 16384 x 4096). Why, docs/scene-format.md: the
 * capture reads its id buffer back in one glReadPixels of 8 bytes a pixel, and OSMesa crashes on
 * a read of 2 GiB (2^28 pixels) or more; a capture view also holds 61 bytes a pixel or more in
 * the G-buffer, the ids, OSMesa's buffers and the EXR writer's (6 GB here, 24 GB at 2^28); and
 * img_read's default budget, which eval and the bench read frames with, is 2^26 pixels too. */
#define CAM_MAX_PIXELS (1L << 26)
/* 1 if a w x h image (each side in 1..CAM_MAX_RES) is within CAM_MAX_PIXELS. */
#define CAM_PIXELS_OK(w, h) ((long)(w) * (long)(h) <= CAM_MAX_PIXELS)
/* The narrowest horizontal fov, degrees: fx = (w/2) / tan(fov/2) stays within float's range
 * (the capture's shaders) at any width (fov 1e-300 gave an infinite focal length). */
#define CAM_MIN_FOV_DEG 1e-3
/* Looking within this angle of straight up or down has no defined image "up": an error. */
#define CAM_MIN_UP_ANGLE_DEG 1e-3

/* Camera at eye looking at target with world +Y as up. Fails (LDIR_EDEGENERATE) if eye == target
 * or the view direction is within CAM_MIN_UP_ANGLE_DEG of vertical; LDIR_ERANGE for a bad fov/res. */
int cam_look_at(cam *c, v3 eye, v3 target, double fov_h_deg, int w, int h, ldir_err *e);
/* Turntable camera: at (R sin a, H, R cos a) looking at (0, H, 0). */
int cam_turntable(cam *c, double radius, double height, double azimuth_deg, double fov_h_deg,
                  int w, int h, ldir_err *e);
/* Set the intrinsics from a horizontal fov (degrees) and resolution. */
void cam_set_fov(cam *c, double fov_h_deg, int w, int h);
/* Set w2c and derive c2w. */
void cam_set_pose(cam *c, m4 w2c);

/* World point -> (u, v, depth). Returns depth; u, v are meaningful only when depth > 0. */
double cam_project(const cam *c, v3 pw, double *u, double *v);
/* (u, v, depth) -> world point. */
v3 cam_unproject(const cam *c, double u, double v, double depth);
v3 cam_center(const cam *c);
/* Unit world-space direction of the ray through image point (u, v). */
v3 cam_ray_dir(const cam *c, double u, double v);
/* 4x4 K*w2c with rows (fx r0 + cx r2, fy r1 + cy r2, r2, 0 0 0 1): maps (X,Y,Z,1) to
 * (u*d, v*d, d, 1). */
m4 cam_proj_matrix(const cam *c);
/* 1 when b's pixel centres are a's shifted by whole pixels, up to rounding: the same centre of
 * projection (within CAM_GRID_REL of the larger distance from the origin, at least 1 m), the same
 * rotation (each entry within CAM_GRID_REL), the same focal lengths (relative CAM_GRID_REL), and
 * principal points that differ by whole pixels (within CAM_GRID_PX). Then every ray through a
 * pixel centre of one is a ray through a pixel centre of the other: an image of a is b's image
 * windowed, nothing to resample (a frame at a captured view; an LDI camera with a guard band). */
#define CAM_GRID_REL 1e-9
#define CAM_GRID_PX 1e-6
int cam_same_grid(const cam *a, const cam *b);
/* Horizontal and vertical fov in degrees derived from the intrinsics. */
double cam_fov_h_deg(const cam *c);
double cam_fov_v_deg(const cam *c);
/* The OpenEXR standard attributes of a frame made by camera c (docs/conventions.md), row-major
 * for row vectors as OpenEXR stores them (p' = p M, Imath's order):
 *   worldToCamera: world -> OpenEXR camera space (x right, y UP, z forward: ldir's y negated);
 *   worldToNDC:    world -> (x, y, ., w) with x / w = u / c->w and y / w = v / c->h, the
 *                  image's normalised coordinates ((0, 0) its top-left corner, (1, 1) bottom-right).
 * m[4 r + col] is row r, column col. */
void cam_exr_matrices(const cam *c, double world_to_camera[16], double world_to_ndc[16]);

#endif
