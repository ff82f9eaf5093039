/* arc.c: sampling arcs (thesis 3.3.2, 3.3.3, appendix A): the occupancy primitive, a robust
 * bracketing solver, the closed-form quartic (derived in docs/sampling-arcs.md, plus appendix A as
 * printed) and a brute-force scan of the definition. See arc.h for the definition and the API. */
#include <float.h>
#include <math.h>
#include <string.h>

#include "core/vmath.h"
#include "prep/arc.h"

/* An end point must be this far (relative to R) inside the circle: on the circle the camera could
 * stand on the edge itself and the prime depth of an outward side tends to 0. */
#define ARC_EPS_INSIDE 1e-9
/* Edges shorter than this (relative to R) have no usable bisector direction. */
#define ARC_MIN_EDGE 1e-9
/* Bisection stops when the bracket is this narrow (rad), times min(1, Z0/R): ~1e-13 R on the
 * circle, finer for the tiny arcs of edges that hug the circle (their occupancy changes by O(1)
 * over O(Z0/R) rad). */
#define ARC_ANGLE_TOL 1e-13
/* Robust walk: first step relative to the arc's natural scale min(1, Z0/R) (the arc of an edge
 * hugging the circle is O(Z0/R) wide), growth factor, and the largest step (rad). The largest step
 * is the narrowest inadmissible gap the walk could jump over; the brute-force test checks that no
 * such gap exists on random edges at a finer resolution. */
#define ARC_STEP0_REL 1e-3
#define ARC_STEP_GROW 1.25
#define ARC_STEP_MAX 5e-3
/* Closed form: largest tau searched (tau = tan(offset / 2); 1e6 is within 2e-6 rad of the
 * antipode of the prime point, which is always strictly behind the edge's line). */
#define ARC_TAU_MAX 1e6
/* Rounding of the quartic: each coefficient is a short sum of products of a few rounded terms;
 * 32 unit roundoffs times the sum of the magnitudes bounds the error of evaluating it. */
#define ARC_GAMMA (32.0 * DBL_EPSILON)
/* Closed-form end points whose estimated angular error exceeds this are ill-conditioned. */
#define ARC_COND_MAX 1e-9
/* Unsquared check: at a root, min occupancy / prime occupancy must be 0.5 within this. */
#define ARC_VERIFY_TOL 1e-7
/* A quartic that comes this close (relative to its magnitude) to zero at a critical point inside
 * the arc has a near-double root: the sign test there is not trustworthy. */
#define ARC_NEAR_DOUBLE 1e-9

const char *arc_method_name(int method)
{
    switch (method) {
    case ARC_ROBUST: return "robust";
    case ARC_CLOSED: return "closed";
    case ARC_BRUTE: return "brute";
    default: return "?";
    }
}

int arc_edge_init(arc_edge *E, double R, double f, double s1, double t1, double s2, double t2,
                  ldir_err *e)
{
    memset(E, 0, sizeof *E);
    if (!isfinite(R) || R <= 0.0)
        return err_set(e, LDIR_ERANGE, NULL, 0, "arc: radius must be a finite number > 0, got %g", R);
    if (!isfinite(f) || f <= 0.0)
        return err_set(e, LDIR_ERANGE, NULL, 0, "arc: focal length must be a finite number > 0, got %g",
                       f);
    if (!isfinite(s1) || !isfinite(t1) || !isfinite(s2) || !isfinite(t2))
        return err_set(e, LDIR_EDEGENERATE, NULL, 0, "arc: edge coordinates must be finite");
    double ds = s2 - s1, dt = t2 - t1;
    double d0 = hypot(ds, dt);
    if (!(d0 > ARC_MIN_EDGE * R))
        return err_set(e, LDIR_EDEGENERATE, NULL, 0,
                       "arc: edge (%g,%g)-(%g,%g) has (almost) zero length: no bisector", s1, t1, s2,
                       t2);
    double lim = R * (1.0 - ARC_EPS_INSIDE);
    int out1 = hypot(s1, t1) >= lim, out2 = hypot(s2, t2) >= lim;
    if (out1 && out2)
        return err_set(e, LDIR_EDEGENERATE, NULL, 0,
                       "arc: edge (%g,%g)-(%g,%g) lies on or outside the sampling circle (R = %g)", s1,
                       t1, s2, t2, R);
    if (out1 || out2)
        return err_set(e, LDIR_EDEGENERATE, NULL, 0,
                       "arc: edge (%g,%g)-(%g,%g) reaches the sampling circle (R = %g): an end point "
                       "must lie strictly inside",
                       s1, t1, s2, t2, R);
    E->R = R;
    E->f = f;
    E->p1[0] = s1, E->p1[1] = t1;
    E->p2[0] = s2, E->p2[1] = t2;
    E->mid[0] = 0.5 * (s1 + s2), E->mid[1] = 0.5 * (t1 + t2);
    E->dir[0] = ds / d0, E->dir[1] = dt / d0;
    E->d0 = d0;
    E->dd = d0 / 10.0; /* A.3: delta_d = d0 / 10 */
    return 0;
}

