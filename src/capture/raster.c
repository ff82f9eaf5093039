/* raster.c: the virtual range scanner (raster.h). Two passes per view:
 *   1. visibility on the GPU (OSMesa/llvmpipe): each analytic primitive is drawn as its bounding
 *      box (all 12 triangles, no culling, so a camera inside still sees the far faces) whose
 *      fragment shader ray-casts the primitive in float and discards misses; meshes are drawn as
 *      triangles. Both write camera depth / far into gl_FragDepth (one linear z-buffer) and
 *      (primitive + 1, triangle) into an RG32UI target (shaders.h).
 *   2. geometry and shading on the CPU in double: for every covered pixel the ray through its
 *      centre is intersected again with the primitive (or the triangle's plane) the GPU chose
 *      (hit.h), which gives P, the normal and the depth exactly; then shade.h.
 * So accuracy does not depend on GPU float precision; the GPU only picks the nearest surface.
 * A pixel the float pass covers but the double pass misses (a grazing ray within ~1e-6 px of a
 * silhouette) is left empty (mask 0). */
#define GL_GLEXT_PROTOTYPES 1
#include "capture/raster.h"

#include <GL/gl.h>
#include <GL/glext.h>
#include <math.h>
#include <stdint.h>
#include <string.h>

#include "capture/glctx.h"
#include "capture/hit.h"
#include "capture/shade.h"
#include "capture/shaders.h"
#include "core/alloc.h"
#include "core/log.h"
#include "image/image.h"
#include "scene/mesh.h"

/* The far plane sits this factor beyond the farthest scene-bounds corner: margin for float. */
#define RASTER_FAR_MARGIN 1.05
/* Near plane (and the smallest accepted hit depth) as a fraction of far: with the linear depth
 * we write, it costs no depth precision; it only clips surfaces closer than it. */
#define RASTER_NEAR_FRAC 1e-6
/* Proxies are padded by this fraction of the primitive's extent so that a float ray cast at the
 * bound (a box face, a sphere's silhouette) is never cut off by the proxy's rasterisation. */
#define RASTER_PROXY_PAD 1e-3
static const float raster_default_grey[3] = {0.8f, 0.8f, 0.8f}; /* material -1 on an analytic prim */

typedef struct raster_mesh {
    mesh m;
    shade_mat *mats;  /* one per m.mats (colour, or its image texture) */
    GLuint vao, vbo, ebo;
} raster_mesh;

struct raster {
    glctx *gl;
    scene sc;              /* copy; prims and materials point at our own copies */
    shade_mat *smat;       /* per scene material */
    img *simg;             /* per scene material: its TEX_IMAGE image (px NULL if none) */
    raster_mesh *meshes;   /* per primitive; used for PRIM_MESH only */
    v3 lo, hi;             /* scene bounds */
    GLuint prog_prim, prog_mesh, cube_vao, cube_vbo;
    GLuint fbo, rb_id, rb_depth;
    int fw, fh;
    uint32_t *ids;
    size_t ids_cap;
    struct { GLint clip, zrow, off, scl, kind, a, b, radii, r, eye, right, down, fwd, intr, tmin,
             inv_far, id; } up;
    struct { GLint clip, zrow, off, scl, id, inv_far; } um;
};

static void raster_grow(v3 *lo, v3 *hi, v3 a, v3 b)
{
    *lo = v3_make(fmin(lo->x, a.x), fmin(lo->y, a.y), fmin(lo->z, a.z));
    *hi = v3_make(fmax(hi->x, b.x), fmax(hi->y, b.y), fmax(hi->z, b.z));
}

