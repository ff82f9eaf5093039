/* cmd_import.c: `ldir import DIR -o DATASET`: real scans in the thesis's PPM + range-map format
 * (rangemap.h) enter the pipeline as a dataset. */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "capture/rangemap.h"
#include "cli/cli.h"
#include "core/log.h"
#include "scene/scene.h"

static void import_usage(FILE *f)
{
    fprintf(f,
            "usage: ldir import DIR -o DATASET [options]\n"
            "Build DATASET from DIR/poses.txt and DIR/NNNN.ppm + DIR/NNNN.txt (thesis 4.3.1;\n"
            "docs/dataset-format.md).\n\n"
            "  -o, --output DATASET  dataset folder to create\n"
            "      --scene FILE      scene file to copy in as DATASET/scene.scene (validated)\n"
            "      --half            store R, G, B, A as 16-bit half floats\n"
            "      --force           replace an existing DATASET\n"
            "  -h, --help            this text\n");
}

int cmd_import(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        import_usage(stdout);
        return EXIT_OK;
    }
    enum { OPT_SCENE = 256, OPT_HALF, OPT_FORCE };
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"scene", required_argument, NULL, OPT_SCENE},
        {"half", no_argument, NULL, OPT_HALF},
        {"force", no_argument, NULL, OPT_FORCE},
        {NULL, 0, NULL, 0},
    };
    rangemap_import_opts o = {0};
    const char *out = NULL;
    optind = 0;
    opterr = 0;
    for (;;) {
        int c = getopt_long(argc, argv, ":o:", longopts, NULL);
        if (c == -1) break;
        switch (c) {
        case 'o': out = optarg; break;
        case OPT_SCENE: o.scene_file = optarg; break;
        case OPT_HALF: o.exr.half_color = 1; break;
        case OPT_FORCE: o.force = 1; break;
        default: return cli_bad_option("import", c, argv);
        }
    }
    if (optind != argc - 1)
        return cli_usage_error("import", optind >= argc ? "missing DIR" : "expected one DIR");
    if (!out) return cli_usage_error("import", "missing -o DATASET");
    ldir_err e = {0};
    double t0 = now_seconds();
    if (o.scene_file) {
        scene s;
        if (scene_load(o.scene_file, &s, &e)) return cli_fail(&e);
        scene_free(&s);
    }
    int n = 0;
    if (rangemap_import(argv[optind], out, &o, &n, &e)) return cli_fail(&e);
    if (log_level >= LOG_NORMAL)
        printf("imported %d views in %.2f s -> %s\n", n, now_seconds() - t0, out);
    return EXIT_OK;
}
