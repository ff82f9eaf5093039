/* recon.c: crack-free reconstruction (issue 4): samples splatted as the projected footprint of
 * their source pixel, from the warp's local Jacobian (recon.h has the maths), in McMillan's order.
 *
 * Why footprints from the Jacobian rather than micro-quads or hole filling: the incremental warp
 * already has everything the Jacobian needs (T's columns, u, v, 1 / h2), so a footprint costs about
 * twenty multiply-adds and stays in McMillan's order without a z-buffer; micro-quads would need a
 * scan conversion per LDI pixel and a neighbour search in the warp. The footprint's size comes
 * from how the surface was sampled (ldi.h: the source pixel's cell, with its disparity slope so that
 * parallax is part of the Jacobian), so cracks are closed where the sampling says the surface
 * continues, and nowhere else: the surface's edge grows by at most the footprint. */
#include "render/recon.h"

#include <math.h>
#include <string.h>

#include "core/alloc.h"

/* floor for |x| well inside the long range (callers bound x by the frame size plus the cap). */
static inline long recon_floor(double x)
{
    long t = (long)x;
    return t - (x < (double)t);
}

/* A sample's footprint in the output before it is rounded to pixels: half-extents (hu, hv),
 * capped, the box's centre (bu, bv), and the pixel (fu, fv) containing (u, v). */
typedef struct recon_geo {
    double hu, hv, bu, bv;
    long fu, fv;
    int sub; /* a side below 1/2 (ldi.h "Occlusion edges"): RECON_BLEND's containing pixel is weak */
    double jxu, jxv, jyu, jyv; /* the Jacobian: d(u, v)/dx = (jxu, jxv), d(u, v)/dy = (jyu, jyv) */
} recon_geo;

/* The footprint of a sample at (u, v) with 1 / h2 = inv and footprint f (ldi.h, LDI_FOOT_N floats):
 * the half-extents from the Jacobian, the centre (u, v) moved by the footprint's centre offset
 * (ox, oy) through the Jacobian. Returns 0 when neither the box nor (u, v) meets [lo, ow) x
 * [lo, oh), or u, v are not finite (lo = 0 for a frame). */
static inline __attribute__((always_inline)) int recon_geom(const double T[3][4], double u, double v, double inv,
                                                            const float *f, double lo, double ow, double oh,
                                                            recon_geo *g)
{
    const double maxh = 0.5 * RECON_MAX_FOOT;
    double gx = f[2], gy = f[3];
    double cx = T[2][0] + gx * T[2][3], cy = T[2][1] + gy * T[2][3];
    double jxu = (T[0][0] + gx * T[0][3] - u * cx) * inv, jxv = (T[1][0] + gx * T[1][3] - v * cx) * inv;
    double jyu = (T[0][1] + gy * T[0][3] - u * cy) * inv, jyv = (T[1][1] + gy * T[1][3] - v * cy) * inv;
    double hu = fabs(jxu) * f[0] + fabs(jyu) * f[1] + RECON_PAD;
    double hv = fabs(jxv) * f[0] + fabs(jyv) * f[1] + RECON_PAD;
    if (!(hu <= maxh)) hu = maxh; /* also NaN */
    if (!(hv <= maxh)) hv = maxh;
    /* The centre offset through the Jacobian. |ox| <= ex - 1/2 (ldi.h) keeps (u, v) inside the box
     * by at least half an LDI pixel's image; the clamp keeps that true after the cap (and NaN
     * out), so the box and the containing pixel below form one contiguous range. */
    double du = jxu * f[4] + jyu * f[5], dv = jxv * f[4] + jyv * f[5];
    if (!(fabs(du) <= hu - RECON_PAD)) du = du > 0 ? hu - RECON_PAD : du < 0 ? RECON_PAD - hu : 0;
    if (!(fabs(dv) <= hv - RECON_PAD)) dv = dv > 0 ? hv - RECON_PAD : dv < 0 ? RECON_PAD - hv : 0;
    double bu = u + du, bv = v + dv;
    int in_box = bu + hu > lo && bu - hu < ow && bv + hv > lo && bv - hv < oh;
    int in_pt = u >= lo && u < ow && v >= lo && v < oh;
    /* rejects NaN and anything far outside, so the conversions stay in range (|u - bu| < hu) */
    if (!in_box && !in_pt) return 0;
    g->hu = hu;
    g->hv = hv;
    g->bu = bu;
    g->bv = bv;
    g->jxu = jxu;
    g->jxv = jxv;
    g->jyu = jyu;
    g->jyv = jyv;
    g->sub = f[0] < 0.5f || f[1] < 0.5f;
    g->fu = recon_floor(u); /* the containing pixel, as the point warp */
    g->fv = recon_floor(v);
    return 1;
}

