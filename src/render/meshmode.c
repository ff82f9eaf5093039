/* meshmode.c: the `mesh` peer renderer (meshmode.h): reference depth images drawn as triangle
 * meshes on the GPU (OSMesa/llvmpipe), one z-buffered pass per view read back into a float layer,
 * then a per-pixel view-angle blend on the CPU. Not a thesis algorithm: the baseline the LDI is
 * compared with (what MPEG's reference view synthesizer does with depth images). */
#define GL_GLEXT_PROTOTYPES 1
#include "render/meshmode.h"

#include <GL/gl.h>
#include <GL/glext.h>
#include <math.h>
#include <stdint.h>
#include <string.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif

#include "capture/glctx.h"
#include "core/alloc.h"
#include "core/log.h"

/* The far plane sits this factor beyond the farthest corner of a mesh's bounds (float margin). */
#define MESHMODE_FAR_MARGIN 1.05
/* Near plane as a fraction of far: the depth we write is linear, so this costs no precision;
 * it only clips geometry closer than it. */
#define MESHMODE_NEAR_FRAC 1e-6
/* Floats per vertex: world x, y, z, then r, g, b. */
#define MESHMODE_VFLOATS 6
/* Floats per pixel of a read-back layer: r, g, b, output camera depth (0 = nothing drawn). */
#define MESHMODE_LFLOATS 4
/* glibc heap trim threshold meshmode_create sets (meshmode.h): llvmpipe mallocs megabytes per draw
 * call and frees them; with the default threshold (128 KiB, adapting) glibc gives the top of the
 * heap back to the kernel after each draw and the next draw faults every page in again, which
 * then dominates the frame time (docs/decisions.md). */
#define MESHMODE_TRIM_BYTES (256 << 20)

static const char meshmode_vs[] =
    "#version 330 core\n"
    "layout(location = 0) in vec3 a_pos;\n"
    "layout(location = 1) in vec3 a_col;\n"
    "uniform mat4 u_clip;\n"
    "uniform vec4 u_zrow;\n"
    "out float v_depth;\n"
    "out vec3 v_col;\n"
    "void main() {\n"
    "    v_depth = dot(u_zrow.xyz, a_pos) + u_zrow.w;\n"
    "    v_col = a_col;\n"
    "    gl_Position = u_clip * vec4(a_pos, 1.0);\n"
    "}\n";

/* Camera depth is affine in world position, so GL's perspective-correct interpolation of v_depth
 * over a (planar) triangle gives the exact depth of the triangle's point on the pixel's ray. */
static const char meshmode_fs[] =
    "#version 330 core\n"
    "in float v_depth;\n"
    "in vec3 v_col;\n"
    "uniform float u_inv_far;\n"
    "layout(location = 0) out vec4 o_col;\n"
    "void main() {\n"
    "    o_col = vec4(v_col, v_depth);\n"
    "    gl_FragDepth = clamp(v_depth * u_inv_far, 0.0, 1.0);\n"
    "}\n";

typedef struct meshmode_mesh {
    int id;               /* cache key; -1 = empty slot */
    unsigned long used;   /* LRU clock */
    cam c;                /* the camera it was built with (a changed camera rebuilds) */
    GLuint vao, vbo, ebo;
    size_t nidx;          /* indices (3 per triangle) */
    v3 lo, hi;            /* world bounds of the valid vertices (lo > hi: none) */
} meshmode_mesh;

struct meshmode {
    meshmode_opts o;      /* resolved */
    glctx *gl;
    GLuint prog;
    GLint u_clip, u_zrow, u_inv_far;
    GLuint fbo, rb_col, rb_depth;
    int fw, fh;
    meshmode_mesh cache[MESHMODE_CACHE];
    meshmode_mesh scratch; /* the uncached mesh when ids == NULL */
    unsigned long clock;
    float *vtx;           /* CPU staging of one view's vertices */
    uint32_t *idx;        /* and indices */
    size_t vtx_cap, idx_cap;
    float *layers;        /* n read-back layers of fw * fh * MESHMODE_LFLOATS */
    size_t layers_cap;
    meshmode_stats st;
};

