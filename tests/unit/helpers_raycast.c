/* helpers_raycast.c: a tiny CPU ray caster of analytic shapes (helpers_raycast.h). */
#include "helpers_raycast.h"

#include <math.h>

rc_shape rc_rect(v3 c, v3 n, v3 u, double hu, double hv)
{
    rc_shape s = {.kind = RC_RECT, .a = c, .n = v3_norm(n), .u = v3_norm(u), .hu = hu, .hv = hv};
    s.v = v3_norm(v3_cross(s.n, s.u));
    return s;
}

static int rc_sphere(v3 o, v3 d, v3 c, double r, double *t, v3 *n)
{
    v3 oc = v3_sub(o, c);
    double b = v3_dot(oc, d), cc = v3_dot(oc, oc) - r * r, disc = b * b - cc;
    if (disc < 0) return 0;
    double s = -b - sqrt(disc);
    if (s <= RC_EPS) return 0;
    *t = s;
    *n = v3_scale(v3_sub(v3_add(o, v3_scale(d, s)), c), 1.0 / r);
    return 1;
}

/* Slabs: the entry is the latest of the three axes' entries. */
static int rc_box(v3 o, v3 d, v3 lo, v3 hi, double *t, v3 *n, int *face)
{
    double oo[3] = {o.x, o.y, o.z}, dd[3] = {d.x, d.y, d.z}, l[3] = {lo.x, lo.y, lo.z},
           h[3] = {hi.x, hi.y, hi.z};
    double tmin = -1e300, tmax = 1e300;
    int axis = -1, side = 0;
    for (int k = 0; k < 3; k++) {
        if (fabs(dd[k]) < 1e-300) {
            if (oo[k] < l[k] || oo[k] > h[k]) return 0;
            continue;
        }
        double t0 = (l[k] - oo[k]) / dd[k], t1 = (h[k] - oo[k]) / dd[k];
        int sd = 0; /* entering through the min face */
        if (t0 > t1) {
            double tmp = t0;
            t0 = t1;
            t1 = tmp;
            sd = 1;
        }
        if (t0 > tmin) tmin = t0, axis = k, side = sd;
        if (t1 < tmax) tmax = t1;
    }
    if (tmin > tmax || tmin <= RC_EPS || axis < 0) return 0;
    *t = tmin;
    double nn[3] = {0, 0, 0};
    nn[axis] = side ? 1 : -1;
    *n = v3_make(nn[0], nn[1], nn[2]);
    *face = 2 * axis + side;
    return 1;
}

static int rc_capsule(v3 o, v3 d, v3 a, v3 b, double r, double *t, v3 *n)
{
    double best = 1e300;
    v3 bn = {0, 0, 0};
    double tt;
    v3 nn;
    if (rc_sphere(o, d, a, r, &tt, &nn) && tt < best) best = tt, bn = nn;
    if (rc_sphere(o, d, b, r, &tt, &nn) && tt < best) best = tt, bn = nn;
    /* body: |(p - a) - ((p - a).w) w| = r with p = o + t d, w the unit axis */
    v3 ax = v3_sub(b, a);
    double len = v3_len(ax);
    v3 w = v3_scale(ax, 1.0 / len);
    v3 oa = v3_sub(o, a);
    v3 dp = v3_sub(d, v3_scale(w, v3_dot(d, w))), op = v3_sub(oa, v3_scale(w, v3_dot(oa, w)));
    double qa = v3_dot(dp, dp), qb = 2 * v3_dot(dp, op), qc = v3_dot(op, op) - r * r;
    double disc = qb * qb - 4 * qa * qc;
    if (qa > 0 && disc >= 0) {
        double s = (-qb - sqrt(disc)) / (2 * qa);
        double hh = v3_dot(v3_add(oa, v3_scale(d, s)), w);
        if (s > RC_EPS && hh >= 0 && hh <= len && s < best) {
            best = s;
            v3 q = v3_sub(v3_add(oa, v3_scale(d, s)), v3_scale(w, hh));
            bn = v3_scale(q, 1.0 / r);
        }
    }
    if (best >= 1e300) return 0;
    *t = best;
    *n = bn;
    return 1;
}

static int rc_cyl(v3 o, v3 d, const rc_shape *s, double *t, v3 *n)
{
    double ox = o.x - s->a.x, oz = o.z - s->a.z;
    double qa = d.x * d.x + d.z * d.z, qb = 2 * (ox * d.x + oz * d.z), qc = ox * ox + oz * oz - s->r * s->r;
    double disc = qb * qb - 4 * qa * qc;
    if (qa <= 0 || disc < 0) return 0;
    double tt = (-qb - sqrt(disc)) / (2 * qa);
    double y = o.y + tt * d.y;
    if (tt <= RC_EPS || y < s->a.y || y > s->b.y) return 0;
    *t = tt;
    *n = v3_make((ox + tt * d.x) / s->r, 0, (oz + tt * d.z) / s->r);
    return 1;
}

static int rc_rect_hit(v3 o, v3 d, const rc_shape *s, double *t, v3 *n)
{
    double den = v3_dot(d, s->n);
    if (fabs(den) < 1e-12) return 0;
    double tt = v3_dot(v3_sub(s->a, o), s->n) / den;
    if (tt <= RC_EPS) return 0;
    v3 q = v3_sub(v3_add(o, v3_scale(d, tt)), s->a);
    if (fabs(v3_dot(q, s->u)) > s->hu || fabs(v3_dot(q, s->v)) > s->hv) return 0;
    *t = tt;
    *n = den < 0 ? s->n : v3_scale(s->n, -1);
    return 1;
}

int rc_hit(v3 o, v3 d, const rc_shape *s, double *t, v3 *n, int *face)
{
    *face = 0;
    switch (s->kind) {
    case RC_SPHERE: return rc_sphere(o, d, s->a, s->r, t, n);
    case RC_BOX: return rc_box(o, d, s->a, s->b, t, n, face);
    case RC_CAPSULE: return rc_capsule(o, d, s->a, s->b, s->r, t, n);
    case RC_CYL: return rc_cyl(o, d, s, t, n);
    case RC_RECT: return rc_rect_hit(o, d, s, t, n);
    }
    return 0;
}

int rc_cast(const rc_shape *sh, int nsh, v3 o, v3 d, double *t, v3 *n, int *face)
{
    double best = 1e300;
    v3 bn = {0, 0, 0};
    int id = -1, bf = 0;
    for (int k = 0; k < nsh; k++) {
        double tk;
        v3 nk;
        int fk;
        if (rc_hit(o, d, &sh[k], &tk, &nk, &fk) && tk < best) best = tk, bn = nk, id = k, bf = fk;
    }
    if (id < 0) return -1;
    *t = best;
    *n = bn;
    *face = bf;
    return id;
}
