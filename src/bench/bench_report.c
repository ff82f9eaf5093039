/* bench_report.c: DIR/report.md of `ldir bench` (bench.h, docs/bench.md). Every number in it was
 * measured in the run it describes, except the thesis's own figures, which are labelled so. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/fsutil.h"
#include "bench/bench_int.h"

#define BENCH_MB 1e6 /* the thesis's "Mb": 10^6 bytes */

/* Table 5.1 of the thesis (Pentium 4, 1.6 GHz, 256 MB): adaptive, sparse, splat, dense. */
static const double bench_thesis_mb[2][4] = {{97.3, 40.6, 40.6, 286.0}, {44.1, 24.3, 24.3, 170.1}};
static const double bench_thesis_fps[2][4] = {{10.7, 12.2, 7.1, 1.3}, {13.7, 15.3, 9.3, 3.1}};
static const char *const bench_thesis_obj[2] = {"mannequin", "bear"};

/* v with prec decimals and a unit suffix, "n/a" when not finite. */
static const char *bench_num(char *b, size_t n, double v, int prec, const char *unit)
{
    if (!isfinite(v)) snprintf(b, n, "n/a");
    else snprintf(b, n, "%.*f%s", prec, v, unit);
    return b;
}

static const char *bench_mb(char *b, size_t n, int64_t bytes)
{
    if (bytes < 0) snprintf(b, n, "n/a");
    else if (bytes < 100000) snprintf(b, n, "%.1f kB", (double)bytes / 1e3);
    else snprintf(b, n, "%.2f MB", (double)bytes / BENCH_MB);
    return b;
}

/* fps by the median frame (an LDI reused) and over the path (1000 / mean: what rendering the whole
 * path gives, LDI rebuilds included). */
static double bench_fps(const bench_run_result *q)
{
    return q->ok && q->ms_median > 0 ? 1e3 / q->ms_median : NAN;
}

static double bench_fps_mean(const bench_run_result *q)
{
    return q->ok && q->ms_mean > 0 ? 1e3 / q->ms_mean : NAN;
}

static double bench_ratio(double a, double b)
{
    return isfinite(a) && isfinite(b) && b != 0 ? a / b : NAN;
}

static void bench_report_table(FILE *f, const bench_results *r)
{
    static const char *const sel[BENCH_NMODES] = {
        "pre-computed patch lookup table", "closest reference images", "closest reference images",
        "closest reference images", "closest sparse views as depth meshes"};
    static const char *const splat[BENCH_NMODES] = {"no", "no", "yes", "no", "no (triangles)"};
    char a[64], b[64], d[64];
    fprintf(f, "| attribute | adaptive | sparse | sparse + splatting | dense | mesh |\n");
    fprintf(f, "|---|---|---|---|---|---|\n");
    fprintf(f, "| input data size |");
    for (int m = 0; m < BENCH_NMODES; m++) fprintf(f, " %s |", bench_mb(a, sizeof a, r->mode[m].bytes));
    fprintf(f, "\n| frame rate: median ms/frame (min–max); mean ms/frame |");
    for (int m = 0; m < BENCH_NMODES; m++) {
        const bench_run_result *q = &r->mode[m].run;
        if (!q->ok) fprintf(f, " n/a¹ |");
        else fprintf(f, " %.2f ms (%.2f–%.2f); mean %.2f ms |", q->ms_median, q->ms_min, q->ms_max, q->ms_mean);
    }
    fprintf(f, "\n| fps: over the path (1000 / mean ms), by median frame |");
    for (int m = 0; m < BENCH_NMODES; m++) {
        const bench_run_result *q = &r->mode[m].run;
        if (!q->ok) fprintf(f, " n/a¹ |");
        else fprintf(f, " %.1f fps, %.1f fps |", bench_fps_mean(q), bench_fps(q));
    }
    /* ratios to the adaptive column: the comparisons Table 5.1 is for, and what transfers between
     * machines */
    const bench_mode *ad = &r->mode[BENCH_ADAPTIVE];
    fprintf(f, "\n| input data size / adaptive's |");
    for (int m = 0; m < BENCH_NMODES; m++)
        fprintf(f, " %s |", bench_num(a, sizeof a,
                                      ad->bytes > 0 && r->mode[m].bytes >= 0
                                          ? (double)r->mode[m].bytes / (double)ad->bytes : NAN, 2, "×"));
    fprintf(f, "\n| median frame time / adaptive's |");
    for (int m = 0; m < BENCH_NMODES; m++)
        fprintf(f, " %s |", bench_num(a, sizeof a,
                                      r->mode[m].run.ok && ad->run.ok
                                          ? bench_ratio(r->mode[m].run.ms_median, ad->run.ms_median) : NAN,
                                      2, "×"));
    fprintf(f, "\n| mean frame time / adaptive's |");
    for (int m = 0; m < BENCH_NMODES; m++)
        fprintf(f, " %s |", bench_num(a, sizeof a,
                                      r->mode[m].run.ok && ad->run.ok
                                          ? bench_ratio(r->mode[m].run.ms_mean, ad->run.ms_mean) : NAN,
                                      2, "×"));
    fprintf(f, "\n| LDI (re)builds / frames |");
    for (int m = 0; m < BENCH_NMODES; m++) {
        const bench_run_result *q = &r->mode[m].run;
        if (!q->ok) fprintf(f, " n/a |");
        else fprintf(f, " %ld / %ld |", q->regens, q->frames);
    }
    fprintf(f, "\n| lookup: mean share of the store's patches listed per LDI |");
    for (int m = 0; m < BENCH_NMODES; m++)
        fprintf(f, " %s |", bench_num(a, sizeof a, 100 * r->mode[m].run.listed_share, 1, " %"));
    fprintf(f, "\n| reference view selection (mean references per frame) |");
    for (int m = 0; m < BENCH_NMODES; m++)
        fprintf(f, " %s (%s) |", sel[m], bench_num(a, sizeof a, r->mode[m].run.refs, 1, ""));
    fprintf(f, "\n| splatting |");
    for (int m = 0; m < BENCH_NMODES; m++) fprintf(f, " %s |", splat[m]);
    fprintf(f, "\n| holes (mean share of truth-covered pixels) |");
    for (int m = 0; m < BENCH_NMODES; m++)
        fprintf(f, " %s |", bench_num(a, sizeof a, 100 * r->mode[m].run.holes, 3, " %"));
    fprintf(f, "\n| PSNR covered / whole frame (dB), SSIM |");
    for (int m = 0; m < BENCH_NMODES; m++) {
        const bench_run_result *q = &r->mode[m].run;
        fprintf(f, " %s / %s, %s |", bench_num(a, sizeof a, q->psnr, 2, ""),
                bench_num(b, sizeof b, q->psnr_frame, 2, ""), bench_num(d, sizeof d, q->ssim, 4, ""));
    }
    fprintf(f, "\n| wrong surface: ΔZ > 2 %% of Z (share of pixels covered in both) |");
    for (int m = 0; m < BENCH_NMODES; m++)
        fprintf(f, " %s |", bench_num(a, sizeof a, 100 * r->mode[m].run.wrong, 3, " %"));
    fprintf(f, "\n| wrong surface, tight: ΔZ > 0.5 %% of Z (share of pixels covered in both) |");
    for (int m = 0; m < BENCH_NMODES; m++)
        fprintf(f, " %s |", bench_num(a, sizeof a, 100 * r->mode[m].run.wrong_tight, 3, " %"));
    fprintf(f, "\n| completeness of its input set |");
    for (int m = 0; m < BENCH_NMODES; m++)
        fprintf(f, " %s |", bench_num(a, sizeof a, 100 * r->mode[m].completeness, 3, " %"));
    fprintf(f, "\n\n");
    int any = 0;
    for (int m = 0; m < BENCH_NMODES; m++)
        if (!r->mode[m].run.ok) {
            if (!any) fprintf(f, "¹ not measured: ");
            fprintf(f, "%s%s: `%s`", any ? "; " : "", r->mode[m].name, r->mode[m].run.note);
            any = 1;
        }
    if (any) fprintf(f, ".\n\n");
}