static int meshmode_resolve(const meshmode_opts *in, meshmode_opts *o, ldir_err *e)
{
    meshmode_opts d = {0};
    if (in) d = *in;
    if (!isfinite(d.jump_rel) || !isfinite(d.blend_rel))
        return err_set(e, LDIR_ERANGE, NULL, 0, "mesh mode: jump_rel and blend_rel must be finite");
    if (d.jump_rel == 0) d.jump_rel = MESHMODE_JUMP_REL;
    if (d.blend_rel == 0) d.blend_rel = MESHMODE_BLEND_REL;
    if (d.jump_rel < 0) d.jump_rel = INFINITY;
    if (d.blend_rel < 0) d.blend_rel = 0;
    *o = d;
    return 0;
}

int meshmode_create(meshmode **out, const meshmode_opts *o, ldir_err *e)
{
    if (!out) return err_set(e, LDIR_EUSAGE, NULL, 0, "meshmode_create: NULL output");
    *out = NULL;
    meshmode *m = ldir_calloc(1, sizeof *m);
    if (!m) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for the mesh renderer");
    int rc;
    for (int k = 0; k < MESHMODE_CACHE; k++) m->cache[k].id = -1;
    m->scratch.id = -1;
#ifdef __GLIBC__
    mallopt(M_TRIM_THRESHOLD, MESHMODE_TRIM_BYTES);
#endif
    if ((rc = meshmode_resolve(o, &m->o, e))) goto fail;
    if ((rc = glctx_create(&m->gl, e))) goto fail;
    if ((rc = glctx_program("mesh mode", meshmode_vs, meshmode_fs, &m->prog, e))) goto fail;
    m->u_clip = glGetUniformLocation(m->prog, "u_clip");
    m->u_zrow = glGetUniformLocation(m->prog, "u_zrow");
    m->u_inv_far = glGetUniformLocation(m->prog, "u_inv_far");
    log_verbose("mesh mode: %s", glctx_describe(m->gl));
    *out = m;
    return 0;
fail:
    meshmode_destroy(m);
    return rc;
}

static void meshmode_mesh_release(meshmode_mesh *me)
{
    if (me->vbo) glDeleteBuffers(1, &me->vbo);
    if (me->ebo) glDeleteBuffers(1, &me->ebo);
    if (me->vao) glDeleteVertexArrays(1, &me->vao);
    memset(me, 0, sizeof *me);
    me->id = -1;
}

void meshmode_destroy(meshmode *m)
{
    if (!m) return;
    if (m->gl && glctx_make_current(m->gl, NULL) == 0) {
        for (int k = 0; k < MESHMODE_CACHE; k++) meshmode_mesh_release(&m->cache[k]);
        meshmode_mesh_release(&m->scratch);
        if (m->fbo) glDeleteFramebuffers(1, &m->fbo);
        if (m->rb_col) glDeleteRenderbuffers(1, &m->rb_col);
        if (m->rb_depth) glDeleteRenderbuffers(1, &m->rb_depth);
        if (m->prog) glDeleteProgram(m->prog);
    }
    glctx_destroy(m->gl);
    ldir_free(m->vtx);
    ldir_free(m->idx);
    ldir_free(m->layers);
    ldir_free(m);
}

const meshmode_stats *meshmode_last_stats(const meshmode *m) { return &m->st; }

/* Grow a staging buffer to at least n bytes (its first size is the first request's). */
static int meshmode_reserve(void **p, size_t *cap, size_t n, ldir_err *e)
{
    if (ldir_grow(p, cap, n, 1, n))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for %zu bytes of mesh data", n);
    return 0;
}

/* The triangle (a, b, c) of pixel indices is kept when all corners are valid and their depths
 * differ by at most jump_rel times the nearest (meshmode.h). */
static int meshmode_keep(const dataset_pixels *px, double jump_rel, size_t a, size_t b, size_t c)
{
    if (!px->valid[a] || !px->valid[b] || !px->valid[c]) return 0;
    double da = px->depth[a], db = px->depth[b], dc = px->depth[c];
    double lo = fmin(da, fmin(db, dc)), hi = fmax(da, fmax(db, dc));
    return hi - lo <= jump_rel * lo;
}

