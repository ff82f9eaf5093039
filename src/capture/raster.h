/* raster.h: the scene rasterised with OSMesa into a G-buffer: what a range scanner delivers per
 * pixel (colour, validity, exact 3D point) plus the analytic normal (test-only output). Used by
 * capture (the virtual scanner), truth (ground truth) and later the `mesh` render mode.
 *
 *     raster *r; gbuf g = {0};
 *     if (raster_create(&r, &scene, &e)) ...          // loads meshes/textures, compiles shaders
 *     if (gbuf_alloc(&g, c.w, c.h, &e)) ...
 *     for each camera c: raster_render(r, &c, &g, &e); // g.w, g.h must equal c.w, c.h
 *     gbuf_free(&g); raster_destroy(r);
 *
 * Layout: row 0 at the top, pixel (i, j) at index j * w + i; every value is for the ray through
 * the pixel centre (i + 0.5, j + 0.5) (docs/conventions.md). Where mask is 0 (no surface) rgb,
 * pos, nrm and depth are 0.
 * Shading (one concern, shared by capture and truth so they agree): Lambertian with one white
 * directional light fixed in the world: albedo * (ambient + (1 - ambient) * max(0, n . l)); without
 * `light`, the unlit albedo. Textures as docs/scene-format.md describes (capture/shade.h has the
 * exact rules, capture/hit.h the image projections of the analytic primitives).
 *
 * How (raster.c): the GPU (OSMesa, capture/glctx.h) only decides visibility: analytic primitives
 * are ray-cast in float in the fragment shader over their bounding box, meshes rasterised, one
 * linear z-buffer, and an id buffer (primitive, triangle) is read back. The CPU then intersects
 * each pixel-centre ray with that primitive or triangle in double (capture/hit.h) and shades the
 * exact point, so P, Z and the normal do not depend on GPU precision: they are exact up to their
 * float storage. A grazing ray the float pass hits and the double pass
 * misses (within ~1e-6 px of a silhouette) is left empty. The raster copies the scene (the
 * caller may free it after raster_create); the GL context and the id buffer are per raster and
 * resized lazily to each camera's resolution. Meshes: scene/mesh.h.
 */
#ifndef LDIR_RASTER_H
#define LDIR_RASTER_H

#include "core/camera.h"
#include "core/err.h"
#include "scene/scene.h"

typedef struct gbuf {
    int w, h;
    float *rgb;          /* 3 per pixel, shaded colour in [0, 1] */
    float *pos;          /* 3 per pixel, world position of the surface hit */
    float *nrm;          /* 3 per pixel, world unit normal (analytic / interpolated) */
    float *depth;        /* camera-space depth along the optical axis, metres */
    unsigned char *mask; /* 1 = surface, 0 = background */
} gbuf;

int gbuf_alloc(gbuf *g, int w, int h, ldir_err *e);
void gbuf_free(gbuf *g);

typedef struct raster raster;

int raster_create(raster **out, const scene *s, ldir_err *e);
int raster_render(raster *r, const cam *c, gbuf *g, ldir_err *e);
void raster_destroy(raster *r);

#endif
