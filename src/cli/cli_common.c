/* cli_common.c: shared helpers of the subcommands (see cli.h). */
#include <errno.h>
#include <getopt.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "core/camera.h"

int cli_fail(const ldir_err *e)
{
    fprintf(stderr, "ldir: %s\n", e->msg[0] ? e->msg : err_name(e->code));
    return e->code == LDIR_EUSAGE ? EXIT_USAGE : EXIT_FAIL;
}

int cli_usage_error(const char *cmd, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "ldir %s: ", cmd);
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n(see 'ldir %s --help')\n", cmd);
    va_end(ap);
    return EXIT_USAGE;
}

int cli_wants_help(int argc, char **argv)
{
    for (int i = 1; i < argc; i++) {
        if (strcmp(argv[i], "--") == 0) return 0;
        if (strcmp(argv[i], "-h") == 0 || strcmp(argv[i], "--help") == 0) return 1;
    }
    return 0;
}

int cli_parse_rgb(const char *s, float rgb[3])
{
    const char *p = s;
    for (int c = 0; c < 3; c++) {
        char *end;
        errno = 0;
        double v = strtod(p, &end);
        if (end == p || errno || !(v >= 0.0 && v <= 1.0)) return -1;
        if (*end != (c < 2 ? ',' : '\0')) return -1;
        rgb[c] = (float)v;
        p = end + 1;
    }
    return 0;
}

int cli_parse_res(const char *s, int *w, int *h)
{
    char *end;
    errno = 0;
    long lw = strtol(s, &end, 10);
    if (end == s || errno || *end != 'x' || lw < 1 || lw > CAM_MAX_RES) return -1;
    const char *q = end + 1;
    long lh = strtol(q, &end, 10);
    if (end == q || errno || *end || lh < 1 || lh > CAM_MAX_RES) return -1;
    *w = (int)lw;
    *h = (int)lh;
    return 0;
}

int cli_bad_option(const char *cmd, int c, char **argv)
{
    const char *opt = optind > 0 ? argv[optind - 1] : "?";
    if (c == ':') return cli_usage_error(cmd, "%s needs a value", opt);
    return cli_usage_error(cmd, "unknown option '%s'", opt);
}
