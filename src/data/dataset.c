/* dataset.c: views.txt and the per-view EXRs, read and written (see dataset.h and
 * docs/dataset-format.md). The index is parsed once here, with every count, range and matrix
 * checked; nothing downstream parses it again. */
#include "data/dataset.h"

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "data/dsint.h"
#include "core/alloc.h"
#include "core/checksum.h"
#include "core/fsutil.h"
#include "core/lex.h"

/* The channels of a view EXR, in the order written. */
static const char *const dataset_channels[] = {"R", "G", "B", "A", "Z", "P.X", "P.Y", "P.Z",
                                               "N.X", "N.Y", "N.Z"};
#define DATASET_BASE_CH 8
#define DATASET_ALL_CH 11
/* A "view" line: view ID SET CIRCLE AZ W H FX FY CX CY M00..M33 FILE, then CRC in version 2 */
#define DATASET_VIEW_TOKENS 28
/* Last row of a rigid 4x4 must be 0 0 0 1 exactly up to this (text is %.17g). */
#define DATASET_ROW3_EPS 1e-12

static void dataset_dirname(const char *file, char *dir, size_t n)
{
    const char *slash = strrchr(file, '/');
    if (!slash) {
        snprintf(dir, n, ".");
        return;
    }
    size_t len = (size_t)(slash - file);
    if (len == 0) len = 1; /* "/views.txt" */
    if (len >= n) len = n - 1;
    memcpy(dir, file, len);
    dir[len] = 0;
}

/* Is the rotation block orthonormal with determinant +1 and the last row (0 0 0 1)? */
static int dataset_is_rigid(const m4 *m)
{
    for (int j = 0; j < 4; j++)
        if (fabs(m->m[3][j] - (j == 3 ? 1.0 : 0.0)) > DATASET_ROW3_EPS) return 0;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            double d = 0;
            for (int k = 0; k < 3; k++) d += m->m[a][k] * m->m[b][k];
            if (fabs(d - (a == b ? 1.0 : 0.0)) > DATASET_RIGID_EPS) return 0;
        }
    v3 r0 = {m->m[0][0], m->m[0][1], m->m[0][2]};
    v3 r1 = {m->m[1][0], m->m[1][1], m->m[1][2]};
    v3 r2 = {m->m[2][0], m->m[2][1], m->m[2][2]};
    return v3_dot(v3_cross(r0, r1), r2) > 0;
}

/* A relative path without "..": an index must not point outside its folder. */
static int dataset_safe_relpath(const char *p)
{
    if (p[0] == '/' || strlen(p) >= DATASET_PATH_MAX / 2) return 0;
    const char *s = p;
    while (*s) {
        const char *q = strchr(s, '/');
        size_t n = q ? (size_t)(q - s) : strlen(s);
        if (n == 2 && s[0] == '.' && s[1] == '.') return 0;
        if (!q) break;
        s = q + 1;
    }
    return 1;
}

int dataset_alloc(dataset *ds, int nviews, ldir_err *e)
{
    memset(ds, 0, sizeof *ds);
    if (nviews < 1 || nviews > DATASET_MAX_VIEWS)
        return err_set(e, LDIR_ERANGE, NULL, 0, "%d views is not in 1..%ld", nviews,
                       DATASET_MAX_VIEWS);
    ds->views = ldir_calloc((size_t)nviews, sizeof *ds->views);
    if (!ds->views) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for %d views", nviews);
    ds->nviews = nviews;
    return 0;
}

void dataset_close(dataset *ds)
{
    ldir_free(ds->views);
    ds->views = NULL;
    ds->nviews = 0;
}

static int dataset_parse_header(lex *L, const char *magic, int *version, ldir_err *e)
{
    if (!lex_next(L)) return lex_err(L, e, LDIR_EFORMAT, "empty file (expected '%s %d')", magic,
                                     DATASET_VERSION);
    if (!lex_is(L, 0, magic))
        return lex_err(L, e, LDIR_EFORMAT, "not an ldir index (expected '%s %d' on the first line)",
                       magic, DATASET_VERSION);
    long ver;
    if (lex_want(L, 2, magic, e) || lex_int(L, 1, "version", 0, 1000000, &ver, e)) return e->code;
    if (ver < DATASET_VERSION_MIN || ver > DATASET_VERSION)
        return lex_err(L, e, LDIR_EFORMAT, "unsupported version %ld (this ldir reads %d to %d)", ver,
                       DATASET_VERSION_MIN, DATASET_VERSION);
    *version = (int)ver;
    return 0;
}

