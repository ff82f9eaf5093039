/* bench.h: `ldir bench SCENE PATH -o DIR [--quick]`: what accuracy costs in time, measured in one
 * run on one machine (docs/bench.md). The driver captures the scene, preps it, renders the ground
 * truth and every render mode along the path, evaluates each against the truth, sweeps the
 * parameters that trade accuracy for time, times how the stages grow with the work (consecutive
 * frames, as a walkthrough renders them), times the bare warp loop on a synthetic LDI (samples per
 * second against the reference), times prep and render on 1 thread against BENCH_THREADS
 * (checking that the outputs are identical), checks the speed targets by mean and median
 * frame time, and writes
 * DIR/report.md with its pictures (SVG plots in DIR/plots, PNGs in DIR/img) beside the working data
 * (DIR/data/: datasets, truth frames).
 *
 *     bench_opts o = {.scene = "scenes/bear.scene", .path = "paths/orbit.path", .out = "out/b"};
 *     bench_results *r = NULL;
 *     if (bench_run(&o, &r, &e)) ...          // writes DIR/report.md; *r for the caller
 *     bench_results_free(r);
 * A mode the renderer does not have (frame_init fails) is a row "n/a" with the reason, not an
 * error; a failed capture, prep or truth is an error.
 *
 * Building blocks, public for tests:
 *   bench_fit_loglog   least-squares slope of log y against log x (growth exponent);
 *   bench_svg          an SVG line/scatter plot (no external plotting tool);
 *   bench_sheet        the contact sheet (labelled frames side by side with hole maps) as one image;
 *   bench_text         text in the built-in 5x7 bitmap font (the sheet's labels);
 *   bench_time_stats   median, min, max and mean of a run's frame times;
 *   bench_warp_ldi     the synthetic LDI the warp-loop measurement warps (bench_warp.c);
 *   bench_warp_run     that measurement: samples per second of the bare warp loop.
 */
#ifndef LDIR_BENCH_BENCH_H
#define LDIR_BENCH_BENCH_H

#include <stddef.h>
#include <stdint.h>

#include "core/camera.h"
#include "core/err.h"
#include "eval/complete.h"
#include "image/image.h"
#include "render/ldi.h"

#define BENCH_PATH_MAX 1024

/* ---- growth fit ---- */

/* y = c x^slope fitted by least squares on (log x, log y); points with x <= 0, y <= 0 or
 * non-finite are skipped. Returns 0, or -1 when fewer than 2 usable points or all x are equal.
 * r2: coefficient of determination of the fit in log space (NULL = not wanted). */
int bench_fit_loglog(const double *x, const double *y, int n, double *slope, double *coef,
                     double *r2);

/* ---- SVG plots ---- */

#define BENCH_SERIES_MAX 12
#define BENCH_POINTS_MAX 16
#define BENCH_LABEL 48
/* Canvas in SVG user units; the plot area leaves margins for axes and the legend. */
#define BENCH_SVG_W 720
#define BENCH_SVG_H 420
#define BENCH_SVG_LEFT 70
#define BENCH_SVG_RIGHT 190
#define BENCH_SVG_TOP 40
#define BENCH_SVG_BOTTOM 50

typedef struct bench_series {
    char name[BENCH_LABEL];
    int n;
    double x[BENCH_POINTS_MAX], y[BENCH_POINTS_MAX];
    char label[BENCH_POINTS_MAX][BENCH_LABEL]; /* per point, "" = none */
    int lines;                                 /* 1 = join the points in order */
} bench_series;

typedef struct bench_plot {
    char title[128], xlabel[BENCH_LABEL], ylabel[BENCH_LABEL];
    int logx, logy;      /* logarithmic axis (non-positive values are then left out) */
    int nseries;
    bench_series s[BENCH_SERIES_MAX];
} bench_plot;

/* Add a point to series k of p (creating series up to k, named name); silently ignores points
 * beyond BENCH_POINTS_MAX. */
void bench_plot_add(bench_plot *p, int k, const char *name, double x, double y, const char *label);
/* The SVG text (NUL-terminated; caller frees with ldir_free). Every point drawn lies inside the
 * plot area; non-finite points (and non-positive ones on a log axis) are left out. Text is
 * XML-escaped. LDIR_ENOMEM. */
int bench_svg(const bench_plot *p, char **text, size_t *len, ldir_err *e);
int bench_svg_write(const char *path, const bench_plot *p, ldir_err *e);

