/* bench_int.h: what the bench's driver files share (bench.c: the run, the stages and the frames
 * rendered; bench_sweep.c: sweeps, growth and the HD target; bench_cores.c: 1 thread against
 * BENCH_THREADS; bench_plots.c: the SVG plots). Not a public header: only src/bench/ includes it. */
#ifndef LDIR_BENCH_INT_H
#define LDIR_BENCH_INT_H

#include <stddef.h>
#include <stdint.h>

#include "bench/bench.h"
#include "data/dataset.h"
#include "prep/params.h"
#include "prep/prep.h"
#include "render/frame.h"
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

/* The report's mode order (BENCH_ADAPTIVE ..) as the renderer's modes (FRAME_*, render/frame.h);
 * a mode's name is frame_mode_name's (bench_mode_name). */
extern const int bench_mode_frame[BENCH_NMODES];
const char *bench_mode_name(int m);

/* One bench run's working state. */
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

/* snprintf into out[n]; LDIR_ERANGE "path too long" when it does not fit. */
int bench_pathf(char *out, size_t n, ldir_err *e, const char *fmt, ...) __attribute__((format(printf, 4, 5)));
/* getloadavg's 1, 5 and 15 minutes; NaN unknown. */
void bench_loadavg(double l[3]);

/* Render frames[0..n-1] of c->path from ds with fo on one thread (the runner, render/run.h, as
 * `ldir render` renders them). With measure (truth frames at fo's resolution) each frame is also
 * measured; keep (if not NULL) receives frame sheet_frame. A renderer that cannot be set up or
 * fails on a frame is not an error of the bench: res->ok = 0 and res->note say why. */
int bench_render(bench_ctx *c, const dataset *ds, const frame_opts *fo, const long *frames, long n,
                 int measure, img *keep, bench_run_result *res, ldir_err *e);

/* capture_run of scene_file into dir (replacing it): seconds and the view sets' bytes (NULL = not
 * wanted). */
int bench_capture(const char *scene_file, const char *dir, double *secs, int64_t *dense, int64_t *sparse,
                  ldir_err *e);
/* prep_run of dir with p: seconds, bytes of patches.bin + the lookup table (NULL = not wanted; -1
 * unknown), the report (NULL = not wanted). */
int bench_prep(const char *dir, const prep_params *p, double *secs, int64_t *bytes, prep_report *out,
               ldir_err *e);
/* DIR/data/NAME: views.txt and scene.scene of the main dataset, its dense/ linked: a dataset of
 * the same views that a prep variant can write its own adaptive/ into. The folder into dir[n]. */
int bench_linked_dataset(bench_ctx *c, const char *name, char *dir, size_t n, ldir_err *e);
/* A copy of scene src at dst with every rig's dense count multiplied by num/den (at least 1) and,
 * when rw > 0, every rig's resolution rw x rh. */
int bench_scene_scaled(const char *src, const char *dst, int num, int den, int rw, int rh, ldir_err *e);

/* The stages after the modes, each filling its part of c->r (bench.h). */
int bench_sweeps(bench_ctx *c, ldir_err *e);   /* sparse spacing, window, dense count, prep */
int bench_growths(bench_ctx *c, ldir_err *e);   /* time against resolution and view count */
int bench_hd(bench_ctx *c, ldir_err *e);       /* the HD target from a capture at its size */
int bench_cores(bench_ctx *c, ldir_err *e);    /* 1 thread against BENCH_THREADS */
int bench_plots(bench_ctx *c, ldir_err *e);    /* the SVG plots in DIR/plots */

#endif
