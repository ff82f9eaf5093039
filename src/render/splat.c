/* splat.c: Shade et al.'s splatting (SIGGRAPH 1998, "splat size computation"): a per-frame table
 * indexed by each sample's quantised normal and depth, and square splats in McMillan's order.
 * splat.h has the formula and the quantisation. */
#include "render/splat.h"

#include <math.h>
#include <string.h>

#include "core/alloc.h"

/* Largest side of a sample's LDI extent from its LDI pixel centre (splat.h), LDI px: closes cracks
 * up to two LDI pixels wide (a source pixel seen at 60 degrees or more in perspective); larger
 * boxes sit at silhouettes seen edge-on and would only grow the edge (docs/render.md). */
#define SPLAT_SIDE_MAX 1.5
/* A splat's fringe does not cover a sample more than this much nearer (relative output depth):
 * above the 1% merge tolerance and the depth step between neighbours on one surface. */
#define SPLAT_FRINGE_REL 0.05

void splat_lut_free(splat_lut *lut)
{
    if (!lut) return;
    ldir_free(lut->key);
    ldir_free(lut->box);
    memset(lut, 0, sizeof *lut);
}

static int splat_bin(double t, int n)
{
    int b = (int)(t * n); /* t in [0, 1]; NaN and out of range clamp below */
    if (!(t * n >= 0)) b = 0;
    if (b >= n) b = n - 1;
    return b < 0 ? 0 : b;
}

/* One axis of a footprint box (ldi.h: centre offset o, half-width e, in LDI pixels) with each side
 * clamped to [1/2, SPLAT_SIDE_MAX] from the LDI pixel centre: half-width *he and offset *ho. */
static void splat_sides(float e, float o, float *he, float *ho)
{
    double lo = (double)e - (double)o, hi = (double)e + (double)o;
    lo = lo > 0.5 ? fmin(lo, SPLAT_SIDE_MAX) : 0.5; /* also NaN */
    hi = hi > 0.5 ? fmin(hi, SPLAT_SIDE_MAX) : 0.5;
    *he = (float)(0.5 * (lo + hi));
    *ho = (float)(0.5 * (hi - lo));
}

/* The per-sample keys for L (once per LDI). */
static int splat_keys(splat_lut *lut, const ldi *L, ldir_err *e)
{
    size_t bytes, nk = L->n ? L->n : 1;
    if (alloc_size3(nk, sizeof(uint16_t), 1, &bytes))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "splat_lut_update: %zu samples are too many", L->n);
    uint16_t *key = ldir_realloc(lut->key, bytes);
    if (!key) return err_set(e, LDIR_ENOMEM, NULL, 0, "splat_lut_update: out of memory for %zu keys", L->n);
    lut->key = key;
    lut->serial = 0; /* keys and factors are for no LDI until both are done */
    size_t bbytes;
    if (alloc_size3(nk, 4, sizeof(float), &bbytes))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "splat_lut_update: %zu samples are too many", L->n);
    float *box = ldir_realloc(lut->box, bbytes);
    if (!box) return err_set(e, LDIR_ENOMEM, NULL, 0, "splat_lut_update: out of memory for %zu keys", L->n);
    lut->box = box;
    lut->n = L->n;
    double dmin = INFINITY, dmax = 0;
    for (size_t k = 0; k < L->n; k++) {
        dmin = fmin(dmin, L->depth[k]);
        dmax = fmax(dmax, L->depth[k]);
    }
    if (!(dmin > 0)) dmin = dmax = 1; /* empty LDI */
    lut->dmin = dmin;
    lut->dmax = dmax;
    double lr = dmax > dmin ? log(dmax / dmin) : 0;
    const m4 *R = &L->c.w2c;
    for (size_t k = 0; k < L->n; k++) {
        v3 n = m4_mul_dir(*R, v3_make(L->nrm[3 * k], L->nrm[3 * k + 1], L->nrm[3 * k + 2]));
        if (n.z > 0) n = v3_scale(n, -1.0); /* the table's normals face the LDI camera */
        int qx = splat_bin(0.5 * (n.x + 1), SPLAT_NQ), qy = splat_bin(0.5 * (n.y + 1), SPLAT_NQ);
        int qd = lr > 0 ? splat_bin(log(L->depth[k] / dmin) / lr, SPLAT_ND) : 0;
        key[k] = (uint16_t)((qx * SPLAT_NQ + qy) * SPLAT_ND + qd);
        /* the sample's extent in the LDI (splat.h): its footprint box, each side capped */
        float *b = box + 4 * k;
        b[0] = b[1] = 0.5f;
        b[2] = b[3] = 0.0f;
        if (L->foot) {
            const float *F = L->foot + LDI_FOOT_N * k;
            splat_sides(F[0], F[4], &b[0], &b[2]);
            splat_sides(F[1], F[5], &b[1], &b[3]);
        }
    }
    lut->serial = L->serial;
    return 0;
}

