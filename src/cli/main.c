/* main.c: the `ldir` binary: git-style subcommands (src/cli/cmd_*.c). Only main decides exit codes. */
#include <errno.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include <GL/osmesa.h>
#include <assimp/version.h>

#include "cli/cli.h"
#include "core/hugeheap.h"
#include "core/log.h"
#include "image/image.h"

typedef struct command {
    const char *name;
    int (*fn)(int, char **);
    const char *summary;
    int hugeheap; /* 1: the heap on huge pages first (core/hugeheap.h): the timed commands */
} command;

static const command commands[] = {
    {"capture", cmd_capture, "scan a scene with the virtual range scanner into a dataset", 0},
    {"import", cmd_import, "build a dataset from range maps, transforms.json or a COLMAP model", 0},
    {"truth", cmd_truth, "render the scene itself along a camera path (ground truth)", 0},
    {"arc", cmd_arc, "sampling arcs of one edge (thesis 3.3.3, appendix A)", 0},
    {"prep", cmd_prep, "adaptive sampling: patches, arcs, samples, lookup table", 0},
    {"render", cmd_render, "render a camera path from a dataset with LDIs", 1},
    {"path", cmd_path, "write a camera path as transforms.json or a COLMAP model", 0},
    {"eval", cmd_eval, "compare rendered frames with the ground truth", 0},
    {"bench", cmd_bench, "capture, prep, render every mode, evaluate, write a report", 1},
    {"sheet", cmd_sheet, "a labelled contact sheet of frames beside their truth, with hole maps", 0},
};
#define NCOMMANDS (int)(sizeof commands / sizeof commands[0])

static void usage(FILE *f)
{
    fprintf(f, "usage: ldir [-q|--quiet] [-v|--verbose] COMMAND [ARGS]\n"
               "       ldir --version\n\ncommands:\n");
    for (int i = 0; i < NCOMMANDS; i++) fprintf(f, "  %-8s %s\n", commands[i].name, commands[i].summary);
    fprintf(f, "\n'ldir COMMAND --help' describes one command. -q and -v may stand anywhere before a\n"
               "'--' (quiet: errors only; verbose: what each stage does).\n");
}

static void version(void)
{
    char libs[256];
    img_library_versions(libs, sizeof libs);
    printf("ldir %s\n%s, assimp %u.%u.%u, OSMesa API %d.%d.%d\n", LDIR_VERSION, libs, aiGetVersionMajor(),
           aiGetVersionMinor(), aiGetVersionPatch(), OSMESA_MAJOR_VERSION, OSMESA_MINOR_VERSION,
           OSMESA_PATCH_VERSION);
}

/* Like GNU's close_stdout: output to stdout is buffered, so a write that fails (a full disk,
 * /dev/full, a quota) may show only when the stream is closed. Exit 0 would claim the report,
 * the table or the help text reached its reader; they did not, so the status becomes
 * EXIT_FAIL (a failure already reported keeps its own status). A closed stdout that nothing
 * was written to (EBADF, no error flag) is not a failure. */
static int main_close_stdout(int rc)
{
    const int had_error = ferror(stdout) != 0;
    errno = 0;
    const int close_failed = fclose(stdout) != 0;
    const int er = errno;
    if (!had_error && (!close_failed || er == EBADF)) return rc;
    fprintf(stderr, "ldir: cannot write to stdout: %s\n", er ? strerror(er) : "write error");
    return rc == EXIT_OK ? EXIT_FAIL : rc;
}

static int main_run(int argc, char **argv)
{
    /* Global flags may stand anywhere before "--"; strip them so subcommands never see them. */
    int n = 0, dashdash = 0;
    for (int i = 0; i < argc; i++) {
        const char *a = argv[i];
        if (strcmp(a, "--") == 0) dashdash = 1;
        if (i > 0 && !dashdash && (strcmp(a, "--quiet") == 0 || strcmp(a, "-q") == 0)) {
            log_level = LOG_QUIET;
            continue;
        }
        if (i > 0 && !dashdash && (strcmp(a, "--verbose") == 0 || strcmp(a, "-v") == 0)) {
            log_level = LOG_VERBOSE;
            continue;
        }
        argv[n++] = argv[i];
    }
    argc = n;
    argv[argc] = NULL;
    if (argc < 2) {
        usage(stderr);
        return EXIT_USAGE;
    }
    if (strcmp(argv[1], "--help") == 0 || strcmp(argv[1], "-h") == 0 || strcmp(argv[1], "help") == 0) {
        usage(stdout);
        return EXIT_OK;
    }
    if (strcmp(argv[1], "--version") == 0 || (argc > 2 && strcmp(argv[2], "--version") == 0)) {
        version();
        return fflush(stdout) == 0 ? EXIT_OK : EXIT_FAIL;
    }
    for (int i = 0; i < NCOMMANDS; i++) {
        if (strcmp(argv[1], commands[i].name) != 0) continue;
        if (commands[i].hugeheap) {
            const char *why = NULL;
            size_t adv = hugeheap_reserve(HUGEHEAP_DEFAULT_BYTES, &why);
            if (adv) log_verbose("heap: %zu MiB advised for transparent huge pages", adv >> 20);
            else log_verbose("heap: no huge pages (%s)", why ? why : "?");
        }
        return commands[i].fn(argc - 1, argv + 1);
    }
    fprintf(stderr, "ldir: unknown command '%s'\n", argv[1]);
    usage(stderr);
    return EXIT_USAGE;
}

int main(int argc, char **argv)
{
    return main_close_stdout(main_run(argc, argv));
}
