/* import.c: posed RGB-D views into a dataset (import.h; docs/import.md). The format readers only
 * say where things are; this file loads and checks the pixels, fits the turntable and writes. */
#include "capture/import.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/interrupt.h"
#include "core/le.h"
#include "core/log.h"
#include "image/image.h"

int import_set_alloc(import_set *s, int n, ldir_err *e)
{
    s->v = NULL;
    s->n = 0;
    if (n < 1 || n > DATASET_MAX_VIEWS)
        return err_set(e, LDIR_ERANGE, s->what, 0, "%d views is not in 1..%ld", n, DATASET_MAX_VIEWS);
    s->v = ldir_calloc((size_t)n, sizeof *s->v);
    if (!s->v) return err_set(e, LDIR_ENOMEM, s->what, 0, "out of memory for %d views", n);
    s->n = n;
    return 0;
}

void import_set_free(import_set *s)
{
    ldir_free(s->v);
    s->v = NULL;
    s->n = 0;
}

int import_rigid(const double *m16, const char *what, const char *field, m4 *out, ldir_err *e)
{
    for (int k = 0; k < 16; k++)
        if (!isfinite(m16[k]))
            return err_set(e, LDIR_ERANGE, what, 0, "%s: entry %d is not a finite number", field, k);
    for (int j = 0; j < 4; j++)
        if (m16[12 + j] != (j == 3 ? 1.0 : 0.0))
            return err_set(e, LDIR_EDEGENERATE, what, 0, "%s: last row must be 0 0 0 1", field);
    v3 c[3]; /* columns of the rotation */
    for (int a = 0; a < 3; a++) c[a] = v3_make(m16[a], m16[4 + a], m16[8 + a]);
    double worst = 0;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) worst = fmax(worst, fabs(v3_dot(c[a], c[b]) - (a == b)));
    if (!(worst <= IMPORT_RIGID_EPS) || !(v3_dot(v3_cross(c[0], c[1]), c[2]) > 0))
        return err_set(e, LDIR_EDEGENERATE, what, 0,
                       "%s is not rigid (a rotation and a translation; orthonormality off by %.3g, "
                       "tolerance %.3g%s)",
                       field, worst, IMPORT_RIGID_EPS,
                       v3_dot(v3_cross(c[0], c[1]), c[2]) > 0 ? "" : ", or a mirror");
    /* Gram-Schmidt: x, then y against x, z = x cross y */
    const v3 x = v3_norm(c[0]);
    const v3 y = v3_norm(v3_sub(c[1], v3_scale(x, v3_dot(x, c[1]))));
    const v3 z = v3_cross(x, y);
    *out = m4_identity();
    const v3 col[3] = {x, y, z};
    for (int a = 0; a < 3; a++) {
        out->m[0][a] = col[a].x;
        out->m[1][a] = col[a].y;
        out->m[2][a] = col[a].z;
    }
    for (int r = 0; r < 3; r++) out->m[r][3] = m16[4 * r + 3];
    return 0;
}

int import_resolve_color(const import_set *s, const import_view *v, char *out, size_t n,
                         ldir_err *e)
{
    static const char *const ext[] = {"", ".png", ".exr"};
    for (int k = 0; k < 3; k++) {
        if (snprintf(out, n, "%s%s", v->color, ext[k]) >= (int)n)
            return err_set(e, LDIR_ERANGE, s->what, 0, "%s: path too long", v->color_field);
        if (fs_exists(out) && !fs_is_dir(out)) return 0;
    }
    return err_set(e, LDIR_EMISSING, s->what, 0, "%s: no such file '%s' (also tried .png, .exr)",
                   v->color_field, v->color);
}

static int import_suffix_is(const char *name, const char *want)
{
    const char *dot = strrchr(name, '.');
    return strcmp(dot ? dot + 1 : name, want) == 0;
}

