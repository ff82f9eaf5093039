/* bench.c: the `ldir bench` driver (bench.h, docs/bench.md): capture, prep, truth, every render
 * mode, evaluation, sweeps and growth, all measured in this run on this machine. The report is
 * written by bench_report.c, the figures by bench_svg.c and bench_sheet.c. */
#define _GNU_SOURCE 1 /* realpath, symlink */
#include "eval/bench.h"

#include <limits.h>
#include <pthread.h>
#include <stdarg.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "capture/capture.h"
#include "data/dataset.h"
#include "core/alloc.h"
#include "core/frames.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "eval/eval.h"
#include "eval/metrics.h"
#include "eval/truth.h"
#include "prep/params.h"
#include "prep/prep.h"
#include "render/adaptive.h"
#include "render/cache.h"
#include "render/frame.h"
#include "render/warp.h"
#include "scene/path.h"

/* Frames measured: --quick takes the first few (tests); a full run every frame of the path. */
#define BENCH_QUICK_FRAMES 4
/* Frames timed per growth point: consecutive frames from the start of the path, rendered in order
 * by one renderer as a walkthrough (`ldir render`) renders them, so the LDI is reused between
 * regenerations just as in Table 5.1's runs. Not the whole path: the growth runs go up to
 * 1920x1080 and twice the dense views, where every frame would dominate the run's time. */
#define BENCH_GROWTH_FRAMES 30
#define BENCH_QUICK_GROWTH_FRAMES 2
/* Warp-loop frames timed with --quick (bench.h BENCH_WARP_REPS otherwise). */
#define BENCH_QUICK_WARP_REPS 3
/* Frame metrics averaged per run, in bench_render's order: psnr, psnr_frame, ssim, holes, wrong,
 * wrong_tight, extra. */
#define BENCH_NMETRICS 7
/* A scene file is text of a few kB; refuse anything absurd before allocating. */
#define BENCH_SCENE_MAX_BYTES (16L << 20)

static const char *const bench_mode_names[BENCH_NMODES] = {"adaptive", "sparse", "splat", "dense",
                                                           "mesh"};
static const int bench_mode_frame[BENCH_NMODES] = {FRAME_ADAPTIVE, FRAME_SPARSE, FRAME_SPLAT,
                                                   FRAME_DENSE, FRAME_MESH};

typedef struct bench_ctx {
    const bench_opts *o;
    bench_results *r;
    char data[BENCH_PATH_MAX], ds_dir[BENCH_PATH_MAX], truth[BENCH_PATH_MAX];
    dataset ds;
    int ds_open;
    campath path;
    int path_open;
    long *frames, nframes;   /* measured against the truth */
    long *gframes, ngframes; /* timed in the growth runs */
    img sheet[BENCH_NMODES]; /* the contact sheet's frame of every mode (w = 0: none) */
} bench_ctx;

/* ---- small helpers ---- */