/* The side's frame: u along the edge (flipped for side -1), n = left normal of u, so that the side
 * is always n > 0 and (u, n) is right-handed. */
static void arc_frame(const arc_edge *E, int side, double u[2], double n[2])
{
    LDIR_ASSERT(side == 1 || side == -1);
    u[0] = side * E->dir[0], u[1] = side * E->dir[1];
    n[0] = -u[1], n[1] = u[0];
}

/* A.3: the prime point is the bisector's intersection with the circle on the side. With
 * m = mid . n and c0 = R^2 - |mid|^2 > 0, |mid + z n| = R gives z^2 + 2 m z - c0 = 0. */
void arc_prime(const arc_edge *E, int side, double *phi0, double *z0, double *occ_prime)
{
    double u[2], n[2];
    arc_frame(E, side, u, n);
    double m = E->mid[0] * n[0] + E->mid[1] * n[1];
    double r = hypot(E->mid[0], E->mid[1]);
    double c0 = (E->R - r) * (E->R + r);
    double disc = sqrt(m * m + c0);
    double z = m <= 0.0 ? disc - m : c0 / (disc + m); /* no cancellation either way */
    double cs = E->mid[0] + z * n[0], ct = E->mid[1] + z * n[1];
    if (phi0) *phi0 = atan2(ct, cs);
    if (z0) *z0 = z;
    if (occ_prime) *occ_prime = E->f * E->dd / z;
}

/* Definition (3.3.3): perspective projection onto the plane at distance f perpendicular to the
 * axis C -> midpoint. With a unit axis a, a point X projects to f (a x v) / (a . v), v = X - C, so
 * a segment AB projects to f |vA x vB| / ((a . vA)(a . vB)) = f |vA x (B - A)| / (...): the same
 * number, without the cancellation of subtracting two projected coordinates (or two nearly equal
 * cross products) of a tiny segment. B - A = (P2 - P1) / 10 comes straight from the input. */
int arc_occupancy(const arc_edge *E, int side, double phi, double *occ_first, double *occ_last)
{
    *occ_first = *occ_last = 0.0;
    double u[2], n[2];
    arc_frame(E, side, u, n);
    double c[2] = {E->R * cos(phi), E->R * sin(phi)};
    double ms = E->mid[0] - c[0], mt = E->mid[1] - c[1];
    if (!(-(ms * n[0] + mt * n[1]) > 0.0)) return ARC_OCC_BACKSIDE;
    double ml = hypot(ms, mt);
    LDIR_ASSERT(ml > 0.0); /* the midpoint is strictly inside the circle */
    double a[2] = {ms / ml, mt / ml};
    double w[2] = {0.1 * (E->p2[0] - E->p1[0]), 0.1 * (E->p2[1] - E->p1[1])}; /* a tenth */
    /* outer ends of the critical segments and their inner ends, relative to the camera */
    double v1[2] = {E->p1[0] - c[0], E->p1[1] - c[1]}, v2[2] = {E->p2[0] - c[0], E->p2[1] - c[1]};
    double v1i[2] = {v1[0] + w[0], v1[1] + w[1]}, v2i[2] = {v2[0] - w[0], v2[1] - w[1]};
    double d1 = v1[0] * a[0] + v1[1] * a[1], d1i = v1i[0] * a[0] + v1i[1] * a[1];
    double d2 = v2[0] * a[0] + v2[1] * a[1], d2i = v2i[0] * a[0] + v2i[1] * a[1];
    if (!(d1 > 0.0 && d1i > 0.0 && d2 > 0.0 && d2i > 0.0)) return ARC_OCC_BEHIND;
    *occ_first = E->f * fabs(v1[0] * w[1] - v1[1] * w[0]) / (d1 * d1i);
    *occ_last = E->f * fabs(v2[0] * w[1] - v2[1] * w[0]) / (d2 * d2i);
    return ARC_OCC_OK;
}

