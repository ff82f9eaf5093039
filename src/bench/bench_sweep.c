/* bench_sweep.c: the sweeps (what accuracy costs), the growth runs (how time grows with the
 * work) and the HD target from a capture at its size (bench.h, docs/bench.md). */
#include "bench/bench_int.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/log.h"
#include "scene/scene.h"

/* ---- sweeps: what accuracy costs ---- */

static bench_sweep *bench_sweep_new(bench_results *r, const char *name, const char *what, const char *mode)
{
    LDIR_ASSERT(r->nsweeps < BENCH_SWEEPS);
    bench_sweep *s = &r->sweep[r->nsweeps++];
    memset(s, 0, sizeof *s);
    snprintf(s->name, sizeof s->name, "%s", name);
    snprintf(s->what, sizeof s->what, "%s", what);
    snprintf(s->mode, sizeof s->mode, "%s", mode);
    return s;
}

static bench_point *bench_point_new(bench_sweep *s, double x, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static bench_point *bench_point_new(bench_sweep *s, double x, const char *fmt, ...)
{
    LDIR_ASSERT(s->n < BENCH_POINTS_MAX);
    bench_point *p = &s->p[s->n++];
    memset(p, 0, sizeof *p);
    p->x = x;
    p->bytes = -1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->label, sizeof p->label, fmt, ap);
    va_end(ap);
    return p;
}

/* Sparse spacing: the sparse set re-flagged in memory as every K-th view of each circle. */
static int bench_sweep_sparse(bench_ctx *c, ldir_err *e)
{
    static const int full[] = {3, 5, 7, 10, 14}, quick[] = {3, 7};
    const int *ks = c->o->quick ? quick : full;
    const int nk = c->o->quick ? 2 : 5;
    bench_sweep *s = bench_sweep_new(c->r, "sparse spacing", "every K-th dense view", "sparse");
    dataset *ds = &c->ds;
    int *keep = ldir_malloc((size_t)ds->nviews * sizeof *keep);
    if (!keep) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    for (int v = 0; v < ds->nviews; v++) keep[v] = ds->views[v].sparse;
    const int nsparse = ds->nsparse;
    int rc = 0;
    for (int i = 0; i < nk && !rc; i++) {
        int idx[SCENE_MAX_RIGS] = {0}, cnt = 0;
        for (int v = 0; v < ds->nviews; v++) {
            const int ci = ds->views[v].circle;
            ds->views[v].sparse = idx[ci]++ % ks[i] == 0;
            cnt += ds->views[v].sparse;
        }
        ds->nsparse = cnt;
        bench_point *p = bench_point_new(s, ks[i], "K=%d", ks[i]);
        p->bytes = dataset_bytes(ds, 1);
        frame_opts fo = {.mode = FRAME_SPARSE};
        rc = bench_render(c, ds, &fo, c->frames, c->nframes, 1, NULL, &p->run, e);
    }
    for (int v = 0; v < ds->nviews; v++) ds->views[v].sparse = keep[v];
    ds->nsparse = nsparse;
    ldir_free(keep);
    return rc;
}

static int bench_sweep_window(bench_ctx *c, ldir_err *e)
{
    static const double full[] = {15, 30, 45}, quick[] = {15, 45};
    const double *ws = c->o->quick ? quick : full;
    const int nw = c->o->quick ? 2 : 3;
    bench_sweep *s = bench_sweep_new(c->r, "window", "reference window (deg)", "sparse");
    int rc = 0;
    for (int i = 0; i < nw && !rc; i++) {
        bench_point *p = bench_point_new(s, ws[i], "%g deg", ws[i]);
        frame_opts fo = {.mode = FRAME_SPARSE, .window_deg = ws[i]};
        rc = bench_render(c, &c->ds, &fo, c->frames, c->nframes, 1, NULL, &p->run, e);
    }
    return rc;
}

