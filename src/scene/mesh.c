/* mesh.c: assimp import, texture path resolution and placement of PRIM_MESH models (mesh.h). */
#include "scene/mesh.h"

#include <assimp/cimport.h>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <math.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/log.h"

/* What assimp does for us: triangles only (points and lines sorted out and skipped), smooth
 * normals where the file has none, one coordinate frame (node transforms baked in), shared
 * vertices merged, and its own structural validation (index ranges) before we look. */
#define MESH_AI_FLAGS                                                                       \
    (aiProcess_Triangulate | aiProcess_GenSmoothNormals | aiProcess_PreTransformVertices |  \
     aiProcess_JoinIdenticalVertices | aiProcess_SortByPType | aiProcess_ValidateDataStructure)

static int mesh_is_file(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static void mesh_copy(char *dst, size_t n, const char *src)
{
    size_t l = strlen(src);
    if (l >= n) l = n - 1;
    memcpy(dst, src, l);
    dst[l] = 0;
}

int mesh_resolve_texture(const char *model, const char *tex, char *out, size_t n)
{
    char t[SCENE_PATH_MAX], dir[SCENE_PATH_MAX], cand[2 * SCENE_PATH_MAX + 2];
    if (!tex || !*tex) return -1;
    mesh_copy(t, sizeof t, tex);
    for (char *c = t; *c; c++)
        if (*c == '\\') *c = '/';
    mesh_copy(dir, sizeof dir, model);
    char *slash = strrchr(dir, '/');
    if (slash) slash[1] = 0;
    else dir[0] = 0;
    const char *rel = t;
    while (rel[0] == '.' && rel[1] == '/') rel += 2;
    const char *base = strrchr(t, '/');
    base = base ? base + 1 : t;
    /* in order: as written (absolute or relative to the cwd only if absolute), next to the model,
     * the bare name next to the model (a Windows drive path or a moved texture folder) */
    for (int k = 0; k < 3; k++) {
        if (k == 0) {
            if (t[0] != '/') continue;
            snprintf(cand, sizeof cand, "%s", t);
        } else if (k == 1) {
            snprintf(cand, sizeof cand, "%s%s", dir, rel);
        } else {
            snprintf(cand, sizeof cand, "%s%s", dir, base);
        }
        if (mesh_is_file(cand) && strlen(cand) < n) {
            mesh_copy(out, n, cand);
            return 0;
        }
    }
    return -1;
}

static void mesh_bounds(mesh *m)
{
    v3 lo = {INFINITY, INFINITY, INFINITY}, hi = {-INFINITY, -INFINITY, -INFINITY};
    for (long k = 0; k < m->nverts; k++) {
        const float *p = m->pos + 3 * k;
        lo = v3_make(fmin(lo.x, p[0]), fmin(lo.y, p[1]), fmin(lo.z, p[2]));
        hi = v3_make(fmax(hi.x, p[0]), fmax(hi.y, p[1]), fmax(hi.z, p[2]));
    }
    m->bmin = lo;
    m->bmax = hi;
}

static int mesh_materials(const char *file, const struct aiScene *sc, mesh *m, ldir_err *e)
{
    unsigned nm = sc->mNumMaterials ? sc->mNumMaterials : 1;
    if (nm > MESH_MAX_MATS)
        return err_set(e, LDIR_ERANGE, file, 0, "%u materials (at most %d)", nm, MESH_MAX_MATS);
    m->mats = ldir_calloc(nm, sizeof *m->mats);
    if (!m->mats) return err_set(e, LDIR_ENOMEM, file, 0, "out of memory for materials");
    m->nmats = (int)nm;
    for (unsigned k = 0; k < nm; k++) {
        mesh_mat *mm = &m->mats[k];
        mm->color[0] = mm->color[1] = mm->color[2] = 0.8f; /* assimp's own default grey */
        if (k >= sc->mNumMaterials) continue;
        const struct aiMaterial *am = sc->mMaterials[k];
        struct aiString s;
        if (aiGetMaterialString(am, AI_MATKEY_NAME, &s) == aiReturn_SUCCESS)
            mesh_copy(mm->name, sizeof mm->name, s.data);
        struct aiColor4D c;
        if (aiGetMaterialColor(am, AI_MATKEY_COLOR_DIFFUSE, &c) == aiReturn_SUCCESS &&
            isfinite(c.r) && isfinite(c.g) && isfinite(c.b)) {
            mm->color[0] = fminf(fmaxf(c.r, 0), 1);
            mm->color[1] = fminf(fmaxf(c.g, 0), 1);
            mm->color[2] = fminf(fmaxf(c.b, 0), 1);
        }
        if (aiGetMaterialTextureCount(am, aiTextureType_DIFFUSE) == 0) continue;
        if (aiGetMaterialTexture(am, aiTextureType_DIFFUSE, 0, &s, NULL, NULL, NULL, NULL, NULL,
                                 NULL) != aiReturn_SUCCESS)
            continue;
        if (s.data[0] == '*') {
            log_warn("%s: material '%s': embedded texture %s is not supported; using its colour",
                     file, mm->name, s.data);
            continue;
        }
        if (mesh_resolve_texture(file, s.data, mm->tex_file, sizeof mm->tex_file)) {
            log_warn("%s: material '%s': texture '%s' not found; using its colour", file,
                     mm->name, s.data);
            continue;
        }
        ldir_err te = {0};
        if (img_read(mm->tex_file, &mm->tex, 0, &te)) {
            log_warn("%s: material '%s': %s; using its colour", file, mm->name, te.msg);
            mm->tex_file[0] = 0;
            img_free(&mm->tex);
            memset(&mm->tex, 0, sizeof mm->tex);
        }
    }
    return 0;
}

int mesh_import(const char *file, mesh *m, ldir_err *e)
{
    memset(m, 0, sizeof *m);
    int fd; /* assimp opens by name: only a regular file may reach it (a FIFO would block) */
    int orc = fs_open_regular(file, &fd, e);
    if (orc) return orc;
    close(fd);
    const struct aiScene *sc = aiImportFile(file, MESH_AI_FLAGS);
    if (!sc) return err_set(e, LDIR_EFORMAT, file, 0, "cannot import mesh: %s", aiGetErrorString());
    int rc = 0;
    if (sc->mFlags & AI_SCENE_FLAGS_INCOMPLETE) {
        rc = err_set(e, LDIR_EFORMAT, file, 0, "incomplete mesh file (no geometry)");
        goto cleanup;
    }
    /* count triangles and the vertices of meshes that have any, checking limits before allocating */
    long nv = 0, nt = 0;
    for (unsigned k = 0; k < sc->mNumMeshes; k++) {
        const struct aiMesh *am = sc->mMeshes[k];
        if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
        long tris = 0;
        for (unsigned f = 0; f < am->mNumFaces; f++) tris += am->mFaces[f].mNumIndices == 3;
        if (!tris) continue;
        nv += am->mNumVertices;
        nt += tris;
        if (nv > MESH_MAX_VERTS || nt > MESH_MAX_TRIS) {
            rc = err_set(e, LDIR_ERANGE, file, 0, "mesh too large (more than %ld vertices or %ld triangles)",
                         MESH_MAX_VERTS, MESH_MAX_TRIS);
            goto cleanup;
        }
    }
    if (nt == 0) {
        rc = err_set(e, LDIR_EFORMAT, file, 0, "mesh file has no triangles");
        goto cleanup;
    }
    size_t b3, b2, bi, bt;
    if (alloc_size3((size_t)nv, 3, sizeof(float), &b3) || alloc_size3((size_t)nv, 2, sizeof(float), &b2) ||
        alloc_size3((size_t)nt, 3, sizeof(unsigned), &bi) || alloc_size3((size_t)nt, 1, sizeof(int), &bt)) {
        rc = err_set(e, LDIR_ERANGE, file, 0, "mesh too large to allocate");
        goto cleanup;
    }
    m->pos = ldir_malloc(b3);
    m->nrm = ldir_malloc(b3);
    m->uv = ldir_calloc(1, b2);
    m->idx = ldir_malloc(bi);
    m->tri_mat = ldir_malloc(bt);
    if (!m->pos || !m->nrm || !m->uv || !m->idx || !m->tri_mat) {
        rc = err_set(e, LDIR_ENOMEM, file, 0, "out of memory for %ld vertices", nv);
        goto cleanup;
    }
    if ((rc = mesh_materials(file, sc, m, e))) goto cleanup;
    long v0 = 0, t0 = 0;
    int any_uv = 0;
    for (unsigned k = 0; k < sc->mNumMeshes; k++) {
        const struct aiMesh *am = sc->mMeshes[k];
        if (!(am->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
        long tris = 0;
        for (unsigned f = 0; f < am->mNumFaces; f++) tris += am->mFaces[f].mNumIndices == 3;
        if (!tris) continue;
        int mat = am->mMaterialIndex < (unsigned)m->nmats ? (int)am->mMaterialIndex : 0;
        for (unsigned i = 0; i < am->mNumVertices; i++) {
            const struct aiVector3D *p = &am->mVertices[i];
            if (!isfinite(p->x) || !isfinite(p->y) || !isfinite(p->z)) {
                rc = err_set(e, LDIR_EFORMAT, file, 0, "vertex %ld is not finite", v0 + i);
                goto cleanup;
            }
            float *dp = m->pos + 3 * (v0 + i), *dn = m->nrm + 3 * (v0 + i);
            dp[0] = p->x; dp[1] = p->y; dp[2] = p->z;
            v3 n = am->mNormals ? v3_make(am->mNormals[i].x, am->mNormals[i].y, am->mNormals[i].z)
                                : v3_make(0, 0, 0);
            if (!isfinite(n.x) || !isfinite(n.y) || !isfinite(n.z)) n = v3_make(0, 0, 0);
            n = v3_norm(n);
            dn[0] = (float)n.x; dn[1] = (float)n.y; dn[2] = (float)n.z;
            if (am->mTextureCoords[0]) {
                float u = am->mTextureCoords[0][i].x, v = am->mTextureCoords[0][i].y;
                m->uv[2 * (v0 + i)] = isfinite(u) ? u : 0;
                m->uv[2 * (v0 + i) + 1] = isfinite(v) ? v : 0;
                any_uv = 1;
            }
        }
        for (unsigned f = 0; f < am->mNumFaces; f++) {
            const struct aiFace *fc = &am->mFaces[f];
            if (fc->mNumIndices != 3) continue;
            for (int c = 0; c < 3; c++) {
                if (fc->mIndices[c] >= am->mNumVertices) {
                    rc = err_set(e, LDIR_EFORMAT, file, 0, "face %u indexes vertex %u of %u", f,
                                 fc->mIndices[c], am->mNumVertices);
                    goto cleanup;
                }
                m->idx[3 * t0 + c] = (unsigned)(v0 + fc->mIndices[c]);
            }
            m->tri_mat[t0++] = mat;
        }
        v0 += am->mNumVertices;
    }
    LDIR_ASSERT(v0 == nv && t0 == nt);
    m->nverts = nv;
    m->ntris = nt;
    m->has_uv = any_uv;
    mesh_bounds(m);
cleanup:
    aiReleaseImport(sc);
    if (rc) mesh_free(m);
    return rc;
}

void mesh_place(mesh *m, const scene_prim *p)
{
    m4 r = m4_mul(m4_rotate_z(DEG2RAD(p->rotate_deg.z)),
                  m4_mul(m4_rotate_y(DEG2RAD(p->rotate_deg.y)), m4_rotate_x(DEG2RAD(p->rotate_deg.x))));
    v3 lo = {INFINITY, INFINITY, INFINITY}, hi = {-INFINITY, -INFINITY, -INFINITY};
    for (long k = 0; k < m->nverts; k++) {
        float *q = m->pos + 3 * k, *n = m->nrm + 3 * k;
        v3 a = m4_mul_dir(r, v3_make(q[0], q[1], q[2]));
        v3 b = v3_norm(m4_mul_dir(r, v3_make(n[0], n[1], n[2])));
        q[0] = (float)a.x; q[1] = (float)a.y; q[2] = (float)a.z;
        n[0] = (float)b.x; n[1] = (float)b.y; n[2] = (float)b.z;
        lo = v3_make(fmin(lo.x, a.x), fmin(lo.y, a.y), fmin(lo.z, a.z));
        hi = v3_make(fmax(hi.x, a.x), fmax(hi.y, a.y), fmax(hi.z, a.z));
    }
    double ext = fmax(hi.x - lo.x, fmax(hi.y - lo.y, hi.z - lo.z));
    double s = (p->fit > 0 && ext > 0) ? p->fit / ext : 1.0;
    if (p->scale > 0) s *= p->scale;
    v3 at = p->has_at ? p->at : v3_make(0, 0, 0);
    v3 bottom = v3_make(0.5 * (lo.x + hi.x), lo.y, 0.5 * (lo.z + hi.z));
    /* placed = at + s (rotated - bottom), in double from the rotated float coordinates */
    for (long k = 0; k < m->nverts; k++) {
        float *q = m->pos + 3 * k;
        q[0] = (float)(at.x + s * (q[0] - bottom.x));
        q[1] = (float)(at.y + s * (q[1] - bottom.y));
        q[2] = (float)(at.z + s * (q[2] - bottom.z));
    }
    mesh_bounds(m);
}

int mesh_load(const scene_prim *p, mesh *m, ldir_err *e)
{
    int rc = mesh_import(p->file, m, e);
    if (rc) {
        /* name the scene line too when we know it */
        return rc;
    }
    mesh_place(m, p);
    return 0;
}

void mesh_free(mesh *m)
{
    if (!m) return;
    ldir_free(m->pos);
    ldir_free(m->nrm);
    ldir_free(m->uv);
    ldir_free(m->idx);
    ldir_free(m->tri_mat);
    if (m->mats)
        for (int k = 0; k < m->nmats; k++) img_free(&m->mats[k].tex);
    ldir_free(m->mats);
    memset(m, 0, sizeof *m);
}