static int dataset_parse_circle(lex *L, int idx, dataset_circle *c, ldir_err *e)
{
    long id, dense, every;
    if (!lex_is(L, 0, "circle")) return lex_err(L, e, LDIR_ESYNTAX, "expected 'circle' line %d", idx);
    if (lex_want(L, 6, "circle", e) || lex_int(L, 1, "circle index", idx, idx, &id, e) ||
        lex_num(L, 2, "radius", &c->radius, e) || lex_num(L, 3, "height", &c->height, e) ||
        lex_int(L, 4, "dense views", 1, SCENE_MAX_DENSE, &dense, e) ||
        lex_int(L, 5, "sparse_every", 1, SCENE_MAX_DENSE, &every, e))
        return e->code;
    if (!(c->radius > 0)) return lex_err(L, e, LDIR_ERANGE, "circle radius %g is not > 0", c->radius);
    c->dense = (int)dense;
    c->sparse_every = (int)every;
    return 0;
}

static int dataset_parse_view(lex *L, int idx, const dataset *ds, const char *dir, dataset_view *v,
                              ldir_err *e)
{
    long id, circle, w, h;
    if (!lex_is(L, 0, "view")) return lex_err(L, e, LDIR_ESYNTAX, "expected 'view' line %d", idx);
    if (lex_want(L, DATASET_VIEW_TOKENS + ds->has_sums, "view", e) ||
        lex_int(L, 1, "view id", 0, LONG_MAX, &id, e))
        return e->code;
    if (id != idx) return lex_err(L, e, LDIR_ERANGE, "view id %ld out of order (expected %d)", id, idx);
    v->id = idx;
    v->line = L->line;
    if (lex_is(L, 2, "sparse")) v->sparse = 1;
    else if (lex_is(L, 2, "dense")) v->sparse = 0;
    else return lex_err(L, e, LDIR_ESYNTAX, "set must be 'dense' or 'sparse', got '%s'", L->tok[2]);
    if (lex_int(L, 3, "circle", 0, ds->ncircles - 1, &circle, e) ||
        lex_num(L, 4, "azimuth", &v->azimuth, e) ||
        lex_int(L, 5, "width", 1, CAM_MAX_RES, &w, e) ||
        lex_int(L, 6, "height", 1, CAM_MAX_RES, &h, e) || lex_num(L, 7, "fx", &v->cam.fx, e) ||
        lex_num(L, 8, "fy", &v->cam.fy, e) || lex_num(L, 9, "cx", &v->cam.cx, e) ||
        lex_num(L, 10, "cy", &v->cam.cy, e))
        return e->code;
    v->circle = (int)circle;
    if (!(v->azimuth >= 0 && v->azimuth < 360))
        return lex_err(L, e, LDIR_ERANGE, "azimuth %g is not in [0, 360)", v->azimuth);
    if (!(v->cam.fx > 0 && v->cam.fy > 0))
        return lex_err(L, e, LDIR_ERANGE, "focal lengths %g %g must be > 0", v->cam.fx, v->cam.fy);
    v->cam.w = (int)w;
    v->cam.h = (int)h;
    m4 m;
    for (int k = 0; k < 16; k++)
        if (lex_num(L, 11 + k, "matrix entry", &m.m[k / 4][k % 4], e)) return e->code;
    if (!dataset_is_rigid(&m))
        return lex_err(L, e, LDIR_EDEGENERATE,
                       "world-to-camera matrix is not rigid (rotation + translation)");
    cam_set_pose(&v->cam, m);
    if (!ds->views_only && dsint_check_azimuth(L, v, &ds->circles[v->circle], e)) return e->code;
    if (ds->has_sums && cksum_parse(L->tok[28], &v->crc))
        return lex_err(L, e, LDIR_ESYNTAX, "expected the file's checksum (%d hex digits), got '%s'",
                       CKSUM_HEX_LEN, L->tok[28]);
    const char *file = L->tok[27];
    if (!dataset_safe_relpath(file))
        return lex_err(L, e, LDIR_ERANGE, "file '%s' must be a relative path inside the folder", file);
    snprintf(v->file, sizeof v->file, "%s", file);
    if (fs_join(v->path, sizeof v->path, dir, file, e)) return lex_err(L, e, LDIR_ERANGE, "path too long");
    return 0;
}

static int dataset_cmp_file(const void *a, const void *b)
{
    const dataset_view *x = *(const dataset_view *const *)a, *y = *(const dataset_view *const *)b;
    int c = strcmp(x->file, y->file);
    return c ? c : (x->id > y->id) - (x->id < y->id);
}

