/* select_view.c: occlusion-aware view selection (select_view.h; beyond the thesis). */
#include "prep/select_view.h"

#include <math.h>

#include "core/vmath.h"
#include "data/store.h"

/* Two azimuths closer than this (degrees) are one for tie-breaking. */
#define SELECT_EPS_AZ 1e-9
/* Pixels around a projected point searched for its depth (1: the 3x3 neighbourhood). */
#define SELECT_REACH 1

double select_visible_share(const cam *c, const select_depth *d, const float *pts, int npts,
                            double depth_tol)
{
    if (npts <= 0) return 0.0;
    int vis = 0;
    for (int k = 0; k < npts; k++) {
        double u, v;
        const double z = cam_project(c, v3_make(pts[3 * k], pts[3 * k + 1], pts[3 * k + 2]), &u, &v);
        if (!(z > 0)) continue;
        const double fi = floor(u), fj = floor(v);
        if (!(fi >= 0 && fj >= 0 && fi < d->w && fj < d->h)) continue;
        /* a point on a silhouette or a face border may fall on the background or a neighbouring
         * face by rounding alone: any pixel of its SELECT_REACH neighbourhood that holds its depth
         * counts; an occluder wider than that still hides it */
        int seen = 0;
        for (int dj = -SELECT_REACH; dj <= SELECT_REACH && !seen; dj++)
            for (int di = -SELECT_REACH; di <= SELECT_REACH && !seen; di++) {
                const long i = (long)fi + di, j = (long)fj + dj;
                if (i < 0 || j < 0 || i >= d->w || j >= d->h) continue;
                const long idx = j * d->w + i;
                /* the pixel's own sample lies up to a pixel away on the surface: the relative
                 * tolerance covers that slope as it covers the patch stage's depth steps */
                seen = d->valid[idx] && fabs(d->depth[idx] - z) <= depth_tol * z;
            }
        vis += seen;
    }
    return (double)vis / npts;
}

void select_track_init(select_track *t, int chosen, double chosen_az_deg)
{
    t->chosen = chosen;
    t->chosen_az = chosen_az_deg;
    t->chosen_share = -1.0;
    t->best = -1;
    t->best_share = -1.0;
    t->best_dist = 1e300;
}

void select_track_offer(select_track *t, int view, double az_deg, double share, int in_arc)
{
    if (view == t->chosen) {
        t->chosen_share = share;
        return;
    }
    if (!in_arc) return;
    const double dist = ang_dist(az_deg, t->chosen_az, 360.0);
    if (share > t->best_share || (share == t->best_share && dist < t->best_dist - SELECT_EPS_AZ)) {
        t->best = view;
        t->best_share = share;
        t->best_dist = dist;
    }
}

int select_track_decide(const select_track *t, double min_visible, int found_view, unsigned *flags)
{
    *flags = 0;
    if (t->chosen >= 0 && t->chosen_share >= min_visible) return t->chosen;
    if (t->best >= 0 && t->best_share >= min_visible && t->best_share > t->chosen_share) {
        *flags = STORE_F_MOVED;
        return t->best;
    }
    if (t->chosen == found_view) return found_view;
    *flags = STORE_F_FOUND;
    return found_view;
}

int select_rect_in_view(const cam *c, const float *pts, int npts, int margin, rect *out)
{
    double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
    int n = 0;
    for (int k = 0; k < npts; k++) {
        double u, v;
        const double z = cam_project(c, v3_make(pts[3 * k], pts[3 * k + 1], pts[3 * k + 2]), &u, &v);
        if (!(z > 0) || !isfinite(u) || !isfinite(v)) continue;
        u0 = fmin(u0, u);
        u1 = fmax(u1, u);
        v0 = fmin(v0, v);
        v1 = fmax(v1, v);
        n++;
    }
    if (!n) return -1;
    /* pixel (i, j) covers [i, i+1) x [j, j+1): the box holds every pixel a point falls in */
    double x0 = floor(u0) - margin, y0 = floor(v0) - margin;
    double x1 = floor(u1) + 1 + margin, y1 = floor(v1) + 1 + margin;
    x0 = fmax(x0, 0);
    y0 = fmax(y0, 0);
    x1 = fmin(x1, c->w);
    y1 = fmin(y1, c->h);
    if (!(x0 < x1 && y0 < y1)) return -1;
    out->x0 = (int)x0;
    out->y0 = (int)y0;
    out->x1 = (int)x1;
    out->y1 = (int)y1;
    out->patch = -1;
    return 0;
}