static int arc_admissible_p(const arc_edge *E, int side, double phi, double occ_prime)
{
    double o1, o2;
    if (arc_occupancy(E, side, phi, &o1, &o2) != ARC_OCC_OK) return 0;
    return fmin(o1, o2) >= 0.5 * occ_prime;
}

int arc_admissible(const arc_edge *E, int side, double phi)
{
    double occ0;
    arc_prime(E, side, NULL, NULL, &occ0);
    return arc_admissible_p(E, side, phi, occ0);
}

/* Fill the common fields of a side from its prime point and its end offsets (rad, cw < 0 < ccw). */
static void arc_fill(const arc_edge *E, int side, int method, double cw, double ccw, arc_side *out)
{
    double phi0, z0, occ0;
    arc_prime(E, side, &phi0, &z0, &occ0);
    out->side = side;
    out->empty = 0;
    out->method = method;
    out->prime_deg = RAD2DEG(phi0);
    out->prime[0] = E->R * cos(phi0), out->prime[1] = E->R * sin(phi0);
    out->z0 = z0;
    out->occ_prime = occ0;
    LDIR_ASSERT(cw <= 0.0 && ccw >= 0.0 && ccw - cw < 2.0 * LDIR_PI);
    double a0 = phi0 + cw, a1 = phi0 + ccw;
    out->from_deg = ang_wrap_signed(RAD2DEG(a0), 360.0);
    out->to_deg = ang_wrap_signed(RAD2DEG(a1), 360.0);
    out->extent_deg = RAD2DEG(ccw - cw);
    out->from[0] = E->R * cos(a0), out->from[1] = E->R * sin(a0);
    out->to[0] = E->R * cos(a1), out->to[1] = E->R * sin(a1);
}

/* Bisect the admissibility predicate between offset `in` (admissible) and `out` (not). */
static double arc_bisect(const arc_edge *E, int side, double phi0, int dir, double occ0, double in,
                         double out)
{
    double z0;
    arc_prime(E, side, NULL, &z0, NULL);
    double tol = ARC_ANGLE_TOL * fmin(1.0, z0 / E->R);
    while (fabs(out - in) > tol) {
        double mid = 0.5 * (in + out);
        if (mid == in || mid == out) break;
        if (arc_admissible_p(E, side, phi0 + dir * mid, occ0)) in = mid;
        else out = mid;
    }
    return in;
}

/* One end of the robust solver: step outward from the prime point (growing steps), then bisect. */
static double arc_robust_end(const arc_edge *E, int side, double phi0, double z0, double occ0,
                             int dir)
{
    double step = ARC_STEP0_REL * fmin(1.0, z0 / E->R);
    double in = 0.0, out;
    for (;;) {
        double tr = in + step;
        if (tr >= LDIR_PI) { out = LDIR_PI; break; } /* the antipode is behind the edge's line */
        if (!arc_admissible_p(E, side, phi0 + dir * tr, occ0)) { out = tr; break; }
        in = tr;
        step = fmin(step * ARC_STEP_GROW, ARC_STEP_MAX);
    }
    return arc_bisect(E, side, phi0, dir, occ0, in, out);
}

void arc_side_robust(const arc_edge *E, int side, arc_side *out)
{
    memset(out, 0, sizeof *out);
    double phi0, z0, occ0;
    arc_prime(E, side, &phi0, &z0, &occ0);
    LDIR_ASSERT(arc_admissible_p(E, side, phi0, occ0));
    double ccw = arc_robust_end(E, side, phi0, z0, occ0, +1);
    double cw = arc_robust_end(E, side, phi0, z0, occ0, -1);
    arc_fill(E, side, ARC_ROBUST, -cw, ccw, out);
}

