/* eval.h: `ldir eval`: a rendered frame sequence against its ground truth, frame by frame
 * (metrics.h), with a summary, a table and a JSON report (docs/eval.md).
 *
 *     eval_opts o = {.render = "out/r.####.exr", .truth = "out/t.####.exr"};  // 0 = defaults
 *     eval_report r; ldir_err e = {0};
 *     if (eval_run(&o, &r, &e)) ...          // e.msg names the file: "out/r.0003.exr: ..."
 *     eval_write_table(stdout, &r);          // the caller picks the stream
 *     eval_write_json("report.json", &r, &e); // atomic (fsutil)
 *     eval_report_free(&r);
 *
 * Frames: patterns as frames_name (frames.h: ####, @@@@, %04d; a pattern without a placeholder
 * means NAME.####.EXT). With o.frames, exactly those frames, each of which must exist in both
 * sequences. Without, the frames are those present in the render pattern's folder (file names
 * frames_name would make, any number), ascending; each must have its truth frame (a missing truth
 * frame is an error; extra truth frames are ignored).
 * Completeness (o.dataset set): the truth frames compared must be .exr with P.X, P.Y, P.Z (what
 * `ldir truth` writes); complete.h says what is measured. Its errors fail eval_run.
 * Files: .exr must have R, G, B, A and Z; other formats (PNG) need R, G, B and A (coverage: without
 * it holes cannot be told from colour, LDIR_EFORMAT), read as linear light (img_read_linear); no Z:
 * wrong_surface and wrong_surface_tight are then NaN, null in JSON.
 * Ownership: eval_run allocates r->frames (eval_report_free frees it), also on failure nothing
 * is left allocated and *r is zeroed.
 */
#ifndef LDIR_EVAL_H
#define LDIR_EVAL_H

#include <stdio.h>

#include "data/dataset.h"
#include "core/err.h"
#include "core/frames.h"
#include "eval/complete.h"
#include "eval/metrics.h"

#define EVAL_PATH_MAX 1024
/* Frame numbers we accept from file names: up to 9 digits keeps them in a long everywhere. */
#define EVAL_FRAME_DIGITS_MAX 9
/* The JSON writes doubles with this many significant digits (enough to compare reports). */
#define EVAL_JSON_DIGITS 10

typedef struct eval_opts {
    const char *render;   /* frame pattern of the rendered frames */
    const char *truth;    /* frame pattern of the ground truth */
    const frame_list *frames; /* NULL = the render pattern's frames on disk; else exactly these */
    const char *dataset;  /* NULL = none; else data completeness (eval_report.comp) */
} eval_opts;

typedef struct eval_frame {
    long frame;
    metrics m;
    /* With a dataset (eval_opts.dataset) and a truth frame that carries worldToCamera
     * (docs/conventions.md): the angle in degrees, seen from the axis point at each view's circle
     * height, between the frame's camera centre and the nearest view of the dense set (every view)
     * and of the sparse set; NaN otherwise. */
    double ref_deg_dense, ref_deg_sparse;
} eval_frame;

/* Statistics over the frames where a metric is a finite number. */
typedef struct eval_stat {
    long n;               /* frames that contributed; 0 = all stats are NaN */
    double mean, min, max, median;
} eval_stat;

typedef struct eval_summary {
    long nframes;
    eval_stat psnr_covered, psnr_frame, iv_psnr, ssim, holes, wrong_surface, extra;
    eval_stat wrong_surface_tight;           /* metrics.h EVAL_WRONG_TIGHT_REL */
    long identical_covered, identical_frame; /* frames with PSNR +inf: not in the PSNR stats */
    long nonfinite, truth_nonfinite;         /* pixels, summed over the frames */
    long flagged;                            /* frames with a non-finite render pixel */
} eval_summary;

typedef struct eval_report {
    char render[EVAL_PATH_MAX], truth[EVAL_PATH_MAX]; /* the patterns */
    long nframes;
    eval_frame *frames;
    eval_summary sum;
    int completeness_available; /* 1: comp holds the completeness of the dataset's sets */
    double completeness;        /* comp.dense.share (NaN when not available) */
    compl_report comp;          /* dense, sparse and (if prepped) adaptive sets */
    char dataset[EVAL_PATH_MAX]; /* "" = no --dataset */
} eval_report;

/* Frames of pattern present on disk, ascending, into *frames (caller frees with ldir_free). */
int eval_find_frames(const char *pattern, long **frames, long *n, ldir_err *e);
int eval_run(const eval_opts *o, eval_report *r, ldir_err *e);
/* The summary of n frames (LDIR_ENOMEM is its only failure). */
int eval_summarize(const eval_frame *f, long n, eval_summary *s, ldir_err *e);
/* One line per frame, then the summary. Returns 0, or -1 if writing failed. */
int eval_write_table(FILE *f, const eval_report *r);
/* The JSON text (NUL-terminated, caller frees with ldir_free). Non-finite numbers are null. */
int eval_json(const eval_report *r, char **text, size_t *len, ldir_err *e);
int eval_write_json(const char *path, const eval_report *r, ldir_err *e);
void eval_report_free(eval_report *r);

/* The angle in degrees, seen from the axis point at each view's circle height, between world point
 * c (a camera centre) and the nearest view of ds (sparse_only: of the sparse set); NaN if none.
 * What eval_frame.ref_deg_* hold and the bench's PSNR against that angle bins. */
double eval_ref_angle_deg(const dataset *ds, v3 c, int sparse_only);

#endif