/* Build the mesh of one view (meshmode.h: vertices at pixel centres, two triangles per quad). */
static int meshmode_build(meshmode *m, meshmode_mesh *me, const dataset_pixels *px, const cam *c,
                          ldir_err *e)
{
    int w = px->w, h = px->h;
    size_t npx = (size_t)w * (size_t)h, vb, ib;
    if (alloc_size3(npx, MESHMODE_VFLOATS, sizeof(float), &vb) ||
        alloc_size3(npx, 6, sizeof(uint32_t), &ib) || vb > (size_t)INT32_MAX ||
        ib > (size_t)INT32_MAX)
        return err_set(e, LDIR_ERANGE, NULL, 0, "mesh mode: a %dx%d view is too large for one GL buffer",
                       w, h);
    int rc;
    if ((rc = meshmode_reserve((void **)&m->vtx, &m->vtx_cap, vb, e)) ||
        (rc = meshmode_reserve((void **)&m->idx, &m->idx_cap, ib, e)))
        return rc;
    v3 lo = v3_make(INFINITY, INFINITY, INFINITY), hi = v3_make(-INFINITY, -INFINITY, -INFINITY);
    for (int j = 0; j < h; j++)
        for (int i = 0; i < w; i++) {
            size_t p = (size_t)j * (size_t)w + (size_t)i;
            float *v = m->vtx + MESHMODE_VFLOATS * p;
            if (!px->valid[p]) {
                memset(v, 0, MESHMODE_VFLOATS * sizeof *v);
                continue;
            }
            double d = px->depth[p];
            if (!(d > 0) || !isfinite(d))
                return err_set(e, LDIR_ERANGE, NULL, 0,
                               "mesh mode: pixel (%d, %d) is valid but its depth %g is not > 0", i, j, d);
            /* eq. 3.4's C_i^-1 for one pixel centre, in double */
            v3 q = cam_unproject(c, i + 0.5, j + 0.5, d);
            lo = v3_make(fmin(lo.x, q.x), fmin(lo.y, q.y), fmin(lo.z, q.z));
            hi = v3_make(fmax(hi.x, q.x), fmax(hi.y, q.y), fmax(hi.z, q.z));
            v[0] = (float)q.x;
            v[1] = (float)q.y;
            v[2] = (float)q.z;
            memcpy(v + 3, px->rgb + 3 * p, 3 * sizeof *v);
        }
    size_t ni = 0;
    double jr = m->o.jump_rel;
    for (int j = 0; j + 1 < h; j++)
        for (int i = 0; i + 1 < w; i++) {
            size_t a = (size_t)j * (size_t)w + (size_t)i, b = a + 1, cc = a + (size_t)w, d = cc + 1;
            if (meshmode_keep(px, jr, a, b, cc)) {
                m->idx[ni++] = (uint32_t)a;
                m->idx[ni++] = (uint32_t)b;
                m->idx[ni++] = (uint32_t)cc;
            }
            if (meshmode_keep(px, jr, b, d, cc)) {
                m->idx[ni++] = (uint32_t)b;
                m->idx[ni++] = (uint32_t)d;
                m->idx[ni++] = (uint32_t)cc;
            }
        }
    if (!me->vao) {
        glGenVertexArrays(1, &me->vao);
        glGenBuffers(1, &me->vbo);
        glGenBuffers(1, &me->ebo);
    }
    glBindVertexArray(me->vao);
    glBindBuffer(GL_ARRAY_BUFFER, me->vbo);
    glBufferData(GL_ARRAY_BUFFER, (GLsizeiptr)vb, m->vtx, GL_STATIC_DRAW);
    glBindBuffer(GL_ELEMENT_ARRAY_BUFFER, me->ebo);
    glBufferData(GL_ELEMENT_ARRAY_BUFFER, (GLsizeiptr)(ni ? ni * sizeof(uint32_t) : sizeof(uint32_t)),
                 m->idx, GL_STATIC_DRAW);
    glEnableVertexAttribArray(0);
    glVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, MESHMODE_VFLOATS * sizeof(float), NULL);
    glEnableVertexAttribArray(1);
    glVertexAttribPointer(1, 3, GL_FLOAT, GL_FALSE, MESHMODE_VFLOATS * sizeof(float),
                          (const void *)(3 * sizeof(float)));
    glBindVertexArray(0);
    me->c = *c;
    me->nidx = ni;
    me->lo = lo;
    me->hi = hi;
    return glctx_check("mesh mode: uploading a view mesh", e);
}