static int raster_check_prim(const scene *s, const scene_prim *p, ldir_err *e)
{
    const char *f = s->path[0] ? s->path : NULL;
    if (p->material < -1 || p->material >= s->nmaterials)
        return err_set(e, LDIR_ERANGE, f, p->line, "material index %d out of range", p->material);
    int ok = 1;
    switch (p->kind) {
    case PRIM_SPHERE: case PRIM_CAPSULE: case PRIM_CYLINDER: ok = p->radius > 0 && isfinite(p->radius); break;
    case PRIM_ELLIPSOID: ok = p->radii.x > 0 && p->radii.y > 0 && p->radii.z > 0; break;
    case PRIM_BOX: ok = p->b.x > p->a.x && p->b.y > p->a.y && p->b.z > p->a.z; break;
    case PRIM_MESH: break;
    default: return err_set(e, LDIR_ERANGE, f, p->line, "unknown primitive kind %d", p->kind);
    }
    if (!ok) return err_set(e, LDIR_EDEGENERATE, f, p->line, "degenerate primitive (size <= 0)");
    return 0;
}

static int raster_upload_mesh(raster_mesh *rm, ldir_err *e)
{
    size_t nb, ib;
    if (alloc_size3((size_t)rm->m.nverts, 3, sizeof(float), &nb) ||
        alloc_size3((size_t)rm->m.ntris, 3, sizeof(unsigned), &ib) || nb > (size_t)INT32_MAX ||
        ib > (size_t)INT32_MAX)
        return err_set(e, LDIR_ERANGE, NULL, 0, "mesh too large for one GL buffer");
    glGenVertexArrays(1, &rm->vao);
    glBindVertexArray(rm->vao);
    glGenBuffers(1, &rm->vbo);
    glBindBuffer(GL_ARRAY_BUFFER, rm->vbo);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)nb, rm->m.pos, GL_STATIC_DRAW);
    glGenBuffers(1, &rm->ebo);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, rm->ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)ib, rm->m.idx, GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, NULL);
    glBindVertexArray(0);
    return glctx_check("uploading a mesh", e);
}

static int raster_gl_setup(raster *r, ldir_err *e)
{
    if (glctx_program("raster primitives", shaders_vs, shaders_fs_prim, &r->prog_prim, e) ||
        glctx_program("raster meshes", shaders_vs, shaders_fs_mesh, &r->prog_mesh, e))
        return LDIR_EGL;
#define RASTER_UP(field, name) r->up.field = glGetUniformLocation(r->prog_prim, name)
    RASTER_UP(clip, "u_clip"); RASTER_UP(zrow, "u_zrow"); RASTER_UP(off, "u_off");
    RASTER_UP(scl, "u_scl"); RASTER_UP(kind, "u_kind"); RASTER_UP(a, "u_a"); RASTER_UP(b, "u_b");
    RASTER_UP(radii, "u_radii"); RASTER_UP(r, "u_r"); RASTER_UP(eye, "u_eye");
    RASTER_UP(right, "u_right"); RASTER_UP(down, "u_down"); RASTER_UP(fwd, "u_fwd");
    RASTER_UP(intr, "u_intr"); RASTER_UP(tmin, "u_tmin"); RASTER_UP(inv_far, "u_inv_far");
    RASTER_UP(id, "u_id");
#undef RASTER_UP
#define RASTER_UM(field, name) r->um.field = glGetUniformLocation(r->prog_mesh, name)
    RASTER_UM(clip, "u_clip"); RASTER_UM(zrow, "u_zrow"); RASTER_UM(off, "u_off");
    RASTER_UM(scl, "u_scl"); RASTER_UM(id, "u_id"); RASTER_UM(inv_far, "u_inv_far");
#undef RASTER_UM
    /* unit cube, 12 triangles */
    static const float cube[36 * 3] = {
        0,0,0, 1,0,0, 1,1,0,  0,0,0, 1,1,0, 0,1,0,   0,0,1, 1,1,1, 1,0,1,  0,0,1, 0,1,1, 1,1,1,
        0,0,0, 0,1,1, 0,0,1,  0,0,0, 0,1,0, 0,1,1,   1,0,0, 1,0,1, 1,1,1,  1,0,0, 1,1,1, 1,1,0,
        0,0,0, 0,0,1, 1,0,1,  0,0,0, 1,0,1, 1,0,0,   0,1,0, 1,1,1, 0,1,1,  0,1,0, 1,1,0, 1,1,1};
    glGenVertexArrays(1, &r->cube_vao);
    glBindVertexArray(r->cube_vao);
    glGenBuffers(1, &r->cube_vbo);
    glBindBuffer(GL_ARRAY_BUFFER, r->cube_vbo);
    glBufferData(GL_ARRAY_BUFFER, sizeof cube, cube, GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 0, NULL);
    glBindVertexArray(0);
    for (int k = 0; k < r->sc.nprims; k++)
        if (r->sc.prims[k].kind == PRIM_MESH && raster_upload_mesh(&r->meshes[k], e)) return e->code;
    return glctx_check("raster set-up", e);
}