/* No two views name one file (sorted by name: n log n for the largest index). */
static int dataset_unique_files(const dataset *ds, const char *file, ldir_err *e)
{
    const dataset_view **by = ldir_malloc((size_t)ds->nviews * sizeof *by);
    if (!by) return err_set(e, LDIR_ENOMEM, file, 0, "out of memory for %d views", ds->nviews);
    for (int i = 0; i < ds->nviews; i++) by[i] = &ds->views[i];
    qsort(by, (size_t)ds->nviews, sizeof *by, dataset_cmp_file);
    int rc = 0;
    for (int i = 1; i < ds->nviews && !rc; i++)
        if (strcmp(by[i - 1]->file, by[i]->file) == 0)
            rc = err_set(e, LDIR_ERANGE, file, by[i]->line, "view %d names %s, as view %d does",
                         by[i]->id, by[i]->file, by[i - 1]->id);
    ldir_free(by);
    return rc;
}

int dataset_read_index(const char *file, const char *magic, dataset *ds, ldir_err *e)
{
    memset(ds, 0, sizeof *ds);
    dataset_dirname(file, ds->dir, sizeof ds->dir);
    lex L;
    if (lex_open(&L, file, LEX_MAX_FILE, e)) return e->code;
    /* the index's own checksum covers its bytes up to its last line, taken before lexing cuts them */
    size_t sum_at = 0;
    const uint32_t sum_have = dsint_index_sum(L.buf, L.len, &sum_at);
    int version = 0;
    int rc = dataset_parse_header(&L, magic, &version, e);
    long n;
    int views_line = 0;
    if (rc) goto cleanup;
    ds->has_sums = version >= 2;
    int have = lex_next(&L);
    if (have && lex_is(&L, 0, "source")) {
        if ((rc = lex_want(&L, 17, "source", e))) goto cleanup;
        for (int k = 0; k < 16; k++)
            if ((rc = lex_num(&L, 1 + k, "source matrix entry", &ds->source.m[k / 4][k % 4], e)))
                goto cleanup;
        if (!dataset_is_rigid(&ds->source)) {
            rc = lex_err(&L, e, LDIR_EDEGENERATE, "source matrix is not rigid (rotation + translation)");
            goto cleanup;
        }
        ds->has_source = 1;
        have = lex_next(&L);
    }
    if (have && lex_is(&L, 0, "views-only")) {
        if ((rc = lex_want(&L, 1, "views-only", e))) goto cleanup;
        ds->views_only = 1;
        have = lex_next(&L);
    }
    if (!have || !lex_is(&L, 0, "circles")) {
        rc = lex_err(&L, e, LDIR_ESYNTAX, "expected 'circles N'");
        goto cleanup;
    }
    if ((rc = lex_want(&L, 2, "circles", e)) ||
        (rc = lex_int(&L, 1, "circles", 1, SCENE_MAX_RIGS, &n, e)))
        goto cleanup;
    ds->ncircles = (int)n;
    for (int c = 0; c < ds->ncircles; c++) {
        if (!lex_next(&L)) {
            rc = lex_err(&L, e, LDIR_EFORMAT, "file ends before circle %d", c);
            goto cleanup;
        }
        if ((rc = dataset_parse_circle(&L, c, &ds->circles[c], e))) goto cleanup;
    }
    if (!lex_next(&L) || !lex_is(&L, 0, "views")) {
        rc = lex_err(&L, e, LDIR_ESYNTAX, "expected 'views N'");
        goto cleanup;
    }
    if ((rc = lex_want(&L, 2, "views", e)) ||
        (rc = lex_int(&L, 1, "views", 1, DATASET_MAX_VIEWS, &n, e)))
        goto cleanup;
    views_line = L.line;
    long want = 0;
    for (int c = 0; c < ds->ncircles; c++) want += ds->circles[c].dense;
    if (n != want) {
        rc = lex_err(&L, e, LDIR_ERANGE, "%ld views, but the circles have %ld", n, want);
        goto cleanup;
    }
    ds->views = ldir_calloc((size_t)n, sizeof *ds->views);
    if (!ds->views) {
        rc = lex_err(&L, e, LDIR_ENOMEM, "out of memory for %ld views", n);
        goto cleanup;
    }
    ds->nviews = (int)n;
    int per_circle[SCENE_MAX_RIGS] = {0};
    for (int i = 0; i < ds->nviews; i++) {
        if (!lex_next(&L) || (ds->has_sums && lex_is(&L, 0, "checksum"))) {
            rc = err_set(e, LDIR_EFORMAT, file, views_line, "%d views declared, file ends after %d",
                         ds->nviews, i);
            goto cleanup;
        }
        if ((rc = dataset_parse_view(&L, i, ds, ds->dir, &ds->views[i], e))) goto cleanup;
        const dataset_view *v = &ds->views[i];
        const int k = per_circle[v->circle]++, every = ds->circles[v->circle].sparse_every;
        if (v->sparse != (k % every == 0)) { /* the set is every K-th view of its circle */
            rc = lex_err(&L, e, LDIR_ERANGE, "view %d is %s, but it is view %d of circle %d (sparse_every %d)",
                         i, v->sparse ? "sparse" : "dense", k, v->circle, every);
            goto cleanup;
        }
        ds->nsparse += v->sparse;
    }
    const int more = lex_next(&L);
    if (more && !(ds->has_sums && lex_is(&L, 0, "checksum"))) {
        rc = lex_err(&L, e, LDIR_EFORMAT, "more view lines than 'views %d' says", ds->nviews);
        goto cleanup;
    }
    uint32_t sum_want = 0;
    if (ds->has_sums && (rc = dsint_parse_index_sum(&L, more, sum_at, &sum_want, e))) goto cleanup;
    for (int c = 0; c < ds->ncircles; c++)
        if (per_circle[c] != ds->circles[c].dense) {
            rc = err_set(e, LDIR_ERANGE, file, views_line, "circle %d has %d views, its line says %d",
                         c, per_circle[c], ds->circles[c].dense);
            goto cleanup;
        }
    rc = dataset_unique_files(ds, file, e);
    /* last: an edit that breaks a rule is named at its line, one that keeps them all fails here */
    if (!rc && ds->has_sums && sum_want != sum_have)
        rc = err_set(e, LDIR_EFORMAT, file, 0, "checksum mismatch (index says %08x, file has %08x)",
                     (unsigned)sum_want, (unsigned)sum_have);
cleanup:
    lex_close(&L);
    if (rc) dataset_close(ds);
    return rc;
}