int splat_lut_update(splat_lut *lut, const ldi *L, const cam *oc, ldir_err *e)
{
    if (!lut || !L || !oc || !L->off || (L->n && !L->nrm))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "splat_lut_update: NULL or unbuilt LDI, camera or table");
    int rc;
    if (lut->serial != L->serial || lut->n != L->n || !lut->key)
        if ((rc = splat_keys(lut, L, e))) return rc;
    /* the output optical axis in the LDI camera frame */
    v3 z2w = v3_make(oc->w2c.m[2][0], oc->w2c.m[2][1], oc->w2c.m[2][2]);
    v3 z2 = m4_mul_dir(L->c.w2c, z2w);
    double fr = oc->fx / L->c.fx, lr = log(lut->dmax / lut->dmin);
    for (int qx = 0; qx < SPLAT_NQ; qx++)
        for (int qy = 0; qy < SPLAT_NQ; qy++) {
            double nx = -1 + (qx + 0.5) * 2.0 / SPLAT_NQ, ny = -1 + (qy + 0.5) * 2.0 / SPLAT_NQ;
            double r2 = nx * nx + ny * ny;
            if (r2 > 1) { /* a cell outside the unit disc: its nearest unit normal (edge-on) */
                double s = 1 / sqrt(r2);
                nx *= s;
                ny *= s;
                r2 = 1;
            }
            v3 n = v3_make(nx, ny, -sqrt(1 - r2));
            double c1 = fmax(-n.z, SPLAT_COS_MIN), c2 = fmax(-v3_dot(n, z2), 0.0);
            double a = fmax(1.0, c2 / c1) * fr; /* the footprint's longer axis (splat.h) */
            for (int qd = 0; qd < SPLAT_ND; qd++) {
                double d1 = lut->dmin * exp(lr * (qd + 0.5) / SPLAT_ND);
                lut->val[(qx * SPLAT_NQ + qy) * SPLAT_ND + qd] = (float)(d1 * a);
            }
        }
    lut->out = *oc;
    return 0;
}

/* floor for |x| well inside the int range (the kernel bounds u, v first): no libm call, and the
 * same value as floor() there. */
static inline int splat_floor(double x)
{
    int i = (int)x;
    return i - (x < (double)i);
}

static inline int splat_axis(double u, double half, int *i0, int *i1)
{
    /* The footprint along one axis: the pixels whose centres i + 0.5 lie in (u - half, u + half].
     * Half-open, so that half = 1/2 gives exactly floor(u) (the point warp's pixel, warp.h) and
     * samples spaced exactly 2 half apart cover every pixel once. */
    if (!(half > 0.5)) half = 0.5; /* also NaN */
    if (half > 0.5 * SPLAT_SIZE_MAX) half = 0.5 * SPLAT_SIZE_MAX;
    *i0 = splat_floor(u - half - 0.5) + 1;
    *i1 = splat_floor(u + half - 0.5); /* inclusive; >= floor(u) since half >= 1/2 */
    return *i1 - *i0 + 1;
}

/* Bound on |u| for splat_span (far inside the int range). */
#define SPLAT_SPAN_MAX_U 1e8

int splat_span(double u, double half, int *i0, int *i1)
{
    if (!(fabs(u) < SPLAT_SPAN_MAX_U)) { /* also NaN: no pixel */
        *i0 = 0;
        *i1 = -1;
        return 0;
    }
    return splat_axis(u, half, i0, i1);
}

double splat_size_direct(const cam *lc, const cam *oc, v3 p, v3 n)
{
    v3 t1 = v3_sub(cam_center(lc), p), t2 = v3_sub(cam_center(oc), p);
    double d1 = v3_len(t1), d2 = v3_len(t2);
    double c1 = fmax(v3_dot(n, t1) / d1, SPLAT_COS_MIN), c2 = fmax(v3_dot(n, t2) / d2, 0.0);
    return d1 / d2 * fmax(1.0, c2 / c1) * (oc->fx / lc->fx);
}

double splat_size_lut(const splat_lut *lut, uint32_t k, double z2)
{
    LDIR_ASSERT(lut && k < lut->n);
    return lut->val[lut->key[k]] / z2;
}


