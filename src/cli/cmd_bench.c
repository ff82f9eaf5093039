/* cmd_bench.c: `ldir bench SCENE PATH -o DIR [--quick]`: what accuracy costs in time
 * (src/bench/bench.h, docs/bench.md). */
#include <getopt.h>
#include <stdio.h>

#include "cli/cli.h"
#include "core/log.h"
#include "bench/bench.h"

static const char bench_usage_text[] =
    "usage: ldir bench SCENE PATH -o DIR [--quick]\n"
    "\n"
    "Captures SCENE, preps it, renders the ground truth and every render mode (adaptive, sparse,\n"
    "splat, dense, mesh; a mode not available is reported n/a) along PATH, evaluates them, sweeps\n"
    "sparse spacing, reference window, dense count and prep parameters, times capture, prep and\n"
    "render against resolution and view count, times the bare warp loop (M samples/s), times\n"
    "prep and render on 1 thread against 2 (speed-up, identical outputs), checks the speed\n"
    "targets (frame rates by mean and by median frame time), and writes DIR/report.md with its\n"
    "plots (DIR/plots/*.svg) and a labelled contact sheet (DIR/img/*.png). Working data goes to\n"
    "DIR/data/.\n"
    "\n"
    "  -o, --output DIR  where the report goes (created; an earlier report there is replaced)\n"
    "      --quick       few frames, small resolutions, few sweep points (tests)\n"
    "  -h, --help        this text\n"
    "\n"
    "Exit status: 0 ok, 1 a stage failed (message names the file), 2 usage error. docs/bench.md.\n";

int cmd_bench(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        fputs(bench_usage_text, stdout);
        return EXIT_OK;
    }
    static const struct option longopts[] = {
        {"output", required_argument, NULL, 'o'},
        {"quick", no_argument, NULL, 'Q'},
        {NULL, 0, NULL, 0},
    };
    bench_opts o = {0};
    optind = 0; /* glibc: full re-initialisation */
    opterr = 0;
    for (int c; (c = getopt_long(argc, argv, ":o:", longopts, NULL)) != -1;) {
        if (c == 'o') o.out = optarg;
        else if (c == 'Q') o.quick = 1;
        else return cli_bad_option("bench", c, argv);
    }
    if (argc - optind < 2) return cli_usage_error("bench", "needs SCENE and PATH");
    if (argc - optind > 2) return cli_usage_error("bench", "too many arguments ('%s')", argv[optind + 2]);
    if (!o.out) return cli_usage_error("bench", "missing -o DIR");
    const char *pos[2] = {argv[optind], argv[optind + 1]};
    o.scene = pos[0];
    o.path = pos[1];
    ldir_err e = {0};
    bench_results *r = NULL;
    if (bench_run(&o, &r, &e)) return cli_fail(&e);
    int modes = 0;
    for (int m = 0; m < BENCH_NMODES; m++) modes += r->mode[m].run.ok;
    log_info("bench: %d of %d modes measured in %.1f s -> %s/report.md", modes, BENCH_NMODES,
             r->t_total, o.out);
    bench_results_free(r);
    return EXIT_OK;
}