static void bench_report_thesis(FILE *f, const bench_results *r)
{
    char a[64], b[64], d[64];
    fprintf(f, "### The thesis's Table 5.1 (its own figures: Pentium 4, 1.6 GHz, 256 MB; not "
               "measured here)\n\n");
    fprintf(f, "| object | | adaptive | sparse | sparse + splatting | dense |\n|---|---|---|---|---|---|\n");
    for (int o = 0; o < 2; o++) {
        fprintf(f, "| %s | input data size | %.1f MB | %.1f MB | %.1f MB | %.1f MB |\n", bench_thesis_obj[o],
                bench_thesis_mb[o][0], bench_thesis_mb[o][1], bench_thesis_mb[o][2], bench_thesis_mb[o][3]);
        fprintf(f, "| %s | frame rate | %.1f fps | %.1f fps | %.1f fps | %.1f fps |\n", bench_thesis_obj[o],
                bench_thesis_fps[o][0], bench_thesis_fps[o][1], bench_thesis_fps[o][2],
                bench_thesis_fps[o][3]);
    }
    fprintf(f, "\n### Ratios: the thesis beside this run\n\n");
    fprintf(f, "Frame-rate ratios of this run by two measures: **throughput (mean)** = fps over the "
               "path, 1000 / mean ms per frame (every frame, LDI rebuilds included: what a user "
               "rendering the path gets); **median frame** = 1000 / median ms (a frame that reuses "
               "its LDI). The thesis gives one frame rate per method.\n\n");
    fprintf(f, "| ratio | thesis, mannequin | thesis, bear | this run, throughput (mean) | this run, median frame |\n"
               "|---|---|---|---|---|\n");
    const bench_mode *ad = &r->mode[BENCH_ADAPTIVE];
    for (int k = 1; k < 4; k++) {
        const bench_mode *om = &r->mode[k];
        bench_num(a, sizeof a, ad->bytes >= 0 && om->bytes > 0 ? (double)ad->bytes / (double)om->bytes : NAN, 3, "");
        fprintf(f, "| data size adaptive / %s | %.2f | %.2f | %s | %s |\n", bench_mode_name(k),
                bench_thesis_mb[0][0] / bench_thesis_mb[0][k], bench_thesis_mb[1][0] / bench_thesis_mb[1][k], a, a);
    }
    for (int k = 1; k < 4; k++)
        fprintf(f, "| frame rate adaptive / %s | %.2f | %.2f | %s | %s |\n", bench_mode_name(k),
                bench_thesis_fps[0][0] / bench_thesis_fps[0][k], bench_thesis_fps[1][0] / bench_thesis_fps[1][k],
                bench_num(a, sizeof a, bench_ratio(bench_fps_mean(&ad->run), bench_fps_mean(&r->mode[k].run)), 2, ""),
                bench_num(b, sizeof b, bench_ratio(bench_fps(&ad->run), bench_fps(&r->mode[k].run)), 2, ""));
    const bench_run_result *me = &r->mode[BENCH_MESH].run, *sp = &r->mode[BENCH_SPARSE].run,
                           *de = &r->mode[BENCH_DENSE].run;
    fprintf(f, "| frame rate adaptive / mesh | – | – | %s | %s |\n",
            bench_num(a, sizeof a, bench_ratio(bench_fps_mean(&ad->run), bench_fps_mean(me)), 2, ""),
            bench_num(d, sizeof d, bench_ratio(bench_fps(&ad->run), bench_fps(me)), 2, ""));
    fprintf(f, "| frame rate sparse / dense | %.2f | %.2f | %s | %s |\n\n",
            bench_thesis_fps[0][1] / bench_thesis_fps[0][3], bench_thesis_fps[1][1] / bench_thesis_fps[1][3],
            bench_num(a, sizeof a, bench_ratio(bench_fps_mean(sp), bench_fps_mean(de)), 2, ""),
            bench_num(d, sizeof d, bench_ratio(bench_fps(sp), bench_fps(de)), 2, ""));
}

