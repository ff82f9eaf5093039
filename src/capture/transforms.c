/* transforms.c: transforms.json -> import_set (transforms.h). The JSON tree lives only inside
 * transforms_parse: every field is checked once and converted to ldir's cameras. */
#include "capture/transforms.h"

#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/lex.h"

/* The intrinsics fields, looked up in the frame first, then at the top level. */
typedef struct tf_scope {
    const cJSON *frame, *top;
} tf_scope;

static const cJSON *tf_get(const tf_scope *sc, const char *key)
{
    const cJSON *it = sc->frame ? cJSON_GetObjectItemCaseSensitive(sc->frame, key) : NULL;
    return it ? it : cJSON_GetObjectItemCaseSensitive(sc->top, key);
}

/* Optional finite number: 0 absent, 1 found (*out), or an error code. */
static int tf_num(const tf_scope *sc, const char *key, const char *view, const char *what,
                  double *out, ldir_err *e)
{
    const cJSON *it = tf_get(sc, key);
    if (!it) return 0;
    if (!cJSON_IsNumber(it) || !isfinite(it->valuedouble)) {
        err_set(e, LDIR_ERANGE, what, 0, "%s: %s must be a finite number", view, key);
        return -1;
    }
    *out = it->valuedouble;
    return 1;
}

static int tf_size(const tf_scope *sc, const char *key, const char *view, const char *what,
                   int *out, ldir_err *e)
{
    double v;
    const int r = tf_num(sc, key, view, what, &v, e);
    if (r <= 0) return r;
    if (!(v >= 1 && v <= CAM_MAX_RES && v == floor(v))) {
        err_set(e, LDIR_ERANGE, what, 0, "%s: %s %g is not a whole number in 1..%d", view, key, v,
                CAM_MAX_RES);
        return -1;
    }
    *out = (int)v;
    return 1;
}

static int tf_camera_model(const tf_scope *sc, const char *view, const char *what, ldir_err *e)
{
    static const char *const pinhole[] = {"PINHOLE", "SIMPLE_PINHOLE", "OPENCV", "SIMPLE_RADIAL",
                                          "RADIAL", "FULL_OPENCV"};
    const cJSON *m = tf_get(sc, "camera_model");
    if (m) {
        int ok = 0;
        if (cJSON_IsString(m))
            for (int k = 0; k < 6; k++) ok |= strcmp(m->valuestring, pinhole[k]) == 0;
        if (!ok)
            return err_set(e, LDIR_EFORMAT, what, 0,
                           "%s: unknown camera_model '%.40s' (ldir takes pinhole models: PINHOLE, "
                           "SIMPLE_PINHOLE, OPENCV, SIMPLE_RADIAL, RADIAL, FULL_OPENCV)",
                           view, cJSON_IsString(m) ? m->valuestring : "(not a string)");
    }
    static const char *const dist[] = {"k1", "k2", "k3", "k4", "p1", "p2"};
    for (int k = 0; k < 6; k++) {
        double d = 0;
        const int r = tf_num(sc, dist[k], view, what, &d, e);
        if (r < 0) return e->code;
        if (d != 0)
            return err_set(e, LDIR_EFORMAT, what, 0,
                           "%s: distortion %s = %g: ldir takes undistorted images only", view,
                           dist[k], d);
    }
    return 0;
}

/* fx from a fov (radians) across n pixels. */
static int tf_focal_from_angle(double angle, int n, const char *key, const char *view,
                               const char *what, double *f, ldir_err *e)
{
    if (!(angle > 0 && angle < LDIR_PI))
        return err_set(e, LDIR_ERANGE, what, 0, "%s: %s %g is not in (0, pi) radians", view, key, angle);
    *f = 0.5 * n / tan(0.5 * angle);
    return 0;
}

