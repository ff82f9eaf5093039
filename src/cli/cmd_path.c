/* cmd_path.c: `ldir path PATH --to transforms|colmap -o DIR`: a .path's cameras written in
 * other tools' formats (transforms.h, colmap.h), so the same walk can be rendered in Blender or
 * opened in COLMAP; with --dataset, in the coordinates of the source it was imported from. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "capture/colmap.h"
#include "data/dataset.h"
#include "capture/transforms.h"
#include "cli/cli.h"
#include "core/alloc.h"
#include "core/log.h"
#include "scene/path.h"

static void path_usage(FILE *f)
{
    fprintf(f,
            "usage: ldir path PATH --to transforms|colmap -o DIR [options]\n"
            "Write the cameras of a .path file for other tools (docs/import.md):\n"
            "  transforms  DIR/transforms.json (OpenGL camera axes; Blender, NeRF tools)\n"
            "  colmap      DIR/cameras.txt, images.txt, points3D.txt (COLMAP's text model)\n\n"
            "  -o, --output DIR   folder to write into (made if missing)\n"
            "      --to FORMAT    transforms or colmap\n"
            "      --dataset DS   cameras in the world of the source DS was imported from\n"
            "                     (its views.txt 'source' transform undone)\n"
            "      --res WxH      resolution (default: the path's)\n"
            "  -h, --help         this text\n");
}

int cmd_path(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        path_usage(stdout);
        return EXIT_OK;
    }
    enum { OPT_TO = 256, OPT_DATASET, OPT_RES };
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"to", required_argument, NULL, OPT_TO},
        {"dataset", required_argument, NULL, OPT_DATASET},
        {"res", required_argument, NULL, OPT_RES},
        {NULL, 0, NULL, 0},
    };
    const char *out = NULL, *dsdir = NULL;
    int to = -1, w = 0, h = 0;
    optind = 0;
    opterr = 0;
    for (;;) {
        int c = getopt_long(argc, argv, ":o:", longopts, NULL);
        if (c == -1) break;
        switch (c) {
        case 'o': out = optarg; break;
        case OPT_TO:
            if (!strcmp(optarg, "transforms")) to = 0;
            else if (!strcmp(optarg, "colmap")) to = 1;
            else return cli_usage_error("path", "--to must be transforms or colmap, got '%s'", optarg);
            break;
        case OPT_DATASET: dsdir = optarg; break;
        case OPT_RES:
            if (cli_parse_res(optarg, &w, &h))
                return cli_usage_error("path", "--res wants WxH in 1..%d, got '%s'", CAM_MAX_RES, optarg);
            break;
        case ':': return cli_usage_error("path", "%s needs a value", argv[optind - 1]);
        default: return cli_usage_error("path", "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (optind != argc - 1)
        return cli_usage_error("path", optind >= argc ? "missing PATH" : "expected one PATH");
    if (to < 0) return cli_usage_error("path", "missing --to transforms|colmap");
    if (!out) return cli_usage_error("path", "missing -o DIR");
    ldir_err e = {0};
    m4 src_to_ldir = m4_identity();
    if (dsdir) {
        dataset ds;
        if (dataset_open(dsdir, &ds, &e)) return cli_fail(&e);
        if (ds.has_source) src_to_ldir = ds.source;
        dataset_close(&ds);
    }
    campath p;
    if (path_load(argv[optind], &p, &e)) return cli_fail(&e);
    cam *cams = ldir_calloc((size_t)p.nframes, sizeof *cams);
    int rc = cams ? 0 : err_set(&e, LDIR_ENOMEM, argv[optind], 0, "out of memory for %ld cameras", p.nframes);
    for (long k = 0; k < p.nframes && !rc; k++) {
        rc = path_camera(&p, k, w, h, &cams[k], &e);
        /* p_ldir = source p_src, so the source-world camera is w2c * source */
        if (!rc) cam_set_pose(&cams[k], m4_mul(cams[k].w2c, src_to_ldir));
    }
    if (!rc) rc = to ? colmap_write_cams(out, cams, p.nframes, &e) : transforms_write_cams(out, cams, p.nframes, &e);
    if (!rc && log_level >= LOG_NORMAL)
        printf("wrote %ld cameras -> %s/%s\n", p.nframes, out, to ? "images.txt" : "transforms.json");
    ldir_free(cams);
    path_free(&p);
    return rc ? cli_fail(&e) : EXIT_OK;
}