int raster_create(raster **out, const scene *s, ldir_err *e)
{
    *out = NULL;
    if (s->nprims < 1 || s->nprims > SCENE_MAX_PRIMS || s->nmaterials < 0 ||
        s->nmaterials > SCENE_MAX_MATERIALS)
        return err_set(e, LDIR_ERANGE, s->path[0] ? s->path : NULL, 0,
                       "scene has %d primitives and %d materials", s->nprims, s->nmaterials);
    raster *r = ldir_calloc(1, sizeof *r);
    if (!r) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for the raster");
    int rc = 0;
    r->sc = *s;
    r->sc.prims = ldir_calloc((size_t)s->nprims, sizeof *r->sc.prims);
    r->sc.materials = ldir_calloc((size_t)(s->nmaterials ? s->nmaterials : 1), sizeof *r->sc.materials);
    r->smat = ldir_calloc((size_t)(s->nmaterials ? s->nmaterials : 1), sizeof *r->smat);
    r->simg = ldir_calloc((size_t)(s->nmaterials ? s->nmaterials : 1), sizeof *r->simg);
    r->meshes = ldir_calloc((size_t)s->nprims, sizeof *r->meshes);
    if (!r->sc.prims || !r->sc.materials || !r->smat || !r->simg || !r->meshes) {
        r->sc.nprims = 0;
        r->sc.nmaterials = 0;
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for the raster");
        goto fail;
    }
    memcpy(r->sc.prims, s->prims, (size_t)s->nprims * sizeof *s->prims);
    if (s->nmaterials) memcpy(r->sc.materials, s->materials, (size_t)s->nmaterials * sizeof *s->materials);
    for (int k = 0; k < s->nmaterials; k++) {
        const scene_material *sm = &s->materials[k];
        if (sm->tex == TEX_IMAGE && img_read(sm->tex_file, &r->simg[k], 0, e)) {
            rc = e ? e->code : LDIR_EIO;
            goto fail;
        }
        shade_mat_from_scene(&r->smat[k], sm, r->simg[k].px ? &r->simg[k] : NULL);
    }
    r->lo = v3_make(INFINITY, INFINITY, INFINITY);
    r->hi = v3_make(-INFINITY, -INFINITY, -INFINITY);
    for (int k = 0; k < s->nprims; k++) {
        const scene_prim *p = &s->prims[k];
        if ((rc = raster_check_prim(s, p, e))) goto fail;
        if (p->kind == PRIM_MESH) {
            raster_mesh *rm = &r->meshes[k];
            if ((rc = mesh_load(p, &rm->m, e))) { /* the scene's line first, then the mesh's own */
                err_prefix(e, s->path, p->line, "mesh");
                goto fail;
            }
            rm->mats = ldir_calloc((size_t)rm->m.nmats, sizeof *rm->mats);
            if (!rm->mats) {
                rc = err_set(e, LDIR_ENOMEM, p->file, 0, "out of memory for materials");
                goto fail;
            }
            for (int j = 0; j < rm->m.nmats; j++) {
                shade_mat *sm = &rm->mats[j];
                memcpy(sm->color, rm->m.mats[j].color, sizeof sm->color);
                if (rm->m.mats[j].tex.px) {
                    sm->tex = TEX_IMAGE;
                    sm->image = &rm->m.mats[j].tex;
                }
            }
            raster_grow(&r->lo, &r->hi, rm->m.bmin, rm->m.bmax);
        } else {
            v3 lo, hi;
            hit_bounds(p, &lo, &hi);
            raster_grow(&r->lo, &r->hi, lo, hi);
        }
    }
    if ((rc = glctx_create(&r->gl, e))) goto fail;
    if ((rc = raster_gl_setup(r, e))) goto fail;
    log_verbose("raster: %s", glctx_describe(r->gl));
    *out = r;
    return 0;
fail:
    raster_destroy(r);
    return rc ? rc : LDIR_EGL;
}

