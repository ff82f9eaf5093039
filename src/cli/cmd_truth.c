/* cmd_truth.c: `ldir truth SCENE PATH -o PATTERN`: ground-truth frames (truth.h). */
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "cli/cli.h"
#include "core/camera.h"
#include "core/frames.h"
#include "core/log.h"
#include "eval/truth.h"

static volatile sig_atomic_t truth_cancel;

static void truth_on_signal(int sig)
{
    (void)sig;
    truth_cancel = 1;
}

static void truth_usage(FILE *f)
{
    fprintf(f,
            "usage: ldir truth SCENE PATH -o PATTERN [options]\n"
            "Render SCENE itself along the camera PATH (channels R, G, B, A, Z).\n\n"
            "  -o, --output PATTERN  frame files: the placeholder (####, @@@@, %%04d) becomes the\n"
            "                        frame number (out/t/f.####.exr); .exr (linear) or .png\n"
            "                        (sRGB, alpha = coverage)\n"
            "      --frames SPEC     only these frames: K, A-B, A-BxS, comma lists\n"
            "      --png-bits 8|16   PNG bits a channel (default 8)\n"
            "      --res WxH         resolution instead of the path's (same horizontal fov)\n"
            "  -h, --help            this text\n");
}

static int truth_ext_ok(const char *pattern)
{
    size_t n = strlen(pattern);
    return (n > 4 && strcasecmp(pattern + n - 4, ".exr") == 0) ||
           (n > 4 && strcasecmp(pattern + n - 4, ".png") == 0);
}

int cmd_truth(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        truth_usage(stdout);
        return EXIT_OK;
    }
    enum { OPT_FRAMES = 256, OPT_RES, OPT_PNG_BITS };
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"frames", required_argument, NULL, OPT_FRAMES},
        {"res", required_argument, NULL, OPT_RES},
        {"png-bits", required_argument, NULL, OPT_PNG_BITS},
        {NULL, 0, NULL, 0},
    };
    truth_opts o = {0};
    frame_list fl = {0};
    const char *out = NULL, *spec = NULL;
    optind = 0;
    opterr = 0;
    for (;;) {
        int c = getopt_long(argc, argv, ":o:", longopts, NULL);
        if (c == -1) break;
        switch (c) {
        case 'o': out = optarg; break;
        case OPT_FRAMES: spec = optarg; break;
        case OPT_RES:
            if (cli_parse_res(optarg, &o.w, &o.h))
                return cli_usage_error("truth", "--res wants WxH in 1..%d, at most %ld pixels, got '%s'",
                                       CAM_MAX_RES, CAM_MAX_PIXELS, optarg);
            break;
        case OPT_PNG_BITS:
            if (strcmp(optarg, "8") != 0 && strcmp(optarg, "16") != 0)
                return cli_usage_error("truth", "--png-bits wants 8 or 16, got '%s'", optarg);
            o.exr.png_bits = atoi(optarg);
            break;
        default: return cli_bad_option("truth", c, argv);
        }
    }
    if (argc - optind != 2)
        return cli_usage_error("truth", argc - optind < 2 ? "missing SCENE or PATH" : "expected SCENE PATH");
    if (!out) return cli_usage_error("truth", "missing -o PATTERN");
    if (!truth_ext_ok(out)) return cli_usage_error("truth", "output '%s' must end in .exr or .png", out);
    if (spec) {
        ldir_err fe = {0};
        if (frames_parse(spec, &fl, &fe)) return cli_usage_error("truth", "--%s", fe.msg);
        o.frames = &fl;
    }
    truth_cancel = 0;
    o.cancel = &truth_cancel;
    struct sigaction sa, old_int, old_term;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = truth_on_signal;
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    ldir_err e = {0};
    long n = 0;
    double t0 = now_seconds();
    int rc = truth_run(argv[optind], argv[optind + 1], out, &o, &n, &e);
    sigaction(SIGINT, &old_int, NULL);
    sigaction(SIGTERM, &old_term, NULL);
    frames_free(&fl);
    if (rc) return cli_fail(&e);
    if (log_level >= LOG_NORMAL)
        printf("truth: %ld frames in %.2f s -> %s\n", n, now_seconds() - t0, out);
    return EXIT_OK;
}
