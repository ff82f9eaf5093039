/* colmap.c: COLMAP text model + depth maps -> import_set (colmap.h). */
#include "capture/colmap.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/lex.h"

#define COLMAP_MAX_CAMERAS 4096

typedef struct colmap_camera {
    long id;
    int w, h;
    double fx, fy, cx, cy;
} colmap_camera;

/* A model's parameter count and where its focal lengths, principal point and distortion sit. */
typedef struct colmap_model {
    const char *name;
    int nparams;
    int simple; /* one focal length: params f cx cy ... */
} colmap_model;

static const colmap_model colmap_models[] = {
    {"SIMPLE_PINHOLE", 3, 1}, {"PINHOLE", 4, 0},  {"SIMPLE_RADIAL", 4, 1},
    {"RADIAL", 5, 1},         {"OPENCV", 8, 0},   {"FULL_OPENCV", 12, 0},
};

static int colmap_parse_camera(lex *L, colmap_camera *c, ldir_err *e)
{
    long id, w, h;
    if (L->ntok < 4 || lex_overflow(L))
        return lex_err(L, e, LDIR_ESYNTAX, "expected CAMERA_ID MODEL WIDTH HEIGHT PARAMS");
    if (lex_int(L, 0, "camera id", 0, 2147483647L, &id, e)) return e->code;
    const colmap_model *m = NULL;
    for (size_t k = 0; k < sizeof colmap_models / sizeof *colmap_models; k++)
        if (lex_is(L, 1, colmap_models[k].name)) m = &colmap_models[k];
    if (!m)
        return lex_err(L, e, LDIR_EFORMAT,
                       "camera %ld: unknown camera model '%.40s' (ldir takes PINHOLE, SIMPLE_PINHOLE, "
                       "and SIMPLE_RADIAL, RADIAL, OPENCV, FULL_OPENCV without distortion)",
                       id, L->tok[1]);
    if (lex_want(L, 4 + m->nparams, m->name, e) ||
        lex_int(L, 2, "width", 1, CAM_MAX_RES, &w, e) ||
        lex_int(L, 3, "height", 1, CAM_MAX_RES, &h, e))
        return e->code;
    double p[12];
    for (int k = 0; k < m->nparams; k++)
        if (lex_num(L, 4 + k, "camera parameter", &p[k], e)) return e->code;
    const int nf = m->simple ? 1 : 2;
    for (int k = nf + 2; k < m->nparams; k++)
        if (p[k] != 0)
            return lex_err(L, e, LDIR_EFORMAT,
                           "camera %ld: %s distortion parameter %d is %g: ldir takes undistorted "
                           "images only (COLMAP's image_undistorter makes them)",
                           id, m->name, k - nf - 1, p[k]);
    c->id = id;
    c->w = (int)w;
    c->h = (int)h;
    c->fx = p[0];
    c->fy = p[nf - 1];
    c->cx = p[nf];
    c->cy = p[nf + 1];
    if (!(c->fx > 0 && c->fy > 0))
        return lex_err(L, e, LDIR_ERANGE, "camera %ld: focal lengths %g, %g must be > 0", id, c->fx, c->fy);
    return 0;
}

/* world-to-camera from a unit quaternion (w, x, y, z) and a translation. */
static int colmap_pose(lex *L, long id, const double *q, const double *t, m4 *w2c, ldir_err *e)
{
    const double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    if (!(fabs(n - 1) <= COLMAP_QUAT_EPS))
        return lex_err(L, e, LDIR_EDEGENERATE,
                       "image %ld: quaternion length %g is not 1 (tolerance %g): not a rotation", id,
                       n, COLMAP_QUAT_EPS);
    const double w = q[0] / n, x = q[1] / n, y = q[2] / n, z = q[3] / n;
    const double R[3][3] = {
        {1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)},
        {2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)},
        {2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)},
    };
    double m16[16] = {0};
    for (int r = 0; r < 3; r++) {
        for (int c = 0; c < 3; c++) m16[4 * r + c] = R[r][c];
        m16[4 * r + 3] = t[r];
    }
    m16[15] = 1;
    char field[64];
    snprintf(field, sizeof field, "image %ld: pose", id);
    return import_rigid(m16, L->path, field, w2c, e);
}

