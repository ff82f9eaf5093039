/* cmd_render.c: `ldir render DATASET PATH`: the LDI renderer in all its modes (render/frame.h;
 * docs/render-cli.md), frames split over --threads workers by the frame-range runner
 * (render/run.h). cmd_render reads as its steps: parse the options (render_parse), open the
 * dataset, path and frame list (render_open), run (render_run: the runner with the hooks that
 * skip, dump and write frames), then --stats and the summary line. */
#include <errno.h>
#include <getopt.h>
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
#include "render/run.h"
#include "render/warp.h"
#include "scene/path.h"

/* Most worker threads (--threads). */
#define RENDER_MAX_THREADS RUN_MAX_THREADS
/* Largest --cache-mb (1 TiB: a size_t of bytes on any 64-bit host). */
#define RENDER_MAX_CACHE_MB (1L << 20)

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
            "      --dump-ldi FILE   write a deep EXR (ZIPS, tidy samples): the LDI (a placeholder\n"
            "                        in FILE: every LDI built, named by the first frame drawn\n"
            "                        from it), or with --dump-at frame each frame's\n"
            "      --dump-at ldi|frame  the deep EXR in the LDI's camera (default) or warped into\n"
            "                        the frame's camera and size: oiiotool --flatten of it is the\n"
            "                        frame of --recon points --fill off\n"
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

/* ---- the command line ---- */

/* The command line, parsed and checked (render_parse). */
typedef struct render_args {
    const char *dsdir, *pathfile;
    const char *out;         /* -o PATTERN; NULL = --discard */
    const char *stats_file;  /* --stats; "-" = the standard output */
    const char *dump;        /* --dump-ldi pattern or NULL */
    const char *dump_at;     /* --dump-at ldi|frame, NULL = ldi */
    int dump_frame;          /* --dump-at frame: the LDI warped into each frame's camera */
    const char *frames_spec; /* --frames (checked); NULL = every frame */
    int discard, resume;
    int png;                 /* out is .png (else .exr) */
    int png_bits;            /* --png-bits: 8 or 16 */
    float hole[3];           /* --hole-color (PNG), hole[0] < 0: none (transparent holes) */
    long ci, cn;             /* --chunk I/N */
    long cache_mb, nthreads;
    frame_opts fo;
} render_args;

enum {
    OPT_DISCARD = 256, OPT_MODE, OPT_STATS, OPT_FRAMES, OPT_CHUNK, OPT_RESUME, OPT_RES, OPT_WINDOW,
    OPT_RECON, OPT_DUMP, OPT_DUMP_AT, OPT_CACHE, OPT_THREADS, OPT_SELECT, OPT_CULL, OPT_FILL, OPT_GRAD, OPT_EDGE,
    OPT_CENTRE, OPT_HOLE, OPT_PNG_BITS
};

static const struct option render_longopts[] = {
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
    {"dump-at", required_argument, NULL, OPT_DUMP_AT},
    {"cache-mb", required_argument, NULL, OPT_CACHE},
    {"threads", required_argument, NULL, OPT_THREADS},
    {"select", required_argument, NULL, OPT_SELECT},
    {"hole-color", required_argument, NULL, OPT_HOLE},
    {"png-bits", required_argument, NULL, OPT_PNG_BITS},
    {NULL, 0, NULL, 0},
};

/* The adaptive-default switches --cull, --fill, --grad, --edge, --centre: 1 = on, -1 = off
 * (frame.h; 0, not given, is the mode's default). 0, or the usage error's exit status. */
static int render_parse_switch(int c, const char *arg, frame_opts *fo)
{
    int *dst = c == OPT_CULL ? &fo->cull : c == OPT_FILL ? &fo->fill : c == OPT_GRAD ? &fo->grad
             : c == OPT_EDGE ? &fo->edge : &fo->centre;
    const char *name = c == OPT_CULL ? "cull" : c == OPT_FILL ? "fill" : c == OPT_GRAD ? "grad"
                     : c == OPT_EDGE ? "edge" : "centre";
    if (strcmp(arg, "on") != 0 && strcmp(arg, "off") != 0)
        return cli_usage_error("render", "--%s wants on or off, got '%s'", name, arg);
    *dst = strcmp(arg, "on") == 0 ? 1 : -1;
    return 0;
}