void arc_side_brute(const arc_edge *E, int side, long n, arc_side *out)
{
    memset(out, 0, sizeof *out);
    LDIR_ASSERT(n >= 16);
    double phi0, z0, occ0;
    arc_prime(E, side, &phi0, &z0, &occ0);
    double h = 2.0 * LDIR_PI / (double)n, end[2];
    for (int k = 0; k < 2; k++) {
        int dir = k == 0 ? 1 : -1;
        long i = 1;
        while (i * h < LDIR_PI && arc_admissible_p(E, side, phi0 + dir * (double)i * h, occ0)) i++;
        double o = fmin((double)i * h, LDIR_PI);
        end[k] = arc_bisect(E, side, phi0, dir, occ0, (double)(i - 1) * h, o);
    }
    arc_fill(E, side, ARC_BRUTE, -end[1], end[0], out);
}

/* ---- closed form (docs/sampling-arcs.md, "The quartic") ---------------------------------- */

/* Polynomials are coefficient arrays, c[i] multiplies tau^i. */
static double arc_poly_eval(const double *c, int deg, double x)
{
    double r = c[deg];
    for (int i = deg - 1; i >= 0; i--) r = r * x + c[i];
    return r;
}

static void arc_poly_mul2(const double *a, const double *b, double *r) /* quadratic x quadratic */
{
    for (int i = 0; i < 5; i++) r[i] = 0.0;
    for (int i = 0; i < 3; i++)
        for (int j = 0; j < 3; j++) r[i + j] += a[i] * b[j];
}

/* Bisect p between lo and hi where p(lo), p(hi) have strictly opposite signs: converges to the
 * neighbouring doubles, which is as good as the polynomial's values allow. */
static double arc_poly_bisect(const double *c, int deg, double lo, double hi)
{
    double flo = arc_poly_eval(c, deg, lo);
    for (int it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi);
        if (mid <= lo || mid >= hi) break;
        double fm = arc_poly_eval(c, deg, mid);
        if (fm == 0.0) return mid;
        if ((fm < 0.0) == (flo < 0.0)) lo = mid, flo = fm;
        else hi = mid;
    }
    return 0.5 * (lo + hi);
}

/* Real roots of a polynomial of degree <= 4 in [lo, hi], ascending. The roots of the derivative
 * split the interval into monotone pieces; each holds at most one root, found by bisection. */
static int arc_poly_roots(const double *c, int deg, double lo, double hi, double *roots)
{
    while (deg > 0 && c[deg] == 0.0) deg--;
    if (deg <= 0) return 0;
    if (deg == 1) {
        double r = -c[0] / c[1];
        if (r >= lo && r <= hi) { roots[0] = r; return 1; }
        return 0;
    }
    double d[4], crit[4];
    for (int i = 0; i < deg; i++) d[i] = (i + 1) * c[i + 1];
    int nc = arc_poly_roots(d, deg - 1, lo, hi, crit);
    double pts[6];
    int np = 0;
    pts[np++] = lo;
    for (int i = 0; i < nc; i++)
        if (crit[i] > pts[np - 1] && crit[i] < hi) pts[np++] = crit[i];
    pts[np++] = hi;
    int nr = 0;
    for (int i = 0; i + 1 < np; i++) {
        double f0 = arc_poly_eval(c, deg, pts[i]), f1 = arc_poly_eval(c, deg, pts[i + 1]);
        if (f0 == 0.0) {
            if (nr == 0 || roots[nr - 1] != pts[i]) roots[nr++] = pts[i];
        } else if (f1 != 0.0 && (f0 < 0.0) != (f1 < 0.0)) {
            roots[nr++] = arc_poly_bisect(c, deg, pts[i], pts[i + 1]);
        }
    }
    if (arc_poly_eval(c, deg, hi) == 0.0 && (nr == 0 || roots[nr - 1] != hi)) roots[nr++] = hi;
    LDIR_ASSERT(nr <= deg);
    return nr;
}

