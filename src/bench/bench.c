/* bench.c: the `ldir bench` driver (bench.h, docs/bench.md): capture, prep, truth, every render
 * mode measured against the truth, the contact sheet and the order of the stages, all measured in
 * this run on this machine. The sweeps, growth and HD runs are bench_sweep.c, both cores
 * bench_cores.c; the report is written by bench_report.c, the figures by bench_plots.c (through
 * bench_svg.c) and bench_sheet.c. Every frame is rendered by the runner (render/run.h). */
#define _GNU_SOURCE 1 /* realpath, symlink */
#include "bench/bench_int.h"

#include <errno.h>
#include <limits.h>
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
#include "render/run.h"
#include "render/warp.h"
#include "scene/path.h"
#include "scene/scene.h"
/* Frame metrics averaged per run, in bench_render's order: psnr, psnr_frame, ssim, holes, wrong,
 * wrong_tight, extra. */
#define BENCH_NMETRICS 7

const int bench_mode_frame[BENCH_NMODES] = {FRAME_ADAPTIVE, FRAME_SPARSE, FRAME_SPLAT, FRAME_DENSE, FRAME_MESH};

const char *bench_mode_name(int m)
{
    return frame_mode_name(bench_mode_frame[m]);
}


/* ---- small helpers ---- */

int bench_pathf(char *out, size_t n, ldir_err *e, const char *fmt, ...)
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

void bench_loadavg(double l[3])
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

/* ---- one render run ---- */