/* Dense count: all views, and every 2nd view (a dataset of half the views, in memory). */
static int bench_sweep_dense(bench_ctx *c, ldir_err *e)
{
    bench_sweep *s = bench_sweep_new(c->r, "dense count", "dense views", "dense");
    const dataset *ds = &c->ds;
    dataset half = *ds;
    half.views = ldir_malloc((size_t)ds->nviews * sizeof *half.views);
    if (!half.views) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory");
    int n = 0, idx[SCENE_MAX_RIGS] = {0};
    for (int c2 = 0; c2 < ds->ncircles; c2++) half.circles[c2].dense = 0;
    for (int v = 0; v < ds->nviews; v++) {
        const int ci = ds->views[v].circle;
        if (idx[ci]++ % 2) continue;
        half.views[n] = ds->views[v];
        half.views[n].id = n;
        half.circles[ci].dense++;
        n++;
    }
    half.nviews = n;
    int rc = 0;
    const dataset *sets[2] = {&half, ds};
    for (int k = 0; k < 2 && !rc; k++) {
        bench_point *p = bench_point_new(s, sets[k]->nviews, "%d views", sets[k]->nviews);
        p->bytes = dataset_bytes(sets[k], 0);
        frame_opts fo = {.mode = FRAME_DENSE};
        rc = bench_render(c, sets[k], &fo, c->frames, c->nframes, 1, NULL, &p->run, e);
    }
    ldir_free(half.views);
    return rc;
}

/* Adaptive: prep again with other parameters into linked copies of the dataset. */
static int bench_sweep_adaptive(bench_ctx *c, ldir_err *e)
{
    bench_sweep *s = bench_sweep_new(c->r, "adaptive prep", "prep parameters", "adaptive");
    bench_point *p0 = bench_point_new(s, 0, "defaults");
    p0->run = c->r->mode[BENCH_ADAPTIVE].run;
    p0->bytes = c->r->mode[BENCH_ADAPTIVE].bytes;
    if (!p0->run.ok) return 0; /* no adaptive renderer: preps for it would measure nothing */
    const int nv = c->o->quick ? 1 : 3;
    int rc = 0;
    for (int k = 0; k < nv && !rc; k++) {
        prep_params pp;
        params_defaults(&pp);
        char name[32], dir[BENCH_PATH_MAX];
        bench_point *p;
        if (k == 0) {
            pp.coverage_pass = 0;
            p = bench_point_new(s, 1, "coverage_pass 0 (thesis)");
            snprintf(name, sizeof name, "prep_nocover");
        } else if (k == 1) {
            pp.merge_voxel_scale = 1.0; /* one sample per pixel footprint: less data, more holes */
            p = bench_point_new(s, 2, "merge_voxel_scale 1");
            snprintf(name, sizeof name, "prep_voxel1");
        } else {
            pp.merge_voxel_scale = 0.5; /* fewer holes, more data and LDI work */
            p = bench_point_new(s, 3, "merge_voxel_scale 0.5");
            snprintf(name, sizeof name, "prep_voxel05");
        }
        double secs;
        dataset ds;
        if ((rc = bench_linked_dataset(c, name, dir, sizeof dir, e)) ||
            (rc = bench_prep(dir, &pp, &secs, &p->bytes, NULL, e)) || (rc = dataset_open(dir, &ds, e)))
            break;
        frame_opts fo = {.mode = FRAME_ADAPTIVE};
        rc = bench_render(c, &ds, &fo, c->frames, c->nframes, 1, NULL, &p->run, e);
        dataset_close(&ds);
    }
    return rc;
}

int bench_sweeps(bench_ctx *c, ldir_err *e)
{
    int rc = bench_sweep_sparse(c, e);
    if (!rc) rc = bench_sweep_window(c, e);
    if (!rc) rc = bench_sweep_dense(c, e);
    if (!rc) rc = bench_sweep_adaptive(c, e);
    return rc;
}

/* ---- growth ---- */

