/* rangemap.c: the thesis's colour map + range map files (4.3.1), read, written, imported.
 * Treat every file as hostile: sizes are checked before allocating, every number is validated. */
#include "capture/rangemap.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/interrupt.h"
#include "core/lex.h"
#include "core/log.h"

/* Longest token a range map may hold ("-1.23456789e+10" is 15): longer is not a number. */
#define RANGEMAP_TOKEN_MAX 64
/* Bytes a written number can take: %.9g of a float plus a blank. */
#define RANGEMAP_NUM_BYTES 18
#define PPM_HEADER_MAX 256

int rangemap_alloc(rangemap *rm, int rows, int cols, ldir_err *e)
{
    memset(rm, 0, sizeof *rm);
    size_t n1, n3;
    if (rows < 1 || cols < 1 || rows > CAM_MAX_RES || cols > CAM_MAX_RES ||
        alloc_size3((size_t)rows, (size_t)cols, 1, &n1) ||
        alloc_size3((size_t)rows * (size_t)cols, 3, sizeof(float), &n3))
        return err_set(e, LDIR_ERANGE, NULL, 0, "range map %dx%d is not in 1..%d", rows, cols,
                       CAM_MAX_RES);
    rm->flag = ldir_calloc(n1, 1);
    rm->xyz = ldir_calloc(n3, 1);
    if (!rm->flag || !rm->xyz) {
        rangemap_free(rm);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for a %dx%d range map", rows, cols);
    }
    rm->rows = rows;
    rm->cols = cols;
    return 0;
}

void rangemap_free(rangemap *rm)
{
    ldir_free(rm->flag);
    ldir_free(rm->xyz);
    memset(rm, 0, sizeof *rm);
}

/* A cursor over the text with line numbers (tokens may span lines freely after the header). */
typedef struct rm_cursor {
    char *s;
    int line;
    int last;  /* line of the last token: where a truncated file is reported */
} rm_cursor;

/* Next whitespace-separated token, NUL-terminated in place, *line = its line; NULL at the end. */
static char *rm_token(rm_cursor *c, int *line)
{
    for (;;) {
        while (*c->s == ' ' || *c->s == '\t' || *c->s == '\r' || *c->s == '\v' || *c->s == '\f')
            c->s++;
        if (*c->s == '\n') {
            c->line++;
            c->s++;
            continue;
        }
        break;
    }
    if (!*c->s) {
        *line = c->last;
        return NULL;
    }
    *line = c->last = c->line;
    char *t = c->s;
    while (*c->s && !strchr(" \t\r\v\f\n", *c->s)) c->s++;
    if (*c->s == '\n') {
        /* the newline is consumed here, after the token's line was taken */
        *c->s++ = 0;
        c->line++;
    } else if (*c->s) {
        *c->s++ = 0;
    }
    return t;
}

/* One header line: exactly "WORD VALUE" on line `want_line`. */
static int rm_header_line(rm_cursor *c, const char *path, int want_line, const char *word,
                          char **value, ldir_err *e)
{
    char *nl = strchr(c->s, '\n');
    if (!nl && !*c->s)
        return err_set(e, LDIR_EFORMAT, path, want_line, "file ends inside the 3-line header");
    if (nl) *nl = 0;
    char *save = NULL, *tok[3] = {0};
    int n = 0;
    for (char *t = strtok_r(c->s, " \t\r\v\f", &save); t; t = strtok_r(NULL, " \t\r\v\f", &save)) {
        if (n < 3) tok[n] = t;
        n++;
    }
    c->s = nl ? nl + 1 : c->s + strlen(c->s);
    c->line = want_line + 1;
    if (n != 2 || strcmp(tok[0], word) != 0)
        return err_set(e, LDIR_EFORMAT, path, want_line, "expected '%s %s' (range map header)", word,
                       want_line == 1 ? "1" : "N");
    *value = tok[1];
    return 0;
}