/* The quartics of one side in tau = tan((phi - phi0) / 2), with magnitude polynomials for the
 * rounding bound. */
typedef struct arc_quartics {
    double pr[5], pl[5];   /* last / first critical segment at half occupancy */
    double mpr[5], mpl[5]; /* sums of |terms| of each coefficient */
} arc_quartics;

/* Rational circle C(tau) = (C0 (1 - tau^2) + 2 tau C0perp) / (1 + tau^2); w = 1 + tau^2. With
 * p = C - mid = (x, y) in the side frame and rho^2 = |p|^2 = c0 - 2 mid . p on the circle (so
 * linear in p), the last critical segment's occupancy equals half the prime's where
 *     (rho^2 - b x)(rho^2 - a x) = 2 Z0 y rho^2,   a = d0/2, b = a - d0/10,
 * and the first's with x -> -x. Times w^2 both become quartics in tau, in units of R. */
static void arc_build_quartics(const arc_edge *E, int side, arc_quartics *q)
{
    double u[2], n[2], phi0, z0;
    arc_frame(E, side, u, n);
    arc_prime(E, side, &phi0, &z0, NULL);
    double R = E->R;
    double mid[2] = {E->mid[0] / R, E->mid[1] / R};
    double c0s = cos(phi0), c0t = sin(phi0), Z = z0 / R;
    double r = hypot(mid[0], mid[1]);
    double c0 = (1.0 - r) * (1.0 + r);
    double a = 0.5 * E->d0 / R, b = a - E->dd / R;
    double sm = mid[0] * u[0] + mid[1] * u[1], tm = mid[0] * n[0] + mid[1] * n[1];
    /* coefficients of w p: k0 = C0 - mid = Z0 n exactly, k1 = 2 C0perp, k2 = -C0 - mid */
    double k1[2] = {-2.0 * c0t, 2.0 * c0s}, k2[2] = {-c0s - mid[0], -c0t - mid[1]};
    double X[3] = {0.0, k1[0] * u[0] + k1[1] * u[1], k2[0] * u[0] + k2[1] * u[1]};
    double Y[3] = {Z, k1[0] * n[0] + k1[1] * n[1], k2[0] * n[0] + k2[1] * n[1]};
    double mX[3] = {0.0, fabs(k1[0] * u[0]) + fabs(k1[1] * u[1]), fabs(k2[0] * u[0]) + fabs(k2[1] * u[1])};
    double mY[3] = {Z, fabs(k1[0] * n[0]) + fabs(k1[1] * n[1]), fabs(k2[0] * n[0]) + fabs(k2[1] * n[1])};
    double W[3], mW[3];
    W[0] = Z * Z; /* c0 - 2 tm Z0 = Z0^2 by the prime's quadratic */
    mW[0] = Z * Z;
    for (int i = 1; i < 3; i++) {
        W[i] = (i == 2 ? c0 : 0.0) - 2.0 * (sm * X[i] + tm * Y[i]);
        mW[i] = (i == 2 ? 1.0 + r * r : 0.0) + 2.0 * (fabs(sm) * mX[i] + fabs(tm) * mY[i]);
    }
    double f1[3], f2[3], g1[3], g2[3], mf1[3], mf2[3], zy[3], mzy[3];
    for (int i = 0; i < 3; i++) {
        f1[i] = W[i] - b * X[i], f2[i] = W[i] - a * X[i];
        g1[i] = W[i] + b * X[i], g2[i] = W[i] + a * X[i];
        mf1[i] = mW[i] + b * mX[i], mf2[i] = mW[i] + a * mX[i];
        zy[i] = 2.0 * Z * Y[i], mzy[i] = 2.0 * Z * mY[i];
    }
    double t1[5], t2[5];
    arc_poly_mul2(zy, W, t2);
    arc_poly_mul2(f1, f2, t1);
    for (int i = 0; i < 5; i++) q->pr[i] = t1[i] - t2[i];
    arc_poly_mul2(g1, g2, t1);
    for (int i = 0; i < 5; i++) q->pl[i] = t1[i] - t2[i];
    arc_poly_mul2(mf1, mf2, t1);
    arc_poly_mul2(mzy, mW, t2);
    for (int i = 0; i < 5; i++) q->mpr[i] = q->mpl[i] = t1[i] + t2[i];
}