void raster_destroy(raster *r)
{
    if (!r) return;
    if (r->gl && glctx_make_current(r->gl, NULL) == 0) {
        for (int k = 0; k < r->sc.nprims; k++) {
            raster_mesh *rm = &r->meshes[k];
            if (rm->vbo) glDeleteBuffers(1, &rm->vbo);
            if (rm->ebo) glDeleteBuffers(1, &rm->ebo);
            if (rm->vao) glDeleteVertexArrays(1, &rm->vao);
        }
        if (r->cube_vbo) glDeleteBuffers(1, &r->cube_vbo);
        if (r->cube_vao) glDeleteVertexArrays(1, &r->cube_vao);
        if (r->fbo) glDeleteFramebuffers(1, &r->fbo);
        if (r->rb_id) glDeleteRenderbuffers(1, &r->rb_id);
        if (r->rb_depth) glDeleteRenderbuffers(1, &r->rb_depth);
        if (r->prog_prim) glDeleteProgram(r->prog_prim);
        if (r->prog_mesh) glDeleteProgram(r->prog_mesh);
    }
    glctx_destroy(r->gl);
    if (r->meshes)
        for (int k = 0; k < r->sc.nprims; k++) {
            mesh_free(&r->meshes[k].m);
            ldir_free(r->meshes[k].mats);
        }
    if (r->simg)
        for (int k = 0; k < r->sc.nmaterials; k++) img_free(&r->simg[k]);
    ldir_free(r->meshes);
    ldir_free(r->simg);
    ldir_free(r->smat);
    ldir_free(r->sc.prims);
    ldir_free(r->sc.materials);
    ldir_free(r->ids);
    ldir_free(r);
}

/* (Re)create the FBO when the camera's resolution changes: nothing is sized in advance. */
static int raster_fbo(raster *r, int w, int h, ldir_err *e)
{
    if (r->fbo && r->fw == w && r->fh == h) return 0;
    GLint maxrb = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &maxrb);
    if (w > maxrb || h > maxrb)
        return err_set(e, LDIR_ERANGE, NULL, 0, "%dx%d exceeds the GL renderbuffer limit %d", w, h, maxrb);
    size_t n;
    if (alloc_size3((size_t)w, (size_t)h, 2 * sizeof(uint32_t), &n))
        return err_set(e, LDIR_ERANGE, NULL, 0, "%dx%d id buffer too large", w, h);
    if (n > r->ids_cap) {
        uint32_t *ids = ldir_realloc(r->ids, n);
        if (!ids) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for a %dx%d id buffer", w, h);
        r->ids = ids;
        r->ids_cap = n;
    }
    if (!r->fbo) {
        glGenFramebuffers(1, &r->fbo);
        glGenRenderbuffers(1, &r->rb_id);
        glGenRenderbuffers(1, &r->rb_depth);
    }
    glBindRenderbuffer(GL_RENDERBUFFER, r->rb_id);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RG32UI, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, r->rb_depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, r->rb_id);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, r->rb_depth);
    GLenum st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE)
        return err_set(e, LDIR_EGL, NULL, 0, "framebuffer %dx%d incomplete (0x%04x)", w, h, (unsigned)st);
    r->fw = w;
    r->fh = h;
    return glctx_check("creating the framebuffer", e);
}