static int tf_intrinsics(const tf_scope *sc, const import_set *s, import_view *v,
                         transforms_probe_fn probe, void *ctx, ldir_err *e)
{
    const char *what = s->what, *view = v->name;
    int w = 0, h = 0, r;
    double ax, ay, fx, fy, cx, cy;
    if (tf_camera_model(sc, view, what, e)) return e->code;
    if (tf_size(sc, "w", view, what, &w, e) < 0 || tf_size(sc, "h", view, what, &h, e) < 0)
        return e->code;
    if (!w != !h) return err_set(e, LDIR_EFORMAT, what, 0, "%s: w and h come together", view);
    if (!w) {
        if (!probe)
            return err_set(e, LDIR_EFORMAT, what, 0, "%s: no w and h (the image size)", view);
        if (probe(ctx, s, v, &w, &h, e)) return e->code;
    }
    v->cam.w = w;
    v->cam.h = h;
    if ((r = tf_num(sc, "fl_x", view, what, &fx, e)) < 0) return e->code;
    if (!r) {
        if ((r = tf_num(sc, "camera_angle_x", view, what, &ax, e)) < 0) return e->code;
        if (!r) return err_set(e, LDIR_EFORMAT, what, 0, "%s: needs camera_angle_x or fl_x", view);
        if (tf_focal_from_angle(ax, w, "camera_angle_x", view, what, &fx, e)) return e->code;
    }
    if ((r = tf_num(sc, "fl_y", view, what, &fy, e)) < 0) return e->code;
    if (!r) {
        if ((r = tf_num(sc, "camera_angle_y", view, what, &ay, e)) < 0) return e->code;
        if (!r) fy = fx;
        else if (tf_focal_from_angle(ay, h, "camera_angle_y", view, what, &fy, e)) return e->code;
    }
    if (!(fx > 0 && fy > 0))
        return err_set(e, LDIR_ERANGE, what, 0, "%s: focal lengths %g, %g must be > 0", view, fx, fy);
    if ((r = tf_num(sc, "cx", view, what, &cx, e)) < 0) return e->code;
    if (!r) cx = 0.5 * w;
    if ((r = tf_num(sc, "cy", view, what, &cy, e)) < 0) return e->code;
    if (!r) cy = 0.5 * h;
    v->cam.fx = fx;
    v->cam.fy = fy;
    v->cam.cx = cx;
    v->cam.cy = cy;
    return 0;
}

/* A camera-to-world matrix between OpenGL camera axes (y up, looking down -z) and ldir's (y down,
 * z forward): the y and z columns negated (its own inverse). */
static m4 tf_flip_axes(m4 c2w)
{
    for (int r = 0; r < 3; r++)
        for (int c = 1; c < 3; c++) c2w.m[r][c] = -c2w.m[r][c];
    return c2w;
}

/* transform_matrix (c2w, OpenGL camera axes) -> v->cam's pose with ldir's camera axes. */
static int tf_pose(const cJSON *fr, const import_set *s, import_view *v, ldir_err *e)
{
    char field[IMPORT_NAME + 32];
    snprintf(field, sizeof field, "%s.transform_matrix", v->name);
    const cJSON *m = cJSON_GetObjectItemCaseSensitive(fr, "transform_matrix");
    if (!m) return err_set(e, LDIR_EFORMAT, s->what, 0, "%s: missing", field);
    double a[16];
    int rows = 0;
    const cJSON *row;
    if (!cJSON_IsArray(m)) rows = -1;
    else
        cJSON_ArrayForEach(row, m) {
            int cols = 0;
            const cJSON *x;
            if (rows >= 4 || !cJSON_IsArray(row)) {
                rows = -1;
                break;
            }
            cJSON_ArrayForEach(x, row) {
                if (cols >= 4 || !cJSON_IsNumber(x)) {
                    cols = -1;
                    break;
                }
                a[4 * rows + cols++] = x->valuedouble;
            }
            if (cols != 4) {
                rows = -1;
                break;
            }
            rows++;
        }
    if (rows != 4) return err_set(e, LDIR_EFORMAT, s->what, 0, "%s: expected 4 rows of 4 numbers", field);
    m4 c2w;
    if (import_rigid(a, s->what, field, &c2w, e)) return e->code;
    cam_set_pose(&v->cam, m4_rigid_inverse(tf_flip_axes(c2w)));
    return 0;
}

