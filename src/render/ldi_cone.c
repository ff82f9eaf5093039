/* ldi_cone.c: bounds on a view's back-face test (ldi.h, ldi_cone): a ball round its points and a
 * cone round its normals, so that a view whose every pixel faces away is skipped whole. */
#include "render/ldi_int.h"

#include <math.h>

/* ldi_cone_back's safety margin, relative to the eye's distance from the ball: the bound must say
 * "back" by more than this, far above the rounding of the per-pixel test (~1e-15 relative). */
#define LDI_CONE_MARGIN 1e-9
/* Cones wider than this cosine (~87 deg) are not worth a bound: they almost never cull. */
#define LDI_CONE_COS_MIN 0.05

/* Valid pixel (i, j) of v for the cone: its camera-space point, as the cull computes it, and its
 * normal in camera space (not unit; zero without normals). */
static void ldi_cone_pixel(const ldi_view *v, int i, int j, v3 *P, v3 *n)
{
    const cam *c = v->c;
    size_t p = (size_t)j * (size_t)c->w + (size_t)i;
    double d = v->depth[p];
    *P = v3_make((i + 0.5 - c->cx) / c->fx * d, (j + 0.5 - c->cy) / c->fy * d, d);
    *n = v3_make(0, 0, 0);
    if (v->normal) {
        const float *nw = v->normal + 3 * p;
        *n = ldi_mdir(&c->w2c, v3_make(nw[0], nw[1], nw[2]));
    }
}

int ldi_cone_compute(const ldi_view *v, ldi_cone *k, ldir_err *e)
{
    if (!v || !k) return err_set(e, LDIR_EUSAGE, NULL, 0, "ldi_cone_compute: NULL view or cone");
    int r[4] = {0, 0, 0, 0}, rc = ldi_view_rect(v, 0, r, e);
    if (rc) return rc;
    memset(k, 0, sizeof *k);
    v3 sa = v3_make(0, 0, 0), sp = sa, P, n;
    int usable = v->normal != NULL;
    /* pass 1: count, validate, sum the unit normals and points */
    for (int j = r[1]; j < r[3]; j++)
        for (int i = r[0]; i < r[2]; i++) {
            int ok = 0;
            if ((rc = ldi_pixel_valid(v, 0, i, j, &ok, e))) return rc;
            if (!ok) continue;
            ldi_cone_pixel(v, i, j, &P, &n);
            k->nvalid++;
            sp = v3_add(sp, P);
            if (!usable) continue;
            double l = sqrt(v3_dot(n, n));
            if (!(l > 0) || !isfinite(l)) usable = 0; /* the cull keeps such a pixel */
            else sa = v3_add(sa, v3_scale(n, 1.0 / l));
        }
    if (!k->nvalid) return 0;
    double la = sqrt(v3_dot(sa, sa));
    if (!usable || !(la > 0)) return 0;
    v3 a = v3_scale(sa, 1.0 / la), ctr = v3_scale(sp, 1.0 / (double)k->nvalid);
    double cmin = 1.0, r2 = 0.0;
    /* pass 2: the cone's half-angle and the ball's radius (pass 1 validated every pixel) */
    for (int j = r[1]; j < r[3]; j++)
        for (int i = r[0]; i < r[2]; i++) {
            int ok = 0;
            if ((rc = ldi_pixel_valid(v, 0, i, j, &ok, e))) return rc;
            if (!ok) continue;
            ldi_cone_pixel(v, i, j, &P, &n);
            v3 q = v3_sub(P, ctr);
            double qq = v3_dot(q, q);
            if (qq > r2) r2 = qq;
            double cs = v3_dot(n, a) / sqrt(v3_dot(n, n));
            if (cs < cmin) cmin = cs;
        }
    if (!(cmin > LDI_CONE_COS_MIN)) return 0;
    k->c[0] = ctr.x;
    k->c[1] = ctr.y;
    k->c[2] = ctr.z;
    k->r = sqrt(r2) * (1.0 + LDI_CONE_MARGIN); /* the sum's rounding: every point strictly inside */
    k->a[0] = a.x;
    k->a[1] = a.y;
    k->a[2] = a.z;
    /* loosened by the margin: every normal strictly inside */
    k->cos_t = cmin - LDI_CONE_MARGIN;
    k->sin_t = sqrt(1.0 - k->cos_t * k->cos_t);
    k->usable = 1;
    return 0;
}

/* The eye against cone k (camera vc): *l = |D|, D = E - c the eye from the ball's centre in the
 * view's camera space, *cphi = cos of the angle between D and the cone's axis. 0 when there is no
 * bound: unusable, the eye inside the ball, or not finite. Both bounds below: with unit normals
 * (the test's sign does not depend on a normal's length), n . (E - P) = n . D + n . (c - P), the
 * second term within +-r, and n . D between |D| cos(phi + theta) and |D| cos(max(0, phi - theta))
 * (phi the angle between a and D, theta the cone's half-angle). */
static int ldi_cone_eye(const ldi_cone *k, const cam *vc, const double eye[3], double *l, double *cphi)
{
    if (!k || !vc || !eye || !k->usable) return 0;
    v3 E = ldi_mpoint(&vc->w2c, v3_make(eye[0], eye[1], eye[2]));
    v3 D = v3_sub(E, v3_make(k->c[0], k->c[1], k->c[2]));
    *l = sqrt(v3_dot(D, D));
    if (!(*l > k->r) || !isfinite(*l)) return 0; /* the eye inside the ball (or NaN): no bound */
    double c = v3_dot(D, v3_make(k->a[0], k->a[1], k->a[2])) / *l;
    *cphi = c > 1.0 ? 1.0 : c < -1.0 ? -1.0 : c;
    return 1;
}

int ldi_cone_back(const ldi_cone *k, const cam *vc, const double eye[3])
{
    double l, cphi;
    if (!ldi_cone_eye(k, vc, eye, &l, &cphi)) return 0;
    /* phi <= theta: some normal may point at the eye */
    if (!(cphi < k->cos_t)) return 0;
    double sphi = sqrt(1.0 - cphi * cphi);
    double cdiff = cphi * k->cos_t + sphi * k->sin_t; /* cos(phi - theta), phi - theta in (0, pi] */
    /* all back: n . (E - P) <= l cos(phi - theta) + r below zero by the margin */
    return l * cdiff + k->r < -LDI_CONE_MARGIN * (l + k->r);
}

int ldi_cone_front(const ldi_cone *k, const cam *vc, const double eye[3])
{
    double l, cphi;
    if (!ldi_cone_eye(k, vc, eye, &l, &cphi)) return 0;
    if (!(cphi > -k->cos_t)) return 0; /* phi + theta >= pi: some normal may point away */
    double sphi = sqrt(1.0 - cphi * cphi);
    double csum = cphi * k->cos_t - sphi * k->sin_t; /* cos(phi + theta), phi + theta in [0, pi) */
    /* all front: n . (E - P) >= l cos(phi + theta) - r above zero by the margin */
    return l * csum - k->r > LDI_CONE_MARGIN * (l + k->r);
}