static int dataset_ident_read(const char *dir, const char *index, dataset_ident *id)
{
    struct stat sd, si;
    if (stat(dir, &sd) != 0 || stat(index, &si) != 0) return -1;
    *id = (dataset_ident){.set = 1, .dir_dev = (uint64_t)sd.st_dev, .dir_ino = (uint64_t)sd.st_ino,
                          .index_ino = (uint64_t)si.st_ino, .index_size = (int64_t)si.st_size,
                          .index_mtime_s = (int64_t)si.st_mtim.tv_sec,
                          .index_mtime_ns = (int64_t)si.st_mtim.tv_nsec};
    return 0;
}

int dataset_unchanged(const dataset *ds, ldir_err *e)
{
    if (!ds->ident.set) return 0;
    char index[DATASET_PATH_MAX];
    dataset_ident now;
    if (fs_join(index, sizeof index, ds->dir, DATASET_INDEX, e)) return e->code;
    const dataset_ident *was = &ds->ident;
    if (dataset_ident_read(ds->dir, index, &now) != 0 || now.dir_dev != was->dir_dev ||
        now.dir_ino != was->dir_ino || now.index_ino != was->index_ino ||
        now.index_size != was->index_size || now.index_mtime_s != was->index_mtime_s ||
        now.index_mtime_ns != was->index_mtime_ns)
        return err_set(e, LDIR_EIO, ds->dir, 0,
                       "changed while in use (the folder or its %s was replaced after it was opened): "
                       "views of two datasets would mix; run again", DATASET_INDEX);
    return 0;
}

int dataset_open(const char *dir, dataset *ds, ldir_err *e)
{
    char file[DATASET_PATH_MAX];
    if (fs_join(file, sizeof file, dir, DATASET_INDEX, e)) return e->code;
    if (!fs_is_dir(dir)) return err_set(e, LDIR_EMISSING, dir, 0, "no such dataset folder");
    dataset_ident id;
    if (dataset_ident_read(dir, file, &id) != 0) /* before the read: a change during it shows too */
        return err_set(e, LDIR_EMISSING, file, 0, "cannot stat: %s", strerror(errno));
    if (dataset_read_index(file, DATASET_MAGIC, ds, e)) return e->code;
    snprintf(ds->dir, sizeof ds->dir, "%s", dir);
    ds->ident = id;
    for (int i = 0; i < ds->nviews; i++)
        if (fs_join(ds->views[i].path, sizeof ds->views[i].path, dir, ds->views[i].file, e)) {
            dataset_close(ds);
            return e->code;
        }
    for (int i = 0; i < ds->nviews; i++)
        if (!fs_exists(ds->views[i].path)) {
            err_set(e, LDIR_EMISSING, file, ds->views[i].line, "view %d: file %s is missing", i,
                    ds->views[i].file);
            dataset_close(ds);
            return LDIR_EMISSING;
        }
    return 0;
}

