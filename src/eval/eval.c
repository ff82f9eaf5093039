/* eval.c: a frame sequence against its ground truth: which frames, per-frame metrics, summary,
 * table and JSON report (see eval.h, docs/eval.md). */
#include "eval/eval.h"

#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "core/alloc.h"
#include "core/camera.h"
#include "core/vmath.h"
#include "core/frames.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "data/dataset.h"
#include "image/image.h"

/* Far more frames than any camera path has; keeps a typo in --frames from allocating GBs. */
#define EVAL_MAX_FRAMES 10000000L

/* ---- which frames ---- */

/* The folder, the text before and after the frame number, and the number's minimum width, by
 * the rule of frames_name (frames.h). */
typedef struct eval_pattern {
    char dir[EVAL_PATH_MAX];   /* "" = current folder */
    char pre[EVAL_PATH_MAX];   /* file-name part before the number */
    char suf[EVAL_PATH_MAX];   /* after it */
    size_t width;
} eval_pattern;

static int eval_pattern_split(const char *pattern, eval_pattern *ep, ldir_err *e)
{
    frames_pat fp;
    if (frames_split(pattern, &fp, e)) return e ? e->code : LDIR_ERANGE;
    if (strchr(fp.suf, '/'))
        return err_set(e, LDIR_EUSAGE, pattern, 0,
                       "the frame number must be in the file name to find frames; give --frames");
    const char *slash = strrchr(fp.pre, '/');
    const char *base = slash ? slash + 1 : fp.pre;
    snprintf(ep->dir, sizeof ep->dir, "%.*s", slash ? (int)(slash - fp.pre) : 0, fp.pre);
    if (slash && slash == fp.pre) snprintf(ep->dir, sizeof ep->dir, "/");
    snprintf(ep->pre, sizeof ep->pre, "%s", base);
    snprintf(ep->suf, sizeof ep->suf, "%s", fp.suf);
    ep->width = (size_t)fp.width;
    return 0;
}

static int eval_cmp_long(const void *a, const void *b)
{
    long x = *(const long *)a, y = *(const long *)b;
    return (x > y) - (x < y);
}

/* The frame number in name if it is a file of ep, else -1. */
static long eval_match(const eval_pattern *ep, const char *name)
{
    size_t n = strlen(name), lp = strlen(ep->pre), ls = strlen(ep->suf);
    if (n < lp + ls + ep->width || strncmp(name, ep->pre, lp) != 0 ||
        strcmp(name + n - ls, ep->suf) != 0)
        return -1;
    size_t nd = n - lp - ls;
    if (nd > EVAL_FRAME_DIGITS_MAX) return -1;
    long k = 0;
    for (size_t i = 0; i < nd; i++) {
        char c = name[lp + i];
        if (c < '0' || c > '9') return -1;
        k = k * 10 + (c - '0');
    }
    return k;
}

int eval_find_frames(const char *pattern, long **frames, long *n, ldir_err *e)
{
    *frames = NULL;
    *n = 0;
    eval_pattern ep;
    if (eval_pattern_split(pattern, &ep, e)) return e ? e->code : LDIR_EUSAGE;
    const char *dir = ep.dir[0] ? ep.dir : ".";
    DIR *d = opendir(dir);
    if (!d) return err_set(e, LDIR_EMISSING, dir, 0, "cannot open folder of pattern %s", pattern);
    long *list = NULL, cnt = 0;
    size_t cap = 0;
    int rc = 0;
    struct dirent *de;
    while ((de = readdir(d)) != NULL) {
        long k = eval_match(&ep, de->d_name);
        if (k < 0) continue;
        /* Only the names frames_name would make (no "7" for "####", no "00012" for "####"). */
        char want[EVAL_PATH_MAX], got[EVAL_PATH_MAX];
        if (frames_name(pattern, k, want, sizeof want, NULL)) continue;
        int r = ep.dir[0] ? snprintf(got, sizeof got, "%s%s%s", ep.dir,
                                     strcmp(ep.dir, "/") ? "/" : "", de->d_name)
                          : snprintf(got, sizeof got, "%s", de->d_name);
        if (r < 0 || (size_t)r >= sizeof got || strcmp(want, got) != 0) continue;
        if (cnt == EVAL_MAX_FRAMES) {
            rc = err_set(e, LDIR_ERANGE, pattern, 0, "more than %ld frames", EVAL_MAX_FRAMES);
            break;
        }
        if (ldir_grow((void **)&list, &cap, (size_t)cnt + 1, sizeof *list, 64)) {
            rc = err_set(e, LDIR_ENOMEM, pattern, 0, "out of memory listing frames");
            break;
        }
        list[cnt++] = k;
    }
    closedir(d);
    if (rc) {
        ldir_free(list);
        return rc;
    }
    if (cnt > 1) qsort(list, (size_t)cnt, sizeof *list, eval_cmp_long);
    *frames = list;
    *n = cnt;
    return 0;
}