static int tf_path(const cJSON *fr, const char *key, const import_set *s, const import_view *v,
                   const char *dir, char *out, char *field, ldir_err *e)
{
    if (snprintf(field, IMPORT_NAME, "%s.%s", v->name, key) >= IMPORT_NAME) field[0] = 0;
    const cJSON *p = cJSON_GetObjectItemCaseSensitive(fr, key);
    if (!p) return err_set(e, LDIR_EFORMAT, s->what, 0, "%s: missing (ldir imports RGB-D views)", field);
    if (!cJSON_IsString(p) || !p->valuestring[0])
        return err_set(e, LDIR_EFORMAT, s->what, 0, "%s: expected a file name", field);
    const char *name = p->valuestring;
    int n = name[0] == '/' ? snprintf(out, DATASET_PATH_MAX, "%s", name)
                           : snprintf(out, DATASET_PATH_MAX, "%s/%s", dir, name);
    if (n < 0 || n >= DATASET_PATH_MAX) return err_set(e, LDIR_ERANGE, s->what, 0, "%s: path too long", field);
    return 0;
}

/* Where the parse stopped, as 1-based line and column. */
static void tf_line_col(const char *text, const char *at, int *line, int *col)
{
    *line = 1;
    *col = 1;
    for (const char *p = text; p < at; p++) {
        if (*p == '\n') {
            ++*line;
            *col = 1;
        } else ++*col;
    }
}

/* cJSON allocates through ldir's hooks (fault injection reaches it); a failed allocation is
 * remembered because cJSON reports it as a syntax error. Imports run on one thread. */
static int tf_oom;

static void *tf_malloc(size_t n)
{
    void *p = ldir_malloc(n);
    if (!p) tf_oom = 1;
    return p;
}

int transforms_parse(const char *text, size_t len, const char *what, const char *dir,
                     transforms_probe_fn probe, void *ctx, int flags, import_set *s, ldir_err *e)
{
    memset(s, 0, sizeof *s);
    snprintf(s->what, sizeof s->what, "%s", what);
    cJSON_Hooks hooks = {tf_malloc, ldir_free};
    cJSON_InitHooks(&hooks);
    tf_oom = 0;
    const char *end = NULL;
    cJSON *root = cJSON_ParseWithLengthOpts(text, len, &end, 0);
    int rc = 0;
    if (!root) {
        if (tf_oom) return err_set(e, LDIR_ENOMEM, what, 0, "out of memory for the JSON tree");
        if (!end || end < text || end > text + len) end = text + len;
        int line, col;
        tf_line_col(text, end, &line, &col);
        /* Python's json module writes NaN and Infinity, which JSON does not have */
        const size_t left = (size_t)(text + len - end);
        const char *p = end + (left && *end == '-');
        const int nonfinite = (size_t)(text + len - p) >= 3 &&
                              (!strncmp(p, "NaN", 3) || !strncmp(p, "Inf", 3) || !strncmp(p, "nan", 3) ||
                               !strncmp(p, "inf", 3));
        return err_set(e, LDIR_ESYNTAX, NULL, 0, "%s:%d:%d: JSON does not parse here%s", what, line,
                       col, nonfinite ? " (a NaN or infinite number: not a finite value)" : "");
    }
    const cJSON *frames = cJSON_GetObjectItemCaseSensitive(root, "frames"), *fr;
    int n = 0;
    if (!cJSON_IsObject(root)) {
        rc = err_set(e, LDIR_EFORMAT, what, 0, "expected a JSON object at the top");
        goto cleanup;
    }
    if (!cJSON_IsArray(frames)) {
        rc = err_set(e, LDIR_EFORMAT, what, 0, "frames: %s", frames ? "expected an array" : "missing");
        goto cleanup;
    }
    cJSON_ArrayForEach(fr, frames) n++;
    if (!n) {
        rc = err_set(e, LDIR_EFORMAT, what, 0, "frames: empty");
        goto cleanup;
    }
    if ((rc = import_set_alloc(s, n, e))) goto cleanup;
    int i = 0;
    cJSON_ArrayForEach(fr, frames) {
        import_view *v = &s->v[i];
        snprintf(v->name, sizeof v->name, "frames[%d]", i);
        if (!cJSON_IsObject(fr)) {
            rc = err_set(e, LDIR_EFORMAT, what, 0, "%s: expected an object", v->name);
            goto cleanup;
        }
        const tf_scope sc = {fr, root};
        v->depth_kind = IMPORT_DEPTH_EXR;
        if (!(flags & TRANSFORMS_CAMERAS) &&
            ((rc = tf_path(fr, "file_path", s, v, dir, v->color, v->color_field, e)) ||
             (rc = tf_path(fr, "depth_file_path", s, v, dir, v->depth, v->depth_field, e))))
            goto cleanup;
        if ((rc = tf_intrinsics(&sc, s, v, probe, ctx, e)) ||
            (rc = tf_pose(fr, s, v, e)))
            goto cleanup;
        i++;
    }
cleanup:
    cJSON_Delete(root);
    if (rc) import_set_free(s);
    return rc;
}