/* ---- targets (issues 4 and 5) ---- */

/* The speed targets for the adaptive renderer. Each is checked by both frame-rate measures;
 * the verdicts come from this run's numbers only. */
#define BENCH_TARGET_SPARSE 1.0    /* adaptive fps / sparse fps, at least */
#define BENCH_TARGET_SPLAT 1.5     /* adaptive fps / splat fps, at least */
#define BENCH_TARGET_DENSE 10.0    /* adaptive fps / dense fps, at least */
#define BENCH_TARGET_MESH 1.0      /* adaptive fps / mesh fps, more than */
#define BENCH_TARGET_FPS_SMALL 300.0 /* fps at BENCH_TARGET_SMALL_W x _H, at least */
#define BENCH_TARGET_SMALL_W 296
#define BENCH_TARGET_SMALL_H 222
#define BENCH_TARGET_FPS_HD 30.0   /* fps at BENCH_TARGET_HD_W x _H, at least */
#define BENCH_TARGET_HD_W BENCH_HD_W
#define BENCH_TARGET_HD_H BENCH_HD_H

static const char *bench_verdict(double v, double need, int strict)
{
    if (!isfinite(v)) return "n/a";
    return (strict ? v > need : v >= need) ? "met" : "**not met**";
}

/* Adaptive fps (mean, median) at w x h: the Table 5.1 run when it is at that size (every measured
 * frame), else the growth run of that pixel count (frames growth_first ..); src says which. */
static void bench_target_fps(const bench_results *r, int w, int h, double *mean, double *median,
                             char *src, size_t nsrc)
{
    *mean = *median = NAN;
    snprintf(src, nsrc, "not measured at %dx%d", w, h);
    const bench_run_result *ad = &r->mode[BENCH_ADAPTIVE].run;
    const bench_run_result *hd = &r->hd.run[0];
    if (r->hd.ok && hd->ok && r->hd.w == w && r->hd.h == h) { /* a capture at that size */
        *mean = bench_fps_mean(hd);
        *median = bench_fps(hd);
        snprintf(src, nsrc, "%dx%d capture, %ld frames (below)", w, h, hd->frames);
        return;
    }
    if (ad->ok && r->w == w && r->h == h) {
        *mean = bench_fps_mean(ad);
        *median = bench_fps(ad);
        snprintf(src, nsrc, "Table 5.1 run, %ld frames", ad->frames);
        return;
    }
    for (int k = 0; k < r->ngrowth; k++) {
        const bench_growth *g = &r->growth[k];
        if (strcmp(g->name, "render adaptive") || strcmp(g->xname, "output pixels")) continue;
        for (int i = 0; i < g->n; i++)
            if (g->x[i] == (double)w * (double)h) {
                *median = g->t[i] > 0 ? 1e3 / g->t[i] : NAN;
                *mean = g->tmean[i] > 0 ? 1e3 / g->tmean[i] : NAN;
                snprintf(src, nsrc, "growth run from the %dx%d capture, frames %ld–%ld", r->w, r->h,
                         r->growth_first, r->growth_first + r->growth_frames - 1);
                return;
            }
    }
}

static void bench_target_row(FILE *f, const char *what, const char *need, double vmean, double vmed,
                             double req, int strict, int prec, const char *unit, const char *src)
{
    char a[64], b[64];
    fprintf(f, "| %s | %s | %s | %s | %s | %s | %s |\n", what, need, bench_num(a, sizeof a, vmean, prec, unit),
            bench_verdict(vmean, req, strict), bench_num(b, sizeof b, vmed, prec, unit),
            bench_verdict(vmed, req, strict), src);
}