/* The options with a number or a choice. 0, or the usage error's exit status. */
static int render_parse_value(int c, const char *arg, render_args *a)
{
    const char *q;
    switch (c) {
    case OPT_MODE:
        if ((a->fo.mode = frame_mode_from_name(arg)) < 0)
            return cli_usage_error("render", "unknown mode '%s' (adaptive, sparse, dense, splat, mesh)", arg);
        return 0;
    case OPT_FRAMES: {
        ldir_err fe = {0};
        frame_list chk;
        if (frames_parse(arg, &chk, &fe)) return cli_usage_error("render", "--%s", fe.msg);
        frames_free(&chk);
        a->frames_spec = arg;
        return 0;
    }
    case OPT_HOLE:
        if (cli_parse_rgb(arg, a->hole))
            return cli_usage_error("render", "--hole-color wants R,G,B in [0, 1], got '%s'", arg);
        return 0;
    case OPT_PNG_BITS:
        if (strcmp(arg, "8") != 0 && strcmp(arg, "16") != 0)
            return cli_usage_error("render", "--png-bits wants 8 or 16, got '%s'", arg);
        a->png_bits = atoi(arg);
        return 0;
    case OPT_CHUNK:
        if (render_parse_long(arg, '/', &a->ci, &q) || render_parse_long(q + 1, '\0', &a->cn, NULL) ||
            a->cn < 1 || a->ci < 0 || a->ci >= a->cn)
            return cli_usage_error("render", "--chunk wants I/N with 0 <= I < N, got '%s'", arg);
        return 0;
    case OPT_RES:
        if (cli_parse_res(arg, &a->fo.w, &a->fo.h))
            return cli_usage_error("render", "--res wants WxH in 1..%d, at most %ld pixels, got '%s'",
                                   CAM_MAX_RES, CAM_MAX_PIXELS, arg);
        return 0;
    case OPT_WINDOW: {
        char *endp;
        errno = 0;
        double d = strtod(arg, &endp);
        if (endp == arg || *endp || errno || !(d > 0.0 && d <= 180.0))
            return cli_usage_error("render", "--window wants degrees in (0, 180], got '%s'", arg);
        a->fo.window_deg = d;
        return 0;
    }
    case OPT_SELECT:
        if (strcmp(arg, "lookup") != 0 && strcmp(arg, "frustum") != 0)
            return cli_usage_error("render", "--select wants lookup or frustum, got '%s'", arg);
        a->fo.adaptive_frustum = strcmp(arg, "frustum") == 0;
        return 0;
    case OPT_CACHE:
        if (render_parse_long(arg, '\0', &a->cache_mb, NULL) || a->cache_mb < 1 ||
            a->cache_mb > RENDER_MAX_CACHE_MB)
            return cli_usage_error("render", "--cache-mb wants 1..%ld, got '%s'", RENDER_MAX_CACHE_MB, arg);
        return 0;
    case OPT_THREADS:
        if (render_parse_long(arg, '\0', &a->nthreads, NULL) || a->nthreads < 1 ||
            a->nthreads > RENDER_MAX_THREADS)
            return cli_usage_error("render", "--threads wants 1..%d, got '%s'", RENDER_MAX_THREADS, arg);
        return 0;
    default: return render_parse_switch(c, arg, &a->fo);
    }
}

/* What the options say together: output, --resume, --hole-color, --dump-ldi, --recon. 0, or the
 * usage error's exit status. */