static int tf_probe_image(void *ctx, const import_set *s, const import_view *v, int *w, int *h,
                          ldir_err *e)
{
    (void)ctx;
    char path[DATASET_PATH_MAX];
    img im = {0};
    if (import_resolve_color(s, v, path, sizeof path, e) || img_probe(path, &im, e)) return e->code;
    *w = im.w;
    *h = im.h;
    if (im.w < 1 || im.h < 1 || im.w > CAM_MAX_RES || im.h > CAM_MAX_RES)
        return err_set(e, LDIR_ERANGE, path, 0, "image is %dx%d, not within 1..%d", im.w, im.h,
                       CAM_MAX_RES);
    return 0;
}

int transforms_read(const char *path, import_set *s, ldir_err *e)
{
    memset(s, 0, sizeof *s);
    lex L;
    if (lex_open(&L, path, TRANSFORMS_MAX_FILE, e)) return e->code;
    char dir[DATASET_PATH_MAX];
    const char *slash = strrchr(path, '/');
    if (!slash) snprintf(dir, sizeof dir, ".");
    else snprintf(dir, sizeof dir, "%.*s", (int)(slash == path ? 1 : slash - path), path);
    int rc = transforms_parse(L.buf, L.len, path, dir, tf_probe_image, NULL, 0, s, e);
    lex_close(&L);
    return rc;
}

int transforms_write_cams(const char *dir, const cam *cams, long n, ldir_err *e)
{
    char path[DATASET_PATH_MAX];
    if (fs_mkdirs(dir, e) || fs_join(path, sizeof path, dir, "transforms.json", e)) return e->code;
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    if (!f) return err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
    const cam *c0 = &cams[0];
    fprintf(f, "{\n  \"camera_angle_x\": %.17g,\n  \"fl_x\": %.17g, \"fl_y\": %.17g, \"cx\": %.17g, "
               "\"cy\": %.17g, \"w\": %d, \"h\": %d,\n  \"frames\": [\n",
            2 * atan(0.5 * c0->w / c0->fx), c0->fx, c0->fy, c0->cx, c0->cy, c0->w, c0->h);
    for (long k = 0; k < n; k++) {
        const cam *c = &cams[k];
        const m4 g = tf_flip_axes(c->c2w);
        fprintf(f, "    {\"file_path\": \"frame_%04ld\", \"fl_x\": %.17g, \"fl_y\": %.17g, \"cx\": %.17g, "
                   "\"cy\": %.17g, \"w\": %d, \"h\": %d,\n     \"transform_matrix\": [",
                k, c->fx, c->fy, c->cx, c->cy, c->w, c->h);
        for (int r = 0; r < 4; r++)
            fprintf(f, "[%.17g, %.17g, %.17g, %.17g]%s", g.m[r][0], g.m[r][1], g.m[r][2], g.m[r][3],
                    r < 3 ? ", " : "");
        fprintf(f, "]}%s\n", k + 1 < n ? "," : "");
    }
    fprintf(f, "  ]\n}\n");
    if (fclose(f)) {
        free(buf);
        return err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
    }
    int rc = fs_write_atomic(path, buf, len, e);
    free(buf);
    return rc;
}