/* The pixel centres i + 0.5 in [bu - hu, bu + hu), i = ceil(bu - hu - 0.5) .. ceil(bu + hu - 0.5) -
 * 1 (v likewise): g's box [b[0], b[1]) x [b[2], b[3]) alone (unclipped; may be empty). */
static inline __attribute__((always_inline)) void recon_geo_box_strict(const recon_geo *g, long b[4])
{
    b[0] = -recon_floor(-(g->bu - g->hu - 0.5));
    b[1] = -recon_floor(-(g->bu + g->hu - 0.5));
    b[2] = -recon_floor(-(g->bv - g->hv - 0.5));
    b[3] = -recon_floor(-(g->bv + g->hv - 0.5));
}

/* The pixel box of g (unclipped): recon_geo_box_strict's, and always the containing pixel
 * (fu, fv). */
static inline __attribute__((always_inline)) void recon_geo_box(const recon_geo *g, long b[4])
{
    recon_geo_box_strict(g, b);
    if (g->fu < b[0]) b[0] = g->fu;
    if (g->fu + 1 > b[1]) b[1] = g->fu + 1;
    if (g->fv < b[2]) b[2] = g->fv;
    if (g->fv + 1 > b[3]) b[3] = g->fv + 1;
}

/* 1 when recon_geo_box(g) is the single pixel (fu, fv), decided on the same doubles without the
 * four conversions (the common case: most samples of a dense LDI, and the conversions are the
 * tail of the kernel's dependency chain). For integer n, ceil(y) >= n iff y > n - 1 and
 * ceil(y) <= n iff y <= n, exactly; fu - 1 and fu + 1 are exact in double. So this is
 * b[0] >= fu && b[1] <= fu + 1 (and v likewise), i.e. b[1] - b[0] == 1 after the union. */
static inline __attribute__((always_inline)) int recon_geo_one(const recon_geo *g)
{
    double fu = (double)g->fu, fv = (double)g->fv;
    if (g->sub) return 0; /* RECON_BLEND tells its box from its containing pixel: the general path */
    return (g->bu - g->hu - 0.5 > fu - 1) & (g->bu + g->hu - 0.5 <= fu + 1) & (g->bv - g->hv - 0.5 > fv - 1) &
           (g->bv + g->hv - 0.5 <= fv + 1);
}

/* The output pixel box [b[0], b[1]) x [b[2], b[3]) of a sample (recon_geom, recon_geo_box); h = its
 * half-extents (hu, hv) and the box's centre (h[2], h[3]). Returns 0 as recon_geom. */
static inline __attribute__((always_inline)) int recon_box(const double T[3][4], double u, double v, double inv,
                                                           const float *f, double lo, double ow, double oh,
                                                           long b[4], double h[4])
{
    recon_geo g;
    if (!recon_geom(T, u, v, inv, f, lo, ow, oh, &g)) return 0;
    recon_geo_box(&g, b);
    h[0] = g.hu;
    h[1] = g.hv;
    h[2] = g.bu;
    h[3] = g.bv;
    return 1;
}

/* RECON_BLEND's frame during the pass (recon.h): rgb = sum w c, a = W = sum w (0: empty), z = sum w Z
 * (Z the output camera depth), src = the contribution of largest weight, wmax its weight, cov the
 * strongest coverage that reached the pixel: 0 only fringes, 1 weak (a sub-pixel edge sample's
 * containing pixel, recon.h), 2 a footprint box. Reusing the frame's own arrays for
 * the sums leaves only wmax and cov as scratch. */