static void bench_report_targets(FILE *f, const bench_results *r)
{
    const bench_run_result *ad = &r->mode[BENCH_ADAPTIVE].run;
    fprintf(f, "The issue's targets for the adaptive renderer, checked against this run by both "
               "measures: **throughput (mean)** = 1000 / mean ms per frame over the path (LDI rebuilds "
               "included), **median frame** = 1000 / median ms. Ratios are adaptive's fps over the "
               "other mode's.\n\n");
    fprintf(f, "| target | required | throughput (mean) | met? | median frame | met? | measured on |\n"
               "|---|---|---|---|---|---|---|\n");
    static const struct {
        int mode;
        double need;
        int strict;
        const char *what, *req;
    } rt[] = {
        {BENCH_SPARSE, BENCH_TARGET_SPARSE, 0, "adaptive at least as fast as sparse", "≥ 1.00×"},
        {BENCH_SPLAT, BENCH_TARGET_SPLAT, 0, "adaptive ≥ 1.5× sparse + splatting", "≥ 1.50×"},
        {BENCH_DENSE, BENCH_TARGET_DENSE, 0, "adaptive ≥ 10× dense", "≥ 10.00×"},
        {BENCH_MESH, BENCH_TARGET_MESH, 1, "adaptive faster than mesh", "> 1.00×"},
    };
    char src[96];
    for (size_t k = 0; k < sizeof rt / sizeof *rt; k++) {
        const bench_run_result *o = &r->mode[rt[k].mode].run;
        snprintf(src, sizeof src, "Table 5.1 runs, %dx%d", r->w, r->h);
        bench_target_row(f, rt[k].what, rt[k].req, bench_ratio(bench_fps_mean(ad), bench_fps_mean(o)),
                         bench_ratio(bench_fps(ad), bench_fps(o)), rt[k].need, rt[k].strict, 2, "×", src);
    }
    double mn, md;
    char what[64], req[32];
    bench_target_fps(r, BENCH_TARGET_SMALL_W, BENCH_TARGET_SMALL_H, &mn, &md, src, sizeof src);
    snprintf(what, sizeof what, "adaptive at %dx%d", BENCH_TARGET_SMALL_W, BENCH_TARGET_SMALL_H);
    snprintf(req, sizeof req, "≥ %.0f fps", BENCH_TARGET_FPS_SMALL);
    bench_target_row(f, what, req, mn, md, BENCH_TARGET_FPS_SMALL, 0, 1, " fps", src);
    bench_target_fps(r, BENCH_TARGET_HD_W, BENCH_TARGET_HD_H, &mn, &md, src, sizeof src);
    snprintf(what, sizeof what, "adaptive at %dx%d", BENCH_TARGET_HD_W, BENCH_TARGET_HD_H);
    snprintf(req, sizeof req, "≥ %.0f fps", BENCH_TARGET_FPS_HD);
    bench_target_row(f, what, req, mn, md, BENCH_TARGET_FPS_HD, 0, 1, " fps", src);
    const bench_warp_result *w = &r->warp;
    snprintf(req, sizeof req, "≥ %.0f M samples/s", BENCH_WARP_REF_MSPS / BENCH_WARP_BOUND);
    snprintf(src, sizeof src, "%s", w->ok ? "Warp loop, below" : "n/a: warp loop not measured");
    bench_target_row(f, "bare warp loop within 3× of 750 M samples/s", req, w->ok ? w->msps_loop_mean : NAN,
                     w->ok ? w->msps_loop : NAN, BENCH_WARP_REF_MSPS / BENCH_WARP_BOUND, 0, 0, " M/s", src);
    fprintf(f, "\n");
}

/* ---- the bare warp loop ---- */

/* The HD run (bench.h bench_hd_result): each mode's frame times and its ratio to adaptive. */
static void bench_report_hd(FILE *f, const bench_results *r)
{
    const bench_hd_result *hd = &r->hd;
    if (!hd->ok) {
        fprintf(f, "Not measured.\n\n");
        return;
    }
    char a[64], b[64], d[64];
    fprintf(f, "The scene's rig captured again at %dx%d (%d views: capture %.1f s, prep %.1f s) and "
               "frames of the path rendered at that size, %ld of them, on one thread: the issue's "
               "\"at least %.0f fps at 1280x720, from a capture at that size\". (The growth run above "
               "renders the %dx%d capture at the larger sizes instead: fewer, larger patches.)\n\n",
            hd->w, hd->h, hd->views, hd->t_capture, hd->t_prep, hd->run[0].frames, BENCH_TARGET_FPS_HD,
            r->w, r->h);
    fprintf(f, "| mode | median ms/frame (min–max); mean ms/frame | fps over the path (1000 / mean) | "
               "by median frame | LDI (re)builds / frames | adaptive's fps (mean) / this mode's |\n"
               "|---|---|---|---|---|---|\n");
    static const char *const names[BENCH_HD_MODES] = {"adaptive", "sparse", "sparse + splatting"};
    for (int k = 0; k < BENCH_HD_MODES; k++) {
        const bench_run_result *q = &hd->run[k];
        if (!q->ok) {
            fprintf(f, "| %s | n/a: %s | | | | |\n", names[k], q->note);
            continue;
        }
        fprintf(f, "| %s | %.2f ms (%.2f–%.2f); mean %.2f ms | %s | %s | %ld / %ld | %s |\n", names[k],
                q->ms_median, q->ms_min, q->ms_max, q->ms_mean, bench_num(a, sizeof a, bench_fps_mean(q), 1, " fps"),
                bench_num(b, sizeof b, bench_fps(q), 1, " fps"), q->regens, q->frames,
                bench_num(d, sizeof d, bench_ratio(bench_fps_mean(&hd->run[0]), bench_fps_mean(q)), 2, "×"));
    }
    fprintf(f, "\n");
}