int dataset_write_index(const char *file, const char *magic, const dataset *ds, ldir_err *e)
{
    /* A number is at most 24 bytes in %.17g ("-1.2345678901234567e+308"): 27 of them, the
     * words and the file name bound a view line; size the buffer once. */
    size_t cap;
    if (alloc_size3((size_t)ds->ncircles + 8, 256, 1, &cap))
        return err_set(e, LDIR_ERANGE, file, 0, "too many circles");
    for (int i = 0; i < ds->nviews; i++) cap += 27 * 25 + 32 + strlen(ds->views[i].file);
    cap += 16 * 25 + 96; /* the source line */
    const int sums = strcmp(magic, DATASET_MAGIC) == 0; /* views.txt: version 2, with checksums */
    cap += (size_t)ds->nviews * (CKSUM_HEX_LEN + 1) + 64;
    char dir[DATASET_PATH_MAX], view[DATASET_PATH_MAX];
    dataset_dirname(file, dir, sizeof dir);
    char *buf = ldir_malloc(cap);
    if (!buf) return err_set(e, LDIR_ENOMEM, file, 0, "out of memory");
    size_t n = 0;
    int rc = 0;
#define DS_PUT(...) n += (size_t)snprintf(buf + n, cap - n, __VA_ARGS__)
    DS_PUT("%s %d\n", magic, sums ? DATASET_VERSION : DATASET_POSES_VERSION);
    if (ds->has_source) {
        DS_PUT("# source M(16, row-major): the source's world -> ldir's, p_ldir = M p_source\nsource");
        for (int k = 0; k < 16; k++) DS_PUT(" %.17g", ds->source.m[k / 4][k % 4]);
        DS_PUT("\n");
    }
    if (ds->views_only)
        DS_PUT("# views off their sampling circles: for the view-based render modes only\nviews-only\n");
    DS_PUT("# circle INDEX RADIUS HEIGHT DENSE SPARSE_EVERY\n");
    DS_PUT("circles %d\n", ds->ncircles);
    for (int c = 0; c < ds->ncircles; c++)
        DS_PUT("circle %d %.17g %.17g %d %d\n", c, ds->circles[c].radius, ds->circles[c].height,
               ds->circles[c].dense, ds->circles[c].sparse_every);
    DS_PUT("# view ID SET CIRCLE AZIMUTH W H FX FY CX CY W2C(16, row-major) FILE%s\n",
           sums ? " CRC32(FILE)" : "");
    DS_PUT("views %d\n", ds->nviews);
    for (int i = 0; i < ds->nviews && n < cap && !rc; i++) {
        const dataset_view *v = &ds->views[i];
        DS_PUT("view %d %s %d %.17g %d %d %.17g %.17g %.17g %.17g", v->id,
               v->sparse ? "sparse" : "dense", v->circle, v->azimuth, v->cam.w, v->cam.h, v->cam.fx,
               v->cam.fy, v->cam.cx, v->cam.cy);
        for (int k = 0; k < 16; k++) DS_PUT(" %.17g", v->cam.w2c.m[k / 4][k % 4]);
        DS_PUT(" %s", v->file);
        uint32_t crc = 0;
        if (sums && !(rc = fs_join(view, sizeof view, dir, v->file, e)) &&
            !(rc = cksum_file(view, &crc, NULL, e)))
            DS_PUT(" %08x", (unsigned)crc);
        DS_PUT("\n");
    }
    if (sums && !rc) DS_PUT("checksum %08x\n", (unsigned)cksum_update(0, buf, n));
#undef DS_PUT
    LDIR_ASSERT(n < cap);
    if (!rc) rc = fs_write_atomic(file, buf, n, e);
    ldir_free(buf);
    return rc;
}

int dataset_pixels_alloc(dataset_pixels *p, int w, int h, int with_normals, ldir_err *e)
{
    memset(p, 0, sizeof *p);
    size_t n1, n3;
    if (w < 1 || h < 1 || alloc_size3((size_t)w, (size_t)h, 3 * sizeof(float), &n3) ||
        alloc_size3((size_t)w, (size_t)h, sizeof(float), &n1))
        return err_set(e, LDIR_ERANGE, NULL, 0, "bad view size %dx%d", w, h);
    p->w = w;
    p->h = h;
    p->rgb = ldir_calloc(n3, 1);
    p->pos = ldir_calloc(n3, 1);
    p->depth = ldir_calloc(n1, 1);
    p->valid = ldir_calloc((size_t)w * (size_t)h, 1);
    if (with_normals) p->nrm = ldir_calloc(n3, 1);
    if (!p->rgb || !p->pos || !p->depth || !p->valid || (with_normals && !p->nrm)) {
        dataset_pixels_free(p);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for a %dx%d view", w, h);
    }
    return 0;
}