typedef struct recon_acc {
    float *rgb, *a, *z;
    uint32_t *src;
    float *wmax;
    unsigned char *cov;
    int32_t *span; /* 2 per row: [lo, hi) holds every pixel the pass touched (lo >= hi: none) */
} recon_acc;

/* Record that the pass touches pixels [x0, x1) of row y (x0 < x1, inside the frame), so that the
 * resolve visits only the touched part of each row: an object usually covers a small part of the
 * frame, and a per-pixel resolve over the rest would cost more than the kernel. */
static inline __attribute__((always_inline)) void recon_span_add(const recon_acc *A, long y, long x0, long x1)
{
    int32_t *s = A->span + 2 * y;
    if (x0 < s[0]) s[0] = (int32_t)x0;
    if (x1 > s[1]) s[1] = (int32_t)x1;
}

/* One weighted contribution of sample k (colour c, output depth Z) to pixel p; box = its coverage
 * (2 in the sample's footprint box, 1 weak, 0 a fringe). McMillan's order is the visibility rule
 * (recon.h). */
static inline __attribute__((always_inline)) void recon_blend_add(const recon_acc *A, size_t p, uint32_t k,
                                                                  float w, float Z, const float *c, int box)
{
    float W = A->a[p];
    if (W > 0) {
        float ZW = A->z[p];
        /* |Z - ZW / W| <= rel * ZW / W, without the divide */
        if (fabsf(Z * W - ZW) <= (float)RECON_BLEND_REL * ZW) {
            A->rgb[3 * p] += w * c[0];
            A->rgb[3 * p + 1] += w * c[1];
            A->rgb[3 * p + 2] += w * c[2];
            A->a[p] = W + w;
            A->z[p] = ZW + w * Z;
            if (box > A->cov[p]) A->cov[p] = (unsigned char)box;
            if (w >= A->wmax[p]) { /* ties: the later, as RECON_FOOT */
                A->wmax[p] = w;
                A->src[p] = k;
            }
            return;
        }
        if (A->cov[p] > box) return; /* a fringe never hides a covered pixel, a weak one a box's */
    }
    /* empty, or another surface: later in McMillan's order, so in front */
    A->rgb[3 * p] = w * c[0];
    A->rgb[3 * p + 1] = w * c[1];
    A->rgb[3 * p + 2] = w * c[2];
    A->a[p] = w;
    A->z[p] = w * Z;
    A->cov[p] = (unsigned char)box;
    A->wmax[p] = w;
    A->src[p] = k;
}

/* RECON_BLEND's colour of sample k at an output pixel (recon.h, "Colour step"): c, or with L->cgrad
 * c + Gx dx + Gy dy, (dx, dy) = J^-1 (pixel centre - (u, v)) clamped to RECON_CG_MAX_STEP LDI
 * pixels, Gx, Gy the differences toward the neighbours on the centre's side, the result clamped to
 * [0, 1]. J^-1 and G come once per sample (recon_tc_make). In double like every kernel here
 * (docs/stability.md: no float arithmetic in the hot loops; docs/decisions.md). */
typedef struct recon_tc {
    const float *c;       /* the sample's colour */
    const float *g;       /* its gradients (ldi.h, LDI_CGRAD_N floats), NULL: no step */
    double u, v;          /* where it lands */
    double xu, xv, yu, yv; /* J^-1: dx = xu du + xv dv, dy = yu du + yv dv */
} recon_tc;

static inline __attribute__((always_inline)) void recon_tc_make(const ldi *L, uint32_t k, const recon_geo *g,
                                                                double u, double v, recon_tc *t)
{
    t->c = L->rgb + 3 * (size_t)k;
    t->g = NULL;
    if (!L->cgrad) return;
    double det = g->jxu * g->jyv - g->jyu * g->jxv;
    if (!(fabs(det) >= RECON_CG_DET_MIN)) return; /* a degenerate warp (also NaN): no step */
    double id = 1.0 / det;
    t->g = L->cgrad + LDI_CGRAD_N * (size_t)k;
    t->u = u;
    t->v = v;
    t->xu = g->jyv * id;
    t->xv = -g->jyu * id;
    t->yu = -g->jxv * id;
    t->yv = g->jxu * id;
}

static inline double recon_clamp(double x, double lo, double hi) { return x < lo ? lo : x > hi ? hi : x; }