int rangemap_read(const char *path, rangemap *rm, ldir_err *e)
{
    memset(rm, 0, sizeof *rm);
    lex L;
    if (lex_open(&L, path, LEX_MAX_FILE, e)) return e->code;
    rm_cursor c = {L.buf, 1, 3};
    char *val;
    long ver, rows, cols;
    int rc;
    if ((rc = rm_header_line(&c, path, 1, RANGEMAP_MAGIC, &val, e))) goto cleanup;
    if (parse_long(val, &ver) || ver != RANGEMAP_VERSION) {
        rc = err_set(e, LDIR_EFORMAT, path, 1, "unsupported range map version '%s' (expected %d)",
                     val, RANGEMAP_VERSION);
        goto cleanup;
    }
    if ((rc = rm_header_line(&c, path, 2, "rows", &val, e))) goto cleanup;
    if (parse_long(val, &rows) || rows < 1 || rows > CAM_MAX_RES) {
        rc = err_set(e, LDIR_ERANGE, path, 2, "rows '%s' is not in 1..%d", val, CAM_MAX_RES);
        goto cleanup;
    }
    if ((rc = rm_header_line(&c, path, 3, "columns", &val, e))) goto cleanup;
    if (parse_long(val, &cols) || cols < 1 || cols > CAM_MAX_RES) {
        rc = err_set(e, LDIR_ERANGE, path, 3, "columns '%s' is not in 1..%d", val, CAM_MAX_RES);
        goto cleanup;
    }
    /* The text must hold 4 * rows * cols numbers of at least 2 bytes each: refuse a header that
     * promises more than the file can contain before allocating for it. */
    if ((double)rows * (double)cols * 8.0 > (double)L.len + 8.0) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "%ldx%ld range map cannot fit in %zu bytes (truncated?)",
                     rows, cols, L.len);
        goto cleanup;
    }
    if ((rc = rangemap_alloc(rm, (int)rows, (int)cols, e))) {
        err_set(e, rc, path, 0, "out of memory for a %ldx%ld range map", rows, cols);
        goto cleanup;
    }
    static const char *const img_names[4] = {"flag", "X", "Y", "Z"};
    size_t npx = (size_t)rows * (size_t)cols;
    for (int im = 0; im < 4; im++)
        for (size_t k = 0; k < npx; k++) {
            int line;
            char *t = rm_token(&c, &line);
            if (!t) {
                rc = err_set(e, LDIR_EFORMAT, path, line,
                             "file ends in the %s image at row %zu column %zu (truncated)",
                             img_names[im], k / (size_t)cols, k % (size_t)cols);
                goto cleanup;
            }
            double v;
            if (strlen(t) > RANGEMAP_TOKEN_MAX || parse_double(t, &v)) {
                rc = err_set(e, LDIR_ESYNTAX, path, line, "%s image row %zu column %zu: '%.32s' is not a finite number",
                             img_names[im], k / (size_t)cols, k % (size_t)cols, t);
                goto cleanup;
            }
            if (im == 0) {
                if (v != 0.0 && v != 1.0) {
                    rc = err_set(e, LDIR_ERANGE, path, line,
                                 "flag %s at row %zu column %zu must be 0 or 1", t,
                                 k / (size_t)cols, k % (size_t)cols);
                    goto cleanup;
                }
                rm->flag[k] = (unsigned char)(v != 0.0);
            } else {
                if (fabs(v) > 3.0e38) { /* FLT_MAX: would become inf as a float */
                    rc = err_set(e, LDIR_ERANGE, path, line, "%s value %s does not fit a float",
                                 img_names[im], t);
                    goto cleanup;
                }
                rm->xyz[3 * k + (size_t)(im - 1)] = (float)v;
            }
        }
    {
        int line;
        char *t = rm_token(&c, &line);
        if (t) {
            rc = err_set(e, LDIR_EFORMAT, path, line, "unexpected '%.32s' after the Z image", t);
            goto cleanup;
        }
    }
    rc = 0;
cleanup:
    lex_close(&L);
    if (rc) rangemap_free(rm);
    return rc;
}

int rangemap_write(const char *path, const rangemap *rm, ldir_err *e)
{
    size_t npx = (size_t)rm->rows * (size_t)rm->cols, cap;
    if (alloc_size3(npx, 4, RANGEMAP_NUM_BYTES, &cap))
        return err_set(e, LDIR_ERANGE, path, 0, "range map too large");
    cap += (size_t)rm->rows * 4 + 128;
    char *buf = ldir_malloc(cap);
    if (!buf) return err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
    size_t n = (size_t)snprintf(buf, cap, "%s %d\nrows %d\ncolumns %d\n", RANGEMAP_MAGIC,
                                RANGEMAP_VERSION, rm->rows, rm->cols);
    for (int im = 0; im < 4; im++)
        for (int y = 0; y < rm->rows; y++) {
            for (int x = 0; x < rm->cols; x++) {
                size_t k = (size_t)y * (size_t)rm->cols + (size_t)x;
                const char *sep = x ? " " : "";
                if (im == 0)
                    n += (size_t)snprintf(buf + n, cap - n, "%s%d", sep, rm->flag[k]);
                else
                    n += (size_t)snprintf(buf + n, cap - n, "%s%.9g", sep,
                                          (double)rm->xyz[3 * k + (size_t)(im - 1)]);
                LDIR_ASSERT(n < cap);
            }
            buf[n++] = '\n';
        }
    int rc = fs_write_atomic(path, buf, n, e);
    ldir_free(buf);
    return rc;
}

