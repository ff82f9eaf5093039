/* cmd_render.c: `ldir render DATASET PATH`: the LDI renderer in all its modes (render/frame.h;
 * docs/render-cli.md), frames split over --threads workers. */
#include <errno.h>
#include <getopt.h>
#include <pthread.h>
#include <stdatomic.h>
#include <time.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "data/dataset.h"
#include "capture/srcpath.h"
#include "cli/cli.h"
#include "core/frames.h"
#include "core/fsutil.h"
#include "core/interrupt.h"
#include "core/log.h"
#include "image/image.h"
#include "render/adaptive.h"
#include "render/cache.h"
#include "render/deepexr.h"
#include "render/frame.h"
#include "render/recon.h"
#include "render/warp.h"
#include "scene/path.h"

/* Indexed by FRAME_* (frame.h). */
static const char *const render_mode_names[FRAME_NMODES] = {"sparse", "dense", "splat", "adaptive",
                                                            "mesh"};
/* Most worker threads (--threads). */
#define RENDER_MAX_THREADS 64
/* Largest --cache-mb (1 TiB: a size_t of bytes on any 64-bit host). */
#define RENDER_MAX_CACHE_MB (1L << 20)
/* How often the main thread redraws the progress bar while workers run (ns). */
#define RENDER_POLL_NS 20000000L

static void render_usage(FILE *f)
{
    fprintf(f,
            "usage: ldir render DATASET PATH (-o PATTERN | --discard) [options]\n"
            "Render every frame of the camera PATH from the captured DATASET with an LDI\n"
            "(docs/render-cli.md). PATTERN's frame placeholder (####, @@@@, %%04d; docs/conventions.md)\n"
            "becomes the frame number (out/f.####.exr); .exr gets R G B A Z (linear), .png gets\n"
            "R G B A (sRGB, alpha = coverage: holes are transparent).\n"
            "PATH is a .path file, or cameras from another tool in the source's coordinates\n"
            "(docs/import.md): a transforms.json, a COLMAP images.txt (cameras.txt beside it)\n"
            "or an MPEG pose trace .csv (X,Y,Z,Yaw,Pitch,Roll; the dataset's intrinsics).\n\n"
            "  -o, --output PATTERN  output file pattern (.exr or .png)\n"
            "      --discard         render without writing (benchmarks); no -o\n"
            "      --mode MODE       adaptive (default: needs ldir prep), sparse, dense, splat, mesh\n"
            "      --stats FILE      one JSON object per rendered frame (JSON lines; '-': stdout)\n"
            "      --hole-color R,G,B  PNG: paint uncovered pixels opaque in this linear colour\n"
            "                        (0..1 each; default: transparent)\n"
            "      --png-bits 8|16   PNG bits a channel (default 8)\n"
            "      --frames SPEC     only these frames of the path: K, A-B, A-BxS, comma lists\n"
            "      --chunk I/N       the I-th of N contiguous parts (I = 0..N-1) of the frames\n"
            "      --resume          skip frames whose output file reads back whole\n"
            "      --res WxH         output resolution (default: the path's)\n"
            "      --window DEG      reference window round the camera azimuth (default 30)\n"
            "      --recon MODE      points (the point warp), foot (crack-free footprints) or\n"
            "                        blend (footprints of one surface blended: the adaptive\n"
            "                        default); not for splat and mesh\n"
            "      --dump-ldi FILE   write the LDI as deep EXR (a placeholder in FILE: every LDI built,\n"
            "                        named by the first frame drawn from it)\n"
            "      --cache-mb N      reference cache limit in MiB (default %d; split over threads)\n"
            "      --threads N       render frames on N threads (default 1; same pixels)\n"
            "      --fill on|off     depth-aware fill of 1-pixel cracks after the warp\n"
            "                        (default: on for adaptive, off for the baselines)\n"
            "      --cull on|off     back-face cull of samples with stored normals at LDI build\n"
            "                        (default: on for adaptive, off for the baselines)\n"
            "      --grad on|off     blend: each sample's colour stepped along its LDI colour\n"
            "                        gradient to the pixel centre (default: on for adaptive,\n"
            "                        off for the baselines; the blend kernel only)\n"
            "      --edge on|off     at occlusion edges the LDI keeps the surface behind where\n"
            "                        it covers the pixel centre and the one in front does not\n"
            "                        (default: on for adaptive, off for the baselines)\n"
            "      --centre on|off   an LDI layer's colour is its surface's on the pixel's centre\n"
            "                        ray, interpolated in the source views (default: off, the\n"
            "                        mean of the samples landing in the pixel)\n"
            "      --select SEL      adaptive patches: lookup (default, thesis 3.4.1) or frustum\n"
            "                        (every patch in view: diagnostics)\n"
            "  -h, --help            this text\n",
            CACHE_DEFAULT_MB);
}