/* ---- contact sheet ---- */

/* One column per frame: its label on top (labels[k], may hold '\n' for more lines; labels or
 * labels[k] NULL = none), then the frame, then its hole map (bench_holemap), separated by
 * BENCH_SHEET_GAP pixels of BENCH_SHEET_BG grey. The label strip is bench_sheet_label_h rows high
 * (0 without labels); text is drawn in BENCH_SHEET_INK at the largest scale up to
 * BENCH_SHEET_TEXT_SCALE at which every label fits its column. Every frame must have R, G, B and
 * A, and all the same size (LDIR_ERANGE otherwise). frames[0] is the truth. *out gets R, G, B
 * (img_free); it is n*w + (n+1)*GAP wide and label_h + 2*h + 3*GAP high. */
#define BENCH_SHEET_GAP 4
#define BENCH_SHEET_BG 0.25f
#define BENCH_SHEET_INK 1.0f
#define BENCH_SHEET_PAD 3          /* pixels round the label text */
#define BENCH_SHEET_TEXT_SCALE 2   /* glyph pixels per font pixel, at most */
int bench_sheet(const img *const *frames, const char *const *labels, int n, img *out, ldir_err *e);
int bench_sheet_label_h(const char *const *labels, int n, int w);

/* The built-in 5x7 bitmap font (printable ASCII; any other byte draws as '?'). A glyph is
 * BENCH_FONT_W x BENCH_FONT_H font pixels, BENCH_FONT_ADV apart; lines BENCH_FONT_LINE apart; each
 * font pixel is scale x scale image pixels. */
#define BENCH_FONT_W 5
#define BENCH_FONT_H 7
#define BENCH_FONT_ADV 6
#define BENCH_FONT_LINE 9
/* 1 if font pixel (col, row) of character ch is ink (0 outside the glyph). */
int bench_glyph_bit(int ch, int col, int row);
/* text into im (at least 3 channels, the first three set to rgb) with the top-left of its first
 * glyph at (x, y); '\n' starts a new line at x. Pixels outside im are clipped. */
void bench_text(img *im, int x, int y, int scale, const char *text, const float rgb[3]);
/* Width in image pixels of the longest line (no trailing gap); lines of text (0 for ""). */
int bench_text_width(const char *text, int scale);
int bench_text_lines(const char *text);
/* Hole map of render against truth (both R G B A [Z], same size), R G B into *out:
 *   hole (truth covers, render not)   red      1 0 0
 *   wrong surface (Z off, metrics.h)  yellow   1 1 0
 *   extra (render covers, truth not)  blue     0 0.4 1
 *   covered in both                   grey     0.6
 *   empty in both                     black */
int bench_holemap(const img *render, const img *truth, img *out, ldir_err *e);

/* ---- the run ---- */

typedef struct bench_opts {
    const char *scene, *path, *out;
    int quick;           /* small resolution, few frames, few sweep points (tests) */
} bench_opts;

enum { BENCH_ADAPTIVE, BENCH_SPARSE, BENCH_SPLAT, BENCH_DENSE, BENCH_MESH, BENCH_NMODES };

/* One render run (a mode, or a sweep point) over the frames measured. */
/* Bins of the PSNR-against-angle measure (bench_run_result.ang_*): a quarter of the first circle's
 * dense view spacing each, so 16 bins reach four spacings (the farthest a frame on the circle is
 * from a sparse view of every 7th: 3.5 spacings). */
#define BENCH_ANGLE_BINS 16
#define BENCH_ANGLE_BIN_SPACINGS 0.25

typedef struct bench_run_result {
    int ok;                        /* 0 = n/a: note says why */
    char note[1100];               /* room for an ldir_err message */
    long frames;
    /* ms_total of frame_render. The median frame reuses its LDI; the mean also pays for the LDI
     * (re)builds, and is what a user rendering the whole path gets (fps over the path = 1000 /
     * ms_mean; fps by median = 1000 / ms_median). */
    double ms_median, ms_min, ms_max, ms_mean;
    double psnr, psnr_frame, ssim, holes, wrong, extra; /* means over frames (NaN: none) */
    double wrong_tight;            /* mean wrong_surface_tight (metrics.h EVAL_WRONG_TIGHT_REL) */
    double refs;                   /* mean references per frame */
    long regens;                   /* frames that (re)built their LDI (frame_stats.regenerated) */
    double listed_share;           /* adaptive: mean over the LDI builds of the share of the store's
                                      patches the lookup listed (frame_stats.listed / store_patches);
                                      NaN for the other modes */
    /* PSNR covered against the angle to the nearest reference view of the mode's set
     * (eval_ref_angle_deg; the sparse set for sparse, splat and mesh): bin k holds the frames at
     * [k, k + 1) x ang_bin_deg (the last also those beyond), their mean PSNR and count. */
    double ang_bin_deg;
    double ang_psnr[BENCH_ANGLE_BINS];
    long ang_n[BENCH_ANGLE_BINS];
} bench_run_result;