static void bench_report_warp(FILE *f, const bench_results *r)
{
    const bench_warp_result *w = &r->warp;
    if (!w->ok) {
        fprintf(f, "Not measured: `%s`.\n\n", w->note[0] ? w->note : "not run");
        return;
    }
    char a[64], b[64], d[64];
    fprintf(f, "`warp_frame` (thesis 3.4.3: McMillan's order, one matrix row per LDI row, a vector add "
               "per pixel, one divide per sample) on a synthetic LDI: %d views %dx%d of 7 ray-cast "
               "spheres put into one LDI without merging (%zu samples), warped into a %dx%d camera "
               "%.0f° further round the circle; %d frames of each kernel, interleaved, on one thread. "
               "Fixed cost = the same call on an empty LDI of the same camera (set-up, clearing, "
               "resolve of empty pixels). `warp_frame` is two passes: the scatter "
               "(`warp_frame_scatter`: per sample, the bare loop the reference describes) and the "
               "resolve (per output pixel: the winners' colours gathered, Z finished); loop alone = "
               "scatter − its fixed cost, resolve = total − fixed − loop alone. The last row, total − "
               "fixed, is loop and resolve together.\n\n",
            w->views, w->w, w->h, w->samples, w->w, w->h, w->move_deg, w->reps);
    fprintf(f, "| kernel | ms/frame: median (mean) | M samples/s: median (mean) |\n|---|---|---|\n");
    const struct {
        const char *name;
        double md, mn;
        int rate;
    } row[] = {
        {"`warp_frame`, total", w->ms_total, w->mean_total, 1},
        {"fixed cost (empty LDI)", w->ms_fixed, w->mean_fixed, 0},
        {"`warp_frame_scatter` (the scatter pass), total", w->ms_scatter, w->mean_scatter, 1},
        {"scatter fixed cost (empty LDI)", w->ms_scatter_fixed, w->mean_scatter_fixed, 0},
        {"**loop alone** (scatter − its fixed cost)", w->ms_loop, w->mean_loop, 1},
        {"resolve of the covered pixels (total − fixed − loop alone)", w->ms_resolve, w->mean_resolve, 0},
        {"total − fixed (loop and resolve)", w->ms_total - w->ms_fixed,
         w->mean_total - w->mean_fixed, 1},
        {"`warp_frame_recon`, RECON_FOOT, total", w->ms_recon, w->mean_recon, 1},
        {"recon fixed cost (empty LDI)", w->ms_recon_fixed, w->mean_recon_fixed, 0},
        {"recon loop alone", w->ms_recon - w->ms_recon_fixed, w->mean_recon - w->mean_recon_fixed, 1},
    };
    for (size_t k = 0; k < sizeof row / sizeof *row; k++) {
        const double s = (double)w->samples / 1e6 / 1e-3; /* M samples per ms -> per second */
        if (row[k].rate)
            fprintf(f, "| %s | %.3f (%.3f) | %s (%s) |\n", row[k].name, row[k].md, row[k].mn,
                    bench_num(a, sizeof a, row[k].md > 0 ? s / row[k].md : NAN, 0, ""),
                    bench_num(b, sizeof b, row[k].mn > 0 ? s / row[k].mn : NAN, 0, ""));
        else
            fprintf(f, "| %s | %.3f (%.3f) | – |\n", row[k].name, row[k].md, row[k].mn);
    }
    const double bound = BENCH_WARP_REF_MSPS / BENCH_WARP_BOUND;
    fprintf(f, "\nReference: about %.0f M samples/s for the bare loop (the issue's figure, not measured "
               "here); the bound is within %.0f× of it, at least %.0f M samples/s. Loop alone in this "
               "run: %s M samples/s by the median (%s× below the reference): %s; by the mean %s M "
               "samples/s: %s.\n\n",
            BENCH_WARP_REF_MSPS, BENCH_WARP_BOUND, bound, bench_num(a, sizeof a, w->msps_loop, 0, ""),
            bench_num(d, sizeof d, bench_ratio(BENCH_WARP_REF_MSPS, w->msps_loop), 2, ""),
            bench_verdict(w->msps_loop, bound, 0), bench_num(b, sizeof b, w->msps_loop_mean, 0, ""),
            bench_verdict(w->msps_loop_mean, bound, 0));
}

