/* run.c: the threaded frame-range runner (run.h): one frame_renderer per thread over a contiguous
 * part of the frame list, the calling thread drawing the progress bar meanwhile. */
#include "render/run.h"

#include <pthread.h>
#include <stdatomic.h>
#include <string.h>
#include <time.h>

#include "render/cache.h"

/* What every worker shares: read-only while they run, apart from the atomics. */
typedef struct run_shared {
    const run_opts *o;
    frame_opts fo;               /* o->fo with this run's cache share */
    run_rec *rec;
    atomic_long done;            /* frames rendered or skipped (progress) */
    atomic_int stop;             /* a worker failed: the others stop after their frame */
    atomic_int finished;         /* workers that have returned */
} run_shared;

/* One worker: list indices a..b (inclusive) on its own renderer. */
typedef struct run_job {
    run_shared *g;
    long a, b;
    int thread;
    progress *pb;                /* the single-threaded run draws the bar itself; else NULL */
    int fail;                    /* RUN_FAIL_* */
    long fail_k;
    ldir_err e;
    int rc;
} run_job;

int run_threads(int threads, long n, int mode)
{
    long t = threads < 1 ? 1 : threads;
    if (t > RUN_MAX_THREADS) t = RUN_MAX_THREADS;
    if (t > n) t = n > 0 ? n : 1;
    if (mode == FRAME_MESH) t = 1;
    return (int)t;
}

static void run_step(run_job *j)
{
    atomic_fetch_add(&j->g->done, 1);
    if (j->pb) progress_step(j->pb, 1);
}

/* Frame i of the list on j's renderer: before, render, after. */
static int run_one(run_job *j, frame_renderer *r, warp_out *f, long i)
{
    const run_opts *o = j->g->o;
    run_rec *q = &j->g->rec[i];
    run_frame fr = {.i = i, .k = o->frames[i], .thread = j->thread, .r = r};
    j->fail_k = fr.k;
    int skip = 0, rc;
    if (o->before && (rc = o->before(o->user, &fr, &skip, &j->e))) {
        j->fail = RUN_FAIL_HOOK;
        return rc;
    }
    if (skip) {
        q->state = RUN_SKIPPED;
        run_step(j);
        return 0;
    }
    if ((rc = frame_render(r, fr.k, f, &q->st, &j->e))) {
        j->fail = RUN_FAIL_FRAME;
        return rc;
    }
    q->thread = j->thread;
    fr.out = f;
    fr.st = &q->st;
    if (o->after && (rc = o->after(o->user, &fr, &j->e))) {
        j->fail = RUN_FAIL_HOOK;
        return rc;
    }
    q->state = RUN_RENDERED;
    run_step(j);
    return 0;
}

static int run_job_run(run_job *j)
{
    run_shared *g = j->g;
    frame_renderer r;
    memset(&r, 0, sizeof r);
    warp_out f = {0};
    j->fail = RUN_FAIL_INIT;
    j->fail_k = -1;
    int rc = frame_init(&r, g->o->ds, g->o->path, &g->fo, &j->e);
    if (rc) goto done;
    if ((rc = warp_out_init(&f, r.w, r.h, &j->e))) goto done;
    j->fail = RUN_OK;
    for (long i = j->a; i <= j->b && !rc; i++) {
        if (atomic_load(&g->stop)) break;
        rc = run_one(j, &r, &f, i);
    }
done:
    if (!rc) j->fail = RUN_OK;
    if (rc) atomic_store(&g->stop, 1);
    warp_out_free(&f);
    frame_free(&r);
    return rc;
}

static void *run_job_main(void *arg)
{
    run_job *j = arg;
    j->rc = run_job_run(j);
    atomic_fetch_add(&j->g->finished, 1); /* release: j->rc, j->e and the job's rec are complete */
    return NULL;
}

/* The calling thread while n > 1 workers run: the progress bar from the shared count. */
static void run_watch(run_shared *g, int nstarted, progress *pb)
{
    long shown = 0;
    for (;;) {
        const long d = atomic_load(&g->done);
        if (pb && d > shown) progress_step(pb, d - shown);
        shown = d;
        if (atomic_load(&g->finished) >= nstarted) break;
        struct timespec ts = {0, RUN_POLL_NS};
        nanosleep(&ts, NULL);
    }
    const long d = atomic_load(&g->done);
    if (pb && d > shown) progress_step(pb, d - shown);
}

/* jobs[0 .. n-1]: inline for one, else one thread each. A thread that cannot start fails its job
 * (RUN_FAIL_THREAD) and stops the others. */
static void run_jobs(run_job *jobs, int n, run_shared *g, progress *pb)
{
    if (n == 1) {
        jobs[0].pb = pb;
        jobs[0].rc = run_job_run(&jobs[0]);
        return;
    }
    pthread_t tid[RUN_MAX_THREADS];
    int started[RUN_MAX_THREADS] = {0}, nstarted = 0;
    for (int t = 0; t < n; t++) {
        const int prc = pthread_create(&tid[t], NULL, run_job_main, &jobs[t]);
        started[t] = prc == 0;
        nstarted += started[t];
        if (!started[t]) {
            jobs[t].rc = err_set(&jobs[t].e, LDIR_ENOMEM, NULL, 0, "cannot start render thread %d: %s", t,
                                 err_thread_why(prc));
            jobs[t].fail = RUN_FAIL_THREAD;
            atomic_store(&g->stop, 1);
        }
    }
    run_watch(g, nstarted, pb);
    for (int t = 0; t < n; t++)
        if (started[t]) pthread_join(tid[t], NULL);
}

int run_frames(const run_opts *o, run_rec *rec, run_result *res, ldir_err *e)
{
    LDIR_ASSERT(o->n >= 0 && (rec || o->n == 0));
    memset(res, 0, sizeof *res);
    res->fail_k = -1;
    if (o->n > 0) memset(rec, 0, (size_t)o->n * sizeof *rec);
    const int nt = run_threads(o->threads, o->n, o->fo.mode);
    res->threads = nt;
    run_shared g = {.o = o, .fo = o->fo, .rec = rec};
    const size_t total = o->cache_bytes ? o->cache_bytes : (size_t)CACHE_DEFAULT_MB << 20;
    g.fo.cache_bytes = total / (size_t)nt;
    atomic_init(&g.done, 0);
    atomic_init(&g.stop, 0);
    atomic_init(&g.finished, 0);
    run_job jobs[RUN_MAX_THREADS];
    for (int t = 0; t < nt; t++)
        jobs[t] = (run_job){.g = &g, .a = o->n * t / nt, .b = o->n * (t + 1) / nt - 1, .thread = t};
    const double t0 = now_seconds();
    run_jobs(jobs, nt, &g, o->pb);
    res->wall_s = now_seconds() - t0;
    for (long i = 0; i < o->n; i++) {
        res->rendered += rec[i].state == RUN_RENDERED;
        res->skipped += rec[i].state == RUN_SKIPPED;
    }
    for (int t = 0; t < nt; t++)
        if (jobs[t].rc > 0) {
            res->fail = jobs[t].fail;
            res->fail_thread = t;
            res->fail_k = jobs[t].fail_k;
            *e = jobs[t].e;
            return jobs[t].rc;
        }
    return 0;
}
