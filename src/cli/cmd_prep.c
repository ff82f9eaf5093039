/* cmd_prep.c: `ldir prep DATASET [--params FILE] [--debug DIR] [--threads N] [--cache-mb N]`
 * (prep.h). */
#include <errno.h>
#include <getopt.h>
#ifdef __GLIBC__
#include <malloc.h>
#endif
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "core/interrupt.h"
#include "core/log.h"
#include "prep/params.h"
#include "prep/prep.h"

static void cmd_prep_help(void)
{
    printf("usage: ldir prep DATASET [--params FILE] [--debug DIR] [--threads N] [--cache-mb N]\n"
           "Adaptive sampling (thesis chapter 3): writes DATASET/adaptive/ with patches.bin (the\n"
           "kept patches), lookup.bin (the patch lookup table) and report.json (docs/prep-pipeline.md).\n\n"
           "  --params FILE   prep parameters, one NAME VALUE per line (docs/prep.md); defaults:\n");
    for (int i = 0; i < params_count(); i++)
        printf("      %-24s %g\n", params_name(i), params_default(i));
    printf("  --debug DIR     patch maps per view (PNG) and per band an SVG of contour, arcs, samples\n"
           "  --threads N     read views and run stages 1-3 in N threads (default 1, at most %d);\n"
           "                  the output is the same for every N\n"
           "  --cache-mb N    keep pass 1's views in memory up to N MB for the later passes\n"
           "                  (default %d: re-read them, one view in memory at a time)\n",
           PREP_MAX_THREADS, PREP_CACHE_MB);
    printf("  -h, --help      this text\n");
}

int cmd_prep(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        cmd_prep_help();
        return EXIT_OK;
    }
    enum { OPT_THREADS = 256, OPT_CACHE, OPT_PARAMS, OPT_DEBUG };
    static const struct option longopts[] = {
        {"threads", required_argument, NULL, OPT_THREADS},
        {"cache-mb", required_argument, NULL, OPT_CACHE},
        {"params", required_argument, NULL, OPT_PARAMS},
        {"debug", required_argument, NULL, OPT_DEBUG},
        {NULL, 0, NULL, 0},
    };
    const char *dir = NULL, *params_file = NULL, *debug = NULL;
    prep_opts o = {0};
    optind = 0; /* glibc: full re-initialisation */
    opterr = 0;
    for (int c; (c = getopt_long(argc, argv, ":", longopts, NULL)) != -1;) {
        if (c == OPT_THREADS || c == OPT_CACHE) {
            const int threads = c == OPT_THREADS;
            char *end;
            errno = 0;
            const long v = strtol(optarg, &end, 10);
            const long lo = threads ? 1 : 0, hi = threads ? PREP_MAX_THREADS : PREP_MAX_CACHE_MB;
            if (errno || end == optarg || *end || v < lo || v > hi)
                return cli_usage_error("prep", "--%s wants an integer in %ld..%ld, got '%s'",
                                       threads ? "threads" : "cache-mb", lo, hi, optarg);
            if (threads) o.threads = (int)v;
            else o.cache_mb = v ? (int)v : -1;
        } else if (c == OPT_PARAMS) {
            params_file = optarg;
        } else if (c == OPT_DEBUG) {
            debug = optarg;
        } else {
            return cli_bad_option("prep", c, argv);
        }
    }
    if (argc - optind > 1) return cli_usage_error("prep", "unexpected argument %s", argv[optind + 1]);
    if (optind < argc) dir = argv[optind];
    if (!dir) return cli_usage_error("prep", "missing DATASET");
    ldir_err e = {0};
    prep_params p;
    params_defaults(&p);
    if (params_file && params_load(params_file, &p, &e)) return cli_fail(&e);
    prep_report r;
#ifdef __GLIBC__
    /* Each view allocates and frees a few MB (pixels, normals, labels, OpenImageIO's buffers). In
     * worker threads glibc's per-thread arenas hand that memory back to the kernel after every view
     * and fault it in again. Fixed thresholds keep it in the process (docs/prep-pipeline.md,
     * docs/decisions.md). */
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
#endif
    interrupt_install(); /* SIGINT/SIGTERM: stop between views and stages, remove the temporary folder */
    if (prep_run_ex(dir, &p, debug, &o, &r, &e)) return cli_fail(&e);
    if (interrupt_pending()) {
        /* the signal came after the last checkpoint: the new adaptive/ is in place and whole, but
         * the run was interrupted and its status says so */
        err_set(&e, LDIR_EINTERRUPTED, dir, 0, "interrupted after the new %s/ was put in place (it is complete)",
                PREP_DIR);
        return cli_fail(&e);
    }
    log_info("prep: %d views -> %ld patches (%ld from the coverage pass), store %.2f MB = %.1f%% of "
             "dense, completeness %.3f%% (thesis pipeline %.3f%%), %.2f s -> %s/%s\n",
             r.views, r.final_patches, r.coverage_patches, r.bytes_store / 1e6,
             r.bytes_dense > 0 ? 100.0 * r.bytes_store / r.bytes_dense : 0.0, 100 * r.completeness,
             100 * r.completeness_thesis, r.t_total, dir, PREP_DIR);
    return EXIT_OK;
}