static int meshmode_same_cam(const cam *a, const cam *b)
{
    return a->w == b->w && a->h == b->h && a->fx == b->fx && a->fy == b->fy && a->cx == b->cx &&
           a->cy == b->cy && memcmp(&a->w2c, &b->w2c, sizeof a->w2c) == 0;
}

/* The mesh of view (id, px, c): from the cache when id >= 0 and present, else built (LRU slot). */
static int meshmode_get(meshmode *m, int id, const dataset_pixels *px, const cam *c,
                        meshmode_mesh **res, ldir_err *e)
{
    meshmode_mesh *me = NULL;
    if (id >= 0) {
        for (int k = 0; k < MESHMODE_CACHE; k++)
            if (m->cache[k].id == id) me = &m->cache[k];
        if (me && meshmode_same_cam(&me->c, c)) {
            me->used = ++m->clock;
            m->st.cached++;
            *res = me;
            return 0;
        }
        if (!me) { /* an empty slot, else the least recently used */
            me = &m->cache[0];
            for (int k = 0; k < MESHMODE_CACHE; k++) {
                if (m->cache[k].id < 0) {
                    me = &m->cache[k];
                    break;
                }
                if (m->cache[k].used < me->used) me = &m->cache[k];
            }
        }
    } else {
        me = &m->scratch;
    }
    me->id = -1; /* invalid until built */
    double t0 = now_seconds();
    int rc = meshmode_build(m, me, px, c, e);
    m->st.ms_build += 1e3 * (now_seconds() - t0);
    if (rc) return rc;
    me->id = id;
    me->used = ++m->clock;
    m->st.built++;
    *res = me;
    return 0;
}

/* (Re)create the float FBO when the output resolution changes. */
static int meshmode_fbo(meshmode *m, int w, int h, ldir_err *e)
{
    if (m->fbo && m->fw == w && m->fh == h) return 0;
    GLint maxrb = 0;
    glGetIntegerv(GL_MAX_RENDERBUFFER_SIZE, &maxrb);
    if (w > maxrb || h > maxrb)
        return err_set(e, LDIR_ERANGE, NULL, 0, "%dx%d exceeds the GL renderbuffer limit %d", w, h,
                       maxrb);
    if (!m->fbo) {
        glGenFramebuffers(1, &m->fbo);
        glGenRenderbuffers(1, &m->rb_col);
        glGenRenderbuffers(1, &m->rb_depth);
    }
    glBindRenderbuffer(GL_RENDERBUFFER, m->rb_col);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_RGBA32F, w, h);
    glBindRenderbuffer(GL_RENDERBUFFER, m->rb_depth);
    glRenderbufferStorage(GL_RENDERBUFFER, GL_DEPTH_COMPONENT32F, w, h);
    glBindFramebuffer(GL_FRAMEBUFFER, m->fbo);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_COLOR_ATTACHMENT0, GL_RENDERBUFFER, m->rb_col);
    glFramebufferRenderbuffer(GL_FRAMEBUFFER, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, m->rb_depth);
    GLenum st = glCheckFramebufferStatus(GL_FRAMEBUFFER);
    if (st != GL_FRAMEBUFFER_COMPLETE)
        return err_set(e, LDIR_EGL, NULL, 0, "mesh mode: framebuffer %dx%d incomplete (0x%04x)", w, h,
                       (unsigned)st);
    m->fw = w;
    m->fh = h;
    return glctx_check("mesh mode: creating the framebuffer", e);
}