int import_depth_channel(const img *im)
{
    static const char *const pref[] = {"Z", "depth", "Depth", "V", "Y", "R"};
    for (int p = 0; p < 6; p++)
        for (int c = 0; c < im->nch; c++)
            if (import_suffix_is(im->ch[c], pref[p])) return c;
    return -1;
}

static int import_has_ext(const char *path, const char *ext)
{
    const size_t n = strlen(path), m = strlen(ext);
    return n > m && strcasecmp(path + n - m, ext) == 0;
}

/* Colour (and A = 0: no surface) into px, checked against the view's resolution. */
static int import_color(const import_set *s, const import_view *v, dataset_pixels *px,
                        unsigned char *cleared, ldir_err *e)
{
    char path[DATASET_PATH_MAX];
    if (import_resolve_color(s, v, path, sizeof path, e)) return e->code;
    img im = {0};
    if (img_read(path, &im, (size_t)v->cam.w * (size_t)v->cam.h, e)) {
        if (e->code == LDIR_ERANGE || e->code == LDIR_EFORMAT) {
            img probe = {0};
            if (!img_probe(path, &probe, NULL) && (probe.w != v->cam.w || probe.h != v->cam.h))
                return err_set(e, LDIR_EFORMAT, path, 0, "image is %dx%d, %s says %dx%d (%s)",
                               probe.w, probe.h, s->what, v->cam.w, v->cam.h, v->name);
        }
        return e->code;
    }
    int rc = 0;
    const int r = img_channel(&im, "R"), g = img_channel(&im, "G"), b = img_channel(&im, "B");
    const int y = img_channel(&im, "Y"), a = img_channel(&im, "A");
    const int linear = import_has_ext(path, ".exr");
    if (im.w != v->cam.w || im.h != v->cam.h) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "image is %dx%d, %s says %dx%d (%s)", im.w, im.h,
                     s->what, v->cam.w, v->cam.h, v->name);
        goto cleanup;
    }
    if ((r < 0 || g < 0 || b < 0) && y < 0) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "no colour channels (R, G, B or Y)");
        goto cleanup;
    }
    const size_t npx = (size_t)im.w * (size_t)im.h;
    for (size_t k = 0; k < npx; k++) {
        const float *p = im.px + k * (size_t)im.nch;
        for (int c = 0; c < 3; c++) {
            float val = p[r >= 0 && g >= 0 && b >= 0 ? (c == 0 ? r : c == 1 ? g : b) : y];
            if (!isfinite(val)) {
                rc = err_set(e, LDIR_ERANGE, path, 0, "pixel (%zu, %zu) has a colour that is not finite",
                             k % (size_t)im.w, k / (size_t)im.w);
                goto cleanup;
            }
            px->rgb[3 * k + (size_t)c] = linear ? val : img_srgb_decode(val);
        }
        cleared[k] = a >= 0 && !(p[a] > 0);
    }
cleanup:
    img_free(&im);
    return rc;
}


/* Read a COLMAP binary depth map (its mvs::Mat: the text header "W&H&C&", then W*H*C
 * little-endian floats, slice by slice, each row by row from the top: index
 * (c * H + y) * W + x) of one channel into depth (w * h, row 0 at the top). */
static int import_colmap_depth(const char *path, int w, int h, float *depth, ldir_err *e)
{
    FILE *f;
    if (fs_fopen_regular(path, &f, e)) return e->code; /* a FIFO or a device is refused, not waited on */
    long dim[3];
    int rc = 0;
    for (int k = 0; k < 3 && !rc; k++) { /* "W&H&C&": decimal numbers each ended by '&' */
        long val = 0;
        int c, digits = 0;
        while ((c = fgetc(f)) >= '0' && c <= '9' && digits < 9) {
            val = val * 10 + (c - '0');
            digits++;
        }
        if (c != '&' || digits == 0)
            rc = err_set(e, LDIR_EFORMAT, path, 0, "not a COLMAP depth map (expected a 'W&H&C&' header)");
        dim[k] = val;
    }
    if (!rc && (dim[0] != w || dim[1] != h || dim[2] != 1))
        rc = err_set(e, LDIR_EFORMAT, path, 0, "depth map is %ldx%ldx%ld, the camera says %dx%dx1",
                     dim[0], dim[1], dim[2], w, h);
    const size_t npx = (size_t)w * (size_t)h;
    for (size_t k = 0; k < npx && !rc; k++) { /* row major, like ldir's */
        uint8_t b[4];
        if (fread(b, 1, 4, f) != 4) {
            rc = err_set(e, LDIR_EFORMAT, path, 0, "file ends after %zu of %zu depths (truncated)", k, npx);
            break;
        }
        depth[k] = le_get_f32(b);
    }
    if (!rc && fgetc(f) != EOF)
        rc = err_set(e, LDIR_EFORMAT, path, 0, "unexpected bytes after the %dx%d depths", w, h);
    fclose(f);
    return rc;
}