static int render_check(render_args *a, const char *recon)
{
    if (!a->out && !a->discard) return cli_usage_error("render", "missing -o PATTERN (or --discard)");
    if (a->out && a->discard) return cli_usage_error("render", "-o and --discard exclude each other");
    if (a->resume && a->discard) return cli_usage_error("render", "--resume needs -o");
    if (a->out && (a->png = render_ext(a->out)) < 0)
        return cli_usage_error("render", "output '%s' must end in .exr or .png", a->out);
    if (a->hole[0] >= 0.0f && !a->png)
        return cli_usage_error("render", "--hole-color is for PNG frames (EXR keeps coverage in A)");
    if (a->dump && render_ext(a->dump) != 0)
        return cli_usage_error("render", "--dump-ldi '%s' must end in .exr", a->dump);
    if (recon) {
        int rm;
        ldir_err re = {0};
        if (recon_mode_parse(recon, &rm, &re))
            return cli_usage_error("render", "--recon wants points, foot or blend, got '%s'", recon);
        a->fo.recon = 1 + rm;
    }
    if (a->dump && a->fo.mode == FRAME_MESH) return cli_usage_error("render", "--dump-ldi: mesh mode has no LDI");
    if (a->dump_at && strcmp(a->dump_at, "ldi") != 0 && strcmp(a->dump_at, "frame") != 0)
        return cli_usage_error("render", "--dump-at wants ldi or frame, got '%s'", a->dump_at);
    if (a->dump_at && !a->dump) return cli_usage_error("render", "--dump-at needs --dump-ldi FILE.exr");
    a->dump_frame = a->dump_at && strcmp(a->dump_at, "frame") == 0;
    return 0;
}

/* argv into *a: 0, or the usage error's exit status. */
static int render_parse(int argc, char **argv, render_args *a)
{
    *a = (render_args){.png_bits = 8, .hole = {-1.0f, -1.0f, -1.0f}, .cn = 1,
                       .cache_mb = CACHE_DEFAULT_MB, .nthreads = 1, .fo = {.mode = FRAME_ADAPTIVE}};
    const char *recon = NULL;
    optind = 0; /* glibc: full re-initialisation */
    opterr = 0;
    for (int c, rc; (c = getopt_long(argc, argv, ":o:", render_longopts, NULL)) != -1;) {
        switch (c) {
        case 'o': a->out = optarg; break;
        case OPT_DISCARD: a->discard = 1; break;
        case OPT_STATS: a->stats_file = optarg; break;
        case OPT_RESUME: a->resume = 1; break;
        case OPT_RECON: recon = optarg; break;
        case OPT_DUMP: a->dump = optarg; break;
        case OPT_DUMP_AT: a->dump_at = optarg; break;
        case OPT_MODE: case OPT_FRAMES: case OPT_HOLE: case OPT_PNG_BITS: case OPT_CHUNK: case OPT_RES:
        case OPT_WINDOW: case OPT_SELECT: case OPT_CACHE: case OPT_THREADS: case OPT_CULL: case OPT_FILL:
        case OPT_GRAD: case OPT_EDGE: case OPT_CENTRE:
            if ((rc = render_parse_value(c, optarg, a))) return rc;
            break;
        default: return cli_bad_option("render", c, argv);
        }
    }
    if (argc - optind != 2)
        return cli_usage_error("render", argc - optind < 2 ? "missing DATASET or PATH" : "expected DATASET PATH");
    a->dsdir = argv[optind];
    a->pathfile = argv[optind + 1];
    return render_check(a, recon);
}

/* ---- the run ---- */

/* One render: the inputs opened from the arguments, the chunk's frames, and what the hooks keep. */
typedef struct render_ctx {
    const render_args *a;
    dataset ds;
    campath path;
    adaptive_set ad;
    frame_list fl;           /* the frames asked (--frames, else the whole path) */
    long ia, nk;             /* this chunk: fl.k[ia .. ia + nk - 1] */
    long ka, kb;             /* its first and last frame (kb = -1: none) */
    int w, h;                /* frame size */
    int dump_all;            /* --dump-ldi has a placeholder: every LDI built, named by the frame
                              * that built it (its camera, the key frame's, is in the file) */
    double *ms_write;        /* per chunk frame: ms writing its file */
    run_rec *rec;            /* per chunk frame */
    run_result res;
} render_ctx;

/* A failure that comes from the path's geometry (a size, a camera the warp cannot use) names
 * the path's line: that of frame k's segment, or (k < 0, setting up) that of `res` (or --res).
 * File errors already name their file and stay as they are. */