/* Read the whole (binary) file, refusing more than max bytes. */
static int rm_slurp(const char *path, size_t max, unsigned char **out, size_t *len, ldir_err *e)
{
    *out = NULL;
    *len = 0;
    FILE *f;
    int rc = fs_fopen_regular(path, &f, e);
    if (rc) return rc;
    long size = -1;
    if (fseek(f, 0, SEEK_END) == 0) size = ftell(f);
    if (size < 0 || fseek(f, 0, SEEK_SET) != 0) {
        rc = err_set(e, LDIR_EIO, path, 0, "cannot determine the file size");
        goto cleanup;
    }
    if ((size_t)size > max) {
        rc = err_set(e, LDIR_ERANGE, path, 0, "file is larger than %zu bytes", max);
        goto cleanup;
    }
    *out = ldir_malloc((size_t)size + 1);
    if (!*out) {
        rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
        goto cleanup;
    }
    *len = fread(*out, 1, (size_t)size, f);
    if (*len != (size_t)size || ferror(f)) {
        rc = err_set(e, LDIR_EIO, path, 0, "read error");
        ldir_free(*out);
        *out = NULL;
    }
cleanup:
    fclose(f);
    return rc;
}

/* One PPM header field: skips whitespace and '#' comments, then a decimal number. */
static int ppm_field(const unsigned char *b, size_t len, size_t *pos, long *out)
{
    for (;;) {
        while (*pos < len && strchr(" \t\r\n\v\f", b[*pos]) && b[*pos]) (*pos)++;
        if (*pos < len && b[*pos] == '#') {
            while (*pos < len && b[*pos] != '\n') (*pos)++;
            continue;
        }
        break;
    }
    long v = 0;
    size_t start = *pos;
    while (*pos < len && b[*pos] >= '0' && b[*pos] <= '9' && *pos - start < 9) {
        v = v * 10 + (b[*pos] - '0');
        (*pos)++;
    }
    if (*pos == start || (*pos < len && b[*pos] >= '0' && b[*pos] <= '9')) return -1;
    *out = v;
    return 0;
}

int rangemap_ppm_read(const char *path, int *w, int *h, unsigned char **rgb, ldir_err *e)
{
    *rgb = NULL;
    unsigned char *b;
    size_t len;
    size_t max = (size_t)CAM_MAX_RES * CAM_MAX_RES * 3 + PPM_HEADER_MAX;
    if (rm_slurp(path, max, &b, &len, e)) return e->code;
    int rc = 0;
    size_t pos = 2;
    long W, H, maxval;
    if (len < 2 || b[0] != 'P' || b[1] != '6') {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "not a binary PPM (expected 'P6')");
        goto cleanup;
    }
    if (ppm_field(b, len, &pos, &W) || ppm_field(b, len, &pos, &H) ||
        ppm_field(b, len, &pos, &maxval)) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "bad PPM header (width, height, maxval)");
        goto cleanup;
    }
    if (W < 1 || H < 1 || W > CAM_MAX_RES || H > CAM_MAX_RES) {
        rc = err_set(e, LDIR_ERANGE, path, 0, "PPM size %ldx%ld is not in 1..%d", W, H, CAM_MAX_RES);
        goto cleanup;
    }
    if (maxval != 255) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "PPM maxval %ld (only 255 is supported)", maxval);
        goto cleanup;
    }
    /* exactly one whitespace byte separates the header from the pixels */
    if (pos >= len || !strchr(" \t\r\n\v\f", b[pos]) || !b[pos]) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "bad PPM header end");
        goto cleanup;
    }
    pos++;
    size_t need = (size_t)W * (size_t)H * 3;
    if (len - pos != need) {
        rc = err_set(e, LDIR_EFORMAT, path, 0, "%ldx%ld PPM needs %zu pixel bytes, file has %zu", W,
                     H, need, len - pos);
        goto cleanup;
    }
    *rgb = ldir_malloc(need);
    if (!*rgb) {
        rc = err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
        goto cleanup;
    }
    memcpy(*rgb, b + pos, need);
    *w = (int)W;
    *h = (int)H;
