/* meshmode.h: the `mesh` peer renderer: what today's depth-image renderers do instead of an LDI
 * (MPEG's reference view synthesizer warps every depth image as a triangle mesh). Each reference
 * view becomes a depth mesh drawn through OpenGL (OSMesa/llvmpipe, capture/glctx.h), z-buffered,
 * and the views are blended per pixel by view angle. docs/render-mesh.md has the details.
 *
 * Usage:
 *     meshmode *m;
 *     meshmode_opts mo = {0};                                // 0 = the defaults below
 *     if (meshmode_create(&m, &mo, &e)) ...                  // owns its own GL context
 *     warp_out f = {0};
 *     warp_out_init(&f, out.w, out.h, &e);                   // render/warp.h
 *     for each frame:
 *         const dataset_pixels *views[3] = {...};            // the proximal reference views
 *         const cam *cams[3] = {...};                        // their cameras (c->w, c->h = view size)
 *         const int ids[3] = {...};                          // their dataset view ids (cache keys)
 *         if (meshmode_render(m, views, cams, ids, 3, &out, &f, &e)) ...
 *         ... f.rgb, f.a, f.z (f.src is WARP_NONE everywhere: there are no LDI samples) ...
 *     warp_out_free(&f);
 *     meshmode_destroy(m);
 *
 * Ownership: meshmode_render only reads views and cams during the call. The mesh built from a
 * view (a GL vertex + index buffer) is cached under ids[i] across calls, so views that stay the same
 * for several frames are uploaded once: the same id must mean the same pixels and camera (a cached
 * entry whose camera or size differs from the one passed is rebuilt; the pixels are not compared).
 * ids == NULL disables the cache (every call rebuilds its meshes). At most MESHMODE_CACHE meshes
 * are kept (least recently used goes first). n is 0 .. MESHMODE_MAX_VIEWS.
 *
 * The mesh of one view (w x h pixels): one vertex per valid pixel at its centre (i + 0.5, j + 0.5)
 * unprojected with its depth (cam_unproject, double, stored as float world coordinates), coloured
 * with the pixel's rgb; two triangles per 2x2 pixel quad, (i,j) (i+1,j) (i,j+1) and (i+1,j) (i+1,j+1)
 * (i,j+1). A triangle is dropped when one of its corners is invalid or when its corners' depths in
 * that view differ by more than jump_rel times the nearest (dmax - dmin > jump_rel * dmin): a depth
 * jump, the silhouette of a nearer surface, is a hole, not a rubber sheet.
 *
 * Blending (per output pixel p): pass 1 draws each view's mesh alone into a z-buffered float target
 * (its colour and its output camera depth z_i(p)); then, on the CPU, z_min(p) = min over views, and
 * every view with z_i(p) <= z_min(p) * (1 + blend_rel) contributes with weight
 *     w_i = 1 / (1 - cos(theta_i) + MESHMODE_W_EPS),
 * theta_i = angle at the surface point P (output pixel ray at depth z_min) between the directions
 * to view i's camera centre and to the output camera's centre (w_i ~ 2 / theta^2: the nearest view
 * in angle dominates, the others fade in smoothly, no seams where the weights change). Output:
 * rgb = sum w_i rgb_i / sum w_i, z = sum w_i z_i / sum w_i (camera depth along the output optical
 * axis), a = 1; pixels no view covers: rgb 0, a 0, z 0. Row 0 at the top (camera.h conventions).
 *
 * Errors: LDIR_EUSAGE (NULL or inconsistent arguments: f not out->w x out->h, a view whose size is
 * not its camera's), LDIR_ERANGE (bad options, sizes beyond the GL limits), LDIR_ENOMEM, LDIR_EGL.
 */
#ifndef LDIR_MESHMODE_H
#define LDIR_MESHMODE_H

#include "data/dataset.h"
#include "core/camera.h"
#include "core/err.h"
#include "render/warp.h"

/* Relative depth jump that cuts a triangle (5%: a surface at 80 degrees of incidence changes depth
 * by about 1.4% per pixel at 296 px and 45 degrees fov; a rod 1 m in front of a wall at 3 m: 50%). */
#define MESHMODE_JUMP_REL 0.05
/* Views whose depth is within this fraction of the nearest one blend (the same surface seen twice:
 * different tessellations and scanner noise disagree by far less than 2%). */
#define MESHMODE_BLEND_REL 0.02
/* Keeps w_i finite for a view at the output camera: 1 - cos(0.5 degrees). */
#define MESHMODE_W_EPS 3.8077e-5
/* Meshes kept on the GPU between calls. */
#define MESHMODE_CACHE 8
/* Views one call may blend. */
#define MESHMODE_MAX_VIEWS 64

typedef struct meshmode_opts {
    double jump_rel;  /* 0 = MESHMODE_JUMP_REL; < 0 = never cut at depth jumps (for tests) */
    double blend_rel; /* 0 = MESHMODE_BLEND_REL; < 0 = only the nearest depth (exact ties) */
} meshmode_opts;

typedef struct meshmode_stats {
    int built;            /* meshes built (uploaded) during the last call */
    int cached;           /* meshes the last call found in the cache */
    size_t triangles;     /* triangles drawn by the last call */
    size_t covered;       /* output pixels with a = 1 */
    double ms_build, ms_draw, ms_blend; /* the last call's times */
} meshmode_stats;

typedef struct meshmode meshmode;

/* o may be NULL (defaults). Creates the GL context and programs. Process-wide side effect (glibc):
 * raises the heap trim threshold to 256 MiB (mallopt M_TRIM_THRESHOLD), because llvmpipe frees
 * megabytes per draw and re-faulting them made frames 3-8x slower (docs/render-mesh.md). */
int meshmode_create(meshmode **m, const meshmode_opts *o, ldir_err *e);
/* Render views[0..n-1] (cameras cams[i], cache keys ids[i] or ids NULL) into camera out; f must be
 * out->w x out->h (warp_out_init). n = 0 gives an empty frame. */
int meshmode_render(meshmode *m, const dataset_pixels *const *views, const cam *const *cams,
                    const int *ids, int n, const cam *out, warp_out *f, ldir_err *e);
/* Statistics of the last meshmode_render. */
const meshmode_stats *meshmode_last_stats(const meshmode *m);
void meshmode_destroy(meshmode *m);

#endif