/* Depth into px->depth (0 where there is no surface). */
static int import_depth(const import_set *s, const import_view *v, float *depth, ldir_err *e)
{
    if (!fs_exists(v->depth) || fs_is_dir(v->depth))
        return err_set(e, LDIR_EMISSING, s->what, 0, "%s: no such file '%s'", v->depth_field,
                       v->depth);
    if (v->depth_kind == IMPORT_DEPTH_COLMAP)
        return import_colmap_depth(v->depth, v->cam.w, v->cam.h, depth, e);
    img im = {0};
    if (img_read(v->depth, &im, (size_t)v->cam.w * (size_t)v->cam.h, e)) return e->code;
    int rc = 0;
    const int ch = import_depth_channel(&im);
    if (im.w != v->cam.w || im.h != v->cam.h)
        rc = err_set(e, LDIR_EFORMAT, v->depth, 0, "depth is %dx%d, %s says %dx%d (%s)", im.w, im.h,
                     s->what, v->cam.w, v->cam.h, v->name);
    else if (ch < 0)
        rc = err_set(e, LDIR_EFORMAT, v->depth, 0,
                     "no depth channel (one named Z, depth, V, Y or R)");
    else
        for (size_t k = 0; k < (size_t)im.w * (size_t)im.h; k++)
            depth[k] = im.px[k * (size_t)im.nch + (size_t)ch];
    img_free(&im);
    return rc;
}

/* One view: colour + depth -> TMP/dense/NNNN.exr in ldir's frame (camera lc). */
static int import_view_write(const import_set *s, const import_view *v, const cam *lc,
                             const char *out_exr, const img_write_opts *exr, ldir_err *e)
{
    dataset_pixels px = {0};
    unsigned char *cleared = NULL;
    float *depth = NULL;
    int rc = dataset_pixels_alloc(&px, v->cam.w, v->cam.h, 0, e);
    if (rc) return err_set(e, rc, s->what, 0, "%s: out of memory for a %dx%d view", v->name,
                           v->cam.w, v->cam.h);
    const size_t npx = (size_t)v->cam.w * (size_t)v->cam.h;
    cleared = ldir_calloc(npx, 1);
    depth = ldir_calloc(npx, sizeof *depth);
    if (!cleared || !depth) {
        rc = err_set(e, LDIR_ENOMEM, s->what, 0, "%s: out of memory", v->name);
        goto cleanup;
    }
    if ((rc = import_color(s, v, &px, cleared, e)) || (rc = import_depth(s, v, depth, e)))
        goto cleanup;
    for (size_t k = 0; k < npx; k++) {
        const double d = depth[k];
        if (d < 0) {
            rc = err_set(e, LDIR_ERANGE, v->depth, 0, "pixel (%zu, %zu): negative depth %g",
                         k % (size_t)px.w, k / (size_t)px.w, d);
            goto cleanup;
        }
        if (!(d > 0 && d < IMPORT_DEPTH_FAR) || cleared[k]) { /* no surface; NaN lands here too */
            px.rgb[3 * k] = px.rgb[3 * k + 1] = px.rgb[3 * k + 2] = 0;
            continue;
        }
        const v3 p = cam_unproject(lc, (double)(k % (size_t)px.w) + 0.5,
                                   (double)(k / (size_t)px.w) + 0.5, d);
        px.valid[k] = 1;
        px.depth[k] = (float)d;
        px.pos[3 * k] = (float)p.x;
        px.pos[3 * k + 1] = (float)p.y;
        px.pos[3 * k + 2] = (float)p.z;
    }
    rc = dataset_write_view(out_exr, &px, exr, e);
cleanup:
    dataset_pixels_free(&px);
    ldir_free(cleared);
    ldir_free(depth);
    return rc;
}

