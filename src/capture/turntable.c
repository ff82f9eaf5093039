/* turntable.c: sampling circles in a set of posed cameras (turntable.h; docs/import.md). */
#include "capture/turntable.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/vmath.h"

/* One source camera in the provisional frame: height along the axis, centre in the plane. */
typedef struct tt_view {
    int src;
    double h;      /* centre . axis */
    double px, pz; /* centre in the plane basis (xp, zp) */
    double theta;  /* azimuth about the shared axis (degrees, provisional frame) */
    int slot;
} tt_view;

static v3 tt_col(const m4 *m, int c) { return v3_make(m->m[0][c], m->m[1][c], m->m[2][c]); }

static int tt_cmp_height(const void *a, const void *b)
{
    const tt_view *x = a, *y = b;
    if (x->h != y->h) return x->h < y->h ? -1 : 1;
    return x->src - y->src;
}

static int tt_cmp_slot(const void *a, const void *b)
{
    const tt_view *x = a, *y = b;
    return x->slot - y->slot;
}

/* A refusal: an error (returns its code), or with views_only the first one kept in t->note and
 * the fit goes on (returns 0). */
static int tt_refuse(turntable *t, int views_only, ldir_err *e, const char *what, const char *fmt, ...)
    __attribute__((format(printf, 5, 6)));