typedef struct bench_mode {
    const char *name;
    int64_t bytes;                 /* its input set on disk; -1 unknown */
    double completeness;           /* of its input set; NaN unknown */
    bench_run_result run;
} bench_mode;

typedef struct bench_point {
    char label[BENCH_LABEL];
    double x;                      /* the swept value */
    int64_t bytes;                 /* input data of this point (-1 = same as the mode's) */
    bench_run_result run;
} bench_point;

#define BENCH_SWEEPS 4
typedef struct bench_sweep {
    char name[BENCH_LABEL], what[BENCH_LABEL], mode[16];
    int n;
    bench_point p[BENCH_POINTS_MAX];
} bench_sweep;

/* Time against a measure of work, with its fitted exponent. */
#define BENCH_GROWTHS 8
typedef struct bench_growth {
    char name[BENCH_LABEL], xname[BENCH_LABEL], unit[16];
    int n;
    double x[BENCH_POINTS_MAX], t[BENCH_POINTS_MAX];  /* t: the median frame for renders */
    double tmean[BENCH_POINTS_MAX];  /* renders: mean ms per frame (LDI builds included); else NaN */
    int fit_ok;
    double slope, r2;
    long timed, regens;            /* render growth: frames timed, of them LDI (re)builds */
} bench_growth;

/* Both cores: one task with 1 thread and with BENCH_THREADS, wall time of each, the speed-up
 * (wall[0] / wall[1]) and whether the outputs are identical (prep: patches.bin and lookup.bin
 * byte for byte; render: every frame's R G B A Z bit for bit). */
#define BENCH_THREADS 2
#define BENCH_CORES_ROWS 8
typedef struct bench_cores_row {
    char name[BENCH_LABEL];
    int ok;                        /* 0 = n/a: note says why */
    char note[1100];
    long items;                    /* frames rendered, or views prepped */
    int repeats;                   /* runs of each; wall = the fastest of them */
    double wall[2];                /* seconds: 1 thread, BENCH_THREADS threads */
    double speedup;                /* wall[0] / wall[1] */
    long differ;                   /* frames (render) or files (prep) that differ from the first
                                      1-thread run's, summed over the later runs; 0 = identical */
} bench_cores_row;

/* ---- the bare warp loop (bench_warp.c) ---- */

/* The reference for the incremental warp loop (thesis 3.4.3, warp_frame) and the bound:
 * within BENCH_WARP_BOUND times of it, i.e. at least 750 / 3 = 250 M samples per second. */
#define BENCH_WARP_REF_MSPS 750.0
#define BENCH_WARP_BOUND 3.0
/* The measurement: BENCH_WARP_VIEWS views of BENCH_WARP_W x BENCH_WARP_H ray-cast spheres put into
 * one LDI without merging (every input sample kept), warped into a camera BENCH_WARP_MOVE_DEG
 * further round the circle, BENCH_WARP_REPS frames, medians. */
#define BENCH_WARP_W 480
#define BENCH_WARP_H 360
#define BENCH_WARP_VIEWS 3
#define BENCH_WARP_MOVE_DEG 6.0
#define BENCH_WARP_REPS 50

typedef struct bench_warp_result {
    int ok;                        /* 0 = n/a: note says why */
    char note[1100];
    size_t samples;                /* LDI samples warped per frame */
    int w, h, views, reps;         /* LDI and output size, views in the LDI, frames timed */
    double move_deg;
    /* per frame, ms: median (mean) over reps. total = warp_frame on the LDI; fixed = warp_frame on
     * an empty LDI of the same camera (plan, clearing, resolve); scatter, scatter_fixed =
     * warp_frame_scatter (warp_frame without its resolve) on the LDI and on the empty LDI; loop =
     * scatter - scatter_fixed, the bare per-sample loop (row start, vector add, divide, scatter);
     * resolve = total - fixed - loop, the colour gather of the covered pixels (per output pixel,
     * not per sample); recon = warp_frame_recon(RECON_FOOT), recon_fixed the same on the empty LDI */
    double ms_total, ms_fixed, ms_scatter, ms_scatter_fixed, ms_loop, ms_resolve, ms_recon, ms_recon_fixed;
    double mean_total, mean_fixed, mean_scatter, mean_scatter_fixed, mean_loop, mean_resolve, mean_recon,
        mean_recon_fixed;
    /* M samples per second = samples / time / 1e6, from the medians (msps_*) and the means */
    double msps_total, msps_loop, msps_recon, msps_recon_loop;
    double msps_loop_mean;
} bench_warp_result;