/* The colour of t at output pixel (x, y) into out[3]; returns the pointer to use. */
static inline __attribute__((always_inline)) const float *recon_tc_at(const recon_tc *t, long x, long y, float out[3])
{
    if (!t->g) return t->c;
    double du = x + 0.5 - t->u, dv = y + 0.5 - t->v;
    double dx = recon_clamp(t->xu * du + t->xv * dv, -RECON_CG_MAX_STEP, RECON_CG_MAX_STEP);
    double dy = recon_clamp(t->yu * du + t->yv * dv, -RECON_CG_MAX_STEP, RECON_CG_MAX_STEP);
    const float *gx = t->g + (dx > 0 ? 0 : 3), *gy = t->g + (dy > 0 ? 6 : 9); /* ldi.h: fwd x, back x, fwd y, back y */
    for (int ch = 0; ch < 3; ch++) out[ch] = (float)recon_clamp(t->c[ch] + gx[ch] * dx + gy[ch] * dy, 0.0, 1.0);
    return out;
}

/* The tent radius on one axis for half-extent h (recon.h): the footprint's reach on a magnified
 * axis, else just past the box so that every box pixel keeps a positive weight. */
static inline double recon_blend_radius(double h)
{
    return h > RECON_BLEND_MAG_HALF ? RECON_BLEND_SPREAD * h : h + 0.5;
}

double recon_blend_weight(double du, double dv, double hu, double hv)
{
    return (1.0 - fabs(du) / recon_blend_radius(hu)) * (1.0 - fabs(dv) / recon_blend_radius(hv));
}

/* One sample of the footprint kernel after eq. 3.6 and the divide (recon_walk): the box, the
 * writes. RECON_FOOT writes src and h2 (the resolve finishes); RECON_BLEND adds weighted
 * contributions over its support. */
static inline __attribute__((always_inline)) void recon_sample(const warp_plan *P, const ldi *L, uint32_t k,
                                                               double u, double v, double inv, double h2,
                                                               const recon_acc *A, int blend)
{
    recon_geo g;
    if (!recon_geom(P->T, u, v, inv, L->foot + LDI_FOOT_N * (size_t)k, 0, P->ow, P->oh, &g)) return;
    float Z = 0, cc[3];
    recon_tc tc = {0};
    if (blend) {
        Z = (float)(h2 * L->depth[k]);
        recon_tc_make(L, k, &g, u, v, &tc);
    }
    if (recon_geo_one(&g)) { /* the point warp's case (blend: weight 1, no fringe) */
        long fu = g.fu, fv = g.fv;
        if (fu >= 0 && fu < P->ow && fv >= 0 && fv < P->oh) {
            size_t p = (size_t)fv * (size_t)P->ow + (size_t)fu;
            if (blend) {
                recon_span_add(A, fv, fu, fu + 1);
                recon_blend_add(A, p, k, 1.0f, Z, recon_tc_at(&tc, fu, fv, cc), 2);
            } else {
                A->src[p] = k;
                A->z[p] = (float)h2;
            }
        }
        return;
    }
    long b[4], sb[4];
    recon_geo_box(&g, b);
    if (g.sub) {
        recon_geo_box_strict(&g, sb);
    } else {
        sb[0] = b[0]; sb[1] = b[1]; sb[2] = b[2]; sb[3] = b[3];
    }
    double hh[4] = {g.hu, g.hv, g.bu, g.bv};
    if (!blend) {
        long x0 = b[0] < 0 ? 0 : b[0], x1 = b[1] > P->ow ? P->ow : b[1];
        long y0 = b[2] < 0 ? 0 : b[2], y1 = b[3] > P->oh ? P->oh : b[3];
        for (long y = y0; y < y1; y++) {
            size_t row = (size_t)y * (size_t)P->ow;
            for (long x = x0; x < x1; x++) {
                A->src[row + (size_t)x] = k;
                A->z[row + (size_t)x] = (float)h2;
            }
        }
        return;
    }
    /* the support: the box, and on a magnified axis the pixel centres with |du| < ru (the box lies
     * inside: ru > max(hu, 1/2)); |u| is bounded by recon_box's test and ru <= RECON_BLEND_SPREAD *
     * RECON_MAX_FOOT / 2, so the conversions stay in range */
    u = hh[2]; /* the tent is centred on the box, which holds (u, v) well inside (recon_box) */
    v = hh[3];
    double ru = recon_blend_radius(hh[0]), rv = recon_blend_radius(hh[1]);
    long x0 = b[0], x1 = b[1], y0 = b[2], y1 = b[3];
    if (hh[0] > RECON_BLEND_MAG_HALF) {
        x0 = recon_floor(u - ru - 0.5) + 1;
        x1 = -recon_floor(-(u + ru - 0.5));
    }
    if (hh[1] > RECON_BLEND_MAG_HALF) {
        y0 = recon_floor(v - rv - 0.5) + 1;
        y1 = -recon_floor(-(v + rv - 0.5));
    }
    if (x0 > b[0]) x0 = b[0];
    if (x1 < b[1]) x1 = b[1];
    if (y0 > b[2]) y0 = b[2];
    if (y1 < b[3]) y1 = b[3];
    if (x0 < 0) x0 = 0;
    if (x1 > P->ow) x1 = P->ow;
    if (y0 < 0) y0 = 0;
    if (y1 > P->oh) y1 = P->oh;
    double iru = 1.0 / ru, irv = 1.0 / rv;
    if (x0 >= x1) return; /* clipped away: nothing to add (the loop below would add nothing) */
    for (long y = y0; y < y1; y++) {
        recon_span_add(A, y, x0, x1);
        double wv = 1.0 - fabs(y + 0.5 - v) * irv;
        int iny = y >= b[2] && y < b[3], isy = y >= sb[2] && y < sb[3];
        size_t row = (size_t)y * (size_t)P->ow;
        for (long x = x0; x < x1; x++) {
            int box = isy && x >= sb[0] && x < sb[1] ? 2 : iny && x >= b[0] && x < b[1] ? 1 : 0;
            float w = (float)((1.0 - fabs(x + 0.5 - u) * iru) * wv);
            if (!(w > 0)) { /* a fringe centre on the tent's rim after rounding */
                LDIR_ASSERT(!box);
                continue;
            }
            recon_blend_add(A, row + (size_t)x, k, w, Z, recon_tc_at(&tc, x, y, cc), box);
        }
    }
}