static void bench_result_clear(bench_run_result *res)
{
    memset(res, 0, sizeof *res);
    res->ms_median = res->ms_min = res->ms_max = res->ms_mean = NAN;
    res->psnr = res->psnr_frame = res->ssim = res->holes = res->wrong = res->extra = res->refs = NAN;
    res->wrong_tight = res->listed_share = NAN;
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

/* A measuring run's sums (bench_render's after-hook, on the runner's one thread). */
typedef struct bench_measure {
    bench_ctx *c;
    const dataset *ds;
    int measure;             /* against the truth frames */
    int sparse_set;          /* the mode draws the sparse set (the reference angle's set) */
    img *keep;               /* NULL, or receives frame sheet_frame */
    bench_run_result *res;
    double sum[BENCH_NMETRICS];
    long cnt[BENCH_NMETRICS];
} bench_measure;

/* One frame against its truth: the metrics' sums, the PSNR-against-angle bin, the sheet frame. */
static int bench_measure_frame(void *user, const run_frame *f, ldir_err *e)
{
    bench_measure *bm = user;
    bench_run_result *res = bm->res;
    if (!bm->measure) return 0;
    char tp[BENCH_PATH_MAX];
    img ri = {0}, ti = {0};
    metrics m;
    int rc;
    if (!(rc = bench_frame_img(f->out, &ri, e)) && !(rc = frames_name(bm->c->truth, f->k, tp, sizeof tp, e)) &&
        !(rc = img_read(tp, &ti, 0, e)))
        rc = metrics_frame(&ri, &ti, &m, e);
    if (!rc) {
        const double v[BENCH_NMETRICS] = {m.psnr_covered, m.psnr_frame,    m.ssim, m.holes,
                                          m.wrong_surface, m.wrong_surface_tight, m.extra};
        for (int k = 0; k < BENCH_NMETRICS; k++)
            if (isfinite(v[k])) {
                bm->sum[k] += v[k];
                bm->cnt[k]++;
            }
        cam fc;
        if (isfinite(m.psnr_covered) && isfinite(res->ang_bin_deg) && !(rc = frame_camera(f->r, f->k, &fc, e))) {
            const double deg = eval_ref_angle_deg(bm->ds, cam_center(&fc), bm->sparse_set);
            if (isfinite(deg)) {
                const double b = floor(deg / res->ang_bin_deg);
                const int k = b < BENCH_ANGLE_BINS - 1 ? (int)b : BENCH_ANGLE_BINS - 1;
                res->ang_psnr[k] += m.psnr_covered;
                res->ang_n[k]++;
            }
        }
        if (bm->keep && f->k == bm->c->r->sheet_frame) {
            img_free(bm->keep);
            *bm->keep = ri;
            ri.px = NULL;
        }
    }
    img_free(&ri);
    img_free(&ti);
    return rc;
}

/* Render frames[0..n-1] of the path from ds with fo on one thread (the runner, render/run.h, as
 * `ldir render` renders them). With measure (truth frames at fo's resolution) each frame is also
 * measured; keep (if not NULL) receives frame sheet_frame. A renderer that cannot be set up or
 * fails on a frame is not an error of the bench: res->ok = 0 and res->note say why. */
int bench_render(bench_ctx *c, const dataset *ds, const frame_opts *fo, const long *frames, long n,
                 int measure, img *keep, bench_run_result *res, ldir_err *e)
{
    bench_result_clear(res);
    run_rec *rec = ldir_calloc((size_t)n, sizeof *rec);
    double *ms = ldir_calloc((size_t)n, sizeof *ms);
    if (!rec || !ms) {
        ldir_free(rec);
        ldir_free(ms);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    }
    res->ang_bin_deg = ds->ncircles > 0 && ds->circles[0].dense > 0
                           ? BENCH_ANGLE_BIN_SPACINGS * 360.0 / ds->circles[0].dense : NAN;
    bench_measure bm = {.c = c, .ds = ds, .measure = measure, .keep = keep, .res = res,
                        .sparse_set = fo->mode == FRAME_SPARSE || fo->mode == FRAME_SPLAT ||
                                      fo->mode == FRAME_MESH};
    const run_opts ro = {.ds = ds, .path = &c->path, .fo = *fo, .frames = frames, .n = n, .threads = 1,
                         .cache_bytes = fo->cache_bytes, .after = bench_measure_frame, .user = &bm};
    run_result rr;
    ldir_err fe = {0};
    int rc = run_frames(&ro, rec, &rr, &fe);
    if (rc && rr.fail == RUN_FAIL_HOOK) {
        *e = fe;
    } else if (rc && rr.fail == RUN_FAIL_FRAME) {
        snprintf(res->note, sizeof res->note, "frame %ld: %.1000s", rr.fail_k, fe.msg);
        rc = 0;
    } else if (rc) {
        snprintf(res->note, sizeof res->note, "%s", fe.msg);
        rc = 0;
    } else {
        double refs = 0, share = 0;
        long nshare = 0;
        for (long i = 0; i < n; i++) {
            const frame_stats *st = &rec[i].st;
            refs += st->refs;
            res->regens += st->regenerated != 0;
            if (st->regenerated && st->store_patches) share += (double)st->listed / st->store_patches, nshare++;
            ms[i] = rec[i].st.ms_total;
        }
        res->ok = 1;
        res->frames = n;
        bench_time_stats(ms, n, res);
        res->refs = refs / (double)n;
        if (nshare) res->listed_share = share / (double)nshare;
        double *dst[BENCH_NMETRICS] = {&res->psnr,  &res->psnr_frame,  &res->ssim, &res->holes,
                                       &res->wrong, &res->wrong_tight, &res->extra};
        for (int k = 0; k < BENCH_NMETRICS; k++) *dst[k] = bm.cnt[k] ? bm.sum[k] / (double)bm.cnt[k] : NAN;
        for (int k = 0; k < BENCH_ANGLE_BINS; k++)
            res->ang_psnr[k] = res->ang_n[k] ? res->ang_psnr[k] / (double)res->ang_n[k] : NAN;
    }
    ldir_free(ms);
    ldir_free(rec);
    return rc;
}

/* ---- datasets made for the sweeps and the growth runs ---- */

/* A copy of scene src at dst with every rig's dense count multiplied by num/den (at least 1) and,
 * when rw > 0, every rig's resolution rw x rh: the scene read and written by the scene module
 * (scene.h), loaded from its absolute path so that its mesh and texture files resolve to absolute
 * paths and the copy loads from anywhere. */
int bench_scene_scaled(const char *src, const char *dst, int num, int den, int rw, int rh, ldir_err *e)
{
    char abs[PATH_MAX];
    if (!realpath(src, abs)) return err_set(e, LDIR_EMISSING, src, 0, "cannot open: %s", strerror(errno));
    scene s;
    int rc = scene_load(abs, &s, e);
    if (rc) return rc;
    for (int i = 0; i < s.nrigs; i++) {
        scene_rig *g = &s.rigs[i];
        const long d = (long)g->dense * num / den;
        g->dense = d < 1 ? 1 : d > SCENE_MAX_DENSE ? SCENE_MAX_DENSE : (int)d;
        if (g->sparse_every > g->dense) g->sparse_every = g->dense;
        if (rw > 0) {
            g->w = rw;
            g->h = rh;
        }
    }
    rc = scene_write(&s, dst, e);
    scene_free(&s);
    return rc;
}

/* DIR/data/NAME: views.txt and scene.scene of the main dataset, its dense/ linked: a dataset of
 * the same views that a prep variant can write its own adaptive/ into. */
int bench_linked_dataset(bench_ctx *c, const char *name, char *dir, size_t n, ldir_err *e)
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

int bench_capture(const char *scene_file, const char *dir, double *secs, int64_t *dense,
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

int bench_prep(const char *dir, const prep_params *p, double *secs, int64_t *bytes,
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
        bm->name = bench_mode_name(m);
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
        snprintf(name, sizeof name, "%s.png", bench_mode_name(m));
        if ((rc = bench_write_png(r->out, name, &c->sheet[m], e))) break;
        if ((rc = bench_holemap(&c->sheet[m], &truth, &hm, e))) break;
        snprintf(name, sizeof name, "%s_holes.png", bench_mode_name(m));
        rc = bench_write_png(r->out, name, &hm, e);
        img_free(&hm);
        /* the label: the mode and this frame's own figures (metrics.h, as in the table) */
        metrics mt;
        if (rc || (rc = metrics_frame(&c->sheet[m], &truth, &mt, e))) break;
        snprintf(labels[n], sizeof labels[n], "%s\nPSNR %.2f dB\nholes %.2f %%", bench_mode_name(m),
                 mt.psnr_covered, 100 * mt.holes);
        lab[n] = labels[n];
        cols[n] = &c->sheet[m];
        snprintf(r->sheet_names[n++], sizeof r->sheet_names[0], "%s", bench_mode_name(m));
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
    if ((rc = bench_sweeps(&c, e))) goto done;
    log_info("bench: growth");
    if ((rc = bench_growths(&c, e))) goto done;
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