static bench_growth *bench_growth_new(bench_results *r, const char *name, const char *xname,
                                      const char *unit)
{
    LDIR_ASSERT(r->ngrowth < BENCH_GROWTHS);
    bench_growth *g = &r->growth[r->ngrowth++];
    memset(g, 0, sizeof *g);
    snprintf(g->name, sizeof g->name, "%s", name);
    snprintf(g->xname, sizeof g->xname, "%s", xname);
    snprintf(g->unit, sizeof g->unit, "%s", unit);
    return g;
}

/* A point: time t (renders: the median frame; tmean the mean frame, NaN for capture and prep). */
static void bench_growth_add_t(bench_growth *g, double x, double t, double tmean)
{
    if (g->n >= BENCH_POINTS_MAX || !isfinite(t)) return;
    g->x[g->n] = x;
    g->t[g->n] = t;
    g->tmean[g->n] = tmean;
    g->n++;
    g->fit_ok = bench_fit_loglog(g->x, g->t, g->n, &g->slope, NULL, &g->r2) == 0;
}

/* A render point: its median frame time, and how many of its frames rebuilt the LDI. */
static void bench_growth_add(bench_growth *g, double x, const bench_run_result *res)
{
    if (g->n >= BENCH_POINTS_MAX || !isfinite(res->ms_median)) return;
    g->timed += res->frames;
    g->regens += res->regens;
    bench_growth_add_t(g, x, res->ms_median, res->ms_mean);
}

static int bench_growth_res(bench_ctx *c, ldir_err *e)
{
    static const int full[][2] = {{296, 222}, {640, 480}, {1280, 720}, {1920, 1080}};
    const int quick[][2] = {{c->r->w, c->r->h}, {2 * c->r->w, 2 * c->r->h}};
    const int nres = c->o->quick ? 2 : 4;
    static const int modes[] = {BENCH_ADAPTIVE, BENCH_SPARSE, BENCH_DENSE};
    int rc = 0;
    for (int mi = 0; mi < 3 && !rc; mi++) {
        const int m = modes[mi];
        if (!c->r->mode[m].run.ok) continue;
        char nm[BENCH_LABEL];
        snprintf(nm, sizeof nm, "render %s", bench_mode_name(m));
        bench_growth *g = bench_growth_new(c->r, nm, "output pixels", "ms/frame");
        for (int i = 0; i < nres && !rc; i++) {
            const int w = c->o->quick ? quick[i][0] : full[i][0], h = c->o->quick ? quick[i][1] : full[i][1];
            frame_opts fo = {.mode = bench_mode_frame[m], .w = w, .h = h};
            bench_run_result res;
            log_info("bench: growth %s at %dx%d", bench_mode_name(m), w, h);
            if ((rc = bench_render(c, &c->ds, &fo, c->gframes, c->ngframes, 0, NULL, &res, e))) break;
            if (res.ok) bench_growth_add(g, (double)w * h, &res);
        }
    }
    return rc;
}

