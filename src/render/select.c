/* select.c: "proximal" reference views by azimuth window (select.h; thesis 5.2's baseline systems,
 * where reference images "proximal" to the camera build the LDI). */
#include "render/select.h"

#include <math.h>
#include <stdlib.h>

#include "core/alloc.h"
#include "core/vmath.h"

double select_cam_azimuth(const cam *c)
{
    v3 o = cam_center(c);
    if (o.x == 0.0 && o.z == 0.0) return 0.0; /* on the axis: no azimuth, pick a fixed one */
    return ang_wrap(atan2(o.x, o.z) * 180.0 / LDIR_PI, 360.0);
}

int select_circle(const dataset *ds, const cam *c)
{
    v3 o = cam_center(c);
    double r = hypot(o.x, o.z);
    int best = -1;
    double bd = 0.0;
    for (int i = 0; i < ds->ncircles; i++) {
        double d = hypot(r - ds->circles[i].radius, o.y - ds->circles[i].height);
        if (best < 0 || d < bd) {
            best = i;
            bd = d;
        }
    }
    return best;
}

typedef struct select_cand {
    double dist;
    int id;
} select_cand;

static int select_cand_cmp(const void *a, const void *b)
{
    const select_cand *x = a, *y = b;
    if (x->dist != y->dist) return x->dist < y->dist ? -1 : 1;
    return (x->id > y->id) - (x->id < y->id);
}

static int select_int_cmp(const void *a, const void *b)
{
    int x = *(const int *)a, y = *(const int *)b;
    return (x > y) - (x < y);
}

int select_refs(const dataset *ds, int set, const cam *c, double window_deg, int *ids, int cap,
                int *n, ldir_err *e)
{
    if (!ds || !c || !ids || !n || cap < 1 || (set != SELECT_SPARSE && set != SELECT_DENSE) ||
        !(window_deg >= 0.0 && window_deg <= 180.0))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "select_refs: bad arguments");
    *n = 0;
    int circ = select_circle(ds, c);
    if (circ < 0) return err_set(e, LDIR_EMISSING, ds->dir, 0, "dataset has no circle");
    double az = select_cam_azimuth(c);

    size_t bytes;
    if (alloc_size3((size_t)ds->nviews + 1, sizeof(select_cand), 1, &bytes))
        return err_set(e, LDIR_ERANGE, ds->dir, 0, "too many views");
    select_cand *cand = ldir_malloc(bytes);
    if (!cand) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory selecting views");
    int m = 0;
    for (int i = 0; i < ds->nviews; i++) {
        const dataset_view *v = &ds->views[i];
        if (v->circle != circ || (set == SELECT_SPARSE && !v->sparse)) continue;
        cand[m].dist = ang_dist(v->azimuth, az, 360.0);
        cand[m].id = i;
        m++;
    }
    if (m == 0) {
        ldir_free(cand);
        return err_set(e, LDIR_EMISSING, ds->dir, 0, "no %s view on circle %d",
                       set == SELECT_SPARSE ? "sparse" : "dense", circ);
    }
    /* Sorted by distance, the window is a prefix; the minimum count extends the prefix. */
    qsort(cand, (size_t)m, sizeof *cand, select_cand_cmp);
    int k = 0;
    while (k < m && cand[k].dist <= window_deg + SELECT_EPS_DEG) k++;
    if (k < SELECT_MIN_VIEWS) k = m < SELECT_MIN_VIEWS ? m : SELECT_MIN_VIEWS;
    if (k > cap) {
        ldir_free(cand);
        return err_set(e, LDIR_ERANGE, ds->dir, 0, "%d views selected, at most %d allowed", k, cap);
    }
    for (int i = 0; i < k; i++) ids[i] = cand[i].id;
    ldir_free(cand);
    qsort(ids, (size_t)k, sizeof *ids, select_int_cmp);
    *n = k;
    return 0;
}
