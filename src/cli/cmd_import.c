/* cmd_import.c: `ldir import SRC -o DATASET`: real captures enter the pipeline as a dataset. SRC is
 * a folder in the thesis's PPM + range-map format (rangemap.h), a NeRF/Blender transforms.json
 * (transforms.h) or a COLMAP text model (colmap.h); docs/import.md. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/colmap.h"
#include "capture/import.h"
#include "capture/rangemap.h"
#include "capture/transforms.h"
#include "cli/cli.h"
#include "core/fsutil.h"
#include "core/interrupt.h"
#include "core/lex.h"
#include "core/log.h"
#include "scene/scene.h"

enum { FMT_AUTO, FMT_THESIS, FMT_TRANSFORMS, FMT_COLMAP };

static void import_usage(FILE *f)
{
    fprintf(f,
            "usage: ldir import SRC -o DATASET [options]\n"
            "Build DATASET from a capture in another format (docs/import.md):\n"
            "  thesis      SRC/poses.txt + SRC/NNNN.ppm + SRC/NNNN.txt (docs/dataset-format.md)\n"
            "  transforms  SRC is a transforms.json, or a folder holding one (NeRF, Blender)\n"
            "  colmap      SRC holds cameras.txt and images.txt (or sparse/0/ does), with depth\n"
            "              maps in SRC/stereo/depth_maps/NAME.geometric.bin or SRC/depth/NAME.exr\n\n"
            "  -o, --output DATASET    dataset folder to create\n"
            "      --format F          thesis, transforms or colmap (default: detected)\n"
            "      --sparse-every K    the sparse set: every K-th view of each circle (transforms,\n"
            "                          colmap; default %d)\n"
            "      --tolerance X       every turntable tolerance (docs/import.md) times X, in\n"
            "                          (0, 4]: for noisy poses (default 1)\n"
            "      --views-only        import views off their circles too, for the view-based\n"
            "                          render modes only (sparse, dense, splat, mesh; no prep)\n"
            "      --scene FILE        scene file to copy in as DATASET/scene.scene (validated)\n"
            "      --half              store R, G, B, A as 16-bit half floats\n"
            "      --force             replace an existing DATASET\n"
            "  -h, --help              this text\n",
            TURNTABLE_SPARSE_DEFAULT);
}

/* The format of SRC, and for transforms the file itself (a folder's transforms.json). */
static int import_detect(const char *src, int fmt, char *file, size_t n, ldir_err *e)
{
    char probe[DATASET_PATH_MAX];
    const int dir = fs_is_dir(src);
    if (!fs_exists(src)) {
        err_set(e, LDIR_EMISSING, src, 0, "no such file or folder");
        return -1;
    }
    snprintf(file, n, "%s", src);
    if (fmt == FMT_TRANSFORMS || fmt == FMT_AUTO) {
        if (!dir) return FMT_TRANSFORMS;
        if (!fs_join(probe, sizeof probe, src, "transforms.json", e) && fs_exists(probe)) {
            snprintf(file, n, "%s", probe);
            return FMT_TRANSFORMS;
        }
        if (fmt == FMT_TRANSFORMS) {
            err_set(e, LDIR_EMISSING, src, 0, "no transforms.json in this folder");
            return -1;
        }
    }
    if (!dir) {
        err_set(e, LDIR_EFORMAT, src, 0, "the %s format takes a folder",
                fmt == FMT_THESIS ? "thesis" : "colmap");
        return -1;
    }
    if (fmt != FMT_AUTO) return fmt;
    if (!fs_join(probe, sizeof probe, src, RANGEMAP_POSES, e) && fs_exists(probe)) return FMT_THESIS;
    if (colmap_find_model(src, probe, sizeof probe)) return FMT_COLMAP;
    err_set(e, LDIR_EFORMAT, src, 0,
            "not an import source (no %s, transforms.json, cameras.txt + images.txt or "
            "sparse/0/; see --format)", RANGEMAP_POSES);
    return -1;
}

