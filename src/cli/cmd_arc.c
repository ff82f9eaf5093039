/* cmd_arc.c: `ldir arc`: the sampling arcs of one edge (thesis 3.3.3, appendix A; src/prep/arc.h).
 * Exit 0 with the arcs (a degenerate edge: empty arcs, diagnostic on stderr, still 0, because "this
 * edge has no arc" is an answer prep also accepts), 2 for usage errors. */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "core/lex.h"
#include "prep/arc.h"

static void arc_cli_help(FILE *f)
{
    fprintf(f,
            "usage: ldir arc --radius R --focal F --edge s1,t1,s2,t2 [--json] [--method robust|closed|brute]\n"
            "\n"
            "Sampling arcs of the edge (s1,t1)-(s2,t2) on the circle of radius R centred at the origin\n"
            "(thesis 3.3.3, appendix A). Side +1 is the side of the edge's left normal (-(t2-t1), s2-s1).\n"
            "Each arc runs counter-clockwise from `from` to `to`; angles are atan2(t, s) in degrees.\n"
            "  --method robust  bracketing + bisection of the definition (default, what prep uses)\n"
            "           closed  closed-form quartic (falls back to robust where ill-conditioned)\n"
            "           brute   brute-force scan of 1e6 circle points, then bisection\n"
            "  --json           {\"arcs\":[{\"side\":1,\"from\":[s,t],\"to\":[s,t],\"from_deg\":A,\"to_deg\":B,...},...]}\n"
            "A degenerate edge (zero length, an end point on or outside the circle) prints a diagnostic on\n"
            "stderr and empty arcs, and exits 0. Usage errors exit 2.\n");
}

/* "s1,t1,s2,t2": four finite numbers. */
static int arc_cli_parse_edge(const char *text, double v[4])
{
    char buf[512];
    if (strlen(text) >= sizeof buf) return -1;
    strcpy(buf, text);
    char *p = buf;
    for (int i = 0; i < 4; i++) {
        char *comma = strchr(p, ',');
        if (i < 3) {
            if (!comma) return -1;
            *comma = '\0';
        } else if (comma) {
            return -1;
        }
        if (parse_double(p, &v[i])) return -1;
        p = comma ? comma + 1 : p;
    }
    return 0;
}

int cmd_arc(int argc, char **argv)
{
    if (cli_wants_help(argc, argv)) {
        arc_cli_help(stdout);
        return EXIT_OK;
    }
    double R = 0, f = 0, edge[4] = {0};
    int have_r = 0, have_f = 0, have_edge = 0, json = 0, method = ARC_ROBUST;
    enum { OPT_JSON = 256, OPT_RADIUS, OPT_FOCAL, OPT_EDGE, OPT_METHOD };
    static const struct option longopts[] = {
        {"json", no_argument, NULL, OPT_JSON},
        {"radius", required_argument, NULL, OPT_RADIUS},
        {"focal", required_argument, NULL, OPT_FOCAL},
        {"edge", required_argument, NULL, OPT_EDGE},
        {"method", required_argument, NULL, OPT_METHOD},
        {NULL, 0, NULL, 0},
    };
    optind = 0; /* glibc: full re-initialisation */
    opterr = 0;
    for (int c; (c = getopt_long(argc, argv, ":", longopts, NULL)) != -1;) {
        const char *v = optarg;
        switch (c) {
        case OPT_JSON: json = 1; break;
        case OPT_RADIUS:
            if (parse_double(v, &R) || !(R > 0))
                return cli_usage_error("arc", "--radius must be a finite number > 0, got '%s'", v);
            have_r = 1;
            break;
        case OPT_FOCAL:
            if (parse_double(v, &f) || !(f > 0))
                return cli_usage_error("arc", "--focal must be a finite number > 0, got '%s'", v);
            have_f = 1;
            break;
        case OPT_EDGE:
            if (arc_cli_parse_edge(v, edge))
                return cli_usage_error("arc", "--edge wants four finite numbers s1,t1,s2,t2, got '%s'", v);
            have_edge = 1;
            break;
        case OPT_METHOD:
            if (strcmp(v, "robust") == 0) method = ARC_ROBUST;
            else if (strcmp(v, "closed") == 0) method = ARC_CLOSED;
            else if (strcmp(v, "brute") == 0) method = ARC_BRUTE;
            else return cli_usage_error("arc", "--method must be robust, closed or brute, got '%s'", v);
            break;
        default: return cli_bad_option("arc", c, argv);
        }
    }
    if (optind < argc) return cli_usage_error("arc", "unknown argument '%s'", argv[optind]);
    if (!have_r) return cli_usage_error("arc", "missing --radius");
    if (!have_f) return cli_usage_error("arc", "missing --focal");
    if (!have_edge) return cli_usage_error("arc", "missing --edge");

    arc_result r;
    ldir_err e = {0};
    if (arc_solve_method(R, f, edge[0], edge[1], edge[2], edge[3], method, 0, &r, &e)) {
        if (e.code != LDIR_EDEGENERATE) return cli_fail(&e); /* not reachable after the checks */
        fprintf(stderr, "ldir: %s (no sampling arc)\n", e.msg);
    }
    if (json) {
        printf("{\"arcs\":[");
        int first = 1;
        for (int k = 0; k < 2; k++) {
            const arc_side *s = &r.side[k];
            if (s->empty) continue;
            printf("%s{\"side\":%d,\"from\":[%.15g,%.15g],\"to\":[%.15g,%.15g],\"from_deg\":%.15g,"
                   "\"to_deg\":%.15g,\"extent_deg\":%.15g,\"prime\":[%.15g,%.15g],\"z0\":%.15g,"
                   "\"method\":\"%s\",\"ill_conditioned\":%s}",
                   first ? "" : ",", s->side, s->from[0], s->from[1], s->to[0], s->to[1], s->from_deg,
                   s->to_deg, s->extent_deg, s->prime[0], s->prime[1], s->z0,
                   arc_method_name(s->method), s->ill_conditioned ? "true" : "false");
            first = 0;
        }
        printf("]}\n");
    } else {
        printf("%-5s %-24s %-24s %11s %11s %11s %s\n", "side", "from (s,t)", "to (s,t)", "from_deg",
               "to_deg", "extent_deg", "method");
        for (int k = 0; k < 2; k++) {
            const arc_side *s = &r.side[k];
            if (s->empty) {
                printf("%+-5d (empty)\n", s->side);
                continue;
            }
            char a[64], b[64];
            snprintf(a, sizeof a, "(%.6f, %.6f)", s->from[0], s->from[1]);
            snprintf(b, sizeof b, "(%.6f, %.6f)", s->to[0], s->to[1]);
            printf("%+-5d %-24s %-24s %11.6f %11.6f %11.6f %s%s\n", s->side, a, b, s->from_deg,
                   s->to_deg, s->extent_deg, arc_method_name(s->method),
                   s->ill_conditioned ? " (closed form ill-conditioned)" : "");
        }
    }
    return EXIT_OK;
}
