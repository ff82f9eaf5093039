/* warp.c: the incremental LDI warp (thesis 3.4.3, eqs. 3.6 and 3.7) in McMillan's order.
 *
 * Precision: the hot loop computes in double from float storage. On x86-64 scalar double adds and
 * multiplies cost the same as float ones (the loop cannot vectorise: its stores are scattered), and
 * a float version has no useful error bound: u = h0 / h2 cancels when |start| and |delta * T[:,3]|
 * are much larger than |h|, which happens for near samples seen from far (depths 1e-3 next to a
 * baseline of metres). In double, stepping `start` along a row of at most CAM_MAX_RES = 16384 pixels
 * adds at most 16384 roundings of 2^-53 relative, i.e. |error(start)| <= 2e-12 * max|start|; the
 * projected u, v then differ from a direct evaluation by about 2e-12 * (|start| + |delta T[:,3]|) /
 * |h2| pixels, below 1e-3 px unless a sample lies within ~1e-9 (relative) of the output camera's
 * plane, where it does not land in the image anyway. */
#include "render/warp.h"

#include <math.h>
#include <string.h>

#include "core/alloc.h"

typedef warp_plan warp_setup;

int warp_out_init(warp_out *o, int w, int h, ldir_err *e)
{
    if (!o) return err_set(e, LDIR_EUSAGE, NULL, 0, "warp_out_init: NULL frame");
    memset(o, 0, sizeof *o);
    if (w <= 0 || h <= 0 || w > CAM_MAX_RES || h > CAM_MAX_RES)
        return err_set(e, LDIR_ERANGE, NULL, 0, "warp_out_init: frame size %dx%d out of range", w, h);
    size_t n = (size_t)w * (size_t)h, b3, b1;
    if (alloc_size3(n, 3, sizeof(float), &b3) || alloc_size3(n, 1, sizeof(float), &b1))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "warp_out_init: frame %dx%d too large", w, h);
    o->w = w;
    o->h = h;
    o->rgb = ldir_malloc(b3);
    o->a = ldir_malloc(b1);
    o->z = ldir_malloc(b1);
    o->src = ldir_malloc(n * sizeof(uint32_t));
    if (!o->rgb || !o->a || !o->z || !o->src) {
        warp_out_free(o);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "warp_out_init: out of memory for %dx%d", w, h);
    }
    return 0;
}

void warp_out_free(warp_out *o)
{
    if (!o) return;
    ldir_free(o->rgb);
    ldir_free(o->a);
    ldir_free(o->z);
    ldir_free(o->src);
    memset(o, 0, sizeof *o);
}

/* The frame constants a kernel's inner loop reads, copied out of the plan: the stores into src
 * (uint32_t) may alias an int such as the plan's ow, so a compiler must reload and convert fields
 * it reads through a pointer after every store; locals it keeps in registers. */
typedef struct warp_k {
    double t03, t13, t23; /* T[:,3], times delta (eq. 3.6) */
    double owd, ohd;      /* output size for the range test */
    size_t ow;            /* output row stride */
} warp_k;

/* One sample: eq. 3.6 and the divide. trace != NULL records (u, v) instead of drawing. */
static inline __attribute__((always_inline)) void warp_sample(const warp_k K, const float *disp, uint32_t k,
                                                              double s0, double s1, double s2,
                                                              uint32_t *src, float *zb, double *trace)
{
    double dl = disp[k];
    double h0 = s0 + dl * K.t03;
    double h1 = s1 + dl * K.t13;
    double h2 = s2 + dl * K.t23;
    if (!(h2 > 0)) { /* behind the output camera (w <= 0): skip */
        if (trace) trace[2 * (size_t)k] = trace[2 * (size_t)k + 1] = NAN;
        return;
    }
    double inv = 1.0 / h2;
    double u = h0 * inv, v = h1 * inv;
    if (trace) {
        trace[2 * (size_t)k] = u;
        trace[2 * (size_t)k + 1] = v;
        return;
    }
    /* The comparisons reject NaN and inf (h2 subnormal makes inv inf), so (int) is safe. */
    if (u >= 0 && u < K.owd && v >= 0 && v < K.ohd) {
        size_t p = (size_t)(int)v * K.ow + (size_t)(int)u;
        src[p] = k;
        zb[p] = (float)h2; /* Z = h2 / delta = h2 * depth: finished in the resolve, for winners only */
    }
}

