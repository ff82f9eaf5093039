/* run.h: the threaded frame-range runner: a list of a path's frames rendered on N threads, each
 * thread with its own frame_renderer (frame.h) over one contiguous part of the list. `ldir render`
 * (cli/cmd_render.c) and `ldir bench` (bench/) both render through it, so a frame the bench
 * measures is the frame `ldir render` writes.
 *
 *     run_opts o = {.ds = &ds, .path = &path, .fo = {.mode = FRAME_SPARSE},
 *                   .frames = list, .n = n, .threads = 2,
 *                   .after = write_frame, .user = &mine};   // 0 / NULL = the defaults below
 *     run_rec *rec = calloc(n, sizeof *rec);
 *     run_result res;
 *     if (run_frames(&o, rec, &res, &e)) ...   // res.fail says where it failed, e what
 *     ... rec[i].state, rec[i].st (frame_stats) for every frame in list order ...
 *
 * Same pixels for every thread count: frame.h's LDI schedule is a pure function of the path and
 * the dataset (key(k) never depends on which frames a renderer drew before), so any split of the
 * list gives every frame the same LDI and the same warp. Thread t of T takes list indices
 * [n t / T, n (t + 1) / T) in order; T is o->threads clamped to 1..n (and to 1 in FRAME_MESH:
 * one GL context, render/meshmode.h). The reference cache limit (o->cache_bytes, the whole run's)
 * is split evenly over the T renderers.
 *
 * Hooks run on the worker threads, concurrently for different frames: a hook may write only to
 * state of its own frame (an array slot by run_frame.i) or to its thread's (run_frame.thread);
 * everything else it reads must stay unchanged while the run lasts. before (NULL = render every
 * frame) is called before frame k is rendered and may set *skip (the frame is then left out:
 * rec state RUN_SKIPPED); after is called with the finished frame (its warp_out and stats). A
 * hook's error, like a renderer's, stops the run: the other threads finish the frame they are
 * in and stop; *res and e then name the first failing thread (in thread order).
 */
#ifndef LDIR_RUN_H
#define LDIR_RUN_H

#include <stddef.h>

#include "data/dataset.h"
#include "core/err.h"
#include "core/log.h"
#include "render/frame.h"
#include "render/warp.h"
#include "scene/path.h"

/* Most threads of one run (the CLI's --threads bound). */
#define RUN_MAX_THREADS 64
/* How often the calling thread redraws the progress bar while workers run (ns). */
#define RUN_POLL_NS 20000000L

/* What a hook sees of one frame. */
typedef struct run_frame {
    long i;                      /* index into run_opts.frames */
    long k;                      /* the path's frame number: frames[i] */
    int thread;                  /* 0 .. threads-1 */
    frame_renderer *r;           /* the thread's renderer: r->w x r->h, r->L the LDI of frame k */
    const warp_out *out;         /* after: the frame; before: NULL */
    const frame_stats *st;       /* after: its statistics; before: NULL */
} run_frame;

typedef int (*run_before_fn)(void *user, const run_frame *f, int *skip, ldir_err *e);
typedef int (*run_after_fn)(void *user, const run_frame *f, ldir_err *e);

typedef struct run_opts {
    const dataset *ds;           /* outlives the run; so do path and frames */
    const campath *path;
    frame_opts fo;               /* every renderer's options; fo.cache_bytes is replaced by the
                                    share below; FRAME_ADAPTIVE: set fo.adaptive to share one
                                    patch set over the threads (else each renderer opens its own) */
    const long *frames;          /* the path's frames to render, in the order given (ascending
                                    lets each renderer's schedule scan resume, frame.h) */
    long n;
    int threads;                 /* 0 = 1 */
    size_t cache_bytes;          /* reference cache of the whole run; 0 = CACHE_DEFAULT_MB MiB */
    run_before_fn before;        /* NULL = none */
    run_after_fn after;          /* NULL = none */
    void *user;                  /* passed to the hooks */
    progress *pb;                /* one step a frame rendered or skipped; NULL = none */
} run_opts;

/* rec[i].state */
enum { RUN_NOT_REACHED = 0, RUN_RENDERED = 1, RUN_SKIPPED = 2 };

/* One frame's outcome, rec[i] for frames[i]. */
typedef struct run_rec {
    int state;                   /* RUN_* above */
    int thread;                  /* the thread that rendered it */
    frame_stats st;              /* RUN_RENDERED: frame_render's statistics */
} run_rec;

/* Where a failed run failed (run_result.fail). */
enum {
    RUN_OK = 0,
    RUN_FAIL_INIT,               /* frame_init or the frame buffer: fail_k = -1 */
    RUN_FAIL_FRAME,              /* frame_render of frame fail_k */
    RUN_FAIL_HOOK,               /* before or after of frame fail_k */
    RUN_FAIL_THREAD              /* a worker thread did not start (LDIR_ENOMEM) */
};

typedef struct run_result {
    int threads;                 /* threads used */
    double wall_s;               /* from starting the first renderer to the last join */
    long rendered, skipped;      /* frames */
    int fail;                    /* RUN_OK, or RUN_FAIL_* of the first failing thread */
    int fail_thread;
    long fail_k;                 /* the frame it failed on; -1 = setting up */
} run_result;

/* Render o->frames[0 .. n-1] as above into rec[0 .. n-1] (zeroed here; n >= 0, rec may be NULL
 * when n is 0). Returns 0, or the failing thread's error (in e; res->fail says where): every
 * frame before the failure on each thread is in rec. */
int run_frames(const run_opts *o, run_rec *rec, run_result *res, ldir_err *e);

/* T for a run of n frames asked on threads threads in mode (the clamp above). */
int run_threads(int threads, long n, int mode);

#endif