int import_write(const import_set *s, const char *out_dataset, const import_opts *o,
                 turntable *fit, ldir_err *e)
{
    char tmp[DATASET_PATH_MAX], file[DATASET_PATH_MAX];
    turntable t;
    cam *cams = ldir_calloc((size_t)s->n, sizeof *cams);
    const char **names = ldir_calloc((size_t)s->n, sizeof *names);
    if (fit) memset(fit, 0, sizeof *fit);
    if (!cams || !names) {
        ldir_free(cams);
        ldir_free(names);
        return err_set(e, LDIR_ENOMEM, s->what, 0, "out of memory for %d views", s->n);
    }
    for (int i = 0; i < s->n; i++) {
        cams[i] = s->v[i].cam;
        names[i] = s->v[i].name;
    }
    const turntable_opts to = {.sparse_every = o->sparse_every, .tolerance = o->tolerance,
                               .views_only = o->views_only};
    int rc = turntable_fit(cams, names, s->n, s->what, &to, &t, e);
    ldir_free(cams);
    ldir_free(names);
    if (rc) return rc;
    dataset ds;
    if ((rc = dataset_alloc(&ds, s->n, e))) {
        turntable_free(&t);
        return rc;
    }
    ds.has_source = 1;
    ds.source = t.source;
    ds.views_only = t.views_only;
    ds.ncircles = t.ncircles;
    memcpy(ds.circles, t.circles, sizeof t.circles);
    const m4 to_src = m4_rigid_inverse(t.source);
    for (int k = 0; k < s->n; k++) {
        dataset_view *dv = &ds.views[k];
        const import_view *v = &s->v[t.order[k]];
        dv->id = k;
        dv->circle = t.circle[k];
        dv->sparse = t.sparse[k];
        ds.nsparse += dv->sparse;
        dv->azimuth = t.azimuth[k];
        dv->cam = v->cam;
        cam_set_pose(&dv->cam, m4_mul(v->cam.w2c, to_src));
        snprintf(dv->file, sizeof dv->file, "dense/%04d.exr", k);
    }
    if ((rc = dataset_begin(out_dataset, o->force, tmp, sizeof tmp, e))) goto done;
    progress pg;
    progress_begin(&pg, "import", s->n);
    for (int k = 0; k < s->n && !rc; k++) {
        if (interrupt_pending()) {
            rc = err_set(e, LDIR_EINTERRUPTED, out_dataset, 0, "import interrupted");
            break;
        }
        if (!(rc = fs_join(file, sizeof file, tmp, ds.views[k].file, e)))
            rc = import_view_write(s, &s->v[t.order[k]], &ds.views[k].cam, file, &o->exr, e);
        progress_step(&pg, 1);
    }
    progress_end(&pg);
    if (!rc && o->scene_file && !(rc = fs_join(file, sizeof file, tmp, DATASET_SCENE, e)))
        rc = dataset_copy_file(o->scene_file, file, e);
    if (!rc && !(rc = fs_join(file, sizeof file, tmp, DATASET_INDEX, e)))
        rc = dataset_write_index(file, DATASET_MAGIC, &ds, e);
    if (!rc) rc = dataset_commit(tmp, out_dataset, o->force, e);
    if (rc) dataset_abort(tmp);
done:
    dataset_close(&ds);
    if (!rc && fit) *fit = t;
    else turntable_free(&t);
    return rc;
}