static int render_parse_long(const char *s, char stop, long *v, const char **end)
{
    char *q;
    errno = 0;
    long x = strtol(s, &q, 10);
    if (q == s || errno || *q != stop) return -1;
    *v = x;
    if (end) *end = q;
    return 0;
}

static int render_ext(const char *pattern)
{
    const char *dot = strrchr(pattern, '.');
    if (dot && strcmp(dot, ".exr") == 0) return 0;
    if (dot && strcmp(dot, ".png") == 0) return 1;
    return -1;
}

/* A frame is done if every pixel of it reads back, at the expected size and with the channels
 * render_write gives it. ldir's own writes are atomic, but a file under the final name may have
 * been cut short by something else (a copy, a full disk of an older version, a user): its header
 * alone still reads, so the whole image is read, and one that does not is rendered again. */
static int render_done(const char *file, int png, int w, int h)
{
    if (!fs_exists(file)) return 0;
    img im = {0};
    ldir_err e = {0};
    if (img_read(file, &im, (size_t)w * (size_t)h, &e)) {
        log_warn("render: %s is not a whole frame (%s): rendering it again", file, e.msg);
        return 0;
    }
    int ok = im.w == w && im.h == h && im.nch == (png ? 4 : 5); /* PNG: R G B A (render_write) */
    static const char *const exr_ch[] = {"R", "G", "B", "A", "Z"};
    for (int c = 0; ok && !png && c < 5; c++) ok = img_channel(&im, exr_ch[c]) >= 0;
    if (!ok) log_warn("render: %s is not a frame of this render: rendering it again", file);
    img_free(&im);
    return ok;
}

/* EXR: R G B A Z as rendered. PNG: R G B A, holes transparent (A = 0, colour 0); with a hole
 * colour (hole[0] >= 0) the frame is composited over it instead and comes out opaque. */
static int render_write(const char *file, int png, const float *hole, int png_bits, const cam *fc,
                        const warp_out *f, ldir_err *e)
{
    static const char *const ch[] = {"R", "G", "B", "A", "Z"};
    int nch = png ? 4 : 5;
    img im = {0};
    if (img_alloc(&im, f->w, f->h, nch, ch, e)) return e->code;
    size_t np = (size_t)f->w * (size_t)f->h;
    for (size_t p = 0; p < np; p++) {
        float *o = im.px + p * (size_t)nch;
        for (int c = 0; c < 3; c++) o[c] = f->rgb[3 * p + (size_t)c];
        o[3] = f->a[p];
        if (!png) {
            o[4] = f->z[p];
            continue;
        }
        float a = f->a[p] > 0.0f ? (f->a[p] < 1.0f ? f->a[p] : 1.0f) : 0.0f;
        if (!(a > 0.0f)) o[0] = o[1] = o[2] = 0.0f;
        o[3] = a;
        if (hole[0] >= 0.0f) {
            for (int c = 0; c < 3; c++) o[c] += (1.0f - a) * hole[c];
            o[3] = 1.0f;
        }
    }
    double wc[16], wn[16];
    cam_exr_matrices(fc, wc, wn);
    img_write_opts wo = {.png_bits = png_bits, .world_to_camera = wc, .world_to_ndc = wn};
    int rc = fs_mkdirs_for(file, e);
    if (!rc) rc = img_write(file, &im, &wo, e);
    img_free(&im);
    return rc;
}