int colmap_parse(const char *cam_text, size_t cam_len, const char *cameras, const char *img_text,
                 size_t img_len, const char *images, const char *root, import_set *s, ldir_err *e)
{
    memset(s, 0, sizeof *s);
    snprintf(s->what, sizeof s->what, "%s", images);
    lex L;
    colmap_camera *cams = NULL;
    int ncam = 0, rc;
    if ((rc = lex_open_mem(&L, cameras, cam_text, cam_len, e))) return rc;
    while (lex_next(&L)) {
        if (ncam == COLMAP_MAX_CAMERAS) {
            rc = lex_err(&L, e, LDIR_ERANGE, "more than %d cameras", COLMAP_MAX_CAMERAS);
            goto cleanup;
        }
        colmap_camera *nc = ldir_realloc(cams, (size_t)(ncam + 1) * sizeof *cams);
        if (!nc) {
            rc = lex_err(&L, e, LDIR_ENOMEM, "out of memory for %d cameras", ncam + 1);
            goto cleanup;
        }
        cams = nc;
        if ((rc = colmap_parse_camera(&L, &cams[ncam], e))) goto cleanup;
        for (int k = 0; k < ncam; k++)
            if (cams[k].id == cams[ncam].id) {
                rc = lex_err(&L, e, LDIR_EFORMAT, "camera %ld defined twice", cams[k].id);
                goto cleanup;
            }
        ncam++;
    }
    lex_close(&L);
    if (!ncam) {
        return err_set(e, LDIR_EFORMAT, cameras, 0, "no cameras");
    }
    if ((rc = lex_open_mem(&L, images, img_text, img_len, e))) {
        ldir_free(cams);
        return rc;
    }
    /* Image lines have 10 tokens; point lines 3 per point (never 10), possibly more than the
     * lexer keeps (overflow): count first, then fill. */
    int n = 0;
    while (lex_next(&L))
        if (!lex_overflow(&L) && L.ntok % 3 != 0) n++;
    lex_close(&L);
    if (!n) {
        ldir_free(cams);
        return err_set(e, LDIR_EFORMAT, images, 0, "no images");
    }
    if ((rc = import_set_alloc(s, n, e))) {
        ldir_free(cams);
        return rc;
    }
    if ((rc = lex_open_mem(&L, images, img_text, img_len, e))) goto cleanup;
    int i = 0;
    while (lex_next(&L)) {
        if (lex_overflow(&L) || L.ntok % 3 == 0) continue;
        long id, cid;
        double q[4], t[3];
        if ((rc = lex_want(&L, 10, "image (IMAGE_ID QW QX QY QZ TX TY TZ CAMERA_ID NAME)", e)) ||
            (rc = lex_int(&L, 0, "image id", 0, 2147483647L, &id, e)))
            goto cleanup;
        for (int k = 0; k < 4 && !rc; k++) rc = lex_num(&L, 1 + k, "quaternion", &q[k], e);
        for (int k = 0; k < 3 && !rc; k++) rc = lex_num(&L, 5 + k, "translation", &t[k], e);
        if (rc || (rc = lex_int(&L, 8, "camera id", 0, 2147483647L, &cid, e))) goto cleanup;
        const colmap_camera *c = NULL;
        for (int k = 0; k < ncam; k++)
            if (cams[k].id == cid) c = &cams[k];
        if (!c) {
            rc = lex_err(&L, e, LDIR_EFORMAT, "image %ld: camera %ld is not in %s", id, cid, cameras);
            goto cleanup;
        }
        import_view *v = &s->v[i++];
        const char *name = L.tok[9];
        snprintf(v->name, sizeof v->name, "image %ld '%.60s'", id, name);
        snprintf(v->color_field, sizeof v->color_field, "image %ld colour", id);
        snprintf(v->depth_field, sizeof v->depth_field, "image %ld: depth map", id);
        v->cam.w = c->w;
        v->cam.h = c->h;
        v->cam.fx = c->fx;
        v->cam.fy = c->fy;
        v->cam.cx = c->cx;
        v->cam.cy = c->cy;
        m4 w2c;
        if ((rc = colmap_pose(&L, id, q, t, &w2c, e))) goto cleanup;
        cam_set_pose(&v->cam, w2c);
        v->depth_kind = IMPORT_DEPTH_COLMAP;
        if (snprintf(v->color, sizeof v->color, "%s/images/%s", root, name) >= (int)sizeof v->color ||
            snprintf(v->depth, sizeof v->depth, "%s/stereo/depth_maps/%s.geometric.bin", root,
                     name) >= (int)sizeof v->depth) {
            rc = lex_err(&L, e, LDIR_ERANGE, "image %ld: path too long", id);
            goto cleanup;
        }
    }
    LDIR_ASSERT(i == n);
cleanup:
    lex_close(&L);
    ldir_free(cams);
    if (rc) import_set_free(s);
    return rc;
}

