/* bench_cores.c: both cores: prep and render on 1 thread against BENCH_THREADS, timed back to
 * back, the outputs compared (bench.h bench_cores_row, docs/bench.md). */
#include "bench/bench_int.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/log.h"
#include "render/adaptive.h"
#include "render/run.h"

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

/* The runner's after-hook of bench_render_threads: frame i's hash into hash[i]. */
static int bench_hash_frame(void *user, const run_frame *f, ldir_err *e)
{
    (void)e;
    uint64_t *hash = user;
    hash[f->i] = bench_frame_hash(f->out);
    return 0;
}

/* Frames 0..n-1 of the path on nt threads through the runner (render/run.h: `ldir render
 * --threads`, contiguous ranges, the default reference cache split over the threads), the hash of
 * every frame into hash[k]. Wall time from the first frame_init to the last join. A renderer that
 * fails is reported in note (return 0, *wall NaN); only a failed thread start is an error. */
static int bench_render_threads(const dataset *ds, const campath *path, const frame_opts *fo, long n,
                                int nt, uint64_t *hash, double *wall, char *note, size_t nnote,
                                ldir_err *e)
{
    LDIR_ASSERT(nt >= 1 && nt <= BENCH_THREADS && n >= 1);
    *wall = NAN;
    long *frames = ldir_malloc((size_t)n * sizeof *frames);
    run_rec *rec = ldir_calloc((size_t)n, sizeof *rec);
    if (!frames || !rec) {
        ldir_free(frames);
        ldir_free(rec);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for %ld frames", n);
    }
    for (long k = 0; k < n; k++) frames[k] = k;
    const run_opts ro = {.ds = ds, .path = path, .fo = *fo, .frames = frames, .n = n, .threads = nt,
                         .after = bench_hash_frame, .user = hash};
    run_result rr;
    ldir_err fe = {0};
    int rc = run_frames(&ro, rec, &rr, &fe);
    if (!rc) *wall = rr.wall_s;
    if (rc && rr.fail == RUN_FAIL_THREAD) {
        *e = fe;
    } else if (rc && rr.fail != RUN_OK) {
        snprintf(note, nnote, "thread %d of %d: %.1000s", rr.fail_thread, nt, fe.msg);
        rc = 0;
    }
    ldir_free(rec);
    ldir_free(frames);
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
        bench_cores_row *q = bench_cores_new(c->r, "render %s", bench_mode_name(m));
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
            log_info("bench: both cores: render %s on %d thread%s", bench_mode_name(m), nt, nt > 1 ? "s" : "");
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

int bench_cores(bench_ctx *c, ldir_err *e)
{
    bench_loadavg(c->r->load_cores[0]);
    int rc = bench_cores_prep(c, e);
    if (!rc) rc = bench_cores_render(c, e);
    bench_loadavg(c->r->load_cores[1]);
    return rc;
}