/* Samples projected by the walk, waiting for recon_sample: (u, v), 1 / h2 and h2 of sample k. */
#define RECON_CHUNK 256 /* per flush: 10 kB of stack, a few LDI rows */
typedef struct recon_pend {
    double u, v, inv, h2;
    uint32_t k;
} recon_pend;

/* recon_sample for pend[0 .. n-1], in order. A function of its own, so that the walk's loop keeps
 * its state (the row start, eq. 3.7) in registers instead of sharing them with the footprint's
 * two dozen live values (docs/decisions.md, "Kernel split"). */
static __attribute__((noinline)) void recon_flush(const warp_plan *P, const ldi *L, const recon_acc *A,
                                                  const recon_pend *pend, int n, int blend)
{
    if (blend) {
        for (int i = 0; i < n; i++) recon_sample(P, L, pend[i].k, pend[i].u, pend[i].v, pend[i].inv, pend[i].h2, A, 1);
    } else {
        for (int i = 0; i < n; i++) recon_sample(P, L, pend[i].k, pend[i].u, pend[i].v, pend[i].inv, pend[i].h2, A, 0);
    }
}

/* One sheet in McMillan's order (warp.h's warp_plan comment): eq. 3.6 and the divide per sample
 * (behind the output camera: skipped), then recon_sample in chunks, in the walk's order. */
static void recon_walk(const warp_plan *P, const ldi *L, const warp_sheet_range *r, const recon_acc *A, int blend)
{
    recon_pend pend[RECON_CHUNK];
    int n = 0;
    const double t03 = P->T[0][3], t13 = P->T[1][3], t23 = P->T[2][3];
    const float *disp = L->disp;
#define RECON_SAMPLE(k, s0, s1, s2)                                                                \
    do {                                                                                           \
        double dl_ = disp[k];                                                                      \
        double h2_ = (s2) + dl_ * t23;                                                             \
        if (h2_ > 0) {                                                                             \
            double inv_ = 1.0 / h2_;                                                               \
            pend[n] = (recon_pend){((s0) + dl_ * t03) * inv_, ((s1) + dl_ * t13) * inv_, inv_, h2_, (k)}; \
            if (++n == RECON_CHUNK) {                                                              \
                recon_flush(P, L, A, pend, n, blend);                                              \
                n = 0;                                                                             \
            }                                                                                      \
        }                                                                                          \
    } while (0)
    WARP_WALK_SHEET(P, L, r, RECON_SAMPLE);
#undef RECON_SAMPLE
    if (n) recon_flush(P, L, A, pend, n, blend);
}