/* ---- one frame ---- */

static int eval_is_exr(const char *path)
{
    size_t n = strlen(path);
    return n >= 4 && strcasecmp(path + n - 4, ".exr") == 0;
}

/* Our EXRs carry R, G, B, A, Z (docs/conventions.md); other formats colour and coverage. */
static int eval_check_channels(const char *path, const img *im, ldir_err *e)
{
    static const char *const need[] = {"R", "G", "B", "A", "Z"};
    int nneed = eval_is_exr(path) ? 5 : 4;
    if (nneed == 4 && img_channel(im, "A") < 0 && img_channel(im, "R") >= 0)
        return err_set(e, LDIR_EFORMAT, path, 0,
                       "no alpha: its coverage is unknown, holes cannot be told from colour "
                       "(write PNG frames with alpha, or EXR)");
    for (int i = 0; i < nneed; i++)
        if (img_channel(im, need[i]) < 0) {
            char have[IMG_MAX_CH * (IMG_CHNAME + 2)] = "";
            for (int c = 0; c < im->nch; c++) {
                if (c) strcat(have, ", ");
                strcat(have, im->ch[c]);
            }
            return err_set(e, LDIR_EFORMAT, path, 0, "no channel %s (channels: %s)", need[i], have);
        }
    return 0;
}

static int eval_frame_one(const char *rpath, const char *tpath, metrics *m, ldir_err *e)
{
    img ri = {0}, ti = {0};
    int rc = img_read_linear(rpath, &ri, 0, e);
    if (!rc) rc = img_read_linear(tpath, &ti, 0, e);
    if (!rc) rc = eval_check_channels(rpath, &ri, e);
    if (!rc) rc = eval_check_channels(tpath, &ti, e);
    if (!rc && (ri.w != ti.w || ri.h != ti.h))
        rc = err_set(e, LDIR_ERANGE, rpath, 0, "%dx%d but the truth %s is %dx%d", ri.w, ri.h,
                     tpath, ti.w, ti.h);
    if (!rc) {
        ldir_err sub = {0};
        rc = metrics_frame_iv(&ri, &ti, m, &sub);
        if (rc) err_set(e, rc, rpath, 0, "%s", sub.msg);
    }
    img_free(&ri);
    img_free(&ti);
    return rc;
}

/* ---- summary ---- */