/* Draw one mesh into the output camera and read it back into layer (row 0 at the top). */
static int meshmode_draw(meshmode *m, const meshmode_mesh *me, const cam *c, float *layer, ldir_err *e)
{
    int w = c->w, h = c->h;
    const GLfloat zero[4] = {0, 0, 0, 0};
    const GLfloat one = 1.0f;
    glBindFramebuffer(GL_FRAMEBUFFER, m->fbo);
    glViewport(0, 0, w, h);
    glClearBufferfv(GL_COLOR, 0, zero);
    glClearBufferfv(GL_DEPTH, 0, &one);
    /* far: the farthest corner of the mesh's bounds in the output camera's depth */
    double far = -INFINITY;
    if (me->nidx && me->lo.x <= me->hi.x)
        for (int k = 0; k < 8; k++) {
            v3 q = v3_make(k & 1 ? me->hi.x : me->lo.x, k & 2 ? me->hi.y : me->lo.y,
                           k & 4 ? me->hi.z : me->lo.z);
            far = fmax(far, m4_mul_point(c->w2c, q).z);
        }
    if (far > 0 && isfinite(far)) {
        far *= MESHMODE_FAR_MARGIN;
        double n = far * MESHMODE_NEAR_FRAC;
        /* clip = (2fx/W xc + (2cx/W - 1) zc, 2fy/H yc + (2cy/H - 1) zc, A zc + B, zc): window
         * x = u and window y = v, so GL row k is image row k and the read-back needs no flip
         * (the same matrix as capture/raster.c). */
        double A = (far + n) / (far - n), B = -2 * far * n / (far - n);
        const double(*W)[4] = c->w2c.m;
        float clip[16];
        for (int k = 0; k < 4; k++) {
            clip[0 * 4 + k] = (float)(2 * c->fx / w * W[0][k] + (2 * c->cx / w - 1) * W[2][k]);
            clip[1 * 4 + k] = (float)(2 * c->fy / h * W[1][k] + (2 * c->cy / h - 1) * W[2][k]);
            clip[2 * 4 + k] = (float)(A * W[2][k] + (k == 3 ? B : 0));
            clip[3 * 4 + k] = (float)W[2][k];
        }
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);
        glDepthMask(GL_TRUE);
        glDisable(GL_CULL_FACE); /* the winding flips with the y-down window; both sides count */
        glDisable(GL_BLEND);
        glUseProgram(m->prog);
        glUniformMatrix4fv(m->u_clip, 1, GL_TRUE, clip); /* ours is row-major */
        glUniform4f(m->u_zrow, (float)W[2][0], (float)W[2][1], (float)W[2][2], (float)W[2][3]);
        glUniform1f(m->u_inv_far, (float)(1.0 / far));
        glBindVertexArray(me->vao);
        glDrawElements(GL_TRIANGLES, (GLsizei)me->nidx, GL_UNSIGNED_INT, NULL);
        glBindVertexArray(0);
        m->st.triangles += me->nidx / 3;
    }
    glReadBuffer(GL_COLOR_ATTACHMENT0);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_FLOAT, layer);
    return glctx_check("mesh mode: drawing a view mesh", e);
}

/* The per-pixel view-angle blend of meshmode.h over n read-back layers. */
static void meshmode_blend(const meshmode *m, const cam *const *cams, int n, const cam *out,
                           warp_out *f)
{
    int w = out->w, h = out->h;
    size_t npx = (size_t)w * (size_t)h;
    v3 co = cam_center(out);
    double cen[MESHMODE_MAX_VIEWS][3];
    for (int k = 0; k < n; k++) {
        v3 ck = cam_center(cams[k]);
        cen[k][0] = ck.x;
        cen[k][1] = ck.y;
        cen[k][2] = ck.z;
    }
    const double(*C)[4] = out->c2w.m;
    double tol = 1 + m->o.blend_rel;
    for (int j = 0; j < h; j++) {
        double yn = (j + 0.5 - out->cy) / out->fy;
        for (int i = 0; i < w; i++) {
            size_t p = (size_t)j * (size_t)w + (size_t)i;
            double zmin = INFINITY;
            for (int k = 0; k < n; k++) {
                double z = m->layers[((size_t)k * npx + p) * MESHMODE_LFLOATS + 3];
                if (z > 0 && z < zmin) zmin = z;
            }
            float *rgb = f->rgb + 3 * p;
            f->src[p] = WARP_NONE;
            if (!(zmin < INFINITY)) {
                rgb[0] = rgb[1] = rgb[2] = 0;
                f->a[p] = 0;
                f->z[p] = 0;
                continue;
            }
            /* world ray of the pixel with camera z = 1; the surface point P = co + zmin * r */
            double xn = (i + 0.5 - out->cx) / out->fx;
            double r[3];
            for (int t = 0; t < 3; t++) r[t] = C[t][0] * xn + C[t][1] * yn + C[t][2];
            double rl = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
            double P[3] = {co.x + zmin * r[0], co.y + zmin * r[1], co.z + zmin * r[2]};
            double sw = 0, s[4] = {0, 0, 0, 0};
            for (int k = 0; k < n; k++) {
                const float *L = m->layers + ((size_t)k * npx + p) * MESHMODE_LFLOATS;
                if (!(L[3] > 0) || L[3] > zmin * tol) continue;
                double d[3] = {cen[k][0] - P[0], cen[k][1] - P[1], cen[k][2] - P[2]};
                double dl = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                /* cos(theta) between P -> view centre and P -> output centre (= -r / |r|) */
                double cs = dl > 0 ? -(d[0] * r[0] + d[1] * r[1] + d[2] * r[2]) / (dl * rl) : 1;
                double wk = 1.0 / (1.0 - cs + MESHMODE_W_EPS);
                sw += wk;
                for (int t = 0; t < 4; t++) s[t] += wk * L[t];
            }
            LDIR_ASSERT(sw > 0); /* the view that gave zmin always contributes */
            for (int t = 0; t < 3; t++) rgb[t] = (float)(s[t] / sw);
            f->z[p] = (float)(s[3] / sw);
            f->a[p] = 1;
        }
    }
}