static void recon_sheet_foot(const warp_plan *P, const ldi *L, const warp_sheet_range *r, const recon_acc *A)
{
    recon_walk(P, L, r, A, 0);
}

static void recon_sheet_blend(const warp_plan *P, const ldi *L, const warp_sheet_range *r, const recon_acc *A)
{
    recon_walk(P, L, r, A, 1);
}

/* Pixels [p, p + n) of a row are holes (recon.h): rgb = 0, z = 0, src = WARP_NONE; a is 0
 * already (cleared before the pass, never touched outside the spans). */
static void recon_hole_run(const recon_acc *A, size_t p, size_t n)
{
    if (!n) return;
    memset(A->rgb + 3 * p, 0, 3 * n * sizeof *A->rgb);
    memset(A->z + p, 0, n * sizeof *A->z);
    memset(A->src + p, 0xff, n * sizeof *A->src); /* WARP_NONE */
}

/* RECON_BLEND's end: weighted means where a box covers the accumulation, holes elsewhere. Only the
 * touched span of each row holds accumulations; the rest of the row is cleared as a run. The span
 * is then narrowed to the covered pixels ([0, 0) for none): the contract of recon_buf.span. */
static void recon_blend_resolve(const recon_acc *A, int w, int h)
{
    for (int y = 0; y < h; y++) {
        int32_t *sp = A->span + 2 * y;
        size_t row = (size_t)y * (size_t)w;
        int lo = sp[0], hi = sp[1];
        if (lo >= hi) lo = hi = 0; /* untouched */
        LDIR_ASSERT(lo >= 0 && hi <= w);
        recon_hole_run(A, row, (size_t)lo);
        int c0 = hi, c1 = lo; /* covered pixels: first and one past the last */
        for (size_t p = row + (size_t)lo; p < row + (size_t)hi; p++) {
            float W = A->a[p];
            if (W > 0 && A->cov[p]) {
                float iw = 1.0f / W;
                A->rgb[3 * p] *= iw;
                A->rgb[3 * p + 1] *= iw;
                A->rgb[3 * p + 2] *= iw;
                A->z[p] *= iw;
                A->a[p] = 1;
                int x = (int)(p - row);
                if (x < c0) c0 = x;
                c1 = x + 1;
            } else {
                A->rgb[3 * p] = A->rgb[3 * p + 1] = A->rgb[3 * p + 2] = 0;
                A->a[p] = 0;
                A->z[p] = 0;
                A->src[p] = WARP_NONE;
            }
        }
        recon_hole_run(A, row + (size_t)hi, (size_t)(w - hi));
        if (c0 >= c1) c0 = c1 = 0;
        sp[0] = c0;
        sp[1] = c1;
    }
}

static int recon_buf_reserve(recon_buf *b, size_t np, int h, ldir_err *e)
{
    b->span_h = 0; /* describes no frame until this one is resolved */
    if (b->cap >= np && b->cap_rows >= (size_t)h) return 0;
    if (np < b->cap) np = b->cap; /* grow only: frames of other shapes keep fitting */
    if ((size_t)h < b->cap_rows) h = (int)b->cap_rows;
    size_t nw, ns;
    if (alloc_size3(np, 1, sizeof(float), &nw) || alloc_size3((size_t)h, 2, sizeof(int32_t), &ns))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "recon: scratch for %zu pixels too large", np);
    recon_buf_free(b);
    b->wmax = ldir_malloc(nw);
    b->cov = ldir_malloc(np);
    b->span = ldir_malloc(ns);
    if (!b->wmax || !b->cov || !b->span) {
        recon_buf_free(b);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "recon: out of memory for %zu pixels of scratch", np);
    }
    b->cap = np;
    b->cap_rows = (size_t)h;
    return 0;
}