/* Estimated angular error of a root tau of p: rounding bound / |p'|, mapped by dphi/dtau. */
static double arc_root_cond(const double *p, const double *mp, double tau)
{
    double d[4];
    for (int i = 0; i < 4; i++) d[i] = (i + 1) * p[i + 1];
    double dp = fabs(arc_poly_eval(d, 3, tau));
    double bound = ARC_GAMMA * arc_poly_eval(mp, 4, fabs(tau));
    if (!(dp > 0.0)) return LDIR_PI;
    return fmin(LDIR_PI, 2.0 * bound / dp / (1.0 + tau * tau));
}

/* 1 if p comes within its rounding (times a margin) of zero at a critical point in (lo, hi). */
static int arc_near_double(const double *p, const double *mp, double lo, double hi)
{
    double d[4], crit[3];
    for (int i = 0; i < 4; i++) d[i] = (i + 1) * p[i + 1];
    int nc = arc_poly_roots(d, 3, lo, hi, crit);
    for (int i = 0; i < nc; i++) {
        double v = fabs(arc_poly_eval(p, 4, crit[i]));
        if (v <= ARC_NEAR_DOUBLE * arc_poly_eval(mp, 4, fabs(crit[i]))) return 1;
    }
    return 0;
}

void arc_side_closed(const arc_edge *E, int side, arc_side *out)
{
    arc_quartics q;
    arc_build_quartics(E, side, &q);
    double phi0, z0, occ0;
    arc_prime(E, side, &phi0, &z0, &occ0);
    /* Nearest root of either quartic on each side of tau = 0 (the prime point, where both are
     * -Z0^4 < 0). Inside the admissible set no root is spurious: the quartics are w^4 times the
     * unsquared conditions there. */
    double end[2] = {ARC_TAU_MAX, -ARC_TAU_MAX}; /* ccw (tau > 0), cw (tau < 0) */
    int from[2] = {-1, -1};
    for (int k = 0; k < 2; k++) {
        const double *p = k == 0 ? q.pr : q.pl;
        double roots[4];
        int nr = arc_poly_roots(p, 4, -ARC_TAU_MAX, ARC_TAU_MAX, roots);
        for (int i = 0; i < nr; i++) {
            if (roots[i] > 0.0 && roots[i] < end[0]) end[0] = roots[i], from[0] = k;
            if (roots[i] < 0.0 && roots[i] > end[1]) end[1] = roots[i], from[1] = k;
        }
    }
    int ill = 0;
    double cond = 0.0, off[2];
    for (int j = 0; j < 2; j++) {
        if (from[j] < 0) { ill = 1; cond = LDIR_PI; off[j] = 0.0; continue; }
        const double *p = from[j] == 0 ? q.pr : q.pl, *mp = from[j] == 0 ? q.mpr : q.mpl;
        double c = arc_root_cond(p, mp, end[j]);
        cond = fmax(cond, c);
        if (c > ARC_COND_MAX) ill = 1;
        off[j] = 2.0 * atan(end[j]);
        /* unsquared check: the end point sees the edge from the front, all in front of the
         * camera, with the critical segment at half its prime occupancy */
        double o1, o2;
        int st = arc_occupancy(E, side, phi0 + off[j], &o1, &o2);
        if (st != ARC_OCC_OK || fabs(fmin(o1, o2) / occ0 - 0.5) > ARC_VERIFY_TOL) ill = 1;
        /* it must be a crossing: just beyond it the point is no longer admissible */
        double beyond = off[j] + (j == 0 ? 1.0 : -1.0) * fmax(1e-9, 1e-7 * fabs(off[j]));
        if (arc_admissible_p(E, side, phi0 + beyond, occ0)) ill = 1;
    }
    if (!ill && (arc_near_double(q.pr, q.mpr, end[1], end[0]) ||
                 arc_near_double(q.pl, q.mpl, end[1], end[0])))
        ill = 1;
    if (ill) {
        arc_side_robust(E, side, out);
        out->ill_conditioned = 1;
        out->cond_rad = cond;
        return;
    }
    memset(out, 0, sizeof *out);
    arc_fill(E, side, ARC_CLOSED, off[1], off[0], out);
    out->cond_rad = cond;
}