static int bench_growth_views(bench_ctx *c, ldir_err *e)
{
    bench_results *r = c->r;
    bench_growth *gc = bench_growth_new(r, "capture", "dense views", "s");
    bench_growth *gp = bench_growth_new(r, "prep", "dense views", "s");
    bench_growth *gd = bench_growth_new(r, "render dense", "dense views", "ms/frame");
    bench_growth *ga = bench_growth_new(r, "render adaptive", "dense views", "ms/frame");
    static const int num[] = {1, 1, 2}, den[] = {2, 1, 1};
    int rc = 0;
    for (int i = 0; i < 3 && !rc; i++) {
        char dir[BENCH_PATH_MAX], sc[BENCH_PATH_MAX];
        /* every point captured and prepped here, the main dataset's size included: the first
         * capture of the run also pays for the GL context and a cold page cache */
        dataset ds, *dp = &ds;
        double tcap = NAN, tprep = NAN;
        {
            if ((rc = bench_pathf(dir, sizeof dir, e, "%s/views_%d_%d", c->data, num[i], den[i])) ||
                (rc = bench_pathf(sc, sizeof sc, e, "%s/views_%d_%d.scene", c->data, num[i], den[i])) ||
                (rc = bench_scene_scaled(c->o->scene, sc, num[i], den[i], 0, 0, e)))
                break;
            log_info("bench: growth: capture and prep with %d/%d of the views", num[i], den[i]);
            prep_params pp;
            params_defaults(&pp);
            if ((rc = bench_capture(sc, dir, &tcap, NULL, NULL, e)) ||
                (rc = bench_prep(dir, &pp, &tprep, NULL, NULL, e)) || (rc = dataset_open(dir, &ds, e)))
                break;
            dp = &ds;
        }
        const double nv = dp->nviews;
        bench_growth_add_t(gc, nv, tcap, NAN);
        bench_growth_add_t(gp, nv, tprep, NAN);
        const int modes[2] = {FRAME_DENSE, FRAME_ADAPTIVE};
        bench_growth *gs[2] = {gd, ga};
        for (int k = 0; k < 2 && !rc; k++) {
            frame_opts fo = {.mode = modes[k]};
            bench_run_result res;
            if (!(rc = bench_render(c, dp, &fo, c->gframes, c->ngframes, 0, NULL, &res, e)) && res.ok)
                bench_growth_add(gs[k], nv, &res);
        }
        dataset_close(&ds);
    }
    return rc;
}

int bench_growths(bench_ctx *c, ldir_err *e)
{
    int rc = bench_growth_res(c, e);
    if (!rc) rc = bench_growth_views(c, e);
    return rc;
}

/* ---- the HD target, from a capture at its size ---- */

/* The scene's rig at BENCH_HD_W x BENCH_HD_H (--quick: twice the frame size), captured and prepped
 * into DIR/data/hd, and the measured frames of the path rendered at that size in adaptive, sparse
 * and splat mode (one thread, no truth): the "at least 30 fps at 1280x720 (from a capture
 * at that size)". The growth run renders the main capture at that size instead, which is another
 * question (fewer, larger patches). A mode that cannot run is n/a, as in the other runs. */
int bench_hd(bench_ctx *c, ldir_err *e)
{
    bench_hd_result *hd = &c->r->hd;
    hd->w = c->o->quick ? 2 * c->r->w : BENCH_HD_W;
    hd->h = c->o->quick ? 2 * c->r->h : BENCH_HD_H;
    char dir[BENCH_PATH_MAX], sc[BENCH_PATH_MAX];
    dataset ds;
    int rc = 0;
    if ((rc = bench_pathf(dir, sizeof dir, e, "%s/hd", c->data)) ||
        (rc = bench_pathf(sc, sizeof sc, e, "%s/hd.scene", c->data)) ||
        (rc = bench_scene_scaled(c->o->scene, sc, 1, 1, hd->w, hd->h, e)))
        return rc;
    log_info("bench: capture and prep at %dx%d", hd->w, hd->h);
    prep_params pp;
    params_defaults(&pp);
    if ((rc = bench_capture(sc, dir, &hd->t_capture, NULL, NULL, e)) ||
        (rc = bench_prep(dir, &pp, &hd->t_prep, NULL, NULL, e)) || (rc = dataset_open(dir, &ds, e)))
        return rc;
    hd->views = ds.nviews;
    static const int modes[BENCH_HD_MODES] = {BENCH_ADAPTIVE, BENCH_SPARSE, BENCH_SPLAT};
    for (int k = 0; k < BENCH_HD_MODES && !rc; k++) {
        frame_opts fo = {.mode = bench_mode_frame[modes[k]], .w = hd->w, .h = hd->h};
        log_info("bench: %s at %dx%d", bench_mode_name(modes[k]), hd->w, hd->h);
        rc = bench_render(c, &ds, &fo, c->frames, c->nframes, 0, NULL, &hd->run[k], e);
    }
    dataset_close(&ds);
    hd->ok = !rc;
    return rc;
}