static int render_dbl_cmp(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* What every worker shares (read-only while they run, apart from the atomics). */
typedef struct render_cfg {
    const dataset *ds;
    const campath *path;
    frame_opts fo;           /* fo.adaptive: the shared patch set */
    const char *out;         /* NULL = --discard */
    const char *dump;        /* --dump-ldi pattern or NULL */
    int dump_all;            /* dump has a placeholder: every LDI built, named by the frame that
                              * built it (its camera, the key frame's, is in the file) */
    const long *frames;      /* the frames to render, ascending: job indices point here */
    long first;              /* first frame of the whole range (dump without a placeholder) */
    int png, resume;
    float hole[3];           /* --hole-color (PNG), hole[0] < 0: none (transparent holes) */
    int png_bits;            /* --png-bits: 8 or 16 */
    atomic_long done;        /* frames finished or skipped (progress) */
    atomic_int stop;         /* a worker failed: the others stop after their frame */
    atomic_int finished;     /* workers that have returned */
} render_cfg;

/* One frame's outcome. */
typedef struct render_rec {
    int state;               /* 0 = not reached, 1 = rendered, 2 = skipped (--resume) */
    frame_stats st;
    double ms_write;
    int thread;
} render_rec;

/* A worker: its own renderer over frames[a..b] (frame.h's schedule is per frame, so any split
 * gives the same pixels). rec[i - a] for its frames. */
typedef struct render_job {
    render_cfg *cfg;
    long a, b;               /* indices into cfg->frames, inclusive */
    int thread;
    render_rec *rec;
    progress *pb;            /* single-threaded: draw the bar directly; else NULL */
    ldir_err e;
    int rc;
} render_job;

/* A failure that comes from the path's geometry (a size, a camera the warp cannot use) names
 * the path's line: that of frame k's segment, or (k < 0, setting up) that of `res` (or --res).
 * File errors
 * already name their file and stay as they are. */
static int render_place(const render_cfg *g, long k, ldir_err *e)
{
    if (e->code != LDIR_ERANGE && e->code != LDIR_EDEGENERATE) return e->code;
    if (k < 0 && (g->fo.w || g->fo.h)) return err_prefix(e, "--res", 0, NULL);
    if (k < 0) return err_prefix(e, g->path->path, g->path->res_line, NULL);
    return err_prefix(e, g->path->path, g->path->frames[k].line, "frame %ld", k);
}

static int render_job_run(render_job *j)
{
    render_cfg *g = j->cfg;
    ldir_err *e = &j->e;
    frame_renderer r;
    warp_out f = {0};
    int rc = frame_init(&r, g->ds, g->path, &g->fo, e);
    if (rc) return render_place(g, -1, e);
    if ((rc = warp_out_init(&f, r.w, r.h, e))) goto done;
    for (long i = j->a; i <= j->b; i++) {
        long k = g->frames[i];
        if (interrupt_pending()) {
            rc = err_set(e, LDIR_EINTERRUPTED, NULL, 0,
                         "interrupted before frame %ld: --resume finishes the job", k);
            break;
        }
        if (atomic_load(&g->stop)) break;
        render_rec *q = &j->rec[i - j->a];
        char file[DATASET_PATH_MAX];
        if (g->out) {
            if ((rc = frames_name(g->out, k, file, sizeof file, e))) break;
            if (g->resume && render_done(file, g->png, r.w, r.h)) {
                q->state = 2;
                atomic_fetch_add(&g->done, 1);
                if (j->pb) progress_step(j->pb, 1);
                continue;
            }
        }
        if ((rc = frame_render(&r, k, &f, &q->st, e))) {
            render_place(g, k, e);
            break;
        }
        if (g->dump && q->st.regenerated && (g->dump_all || k == g->first)) {
            char df[DATASET_PATH_MAX];
            if (g->dump_all ? (rc = frames_name(g->dump, k, df, sizeof df, e))
                            : (snprintf(df, sizeof df, "%s", g->dump), 0))
                break;
            if ((rc = fs_mkdirs_for(df, e)) || (rc = deepexr_write_ldi(df, &r.L, e))) break;
        }
        double tw = now_seconds();
        cam fc;
        if (g->out && ((rc = path_camera(g->path, k, g->fo.w, g->fo.h, &fc, e)) ||
                       (rc = render_write(file, g->png, g->hole, g->png_bits, &fc, &f, e))))
            break;
        q->ms_write = g->out ? (now_seconds() - tw) * 1e3 : 0.0;
        q->state = 1;
        q->thread = j->thread;
        log_verbose("render: frame %ld %s key %ld, %d refs, %zu samples, %zu holes, %.2f ms + %.2f ms write%s%s",
                    k, q->st.regenerated ? "built its LDI at" : "reused the LDI of", q->st.key, q->st.refs,
                    q->st.samples, q->st.holes, q->st.ms_total, q->ms_write, g->out ? " -> " : "",
                    g->out ? file : "");
        atomic_fetch_add(&g->done, 1);
        if (j->pb) progress_step(j->pb, 1);
    }
done:
    if (rc) atomic_store(&g->stop, 1);
    warp_out_free(&f);
    frame_free(&r);
    return rc;
}

static void *render_job_main(void *arg)
{
    render_job *j = arg;
    j->rc = render_job_run(j);
    atomic_fetch_add(&j->cfg->finished, 1); /* release: j->rc and j->e are complete */
    return NULL;
}

/* Run jobs[0 .. n-1]: inline for one, else one thread each while this thread draws the bar. */
static void render_run_jobs(render_job *jobs, int n, render_cfg *g, progress *pb)
{
    if (n == 1) {
        jobs[0].pb = pb;
        jobs[0].rc = render_job_run(&jobs[0]);
        return;
    }
    pthread_t tid[RENDER_MAX_THREADS];
    int started[RENDER_MAX_THREADS] = {0}, nstarted = 0;
    for (int t = 0; t < n; t++) {
        const int prc = pthread_create(&tid[t], NULL, render_job_main, &jobs[t]);
        started[t] = prc == 0;
        nstarted += started[t];
        if (!started[t]) {
            jobs[t].rc = err_set(&jobs[t].e, LDIR_ENOMEM, NULL, 0, "cannot start render thread %d: %s", t,
                                 err_thread_why(prc));
            atomic_store(&g->stop, 1);
        }
    }
    long shown = 0;
    for (;;) {
        long d = atomic_load(&g->done);
        if (d > shown) {
            progress_step(pb, d - shown);
            shown = d;
        }
        if (atomic_load(&g->finished) >= nstarted) break;
        struct timespec ts = {0, RENDER_POLL_NS};
        nanosleep(&ts, NULL);
    }
    for (int t = 0; t < n; t++)
        if (started[t]) pthread_join(tid[t], NULL);
    long d = atomic_load(&g->done);
    if (d > shown) progress_step(pb, d - shown);
}

static void render_stats_line(FILE *sf, long k, int mode, const render_rec *q, int w, int h)
{
    const frame_stats *st = &q->st;
    fprintf(sf,
            "{\"frame\":%ld,\"mode\":\"%s\",\"ms_select\":%.3f,\"ms_load\":%.3f,\"ms_ldi\":%.3f,"
            "\"ms_warp\":%.3f,\"ms_total\":%.3f,\"ms_write\":%.3f,\"views\":%d,\"views_loaded\":%d,"
            "\"patches\":%d,\"listed\":%u,\"culled\":%u,\"cache_bytes\":%zu,"
            "\"samples\":%zu,\"ldi_layers_max\":%d,\"ldi_layers_mean\":%.4f,\"holes\":%zu,"
            "\"holes_bbox\":%zu,\"cracks_filled\":%zu,\"cracks_replaced\":%zu,\"regenerated\":%s,\"key\":%ld,\"thread\":%d,\"w\":%d,\"h\":%d}\n",
            k, render_mode_names[mode], st->ms_select, st->ms_load, st->ms_ldi, st->ms_warp,
            st->ms_total, q->ms_write, st->refs, st->loaded, mode == FRAME_ADAPTIVE ? st->refs : 0,
            st->listed, st->culled, st->cache_bytes, st->samples, st->layers_max, st->layers_mean,
            st->holes, st->holes_bbox, st->filled, st->replaced, st->regenerated ? "true" : "false", st->key, q->thread, w, h);
}

int cmd_render(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        render_usage(stdout);
        return EXIT_OK;
    }
    enum {
        OPT_DISCARD = 256, OPT_MODE, OPT_STATS, OPT_FRAMES, OPT_CHUNK, OPT_RESUME, OPT_RES, OPT_WINDOW,
        OPT_RECON, OPT_DUMP, OPT_CACHE, OPT_THREADS, OPT_SELECT, OPT_CULL, OPT_FILL, OPT_GRAD, OPT_EDGE, OPT_CENTRE
    };
    enum { OPT_HOLE = 512, OPT_PNG_BITS }; /* the output's options */
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"discard", no_argument, NULL, OPT_DISCARD},
        {"mode", required_argument, NULL, OPT_MODE},
        {"stats", required_argument, NULL, OPT_STATS},
        {"frames", required_argument, NULL, OPT_FRAMES},
        {"chunk", required_argument, NULL, OPT_CHUNK},
        {"resume", no_argument, NULL, OPT_RESUME},
        {"res", required_argument, NULL, OPT_RES},
        {"window", required_argument, NULL, OPT_WINDOW},
        {"recon", required_argument, NULL, OPT_RECON},
        {"cull", required_argument, NULL, OPT_CULL},
        {"fill", required_argument, NULL, OPT_FILL},
        {"grad", required_argument, NULL, OPT_GRAD},
        {"edge", required_argument, NULL, OPT_EDGE},
        {"centre", required_argument, NULL, OPT_CENTRE},
        {"dump-ldi", required_argument, NULL, OPT_DUMP},
        {"cache-mb", required_argument, NULL, OPT_CACHE},
        {"threads", required_argument, NULL, OPT_THREADS},
        {"select", required_argument, NULL, OPT_SELECT},
        {"hole-color", required_argument, NULL, OPT_HOLE},
        {"png-bits", required_argument, NULL, OPT_PNG_BITS},
        {NULL, 0, NULL, 0},
    };
    const char *out = NULL, *stats_file = NULL, *recon = NULL, *dump = NULL;
    const char *frames_spec = NULL;
    int discard = 0, resume = 0, png_bits = 8;
    float hole[3] = {-1.0f, -1.0f, -1.0f};
    long ci = 0, cn = 1, cache_mb = CACHE_DEFAULT_MB, nthreads = 1;
    frame_list fl = {0};
    frame_opts fo = {.mode = FRAME_ADAPTIVE};
    optind = 0; /* glibc: full re-initialisation */
    opterr = 0;
    for (;;) {
        int c = getopt_long(argc, argv, ":o:", longopts, NULL);
        if (c == -1) break;
        const char *q;
        switch (c) {
        case 'o': out = optarg; break;
        case OPT_DISCARD: discard = 1; break;
        case OPT_MODE: {
            int m = -1;
            for (int i = 0; i < FRAME_NMODES; i++)
                if (strcmp(optarg, render_mode_names[i]) == 0) m = i;
            if (m < 0)
                return cli_usage_error("render", "unknown mode '%s' (adaptive, sparse, dense, splat, mesh)",
                                       optarg);
            fo.mode = m;
            break;
        }
        case OPT_STATS: stats_file = optarg; break;
        case OPT_FRAMES: {
            ldir_err fe = {0};
            frame_list chk;
            if (frames_parse(optarg, &chk, &fe)) return cli_usage_error("render", "--%s", fe.msg);
            frames_free(&chk);
            frames_spec = optarg;
            break;
        }
        case OPT_HOLE:
            if (cli_parse_rgb(optarg, hole))
                return cli_usage_error("render", "--hole-color wants R,G,B in [0, 1], got '%s'", optarg);
            break;
        case OPT_PNG_BITS:
            if (strcmp(optarg, "8") != 0 && strcmp(optarg, "16") != 0)
                return cli_usage_error("render", "--png-bits wants 8 or 16, got '%s'", optarg);
            png_bits = atoi(optarg);
            break;
        case OPT_CHUNK:
            if (render_parse_long(optarg, '/', &ci, &q) || render_parse_long(q + 1, '\0', &cn, NULL) ||
                cn < 1 || ci < 0 || ci >= cn)
                return cli_usage_error("render", "--chunk wants I/N with 0 <= I < N, got '%s'", optarg);
            break;
        case OPT_RESUME: resume = 1; break;
        case OPT_RES:
            if (cli_parse_res(optarg, &fo.w, &fo.h))
                return cli_usage_error("render", "--res wants WxH in 1..%d, at most %ld pixels, got '%s'",
                                       CAM_MAX_RES, CAM_MAX_PIXELS, optarg);
            break;
        case OPT_WINDOW: {
            char *endp;
            errno = 0;
            double d = strtod(optarg, &endp);
            if (endp == optarg || *endp || errno || !(d > 0.0 && d <= 180.0))
                return cli_usage_error("render", "--window wants degrees in (0, 180], got '%s'", optarg);
            fo.window_deg = d;
            break;
        }
        case OPT_RECON: recon = optarg; break;
        case OPT_CULL:
        case OPT_FILL:
        case OPT_GRAD:
        case OPT_EDGE:
        case OPT_CENTRE: {
            /* the adaptive-default switches: 1 = on, -1 = off (frame.h) */
            int *dst = c == OPT_CULL ? &fo.cull : c == OPT_FILL ? &fo.fill : c == OPT_GRAD ? &fo.grad
                     : c == OPT_EDGE ? &fo.edge : &fo.centre;
            const char *name = c == OPT_CULL ? "cull" : c == OPT_FILL ? "fill" : c == OPT_GRAD ? "grad"
                             : c == OPT_EDGE ? "edge" : "centre";
            if (strcmp(optarg, "on") != 0 && strcmp(optarg, "off") != 0)
                return cli_usage_error("render", "--%s wants on or off, got '%s'", name, optarg);
            *dst = strcmp(optarg, "on") == 0 ? 1 : -1;
            break;
        }
        case OPT_SELECT:
            if (strcmp(optarg, "lookup") != 0 && strcmp(optarg, "frustum") != 0)
                return cli_usage_error("render", "--select wants lookup or frustum, got '%s'", optarg);
            fo.adaptive_frustum = strcmp(optarg, "frustum") == 0;
            break;
        case OPT_DUMP: dump = optarg; break;
        case OPT_CACHE:
            if (render_parse_long(optarg, '\0', &cache_mb, NULL) || cache_mb < 1 ||
                cache_mb > RENDER_MAX_CACHE_MB)
                return cli_usage_error("render", "--cache-mb wants 1..%ld, got '%s'", RENDER_MAX_CACHE_MB,
                                       optarg);
            break;
        case OPT_THREADS:
            if (render_parse_long(optarg, '\0', &nthreads, NULL) || nthreads < 1 ||
                nthreads > RENDER_MAX_THREADS)
                return cli_usage_error("render", "--threads wants 1..%d, got '%s'", RENDER_MAX_THREADS,
                                       optarg);
            break;
        default: return cli_bad_option("render", c, argv);
        }
    }
    if (argc - optind != 2)
        return cli_usage_error("render", argc - optind < 2 ? "missing DATASET or PATH" : "expected DATASET PATH");
    if (!out && !discard) return cli_usage_error("render", "missing -o PATTERN (or --discard)");
    if (out && discard) return cli_usage_error("render", "-o and --discard exclude each other");
    if (resume && discard) return cli_usage_error("render", "--resume needs -o");
    int png = 0;
    if (out && (png = render_ext(out)) < 0)
        return cli_usage_error("render", "output '%s' must end in .exr or .png", out);
    if (hole[0] >= 0.0f && !png)
        return cli_usage_error("render", "--hole-color is for PNG frames (EXR keeps coverage in A)");
    if (dump && render_ext(dump) != 0)
        return cli_usage_error("render", "--dump-ldi '%s' must end in .exr", dump);
    if (recon) {
        int rm;
        ldir_err re = {0};
        if (recon_mode_parse(recon, &rm, &re))
            return cli_usage_error("render", "--recon wants points, foot or blend, got '%s'", recon);
        fo.recon = 1 + rm;
    }
    if (dump && fo.mode == FRAME_MESH) return cli_usage_error("render", "--dump-ldi: mesh mode has no LDI");
    const char *dsdir = argv[optind], *pathfile = argv[optind + 1];
    interrupt_install(); /* SIGINT/SIGTERM: finish the current frame, then stop (--resume) */

    if (fo.mode == FRAME_MESH && nthreads > 1) {
        log_warn("ldir render: --mode mesh renders on one thread (one GL context)");
        nthreads = 1;
    }

    ldir_err e = {0};
    dataset ds = {0};
    campath path = {0};
    adaptive_set ad;
    memset(&ad, 0, sizeof ad);
    render_cfg *g = NULL;
    render_rec *rec = NULL;
    render_job jobs[RENDER_MAX_THREADS];
    double *ms = NULL;
    FILE *sf = NULL;
    int rc = EXIT_FAIL, w = 0, h = 0;
    const int stats_stdout = stats_file && strcmp(stats_file, "-") == 0;
    if (stats_file && !stats_stdout && fs_check_writable(stats_file, &e)) return cli_fail(&e);
    if (dataset_open(dsdir, &ds, &e)) return cli_fail(&e);
    /* the views this mode reads (adaptive mode reads the patch store), checked before frame one */
    if (fo.mode != FRAME_ADAPTIVE && dataset_check_views(&ds, fo.mode != FRAME_DENSE, &e)) goto fail;
    if (srcpath_kind(pathfile) == SRCPATH_LDIR ? path_load(pathfile, &path, &e)
                                               : srcpath_load(pathfile, &ds, &path, &e))
        goto fail;
    if (frames_spec ? frames_parse(frames_spec, &fl, &e) : frames_all(path.nframes, &fl, &e)) goto fail;
    if (fl.n && fl.k[fl.n - 1] >= path.nframes) {
        fprintf(stderr, "ldir render: %s: --frames %s: frame %ld is outside the path's frames 0-%ld\n",
                pathfile, frames_spec, fl.k[fl.n - 1], path.nframes - 1);
        rc = EXIT_USAGE;
        goto done;
    }
    /* chunk I of N: contiguous parts of the frame list, together exactly the list */
    long ia = fl.n * ci / cn, ib = fl.n * (ci + 1) / cn - 1;
    long nk = ib >= ia ? ib - ia + 1 : 0;
    long ka = nk ? fl.k[ia] : 0, kb = nk ? fl.k[ib] : -1;
    if (nthreads > nk) nthreads = nk > 0 ? nk : 1;
    if (fo.mode == FRAME_ADAPTIVE) {
        if (adaptive_open(&ad, &ds, &e)) goto fail;
        ad.frustum_only = fo.adaptive_frustum;
        fo.adaptive = &ad;
    }
    fo.cache_bytes = ((size_t)cache_mb << 20) / (size_t)nthreads;
    {
        cam c0;
        if (path_camera(&path, 0, fo.w, fo.h, &c0, &e)) goto fail;
        w = c0.w;
        h = c0.h;
    }
    g = calloc(1, sizeof *g);
    rec = calloc((size_t)(nk ? nk : 1), sizeof *rec);
    ms = calloc((size_t)(nk ? nk : 1), sizeof *ms);
    if (!g || !rec || !ms) {
        err_set(&e, LDIR_ENOMEM, NULL, 0, "out of memory");
        goto fail;
    }
    *g = (render_cfg){.ds = &ds, .path = &path, .fo = fo, .out = out, .png = png, .resume = resume,
                      .dump = dump, .dump_all = dump && frames_has_placeholder(dump), .first = ka,
                      .frames = fl.k, .hole = {hole[0], hole[1], hole[2]}, .png_bits = png_bits};
    atomic_init(&g->done, 0);
    atomic_init(&g->stop, 0);
    atomic_init(&g->finished, 0);
    for (int t = 0; t < nthreads; t++) {
        long a = ia + nk * t / nthreads, b = ia + nk * (t + 1) / nthreads - 1;
        jobs[t] = (render_job){.cfg = g, .a = a, .b = b, .thread = t, .rec = rec + (a - ia)};
    }
    progress pb;
    progress_begin(&pb, "render", nk);
    double t_start = now_seconds();
    render_run_jobs(jobs, (int)nthreads, g, &pb);
    progress_end(&pb);
    double t_all = now_seconds() - t_start;
    for (int t = 0; t < nthreads && !e.code; t++)
        if (jobs[t].rc > 0) e = jobs[t].e;
    /* stats in frame order, for every frame rendered, also after a failure */
    long nms = 0, skipped = 0;
    if (stats_file) {
        sf = stats_stdout ? stdout : fopen(stats_file, resume ? "a" : "w");
        if (!sf && !e.code) err_set(&e, LDIR_EIO, stats_file, 0, "cannot open for writing: %s", strerror(errno));
    }
    for (long i = 0; i < nk; i++) {
        if (rec[i].state == 2) skipped++;
        if (rec[i].state != 1) continue;
        ms[nms++] = rec[i].st.ms_total;
        if (sf) render_stats_line(sf, fl.k[ia + i], fo.mode, &rec[i], w, h);
    }
    if (sf) {
        int bad = ferror(sf) != 0;
        bad |= (sf == stdout ? fflush(sf) : fclose(sf)) != 0;
        sf = NULL;
        if (bad && !e.code) err_set(&e, LDIR_EIO, stats_file, 0, "write failed");
    }
    if (e.code) goto fail;
    if (log_level >= LOG_NORMAL) {
        qsort(ms, (size_t)nms, sizeof *ms, render_dbl_cmp);
        double med = nms ? (nms % 2 ? ms[nms / 2] : 0.5 * (ms[nms / 2 - 1] + ms[nms / 2])) : 0.0;
        /* the standard output may be the stats: the summary then goes to stderr */
        fprintf(stats_stdout ? stderr : stdout, "rendered %ld frames (%ld skipped) %ld-%ld, %s, %dx%d on %ld thread%s in %.2f s: median"
               " %.2f ms/frame (%.1f fps)%s%s\n",
               nms, skipped, ka, kb, render_mode_names[fo.mode], w, h, nthreads, nthreads > 1 ? "s" : "",
               t_all, med, med > 0 ? 1e3 / med : 0.0, out ? " -> " : "", out ? out : "");
    }
    rc = EXIT_OK;
    goto done;
fail:
    rc = cli_fail(&e);
done:
    frames_free(&fl);
    free(ms);
    free(rec);
    free(g);
    adaptive_close(&ad);
    path_free(&path);
    dataset_close(&ds);
    return rc;
}