/* ---- both sides -------------------------------------------------------------------------- */

int arc_solve_method(double R, double f, double s1, double t1, double s2, double t2, int method,
                     long brute_n, arc_result *out, ldir_err *e)
{
    memset(out, 0, sizeof *out);
    out->side[0].side = 1, out->side[1].side = -1;
    out->side[0].empty = out->side[1].empty = 1;
    arc_edge E;
    int rc = arc_edge_init(&E, R, f, s1, t1, s2, t2, e);
    if (rc) return rc;
    if (brute_n <= 0) brute_n = ARC_BRUTE_DEFAULT_N;
    if (brute_n < 16) brute_n = 16;
    for (int k = 0; k < 2; k++) {
        int side = k == 0 ? 1 : -1;
        switch (method) {
        case ARC_CLOSED: arc_side_closed(&E, side, &out->side[k]); break;
        case ARC_BRUTE: arc_side_brute(&E, side, brute_n, &out->side[k]); break;
        default: arc_side_robust(&E, side, &out->side[k]); break;
        }
    }
    return 0;
}

int arc_solve(double R, double f, double s1, double t1, double s2, double t2, arc_result *out,
              ldir_err *e)
{
    return arc_solve_method(R, f, s1, t1, s2, t2, ARC_ROBUST, 0, out, e);
}

/* ---- appendix A as printed --------------------------------------------------------------- */

/* A.4 (left, right = 0) and A.5 (right = 1): K, M, N, P1, P2, P3 and the quartic in t' exactly as
 * printed, in the edge frame (s along the edge). Printed typos are taken literally: A.4's t'
 * coefficient starts "2Mn t0^2" (read M*N*t0^2), A.5's "2MN s0 t0^2". */
static void arc_printed_coef(double R, double f, double s1, double t1, double s2, double t2,
                             int right, double *coef, double *z0o, double *t0o)
{
    double d0 = hypot(s2 - s1, t2 - t1), Dd = d0 / 10.0;
    double s0 = 0.5 * (s1 + s2);
    double Z0 = 0.5 * (t1 + t2) - sqrt(fmax(0.0, R * R - s0 * s0)); /* A.3 as printed */
    double t0 = 0.5 * (t1 + t2) - Z0;
    double ds = d0 / 2.0 - Dd, Ddp = f / Z0 * Dd;
    double K, M, N, P1, P2, P3, c1lead;
    if (!right) {
        K = (ds - 2 * s0) * (2 * s0 * f - f * ds - Z0 * Ddp);
        M = 4 * f * ds * t0 - 8 * f * s0 * t0 + 4 * f * ds * Z0 - 4 * f * s0 * Z0 + 2 * Z0 * Ddp * (Z0 + t0);
        N = 4 * f * ds * t0 * t0 + 2 * f * ds * Z0 * Z0 + 4 * f * ds * Z0 * t0 - 4 * f * s0 * Z0 * t0 -
            8 * s0 * f * t0 * t0 + Z0 * Ddp * (t0 * t0 + (Z0 + t0) * (Z0 + t0));
        P1 = -4 * f * t0 * (Z0 + t0);
        P2 = 8 * f * t0 * t0 * t0 + 8 * f * t0 * t0 * Z0 - 2 * f * Z0 * Z0 * Z0;
        P3 = (t0 * t0 + (Z0 + t0) * (Z0 + t0)) * (f * Z0 * Z0 - 2 * f * t0 * t0);
        c1lead = 2 * M * N * t0 * t0;
    } else {
        K = (ds + 2 * s0) * (2 * s0 * f + f * ds + Z0 * Ddp);
        M = 4 * f * ds * t0 + 8 * f * s0 * t0 + 4 * f * ds * Z0 + 4 * f * s0 * Z0 + 2 * Z0 * Ddp * (Z0 + t0);
        N = 4 * f * ds * t0 * t0 + 2 * f * ds * Z0 * Z0 + 4 * f * ds * Z0 * t0 + 4 * f * s0 * Z0 * t0 +
            8 * s0 * f * t0 * t0 + Z0 * Ddp * (t0 * t0 + (Z0 + t0) * (Z0 + t0));
        P1 = 4 * f * t0 * (Z0 + t0);
        P2 = 2 * f * Z0 * Z0 * Z0 - 8 * f * t0 * t0 * t0 - 8 * f * t0 * t0 * Z0;
        P3 = (t0 * t0 + (Z0 + t0) * (Z0 + t0)) * (2 * f * t0 * t0 - f * Z0 * Z0);
        c1lead = 2 * M * N * s0 * t0 * t0;
    }
    double t02 = t0 * t0;
    coef[4] = M * M + K * K + P1 * P1 - 2 * K * P1;
    coef[3] = 2 * P1 * P2 - 2 * M * N - 2 * M * K * s0 - 2 * K * P2 - 2 * M * P1 * s0;
    coef[2] = 2 * K * P1 * t02 - 2 * K * P3 + 4 * K * P1 * s0 * s0 + 2 * P1 * P3 + P2 * P2 + N * N -
              2 * K * K * t02 + 2 * K * N * s0 - M * M * t02 + 2 * s0 * N * P1 - 2 * s0 * M * P2;
    coef[1] = c1lead + 2 * K * M * s0 * t02 + 2 * P2 * P3 + 4 * K * P2 * s0 * s0 + 2 * K * P2 * t02 +
              2 * s0 * N * P2 - 2 * s0 * M * P3;
    coef[0] = 2 * s0 * N * P3 - N * N * t02 - 2 * K * N * s0 * t02 + K * K * t02 * t02 + P3 * P3 +
              4 * K * P3 * s0 * s0 + 2 * K * P3 * t02;
    *z0o = Z0;
    *t0o = t0;
}

