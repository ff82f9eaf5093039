/* cmd_eval.c: `ldir eval RENDER_PATTERN TRUTH_PATTERN [--frames A-B] [--json FILE]
 * [--dataset DATASET]`: rendered frames against the ground truth (src/eval/eval.h, docs/eval.md). */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "eval/eval.h"

static const char eval_usage_text[] =
    "usage: ldir eval RENDER_PATTERN TRUTH_PATTERN [--frames SPEC] [--json FILE] [--dataset DIR]\n"
    "\n"
    "Compares rendered frames with the ground truth, frame by frame: PSNR over the pixels the\n"
    "truth covers and over the whole frame, SSIM, holes, wrong-surface and extra-coverage\n"
    "fractions, non-finite pixels. Wrong surface: |Z - Z_truth| > 2% of Z_truth (wrong);\n"
    "wrong_surface_tight (wrong_t): > 0.5%, which also counts the back side of a thin part.\n"
    "Patterns: the placeholder (####, @@@@, %04d; docs/conventions.md) is the frame number.\n"
    "\n"
    "  --frames SPEC   only these frames (K, A-B, A-BxS, comma lists); each must exist in both\n"
    "                  sequences (default: every frame of RENDER_PATTERN on disk, each needing\n"
    "                  its truth)\n"
    "  --json FILE     also write the report as JSON (atomic; '-': standard output, and the\n"
    "                  table goes to stderr); undefined or infinite values are\n"
    "                  null, identical frames are flagged with \"identical_*\": true\n"
    "  --dataset DIR   data completeness: share of truth-visible surface voxels present in the\n"
    "                  dataset's dense, sparse and adaptive samples (needs truth EXRs with P.*)\n"
    "\n"
    "Frames: EXR with channels R, G, B, A, Z, or PNG with R, G, B, A (sRGB, read as linear;\n"
    "a PNG without alpha is refused: its holes are unknown; no Z: wrong_surface* null).\n"
    "Exit status: 0 ok, 1 bad or missing files, 2 usage error. See docs/eval.md.\n";

int cmd_eval(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        fputs(eval_usage_text, stdout);
        return EXIT_OK;
    }
    enum { OPT_FRAMES = 256, OPT_JSON, OPT_DATASET };
    static const struct option longopts[] = {
        {"frames", required_argument, NULL, OPT_FRAMES},
        {"json", required_argument, NULL, OPT_JSON},
        {"dataset", required_argument, NULL, OPT_DATASET},
        {NULL, 0, NULL, 0},
    };
    eval_opts o = {0};
    const char *json = NULL, *spec = NULL;
    optind = 0; /* glibc: full re-initialisation */
    opterr = 0;
    for (;;) {
        int c = getopt_long(argc, argv, ":", longopts, NULL);
        if (c == -1) break;
        switch (c) {
        case OPT_FRAMES: spec = optarg; break;
        case OPT_JSON: json = optarg; break;
        case OPT_DATASET: o.dataset = optarg; break;
        default: return cli_bad_option("eval", c, argv);
        }
    }
    if (argc - optind < 2) return cli_usage_error("eval", "needs RENDER_PATTERN and TRUTH_PATTERN");
    if (argc - optind > 2) return cli_usage_error("eval", "too many arguments ('%s')", argv[optind + 2]);
    o.render = argv[optind];
    o.truth = argv[optind + 1];
    frame_list fl = {0};
    if (spec) {
        ldir_err fe = {0};
        if (frames_parse(spec, &fl, &fe)) return cli_usage_error("eval", "--%s", fe.msg);
        o.frames = &fl;
    }

    eval_report r;
    ldir_err e = {0};
    const int json_stdout = json && strcmp(json, "-") == 0;
    if (json && !json_stdout && fs_check_writable(json, &e)) { /* before any work */
        frames_free(&fl);
        return cli_fail(&e);
    }
    int rc = eval_run(&o, &r, &e);
    frames_free(&fl);
    if (rc) return cli_fail(&e);
    log_info("eval: %ld frame%s compared", r.nframes, r.nframes == 1 ? "" : "s");
    rc = EXIT_OK;
    /* --json -: the JSON is the standard output, the table goes to stderr */
    FILE *table = json_stdout ? stderr : stdout;
    if (eval_write_table(table, &r) || fflush(table)) {
        fprintf(stderr, "ldir eval: cannot write the table\n");
        rc = EXIT_FAIL;
    }
    if (rc == EXIT_OK && json && eval_write_json(json, &r, &e)) rc = cli_fail(&e);
    eval_report_free(&r);
    return rc;
}