static void raster_upload_float_m4(GLint loc, const double m[4][4])
{
    float f[16];
    for (int i = 0; i < 4; i++)
        for (int j = 0; j < 4; j++) f[i * 4 + j] = (float)m[i][j];
    glUniformMatrix4fv(loc, 1, GL_TRUE, f); /* ours is row-major */
}

/* The visibility pass: ids[2 (j w + i)] = primitive + 1 (0: nothing), ids[... + 1] = triangle. */
static int raster_visibility(raster *r, const cam *c, double tmin, double far, ldir_err *e)
{
    int w = c->w, h = c->h;
    /* clip = (2fx/W xc + (2cx/W - 1) zc, 2fy/H yc + (2cy/H - 1) zc, A zc + B, zc): window x = u
     * and window y = v, so GL row k is image row k (row 0 on top) and readback needs no flip. */
    double n = tmin, fz = far;
    double A = (fz + n) / (fz - n), B = -2 * fz * n / (fz - n);
    m4 clip;
    const double(*W)[4] = c->w2c.m;
    for (int k = 0; k < 4; k++) {
        clip.m[0][k] = 2 * c->fx / w * W[0][k] + (2 * c->cx / w - 1) * W[2][k];
        clip.m[1][k] = 2 * c->fy / h * W[1][k] + (2 * c->cy / h - 1) * W[2][k];
        clip.m[2][k] = A * W[2][k];
        clip.m[3][k] = W[2][k];
    }
    clip.m[2][3] += B;
    v3 eye = cam_center(c);
    glBindFramebuffer(GL_FRAMEBUFFER, r->fbo);
    glViewport(0, 0, w, h);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDepthMask(GL_TRUE);
    glDisable(GL_CULL_FACE);
    glDisable(GL_BLEND);
    const GLuint zero[4] = {0, 0, 0, 0};
    const GLfloat one = 1.0f;
    glClearBufferuiv(GL_COLOR, 0, zero);
    glClearBufferfv(GL_DEPTH, 0, &one);

    glUseProgram(r->prog_prim);
    raster_upload_float_m4(r->up.clip, clip.m);
    glUniform4f(r->up.zrow, (float)W[2][0], (float)W[2][1], (float)W[2][2], (float)W[2][3]);
    glUniform3f(r->up.eye, (float)eye.x, (float)eye.y, (float)eye.z);
    glUniform3f(r->up.right, (float)W[0][0], (float)W[0][1], (float)W[0][2]);
    glUniform3f(r->up.down, (float)W[1][0], (float)W[1][1], (float)W[1][2]);
    glUniform3f(r->up.fwd, (float)W[2][0], (float)W[2][1], (float)W[2][2]);
    glUniform4f(r->up.intr, (float)c->fx, (float)c->fy, (float)c->cx, (float)c->cy);
    glUniform1f(r->up.tmin, (float)tmin);
    glUniform1f(r->up.inv_far, (float)(1.0 / far));
    glBindVertexArray(r->cube_vao);
    for (int k = 0; k < r->sc.nprims; k++) {
        const scene_prim *p = &r->sc.prims[k];
        if (p->kind == PRIM_MESH) continue;
        v3 lo, hi;
        hit_bounds(p, &lo, &hi);
        v3 ext = v3_sub(hi, lo);
        double pad = RASTER_PROXY_PAD * fmax(ext.x, fmax(ext.y, ext.z));
        lo = v3_sub(lo, v3_make(pad, pad, pad));
        ext = v3_add(ext, v3_make(2 * pad, 2 * pad, 2 * pad));
        glUniform3f(r->up.off, (float)lo.x, (float)lo.y, (float)lo.z);
        glUniform3f(r->up.scl, (float)ext.x, (float)ext.y, (float)ext.z);
        glUniform1i(r->up.kind, p->kind);
        glUniform3f(r->up.a, (float)p->a.x, (float)p->a.y, (float)p->a.z);
        glUniform3f(r->up.b, (float)p->b.x, (float)p->b.y, (float)p->b.z);
        glUniform3f(r->up.radii, (float)p->radii.x, (float)p->radii.y, (float)p->radii.z);
        glUniform1f(r->up.r, (float)p->radius);
        glUniform1ui(r->up.id, (GLuint)(k + 1));
        glDrawArrays(GL_TRIANGLES, 0, 36);
    }
    glUseProgram(r->prog_mesh);
    raster_upload_float_m4(r->um.clip, clip.m);
    glUniform4f(r->um.zrow, (float)W[2][0], (float)W[2][1], (float)W[2][2], (float)W[2][3]);
    glUniform3f(r->um.off, 0, 0, 0);
    glUniform3f(r->um.scl, 1, 1, 1);
    glUniform1f(r->um.inv_far, (float)(1.0 / far));
    for (int k = 0; k < r->sc.nprims; k++) {
        if (r->sc.prims[k].kind != PRIM_MESH) continue;
        raster_mesh *rm = &r->meshes[k];
        glUniform1ui(r->um.id, (GLuint)(k + 1));
        glBindVertexArray(rm->vao);
        glDrawElements(GL_TRIANGLES, (GLsizei)(3 * rm->m.ntris), GL_UNSIGNED_INT, NULL);
    }
    glBindVertexArray(0);
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RG_INTEGER, GL_UNSIGNED_INT, r->ids);
    return glctx_check("rendering the visibility pass", e);
}

