/* bench_plots.c: the report's SVG plots (the .svg files in DIR/plots) from the results (bench_svg.c draws
 * them). */
#include "bench/bench_int.h"

#include <math.h>
#include <stdio.h>
#include <string.h>


/* ---- plots ---- */

int bench_plots(bench_ctx *c, ldir_err *e)
{
    bench_results *r = c->r;
    char p[BENCH_PATH_MAX * 2];
    int rc = 0;
    for (int which = 0; which < 2 && !rc; which++) {
        bench_plot pl;
        memset(&pl, 0, sizeof pl);
        snprintf(pl.title, sizeof pl.title, "%s against time per frame (%dx%d, %ld frames; modes: dot median, line to mean)",
                 which ? "Holes" : "PSNR", r->w, r->h, r->frames);
        snprintf(pl.xlabel, sizeof pl.xlabel, "ms per frame (median; modes also mean)");
        snprintf(pl.ylabel, sizeof pl.ylabel, which ? "holes (%% of truth-covered)" : "PSNR covered (dB)");
        pl.logx = 1;
        /* a series per mode (its colour in every plot): the median frame time, joined to the mean */
        for (int m = 0; m < BENCH_NMODES; m++) {
            const bench_run_result *q = &r->mode[m].run;
            const double y = !q->ok ? NAN : which ? 100 * q->holes : q->psnr;
            bench_plot_add(&pl, m, r->mode[m].name, q->ok ? q->ms_median : NAN, y, r->mode[m].name);
            bench_plot_add(&pl, m, r->mode[m].name, q->ok ? q->ms_mean : NAN, y, NULL);
        }
        for (int s = 0; s < r->nsweeps; s++)
            for (int i = 0; i < r->sweep[s].n; i++) {
                const bench_point *pt = &r->sweep[s].p[i];
                if (pt->run.ok)
                    bench_plot_add(&pl, BENCH_NMODES + s, r->sweep[s].name, pt->run.ms_median,
                                   which ? 100 * pt->run.holes : pt->run.psnr, pt->label);
                else
                    bench_plot_add(&pl, BENCH_NMODES + s, r->sweep[s].name, NAN, NAN, pt->label);
            }
        if ((rc = bench_pathf(p, sizeof p, e, "%s/plots/%s.svg", r->out, which ? "accuracy_holes" : "accuracy_psnr")))
            break;
        rc = bench_svg_write(p, &pl, e);
    }
    if (!rc) { /* PSNR against the angle to the nearest reference (issue 20) */
        bench_plot pl;
        memset(&pl, 0, sizeof pl);
        snprintf(pl.title, sizeof pl.title, "PSNR against the angle to the nearest reference view (%dx%d)", r->w, r->h);
        snprintf(pl.xlabel, sizeof pl.xlabel, "degrees to the nearest reference view");
        snprintf(pl.ylabel, sizeof pl.ylabel, "PSNR covered (dB, bin mean)");
        for (int m = 0; m < BENCH_NMODES; m++) {
            const bench_run_result *q = &r->mode[m].run;
            pl.s[m].lines = 1;
            for (int k = 0; k < BENCH_ANGLE_BINS; k++)
                if (q->ok && q->ang_n[k] > 0)
                    bench_plot_add(&pl, m, r->mode[m].name, (k + 0.5) * q->ang_bin_deg, q->ang_psnr[k], NULL);
            if (pl.nseries <= m) bench_plot_add(&pl, m, r->mode[m].name, NAN, NAN, NULL);
        }
        if (!(rc = bench_pathf(p, sizeof p, e, "%s/plots/psnr_angle.svg", r->out))) rc = bench_svg_write(p, &pl, e);
    }
    for (int which = 0; which < 2 && !rc; which++) {
        bench_plot pl;
        memset(&pl, 0, sizeof pl);
        snprintf(pl.title, sizeof pl.title, "%s", which ? "Time against dense views" : "Render time against output pixels");
        snprintf(pl.xlabel, sizeof pl.xlabel, "%s", which ? "dense views" : "output pixels");
        snprintf(pl.ylabel, sizeof pl.ylabel, "%s", which ? "seconds (capture, prep: a run; render: a frame)" : "median ms per frame");
        pl.logx = pl.logy = 1;
        int k = 0;
        for (int g = 0; g < r->ngrowth; g++) {
            const bench_growth *gr = &r->growth[g];
            if ((strcmp(gr->xname, "dense views") == 0) != which || gr->n == 0) continue;
            char nm[BENCH_LABEL];
            if (gr->fit_ok) snprintf(nm, sizeof nm, "%s (slope %.2f)", gr->name, gr->slope);
            else snprintf(nm, sizeof nm, "%s", gr->name);
            /* one unit on the axis: the views plot is in seconds, render times come in ms */
            const double to_axis = which && strcmp(gr->unit, "s") != 0 ? 1e-3 : 1.0;
            for (int i = 0; i < gr->n; i++) bench_plot_add(&pl, k, nm, gr->x[i], gr->t[i] * to_axis, NULL);
            k++;
        }
        if ((rc = bench_pathf(p, sizeof p, e, "%s/plots/%s.svg", r->out, which ? "growth_views" : "growth_res")))
            break;
        rc = bench_svg_write(p, &pl, e);
    }
    return rc;
}