int arc_thesis_printed(double R, double f, double s1, double t1, double s2, double t2,
                       arc_printed_end *left, arc_printed_end *right, ldir_err *e)
{
    memset(left, 0, sizeof *left);
    memset(right, 0, sizeof *right);
    arc_edge E;
    int rc = arc_edge_init(&E, R, f, s1, t1, s2, t2, e);
    if (rc) return rc;
    /* A.1: rotate so the edge runs along +s; t is then the same for both end points */
    double u[2] = {E.dir[0], E.dir[1]}, n[2] = {-E.dir[1], E.dir[0]};
    double es1 = s1 * u[0] + t1 * u[1], es2 = s2 * u[0] + t2 * u[1];
    double et = 0.5 * ((s1 * n[0] + t1 * n[1]) + (s2 * n[0] + t2 * n[1]));
    double occ0[2];
    arc_prime(&E, 1, NULL, NULL, &occ0[0]);
    arc_prime(&E, -1, NULL, NULL, &occ0[1]);
    for (int k = 0; k < 2; k++) {
        arc_printed_end *pe = k == 0 ? left : right;
        arc_printed_coef(R, f, es1, et, es2, et, k, pe->coef, &pe->z0, &pe->t0);
        double roots[4];
        int nr = arc_poly_roots(pe->coef, 4, -R, R, roots);
        for (int i = 0; i < nr; i++) {
            double tt = roots[i], ss = sqrt(fmax(0.0, R * R - tt * tt));
            for (int sg = -1; sg <= 1; sg += 2) {
                double ps = sg * ss * u[0] + tt * n[0], pt = sg * ss * u[1] + tt * n[1];
                int j = pe->npoints++;
                pe->point[j][0] = ps, pe->point[j][1] = pt;
                int side = (ps - E.mid[0]) * n[0] + (pt - E.mid[1]) * n[1] > 0.0 ? 1 : -1;
                double o1, o2;
                if (arc_occupancy(&E, side, atan2(pt, ps), &o1, &o2) == ARC_OCC_OK)
                    pe->ratio[j] = fmin(o1, o2) / occ0[side == 1 ? 0 : 1];
                else
                    pe->ratio[j] = -1.0;
            }
        }
    }
    return 0;
}