static void bench_report_sweeps(FILE *f, const bench_results *r)
{
    char a[64], b[64], d[64], g[64], h[64], k2[64], w[64];
    fprintf(f, "![PSNR against time](plots/accuracy_psnr.svg)\n\n![Holes against time](plots/accuracy_holes.svg)\n\n");
    for (int s = 0; s < r->nsweeps; s++) {
        const bench_sweep *sw = &r->sweep[s];
        fprintf(f, "**%s** (%s, mode %s)\n\n", sw->name, sw->what, sw->mode);
        /* the sweep's reference: the mode's own Table 5.1 run (its default settings) */
        const bench_run_result *base = NULL;
        for (int m = 0; m < BENCH_NMODES; m++)
            if (strcmp(r->mode[m].name ? r->mode[m].name : "", sw->mode) == 0) base = &r->mode[m].run;
        fprintf(f, "| point | input data | median ms/frame | mean ms/frame | time / %s's default (median) | "
                   "fps over the path (mean) | fps by median frame | PSNR covered (dB) | SSIM | holes | "
                   "wrong surface (2 %%) | wrong, tight (0.5 %%) |\n",
                sw->mode);
        fprintf(f, "|---|---|---|---|---|---|---|---|---|---|---|---|\n");
        for (int i = 0; i < sw->n; i++) {
            const bench_point *p = &sw->p[i];
            if (!p->run.ok) {
                fprintf(f, "| %s | %s | n/a: `%s` | | | | | | | | | |\n", p->label, bench_mb(a, sizeof a, p->bytes), p->run.note);
                continue;
            }
            char rt[64], mm[64], fm[64], wt[64];
            fprintf(f, "| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n", p->label,
                    bench_mb(a, sizeof a, p->bytes), bench_num(b, sizeof b, p->run.ms_median, 2, ""),
                    bench_num(mm, sizeof mm, p->run.ms_mean, 2, ""),
                    bench_num(rt, sizeof rt,
                              base && base->ok ? bench_ratio(p->run.ms_median, base->ms_median) : NAN, 2, "×"),
                    bench_num(fm, sizeof fm, bench_fps_mean(&p->run), 1, ""),
                    bench_num(d, sizeof d, bench_fps(&p->run), 1, ""),
                    bench_num(g, sizeof g, p->run.psnr, 2, ""), bench_num(h, sizeof h, p->run.ssim, 4, ""),
                    bench_num(k2, sizeof k2, 100 * p->run.holes, 3, " %"),
                    bench_num(w, sizeof w, 100 * p->run.wrong, 3, " %"),
                    bench_num(wt, sizeof wt, 100 * p->run.wrong_tight, 3, " %"));
        }
        fprintf(f, "\n");
    }
}

/* Each mode's mean PSNR per bin of the angle from the frame's camera to the nearest view of the
 * mode's set (bench.h, bench_run_result.ang_*): how quality falls away from the captured views. */
static void bench_report_angle(FILE *f, const bench_results *r)
{
    const bench_run_result *q0 = NULL;
    for (int m = 0; m < BENCH_NMODES && !q0; m++)
        if (r->mode[m].run.ok && isfinite(r->mode[m].run.ang_bin_deg)) q0 = &r->mode[m].run;
    if (!q0) {
        fprintf(f, "n/a: no mode was measured.\n\n");
        return;
    }
    fprintf(f, "![PSNR against the angle](plots/psnr_angle.svg)\n\n"
               "Angle seen from the axis at the view's circle height, between the frame's camera and the "
               "nearest view of the mode's set (sparse, splat, mesh: the sparse set; dense, adaptive: every "
               "view), in bins of %.3g degrees (a quarter of the view spacing). Mean PSNR over the truth's "
               "covered pixels, frames in the bin in brackets; a frame identical to its truth (on a view) is "
               "left out of the mean.\n\n| degrees |", q0->ang_bin_deg);
    for (int m = 0; m < BENCH_NMODES; m++) fprintf(f, " %s |", r->mode[m].name);
    fprintf(f, "\n|---|");
    for (int m = 0; m < BENCH_NMODES; m++) fprintf(f, "---|");
    fprintf(f, "\n");
    for (int k = 0; k < BENCH_ANGLE_BINS; k++) {
        int any = 0;
        for (int m = 0; m < BENCH_NMODES; m++) any |= r->mode[m].run.ok && r->mode[m].run.ang_n[k] > 0;
        if (!any) continue;
        if (k + 1 < BENCH_ANGLE_BINS) fprintf(f, "| %.2f-%.2f |", k * q0->ang_bin_deg, (k + 1) * q0->ang_bin_deg);
        else fprintf(f, "| >= %.2f |", k * q0->ang_bin_deg);
        for (int m = 0; m < BENCH_NMODES; m++) {
            const bench_run_result *q = &r->mode[m].run;
            if (q->ok && q->ang_n[k] > 0) fprintf(f, " %.2f (%ld) |", q->ang_psnr[k], q->ang_n[k]);
            else fprintf(f, " |");
        }
        fprintf(f, "\n");
    }
    fprintf(f, "\n");
}