void dataset_pixels_free(dataset_pixels *p)
{
    ldir_free(p->rgb);
    ldir_free(p->pos);
    ldir_free(p->depth);
    ldir_free(p->valid);
    ldir_free(p->nrm);
    memset(p, 0, sizeof *p);
}

int dataset_write_view(const char *path, const dataset_pixels *p, const img_write_opts *opts,
                       ldir_err *e)
{
    img im;
    int nch = p->nrm ? DATASET_ALL_CH : DATASET_BASE_CH;
    if (dsint_check_pixels(p, path, e)) return e->code;
    if (img_alloc(&im, p->w, p->h, nch, dataset_channels, e)) return e->code;
    size_t npx = (size_t)p->w * (size_t)p->h;
    for (size_t k = 0; k < npx; k++) {
        float *o = im.px + k * (size_t)nch;
        if (!p->valid[k]) continue; /* img_alloc zeroed: A = RGB = Z = P = 0 where invalid */
        for (int c = 0; c < 3; c++) {
            o[c] = p->rgb[3 * k + (size_t)c];
            o[5 + c] = p->pos[3 * k + (size_t)c];
            if (p->nrm) o[8 + c] = p->nrm[3 * k + (size_t)c];
        }
        o[3] = 1.0f;
        o[4] = p->depth[k];
    }
    int rc = img_write(path, &im, opts, e);
    img_free(&im);
    return rc;
}

/* One open per view: img_read is told the resolution views.txt promises, so a larger (or hostile)
 * header is refused before any pixel is allocated. Only then, on that rare path, is the file probed
 * again to name its real size in the message. A smaller image reads and fails the check below. */
int dataset_load_view(const dataset *ds, int i, dataset_pixels *out, ldir_err *e)
{
    LDIR_ASSERT(i >= 0 && i < ds->nviews);
    memset(out, 0, sizeof *out);
    const dataset_view *v = &ds->views[i];
    const char *path = v->path;
    img im = {0};
    if (ds->has_sums && cksum_verify(path, v->crc, e)) {
        ldir_err e2 = {0}; /* a file of another dataset swapped in: say that instead */
        if (dataset_unchanged(ds, &e2)) *e = e2;
        return e->code;
    }
    int rc = img_read(path, &im, (size_t)v->cam.w * (size_t)v->cam.h, e);
    if (rc == LDIR_ERANGE) {
        img hdr = {0};
        ldir_err e2 = {0};
        if (img_probe(path, &hdr, &e2) == 0 && (hdr.w != v->cam.w || hdr.h != v->cam.h))
            return err_set(e, LDIR_EFORMAT, path, 0, "resolution %dx%d, %s says %dx%d", hdr.w,
                           hdr.h, DATASET_INDEX, v->cam.w, v->cam.h);
    }
    if (rc) return rc;
    if ((rc = dataset_unchanged(ds, e))) goto cleanup;
    int ch[DATASET_ALL_CH];
    int nfound_n = 0;
    if (im.w != v->cam.w || im.h != v->cam.h) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "resolution %dx%d, %s says %dx%d", im.w, im.h,
                     DATASET_INDEX, v->cam.w, v->cam.h);
        goto cleanup;
    }
    for (int c = 0; c < DATASET_ALL_CH; c++) {
        ch[c] = img_channel(&im, dataset_channels[c]);
        if (c < DATASET_BASE_CH && ch[c] < 0) {
            rc = err_set(e, LDIR_EFORMAT, path, 0, "channel %s is missing", dataset_channels[c]);
            goto cleanup;
        }
        if (c >= DATASET_BASE_CH && ch[c] >= 0) nfound_n++;
    }
    if (nfound_n != 0 && nfound_n != 3) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "normals need all of N.X, N.Y, N.Z");
        goto cleanup;
    }
    if (dataset_pixels_alloc(out, im.w, im.h, nfound_n == 3, e)) { /* the message names the file */
        rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory for a %dx%d view", im.w, im.h);
        goto cleanup;
    }
    for (int y = 0; y < im.h; y++)
        for (int x = 0; x < im.w; x++) {
            size_t k = (size_t)y * (size_t)im.w + (size_t)x;
            const float *s = im.px + k * (size_t)im.nch;
            float a = s[ch[3]];
            if (a != 0.0f && a != 1.0f) {
                rc = err_set(e, LDIR_ERANGE, path, 0, "pixel (%d, %d): A = %g, must be 0 or 1", x, y,
                             (double)a);
                goto cleanup;
            }
            if (a == 0.0f) continue;
            int nc = out->nrm ? DATASET_ALL_CH : DATASET_BASE_CH;
            for (int c = 0; c < nc; c++)
                if (!isfinite(s[ch[c]])) {
                    rc = err_set(e, LDIR_ERANGE, path, 0, "pixel (%d, %d): %s is not finite", x, y,
                                 dataset_channels[c]);
                    goto cleanup;
                }
            if (!(s[ch[4]] > 0 && s[ch[4]] <= 2 * DATASET_MAX_COORD)) {
                rc = err_set(e, LDIR_ERANGE, path, 0, "pixel (%d, %d): depth %g is not in (0, %g]", x, y,
                             (double)s[ch[4]], 2 * DATASET_MAX_COORD);
                goto cleanup;
            }
            /* physical ranges: a flipped bit in a float (R = 2.9e38) must not reach a frame */
            for (int c = 0; c < 3; c++) {
                const double col = s[ch[c]], p = s[ch[5 + c]];
                if (!(col >= -DATASET_COLOR_EPS && col <= 1 + DATASET_COLOR_EPS)) {
                    rc = err_set(e, LDIR_ERANGE, path, 0, "pixel (%d, %d): %s = %g is not in [0, 1]", x, y,
                                 dataset_channels[c], col);
                    goto cleanup;
                }
                if (!(fabs(p) <= DATASET_MAX_COORD)) {
                    rc = err_set(e, LDIR_ERANGE, path, 0, "pixel (%d, %d): %s = %g is more than %g metres out",
                                 x, y, dataset_channels[5 + c], p, DATASET_MAX_COORD);
                    goto cleanup;
                }
            }
            out->valid[k] = 1;
            out->depth[k] = s[ch[4]];
            for (int c = 0; c < 3; c++) {
                out->rgb[3 * k + (size_t)c] = s[ch[c]];
                out->pos[3 * k + (size_t)c] = s[ch[5 + c]];
                if (out->nrm) out->nrm[3 * k + (size_t)c] = s[ch[8 + c]];
            }
        }