cleanup:
    ldir_free(b);
    return rc;
}

int rangemap_ppm_write(const char *path, int w, int h, const unsigned char *rgb, ldir_err *e)
{
    size_t need;
    if (w < 1 || h < 1 || alloc_size3((size_t)w, (size_t)h, 3, &need))
        return err_set(e, LDIR_ERANGE, path, 0, "bad PPM size %dx%d", w, h);
    unsigned char *buf = ldir_malloc(need + PPM_HEADER_MAX);
    if (!buf) return err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
    int hn = snprintf((char *)buf, PPM_HEADER_MAX, "P6\n%d %d\n255\n", w, h);
    memcpy(buf + hn, rgb, need);
    int rc = fs_write_atomic(path, buf, (size_t)hn + need, e);
    ldir_free(buf);
    return rc;
}

int rangemap_from_view(const dataset_pixels *px, const cam *c, rangemap *rm, unsigned char **rgb8,
                       ldir_err *e)
{
    *rgb8 = NULL;
    if (rangemap_alloc(rm, px->h, px->w, e)) return e->code;
    size_t npx = (size_t)px->w * (size_t)px->h;
    *rgb8 = ldir_calloc(npx, 3);
    if (!*rgb8) {
        rangemap_free(rm);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    }
    for (size_t k = 0; k < npx; k++) {
        for (int ch = 0; ch < 3; ch++) {
            float v = px->rgb[3 * k + (size_t)ch];
            v = v > 0 ? (v < 1 ? v : 1) : 0;
            (*rgb8)[3 * k + (size_t)ch] = (unsigned char)lrintf(v * 255.0f);
        }
        if (!px->valid[k]) {
            rm->xyz[3 * k + 2] = (float)RANGEMAP_BACKGROUND_Z;
            continue;
        }
        rm->flag[k] = 1;
        v3 p = m4_mul_point(c->w2c, v3_make(px->pos[3 * k], px->pos[3 * k + 1], px->pos[3 * k + 2]));
        rm->xyz[3 * k] = (float)p.x;
        rm->xyz[3 * k + 1] = (float)p.y;
        rm->xyz[3 * k + 2] = (float)p.z;
    }
    return 0;
}

int rangemap_to_view(const rangemap *rm, const unsigned char *rgb8, const cam *c, const char *what,
                     dataset_pixels *px, ldir_err *e)
{
    if (rm->rows != c->h || rm->cols != c->w)
        return err_set(e, LDIR_EFORMAT, what, 0, "range map is %dx%d, the pose says %dx%d",
                       rm->cols, rm->rows, c->w, c->h);
    if (dataset_pixels_alloc(px, c->w, c->h, 0, e)) return e->code;
    size_t npx = (size_t)c->w * (size_t)c->h;
    for (size_t k = 0; k < npx; k++) {
        if (!rm->flag[k]) continue;
        const float *q = rm->xyz + 3 * k;
        if (!(q[2] > 0)) {
            dataset_pixels_free(px);
            return err_set(e, LDIR_ERANGE, what, 0, "row %zu column %zu: valid point with depth %g <= 0",
                           k / (size_t)c->w, k % (size_t)c->w, (double)q[2]);
        }
        v3 p = m4_mul_point(c->c2w, v3_make(q[0], q[1], q[2]));
        px->valid[k] = 1;
        px->depth[k] = q[2];
        px->pos[3 * k] = (float)p.x;
        px->pos[3 * k + 1] = (float)p.y;
        px->pos[3 * k + 2] = (float)p.z;
        for (int ch = 0; ch < 3; ch++)
            px->rgb[3 * k + (size_t)ch] = (float)rgb8[3 * k + (size_t)ch] / 255.0f;
    }
    return 0;
}

int rangemap_export_view(const char *dir, int id, const dataset_pixels *px, const cam *c,
                         ldir_err *e)
{
    char name[32], path[DATASET_PATH_MAX];
    rangemap rm;
    unsigned char *rgb8;
    if (rangemap_from_view(px, c, &rm, &rgb8, e)) return e->code;
    int rc;
    snprintf(name, sizeof name, "%04d.ppm", id);
    if (!(rc = fs_join(path, sizeof path, dir, name, e)))
        rc = rangemap_ppm_write(path, px->w, px->h, rgb8, e);
    snprintf(name, sizeof name, "%04d.txt", id);
    if (!rc && !(rc = fs_join(path, sizeof path, dir, name, e))) rc = rangemap_write(path, &rm, e);
    rangemap_free(&rm);
    ldir_free(rgb8);
    return rc;
}