static void bench_report_growth(FILE *f, const bench_results *r)
{
    fprintf(f, "![Render time against output pixels](plots/growth_res.svg)\n\n"
               "![Time against dense views](plots/growth_views.svg)\n\n");
    fprintf(f, "| cost | against | measured (x: time) | fitted growth: time ∝ x^slope (r²) |\n|---|---|---|---|\n");
    for (int k = 0; k < r->ngrowth; k++) {
        const bench_growth *g = &r->growth[k];
        fprintf(f, "| %s (%s) | %s | ", g->name, g->unit, g->xname);
        for (int i = 0; i < g->n; i++) {
            fprintf(f, "%s%.0f: %.3g", i ? ", " : "", g->x[i], g->t[i]);
            if (isfinite(g->tmean[i])) fprintf(f, " (mean %.3g)", g->tmean[i]);
        }
        if (!g->n) fprintf(f, "n/a");
        if (g->timed) fprintf(f, " (LDI built for %ld of %ld frames)", g->regens, g->timed);
        if (g->fit_ok) fprintf(f, " | %.3f (%.3f) |\n", g->slope, g->r2);
        else fprintf(f, " | n/a (fewer than 2 points) |\n");
    }
    fprintf(f, "\nEvery render point times frames %ld–%ld of the path, consecutive and in order, on one "
               "renderer: the way a walkthrough (`ldir render`) renders them, so an LDI built for one "
               "frame is reused by the next ones until the camera has moved past the regeneration "
               "thresholds (how many frames built one is in brackets). Each point is the median "
               "frame time over those %ld frames, with the mean (LDI builds included) beside it; the "
               "slope is fitted to the medians; no truth is needed. Capture and prep are timed once per "
               "dataset. Other processes on the machine add noise to every figure (the load "
               "averages above say how busy it was); repeat the run to see its size.\n\n",
            r->growth_first, r->growth_first + r->growth_frames - 1, r->growth_frames);
}

static void bench_report_cores(FILE *f, const bench_results *r)
{
    char a[64], b[64], d[64];
    const int reps = r->ncores ? r->cores_row[0].repeats : 0;
    fprintf(f, "Each task run %d time%s with 1 thread and %d time%s with %d, interleaved (1, %d, 1, %d, ...) in "
               "this run; wall = the fastest run of each (outside load only ever adds time), speed-up = "
               "wall on 1 thread / wall on %d, and every %d-thread run's output is compared with "
               "the 1-thread output. Load average (1, 5, 15 min) at the start of "
               "this section %.2f, %.2f, %.2f; at its end %.2f, %.2f, %.2f (a load above 0 from other "
               "processes takes cores from the %d-thread runs and lowers the speed-up).\n\n",
            reps, reps == 1 ? "" : "s", reps, reps == 1 ? "" : "s", BENCH_THREADS, BENCH_THREADS, BENCH_THREADS,
            BENCH_THREADS, BENCH_THREADS, r->load_cores[0][0], r->load_cores[0][1], r->load_cores[0][2],
            r->load_cores[1][0], r->load_cores[1][1], r->load_cores[1][2], BENCH_THREADS);
    fprintf(f, "| task | work | wall, 1 thread | wall, %d threads | speed-up | outputs identical |\n"
               "|---|---|---|---|---|---|\n", BENCH_THREADS);
    for (int k = 0; k < r->ncores; k++) {
        const bench_cores_row *q = &r->cores_row[k];
        const int prep = strncmp(q->name, "prep", 4) == 0;
        if (!q->ok) {
            fprintf(f, "| %s | %ld %s | n/a: `%s` | | | |\n", q->name, q->items, prep ? "views" : "frames",
                    q->note);
            continue;
        }
        char same[96];
        if (q->differ == 0) snprintf(same, sizeof same, prep ? "yes (patches.bin, lookup.bin byte for byte)"
                                                             : "yes (every frame's R G B A Z bit for bit)");
        else snprintf(same, sizeof same, "**no**: %ld %s differ", q->differ, prep ? "files" : "frames");
        fprintf(f, "| %s | %ld %s | %s | %s | %s | %s |\n", q->name, q->items, prep ? "views" : "frames",
                bench_num(a, sizeof a, q->wall[0], 2, " s"), bench_num(b, sizeof b, q->wall[1], 2, " s"),
                bench_num(d, sizeof d, q->speedup, 2, "×"), same);
    }
    fprintf(f, "\nPrep: `prep_run_ex` with `prep_opts.threads` 1 and %d, each into its own copy of the "
               "dataset (the per-view stages run in parallel; merging, selection and the lookup table "
               "in one thread, prep.h). Render: the measured frames split into %d contiguous ranges, "
               "one `frame_renderer` per thread, the patch set shared and the reference cache split "
               "between the threads, as `ldir render --threads`; wall time includes each thread's "
               "`frame_init` (its cache starts cold). Mesh mode renders on one thread in `ldir "
               "render` (one GL context) and is not timed here.\n\n",
            BENCH_THREADS, BENCH_THREADS);
}

