/* prep_lut.c: the patch lookup table (prep.h stage 9; lookup.h) of every stored patch, and the
 * walk annulus it is built for. */
#include "prep/prep_int.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The conservative table (lookup.h, lookup_set_add_points) from every stored patch's own points
 * and normals, coverage patches included: what the renderer draws is what the table must list. */
int prep_lookup(prep_ctx *c, const char *path, ldir_err *e)
{
    prep_report *r = c->r;
    lookup_set L;
    lookup_set_init(&L, (uint32_t)c->nstored);
    lookup_patch *lps = ldir_malloc((c->nstored ? c->nstored : 1) * sizeof *lps);
    int order[SCENE_MAX_RIGS];
    int rc = 0;
    double sum_list = 0, ncells = 0;
    if (!lps) return err_set(e, LDIR_ENOMEM, NULL, 0, "prep: out of memory");
    for (int k = 0; k < c->ds.ncircles; k++) order[k] = k;
    for (int a = 1; a < c->ds.ncircles; a++) /* insertion sort by radius: at most 8 circles */
        for (int b = a; b > 0 && c->ds.circles[order[b]].radius < c->ds.circles[order[b - 1]].radius; b--) {
            int tmp = order[b];
            order[b] = order[b - 1];
            order[b - 1] = tmp;
        }
    for (int a = 0; a < c->ds.ncircles && !rc;) {
        const double R = c->ds.circles[order[a]].radius;
        int b = a;
        while (b < c->ds.ncircles && c->ds.circles[order[b]].radius == R) b++;
        /* circles of equal radius share one table (lookup.h wants radii strictly ascending) */
        size_t n = 0;
        for (size_t k = 0; k < c->nstored; k++)
            for (int q = a; q < b; q++)
                if (c->scircle[k] == order[q]) lps[n++] = c->slp[k];
        const lookup_opts o = {.radius = R, .r_in = r->walk_inner, .r_out = r->walk_outer,
                               .nr = (uint32_t)c->p->lookup_nr, .nth = (uint32_t)c->p->lookup_nth,
                               .normal_tol_deg = PREP_LOOKUP_TOL_DEG, .has_cam_y = c->walk_has_y, .cam_y_lo = c->walk_ymin,
                               .cam_y_hi = c->walk_ymax};
        lookup_build_stats bs;
        if (!(rc = lookup_set_add_points(&L, lps, n, c->lpts, &o, &bs, e))) {
            r->lookup_bands += (long)bs.nband;
            r->lookup_omni += (long)bs.nomni;
            sum_list += bs.mean_list * bs.nband * o.nr * o.nth;
            ncells += (double)bs.nband * o.nr * o.nth;
        }
        a = b;
    }
    r->lookup_mean_list = ncells > 0 ? sum_list / ncells : 0.0;
    if (!rc) rc = lookup_write(&L, path, e);
    lookup_set_free(&L);
    ldir_free(lps);
    return rc;
}

void prep_walk(prep_ctx *c)
{
    double rmax = 0;
    for (int k = 0; k < c->ds.ncircles; k++) rmax = fmax(rmax, c->ds.circles[k].radius);
    c->r->walk_inner = rmax;
    c->r->walk_outer = 1.5 * rmax; /* scene.h's defaults without `walk` */
    char path[2048];
    ldir_err e2 = {0};
    if (fs_join(path, sizeof path, c->ds.dir, DATASET_SCENE, &e2) || !fs_exists(path)) return;
    scene s;
    if (scene_load(path, &s, &e2)) {
        log_warn("prep: %s (walk annulus: defaults %g..%g m)", e2.msg, c->r->walk_inner,
                 c->r->walk_outer);
        return;
    }
    if (s.walk.outer > s.walk.inner && s.walk.inner >= 0) {
        c->r->walk_inner = s.walk.inner;
        c->r->walk_outer = s.walk.outer;
    }
    if (s.walk.has_y && s.walk.ymin <= s.walk.ymax) { /* the cameras' heights bound the lookup */
        c->walk_has_y = 1;
        c->walk_ymin = s.walk.ymin;
        c->walk_ymax = s.walk.ymax;
    }
    scene_free(&s);
}