int colmap_find_model(const char *dir, char *model_dir, size_t n)
{
    static const char *const sub[] = {"", "/sparse", "/sparse/0"};
    char a[DATASET_PATH_MAX], b[DATASET_PATH_MAX];
    for (int k = 0; k < 3; k++) {
        if (snprintf(a, sizeof a, "%s%s/cameras.txt", dir, sub[k]) >= (int)sizeof a ||
            snprintf(b, sizeof b, "%s%s/images.txt", dir, sub[k]) >= (int)sizeof b)
            return 0;
        if (fs_exists(a) && fs_exists(b)) {
            snprintf(model_dir, n, "%s%s", dir, sub[k]);
            return 1;
        }
    }
    return 0;
}

int colmap_read(const char *dir, import_set *s, ldir_err *e)
{
    memset(s, 0, sizeof *s);
    char model[DATASET_PATH_MAX], cameras[DATASET_PATH_MAX], images[DATASET_PATH_MAX];
    if (!colmap_find_model(dir, model, sizeof model))
        return err_set(e, LDIR_EMISSING, dir, 0,
                       "no COLMAP text model (cameras.txt and images.txt here, in sparse/ or in "
                       "sparse/0/)");
    if (fs_join(cameras, sizeof cameras, model, "cameras.txt", e) ||
        fs_join(images, sizeof images, model, "images.txt", e))
        return e->code;
    lex C, I;
    if (lex_open(&C, cameras, LEX_MAX_FILE, e)) return e->code;
    if (lex_open(&I, images, LEX_MAX_FILE, e)) {
        lex_close(&C);
        return e->code;
    }
    int rc = colmap_parse(C.buf, C.len, cameras, I.buf, I.len, images, dir, s, e);
    lex_close(&C);
    lex_close(&I);
    if (rc) return rc;
    /* no geometric depth map: a depth EXR named after the image, or after its stem */
    for (int i = 0; i < s->n; i++) {
        import_view *v = &s->v[i];
        if (fs_exists(v->depth)) continue;
        const char *name = v->color + strlen(dir) + strlen("/images/");
        char exr[DATASET_PATH_MAX];
        const char *dot = strrchr(name, '.');
        const int stem = dot && !strchr(dot, '/') ? (int)(dot - name) : (int)strlen(name);
        if (snprintf(exr, sizeof exr, "%s/depth/%s.exr", dir, name) < (int)sizeof exr && fs_exists(exr)) {
            snprintf(v->depth, sizeof v->depth, "%s", exr);
            v->depth_kind = IMPORT_DEPTH_EXR;
        } else if (snprintf(exr, sizeof exr, "%s/depth/%.*s.exr", dir, stem, name) < (int)sizeof exr &&
                   fs_exists(exr)) {
            snprintf(v->depth, sizeof v->depth, "%s", exr);
            v->depth_kind = IMPORT_DEPTH_EXR;
        }
    }
    return 0;
}

void colmap_quat_of(const m4 *m, double q[4])
{
    const double(*R)[4] = m->m, tr = R[0][0] + R[1][1] + R[2][2];
    if (tr > 0) {
        const double s = 2 * sqrt(tr + 1);
        q[0] = s / 4;
        q[1] = (R[2][1] - R[1][2]) / s;
        q[2] = (R[0][2] - R[2][0]) / s;
        q[3] = (R[1][0] - R[0][1]) / s;
        return;
    }
    int i = R[1][1] > R[0][0] ? 1 : 0;
    if (R[2][2] > R[i][i]) i = 2;
    const int j = (i + 1) % 3, k = (i + 2) % 3;
    const double s = 2 * sqrt(1 + R[i][i] - R[j][j] - R[k][k]);
    q[1 + i] = s / 4;
    q[0] = (R[k][j] - R[j][k]) / s;
    q[1 + j] = (R[j][i] + R[i][j]) / s;
    q[1 + k] = (R[k][i] + R[i][k]) / s;
    if (q[0] < 0)
        for (int a = 0; a < 4; a++) q[a] = -q[a];
}