/* One sheet: rows y0, y0 + ys, ... (excluding y1), columns likewise; ys, xs = +-1. */
static inline __attribute__((always_inline)) void warp_sheet(const warp_setup *S, const ldi *L, int y0, int y1,
                                                             int ys, int x0, int x1, int xs,
                                                             uint32_t *restrict src, float *restrict zb,
                                                             double *restrict trace)
{
    const double(*T)[4] = S->T;
    const warp_k K = {.t03 = T[0][3], .t13 = T[1][3], .t23 = T[2][3], .owd = S->ow, .ohd = S->oh,
                      .ow = (size_t)S->ow};
    const float *disp = L->disp;
    const uint32_t *off0 = L->off;
    const size_t lw = (size_t)L->w;
    double i0 = xs * T[0][0], i1 = xs * T[1][0], i2 = xs * T[2][0]; /* Xiner, eq. 3.7 */
    for (int y = y0; y != y1; y += ys) {
        int xa = x0, xb = x1;
        if (!warp_row_clip(L, y, xs, &xa, &xb)) continue;
        double xc = xa + 0.5, yc = y + 0.5;
        /* start: one matrix product per row */
        double s0 = T[0][0] * xc + T[0][1] * yc + T[0][2];
        double s1 = T[1][0] * xc + T[1][1] * yc + T[1][2];
        double s2 = T[2][0] * xc + T[2][1] * yc + T[2][2];
        const uint32_t *off = off0 + (size_t)y * lw;
        for (int x = xa; x != xb; x += xs, s0 += i0, s1 += i1, s2 += i2) {
            uint32_t k0 = off[x], k1 = off[x + 1];
            if (k0 == k1) continue;
            /* Output depth of layer d is s2 * d + T[2][3]: increasing in LDI depth iff s2 > 0, so
             * back to front in output depth is far-to-near storage order then, near-to-far else. */
            if (s2 > 0) {
                for (uint32_t k = k1; k-- > k0;) warp_sample(K, disp, k, s0, s1, s2, src, zb, trace);
            } else {
                for (uint32_t k = k0; k < k1; k++) warp_sample(K, disp, k, s0, s1, s2, src, zb, trace);
            }
        }
    }
}

/* Split index of a range [0, n) at the epipole coordinate c (pixel centres below c go first half). */
static int warp_split(double c, int n)
{
    double t = c - 0.5;
    if (!(t > 0)) return 0;
    if (t >= n) return n;
    return (int)ceil(t);
}

static int warp_check(const ldi *L, const cam *oc, ldir_err *e)
{
    if (!L || !oc) return err_set(e, LDIR_EUSAGE, NULL, 0, "warp: NULL LDI or camera");
    if (L->w <= 0 || L->h <= 0 || !L->off)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "warp: the LDI is not built");
    return 0;
}

/* T = C_out * C_L^-1 (eq. 3.4 with the LDI as input) and McMillan's order (3.4.3, fig. 3.13): up
 * to four sheets around the epipole. */
int warp_plan_make(const ldi *L, const cam *oc, warp_plan *P, ldir_err *e)
{
    int rc = warp_check(L, oc, e);
    if (rc) return rc;
    if (!P) return err_set(e, LDIR_EUSAGE, NULL, 0, "warp_plan_make: NULL plan");
    memset(P, 0, sizeof *P);
    m4 CL = cam_proj_matrix(&L->c), inv;
    if (m4_inverse(CL, &inv)) return err_set(e, LDIR_EDEGENERATE, NULL, 0, "warp: singular LDI camera");
    m4 T = m4_mul(cam_proj_matrix(oc), inv);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 4; c++) P->T[r][c] = T.m[r][c];
    P->ow = oc->w;
    P->oh = oc->h;
    v3 co = cam_center(oc);
    v4 ep = m4_mul_v4(CL, (v4){co.x, co.y, co.z, 1.0});
    int toward = ep.z >= 0;
    double eu, ev;
    if (ep.z != 0) {
        eu = ep.x / ep.z;
        ev = ep.y / ep.z;
    } else { /* at infinity in direction (ep.x, ep.y): the limit of ep.z -> 0+ */
        eu = ep.x > 0 ? HUGE_VAL : ep.x < 0 ? -HUGE_VAL : 0;
        ev = ep.y > 0 ? HUGE_VAL : ep.y < 0 ? -HUGE_VAL : 0;
    }
    int ec = warp_split(eu, L->w), er = warp_split(ev, L->h);
    /* sheet ranges {start, end, step} for the low and high side of each axis */
    int cols[2][3], rows[2][3];
    if (toward) {
        cols[0][0] = 0; cols[0][1] = ec; cols[0][2] = 1;
        cols[1][0] = L->w - 1; cols[1][1] = ec - 1; cols[1][2] = -1;
        rows[0][0] = 0; rows[0][1] = er; rows[0][2] = 1;
        rows[1][0] = L->h - 1; rows[1][1] = er - 1; rows[1][2] = -1;
    } else {
        cols[0][0] = ec - 1; cols[0][1] = -1; cols[0][2] = -1;
        cols[1][0] = ec; cols[1][1] = L->w; cols[1][2] = 1;
        rows[0][0] = er - 1; rows[0][1] = -1; rows[0][2] = -1;
        rows[1][0] = er; rows[1][1] = L->h; rows[1][2] = 1;
    }
    for (int a = 0; a < 2; a++) {
        if (rows[a][0] == rows[a][1]) continue;
        for (int b = 0; b < 2; b++) {
            if (cols[b][0] == cols[b][1]) continue;
            P->sheet[P->nsheets++] = (warp_sheet_range){rows[a][0], rows[a][1], rows[a][2],
                                                        cols[b][0], cols[b][1], cols[b][2]};
        }
    }
    P->st.eu = eu;
    P->st.ev = ev;
    P->st.ew = ep.z;
    P->st.toward = toward;
    P->st.sheets = P->nsheets;
    return 0;
}