static void raster_set_empty(gbuf *g, size_t px)
{
    memset(g->rgb + 3 * px, 0, 3 * sizeof(float));
    memset(g->pos + 3 * px, 0, 3 * sizeof(float));
    memset(g->nrm + 3 * px, 0, 3 * sizeof(float));
    g->depth[px] = 0;
    g->mask[px] = 0;
}

/* Exact surface of one mesh triangle along ray o + t d: 0 if none beyond tmin. */
static int raster_mesh_hit(const raster *r, const raster_mesh *rm, const scene_prim *p, uint32_t tri,
                           v3 o, v3 d, double tmin, double *t, v3 *n, float alb[3], v3 *pt)
{
    const mesh *m = &rm->m;
    if (tri >= (uint32_t)m->ntris) return 0;
    const unsigned *ix = m->idx + 3 * (size_t)tri;
    v3 vtx[3], nv[3];
    for (int c = 0; c < 3; c++) {
        const float *q = m->pos + 3 * (size_t)ix[c], *nn = m->nrm + 3 * (size_t)ix[c];
        vtx[c] = v3_make(q[0], q[1], q[2]);
        nv[c] = v3_make(nn[0], nn[1], nn[2]);
    }
    double bu, bv;
    if (!hit_triangle(vtx[0], vtx[1], vtx[2], o, d, t, &bu, &bv) || !(*t > tmin)) return 0;
    double bw = 1 - bu - bv;
    *pt = v3_add(o, v3_scale(d, *t));
    *n = v3_norm(v3_add(v3_add(v3_scale(nv[0], bw), v3_scale(nv[1], bu)), v3_scale(nv[2], bv)));
    if (v3_dot(*n, *n) == 0) /* degenerate vertex normals: the face's own */
        *n = v3_norm(v3_cross(v3_sub(vtx[1], vtx[0]), v3_sub(vtx[2], vtx[0])));
    double s = 0, tt = 0;
    if (m->has_uv) {
        const float *u0 = m->uv + 2 * (size_t)ix[0], *u1 = m->uv + 2 * (size_t)ix[1],
                    *u2 = m->uv + 2 * (size_t)ix[2];
        s = bw * u0[0] + bu * u1[0] + bv * u2[0];
        tt = 1.0 - (bw * u0[1] + bu * u1[1] + bv * u2[1]); /* UV v is up, image t is down */
    }
    const shade_mat *sm;
    if (p->material >= 0) sm = &r->smat[p->material];
    else sm = &rm->mats[m->tri_mat[tri] >= 0 && m->tri_mat[tri] < m->nmats ? m->tri_mat[tri] : 0];
    shade_albedo(sm, *pt, *n, s, tt, alb);
    return 1;
}

