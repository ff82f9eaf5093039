/* cli_common.c: shared helpers of the subcommands (see cli.h). */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "cli/cli.h"
#include "core/camera.h"
#include "core/lex.h"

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

int cli_parse_res(const char *s, int *w, int *h)
{
    char buf[64];
    long lw, lh;
    if (strlen(s) >= sizeof buf) return -1;
    strcpy(buf, s);
    char *x = strchr(buf, 'x');
    if (!x) return -1;
    *x = 0;
    if (parse_long(buf, &lw) || parse_long(x + 1, &lh) || lw < 1 || lh < 1 || lw > CAM_MAX_RES ||
        lh > CAM_MAX_RES)
        return -1;
    *w = (int)lw;
    *h = (int)lh;
    return 0;
}