int meshmode_render(meshmode *m, const dataset_pixels *const *views, const cam *const *cams,
                    const int *ids, int n, const cam *out, warp_out *f, ldir_err *e)
{
    if (!m || !out || !f || (n > 0 && (!views || !cams)))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "meshmode_render: NULL argument");
    if (n < 0 || n > MESHMODE_MAX_VIEWS)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "mesh mode: %d views (at most %d)", n,
                       MESHMODE_MAX_VIEWS);
    if (f->w != out->w || f->h != out->h || !f->rgb || !f->a || !f->z || !f->src)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "mesh mode: the frame is %dx%d but the camera is %dx%d",
                       f->w, f->h, out->w, out->h);
    for (int k = 0; k < n; k++) {
        const dataset_pixels *px = views[k];
        if (!px || !cams[k] || !px->rgb || !px->valid || !px->depth)
            return err_set(e, LDIR_EUSAGE, NULL, 0, "mesh mode: view %d is NULL or not loaded", k);
        if (px->w != cams[k]->w || px->h != cams[k]->h || px->w < 1 || px->h < 1)
            return err_set(e, LDIR_EUSAGE, NULL, 0, "mesh mode: view %d is %dx%d but its camera %dx%d",
                           k, px->w, px->h, cams[k]->w, cams[k]->h);
    }
    memset(&m->st, 0, sizeof m->st);
    size_t npx = (size_t)out->w * (size_t)out->h, lb;
    if (out->w < 1 || out->h < 1 ||
        alloc_size3(npx, (size_t)(n ? n : 1), MESHMODE_LFLOATS * sizeof(float), &lb))
        return err_set(e, LDIR_ERANGE, NULL, 0, "mesh mode: %d layers of %dx%d are too large", n,
                       out->w, out->h);
    int rc;
    if ((rc = meshmode_reserve((void **)&m->layers, &m->layers_cap, lb, e))) return rc;
    if ((rc = glctx_make_current(m->gl, e)) || (rc = meshmode_fbo(m, out->w, out->h, e))) return rc;
    for (int k = 0; k < n; k++) {
        meshmode_mesh *me;
        if ((rc = meshmode_get(m, ids ? ids[k] : -1, views[k], cams[k], &me, e))) return rc;
        double t1 = now_seconds();
        rc = meshmode_draw(m, me, out, m->layers + (size_t)k * npx * MESHMODE_LFLOATS, e);
        m->st.ms_draw += 1e3 * (now_seconds() - t1);
        if (rc) return rc;
    }
    double t2 = now_seconds();
    meshmode_blend(m, cams, n, out, f);
    m->st.ms_blend = 1e3 * (now_seconds() - t2);
    for (size_t p = 0; p < npx; p++) m->st.covered += f->a[p] > 0;
    return 0;
}
