/* cmd_capture.c: `ldir capture SCENE -o DATASET`: the virtual range scanner (capture.h). */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "capture/capture.h"
#include "cli/cli.h"
#include "core/interrupt.h"
#include "core/log.h"

static void capture_usage(FILE *f)
{
    fprintf(f,
            "usage: ldir capture SCENE -o DATASET [options]\n"
            "Scan every view of every rig circle of SCENE into DATASET/ (views.txt, scene.scene,\n"
            "dense/NNNN.exr; docs/dataset-format.md).\n\n"
            "  -o, --output DATASET      dataset folder to create\n"
            "      --export-rangemap DIR also write the thesis's NNNN.ppm + NNNN.txt and poses.txt\n"
            "      --analytic-normals    also store N.X, N.Y, N.Z (test-only)\n"
            "      --half                store R, G, B, A as 16-bit half floats\n"
            "      --compression KIND    EXR compression: zip (default), none, piz\n"
            "      --force               replace an existing DATASET\n"
            "  -h, --help                this text\n");
}

int cmd_capture(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        capture_usage(stdout);
        return EXIT_OK;
    }
    enum { OPT_EXPORT = 256, OPT_NORMALS, OPT_HALF, OPT_COMP, OPT_FORCE };
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"export-rangemap", required_argument, NULL, OPT_EXPORT},
        {"analytic-normals", no_argument, NULL, OPT_NORMALS},
        {"half", no_argument, NULL, OPT_HALF},
        {"compression", required_argument, NULL, OPT_COMP},
        {"force", no_argument, NULL, OPT_FORCE},
        {NULL, 0, NULL, 0},
    };
    capture_opts o = {0};
    const char *out = NULL;
    optind = 0; /* glibc: full re-initialisation */
    opterr = 0;
    for (;;) {
        int c = getopt_long(argc, argv, ":o:", longopts, NULL);
        if (c == -1) break;
        switch (c) {
        case 'o': out = optarg; break;
        case OPT_EXPORT: o.export_rangemap = optarg; break;
        case OPT_NORMALS: o.analytic_normals = 1; break;
        case OPT_HALF: o.exr.half_color = 1; break;
        case OPT_COMP:
            if (strcmp(optarg, "zip") == 0) o.exr.compression = 0;
            else if (strcmp(optarg, "none") == 0) o.exr.compression = 1;
            else if (strcmp(optarg, "piz") == 0) o.exr.compression = 2;
            else return cli_usage_error("capture", "unknown compression '%s' (zip, none, piz)", optarg);
            break;
        case OPT_FORCE: o.force = 1; break;
        default: return cli_bad_option("capture", c, argv);
        }
    }
    if (optind != argc - 1)
        return cli_usage_error("capture", optind >= argc ? "missing SCENE" : "expected one SCENE");
    if (!out) return cli_usage_error("capture", "missing -o DATASET");
    /* SIGINT/SIGTERM: capture_run stops between two views and removes its temporary folder */
    interrupt_install();
    capture_stats st;
    ldir_err e = {0};
    int rc = capture_run(argv[optind], out, &o, &st, &e);
    if (!rc && interrupt_pending()) /* after the commit point: the dataset is whole, the run was not */
        rc = err_set(&e, LDIR_EINTERRUPTED, out, 0, "interrupted after the dataset was put in place "
                     "(it is complete)");
    if (rc) return cli_fail(&e);
    log_verbose("capture: render %.2f s, effects %.2f s, write %.2f s", st.t_render, st.t_effects,
                st.t_write);
    if (log_level >= LOG_NORMAL)
        printf("captured %d views (%d sparse) in %.2f s: dense %.1f MB, sparse %.1f MB -> %s\n",
               st.nviews, st.nsparse, st.seconds, (double)st.bytes_dense / 1e6,
               (double)st.bytes_sparse / 1e6, out);
    return EXIT_OK;
}
