/* cmd_sheet.c: `ldir sheet -o SHEET.png TRUTH FRAME...`: a labelled contact sheet of frames
 * beside their truth (bench/bench.h's bench_sheet, the bench report's sheet): each column its
 * name, PSNR and holes over the frame and its hole map under it (red: a hole where the truth has
 * a surface; blue: extra coverage; yellow: the wrong surface). */
#include <getopt.h>
#include <stdio.h>
#include <string.h>

#include "cli/cli.h"
#include "core/log.h"
#include "bench/bench.h"
#include "eval/metrics.h"
#include "image/image.h"

/* Most frames beside the truth. */
#define SHEET_MAX_FRAMES 15
#define SHEET_LABEL 96

static const char sheet_usage_text[] =
    "usage: ldir sheet -o SHEET.png TRUTH [NAME=]FRAME...\n"
    "\n"
    "A labelled contact sheet: the truth frame, then every FRAME (at most 15), each over its hole\n"
    "map (red: the truth has a surface and the frame none; blue: the frame covers what the truth\n"
    "leaves empty; yellow: the wrong surface; grey: right). Each column is labelled with NAME\n"
    "(default: the file name), its PSNR over the truth-covered pixels and its holes, as ldir eval\n"
    "computes them. Frames need R, G, B and A (EXR, or PNG with alpha) and the truth's size.\n"
    "\n"
    "  -o, --output FILE   the sheet (.png or .exr; '-': PNG on the standard output)\n"
    "  -h, --help          this text\n";

int cmd_sheet(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        fputs(sheet_usage_text, stdout);
        return EXIT_OK;
    }
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {NULL, 0, NULL, 0},
    };
    const char *out = NULL;
    optind = 0; /* glibc: full re-initialisation */
    opterr = 0;
    for (int c; (c = getopt_long(argc, argv, ":o:", longopts, NULL)) != -1;) {
        if (c == 'o') out = optarg;
        else return cli_bad_option("sheet", c, argv);
    }
    if (!out) return cli_usage_error("sheet", "missing -o SHEET.png");
    const int n = argc - optind - 1;
    if (n < 1) return cli_usage_error("sheet", "needs TRUTH and at least one FRAME");
    if (n > SHEET_MAX_FRAMES) return cli_usage_error("sheet", "at most %d frames beside the truth", SHEET_MAX_FRAMES);

    img im[SHEET_MAX_FRAMES + 1];
    const img *cols[SHEET_MAX_FRAMES + 1];
    char labels[SHEET_MAX_FRAMES + 1][SHEET_LABEL];
    const char *lab[SHEET_MAX_FRAMES + 1];
    memset(im, 0, sizeof im);
    ldir_err e = {0};
    int rc = 0, nread = 0;
    for (int k = 0; k <= n && !rc; k++) {
        const char *arg = argv[optind + k], *eq = k ? strchr(arg, '=') : NULL;
        const char *file = eq ? eq + 1 : arg;
        if ((rc = img_read_linear(file, &im[k], 0, &e))) break;
        nread++;
        cols[k] = &im[k];
        lab[k] = labels[k];
        const char *slash = strrchr(file, '/');
        const int namelen = eq ? (int)(eq - arg) : (int)strlen(slash ? slash + 1 : file);
        const char *name = eq ? arg : slash ? slash + 1 : file;
        if (k == 0) {
            snprintf(labels[k], SHEET_LABEL, "truth\n%dx%d", im[k].w, im[k].h);
            continue;
        }
        metrics m;
        ldir_err sub = {0};
        if ((rc = metrics_frame(&im[k], &im[0], &m, &sub))) {
            err_set(&e, rc, file, 0, "%s", sub.msg);
            break;
        }
        snprintf(labels[k], SHEET_LABEL, "%.*s\nPSNR %.2f dB\nholes %.2f %%", namelen > 40 ? 40 : namelen, name,
                 m.psnr_covered, 100 * m.holes);
    }
    img sheet = {0};
    if (!rc && !(rc = bench_sheet(cols, lab, n + 1, &sheet, &e))) rc = img_write(out, &sheet, NULL, &e);
    img_free(&sheet);
    for (int k = 0; k < nread; k++) img_free(&im[k]);
    if (rc) return cli_fail(&e);
    log_info("sheet: truth and %d frame%s -> %s", n, n == 1 ? "" : "s", out);
    return EXIT_OK;
}