cleanup:
    img_free(&im);
    if (rc) dataset_pixels_free(out);
    return rc;
}

#define DATASET_FNV_OFFSET 14695981039346656037ULL
#define DATASET_FNV_PRIME 1099511628211ULL

static uint64_t dataset_fnv(uint64_t h, const unsigned char *b, size_t n)
{
    for (size_t i = 0; i < n; i++) h = (h ^ b[i]) * DATASET_FNV_PRIME;
    return h;
}

/* h over the file's bytes (a missing file: if optional, its absence is hashed as one 0 byte). */
static int dataset_fnv_file(const char *path, int optional, uint64_t *h, ldir_err *e)
{
    if (optional && !fs_exists(path)) {
        const unsigned char none = 0;
        *h = dataset_fnv(*h, &none, 1);
        return 0;
    }
    FILE *f;
    int rc = fs_fopen_regular(path, &f, e);
    if (rc) return rc;
    unsigned char buf[16384];
    size_t n, total = 0;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0 && total <= LEX_MAX_FILE) {
        *h = dataset_fnv(*h, buf, n);
        total += n;
    }
    const int bad = ferror(f) != 0;
    fclose(f);
    if (bad) return err_set(e, LDIR_EIO, path, 0, "read error");
    if (total > LEX_MAX_FILE) return err_set(e, LDIR_ERANGE, path, 0, "file is larger than %zu bytes", LEX_MAX_FILE);
    return 0;
}

int dataset_fingerprint(const dataset *ds, uint64_t *out, ldir_err *e)
{
    char path[DATASET_PATH_MAX];
    uint64_t h = DATASET_FNV_OFFSET;
    int rc;
    if ((rc = fs_join(path, sizeof path, ds->dir, DATASET_INDEX, e)) || (rc = dataset_fnv_file(path, 0, &h, e)) ||
        (rc = fs_join(path, sizeof path, ds->dir, DATASET_SCENE, e)) || (rc = dataset_fnv_file(path, 1, &h, e)))
        return rc;
    for (int i = 0; i < ds->nviews; i++) {
        struct stat st;
        if (stat(ds->views[i].path, &st) != 0)
            return err_set(e, LDIR_EMISSING, ds->views[i].path, 0, "cannot stat: %s", strerror(errno));
        unsigned char b[8];
        for (int k = 0; k < 8; k++) b[k] = (unsigned char)((uint64_t)st.st_size >> (8 * k));
        h = dataset_fnv(h, b, 8);
    }
    *out = h;
    return 0;
}