static int tt_refuse(turntable *t, int views_only, ldir_err *e, const char *what, const char *fmt, ...)
{
    char msg[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (!views_only) return err_set(e, LDIR_EDEGENERATE, what, 0, "%s", msg);
    if (!t->note[0]) snprintf(t->note, sizeof t->note, "%s", msg);
    return 0;
}

static int tt_cmp_theta(const void *a, const void *b)
{
    const tt_view *x = a, *y = b;
    if (x->theta != y->theta) return x->theta < y->theta ? -1 : 1;
    return x->src - y->src;
}

void turntable_free(turntable *t)
{
    ldir_free(t->order);
    ldir_free(t->circle);
    ldir_free(t->sparse);
    ldir_free(t->azimuth);
    memset(t, 0, sizeof *t);
}

/* Least-squares circle through the points (Kasa's algebraic fit, centred for conditioning):
 * x^2 + y^2 = A x + B y + C. 0, or -1 when the points are collinear. */
static int tt_fit_circle(const tt_view *v, int n, double *cx, double *cz)
{
    double mx = 0, mz = 0;
    for (int i = 0; i < n; i++) {
        mx += v[i].px;
        mz += v[i].pz;
    }
    mx /= n;
    mz /= n;
    double suu = 0, suv = 0, svv = 0, sur = 0, svr = 0, scale = 0;
    for (int i = 0; i < n; i++) {
        const double u = v[i].px - mx, w = v[i].pz - mz, r2 = u * u + w * w;
        suu += u * u;
        suv += u * w;
        svv += w * w;
        sur += u * r2;
        svr += w * r2;
        scale += r2;
    }
    const double det = suu * svv - suv * suv;
    /* collinear (or coincident) centres: the normal matrix is singular relative to its size */
    if (!(scale > 0) || !(fabs(det) > 1e-12 * scale * scale)) return -1;
    const double A = (sur * svv - svr * suv) / det, B = (svr * suu - sur * suv) / det;
    *cx = mx + A / 2;
    *cz = mz + B / 2;
    return 0;
}

/* Fill t's arrays from the fitted views (sorted by circle, then slot). */
static void tt_emit(turntable *t, const tt_view *v, int n, const int *group_of, int every)
{
    for (int k = 0; k < n; k++) {
        t->order[k] = v[k].src;
        t->circle[k] = group_of[k];
        t->sparse[k] = v[k].slot % every == 0;
    }
}

int turntable_fit(const cam *cams, const char *const *names, int n, const char *what,
                  const turntable_opts *o, turntable *t, ldir_err *e)
{
    memset(t, 0, sizeof *t);
    if (n < TURNTABLE_MIN_VIEWS || n > DATASET_MAX_VIEWS)
        return err_set(e, LDIR_EDEGENERATE, what, 0, "%d views: a turntable needs %d to %ld", n,
                       TURNTABLE_MIN_VIEWS, DATASET_MAX_VIEWS);
    const int every = o && o->sparse_every > 0 ? o->sparse_every : TURNTABLE_SPARSE_DEFAULT;
    const double ts = o && o->tolerance > 0 ? o->tolerance : 1.0; /* scales every tolerance */
    const int lenient = o && o->views_only;
    tt_view *v = ldir_calloc((size_t)n, sizeof *v);
    int *group_of = ldir_calloc((size_t)n, sizeof *group_of);
    t->order = ldir_calloc((size_t)n, sizeof *t->order);
    t->circle = ldir_calloc((size_t)n, sizeof *t->circle);
    t->sparse = ldir_calloc((size_t)n, sizeof *t->sparse);
    t->azimuth = ldir_calloc((size_t)n, sizeof *t->azimuth);
    int rc = 0;
    if (!v || !group_of || !t->order || !t->circle || !t->sparse || !t->azimuth) {
        rc = err_set(e, LDIR_ENOMEM, what, 0, "out of memory for %d views", n);
        goto cleanup;
    }
    t->n = n;

    /* 1. the axis: mean up (camera -y) */
    v3 a = {0, 0, 0};
    for (int i = 0; i < n; i++) a = v3_sub(a, tt_col(&cams[i].c2w, 1));
    if (!(v3_len(a) > 0.1 * n)) {
        rc = err_set(e, LDIR_EDEGENERATE, what, 0,
                     "the cameras' up vectors do not agree on an axis (mean length %.3g)",
                     v3_len(a) / n);
        goto cleanup;
    }
    a = v3_norm(a);
    const v3 pick = fabs(a.x) < 0.6 ? v3_make(1, 0, 0) : v3_make(0, 1, 0);
    const v3 zp = v3_norm(v3_cross(a, pick)), xp = v3_cross(a, zp); /* x = y cross z */
    double mx = 0, mz = 0;
    for (int i = 0; i < n; i++) {
        const v3 c = tt_col(&cams[i].c2w, 3);
        v[i] = (tt_view){.src = i, .h = v3_dot(c, a), .px = v3_dot(c, xp), .pz = v3_dot(c, zp)};
        mx += v[i].px;
        mz += v[i].pz;
    }
    mx /= n;
    mz /= n;
    double size = 0; /* RMS distance of the centres from their mean, in the plane */
    for (int i = 0; i < n; i++)
        size += (v[i].px - mx) * (v[i].px - mx) + (v[i].pz - mz) * (v[i].pz - mz);
    size = sqrt(size / n);
    if (!(size > 0)) {
        rc = err_set(e, LDIR_EDEGENERATE, what, 0, "the cameras do not surround an axis (all on it)");
        goto cleanup;
    }

    /* 2. circles by height */
    qsort(v, (size_t)n, sizeof *v, tt_cmp_height);
    int first[SCENE_MAX_RIGS + 1], ng = 0;
    for (int k = 0; k < n; k++) {
        if (k == 0 || v[k].h - v[k - 1].h > TURNTABLE_RING_GAP * size) {
            if (ng == SCENE_MAX_RIGS) {
                rc = err_set(e, LDIR_EDEGENERATE, what, 0,
                             "the cameras sit at more than %d heights along the axis (%s at %.6g)",
                             SCENE_MAX_RIGS, names[v[k].src], v[k].h);
                goto cleanup;
            }
            first[ng++] = k;
        }
        group_of[k] = ng - 1;
    }
    first[ng] = n;

    /* 3. centres, one shared axis */
    double gcx[SCENE_MAX_RIGS], gcz[SCENE_MAX_RIGS], qx = 0, qz = 0;
    for (int g = 0; g < ng; g++) {
        const int m = first[g + 1] - first[g];
        if (m < TURNTABLE_MIN_VIEWS || m > SCENE_MAX_DENSE) {
            rc = err_set(e, LDIR_EDEGENERATE, what, 0,
                         "%d views at height %.6g along the axis (%s): a circle needs %d to %d", m,
                         v[first[g]].h, names[v[first[g]].src], TURNTABLE_MIN_VIEWS, SCENE_MAX_DENSE);
            goto cleanup;
        }
        if (tt_fit_circle(v + first[g], m, &gcx[g], &gcz[g])) {
            rc = err_set(e, LDIR_EDEGENERATE, what, 0,
                         "the %d views at height %.6g (from %s) lie on a line, not a circle", m,
                         v[first[g]].h, names[v[first[g]].src]);
            goto cleanup;
        }
        qx += gcx[g] * m;
        qz += gcz[g] * m;
    }
    qx /= n;
    qz /= n;
    double R[SCENE_MAX_RIGS], H[SCENE_MAX_RIGS];
    for (int g = 0; g < ng; g++) {
        R[g] = H[g] = 0;
        for (int k = first[g]; k < first[g + 1]; k++) {
            R[g] += hypot(v[k].px - qx, v[k].pz - qz);
            H[g] += v[k].h;
        }
        R[g] /= first[g + 1] - first[g];
        H[g] /= first[g + 1] - first[g];
        const double off = hypot(gcx[g] - qx, gcz[g] - qz) / R[g];
        if (!(off <= (ts * TURNTABLE_TOL_AXIS))) {
            rc = err_set(e, LDIR_EDEGENERATE, what, 0,
                         "the circle at height %.6g (from %s) is centred %.3g %% of its radius off "
                         "the others' axis (tolerance %.3g %%)",
                         H[g], names[v[first[g]].src], 100 * off, 100 * (ts * TURNTABLE_TOL_AXIS));
            goto cleanup;
        }
    }

    /* per view: on the circle, at its height, looking at the axis, level. The worst view of
     * each kind is the one named: an outlier also pulls the fit, so others may exceed a little. */
    int wk[4] = {0, 0, 0, 0}; /* worst view: radial, height, look, roll */
    double wv[4] = {-1, -1, -1, -1};
    for (int k = 0; k < n; k++) {
        const int g = group_of[k];
        const cam *c = &cams[v[k].src];
        const double dx = v[k].px - qx, dz = v[k].pz - qz, r = hypot(dx, dz);
        const v3 f = tt_col(&c->c2w, 2), x = tt_col(&c->c2w, 0), up = v3_scale(tt_col(&c->c2w, 1), -1);
        if (!(fabs(v3_dot(f, a)) < cos(DEG2RAD(TURNTABLE_MIN_TILT_DEG)))) {
            rc = err_set(e, LDIR_EDEGENERATE, what, 0, "%s looks along the axis, not at it",
                         names[v[k].src]);
            goto cleanup;
        }
        const double fx = v3_dot(f, xp), fz = v3_dot(f, zp);
        const double roll = RAD2DEG(asin(fmin(1.0, fabs(v3_dot(x, a)))));
        const double err[4] = {
            fabs(r - R[g]) / R[g], fabs(v[k].h - H[g]) / R[g],
            /* the forward direction in the plane against the direction to the axis (-d) */
            RAD2DEG(atan2(fabs(fx * -dz - fz * -dx), -(fx * dx + fz * dz))),
            v3_dot(up, a) > 0 ? roll : 180 - roll, /* upside down: rolled by more than 90 */
        };
        for (int q = 0; q < 4; q++)
            if (!(err[q] <= wv[q])) { /* NaN counts as the worst */
                wv[q] = err[q];
                wk[q] = k;
            }
        v[k].theta = ang_wrap(RAD2DEG(atan2(dx, dz)), 360.0);
    }
    {
        const int g0 = group_of[wk[0]], g1 = group_of[wk[1]];
        if (!(wv[0] <= (ts * TURNTABLE_TOL_RADIAL)) &&
            (rc = tt_refuse(t, lenient, e, what,
                            "%s is off its circle by %.3g %% of the radius %.6g (tolerance %.3g %%)",
                            names[v[wk[0]].src], 100 * wv[0], R[g0], 100 * (ts * TURNTABLE_TOL_RADIAL))))
            goto cleanup;
        if (!(wv[1] <= (ts * TURNTABLE_TOL_HEIGHT)) &&
            (rc = tt_refuse(t, lenient, e, what,
                            "%s is off its circle's height %.6g by %.3g %% of the radius (tolerance %.3g %%)",
                            names[v[wk[1]].src], H[g1], 100 * wv[1], 100 * (ts * TURNTABLE_TOL_HEIGHT))))
            goto cleanup;
        if (!(wv[2] <= (ts * TURNTABLE_TOL_LOOK_DEG)) &&
            (rc = tt_refuse(t, lenient, e, what,
                            "%s does not look at the axis: %.3g degrees off (tolerance %.3g)",
                            names[v[wk[2]].src], wv[2], (ts * TURNTABLE_TOL_LOOK_DEG))))
            goto cleanup;
        if (!(wv[3] <= (ts * TURNTABLE_TOL_ROLL_DEG)) &&
            (rc = tt_refuse(t, lenient, e, what,
                            "%s is rolled %.3g degrees about its optical axis (tolerance %.3g)",
                            names[v[wk[3]].src], wv[3], (ts * TURNTABLE_TOL_ROLL_DEG))))
            goto cleanup;
        t->worst_radial = wv[0];
        t->worst_height = wv[1];
        t->worst_look_deg = wv[2];
        t->worst_roll_deg = wv[3];
    }

    /* 4. phases (circular mean of the azimuths modulo the step), ldir's +Z from circle 0's */
    double phase[SCENE_MAX_RIGS] = {0};
    for (int g = 0; g < ng; g++) {
        const int m = first[g + 1] - first[g];
        double sc = 0, ss = 0;
        for (int k = first[g]; k < first[g + 1]; k++) {
            sc += cos(DEG2RAD(v[k].theta * m));
            ss += sin(DEG2RAD(v[k].theta * m));
        }
        phase[g] = hypot(sc, ss) > 0 ? ang_wrap(RAD2DEG(atan2(ss, sc)), 360.0) / m : 0.0;
    }
    /* the first source view of circle 0 takes slot 0: source order and dataset order agree
     * where the source already goes round in ldir's sense */
    double phi0 = phase[0];
    {
        int k0 = first[0];
        for (int k = first[0]; k < first[1]; k++)
            if (v[k].src < v[k0].src) k0 = k;
        const double step0 = 360.0 / (first[1] - first[0]);
        phi0 += step0 * floor((v[k0].theta - phase[0]) / step0 + 0.5);
    }

    /* 5. slots */
    for (int g = 0; g < ng; g++) {
        const int m = first[g + 1] - first[g];
        const double step = 360.0 / m;
        double ph = phase[g] - phi0; /* circle g's offset from ldir's +Z, within half a step */
        ph = g == 0 ? 0.0 : ph - step * floor(ph / step + 0.5);
        for (int k = first[g]; k < first[g + 1]; k++) {
            const double rel = (v[k].theta - phi0 - ph) / step;
            const double raw = floor(rel + 0.5), err = fabs(rel - raw);
            if (!(err <= (ts * TURNTABLE_TOL_SPACING)) &&
                (rc = tt_refuse(t, lenient, e, what,
                                "%s is %.3g degrees off its azimuth slot (%.3g of the spacing %.6g; "
                                "tolerance %.3g): views unevenly spaced",
                                names[v[k].src], err * step, err, step, (ts * TURNTABLE_TOL_SPACING))))
                goto cleanup;
            t->worst_spacing = fmax(t->worst_spacing, err);
            v[k].slot = (int)((((long)raw % m) + m) % m);
        }
        qsort(v + first[g], (size_t)m, sizeof *v, tt_cmp_slot);
        for (int k = first[g] + 1; k < first[g + 1]; k++)
            if (v[k].slot == v[k - 1].slot &&
                (rc = tt_refuse(t, lenient, e, what,
                                "%s and %s sit at the same azimuth (%.6g degrees): a view is doubled "
                                "or missing, the views are unevenly spaced",
                                names[v[k - 1].src], names[v[k].src], ang_wrap(v[k].theta - phi0, 360.0))))
                goto cleanup;
        for (int k = first[g]; k < first[g + 1]; k++) t->azimuth[k] = ang_wrap(ph + v[k].slot * step, 360.0);
        t->circles[g] = (dataset_circle){.radius = R[g], .height = H[g], .dense = m,
                                         .sparse_every = every};
    }
    if (t->note[0]) { /* views only: measured azimuths from the first source view, each circle
                       * in azimuth order */
        t->views_only = 1;
        int k0 = first[0];
        for (int k = first[0]; k < first[1]; k++)
            if (v[k].src < v[k0].src) k0 = k;
        phi0 = v[k0].theta;
        for (int g = 0; g < ng; g++) {
            for (int k = first[g]; k < first[g + 1]; k++) v[k].theta = ang_wrap(v[k].theta - phi0, 360.0);
            qsort(v + first[g], (size_t)(first[g + 1] - first[g]), sizeof *v, tt_cmp_theta);
            for (int k = first[g]; k < first[g + 1]; k++) {
                v[k].slot = k - first[g];
                t->azimuth[k] = v[k].theta;
            }
        }
    }
    t->ncircles = ng;
    tt_emit(t, v, n, group_of, every);
    const v3 zl = v3_add(v3_scale(zp, cos(DEG2RAD(phi0))), v3_scale(xp, sin(DEG2RAD(phi0))));
    const v3 xl = v3_cross(a, zl);

    /* source -> ldir: rows xl, a, zl; the origin goes to the axis point nearest it */
    const v3 q = v3_add(v3_scale(xp, qx), v3_scale(zp, qz));
    const v3 rows[3] = {xl, a, zl};
    t->source = m4_identity();
    for (int r = 0; r < 3; r++) {
        t->source.m[r][0] = rows[r].x;
        t->source.m[r][1] = rows[r].y;
        t->source.m[r][2] = rows[r].z;
        t->source.m[r][3] = -v3_dot(rows[r], q);
    }
cleanup:
    ldir_free(v);
    ldir_free(group_of);
    if (rc) turntable_free(t);
    return rc;
}