int warp_out_check(const warp_out *o, const cam *oc, const char *who, ldir_err *e)
{
    if (!oc || !o || !o->src || !o->rgb || !o->a || !o->z || o->w != oc->w || o->h != oc->h)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "%s: frame is not %dx%d like the output camera", who,
                       oc ? oc->w : 0, oc ? oc->h : 0);
    return 0;
}

size_t warp_resolve(const ldi *L, warp_out *o)
{
    size_t np = (size_t)o->w * (size_t)o->h, written = 0;
    for (size_t p = 0; p < np; p++) {
        uint32_t k = o->src[p];
        if (k == WARP_NONE) {
            o->rgb[3 * p] = o->rgb[3 * p + 1] = o->rgb[3 * p + 2] = 0;
            o->a[p] = 0;
            o->z[p] = 0;
        } else {
            LDIR_ASSERT(k < L->n);
            o->rgb[3 * p] = L->rgb[3 * (size_t)k];
            o->rgb[3 * p + 1] = L->rgb[3 * (size_t)k + 1];
            o->rgb[3 * p + 2] = L->rgb[3 * (size_t)k + 2];
            o->a[p] = 1;
            o->z[p] = (float)((double)o->z[p] * L->depth[k]);
            written++;
        }
    }
    return written;
}

static inline __attribute__((always_inline)) void warp_run(const warp_plan *P, const ldi *L, uint32_t *src, float *zb,
                                                           double *trace)
{
    for (int s = 0; s < P->nsheets; s++) {
        const warp_sheet_range *r = &P->sheet[s];
        warp_sheet(P, L, r->y0, r->y1, r->ys, r->x0, r->x1, r->xs, src, zb, trace);
    }
}

int warp_frame_scatter(const ldi *L, const cam *oc, warp_out *o, warp_stats *st, ldir_err *e)
{
    int rc = warp_check(L, oc, e);
    if (rc) return rc;
    if ((rc = warp_out_check(o, oc, "warp_frame", e))) return rc;
    warp_plan P;
    if ((rc = warp_plan_make(L, oc, &P, e))) return rc;
    size_t np = (size_t)o->w * (size_t)o->h;
    memset(o->src, 0xff, np * sizeof *o->src); /* WARP_NONE everywhere */
    warp_run(&P, L, o->src, o->z, NULL);
    if (st) {
        *st = P.st;
        st->written = 0;
    }
    return 0;
}

int warp_frame(const ldi *L, const cam *oc, warp_out *o, warp_stats *st, ldir_err *e)
{
    int rc = warp_frame_scatter(L, oc, o, st, e);
    if (rc) return rc;
    size_t written = warp_resolve(L, o);
    if (st) st->written = written;
    return 0;
}

int warp_trace_uv(const ldi *L, const cam *oc, double *uv, ldir_err *e)
{
    int rc = warp_check(L, oc, e);
    if (rc) return rc;
    if (!uv && L->n) return err_set(e, LDIR_EUSAGE, NULL, 0, "warp_trace_uv: NULL output");
    warp_plan P;
    if ((rc = warp_plan_make(L, oc, &P, e))) return rc;
    warp_run(&P, L, NULL, NULL, uv);
    return 0;
}