int bench_report_write(const bench_results *r, const char *path, ldir_err *e)
{
    char *buf = NULL;
    size_t len = 0;
    FILE *f = open_memstream(&buf, &len);
    if (!f) return err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
    char a[64], b[64], d[64], g[64];
    fprintf(f, "# ldir bench: `%s` along `%s`\n\n", r->scene, r->path);
    fprintf(f, "Machine: **%s**, %d cores online; run from %s to %s%s. Load average (1, 5, 15 min) at "
               "the start %.2f, %.2f, %.2f; at the end %.2f, %.2f, %.2f. Every figure below was "
               "measured in this run on this machine (renders on one thread, except in \"Both "
               "cores\"), except the thesis's, which are labelled so.\n\n",
            r->cpu, r->cores, r->date, r->date_end, r->quick ? " (`--quick`: few frames, few sweep points)" : "",
            r->load_start[0], r->load_start[1], r->load_start[2], r->load_end[0], r->load_end[1],
            r->load_end[2]);
    fprintf(f, "Frames %dx%d, %ld of the path's %ld frames measured against the ground truth; %d dense "
               "views, %d sparse. Stage times: capture %.2f s, prep %.2f s, truth %.2f s; whole bench "
               "%.1f s.\n\n",
            r->w, r->h, r->frames, r->path_frames, r->views, r->sparse_views, r->t_capture, r->t_prep,
            r->t_truth, r->t_total);
    fprintf(f, "## Table 5.1 for this scene\n\n");
    bench_report_table(f, r);
    fprintf(f, "Input data: adaptive = `adaptive/patches.bin` + `lookup.bin` (%s + %s); sparse, splat "
               "and mesh = the sparse views' EXR files as if stored apart; dense = every view's EXR. "
               "Frame rate from `ms_total` of `frame_render` (reference selection, loading, LDI, "
               "warp); images are not written while timed. The median frame reuses its LDI; the mean "
               "also pays for every LDI (re)build, so fps over the path (1000 / mean) is the "
               "throughput of a whole walkthrough. Wrong surface: covered in both with the depth off "
               "by more than 2 %% of the truth's (a different layer); tight: by more than 0.5 %% "
               "(about 1.8 cm at 3.6 m, so the back side of a 4 cm rod counts as wrong too).\n\n",
            bench_mb(a, sizeof a, r->bytes_store), bench_mb(b, sizeof b, r->bytes_lookup));
    bench_report_thesis(f, r);
    fprintf(f, "## Targets\n\n");
    bench_report_targets(f, r);
    fprintf(f, "## Completeness: missing data against reconstruction gaps\n\n");
    fprintf(f, "Share of the %ld surface voxels (edge %.2f mm, the capture's pixel footprint) that "
               "the truth frames show which hold a sample of the set (or have one in a neighbouring "
               "voxel): dense %s, sparse %s, adaptive %s (prep's own measure against the dense set: %s). "
               "A mode's holes beyond 1 − completeness are the renderer's; up to it, the data's.\n\n",
            r->comp.truth_voxels, 1e3 * r->comp.voxel, bench_num(a, sizeof a, 100 * r->comp.dense.share, 3, " %"),
            bench_num(b, sizeof b, 100 * r->comp.sparse.share, 3, " %"),
            r->comp.adaptive.available ? bench_num(d, sizeof d, 100 * r->comp.adaptive.share, 3, " %") : "n/a",
            bench_num(g, sizeof g, 100 * r->prep_completeness, 3, " %"));
    fprintf(f, "## What accuracy costs in time\n\n");
    bench_report_sweeps(f, r);
    fprintf(f, "## PSNR against the angle to the nearest reference\n\n");
    bench_report_angle(f, r);
    fprintf(f, "## How cost grows with the work\n\n");
    bench_report_growth(f, r);
    fprintf(f, "## At %dx%d from a capture at that size\n\n", r->hd.w, r->hd.h);
    bench_report_hd(f, r);
    fprintf(f, "## Warp loop\n\n");
    bench_report_warp(f, r);
    fprintf(f, "## Both cores: %d threads against 1\n\n", BENCH_THREADS);
    bench_report_cores(f, r);
    fprintf(f, "## Contact sheet (frame %ld)\n\n", r->sheet_frame);
    if (r->sheet[0]) {
        fprintf(f, "![contact sheet](%s)\n\nColumns, left to right:", r->sheet);
        for (int k = 0; k < r->sheet_cols; k++) fprintf(f, "%s %s", k ? "," : "", r->sheet_names[k]);
        fprintf(f, ". Each column is labelled with its mode and that frame's own PSNR over covered "
                   "pixels and holes; below the label the frame, then its hole map against the truth "
                   "(red: hole, yellow: wrong surface, blue: extra coverage, grey: covered in both, "
                   "black: empty in both).\n\n");
        for (int k = 0; k < r->sheet_cols; k++) {
            if (strcmp(r->sheet_names[k], "truth") == 0)
                fprintf(f, "- truth: ![truth](img/truth.png)\n");
            else
                fprintf(f, "- %s: ![%s](img/%s.png) ![%s holes](img/%s_holes.png)\n", r->sheet_names[k],
                        r->sheet_names[k], r->sheet_names[k], r->sheet_names[k], r->sheet_names[k]);
        }
        fprintf(f, "\n");
    }
    if (fclose(f) != 0 || !buf) {
        free(buf);
        return err_set(e, LDIR_ENOMEM, path, 0, "out of memory");
    }
    int rc = fs_write_atomic(path, buf, len, e);
    free(buf);
    return rc;
}
