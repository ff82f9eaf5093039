/* cli.h: the subcommands of `ldir`. Each gets argv with argv[0] = its own name and returns the
 * process exit status: 0 success, 1 bad input or runtime failure (message on stderr naming
 * FILE[:LINE]), 2 usage error. Global flags (-q/--quiet, -v/--verbose) are removed before the
 * call; `ldir --version` and `ldir COMMAND --version` never reach a command. */
#ifndef LDIR_CLI_H
#define LDIR_CLI_H

#include "core/err.h"

/* ldir's own version (ldir --version also names its libraries'). */
#define LDIR_VERSION "0.18.0"

#define EXIT_OK 0
#define EXIT_FAIL 1
#define EXIT_USAGE 2

int cmd_capture(int argc, char **argv);
int cmd_truth(int argc, char **argv);
int cmd_import(int argc, char **argv);
int cmd_arc(int argc, char **argv);
int cmd_prep(int argc, char **argv);
int cmd_render(int argc, char **argv);
int cmd_eval(int argc, char **argv);
int cmd_path(int argc, char **argv);
int cmd_bench(int argc, char **argv);
int cmd_sheet(int argc, char **argv);

/* Print "ldir: MSG" for an error and return EXIT_FAIL (or EXIT_USAGE for LDIR_EUSAGE). */
int cli_fail(const ldir_err *e);
/* Print "ldir CMD: MSG" and a hint, return EXIT_USAGE. */
int cli_usage_error(const char *cmd, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* "WxH" with both in 1..CAM_MAX_RES (plain decimals): 0 and *w, *h, or -1. */
int cli_parse_res(const char *s, int *w, int *h);
/* 1 if argv has -h or --help (checked before any parsing). */
int cli_wants_help(int argc, char **argv);
/* The usage error for what getopt_long returned as c (':' a missing value, else an unknown
 * option), naming argv[optind - 1]. Commands parse with optind = 0, opterr = 0 and a leading ':'
 * in the short options. */
int cli_bad_option(const char *cmd, int c, char **argv);
/* "R,G,B", each a decimal in [0, 1]; 0 or -1. */
int cli_parse_rgb(const char *s, float rgb[3]);
/* "WxH", each 1..CAM_MAX_RES; 0 or -1. */
int cli_parse_res(const char *s, int *w, int *h);

#endif