int dataset_check_views(const dataset *ds, int sparse_only, ldir_err *e)
{
    for (int i = 0; i < ds->nviews; i++) {
        const dataset_view *v = &ds->views[i];
        if (sparse_only && !v->sparse) continue;
        if (!ds->has_sums) { /* nothing to verify the file against: read it whole */
            dataset_pixels px;
            if (dataset_load_view(ds, i, &px, e)) return e->code;
            dataset_pixels_free(&px);
            continue;
        }
        if (cksum_verify(v->path, v->crc, e)) return e->code;
        img hdr = {0};
        int rc = img_probe(v->path, &hdr, e);
        if (rc) return rc;
        if (hdr.w != v->cam.w || hdr.h != v->cam.h)
            return err_set(e, LDIR_EFORMAT, v->path, 0, "resolution %dx%d, %s says %dx%d", hdr.w, hdr.h,
                           DATASET_INDEX, v->cam.w, v->cam.h);
        for (int c = 0; c < DATASET_BASE_CH; c++)
            if (img_channel(&hdr, dataset_channels[c]) < 0)
                return err_set(e, LDIR_EFORMAT, v->path, 0, "channel %s is missing", dataset_channels[c]);
    }
    return 0;
}

int64_t dataset_bytes(const dataset *ds, int sparse_only)
{
    int64_t sum = 0;
    for (int i = 0; i < ds->nviews; i++) {
        if (sparse_only && !ds->views[i].sparse) continue;
        struct stat st;
        if (stat(ds->views[i].path, &st) != 0) return -1;
        sum += (int64_t)st.st_size;
    }
    return sum;
}

/* dir without trailing slashes into out. */
static int dataset_clean_dir(const char *dir, char *out, size_t n, ldir_err *e)
{
    size_t len = strlen(dir);
    while (len > 1 && dir[len - 1] == '/') len--;
    if (len == 0 || len >= n) return err_set(e, LDIR_ERANGE, dir, 0, "bad output folder name");
    memcpy(out, dir, len);
    out[len] = 0;
    return 0;
}

int dataset_begin(const char *dir, int force, char *tmp, size_t n, ldir_err *e)
{
    char clean[DATASET_PATH_MAX];
    if (dataset_clean_dir(dir, clean, sizeof clean, e)) return e->code;
    if (fs_exists(clean) && !force)
        return err_set(e, LDIR_EIO, clean, 0, "already exists (use --force to replace it)");
    if (fs_tmp_name(clean, tmp, n, e)) return e->code;
    fs_remove_tree(tmp); /* a leftover of an earlier run with the same pid */
    return fs_mkdirs(tmp, e);
}

int dataset_commit(const char *tmp, const char *dir, int force, ldir_err *e)
{
    char clean[DATASET_PATH_MAX];
    if (dataset_clean_dir(dir, clean, sizeof clean, e)) return e->code;
    if (fs_exists(clean) && !force)
        return err_set(e, LDIR_EIO, clean, 0, "already exists (use --force to replace it)");
    /* DATASET is always either the old or the new one (fs_swap_dir: an atomic exchange). */
    return fs_swap_dir(tmp, clean, e);
}

void dataset_abort(const char *tmp)
{
    if (tmp && tmp[0]) fs_remove_tree(tmp);
}

int dataset_copy_file(const char *from, const char *to, ldir_err *e)
{
    FILE *f;
    int rc = fs_fopen_regular(from, &f, e);
    if (rc) return rc;
    char *buf = NULL;
    size_t len = 0, cap = 0;
    for (;;) {
        if (len == cap) {
            if (cap >= LEX_MAX_FILE) {
                rc = err_set(e, LDIR_ERANGE, from, 0, "file is larger than %zu bytes", LEX_MAX_FILE);
                goto cleanup;
            }
            if (ldir_grow((void **)&buf, &cap, cap + 1, 1, 65536)) {
                rc = err_set(e, LDIR_ENOMEM, from, 0, "out of memory");
                goto cleanup;
            }
        }
        size_t got = fread(buf + len, 1, cap - len, f);
        len += got;
        if (got == 0) break;
    }
    if (ferror(f)) {
        rc = err_set(e, LDIR_EIO, from, 0, "read error");
        goto cleanup;
    }
    rc = fs_write_atomic(to, buf ? buf : "", len, e);
cleanup:
    ldir_free(buf);
    fclose(f);
    return rc;
}
