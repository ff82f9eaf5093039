/* cmd_eval.c: `ldir eval RENDER_PATTERN TRUTH_PATTERN [--frames A-B] [--json FILE]
 * [--dataset DATASET]`: rendered frames against the ground truth (src/eval/eval.h, docs/eval.md). */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "core/fsutil.h"
#include "core/log.h"
#include "eval/eval.h"

static const char eval_usage_text[] =
    "usage: ldir eval RENDER_PATTERN TRUTH_PATTERN [--frames A-B] [--json FILE] [--dataset DIR]\n"
    "\n"
    "Compares rendered frames with the ground truth, frame by frame: PSNR over the pixels the\n"
    "truth covers and over the whole frame, SSIM, holes, wrong-surface and extra-coverage\n"
    "fractions, non-finite pixels. Wrong surface: |Z - Z_truth| > 2% of Z_truth (wrong);\n"
    "wrong_surface_tight (wrong_t): > 0.5%, which also counts the back side of a thin part.\n"
    "Patterns: a run of '#' is the zero-padded frame number.\n"
    "\n"
    "  --frames A-B    only frames A..B (or one frame A); each must exist in both sequences\n"
    "                  (default: every frame of RENDER_PATTERN on disk, each needing its truth)\n"
    "  --json FILE     also write the report as JSON (atomic); undefined or infinite values are\n"
    "                  null, identical frames are flagged with \"identical_*\": true; FILE - writes\n"
    "                  the JSON to stdout in place of the table\n"
    "  --dataset DIR   data completeness: share of truth-visible surface voxels present in the\n"
    "                  dataset's dense, sparse and adaptive samples (needs truth EXRs with P.*)\n"
    "\n"
    "Frames: EXR with channels R, G, B, A, Z, or PNG (R, G, B[, A]; no Z: wrong_surface* null).\n"
    "Exit status: 0 ok, 1 bad or missing files, 2 usage error. See docs/eval.md.\n";

/* "A-B" or "A", non-negative decimal frame numbers. */
static int eval_parse_frames(const char *s, long *a, long *b)
{
    char *end;
    errno = 0;
    if (*s < '0' || *s > '9') return -1;
    *a = strtol(s, &end, 10);
    if (errno) return -1;
    if (*end == '\0') {
        *b = *a;
        return 0;
    }
    if (*end != '-' || end[1] < '0' || end[1] > '9') return -1;
    *b = strtol(end + 1, &end, 10);
    if (errno || *end != '\0' || *b < *a) return -1;
    return 0;
}

int cmd_eval(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        fputs(eval_usage_text, stdout);
        return EXIT_OK;
    }
    eval_opts o = {0};
    const char *json = NULL, *pos[2] = {NULL, NULL};
    int npos = 0, opts_done = 0;
    for (int i = 1; i < argc; i++) {
        const char *a = argv[i];
        if (!opts_done && strcmp(a, "--") == 0) {
            opts_done = 1;
        } else if (!opts_done && (strcmp(a, "--frames") == 0 || strcmp(a, "--json") == 0 ||
                                  strcmp(a, "--dataset") == 0)) {
            if (i + 1 >= argc) return cli_usage_error("eval", "%s needs a value", a);
            const char *v = argv[++i];
            if (strcmp(a, "--frames") == 0) {
                if (eval_parse_frames(v, &o.first, &o.last))
                    return cli_usage_error("eval", "--frames wants A-B or A (frame numbers), not '%s'", v);
                o.range = 1;
            } else if (strcmp(a, "--json") == 0) {
                json = v;
            } else {
                o.dataset = v;
            }
        } else if (!opts_done && a[0] == '-' && a[1] != '\0') {
            return cli_usage_error("eval", "unknown option '%s'", a);
        } else {
            if (npos == 2) return cli_usage_error("eval", "too many arguments ('%s')", a);
            pos[npos++] = a;
        }
    }
    if (npos != 2) return cli_usage_error("eval", "needs RENDER_PATTERN and TRUTH_PATTERN");
    o.render = pos[0];
    o.truth = pos[1];

    eval_report r;
    ldir_err e = {0};
    const int json_stdout = json && strcmp(json, "-") == 0;
    if (json && !json_stdout && fs_check_writable(json, &e)) return cli_fail(&e); /* before any work */
    if (eval_run(&o, &r, &e)) return cli_fail(&e);
    log_info("eval: %ld frame%s compared", r.nframes, r.nframes == 1 ? "" : "s");
    int rc = EXIT_OK;
    if (json_stdout) {
        if (eval_write_json_stream(stdout, &r, &e)) rc = cli_fail(&e);
    } else if (eval_write_table(stdout, &r) || fflush(stdout)) {
        fprintf(stderr, "ldir eval: cannot write the table to stdout\n");
        rc = EXIT_FAIL;
    }
    if (rc == EXIT_OK && json && !json_stdout && eval_write_json(json, &r, &e)) rc = cli_fail(&e);
    eval_report_free(&r);
    return rc;
}