static int bench_pathf(char *out, size_t n, ldir_err *e, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
static int bench_pathf(char *out, size_t n, ldir_err *e, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    const int k = vsnprintf(out, n, fmt, ap);
    va_end(ap);
    if (k < 0 || (size_t)k >= n) return err_set(e, LDIR_ERANGE, out, 0, "path too long");
    return 0;
}

static int bench_cmp_double(const void *a, const void *b)
{
    const double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static void bench_loadavg(double l[3])
{
    l[0] = l[1] = l[2] = NAN;
    double v[3];
    if (getloadavg(v, 3) == 3) memcpy(l, v, sizeof v);
}

static void bench_date(char *out, size_t n)
{
    const time_t now = time(NULL);
    struct tm tm;
    localtime_r(&now, &tm);
    strftime(out, n, "%Y-%m-%d %H:%M:%S %Z", &tm);
}

static void bench_machine(bench_results *r)
{
    snprintf(r->cpu, sizeof r->cpu, "unknown CPU");
    FILE *f = fopen("/proc/cpuinfo", "r");
    if (f) {
        char line[512];
        while (fgets(line, sizeof line, f))
            if (strncmp(line, "model name", 10) == 0) {
                const char *c = strchr(line, ':');
                if (!c) continue;
                c++;
                while (*c == ' ' || *c == '\t') c++;
                snprintf(r->cpu, sizeof r->cpu, "%.*s", (int)strcspn(c, "\n"), c);
                break;
            }
        fclose(f);
    }
    r->cores = (int)sysconf(_SC_NPROCESSORS_ONLN);
    bench_date(r->date, sizeof r->date);
    bench_loadavg(r->load_start);
}

/* n frame numbers evenly over 0 .. total-1 (all of them when n >= total). */
static int bench_pick(long total, long n, long **out, long *nout, ldir_err *e)
{
    if (n > total) n = total;
    size_t bytes;
    if (n < 1 || alloc_size3((size_t)n, sizeof(long), 1, &bytes) || !(*out = ldir_malloc(bytes)))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for %ld frames", n);
    for (long i = 0; i < n; i++) (*out)[i] = (long)((double)i * (double)total / (double)n);
    *nout = n;
    return 0;
}

static int64_t bench_file_bytes(const char *dir, const char *name)
{
    char p[BENCH_PATH_MAX * 2];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    FILE *f = fopen(p, "rb");
    if (!f) return -1;
    int64_t n = -1;
    if (fseek(f, 0, SEEK_END) == 0) n = (int64_t)ftell(f);
    fclose(f);
    return n;
}

static int bench_read_text(const char *file, char **text, size_t *len, ldir_err *e)
{
    FILE *f;
    int rc = fs_fopen_regular(file, &f, e);
    if (rc) return rc;
    long n = -1;
    if (fseek(f, 0, SEEK_END) == 0) n = ftell(f);
    if (n < 0 || n > BENCH_SCENE_MAX_BYTES || fseek(f, 0, SEEK_SET) != 0) {
        fclose(f);
        return err_set(e, LDIR_ERANGE, file, 0, "not a readable scene file of at most %ld bytes",
                       BENCH_SCENE_MAX_BYTES);
    }
    char *t = ldir_malloc((size_t)n + 1);
    if (!t) {
        fclose(f);
        return err_set(e, LDIR_ENOMEM, file, 0, "out of memory");
    }
    const size_t got = fread(t, 1, (size_t)n, f);
    fclose(f);
    if (got != (size_t)n) {
        ldir_free(t);
        return err_set(e, LDIR_EIO, file, 0, "read failed");
    }
    t[n] = 0;
    *text = t;
    *len = (size_t)n;
    return 0;
}

/* ---- one render run ---- */

static void bench_result_clear(bench_run_result *res)
{
    memset(res, 0, sizeof *res);
    res->ms_median = res->ms_min = res->ms_max = res->ms_mean = NAN;
    res->psnr = res->psnr_frame = res->ssim = res->holes = res->wrong = res->extra = res->refs = NAN;
    res->wrong_tight = NAN;
}

void bench_time_stats(double *ms, long n, bench_run_result *res)
{
    LDIR_ASSERT(n >= 1);
    /* the mean in frame order, before sorting: every frame counts, LDI (re)builds included */
    double sum = 0;
    for (long i = 0; i < n; i++) sum += ms[i];
    res->ms_mean = sum / (double)n;
    qsort(ms, (size_t)n, sizeof *ms, bench_cmp_double);
    res->ms_min = ms[0];
    res->ms_max = ms[n - 1];
    res->ms_median = n % 2 ? ms[n / 2] : 0.5 * (ms[n / 2 - 1] + ms[n / 2]);
}

static int bench_frame_img(const warp_out *f, img *im, ldir_err *e)
{
    static const char *const ch[] = {"R", "G", "B", "A", "Z"};
    if (img_alloc(im, f->w, f->h, 5, ch, e)) return e->code;
    const size_t n = (size_t)f->w * (size_t)f->h;
    for (size_t p = 0; p < n; p++) {
        float *o = im->px + 5 * p;
        o[0] = f->rgb[3 * p];
        o[1] = f->rgb[3 * p + 1];
        o[2] = f->rgb[3 * p + 2];
        o[3] = f->a[p];
        o[4] = f->z[p];
    }
    return 0;
}

/* Render frames[0..n-1] of the path from ds with fo. With truth (frames at fo's resolution) each
 * frame is also measured; keep (if not NULL) receives frame sheet_frame. A renderer that cannot be
 * set up or fails on a frame is not an error of the bench: res->ok = 0 and res->note say why. */
static int bench_render(bench_ctx *c, const dataset *ds, const frame_opts *fo, const long *frames,
                        long n, int measure, img *keep, bench_run_result *res, ldir_err *e)
{
    bench_result_clear(res);
    frame_renderer fr;
    memset(&fr, 0, sizeof fr);
    ldir_err fe = {0};
    if (frame_init(&fr, ds, &c->path, fo, &fe)) {
        snprintf(res->note, sizeof res->note, "%s", fe.msg);
        return 0;
    }
    warp_out f = {0};
    double *ms = NULL;
    int rc = warp_out_init(&f, fr.w, fr.h, e);
    if (!rc && !(ms = ldir_malloc((size_t)n * sizeof *ms)))
        rc = err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    double sum[BENCH_NMETRICS] = {0}, refs = 0;
    long cnt[BENCH_NMETRICS] = {0};
    int failed = 0;
    const int sparse_set = fo->mode == FRAME_SPARSE || fo->mode == FRAME_SPLAT || fo->mode == FRAME_MESH;
    res->ang_bin_deg = ds->ncircles > 0 && ds->circles[0].dense > 0
                           ? BENCH_ANGLE_BIN_SPACINGS * 360.0 / ds->circles[0].dense : NAN;
    for (long i = 0; i < n && !rc && !failed; i++) {
        frame_stats st;
        if (frame_render(&fr, frames[i], &f, &st, &fe)) {
            snprintf(res->note, sizeof res->note, "frame %ld: %.1000s", frames[i], fe.msg);
            failed = 1;
            break;
        }
        ms[i] = st.ms_total;
        refs += st.refs;
        res->regens += st.regenerated != 0;
        if (!measure) continue;
        char tp[BENCH_PATH_MAX];
        img ri = {0}, ti = {0};
        metrics m;
        if (!(rc = bench_frame_img(&f, &ri, e)) && !(rc = frames_name(c->truth, frames[i], tp, sizeof tp, e)) &&
            !(rc = img_read(tp, &ti, 0, e)))
            rc = metrics_frame(&ri, &ti, &m, e);
        if (!rc) {
            const double v[BENCH_NMETRICS] = {m.psnr_covered, m.psnr_frame,    m.ssim, m.holes,
                                              m.wrong_surface, m.wrong_surface_tight, m.extra};
            for (int k = 0; k < BENCH_NMETRICS; k++)
                if (isfinite(v[k])) {
                    sum[k] += v[k];
                    cnt[k]++;
                }
            cam fc;
            if (isfinite(m.psnr_covered) && isfinite(res->ang_bin_deg) && !(rc = frame_camera(&fr, frames[i], &fc, e))) {
                const double deg = eval_ref_angle_deg(ds, cam_center(&fc), sparse_set);
                if (isfinite(deg)) {
                    const double b = floor(deg / res->ang_bin_deg);
                    const int k = b < BENCH_ANGLE_BINS - 1 ? (int)b : BENCH_ANGLE_BINS - 1;
                    res->ang_psnr[k] += m.psnr_covered;
                    res->ang_n[k]++;
                }
            }
            if (keep && frames[i] == c->r->sheet_frame) {
                img_free(keep);
                *keep = ri;
                ri.px = NULL;
            }
        }
        img_free(&ri);
        img_free(&ti);
    }
    if (!rc && !failed) {
        res->ok = 1;
        res->frames = n;
        bench_time_stats(ms, n, res);
        res->refs = refs / (double)n;
        double *dst[BENCH_NMETRICS] = {&res->psnr,  &res->psnr_frame,  &res->ssim, &res->holes,
                                       &res->wrong, &res->wrong_tight, &res->extra};
        for (int k = 0; k < BENCH_NMETRICS; k++) *dst[k] = cnt[k] ? sum[k] / (double)cnt[k] : NAN;
        for (int k = 0; k < BENCH_ANGLE_BINS; k++) res->ang_psnr[k] = res->ang_n[k] ? res->ang_psnr[k] / (double)res->ang_n[k] : NAN;
    }
    ldir_free(ms);
    warp_out_free(&f);
    frame_free(&fr);
    return rc;
}

/* ---- datasets made for the sweeps and the growth runs ---- */

/* A copy of scene src at dst with every rig's dense count multiplied by num/den and, when rw > 0,
 * every rig's resolution rw x rh. Tokens naming files next to src (meshes, textures) become
 * absolute paths so the copy loads from anywhere. */
static int bench_scene_scaled(const char *src, const char *dst, int num, int den, int rw, int rh, ldir_err *e)
{
    char *text = NULL, dir[BENCH_PATH_MAX];
    size_t len = 0;
    int rc = bench_read_text(src, &text, &len, e);
    if (rc) return rc;
    snprintf(dir, sizeof dir, "%s", src);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = 0; else snprintf(dir, sizeof dir, ".");
    char absdir[PATH_MAX];
    if (!realpath(dir, absdir)) snprintf(absdir, sizeof absdir, "%s", dir);
    size_t cap = 2 * len + 4096, n = 0;
    char *out = ldir_malloc(cap);
    if (!out) {
        ldir_free(text);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    }
    for (char *line = text; line && *line && !rc;) {
        char *nl = strchr(line, '\n');
        if (nl) *nl = 0;
        char *hash = strchr(line, '#');
        if (hash) *hash = 0;
        char *save = NULL, *tok = strtok_r(line, " \t\r", &save);
        int rig = tok && strcmp(tok, "rig") == 0, want_dense = 0, want_res = 0;
        for (; tok && !rc; tok = strtok_r(NULL, " \t\r", &save)) {
            char buf[PATH_MAX + 64], probe[PATH_MAX * 2];
            const char *w = tok;
            if (want_dense) {
                long d = strtol(tok, NULL, 10) * num / den;
                snprintf(buf, sizeof buf, "%ld", d < 1 ? 1 : d);
                w = buf;
                want_dense = 0;
            } else if (want_res) { /* 2: the width, 1: the height */
                snprintf(buf, sizeof buf, "%d", want_res == 2 ? rw : rh);
                w = buf;
                want_res--;
            } else if (rig && strcmp(tok, "dense") == 0) {
                want_dense = 1;
            } else if (rig && rw > 0 && strcmp(tok, "res") == 0) {
                want_res = 2;
            } else if (tok[0] != '/') {
                snprintf(probe, sizeof probe, "%s/%s", dir, tok);
                if (fs_exists(probe) && !fs_is_dir(probe)) {
                    snprintf(buf, sizeof buf, "%s/%s", absdir, tok);
                    w = buf;
                }
            }
            const size_t wl = strlen(w);
            if (n + wl + 2 >= cap) {
                char *no = ldir_realloc(out, cap *= 2);
                if (!no) {
                    rc = err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
                    break;
                }
                out = no;
            }
            memcpy(out + n, w, wl);
            n += wl;
            out[n++] = ' ';
        }
        if (n + 2 < cap) out[n++] = '\n';
        line = nl ? nl + 1 : NULL;
    }
    if (!rc) rc = fs_mkdirs_for(dst, e);
    if (!rc) rc = fs_write_atomic(dst, out, n, e);
    ldir_free(out);
    ldir_free(text);
    return rc;
}

/* DIR/data/NAME: views.txt and scene.scene of the main dataset, its dense/ linked: a dataset of
 * the same views that a prep variant can write its own adaptive/ into. */
static int bench_linked_dataset(bench_ctx *c, const char *name, char *dir, size_t n, ldir_err *e)
{
    char from[BENCH_PATH_MAX * 2], to[BENCH_PATH_MAX * 2], absd[PATH_MAX];
    int rc = bench_pathf(dir, n, e, "%s/%s", c->data, name);
    if (rc) return rc;
    fs_remove_tree(dir);
    if ((rc = fs_mkdirs(dir, e))) return rc;
    const char *files[] = {DATASET_INDEX, DATASET_SCENE};
    for (int k = 0; k < 2 && !rc; k++) {
        snprintf(from, sizeof from, "%s/%s", c->ds_dir, files[k]);
        snprintf(to, sizeof to, "%s/%s", dir, files[k]);
        if (fs_exists(from)) rc = dataset_copy_file(from, to, e);
    }
    if (rc) return rc;
    snprintf(from, sizeof from, "%s/dense", c->ds_dir);
    snprintf(to, sizeof to, "%s/dense", dir);
    if (!realpath(from, absd) || symlink(absd, to) != 0)
        return err_set(e, LDIR_EIO, to, 0, "cannot link the dense views of %s", c->ds_dir);
    return 0;
}

/* ---- the stages ---- */

static int bench_capture(const char *scene_file, const char *dir, double *secs, int64_t *dense,
                         int64_t *sparse, ldir_err *e)
{
    capture_opts co = {.force = 1};
    capture_stats cs;
    int rc = capture_run(scene_file, dir, &co, &cs, e);
    if (rc) return rc;
    *secs = cs.seconds;
    if (dense) *dense = cs.bytes_dense;
    if (sparse) *sparse = cs.bytes_sparse;
    return 0;
}

static int bench_prep(const char *dir, const prep_params *p, double *secs, int64_t *bytes,
                      prep_report *out, ldir_err *e)
{
    prep_report pr;
    const double t0 = now_seconds();
    int rc = prep_run(dir, p, NULL, &pr, e);
    if (rc) return rc;
    *secs = now_seconds() - t0;
    if (bytes) {
        char ad[BENCH_PATH_MAX + 16];
        snprintf(ad, sizeof ad, "%s/%s", dir, PREP_DIR);
        const int64_t a = bench_file_bytes(ad, "patches.bin"), b = bench_file_bytes(ad, PREP_LOOKUP);
        *bytes = a < 0 || b < 0 ? -1 : a + b;
    }
    if (out) *out = pr;
    return 0;
}

static int bench_modes(bench_ctx *c, ldir_err *e)
{
    bench_results *r = c->r;
    for (int m = 0; m < BENCH_NMODES; m++) {
        bench_mode *bm = &r->mode[m];
        bm->name = bench_mode_names[m];
        frame_opts fo = {.mode = bench_mode_frame[m]};
        log_info("bench: render %s", bm->name);
        int rc = bench_render(c, &c->ds, &fo, c->frames, c->nframes, 1, &c->sheet[m], &bm->run, e);
        if (rc) return rc;
        switch (m) {
        case BENCH_ADAPTIVE:
            bm->bytes = r->bytes_store < 0 || r->bytes_lookup < 0 ? -1 : r->bytes_store + r->bytes_lookup;
            bm->completeness = r->comp.adaptive.available ? r->comp.adaptive.share : NAN;
            break;
        case BENCH_DENSE:
            bm->bytes = r->bytes_dense;
            bm->completeness = r->comp.dense.share;
            break;
        default: /* sparse, splat and mesh draw the sparse set */
            bm->bytes = r->bytes_sparse;
            bm->completeness = r->comp.sparse.share;
        }
        if (!bm->run.ok) log_info("bench: %s: n/a (%s)", bm->name, bm->run.note);
    }
    return 0;
}

static int bench_write_png(const char *out, const char *name, const img *im, ldir_err *e)
{
    char p[BENCH_PATH_MAX * 2];
    int rc = bench_pathf(p, sizeof p, e, "%s/img/%s", out, name);
    if (!rc) rc = fs_mkdirs_for(p, e);
    if (!rc) rc = img_write(p, im, NULL, e);
    return rc;
}

static int bench_contact_sheet(bench_ctx *c, ldir_err *e)
{
    bench_results *r = c->r;
    img truth = {0}, sheet = {0};
    const img *cols[BENCH_NMODES + 1];
    char tp[BENCH_PATH_MAX], name[64], labels[BENCH_NMODES + 1][96];
    const char *lab[BENCH_NMODES + 1];
    int n = 0, rc = frames_name(c->truth, r->sheet_frame, tp, sizeof tp, e);
    if (!rc) rc = img_read(tp, &truth, 0, e);
    if (rc) return rc;
    cols[n] = &truth;
    snprintf(labels[n], sizeof labels[n], "truth\nframe %ld\n%dx%d", r->sheet_frame, truth.w, truth.h);
    lab[n] = labels[n];
    snprintf(r->sheet_names[n++], sizeof r->sheet_names[0], "truth");
    if ((rc = bench_write_png(r->out, "truth.png", &truth, e))) goto done;
    for (int m = 0; m < BENCH_NMODES && !rc; m++) {
        if (!c->sheet[m].w) continue;
        img hm = {0};
        snprintf(name, sizeof name, "%s.png", bench_mode_names[m]);
        if ((rc = bench_write_png(r->out, name, &c->sheet[m], e))) break;
        if ((rc = bench_holemap(&c->sheet[m], &truth, &hm, e))) break;
        snprintf(name, sizeof name, "%s_holes.png", bench_mode_names[m]);
        rc = bench_write_png(r->out, name, &hm, e);
        img_free(&hm);
        /* the label: the mode and this frame's own figures (metrics.h, as in the table) */
        metrics mt;
        if (rc || (rc = metrics_frame(&c->sheet[m], &truth, &mt, e))) break;
        snprintf(labels[n], sizeof labels[n], "%s\nPSNR %.2f dB\nholes %.2f %%", bench_mode_names[m],
                 mt.psnr_covered, 100 * mt.holes);
        lab[n] = labels[n];
        cols[n] = &c->sheet[m];
        snprintf(r->sheet_names[n++], sizeof r->sheet_names[0], "%s", bench_mode_names[m]);
    }
    if (!rc && !(rc = bench_sheet(cols, lab, n, &sheet, e)) && !(rc = bench_write_png(r->out, "sheet.png", &sheet, e))) {
        snprintf(r->sheet, sizeof r->sheet, "img/sheet.png");
        r->sheet_cols = n;
    }
done:
    img_free(&sheet);
    img_free(&truth);
    return rc;
}

/* ---- sweeps: what accuracy costs ---- */

static bench_sweep *bench_sweep_new(bench_results *r, const char *name, const char *what, const char *mode)
{
    LDIR_ASSERT(r->nsweeps < BENCH_SWEEPS);
    bench_sweep *s = &r->sweep[r->nsweeps++];
    memset(s, 0, sizeof *s);
    snprintf(s->name, sizeof s->name, "%s", name);
    snprintf(s->what, sizeof s->what, "%s", what);
    snprintf(s->mode, sizeof s->mode, "%s", mode);
    return s;
}

static bench_point *bench_point_new(bench_sweep *s, double x, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static bench_point *bench_point_new(bench_sweep *s, double x, const char *fmt, ...)
{
    LDIR_ASSERT(s->n < BENCH_POINTS_MAX);
    bench_point *p = &s->p[s->n++];
    memset(p, 0, sizeof *p);
    p->x = x;
    p->bytes = -1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->label, sizeof p->label, fmt, ap);
    va_end(ap);
    return p;
}

/* Sparse spacing: the sparse set re-flagged in memory as every K-th view of each circle. */
static int bench_sweep_sparse(bench_ctx *c, ldir_err *e)
{
    static const int full[] = {3, 5, 7, 10, 14}, quick[] = {3, 7};
    const int *ks = c->o->quick ? quick : full;
    const int nk = c->o->quick ? 2 : 5;
    bench_sweep *s = bench_sweep_new(c->r, "sparse spacing", "every K-th dense view", "sparse");
    dataset *ds = &c->ds;
    int *keep = ldir_malloc((size_t)ds->nviews * sizeof *keep);
    if (!keep) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    for (int v = 0; v < ds->nviews; v++) keep[v] = ds->views[v].sparse;
    const int nsparse = ds->nsparse;
    int rc = 0;
    for (int i = 0; i < nk && !rc; i++) {
        int idx[SCENE_MAX_RIGS] = {0}, cnt = 0;
        for (int v = 0; v < ds->nviews; v++) {
            const int ci = ds->views[v].circle;
            ds->views[v].sparse = idx[ci]++ % ks[i] == 0;
            cnt += ds->views[v].sparse;
        }
        ds->nsparse = cnt;
        bench_point *p = bench_point_new(s, ks[i], "K=%d", ks[i]);
        p->bytes = dataset_bytes(ds, 1);
        frame_opts fo = {.mode = FRAME_SPARSE};
        rc = bench_render(c, ds, &fo, c->frames, c->nframes, 1, NULL, &p->run, e);
    }
    for (int v = 0; v < ds->nviews; v++) ds->views[v].sparse = keep[v];
    ds->nsparse = nsparse;
    ldir_free(keep);
    return rc;
}

static int bench_sweep_window(bench_ctx *c, ldir_err *e)
{
    static const double full[] = {15, 30, 45}, quick[] = {15, 45};
    const double *ws = c->o->quick ? quick : full;
    const int nw = c->o->quick ? 2 : 3;
    bench_sweep *s = bench_sweep_new(c->r, "window", "reference window (deg)", "sparse");
    int rc = 0;
    for (int i = 0; i < nw && !rc; i++) {
        bench_point *p = bench_point_new(s, ws[i], "%g deg", ws[i]);
        frame_opts fo = {.mode = FRAME_SPARSE, .window_deg = ws[i]};
        rc = bench_render(c, &c->ds, &fo, c->frames, c->nframes, 1, NULL, &p->run, e);
    }
    return rc;
}

/* Dense count: all views, and every 2nd view (a dataset of half the views, in memory). */
static int bench_sweep_dense(bench_ctx *c, ldir_err *e)
{
    bench_sweep *s = bench_sweep_new(c->r, "dense count", "dense views", "dense");
    const dataset *ds = &c->ds;
    dataset half = *ds;
    half.views = ldir_malloc((size_t)ds->nviews * sizeof *half.views);
    if (!half.views) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    int n = 0, idx[SCENE_MAX_RIGS] = {0};
    for (int c2 = 0; c2 < ds->ncircles; c2++) half.circles[c2].dense = 0;
    for (int v = 0; v < ds->nviews; v++) {
        const int ci = ds->views[v].circle;
        if (idx[ci]++ % 2) continue;
        half.views[n] = ds->views[v];
        half.views[n].id = n;
        half.circles[ci].dense++;
        n++;
    }
    half.nviews = n;
    int rc = 0;
    const dataset *sets[2] = {&half, ds};
    for (int k = 0; k < 2 && !rc; k++) {
        bench_point *p = bench_point_new(s, sets[k]->nviews, "%d views", sets[k]->nviews);
        p->bytes = dataset_bytes(sets[k], 0);
        frame_opts fo = {.mode = FRAME_DENSE};
        rc = bench_render(c, sets[k], &fo, c->frames, c->nframes, 1, NULL, &p->run, e);
    }
    ldir_free(half.views);
    return rc;
}

/* Adaptive: prep again with other parameters into linked copies of the dataset. */
static int bench_sweep_adaptive(bench_ctx *c, ldir_err *e)
{
    bench_sweep *s = bench_sweep_new(c->r, "adaptive prep", "prep parameters", "adaptive");
    bench_point *p0 = bench_point_new(s, 0, "defaults");
    p0->run = c->r->mode[BENCH_ADAPTIVE].run;
    p0->bytes = c->r->mode[BENCH_ADAPTIVE].bytes;
    if (!p0->run.ok) return 0; /* no adaptive renderer: preps for it would measure nothing */
    const int nv = c->o->quick ? 1 : 3;
    int rc = 0;
    for (int k = 0; k < nv && !rc; k++) {
        prep_params pp;
        params_defaults(&pp);
        char name[32], dir[BENCH_PATH_MAX];
        bench_point *p;
        if (k == 0) {
            pp.coverage_pass = 0;
            p = bench_point_new(s, 1, "coverage_pass 0 (thesis)");
            snprintf(name, sizeof name, "prep_nocover");
        } else if (k == 1) {
            pp.merge_voxel_scale = 1.0; /* the default until session 2: one sample per footprint */
            p = bench_point_new(s, 2, "merge_voxel_scale 1");
            snprintf(name, sizeof name, "prep_voxel1");
        } else {
            pp.merge_voxel_scale = 0.5; /* session 2's default: fewer holes, slower builds */
            p = bench_point_new(s, 3, "merge_voxel_scale 0.5");
            snprintf(name, sizeof name, "prep_voxel05");
        }
        double secs;
        dataset ds;
        if ((rc = bench_linked_dataset(c, name, dir, sizeof dir, e)) ||
            (rc = bench_prep(dir, &pp, &secs, &p->bytes, NULL, e)) || (rc = dataset_open(dir, &ds, e)))
            break;
        frame_opts fo = {.mode = FRAME_ADAPTIVE};
        rc = bench_render(c, &ds, &fo, c->frames, c->nframes, 1, NULL, &p->run, e);
        dataset_close(&ds);
    }
    return rc;
}

/* ---- growth ---- */

static bench_growth *bench_growth_new(bench_results *r, const char *name, const char *xname,
                                      const char *unit)
{
    LDIR_ASSERT(r->ngrowth < BENCH_GROWTHS);
    bench_growth *g = &r->growth[r->ngrowth++];
    memset(g, 0, sizeof *g);
    snprintf(g->name, sizeof g->name, "%s", name);
    snprintf(g->xname, sizeof g->xname, "%s", xname);
    snprintf(g->unit, sizeof g->unit, "%s", unit);
    return g;
}

/* A point: time t (renders: the median frame; tmean the mean frame, NaN for capture and prep). */
static void bench_growth_add_t(bench_growth *g, double x, double t, double tmean)
{
    if (g->n >= BENCH_POINTS_MAX || !isfinite(t)) return;
    g->x[g->n] = x;
    g->t[g->n] = t;
    g->tmean[g->n] = tmean;
    g->n++;
    g->fit_ok = bench_fit_loglog(g->x, g->t, g->n, &g->slope, NULL, &g->r2) == 0;
}

/* A render point: its median frame time, and how many of its frames rebuilt the LDI. */
static void bench_growth_add(bench_growth *g, double x, const bench_run_result *res)
{
    if (g->n >= BENCH_POINTS_MAX || !isfinite(res->ms_median)) return;
    g->timed += res->frames;
    g->regens += res->regens;
    bench_growth_add_t(g, x, res->ms_median, res->ms_mean);
}

static int bench_growth_res(bench_ctx *c, ldir_err *e)
{
    static const int full[][2] = {{296, 222}, {640, 480}, {1280, 720}, {1920, 1080}};
    const int quick[][2] = {{c->r->w, c->r->h}, {2 * c->r->w, 2 * c->r->h}};
    const int nres = c->o->quick ? 2 : 4;
    static const int modes[] = {BENCH_ADAPTIVE, BENCH_SPARSE, BENCH_DENSE};
    int rc = 0;
    for (int mi = 0; mi < 3 && !rc; mi++) {
        const int m = modes[mi];
        if (!c->r->mode[m].run.ok) continue;
        char nm[BENCH_LABEL];
        snprintf(nm, sizeof nm, "render %s", bench_mode_names[m]);
        bench_growth *g = bench_growth_new(c->r, nm, "output pixels", "ms/frame");
        for (int i = 0; i < nres && !rc; i++) {
            const int w = c->o->quick ? quick[i][0] : full[i][0], h = c->o->quick ? quick[i][1] : full[i][1];
            frame_opts fo = {.mode = bench_mode_frame[m], .w = w, .h = h};
            bench_run_result res;
            log_info("bench: growth %s at %dx%d", bench_mode_names[m], w, h);
            if ((rc = bench_render(c, &c->ds, &fo, c->gframes, c->ngframes, 0, NULL, &res, e))) break;
            if (res.ok) bench_growth_add(g, (double)w * h, &res);
        }
    }
    return rc;
}

static int bench_growth_views(bench_ctx *c, ldir_err *e)
{
    bench_results *r = c->r;
    bench_growth *gc = bench_growth_new(r, "capture", "dense views", "s");
    bench_growth *gp = bench_growth_new(r, "prep", "dense views", "s");
    bench_growth *gd = bench_growth_new(r, "render dense", "dense views", "ms/frame");
    bench_growth *ga = bench_growth_new(r, "render adaptive", "dense views", "ms/frame");
    static const int num[] = {1, 1, 2}, den[] = {2, 1, 1};
    int rc = 0;
    for (int i = 0; i < 3 && !rc; i++) {
        char dir[BENCH_PATH_MAX], sc[BENCH_PATH_MAX];
        /* every point captured and prepped here, the main dataset's size included: the first
         * capture of the run also pays for the GL context and a cold page cache */
        dataset ds, *dp = &ds;
        double tcap = NAN, tprep = NAN;
        {
            if ((rc = bench_pathf(dir, sizeof dir, e, "%s/views_%d_%d", c->data, num[i], den[i])) ||
                (rc = bench_pathf(sc, sizeof sc, e, "%s/views_%d_%d.scene", c->data, num[i], den[i])) ||
                (rc = bench_scene_scaled(c->o->scene, sc, num[i], den[i], 0, 0, e)))
                break;
            log_info("bench: growth: capture and prep with %d/%d of the views", num[i], den[i]);
            prep_params pp;
            params_defaults(&pp);
            if ((rc = bench_capture(sc, dir, &tcap, NULL, NULL, e)) ||
                (rc = bench_prep(dir, &pp, &tprep, NULL, NULL, e)) || (rc = dataset_open(dir, &ds, e)))
                break;
            dp = &ds;
        }
        const double nv = dp->nviews;
        bench_growth_add_t(gc, nv, tcap, NAN);
        bench_growth_add_t(gp, nv, tprep, NAN);
        const int modes[2] = {FRAME_DENSE, FRAME_ADAPTIVE};
        bench_growth *gs[2] = {gd, ga};
        for (int k = 0; k < 2 && !rc; k++) {
            frame_opts fo = {.mode = modes[k]};
            bench_run_result res;
            if (!(rc = bench_render(c, dp, &fo, c->gframes, c->ngframes, 0, NULL, &res, e)) && res.ok)
                bench_growth_add(gs[k], nv, &res);
        }
        dataset_close(&ds);
    }
    return rc;
}

/* ---- the HD target, from a capture at its size ---- */

/* The scene's rig at BENCH_HD_W x BENCH_HD_H (--quick: twice the frame size), captured and prepped
 * into DIR/data/hd, and the measured frames of the path rendered at that size in adaptive, sparse
 * and splat mode (one thread, no truth): the issue's "at least 30 fps at 1280x720 (from a capture
 * at that size)". The growth run renders the main capture at that size instead, which is another
 * question (fewer, larger patches). A mode that cannot run is n/a, as in the other runs. */
static int bench_hd(bench_ctx *c, ldir_err *e)
{
    bench_hd_result *hd = &c->r->hd;
    hd->w = c->o->quick ? 2 * c->r->w : BENCH_HD_W;
    hd->h = c->o->quick ? 2 * c->r->h : BENCH_HD_H;
    char dir[BENCH_PATH_MAX], sc[BENCH_PATH_MAX];
    dataset ds;
    int rc = 0;
    if ((rc = bench_pathf(dir, sizeof dir, e, "%s/hd", c->data)) ||
        (rc = bench_pathf(sc, sizeof sc, e, "%s/hd.scene", c->data)) ||
        (rc = bench_scene_scaled(c->o->scene, sc, 1, 1, hd->w, hd->h, e)))
        return rc;
    log_info("bench: capture and prep at %dx%d", hd->w, hd->h);
    prep_params pp;
    params_defaults(&pp);
    if ((rc = bench_capture(sc, dir, &hd->t_capture, NULL, NULL, e)) ||
        (rc = bench_prep(dir, &pp, &hd->t_prep, NULL, NULL, e)) || (rc = dataset_open(dir, &ds, e)))
        return rc;
    hd->views = ds.nviews;
    static const int modes[BENCH_HD_MODES] = {BENCH_ADAPTIVE, BENCH_SPARSE, BENCH_SPLAT};
    for (int k = 0; k < BENCH_HD_MODES && !rc; k++) {
        frame_opts fo = {.mode = bench_mode_frame[modes[k]], .w = hd->w, .h = hd->h};
        log_info("bench: %s at %dx%d", bench_mode_names[modes[k]], hd->w, hd->h);
        rc = bench_render(c, &ds, &fo, c->frames, c->nframes, 0, NULL, &hd->run[k], e);
    }
    dataset_close(&ds);
    hd->ok = !rc;
    return rc;
}

/* ---- the bare warp loop ---- */

/* bench_warp_run (bench_warp.c); a kernel that cannot run is n/a with the reason, as a mode is;
 * only running out of memory stops the bench. */
static int bench_warp(bench_ctx *c, ldir_err *e)
{
    ldir_err we = {0};
    const int rc = bench_warp_run(c->o->quick ? BENCH_QUICK_WARP_REPS : BENCH_WARP_REPS, &c->r->warp, &we);
    if (rc == LDIR_ENOMEM) return err_set(e, rc, NULL, 0, "%s", we.msg);
    if (rc) log_info("bench: warp loop: n/a (%s)", c->r->warp.note);
    return 0;
}

/* ---- both cores: 1 thread against BENCH_THREADS, measured back to back ---- */

/* Each timing is repeated, 1 and BENCH_THREADS threads interleaved (1, 2, 1, 2), and the fastest
 * run of each kept: on a shared machine other processes only ever add time, so the minimum is the
 * least disturbed figure, and interleaving spreads a burst of outside load over both. */
#define BENCH_CORES_REPEAT 2
#define BENCH_QUICK_CORES_REPEAT 1

/* FNV-1a 64 over a frame's R G B A Z bits: equal hashes of equal frames, and two frames that
 * differ anywhere collide with probability 2^-64. */
#define BENCH_FNV_OFFSET 1469598103934665603ULL
#define BENCH_FNV_PRIME 1099511628211ULL
static uint64_t bench_fnv(uint64_t h, const void *p, size_t n)
{
    const unsigned char *b = p;
    for (size_t i = 0; i < n; i++) h = (h ^ b[i]) * BENCH_FNV_PRIME;
    return h;
}

static uint64_t bench_frame_hash(const warp_out *f)
{
    const size_t n = (size_t)f->w * (size_t)f->h;
    uint64_t h = bench_fnv(BENCH_FNV_OFFSET, f->rgb, 3 * n * sizeof *f->rgb);
    h = bench_fnv(h, f->a, n * sizeof *f->a);
    return bench_fnv(h, f->z, n * sizeof *f->z);
}

/* One render thread: its own renderer over frames a..b in order (as cmd_render's workers), the
 * hash of every frame into hash[k - a]. */
typedef struct bench_job {
    const dataset *ds;
    const campath *path;
    const frame_opts *fo;
    long a, b;
    uint64_t *hash;
    ldir_err e;
    int rc;
} bench_job;

static int bench_job_run(bench_job *j)
{
    frame_renderer fr;
    memset(&fr, 0, sizeof fr);
    warp_out f = {0};
    int rc = frame_init(&fr, j->ds, j->path, j->fo, &j->e);
    if (rc) return rc;
    if (!(rc = warp_out_init(&f, fr.w, fr.h, &j->e)))
        for (long k = j->a; k <= j->b && !rc; k++)
            if (!(rc = frame_render(&fr, k, &f, NULL, &j->e))) j->hash[k - j->a] = bench_frame_hash(&f);
    warp_out_free(&f);
    frame_free(&fr);
    return rc;
}

static void *bench_job_main(void *arg)
{
    bench_job *j = arg;
    j->rc = bench_job_run(j);
    return NULL;
}

/* Frames 0..n-1 of the path on nt threads, contiguous ranges (`ldir render --threads`: the
 * schedule of frame.h is per frame, so any split gives the same pixels); the reference cache is
 * split over the threads as there. Wall time from the first frame_init to the last join. A renderer
 * that fails is reported in note (return 0, *wall NaN); only a failed thread start is an error. */
static int bench_render_threads(const dataset *ds, const campath *path, const frame_opts *fo0, long n,
                                int nt, uint64_t *hash, double *wall, char *note, size_t nnote,
                                ldir_err *e)
{
    LDIR_ASSERT(nt >= 1 && nt <= BENCH_THREADS && n >= 1);
    frame_opts fo = *fo0;
    fo.cache_bytes = ((size_t)CACHE_DEFAULT_MB << 20) / (size_t)nt;
    bench_job jobs[BENCH_THREADS];
    pthread_t tid[BENCH_THREADS];
    int started[BENCH_THREADS] = {0}, rc = 0;
    for (int t = 0; t < nt; t++) {
        jobs[t] = (bench_job){.ds = ds, .path = path, .fo = &fo, .a = n * t / nt,
                              .b = n * (t + 1) / nt - 1};
        jobs[t].hash = hash + jobs[t].a;
    }
    const double t0 = now_seconds();
    if (nt == 1) {
        jobs[0].rc = bench_job_run(&jobs[0]);
    } else {
        for (int t = 0; t < nt && !rc; t++) {
            const int prc = pthread_create(&tid[t], NULL, bench_job_main, &jobs[t]);
            started[t] = prc == 0;
            if (!started[t])
                rc = err_set(e, LDIR_ENOMEM, NULL, 0, "cannot start bench render thread %d: %s", t,
                             err_thread_why(prc));
        }
        for (int t = 0; t < nt; t++)
            if (started[t]) pthread_join(tid[t], NULL);
    }
    *wall = now_seconds() - t0;
    for (int t = 0; t < nt && !rc; t++)
        if (jobs[t].rc) {
            snprintf(note, nnote, "thread %d of %d: %.1000s", t, nt, jobs[t].e.msg);
            *wall = NAN;
            break;
        }
    return rc;
}

static bench_cores_row *bench_cores_new(bench_results *r, const char *fmt, ...)
    __attribute__((format(printf, 2, 3)));
static bench_cores_row *bench_cores_new(bench_results *r, const char *fmt, ...)
{
    LDIR_ASSERT(r->ncores < BENCH_CORES_ROWS);
    bench_cores_row *q = &r->cores_row[r->ncores++];
    memset(q, 0, sizeof *q);
    q->wall[0] = q->wall[1] = q->speedup = NAN;
    q->differ = -1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(q->name, sizeof q->name, fmt, ap);
    va_end(ap);
    return q;
}

/* Files a and b have the same bytes: 1; differ: 0; unreadable: -1. */
static int bench_same_file(const char *a, const char *b)
{
    FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
    int same = fa && fb ? 1 : -1;
    while (same == 1) {
        char ba[1 << 14], bb[1 << 14];
        const size_t na = fread(ba, 1, sizeof ba, fa), nb = fread(bb, 1, sizeof bb, fb);
        if (na != nb || memcmp(ba, bb, na) != 0) same = 0;
        else if (na == 0) break;
    }
    if (fa) fclose(fa);
    if (fb) fclose(fb);
    return same;
}

/* prep_run_ex with 1 and BENCH_THREADS threads, each into its own linked copy of the dataset;
 * the outputs compared byte for byte. */
static int bench_cores_prep(bench_ctx *c, ldir_err *e)
{
    bench_cores_row *q = bench_cores_new(c->r, "prep (prep_opts.threads)");
    q->items = c->ds.nviews;
    char dir[2][BENCH_PATH_MAX];
    int rc = 0;
    const int reps = c->o->quick ? BENCH_QUICK_CORES_REPEAT : BENCH_CORES_REPEAT;
    q->repeats = reps;
    q->differ = 0;
    for (int it = 0; it < 2 * reps && !rc; it++) {
        const int k = it % 2, nt = k ? BENCH_THREADS : 1;
        char name[32];
        snprintf(name, sizeof name, "cores_prep_t%d", nt);
        prep_params pp;
        params_defaults(&pp);
        const prep_opts po = {.threads = nt};
        prep_report pr;
        log_info("bench: both cores: prep on %d thread%s", nt, nt > 1 ? "s" : "");
        if ((rc = bench_linked_dataset(c, name, dir[k], sizeof dir[k], e))) break;
        const double t0 = now_seconds();
        if ((rc = prep_run_ex(dir[k], &pp, NULL, &po, &pr, e))) break;
        const double t = now_seconds() - t0;
        if (!(q->wall[k] <= t)) q->wall[k] = t; /* NaN at first */
        if (!k) continue;
        /* after every threaded run: its outputs against the 1-thread run's */
        static const char *const outs[] = {"patches.bin", PREP_LOOKUP};
        for (int f = 0; f < 2; f++) {
            char a[BENCH_PATH_MAX * 2], b[BENCH_PATH_MAX * 2];
            snprintf(a, sizeof a, "%s/%s/%s", dir[0], PREP_DIR, outs[f]);
            snprintf(b, sizeof b, "%s/%s/%s", dir[1], PREP_DIR, outs[f]);
            q->differ += bench_same_file(a, b) != 1;
        }
    }
    if (rc) return rc;
    q->ok = 1;
    q->speedup = q->wall[0] / q->wall[1];
    return 0;
}

/* Every mode with an LDI over the measured frames (0 .. n-1, a walkthrough), 1 thread and then
 * BENCH_THREADS; the frames' hashes compared. Mesh mode has one GL context per process in
 * `ldir render` (it renders on one thread there), so it is not run here. */
static int bench_cores_render(bench_ctx *c, ldir_err *e)
{
    static const int modes[] = {BENCH_ADAPTIVE, BENCH_SPARSE, BENCH_SPLAT, BENCH_DENSE};
    const long n = c->nframes;
    uint64_t *hash[2] = {ldir_calloc((size_t)n, sizeof(uint64_t)), ldir_calloc((size_t)n, sizeof(uint64_t))};
    int rc = hash[0] && hash[1] ? 0 : err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for %ld frame hashes", n);
    for (size_t mi = 0; mi < sizeof modes / sizeof *modes && !rc; mi++) {
        const int m = modes[mi];
        bench_cores_row *q = bench_cores_new(c->r, "render %s", bench_mode_names[m]);
        q->items = n;
        if (!c->r->mode[m].run.ok) {
            snprintf(q->note, sizeof q->note, "the mode is n/a in Table 5.1");
            continue;
        }
        adaptive_set ad;
        memset(&ad, 0, sizeof ad);
        frame_opts fo = {.mode = bench_mode_frame[m]};
        /* one patch set shared by the threads, opened outside the timing (as cmd_render) */
        if (m == BENCH_ADAPTIVE) {
            if ((rc = adaptive_open(&ad, &c->ds, e))) break;
            fo.adaptive = &ad;
        }
        const int reps = c->o->quick ? BENCH_QUICK_CORES_REPEAT : BENCH_CORES_REPEAT;
        q->repeats = reps;
        q->differ = 0;
        int failed = 0;
        for (int it = 0; it < 2 * reps && !rc && !failed; it++) {
            const int k = it % 2, nt = k ? BENCH_THREADS : 1;
            log_info("bench: both cores: render %s on %d thread%s", bench_mode_names[m], nt, nt > 1 ? "s" : "");
            double t = NAN;
            /* hash[0]: the first 1-thread run, the reference every later run is compared with */
            uint64_t *hk = it == 0 ? hash[0] : hash[1];
            rc = bench_render_threads(&c->ds, &c->path, &fo, n, nt, hk, &t, q->note, sizeof q->note, e);
            if (rc || !isfinite(t)) {
                failed = 1;
                break;
            }
            if (!(q->wall[k] <= t)) q->wall[k] = t;
            if (it)
                for (long i = 0; i < n; i++) q->differ += hash[0][i] != hash[1][i];
        }
        if (m == BENCH_ADAPTIVE) adaptive_close(&ad);
        if (rc || failed) continue;
        q->ok = 1;
        q->speedup = q->wall[0] / q->wall[1];
    }
    ldir_free(hash[0]);
    ldir_free(hash[1]);
    return rc;
}

static int bench_cores(bench_ctx *c, ldir_err *e)
{
    bench_loadavg(c->r->load_cores[0]);
    int rc = bench_cores_prep(c, e);
    if (!rc) rc = bench_cores_render(c, e);
    bench_loadavg(c->r->load_cores[1]);
    return rc;
}

/* ---- plots ---- */

static int bench_plots(bench_ctx *c, ldir_err *e)
{
    bench_results *r = c->r;
    char p[BENCH_PATH_MAX * 2];
    int rc = 0;
    for (int which = 0; which < 2 && !rc; which++) {
        bench_plot pl;
        memset(&pl, 0, sizeof pl);
        snprintf(pl.title, sizeof pl.title, "%s against time per frame (%dx%d, %ld frames; modes: dot median, line to mean)",
                 which ? "Holes" : "PSNR", r->w, r->h, r->frames);
        snprintf(pl.xlabel, sizeof pl.xlabel, "ms per frame (median; modes also mean)");
        snprintf(pl.ylabel, sizeof pl.ylabel, which ? "holes (%% of truth-covered)" : "PSNR covered (dB)");
        pl.logx = 1;
        /* a series per mode (its colour in every plot): the median frame time, joined to the mean */
        for (int m = 0; m < BENCH_NMODES; m++) {
            const bench_run_result *q = &r->mode[m].run;
            const double y = !q->ok ? NAN : which ? 100 * q->holes : q->psnr;
            bench_plot_add(&pl, m, r->mode[m].name, q->ok ? q->ms_median : NAN, y, r->mode[m].name);
            bench_plot_add(&pl, m, r->mode[m].name, q->ok ? q->ms_mean : NAN, y, NULL);
        }
        for (int s = 0; s < r->nsweeps; s++)
            for (int i = 0; i < r->sweep[s].n; i++) {
                const bench_point *pt = &r->sweep[s].p[i];
                if (pt->run.ok)
                    bench_plot_add(&pl, BENCH_NMODES + s, r->sweep[s].name, pt->run.ms_median,
                                   which ? 100 * pt->run.holes : pt->run.psnr, pt->label);
                else
                    bench_plot_add(&pl, BENCH_NMODES + s, r->sweep[s].name, NAN, NAN, pt->label);
            }
        if ((rc = bench_pathf(p, sizeof p, e, "%s/plots/%s.svg", r->out, which ? "accuracy_holes" : "accuracy_psnr")))
            break;
        rc = bench_svg_write(p, &pl, e);
    }
    if (!rc) { /* PSNR against the angle to the nearest reference (issue 20) */
        bench_plot pl;
        memset(&pl, 0, sizeof pl);
        snprintf(pl.title, sizeof pl.title, "PSNR against the angle to the nearest reference view (%dx%d)", r->w, r->h);
        snprintf(pl.xlabel, sizeof pl.xlabel, "degrees to the nearest reference view");
        snprintf(pl.ylabel, sizeof pl.ylabel, "PSNR covered (dB, bin mean)");
        for (int m = 0; m < BENCH_NMODES; m++) {
            const bench_run_result *q = &r->mode[m].run;
            pl.s[m].lines = 1;
            for (int k = 0; k < BENCH_ANGLE_BINS; k++)
                if (q->ok && q->ang_n[k] > 0)
                    bench_plot_add(&pl, m, r->mode[m].name, (k + 0.5) * q->ang_bin_deg, q->ang_psnr[k], NULL);
            if (pl.nseries <= m) bench_plot_add(&pl, m, r->mode[m].name, NAN, NAN, NULL);
        }
        if (!(rc = bench_pathf(p, sizeof p, e, "%s/plots/psnr_angle.svg", r->out))) rc = bench_svg_write(p, &pl, e);
    }
    for (int which = 0; which < 2 && !rc; which++) {
        bench_plot pl;
        memset(&pl, 0, sizeof pl);
        snprintf(pl.title, sizeof pl.title, "%s", which ? "Time against dense views" : "Render time against output pixels");
        snprintf(pl.xlabel, sizeof pl.xlabel, "%s", which ? "dense views" : "output pixels");
        snprintf(pl.ylabel, sizeof pl.ylabel, "%s", which ? "seconds (capture, prep: a run; render: a frame)" : "median ms per frame");
        pl.logx = pl.logy = 1;
        int k = 0;
        for (int g = 0; g < r->ngrowth; g++) {
            const bench_growth *gr = &r->growth[g];
            if ((strcmp(gr->xname, "dense views") == 0) != which || gr->n == 0) continue;
            char nm[BENCH_LABEL];
            if (gr->fit_ok) snprintf(nm, sizeof nm, "%s (slope %.2f)", gr->name, gr->slope);
            else snprintf(nm, sizeof nm, "%s", gr->name);
            /* one unit on the axis: the views plot is in seconds, render times come in ms */
            const double to_axis = which && strcmp(gr->unit, "s") != 0 ? 1e-3 : 1.0;
            for (int i = 0; i < gr->n; i++) bench_plot_add(&pl, k, nm, gr->x[i], gr->t[i] * to_axis, NULL);
            k++;
        }
        if ((rc = bench_pathf(p, sizeof p, e, "%s/plots/%s.svg", r->out, which ? "growth_views" : "growth_res")))
            break;
        rc = bench_svg_write(p, &pl, e);
    }
    return rc;
}

/* ---- the run ---- */

void bench_results_free(bench_results *r)
{
    ldir_free(r);
}

static void bench_ctx_free(bench_ctx *c)
{
    for (int m = 0; m < BENCH_NMODES; m++) img_free(&c->sheet[m]);
    if (c->ds_open) dataset_close(&c->ds);
    if (c->path_open) path_free(&c->path);
    ldir_free(c->frames);
    ldir_free(c->gframes);
}

int bench_run(const bench_opts *o, bench_results **out, ldir_err *e)
{
    *out = NULL;
    LDIR_ASSERT(o->scene && o->path && o->out);
    const double t0 = now_seconds();
    bench_ctx c;
    memset(&c, 0, sizeof c);
    c.o = o;
    bench_results *r = c.r = ldir_calloc(1, sizeof *r);
    if (!r) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    r->quick = o->quick;
    snprintf(r->scene, sizeof r->scene, "%s", o->scene);
    snprintf(r->path, sizeof r->path, "%s", o->path);
    snprintf(r->out, sizeof r->out, "%s", o->out);
    bench_machine(r);
    int rc = 0;
    if ((rc = bench_pathf(c.data, sizeof c.data, e, "%s/data", o->out)) ||
        (rc = bench_pathf(c.ds_dir, sizeof c.ds_dir, e, "%s/ds", c.data)) ||
        (rc = bench_pathf(c.truth, sizeof c.truth, e, "%s/truth/t.####.exr", c.data)) ||
        (rc = fs_mkdirs(c.data, e)))
        goto done;
    if ((rc = path_load(o->path, &c.path, e))) goto done;
    c.path_open = 1;
    r->path_frames = c.path.nframes;

    log_info("bench: capture %s", o->scene);
    if ((rc = bench_capture(o->scene, c.ds_dir, &r->t_capture, &r->bytes_dense, &r->bytes_sparse, e)) ||
        (rc = dataset_open(c.ds_dir, &c.ds, e)))
        goto done;
    c.ds_open = 1;
    r->views = c.ds.nviews;
    r->sparse_views = c.ds.nsparse;
    log_info("bench: prep");
    prep_params pp;
    params_defaults(&pp);
    prep_report pr;
    int64_t ab;
    if ((rc = bench_prep(c.ds_dir, &pp, &r->t_prep, &ab, &pr, e))) goto done;
    r->bytes_store = pr.bytes_store;
    r->bytes_lookup = pr.bytes_lookup;
    r->prep_completeness = pr.completeness;

    /* the frames measured: contiguous from 0, so one truth run renders them */
    const long want = o->quick ? BENCH_QUICK_FRAMES : c.path.nframes;
    const long gwant = o->quick ? BENCH_QUICK_GROWTH_FRAMES : BENCH_GROWTH_FRAMES;
    if ((rc = bench_pick(want < c.path.nframes ? want : c.path.nframes, want, &c.frames, &c.nframes, e)) ||
        (rc = bench_pick(c.path.nframes < gwant ? c.path.nframes : gwant, gwant, &c.gframes, &c.ngframes, e)))
        goto done;
    r->growth_first = c.gframes[0];
    r->growth_frames = c.ngframes;
    r->frames = c.nframes;
    r->sheet_frame = c.frames[c.nframes / 2];
    log_info("bench: truth, %ld frames", c.nframes);
    const frame_list measured = {.n = c.nframes, .k = c.frames};
    truth_opts to = {.frames = &measured};
    long nt;
    double tt = now_seconds();
    if ((rc = truth_run(o->scene, o->path, c.truth, &to, &nt, e))) goto done;
    r->t_truth = now_seconds() - tt;
    cam c0;
    if ((rc = path_camera(&c.path, 0, 0, 0, &c0, e))) goto done;
    r->w = c0.w;
    r->h = c0.h;
    log_info("bench: completeness");
    if ((rc = compl_run(&c.ds, c.truth, c.frames, c.nframes, &r->comp, e))) goto done;

    if ((rc = bench_modes(&c, e)) || (rc = bench_contact_sheet(&c, e))) goto done;
    log_info("bench: sweeps");
    if ((rc = bench_sweep_sparse(&c, e)) || (rc = bench_sweep_window(&c, e)) ||
        (rc = bench_sweep_dense(&c, e)) || (rc = bench_sweep_adaptive(&c, e)))
        goto done;
    log_info("bench: growth");
    if ((rc = bench_growth_res(&c, e)) || (rc = bench_growth_views(&c, e))) goto done;
    log_info("bench: the HD target");
    if ((rc = bench_hd(&c, e))) goto done;
    log_info("bench: warp loop");
    if ((rc = bench_warp(&c, e))) goto done;
    log_info("bench: both cores");
    if ((rc = bench_cores(&c, e))) goto done;
    if ((rc = bench_plots(&c, e))) goto done;
    r->t_total = now_seconds() - t0;
    bench_loadavg(r->load_end);
    bench_date(r->date_end, sizeof r->date_end);
    char rp[BENCH_PATH_MAX * 2];
    if ((rc = bench_pathf(rp, sizeof rp, e, "%s/report.md", o->out)) ||
        (rc = bench_report_write(r, rp, e)))
        goto done;
done:
    bench_ctx_free(&c);
    if (rc) {
        ldir_free(r);
        return rc;
    }
    *out = r;
    return 0;
}