/* One sample: eq. 3.6, the divide, the side from the table, the square. */
static inline __attribute__((always_inline)) void splat_sample(const warp_plan *P, const ldi *L,
                                                               const splat_lut *lut, uint32_t k, double s0,
                                                               double s1, double s2, uint32_t *src, float *zb)
{
    double dl = L->disp[k];
    double h2 = s2 + dl * P->T[2][3];
    if (!(h2 > 0)) return;
    double inv = 1.0 / h2;
    double u = (s0 + dl * P->T[0][3]) * inv, v = (s1 + dl * P->T[1][3]) * inv;
    /* Shade's size: val / Z2 with Z2 = h2 * depth = h2 / disp: no second divide */
    double size = (double)lut->val[lut->key[k]] * inv * dl * SPLAT_SIZE_SLACK;
    /* the sample's LDI extent (box) scaled by Shade's size: half-widths in output pixels */
    const float *b = lut->box + 4 * (size_t)k;
    double hu = size * (double)b[0], hv = size * (double)b[1];
    if (!(hu > 0.5 || hv > 0.5)) { /* no larger than a pixel: the point warp's pixel (also NaN) */
        if (u >= 0 && u < P->ow && v >= 0 && v < P->oh) {
            size_t p = (size_t)(int)v * (size_t)P->ow + (size_t)(int)u;
            src[p] = k;
            zb[p] = (float)h2;
        }
        return;
    }
    /* reject far-away and NaN positions before converting */
    if (!(u > -SPLAT_SIZE_MAX && u < P->ow + SPLAT_SIZE_MAX && v > -SPLAT_SIZE_MAX && v < P->oh + SPLAT_SIZE_MAX))
        return;
    double Z = h2 * (double)L->depth[k];
    int x0, y0, x1, y1;
    int cu = splat_floor(u), cv = splat_floor(v);
    splat_axis(u + size * (double)b[2], hu, &x0, &x1);
    splat_axis(v + size * (double)b[3], hv, &y0, &y1);
    if (x0 == x1 && y0 == y1 && x0 == cu && y0 == cv) { /* one pixel after all: the point warp's */
        if (cu >= 0 && cu < P->ow && cv >= 0 && cv < P->oh) {
            size_t p = (size_t)cv * (size_t)P->ow + (size_t)cu;
            src[p] = k;
            zb[p] = (float)h2;
        }
        return;
    }
    if (x0 > cu) x0 = cu; /* the point warp's pixel is always in (an offset box may miss it) */
    if (x1 < cu) x1 = cu;
    if (y0 > cv) y0 = cv;
    if (y1 < cv) y1 = cv;
    x1++; /* exclusive from here */
    y1++;
    if (x0 < 0) x0 = 0;
    if (y0 < 0) y0 = 0;
    if (x1 > P->ow) x1 = P->ow;
    if (y1 > P->oh) y1 = P->oh;
    /* The pixel holding (u, v) is the point warp's and always taken (McMillan's order decides it).
     * The rest of the square is the splat's fringe: the order says nothing there, so a fringe
     * does not cover a sample clearly nearer than itself (SPLAT_FRINGE_REL), drawn earlier from
     * another LDI ray: without this test, splats grown over cracks paint silhouettes over the
     * surfaces in front of them. */
    double zmin = Z * (1.0 - SPLAT_FRINGE_REL);
    for (int y = y0; y < y1; y++) {
        size_t row = (size_t)y * (size_t)P->ow;
        for (int x = x0; x < x1; x++) {
            size_t q = row + (size_t)x;
            uint32_t o = src[q];
            if (o != WARP_NONE && !(x == cu && y == cv) && (double)zb[q] * (double)L->depth[o] < zmin) continue;
            src[q] = k;
            zb[q] = (float)h2;
        }
    }
}

static void splat_sheet(const warp_plan *P, const ldi *L, const splat_lut *lut, const warp_sheet_range *r,
                        uint32_t *src, float *zb)
{
#define SPLAT_SAMPLE(k, s0, s1, s2) splat_sample(P, L, lut, k, s0, s1, s2, src, zb)
    WARP_WALK_SHEET(P, L, r, SPLAT_SAMPLE);
#undef SPLAT_SAMPLE
}

int warp_frame_splat(const ldi *L, const splat_lut *lut, const cam *oc, warp_out *f, ldir_err *e)
{
    if (!L || !lut || !oc || !L->off) return err_set(e, LDIR_EUSAGE, NULL, 0, "warp_frame_splat: NULL argument");
    if (lut->serial != L->serial || lut->n != L->n || memcmp(&lut->out, oc, sizeof *oc) != 0)
        return err_set(e, LDIR_EUSAGE, NULL, 0,
                       "warp_frame_splat: the splat table is not updated for this LDI and camera "
                       "(call splat_lut_update)");
    int rc = warp_out_check(f, oc, "warp_frame_splat", e);
    if (rc) return rc;
    warp_plan P;
    if ((rc = warp_plan_make(L, oc, &P, e))) return rc;
    memset(f->src, 0xff, (size_t)f->w * (size_t)f->h * sizeof *f->src);
    for (int s = 0; s < P.nsheets; s++) splat_sheet(&P, L, lut, &P.sheet[s], f->src, f->z);
    warp_resolve(L, f);
    return 0;
}