static int render_place(const render_ctx *c, long k, ldir_err *e)
{
    if (e->code != LDIR_ERANGE && e->code != LDIR_EDEGENERATE) return e->code;
    if (k < 0 && (c->a->fo.w || c->a->fo.h)) return err_prefix(e, "--res", 0, NULL);
    if (k < 0) return err_prefix(e, c->path.path, c->path.res_line, NULL);
    return err_prefix(e, c->path.path, c->path.frames[k].line, "frame %ld", k);
}

/* Open the dataset, the path, the frame list and its chunk, the shared patch set. 0; EXIT_USAGE
 * after printing a frame outside the path; else the error in e (EXIT_FAIL). */
static int render_open(render_ctx *c, ldir_err *e)
{
    const render_args *a = c->a;
    if (dataset_open(a->dsdir, &c->ds, e)) return EXIT_FAIL;
    /* the views this mode reads (adaptive mode reads the patch store), checked before frame one */
    if (a->fo.mode != FRAME_ADAPTIVE && dataset_check_views(&c->ds, a->fo.mode != FRAME_DENSE, e)) return EXIT_FAIL;
    if (srcpath_kind(a->pathfile) == SRCPATH_LDIR ? path_load(a->pathfile, &c->path, e)
                                                  : srcpath_load(a->pathfile, &c->ds, &c->path, e))
        return EXIT_FAIL;
    if (a->frames_spec ? frames_parse(a->frames_spec, &c->fl, e) : frames_all(c->path.nframes, &c->fl, e))
        return EXIT_FAIL;
    if (c->fl.n && c->fl.k[c->fl.n - 1] >= c->path.nframes) {
        fprintf(stderr, "ldir render: %s: --frames %s: frame %ld is outside the path's frames 0-%ld\n",
                a->pathfile, a->frames_spec, c->fl.k[c->fl.n - 1], c->path.nframes - 1);
        return EXIT_USAGE;
    }
    /* chunk I of N: contiguous parts of the frame list, together exactly the list */
    c->ia = c->fl.n * a->ci / a->cn;
    const long ib = c->fl.n * (a->ci + 1) / a->cn - 1;
    c->nk = ib >= c->ia ? ib - c->ia + 1 : 0;
    c->ka = c->nk ? c->fl.k[c->ia] : 0;
    c->kb = c->nk ? c->fl.k[ib] : -1;
    if (a->fo.mode == FRAME_ADAPTIVE) {
        if (adaptive_open(&c->ad, &c->ds, e)) return EXIT_FAIL;
        c->ad.frustum_only = a->fo.adaptive_frustum;
    }
    cam c0;
    if (path_camera(&c->path, 0, a->fo.w, a->fo.h, &c0, e)) return EXIT_FAIL;
    c->w = c0.w;
    c->h = c0.h;
    c->dump_all = a->dump && frames_has_placeholder(a->dump);
    const size_t n = (size_t)(c->nk ? c->nk : 1);
    c->rec = calloc(n, sizeof *c->rec);
    c->ms_write = calloc(n, sizeof *c->ms_write);
    if (!c->rec || !c->ms_write) {
        err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
        return EXIT_FAIL;
    }
    return 0;
}

/* run.h before-hook: stop on SIGINT/SIGTERM between frames; --resume skips a frame whose file
 * reads back whole. */
static int render_before(void *user, const run_frame *f, int *skip, ldir_err *e)
{
    const render_ctx *c = user;
    if (interrupt_pending())
        return err_set(e, LDIR_EINTERRUPTED, NULL, 0, "interrupted before frame %ld: --resume finishes the job",
                       f->k);
    if (!c->a->out || !c->a->resume) return 0;
    char file[DATASET_PATH_MAX];
    int rc = frames_name(c->a->out, f->k, file, sizeof file, e);
    if (!rc) *skip = render_done(file, c->a->png, f->r->w, f->r->h);
    return rc;
}

/* --dump-ldi for frame k, drawn from L: the LDI itself, or (--dump-at frame) L warped into fc. */
static int render_dump(const render_ctx *c, long k, const ldi *L, const cam *fc, ldir_err *e)
{
    const render_args *a = c->a;
    char df[DATASET_PATH_MAX];
    int rc = c->dump_all ? frames_name(a->dump, k, df, sizeof df, e)
                         : (snprintf(df, sizeof df, "%s", a->dump), 0);
    if (!rc) rc = fs_mkdirs_for(df, e);
    if (!rc) rc = a->dump_frame ? deepexr_write_frame(df, L, fc, e) : deepexr_write_ldi(df, L, e);
    return rc;
}