void recon_buf_free(recon_buf *b)
{
    if (!b) return;
    ldir_free(b->wmax);
    ldir_free(b->cov);
    ldir_free(b->span);
    memset(b, 0, sizeof *b);
}

int recon_mode_parse(const char *name, int *mode, ldir_err *e)
{
    if (!name || !mode) return err_set(e, LDIR_EUSAGE, NULL, 0, "recon: NULL mode name");
    if (strcmp(name, "points") == 0) *mode = RECON_POINTS;
    else if (strcmp(name, "foot") == 0) *mode = RECON_FOOT;
    else if (strcmp(name, "blend") == 0) *mode = RECON_BLEND;
    else
        return err_set(e, LDIR_EUSAGE, NULL, 0,
                       "recon: unknown reconstruction '%s' (expected points, foot or blend)", name);
    return 0;
}

const char *recon_mode_name(int mode)
{
    return mode == RECON_POINTS ? "points" : mode == RECON_FOOT ? "foot" : mode == RECON_BLEND ? "blend" : "?";
}

static int recon_check(const ldi *L, const cam *oc, const warp_out *f, const char *who, ldir_err *e)
{
    if (!L || !oc || !L->off) return err_set(e, LDIR_EUSAGE, NULL, 0, "%s: NULL or unbuilt LDI or camera", who);
    if (L->n && !L->foot) return err_set(e, LDIR_EUSAGE, NULL, 0, "%s: the LDI has no footprints", who);
    return warp_out_check(f, oc, who, e);
}

int warp_frame_recon_buf(const ldi *L, const cam *oc, int mode, warp_out *f, recon_buf *b, ldir_err *e)
{
    if (b) b->span_h = 0; /* only a RECON_BLEND frame that completes describes its spans */
    if (mode == RECON_POINTS) return warp_frame(L, oc, f, NULL, e);
    if (mode != RECON_FOOT && mode != RECON_BLEND)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "warp_frame_recon: unknown mode %d", mode);
    int rc = recon_check(L, oc, f, "warp_frame_recon", e);
    if (rc) return rc;
    if (mode == RECON_BLEND && !b) return err_set(e, LDIR_EUSAGE, NULL, 0, "warp_frame_recon: NULL scratch");
    warp_plan P;
    if ((rc = warp_plan_make(L, oc, &P, e))) return rc;
    size_t np = (size_t)f->w * (size_t)f->h;
    recon_acc A = {.rgb = f->rgb, .a = f->a, .z = f->z, .src = f->src};
    if (mode == RECON_FOOT) {
        memset(f->src, 0xff, np * sizeof *f->src);
        for (int s = 0; s < P.nsheets; s++) recon_sheet_foot(&P, L, &P.sheet[s], &A);
        warp_resolve(L, f);
        return 0;
    }
    if ((rc = recon_buf_reserve(b, np, f->h, e))) return rc;
    A.wmax = b->wmax;
    A.cov = b->cov;
    A.span = b->span;
    for (int y = 0; y < f->h; y++) { /* every row untouched */
        b->span[2 * y] = f->w;
        b->span[2 * y + 1] = 0;
    }
    memset(f->a, 0, np * sizeof *f->a); /* W = 0: empty; the other arrays are written before read */
    for (int s = 0; s < P.nsheets; s++) recon_sheet_blend(&P, L, &P.sheet[s], &A);
    recon_blend_resolve(&A, f->w, f->h);
    b->span_h = f->h;
    return 0;
}

int warp_frame_recon(const ldi *L, const cam *oc, int mode, warp_out *f, ldir_err *e)
{
    recon_buf b = {0};
    int rc = warp_frame_recon_buf(L, oc, mode, f, &b, e);
    recon_buf_free(&b);
    return rc;
}

/* Full re-projection of sample k at LDI pixel (x, y): u, v and inv = 1 / h2 = depth / Z (h2 of
 * eq. 3.6 is Z * disparity). Returns 0 behind the output camera. */