/* One view of an import: DIR/STEM.ppm + DIR/STEM.txt -> TMP/dense/NNNN.exr. */
static int rm_import_view(const char *dir, const dataset_view *pose, const char *out_exr,
                          const img_write_opts *exr, ldir_err *e)
{
    char ppm[DATASET_PATH_MAX], txt[DATASET_PATH_MAX], stem[DATASET_PATH_MAX];
    snprintf(stem, sizeof stem, "%s", pose->file);
    if (strlen(stem) + 5 >= sizeof stem)
        return err_set(e, LDIR_ERANGE, stem, 0, "name too long");
    if (snprintf(ppm, sizeof ppm, "%s/%s.ppm", dir, stem) >= (int)sizeof ppm ||
        snprintf(txt, sizeof txt, "%s/%s.txt", dir, stem) >= (int)sizeof txt)
        return err_set(e, LDIR_ERANGE, dir, 0, "path too long");
    int w, h;
    unsigned char *rgb8 = NULL;
    rangemap rm = {0};
    dataset_pixels px = {0};
    int rc = rangemap_ppm_read(ppm, &w, &h, &rgb8, e);
    if (rc) goto cleanup;
    if (w != pose->cam.w || h != pose->cam.h) {
        rc = err_set(e, LDIR_EFORMAT, ppm, 0, "PPM is %dx%d, %s says %dx%d", w, h, RANGEMAP_POSES,
                     pose->cam.w, pose->cam.h);
        goto cleanup;
    }
    if ((rc = rangemap_read(txt, &rm, e))) goto cleanup;
    if (rm.cols != w || rm.rows != h) {
        rc = err_set(e, LDIR_EFORMAT, txt, 0, "range map is %dx%d, its PPM is %dx%d", rm.cols,
                     rm.rows, w, h);
        goto cleanup;
    }
    if ((rc = rangemap_to_view(&rm, rgb8, &pose->cam, txt, &px, e))) goto cleanup;
    rc = dataset_write_view(out_exr, &px, exr, e);
cleanup:
    ldir_free(rgb8);
    rangemap_free(&rm);
    dataset_pixels_free(&px);
    return rc;
}

int rangemap_import(const char *dir, const char *out_dataset, const rangemap_import_opts *o,
                    int *nviews, ldir_err *e)
{
    char poses[DATASET_PATH_MAX], tmp[DATASET_PATH_MAX], file[DATASET_PATH_MAX];
    if (!fs_is_dir(dir)) return err_set(e, LDIR_EMISSING, dir, 0, "no such folder");
    if (fs_join(poses, sizeof poses, dir, RANGEMAP_POSES, e)) return e->code;
    dataset ds;
    if (dataset_read_index(poses, DATASET_POSES_MAGIC, &ds, e)) return e->code;
    int rc = dataset_begin(out_dataset, o->force, tmp, sizeof tmp, e);
    if (rc) {
        dataset_close(&ds);
        return rc;
    }
    progress pg;
    progress_begin(&pg, "import", ds.nviews);
    for (int i = 0; i < ds.nviews && !rc; i++) {
        if (interrupt_pending()) {
            rc = err_set(e, LDIR_EINTERRUPTED, out_dataset, 0, "import interrupted");
            break;
        }
        dataset_view *v = &ds.views[i];
        char rel[32];
        snprintf(rel, sizeof rel, "dense/%04d.exr", i);
        if (!(rc = fs_join(file, sizeof file, tmp, rel, e))) {
            rc = rm_import_view(dir, v, file, &o->exr, e);
            snprintf(v->file, sizeof v->file, "%s", rel);
        }
        progress_step(&pg, 1);
    }
    progress_end(&pg);
    if (!rc && o->scene_file) {
        if (!(rc = fs_join(file, sizeof file, tmp, DATASET_SCENE, e)))
            rc = dataset_copy_file(o->scene_file, file, e);
    }
    if (!rc && !(rc = fs_join(file, sizeof file, tmp, DATASET_INDEX, e)))
        rc = dataset_write_index(file, DATASET_MAGIC, &ds, e);
    if (!rc) rc = dataset_commit(tmp, out_dataset, o->force, e);
    if (rc) dataset_abort(tmp);
    else if (nviews) *nviews = ds.nviews;
    dataset_close(&ds);
    return rc;
}