static int eval_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* v holds n finite values (reordered). */
static void eval_stat_of(double *v, long n, eval_stat *s)
{
    s->n = n;
    if (n == 0) {
        s->mean = s->min = s->max = s->median = NAN;
        return;
    }
    qsort(v, (size_t)n, sizeof *v, eval_cmp_double);
    double sum = 0;
    for (long i = 0; i < n; i++) sum += v[i];
    s->mean = sum / (double)n;
    s->min = v[0];
    s->max = v[n - 1];
    s->median = (n % 2) ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/* The metrics summarised, in the order of the table's columns. */
#define EVAL_NSTAT 8

static double eval_metric(const metrics *m, int k)
{
    switch (k) {
    case 0: return m->psnr_covered;
    case 1: return m->psnr_frame;
    case 2: return m->iv_psnr;
    case 3: return m->ssim;
    case 4: return m->holes;
    case 5: return m->wrong_surface;
    case 6: return m->wrong_surface_tight;
    default: return m->extra;
    }
}

static eval_stat *eval_stat_field(eval_summary *s, int k)
{
    eval_stat *f[EVAL_NSTAT] = {&s->psnr_covered,  &s->psnr_frame,          &s->iv_psnr, &s->ssim,
                                &s->holes,         &s->wrong_surface, &s->wrong_surface_tight, &s->extra};
    return f[k];
}

int eval_summarize(const eval_frame *f, long n, eval_summary *s, ldir_err *e)
{
    memset(s, 0, sizeof *s);
    s->nframes = n;
    for (long i = 0; i < n; i++) {
        if (isinf(f[i].m.psnr_covered)) s->identical_covered++;
        if (isinf(f[i].m.psnr_frame)) s->identical_frame++;
        s->nonfinite += f[i].m.nonfinite;
        s->truth_nonfinite += f[i].m.truth_nonfinite;
        if (f[i].m.nonfinite > 0) s->flagged++;
    }
    size_t bytes;
    double *v = NULL;
    if (n > 0 && (alloc_size3((size_t)n, sizeof(double), 1, &bytes) || !(v = ldir_malloc(bytes))))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for the summary of %ld frames", n);
    for (int k = 0; k < EVAL_NSTAT; k++) {
        long m = 0;
        for (long i = 0; i < n; i++) {
            double x = eval_metric(&f[i].m, k);
            if (isfinite(x)) v[m++] = x;
        }
        eval_stat_of(v, m, eval_stat_field(s, k));
    }
    ldir_free(v);
    return 0;
}

/* ---- the run ---- */

/* Completeness over the truth frames that were compared (complete.h). */
static int eval_completeness(const eval_opts *o, eval_report *r, ldir_err *e)
{
    dataset ds;
    long *fr = NULL;
    size_t bytes;
    if (alloc_size3((size_t)r->nframes, sizeof *fr, 1, &bytes) || !(fr = ldir_malloc(bytes)))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    for (long i = 0; i < r->nframes; i++) fr[i] = r->frames[i].frame;
    int rc = dataset_open(o->dataset, &ds, e);
    if (!rc) {
        rc = compl_run(&ds, o->truth, fr, r->nframes, &r->comp, e);
        dataset_close(&ds);
    }
    ldir_free(fr);
    if (rc) return rc;
    r->completeness_available = 1;
    r->completeness = r->comp.dense.share;
    return 0;
}

/* The world position of the camera whose OpenEXR worldToCamera is M (row-vector form,
 * cam_exr_matrices: M = (F w2c)^T, F = diag(1, -1, 1, 1)): w2c = [R | t] with R's row k = F_k times
 * M's column k, and the centre is -R^T t. */
static v3 eval_exr_centre(const double M[16])
{
    double R[3][3], t[3];
    for (int k = 0; k < 3; k++) {
        const double f = k == 1 ? -1.0 : 1.0;
        for (int j = 0; j < 3; j++) R[k][j] = f * M[4 * j + k];
        t[k] = f * M[12 + k];
    }
    return v3_make(-(R[0][0] * t[0] + R[1][0] * t[1] + R[2][0] * t[2]),
                   -(R[0][1] * t[0] + R[1][1] * t[1] + R[2][1] * t[2]),
                   -(R[0][2] * t[0] + R[1][2] * t[1] + R[2][2] * t[2]));
}

double eval_ref_angle_deg(const dataset *ds, v3 c, int sparse_only)
{
    double best = NAN;
    for (int v = 0; v < ds->nviews; v++) {
        const dataset_view *dv = &ds->views[v];
        if (sparse_only && !dv->sparse) continue;
        const v3 axis = v3_make(0.0, ds->circles[dv->circle].height, 0.0);
        const v3 a = v3_sub(c, axis), b = v3_sub(cam_center(&dv->cam), axis);
        const double la = v3_len(a), lb = v3_len(b);
        if (!(la > 0 && lb > 0)) continue;
        double cs = v3_dot(a, b) / (la * lb);
        cs = cs > 1 ? 1 : cs < -1 ? -1 : cs;
        const double deg = acos(cs) * 180.0 / LDIR_PI;
        if (!(deg >= best)) best = deg; /* also replaces NaN */
    }
    return best;
}

/* eval_frame.ref_deg_*: for every frame whose truth carries worldToCamera. */
static int eval_ref_angles(const eval_opts *o, eval_report *r, ldir_err *e)
{
    dataset ds;
    int rc = dataset_open(o->dataset, &ds, e);
    if (rc) return rc;
    for (long i = 0; i < r->nframes && !rc; i++) {
        eval_frame *f = &r->frames[i];
        f->ref_deg_dense = f->ref_deg_sparse = NAN;
        char tpath[EVAL_PATH_MAX];
        double M[16];
        ldir_err me = {0};
        if ((rc = frames_name(o->truth, f->frame, tpath, sizeof tpath, e))) break;
        if (img_read_matrix(tpath, "worldToCamera", M, &me)) continue; /* no camera: NaN */
        const v3 c = eval_exr_centre(M);
        f->ref_deg_dense = eval_ref_angle_deg(&ds, c, 0);
        f->ref_deg_sparse = eval_ref_angle_deg(&ds, c, 1);
    }
    dataset_close(&ds);
    return rc;
}

void eval_report_free(eval_report *r)
{
    ldir_free(r->frames);
    r->frames = NULL;
    r->nframes = 0;
}

int eval_run(const eval_opts *o, eval_report *r, ldir_err *e)
{
    memset(r, 0, sizeof *r);
    LDIR_ASSERT(o->render && o->truth);
    if (strlen(o->render) >= sizeof r->render || strlen(o->truth) >= sizeof r->truth)
        return err_set(e, LDIR_ERANGE, strlen(o->render) >= sizeof r->render ? o->render : o->truth,
                       0, "path too long");
    strcpy(r->render, o->render);
    strcpy(r->truth, o->truth);
    if (o->dataset) {
        if (strlen(o->dataset) >= sizeof r->dataset)
            return err_set(e, LDIR_ERANGE, o->dataset, 0, "path too long");
        if (!fs_is_dir(o->dataset))
            return err_set(e, LDIR_EMISSING, o->dataset, 0, "no such dataset folder");
        strcpy(r->dataset, o->dataset);
    }
    r->completeness = NAN;

    long *list = NULL, n = 0;
    if (o->frames) {
        n = o->frames->n;
        if (n < 1) return err_set(e, LDIR_EUSAGE, NULL, 0, "no frames to compare");
    } else {
        if (eval_find_frames(o->render, &list, &n, e)) return e ? e->code : LDIR_EMISSING;
        if (n == 0) return err_set(e, LDIR_EMISSING, o->render, 0, "no frames found");
    }
    size_t bytes;
    int rc = 0;
    if (alloc_size3((size_t)n, sizeof(eval_frame), 1, &bytes) ||
        !(r->frames = ldir_calloc(1, bytes))) {
        ldir_free(list);
        return err_set(e, LDIR_ENOMEM, o->render, 0, "out of memory for %ld frames", n);
    }
    progress bar;
    progress_begin(&bar, "eval", n);
    for (long i = 0; i < n && !rc; i++) {
        long k = list ? list[i] : o->frames->k[i];
        char rpath[EVAL_PATH_MAX], tpath[EVAL_PATH_MAX];
        rc = frames_name(o->render, k, rpath, sizeof rpath, e);
        if (!rc) rc = frames_name(o->truth, k, tpath, sizeof tpath, e);
        if (!rc) rc = eval_frame_one(rpath, tpath, &r->frames[i].m, e);
        r->frames[i].frame = k;
        if (!rc)
            log_verbose("eval: frame %ld: %s against %s: PSNR %.2f dB covered, holes %.5f", k, rpath, tpath,
                        r->frames[i].m.psnr_covered, r->frames[i].m.holes);
        if (!rc && r->frames[i].m.nonfinite > 0)
            log_warn("%s: %ld pixels with NaN or inf (left out of the metrics)", rpath,
                     r->frames[i].m.nonfinite);
        progress_step(&bar, 1);
    }
    progress_end(&bar);
    ldir_free(list);
    if (rc) {
        eval_report_free(r);
        return rc;
    }
    r->nframes = n;
    if (eval_summarize(r->frames, n, &r->sum, e)) {
        eval_report_free(r);
        return e ? e->code : LDIR_ENOMEM;
    }
    for (long i = 0; i < n; i++) r->frames[i].ref_deg_dense = r->frames[i].ref_deg_sparse = NAN;
    if (o->dataset && ((rc = eval_completeness(o, r, e)) || (rc = eval_ref_angles(o, r, e)))) {
        eval_report_free(r);
        return rc;
    }
    return 0;
}

/* ---- table ---- */

/* A metric in a fixed-width column: "inf" for identical images, "-" where undefined. */
static const char *eval_cell(char *buf, size_t n, double v, int width, int prec)
{
    if (isnan(v))
        snprintf(buf, n, "%*s", width, "-");
    else if (isinf(v))
        snprintf(buf, n, "%*s", width, v > 0 ? "inf" : "-inf");
    else
        snprintf(buf, n, "%*.*f", width, prec, v);
    return buf;
}

int eval_write_table(FILE *f, const eval_report *r)
{
    static const char *const names[EVAL_NSTAT] = {"psnr_covered", "psnr_frame",    "iv_psnr",
                                                  "ssim",         "holes",         "wrong_surface",
                                                  "wrong_surface_tight", "extra"};
    static const int prec[EVAL_NSTAT] = {2, 2, 2, 5, 5, 5, 5, 5};
    char c[EVAL_NSTAT][32];
    /* wrong: |dZ| > 2 % of Z_truth; wrong_t: > 0.5 % (metrics.h) */
    fprintf(f, "%7s %9s %9s %9s %8s %8s %8s %8s %8s %8s\n", "frame", "psnr_cov", "psnr_frm", "iv_psnr",
            "ssim", "holes", "wrong", "wrong_t", "extra", "nonfin");
    for (long i = 0; i < r->nframes; i++) {
        const metrics *m = &r->frames[i].m;
        for (int k = 0; k < EVAL_NSTAT; k++)
            eval_cell(c[k], sizeof c[k], eval_metric(m, k), k < 3 ? 9 : 8, prec[k]);
        fprintf(f, "%7ld %s %s %s %s %s %s %s %s %8ld%s\n", r->frames[i].frame, c[0], c[1], c[2], c[3],
                c[4], c[5], c[6], c[7], m->nonfinite, m->nonfinite ? "  NON-FINITE" : "");
    }
    const eval_summary *s = &r->sum;
    fprintf(f, "\nsummary over %ld frame%s", s->nframes, s->nframes == 1 ? "" : "s");
    if (s->identical_covered || s->identical_frame)
        fprintf(f, " (identical, PSNR inf, left out of the PSNR stats: %ld covered, %ld frame)",
                s->identical_covered, s->identical_frame);
    fprintf(f, "\n%-19s %10s %10s %10s %10s %7s\n", "metric", "mean", "min", "max", "median",
            "frames");
    eval_summary sc = *s;
    for (int k = 0; k < EVAL_NSTAT; k++) {
        const eval_stat *st = eval_stat_field(&sc, k);
        char a[32], b[32], d[32], g[32];
        fprintf(f, "%-19s %s %s %s %s %7ld\n", names[k], eval_cell(a, sizeof a, st->mean, 10, prec[k] + 1),
                eval_cell(b, sizeof b, st->min, 10, prec[k] + 1),
                eval_cell(d, sizeof d, st->max, 10, prec[k] + 1),
                eval_cell(g, sizeof g, st->median, 10, prec[k] + 1), st->n);
    }
    fprintf(f, "non-finite render pixels: %ld in %ld frame%s%s; non-finite truth pixels: %ld\n",
            s->nonfinite, s->flagged, s->flagged == 1 ? "" : "s", s->flagged ? " (FLAGGED)" : "",
            s->truth_nonfinite);
    if (r->dataset[0]) {
        if (r->completeness_available) {
            const compl_report *cr = &r->comp;
            char a[32];
            fprintf(f, "completeness (%ld truth-visible voxels of %.2f mm): dense %.5f, sparse %.5f, "
                    "adaptive %s\n", cr->truth_voxels, 1e3 * cr->voxel, cr->dense.share,
                    cr->sparse.share,
                    cr->adaptive.available ? eval_cell(a, sizeof a, cr->adaptive.share, 1, 5)
                                           : "not prepped");
        } else {
            fprintf(f, "completeness: not available\n");
        }
    }
    return ferror(f) ? -1 : 0;
}

/* ---- JSON ---- */

typedef struct eval_buf {
    char *p;
    size_t len, cap;
    int fail;
} eval_buf;

static void eval_put(eval_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
static void eval_put(eval_buf *b, const char *fmt, ...)
{
    if (b->fail) return;
    for (;;) {
        va_list ap;
        va_start(ap, fmt);
        int n = vsnprintf(b->p ? b->p + b->len : NULL, b->p ? b->cap - b->len : 0, fmt, ap);
        va_end(ap);
        if (n < 0) {
            b->fail = 1;
            return;
        }
        if (b->p && b->len + (size_t)n < b->cap) {
            b->len += (size_t)n;
            return;
        }
        if (ldir_grow((void **)&b->p, &b->cap, b->len + (size_t)n + 1, 1, 4096)) {
            b->fail = 1;
            return;
        }
    }
}

/* JSON has no NaN or inf: an undefined metric is null (identical-image PSNR is flagged apart). */
static void eval_put_num(eval_buf *b, const char *key, double v)
{
    if (isfinite(v))
        eval_put(b, "\"%s\":%.*g", key, EVAL_JSON_DIGITS, v);
    else
        eval_put(b, "\"%s\":null", key);
}

static void eval_put_str(eval_buf *b, const char *key, const char *s)
{
    eval_put(b, "\"%s\":\"", key);
    for (const unsigned char *p = (const unsigned char *)s; *p; p++) {
        if (*p == '"' || *p == '\\')
            eval_put(b, "\\%c", *p);
        else if (*p < 0x20)
            eval_put(b, "\\u%04x", *p);
        else
            eval_put(b, "%c", *p);
    }
    eval_put(b, "\"");
}

static void eval_put_stat(eval_buf *b, const char *key, const eval_stat *s)
{
    eval_put(b, "\"%s\":{", key);
    eval_put_num(b, "mean", s->mean);
    eval_put(b, ",");
    eval_put_num(b, "min", s->min);
    eval_put(b, ",");
    eval_put_num(b, "max", s->max);
    eval_put(b, ",");
    eval_put_num(b, "median", s->median);
    eval_put(b, ",\"n\":%ld}", s->n);
}

int eval_json(const eval_report *r, char **text, size_t *len, ldir_err *e)
{
    eval_buf b = {0};
    eval_put(&b, "{");
    eval_put_str(&b, "render", r->render);
    eval_put(&b, ",");
    eval_put_str(&b, "truth", r->truth);
    eval_put(&b, ",\"thresholds\":{\"cover\":%g,\"wrong_surface_rel\":%g,"
                 "\"wrong_surface_tight_rel\":%g,\"psnr_peak\":%g},",
             EVAL_COVER_THRESH, EVAL_WRONG_SURFACE_REL, EVAL_WRONG_TIGHT_REL, EVAL_PSNR_PEAK);
    eval_put(&b, "\n\"frames\":[");
    for (long i = 0; i < r->nframes; i++) {
        const metrics *m = &r->frames[i].m;
        eval_put(&b, "%s\n{\"frame\":%ld,\"width\":%d,\"height\":%d,", i ? "," : "",
                 r->frames[i].frame, m->w, m->h);
        eval_put_num(&b, "psnr_covered", m->psnr_covered);
        eval_put(&b, ",\"identical_covered\":%s,", isinf(m->psnr_covered) ? "true" : "false");
        eval_put_num(&b, "psnr_frame", m->psnr_frame);
        eval_put(&b, ",\"identical_frame\":%s,", isinf(m->psnr_frame) ? "true" : "false");
        eval_put_num(&b, "iv_psnr", m->iv_psnr);
        eval_put(&b, ",");
        eval_put_num(&b, "ssim", m->ssim);
        eval_put(&b, ",");
        eval_put_num(&b, "holes", m->holes);
        eval_put(&b, ",");
        eval_put_num(&b, "wrong_surface", m->wrong_surface);
        eval_put(&b, ",");
        eval_put_num(&b, "wrong_surface_tight", m->wrong_surface_tight);
        eval_put(&b, ",");
        eval_put_num(&b, "extra", m->extra);
        eval_put(&b, ",");
        eval_put_num(&b, "ref_deg_dense", r->frames[i].ref_deg_dense);
        eval_put(&b, ",");
        eval_put_num(&b, "ref_deg_sparse", r->frames[i].ref_deg_sparse);
        eval_put(&b, ",\"nonfinite\":%ld,\"truth_nonfinite\":%ld,\"flagged\":%s,\"covered\":%ld}",
                 m->nonfinite, m->truth_nonfinite, m->nonfinite ? "true" : "false", m->n_covered);
    }
    const eval_summary *s = &r->sum;
    eval_put(&b, "],\n\"summary\":{\"frames\":%ld,", s->nframes);
    eval_put_stat(&b, "psnr_covered", &s->psnr_covered);
    eval_put(&b, ",");
    eval_put_stat(&b, "psnr_frame", &s->psnr_frame);
    eval_put(&b, ",");
    eval_put_stat(&b, "iv_psnr", &s->iv_psnr);
    eval_put(&b, ",");
    eval_put_stat(&b, "ssim", &s->ssim);
    eval_put(&b, ",");
    eval_put_stat(&b, "holes", &s->holes);
    eval_put(&b, ",");
    eval_put_stat(&b, "wrong_surface", &s->wrong_surface);
    eval_put(&b, ",");
    eval_put_stat(&b, "wrong_surface_tight", &s->wrong_surface_tight);
    eval_put(&b, ",");
    eval_put_stat(&b, "extra", &s->extra);
    eval_put(&b, ",\"identical_covered\":%ld,\"identical_frame\":%ld,\"nonfinite\":%ld,"
                 "\"truth_nonfinite\":%ld,\"flagged_frames\":%ld,",
             s->identical_covered, s->identical_frame, s->nonfinite, s->truth_nonfinite,
             s->flagged);
    if (r->dataset[0]) {
        eval_put_str(&b, "dataset", r->dataset);
        eval_put(&b, ",");
    }
    if (r->completeness_available) {
        const compl_report *c = &r->comp;
        const compl_set *set[3] = {&c->dense, &c->sparse, &c->adaptive};
        static const char *const nm[3] = {"dense", "sparse", "adaptive"};
        eval_put(&b, "\"completeness\":{");
        eval_put_num(&b, "voxel_m", c->voxel);
        eval_put(&b, ",\"truth_voxels\":%ld", c->truth_voxels);
        for (int k = 0; k < 3; k++) {
            if (!set[k]->available) {
                eval_put(&b, ",\"%s\":null", nm[k]);
                continue;
            }
            eval_put(&b, ",\"%s\":{", nm[k]);
            eval_put_num(&b, "share", set[k]->share);
            eval_put(&b, ",\"present\":%ld,\"samples\":%ld,\"voxels\":%ld}", set[k]->present,
                     set[k]->samples, set[k]->voxels);
        }
        eval_put(&b, "}");
    } else {
        eval_put(&b, "\"completeness\":null,\"completeness_note\":\"%s\"",
                 r->dataset[0] ? "not available" : "no --dataset");
    }
    eval_put(&b, "}}\n");
    if (b.fail) {
        ldir_free(b.p);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for the JSON report");
    }
    *text = b.p;
    *len = b.len;
    return 0;
}

int eval_write_json(const char *path, const eval_report *r, ldir_err *e)
{
    char *text;
    size_t len;
    if (eval_json(r, &text, &len, e)) return e ? e->code : LDIR_ENOMEM;
    int rc = fs_write_atomic(path, text, len, e);
    ldir_free(text);
    return rc;
}