static int colmap_same_intrinsics(const cam *a, const cam *b)
{
    return a->w == b->w && a->h == b->h && a->fx == b->fx && a->fy == b->fy && a->cx == b->cx &&
           a->cy == b->cy;
}

/* Close the memory stream f and write its text to dir/name atomically. */
static int colmap_put(FILE *f, char **buf, size_t *len, const char *dir, const char *name, ldir_err *e)
{
    char path[DATASET_PATH_MAX];
    int rc = fclose(f) ? err_set(e, LDIR_ENOMEM, dir, 0, "out of memory") : 0;
    if (!rc && !(rc = fs_join(path, sizeof path, dir, name, e))) rc = fs_write_atomic(path, *buf, *len, e);
    free(*buf);
    *buf = NULL;
    return rc;
}

int colmap_write_cams(const char *dir, const cam *cams, long n, ldir_err *e)
{
    if (fs_mkdirs(dir, e)) return e->code;
    long *id = ldir_calloc((size_t)n, sizeof *id), ncam = 0; /* frame k -> its camera id */
    long *first = ldir_calloc((size_t)n, sizeof *first);     /* camera c + 1 -> its first frame */
    if (!id || !first) {
        ldir_free(id);
        ldir_free(first);
        return err_set(e, LDIR_ENOMEM, dir, 0, "out of memory for %ld cameras", n);
    }
    for (long k = 0; k < n; k++) {
        long c = 0;
        while (c < ncam && !colmap_same_intrinsics(&cams[first[c]], &cams[k])) c++;
        if (c == ncam) first[ncam++] = k;
        id[k] = c + 1;
    }
    char *buf = NULL;
    size_t len = 0;
    int rc = 0;
    FILE *f = open_memstream(&buf, &len);
    if (!f) rc = err_set(e, LDIR_ENOMEM, dir, 0, "out of memory");
    if (!rc) {
        fprintf(f, "# Camera list with one line of data per camera:\n#   CAMERA_ID, MODEL, WIDTH, HEIGHT, PARAMS[]\n"
                   "# Number of cameras: %ld\n", ncam);
        for (long c = 0; c < ncam; c++) {
            const cam *q = &cams[first[c]];
            fprintf(f, "%ld PINHOLE %d %d %.17g %.17g %.17g %.17g\n", c + 1, q->w, q->h, q->fx, q->fy,
                    q->cx, q->cy);
        }
        rc = colmap_put(f, &buf, &len, dir, "cameras.txt", e);
    }
    if (!rc && !(f = open_memstream(&buf, &len))) rc = err_set(e, LDIR_ENOMEM, dir, 0, "out of memory");
    if (!rc) {
        fprintf(f, "# Image list with two lines of data per image:\n"
                   "#   IMAGE_ID, QW, QX, QY, QZ, TX, TY, TZ, CAMERA_ID, NAME\n#   POINTS2D[] as (X, Y, POINT3D_ID)\n"
                   "# Number of images: %ld, mean observations per image: 0\n", n);
        for (long k = 0; k < n; k++) {
            double q[4];
            const m4 *m = &cams[k].w2c;
            colmap_quat_of(m, q);
            fprintf(f, "%ld %.17g %.17g %.17g %.17g %.17g %.17g %.17g %ld frame_%04ld.png\n\n", k + 1,
                    q[0], q[1], q[2], q[3], m->m[0][3], m->m[1][3], m->m[2][3], id[k], k);
        }
        rc = colmap_put(f, &buf, &len, dir, "images.txt", e);
    }
    if (!rc && !(f = open_memstream(&buf, &len))) rc = err_set(e, LDIR_ENOMEM, dir, 0, "out of memory");
    if (!rc) {
        fprintf(f, "# 3D point list with one line of data per point:\n"
                   "#   POINT3D_ID, X, Y, Z, R, G, B, ERROR, TRACK[] as (IMAGE_ID, POINT2D_IDX)\n"
                   "# Number of points: 0, mean track length: 0\n");
        rc = colmap_put(f, &buf, &len, dir, "points3D.txt", e);
    }
    ldir_free(id);
    ldir_free(first);
    return rc;
}