/* run.h after-hook: the deep dump (--dump-ldi), the frame's file (-o), the verbose line. */
static int render_after(void *user, const run_frame *f, ldir_err *e)
{
    render_ctx *c = user;
    const render_args *a = c->a;
    int rc = 0;
    char file[DATASET_PATH_MAX];
    if (a->out && (rc = frames_name(a->out, f->k, file, sizeof file, e))) return rc;
    cam fc;
    if ((a->out || a->dump_frame) && (rc = path_camera(&c->path, f->k, a->fo.w, a->fo.h, &fc, e))) return rc;
    if (a->dump && (f->st->regenerated || a->dump_frame) && (c->dump_all || f->k == c->ka) &&
        (rc = render_dump(c, f->k, &f->r->L, &fc, e)))
        return rc;
    const double tw = now_seconds();
    if (a->out && (rc = render_write(file, a->png, a->hole, a->png_bits, &fc, f->out, e))) return rc;
    c->ms_write[f->i] = a->out ? (now_seconds() - tw) * 1e3 : 0.0;
    const frame_stats *st = f->st;
    log_verbose("render: frame %ld %s key %ld, %d refs, %zu samples, %zu holes, %.2f ms + %.2f ms write%s%s",
                f->k, st->regenerated ? "built its LDI at" : "reused the LDI of", st->key, st->refs,
                st->samples, st->holes, st->ms_total, c->ms_write[f->i], a->out ? " -> " : "",
                a->out ? file : "");
    return 0;
}

/* The chunk's frames through the runner (run.h), with the progress bar. */
static int render_run(render_ctx *c, ldir_err *e)
{
    const render_args *a = c->a;
    run_opts ro = {.ds = &c->ds, .path = &c->path, .fo = a->fo, .frames = c->fl.k + c->ia, .n = c->nk,
                   .threads = (int)a->nthreads, .cache_bytes = (size_t)a->cache_mb << 20,
                   .before = render_before, .after = render_after, .user = c};
    if (a->fo.mode == FRAME_ADAPTIVE) ro.fo.adaptive = &c->ad;
    progress pb;
    progress_begin(&pb, "render", c->nk);
    ro.pb = &pb;
    const int rc = run_frames(&ro, c->rec, &c->res, e);
    progress_end(&pb);
    if (rc && (c->res.fail == RUN_FAIL_INIT || c->res.fail == RUN_FAIL_FRAME)) render_place(c, c->res.fail_k, e);
    return rc;
}

static void render_stats_line(FILE *sf, long k, int mode, const run_rec *q, double ms_write, int w, int h)
{
    const frame_stats *st = &q->st;
    fprintf(sf,
            "{\"frame\":%ld,\"mode\":\"%s\",\"ms_select\":%.3f,\"ms_load\":%.3f,\"ms_ldi\":%.3f,"
            "\"ms_warp\":%.3f,\"ms_total\":%.3f,\"ms_write\":%.3f,\"views\":%d,\"views_loaded\":%d,"
            "\"patches\":%d,\"listed\":%u,\"culled\":%u,\"store_patches\":%u,\"cache_bytes\":%zu,"
            "\"samples\":%zu,\"ldi_layers_max\":%d,\"ldi_layers_mean\":%.4f,\"holes\":%zu,"
            "\"holes_bbox\":%zu,\"cracks_filled\":%zu,\"cracks_replaced\":%zu,\"regenerated\":%s,\"key\":%ld,\"thread\":%d,\"w\":%d,\"h\":%d}\n",
            k, frame_mode_name(mode), st->ms_select, st->ms_load, st->ms_ldi, st->ms_warp,
            st->ms_total, ms_write, st->refs, st->loaded, mode == FRAME_ADAPTIVE ? st->refs : 0,
            st->listed, st->culled, st->store_patches, st->cache_bytes, st->samples, st->layers_max, st->layers_mean,
            st->holes, st->holes_bbox, st->filled, st->replaced, st->regenerated ? "true" : "false", st->key, q->thread, w, h);
}