/* The synthetic LDI: views of a fixed scene of 7 spheres (ray cast exactly per pixel centre, a
 * deterministic colour pattern) on a turntable circle of radius 2.6 m at azimuths -10, 0, 10 deg,
 * w x h, fov 60; *L = their LDI at the middle view's camera with merging off, *E = an empty LDI of
 * the same camera, *out = the output camera at azimuth BENCH_WARP_MOVE_DEG (height 0.3 m, same
 * size). L and E must be zeroed or built (ldi_free them). LDIR_ENOMEM, or ldi_build's errors. */
int bench_warp_ldi(int w, int h, ldi *L, ldi *E, cam *out, ldir_err *e);
/* Build that LDI (BENCH_WARP_W x BENCH_WARP_H) and time reps frames (0 = BENCH_WARP_REPS) of each
 * kernel, interleaved; res->ok = 1 on success. Errors as bench_warp_ldi (res->ok = 0, note set). */
int bench_warp_run(int reps, bench_warp_result *res, ldir_err *e);

/* Frame-time statistics of a run: ms[0..n-1] (n >= 1, reordered: sorted ascending) into
 * res->ms_min, ms_max, ms_median (mean of the middle two for even n) and ms_mean. */
void bench_time_stats(double *ms, long n, bench_run_result *res);

/* The HD target's run (bench_sweep.c bench_hd): the scene captured at w x h (BENCH_HD_W x BENCH_HD_H;
 * --quick: twice the frame size), prepped, and the measured frames rendered at that size in
 * adaptive, sparse and splat mode (run[0..2]), timed only. */
#define BENCH_HD_W 1280
#define BENCH_HD_H 720
#define BENCH_HD_MODES 3
typedef struct bench_hd_result {
    int ok;                        /* 0: not run (the bench stopped before it) */
    int w, h, views;
    double t_capture, t_prep;      /* seconds */
    bench_run_result run[BENCH_HD_MODES]; /* adaptive, sparse, splat */
} bench_hd_result;

typedef struct bench_results {
    char cpu[128], date[64], date_end[64], scene[BENCH_PATH_MAX], path[BENCH_PATH_MAX], out[BENCH_PATH_MAX];
    int cores, quick;
    double load_start[3], load_end[3];   /* getloadavg: 1, 5, 15 min; NaN unknown */
    double load_cores[2][3];             /* at the start and end of the both-cores section */
    int w, h;                      /* frame resolution */
    int views, sparse_views;
    long path_frames, frames;      /* frames of the path, frames measured */
    long sheet_frame;
    double t_capture, t_prep, t_truth; /* seconds */
    int64_t bytes_dense, bytes_sparse, bytes_store, bytes_lookup;
    double prep_completeness;      /* prep's own measure (dense voxels covered by the store) */
    compl_report comp;             /* against the truth frames (complete.h) */
    bench_mode mode[BENCH_NMODES];
    int nsweeps;
    bench_sweep sweep[BENCH_SWEEPS];
    int ngrowth;
    bench_growth growth[BENCH_GROWTHS];
    int ncores;
    bench_cores_row cores_row[BENCH_CORES_ROWS];
    long growth_first, growth_frames;    /* growth renders: frames first .. first+frames-1 */
    char sheet[64];                /* relative to out: "img/sheet.png" ("" = none) */
    int sheet_cols;
    char sheet_names[BENCH_NMODES + 1][16];
    bench_warp_result warp;        /* the bare warp loop (bench_warp_run) */
    bench_hd_result hd;            /* the HD target from a capture at that size (bench_hd) */
    double t_total;
} bench_results;

int bench_run(const bench_opts *o, bench_results **r, ldir_err *e);
void bench_results_free(bench_results *r);
/* DIR/report.md from r (atomic). */
int bench_report_write(const bench_results *r, const char *path, ldir_err *e);

#endif