static int recon_full(const m4 *Linv, const m4 *Co, int x, int y, double d, double *u, double *v, double *inv,
                      double *Z)
{
    v4 pw = m4_mul_v4(*Linv, (v4){(x + 0.5) * d, (y + 0.5) * d, d, 1.0});
    v4 q = m4_mul_v4(*Co, pw);
    if (!(q.z > 0)) return 0;
    *u = q.x / q.z;
    *v = q.y / q.z;
    *Z = q.z / q.w;
    *inv = d / *Z;
    return 1;
}

typedef struct recon_ref {
    m4 Linv, Co;
    double T[3][4];
} recon_ref;

static int recon_ref_make(const ldi *L, const cam *oc, recon_ref *R, ldir_err *e)
{
    if (m4_inverse(cam_proj_matrix(&L->c), &R->Linv))
        return err_set(e, LDIR_EDEGENERATE, NULL, 0, "recon: singular LDI camera");
    R->Co = cam_proj_matrix(oc);
    m4 T = m4_mul(R->Co, R->Linv);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 4; c++) R->T[r][c] = T.m[r][c];
    return 0;
}

int recon_zref_frame(const ldi *L, const cam *oc, warp_out *f, ldir_err *e)
{
    int rc = recon_check(L, oc, f, "recon_zref_frame", e);
    if (rc) return rc;
    recon_ref R;
    if ((rc = recon_ref_make(L, oc, &R, e))) return rc;
    size_t np = (size_t)f->w * (size_t)f->h;
    memset(f->src, 0xff, np * sizeof *f->src);
    float *zbest = ldir_malloc(np * sizeof *zbest);
    if (!zbest) return err_set(e, LDIR_ENOMEM, NULL, 0, "recon_zref_frame: out of memory");
    for (size_t p = 0; p < np; p++) zbest[p] = INFINITY;
    for (int y = 0; y < L->h; y++)
        for (int x = 0; x < L->w; x++) {
            size_t p = (size_t)y * (size_t)L->w + (size_t)x;
            for (uint32_t k = L->off[p]; k < L->off[p + 1]; k++) {
                double u, v, inv, Z;
                long b[4];
                double hh[4];
                if (!recon_full(&R.Linv, &R.Co, x, y, L->depth[k], &u, &v, &inv, &Z)) continue;
                if (!recon_box(R.T, u, v, inv, L->foot + LDI_FOOT_N * (size_t)k, 0, f->w, f->h, b, hh)) continue;
                for (long j = b[2] < 0 ? 0 : b[2]; j < b[3] && j < f->h; j++)
                    for (long i = b[0] < 0 ? 0 : b[0]; i < b[1] && i < f->w; i++) {
                        size_t q = (size_t)j * (size_t)f->w + (size_t)i;
                        if (Z < zbest[q]) {
                            zbest[q] = (float)Z;
                            f->src[q] = k;
                            f->z[q] = (float)(1.0 / inv); /* h2: the resolve multiplies by depth */
                        }
                    }
            }
        }
    ldir_free(zbest);
    warp_resolve(L, f);
    return 0;
}

int recon_footprint(const ldi *L, const cam *oc, uint32_t k, long box[4], ldir_err *e)
{
    if (!L || !oc || !L->off || !box || k >= L->n)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "recon_footprint: bad arguments");
    /* the LDI pixel of k: the last p with off[p] <= k (binary search over the offsets) */
    size_t lo = 0, hi = (size_t)L->w * (size_t)L->h;
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (L->off[mid] <= k) lo = mid;
        else hi = mid;
    }
    recon_ref R;
    int rc = recon_ref_make(L, oc, &R, e);
    if (rc) return rc;
    double u, v, inv, Z;
    if (!recon_full(&R.Linv, &R.Co, (int)(lo % (size_t)L->w), (int)(lo / (size_t)L->w), L->depth[k], &u, &v, &inv, &Z))
        return 1;
    /* unclipped: a frame so large that nothing in front of the camera near the view is rejected */
    const double big = 4.0 * CAM_MAX_RES;
    double hh[4];
    if (!recon_box(R.T, u, v, inv, L->foot + LDI_FOOT_N * (size_t)k, -big, big, big, box, hh)) {
        box[0] = box[1] = box[2] = box[3] = 0;
    }
    return 0;
}