/* --stats: a line per rendered frame in frame order (also after a failed run: every frame it
 * rendered). Keeps an earlier error in e; else sets one of its own. */
static void render_stats(const render_ctx *c, ldir_err *e)
{
    const render_args *a = c->a;
    if (!a->stats_file) return;
    const int to_stdout = strcmp(a->stats_file, "-") == 0;
    FILE *sf = to_stdout ? stdout : fopen(a->stats_file, a->resume ? "a" : "w");
    if (!sf) {
        if (!e->code) err_set(e, LDIR_EIO, a->stats_file, 0, "cannot open for writing: %s", strerror(errno));
        return;
    }
    for (long i = 0; i < c->nk; i++)
        if (c->rec[i].state == RUN_RENDERED)
            render_stats_line(sf, c->fl.k[c->ia + i], a->fo.mode, &c->rec[i], c->ms_write[i], c->w, c->h);
    int bad = ferror(sf) != 0;
    bad |= (to_stdout ? fflush(sf) : fclose(sf)) != 0;
    if (bad && !e->code) err_set(e, LDIR_EIO, a->stats_file, 0, "write failed");
}

/* The summary line: frames, range, mode, size, threads, wall time, median frame time. */
static int render_summary(const render_ctx *c)
{
    const render_args *a = c->a;
    if (log_level < LOG_NORMAL) return 0;
    double *ms = calloc((size_t)(c->nk ? c->nk : 1), sizeof *ms);
    if (!ms) return -1;
    long nms = 0;
    for (long i = 0; i < c->nk; i++)
        if (c->rec[i].state == RUN_RENDERED) ms[nms++] = c->rec[i].st.ms_total;
    qsort(ms, (size_t)nms, sizeof *ms, render_dbl_cmp);
    const double med = nms ? (nms % 2 ? ms[nms / 2] : 0.5 * (ms[nms / 2 - 1] + ms[nms / 2])) : 0.0;
    free(ms);
    const int nt = c->res.threads;
    /* the standard output may be the stats: the summary then goes to stderr */
    const int stats_stdout = a->stats_file && strcmp(a->stats_file, "-") == 0;
    fprintf(stats_stdout ? stderr : stdout,
            "rendered %ld frames (%ld skipped) %ld-%ld, %s, %dx%d on %d thread%s in %.2f s: median"
            " %.2f ms/frame (%.1f fps)%s%s\n",
            nms, c->res.skipped, c->ka, c->kb, frame_mode_name(a->fo.mode), c->w, c->h, nt, nt > 1 ? "s" : "",
            c->res.wall_s, med, med > 0 ? 1e3 / med : 0.0, a->out ? " -> " : "", a->out ? a->out : "");
    return 0;
}

int cmd_render(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        render_usage(stdout);
        return EXIT_OK;
    }
    render_args a;
    int rc = render_parse(argc, argv, &a);
    if (rc) return rc;
    interrupt_install(); /* SIGINT/SIGTERM: finish the current frame, then stop (--resume) */
    if (a.fo.mode == FRAME_MESH && a.nthreads > 1)
        log_warn("ldir render: --mode mesh renders on one thread (one GL context)");

    ldir_err e = {0};
    render_ctx c;
    memset(&c, 0, sizeof c);
    c.a = &a;
    const int stats_stdout = a.stats_file && strcmp(a.stats_file, "-") == 0;
    if (a.stats_file && !stats_stdout && fs_check_writable(a.stats_file, &e)) return cli_fail(&e);
    rc = render_open(&c, &e);
    if (!rc) {
        render_run(&c, &e);
        render_stats(&c, &e);
        if (!e.code && render_summary(&c)) err_set(&e, LDIR_ENOMEM, NULL, 0, "out of memory");
        rc = e.code ? EXIT_FAIL : EXIT_OK;
    }
    if (rc == EXIT_FAIL) rc = cli_fail(&e);
    frames_free(&c.fl);
    free(c.ms_write);
    free(c.rec);
    adaptive_close(&c.ad);
    path_free(&c.path);
    dataset_close(&c.ds);
    return rc;
}