int cmd_import(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        import_usage(stdout);
        return EXIT_OK;
    }
    enum { OPT_SCENE = 256, OPT_HALF, OPT_FORCE, OPT_FORMAT, OPT_SPARSE, OPT_TOL, OPT_VIEWS };
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"scene", required_argument, NULL, OPT_SCENE},
        {"half", no_argument, NULL, OPT_HALF},
        {"force", no_argument, NULL, OPT_FORCE},
        {"format", required_argument, NULL, OPT_FORMAT},
        {"sparse-every", required_argument, NULL, OPT_SPARSE},
        {"tolerance", required_argument, NULL, OPT_TOL},
        {"views-only", no_argument, NULL, OPT_VIEWS},
        {NULL, 0, NULL, 0},
    };
    rangemap_import_opts ro = {0};
    import_opts io = {0};
    const char *out = NULL;
    int fmt = FMT_AUTO;
    optind = 0;
    opterr = 0;
    for (;;) {
        int c = getopt_long(argc, argv, ":o:", longopts, NULL);
        if (c == -1) break;
        switch (c) {
        case 'o': out = optarg; break;
        case OPT_SCENE: ro.scene_file = io.scene_file = optarg; break;
        case OPT_HALF: ro.exr.half_color = io.exr.half_color = 1; break;
        case OPT_FORCE: ro.force = io.force = 1; break;
        case OPT_FORMAT:
            if (!strcmp(optarg, "thesis")) fmt = FMT_THESIS;
            else if (!strcmp(optarg, "transforms")) fmt = FMT_TRANSFORMS;
            else if (!strcmp(optarg, "colmap")) fmt = FMT_COLMAP;
            else return cli_usage_error("import", "--format must be thesis, transforms or colmap, got '%s'", optarg);
            break;
        case OPT_SPARSE: {
            char *end;
            long k = strtol(optarg, &end, 10);
            if (*end || end == optarg || k < 1 || k > SCENE_MAX_DENSE)
                return cli_usage_error("import", "--sparse-every needs a whole number in 1..%d, got '%s'",
                                       SCENE_MAX_DENSE, optarg);
            io.sparse_every = (int)k;
            break;
        }
        case OPT_TOL: {
            double x;
            if (parse_double(optarg, &x) || !(x > 0 && x <= TURNTABLE_MAX_TOLERANCE))
                return cli_usage_error("import", "--tolerance needs a number in (0, %g], got '%s'",
                                       TURNTABLE_MAX_TOLERANCE, optarg);
            io.tolerance = x;
            break;
        }
        case OPT_VIEWS: io.views_only = 1; break;
        default: return cli_bad_option("import", c, argv);
        }
    }
    if (optind != argc - 1)
        return cli_usage_error("import", optind >= argc ? "missing SRC" : "expected one SRC");
    if (!out) return cli_usage_error("import", "missing -o DATASET");
    interrupt_install(); /* SIGINT/SIGTERM: stop between views, remove the temporary folder */
    ldir_err e = {0};
    double t0 = now_seconds();
    if (io.scene_file) {
        scene s;
        if (scene_load(io.scene_file, &s, &e)) return cli_fail(&e);
        scene_free(&s);
    }
    char file[DATASET_PATH_MAX];
    const int kind = import_detect(argv[optind], fmt, file, sizeof file, &e);
    if (kind < 0) return cli_fail(&e);
    if (kind == FMT_THESIS) {
        if (io.sparse_every || io.tolerance || io.views_only)
            return cli_usage_error("import", "--sparse-every, --tolerance and --views-only are for "
                                             "transforms and colmap (the thesis format's poses.txt "
                                             "has its circles)");
        int n = 0;
        if (rangemap_import(argv[optind], out, &ro, &n, &e)) return cli_fail(&e);
        if (log_level >= LOG_NORMAL)
            printf("imported %d views in %.2f s -> %s\n", n, now_seconds() - t0, out);
        return EXIT_OK;
    }
    import_set s;
    if (kind == FMT_TRANSFORMS ? transforms_read(file, &s, &e) : colmap_read(file, &s, &e))
        return cli_fail(&e);
    turntable t;
    const int rc = import_write(&s, out, &io, &t, &e);
    import_set_free(&s);
    if (rc) return cli_fail(&e);
    if (t.views_only) /* said even with --quiet: the dataset is not what a turntable gives */
        fprintf(stderr, "ldir import: %s is for the view-based modes only (sparse, dense, splat, "
                        "mesh; not prep or adaptive): %s\n", out, t.note);
    if (log_level >= LOG_NORMAL) {
        printf("imported %d views on %d circle%s in %.2f s -> %s\n", t.n, t.ncircles,
               t.ncircles == 1 ? "" : "s", now_seconds() - t0, out);
        for (int c = 0; c < t.ncircles; c++)
            printf("  circle %d: radius %.6g, height %.6g, %d views, sparse every %d\n", c,
                   t.circles[c].radius, t.circles[c].height, t.circles[c].dense,
                   t.circles[c].sparse_every);
        printf("  worst: %.3g %% off the circle, %.3g %% off its height, %.3g deg off the axis, "
               "%.3g deg roll, %.3g of a step off its azimuth\n",
               100 * t.worst_radial, 100 * t.worst_height, t.worst_look_deg, t.worst_roll_deg,
               t.worst_spacing);
    }
    turntable_free(&t);
    return EXIT_OK;
}