int raster_render(raster *r, const cam *c, gbuf *g, ldir_err *e)
{
    if (g->w != c->w || g->h != c->h || !g->rgb)
        return err_set(e, LDIR_ERANGE, NULL, 0, "G-buffer is %dx%d but the camera is %dx%d", g->w,
                       g->h, c->w, c->h);
    size_t npx = (size_t)c->w * (size_t)c->h;
    /* far: the farthest corner of the scene bounds in camera depth */
    double far = -INFINITY;
    for (int k = 0; k < 8; k++) {
        v3 q = v3_make(k & 1 ? r->hi.x : r->lo.x, k & 2 ? r->hi.y : r->lo.y, k & 4 ? r->hi.z : r->lo.z);
        far = fmax(far, m4_mul_point(c->w2c, q).z);
    }
    if (!(far > 0) || !isfinite(far)) { /* the whole scene is behind the camera */
        for (size_t px = 0; px < npx; px++) raster_set_empty(g, px);
        return 0;
    }
    far *= RASTER_FAR_MARGIN;
    double tmin = far * RASTER_NEAR_FRAC;
    int rc;
    if ((rc = glctx_make_current(r->gl, e)) || (rc = raster_fbo(r, c->w, c->h, e)) ||
        (rc = raster_visibility(r, c, tmin, far, e)))
        return rc;
    v3 eye = cam_center(c);
    const double(*W)[4] = c->w2c.m;
    v3 right = v3_make(W[0][0], W[0][1], W[0][2]), down = v3_make(W[1][0], W[1][1], W[1][2]),
       fwd = v3_make(W[2][0], W[2][1], W[2][2]);
    for (int j = 0; j < c->h; j++) {
        double yn = (j + 0.5 - c->cy) / c->fy;
        for (int i = 0; i < c->w; i++) {
            size_t px = (size_t)j * (size_t)c->w + (size_t)i;
            uint32_t id = r->ids[2 * px];
            if (id == 0 || id > (uint32_t)r->sc.nprims) {
                raster_set_empty(g, px);
                continue;
            }
            const scene_prim *p = &r->sc.prims[id - 1];
            double xn = (i + 0.5 - c->cx) / c->fx;
            /* camera-space direction (xn, yn, 1): the ray parameter is the camera depth */
            v3 d = v3_add(v3_add(v3_scale(right, xn), v3_scale(down, yn)), fwd);
            double t;
            v3 n, pt;
            float alb[3];
            if (p->kind == PRIM_MESH) {
                if (!raster_mesh_hit(r, &r->meshes[id - 1], p, r->ids[2 * px + 1], eye, d, tmin, &t,
                                     &n, alb, &pt)) {
                    raster_set_empty(g, px);
                    continue;
                }
            } else {
                hit h;
                if (!hit_prim(p, eye, d, tmin, &h)) {
                    raster_set_empty(g, px);
                    continue;
                }
                t = h.t;
                n = h.n;
                pt = v3_add(eye, v3_scale(d, t));
                double s = 0, tt = 0;
                if (p->material >= 0) {
                    const shade_mat *sm = &r->smat[p->material];
                    if (sm->tex == TEX_IMAGE) hit_texcoord(p, pt, n, &s, &tt);
                    shade_albedo(sm, pt, n, s, tt, alb);
                } else {
                    memcpy(alb, raster_default_grey, sizeof alb);
                }
            }
            shade_light(&r->sc, alb, n, g->rgb + 3 * px);
            float *gp = g->pos + 3 * px, *gn = g->nrm + 3 * px;
            gp[0] = (float)pt.x; gp[1] = (float)pt.y; gp[2] = (float)pt.z;
            gn[0] = (float)n.x; gn[1] = (float)n.y; gn[2] = (float)n.z;
            g->depth[px] = (float)t;
            g->mask[px] = 1;
        }
    }
    return 0;
}
