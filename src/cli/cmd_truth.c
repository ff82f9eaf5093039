/* cmd_truth.c: `ldir truth SCENE PATH -o PATTERN`: ground-truth frames (truth.h). */
#include <getopt.h>
#include <signal.h>
#include <stdio.h>
#include <string.h>
#include <strings.h>

#include "cli/cli.h"
#include "core/camera.h"
#include "core/lex.h"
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
            "  -o, --output PATTERN  frame files: a run of '#' becomes the zero-padded frame\n"
            "                        number (out/t/f.####.exr); .exr or .png\n"
            "      --frames A-B      only frames A to B (inclusive; 'A' alone: one frame)\n"
            "      --res WxH         resolution instead of the path's (same horizontal fov)\n"
            "  -h, --help            this text\n");
}

/* "A-B" or "A" */
static int truth_parse_frames(const char *s, long *a, long *b)
{
    char buf[64];
    if (strlen(s) >= sizeof buf) return -1;
    strcpy(buf, s);
    char *dash = strchr(buf, '-');
    if (dash == buf) return -1;
    if (dash) *dash = 0;
    if (parse_long(buf, a) || *a < 0) return -1;
    if (!dash) {
        *b = *a;
        return 0;
    }
    return parse_long(dash + 1, b) || *b < *a ? -1 : 0;
}

static int truth_parse_res(const char *s, int *w, int *h)
{
    char buf[64];
    long lw, lh;
    if (strlen(s) >= sizeof buf) return -1;
    strcpy(buf, s);
    char *x = strchr(buf, 'x');
    if (!x) return -1;
    *x = 0;
    if (parse_long(buf, &lw) || parse_long(x + 1, &lh) || lw < 1 || lh < 1 || lw > CAM_MAX_RES ||
        lh > CAM_MAX_RES || !CAM_PIXELS_OK(lw, lh))
        return -1;
    *w = (int)lw;
    *h = (int)lh;
    return 0;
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
    enum { OPT_FRAMES = 256, OPT_RES };
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"frames", required_argument, NULL, OPT_FRAMES},
        {"res", required_argument, NULL, OPT_RES},
        {NULL, 0, NULL, 0},
    };
    truth_opts o = {0};
    const char *out = NULL;
    optind = 0;
    opterr = 0;
    for (;;) {
        int c = getopt_long(argc, argv, ":o:", longopts, NULL);
        if (c == -1) break;
        switch (c) {
        case 'o': out = optarg; break;
        case OPT_FRAMES:
            if (truth_parse_frames(optarg, &o.first, &o.last))
                return cli_usage_error("truth", "--frames wants A-B with 0 <= A <= B, got '%s'", optarg);
            o.has_range = 1;
            break;
        case OPT_RES:
            if (truth_parse_res(optarg, &o.w, &o.h))
                return cli_usage_error("truth", "--res wants WxH in 1..%d, at most %ld pixels, got '%s'",
                                       CAM_MAX_RES, CAM_MAX_PIXELS, optarg);
            break;
        case ':': return cli_usage_error("truth", "%s needs a value", argv[optind - 1]);
        default: return cli_usage_error("truth", "unknown option '%s'", argv[optind - 1]);
        }
    }
    if (argc - optind != 2)
        return cli_usage_error("truth", argc - optind < 2 ? "missing SCENE or PATH" : "expected SCENE PATH");
    if (!out) return cli_usage_error("truth", "missing -o PATTERN");
    if (!truth_ext_ok(out)) return cli_usage_error("truth", "output '%s' must end in .exr or .png", out);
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
    if (rc) return cli_fail(&e);
    if (log_level >= LOG_NORMAL)
        printf("truth: %ld frames in %.2f s -> %s\n", n, now_seconds() - t0, out);
    return EXIT_OK;
}
