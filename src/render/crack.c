/* crack.c: depth-aware 1-pixel crack fill after the warp (issue 4; rules in crack.h).
 *
 * One pass over the rows. Rule 3 (decide on the input only) needs the unmodified values of the
 * row above and of the current row, because the pass writes into both; the row below has not been
 * written yet and is read from the frame itself. So the scratch is two row copies, swapped by
 * pointer, and each input row is copied exactly once (24 bytes per pixel).
 *
 * Precision: depths are compared in float, as stored. The agreement test |z1 - z2| <= tol * lo is
 * a relative test, so float's 6e-8 relative rounding only matters within ~1e-7 of the 2 % boundary.
 * The "best pair" comparison d_a / lo_a < d_b / lo_b is cross-multiplied (no divide per pixel). */
#include "render/crack.h"

#include <math.h>
#include <string.h>

#include "core/alloc.h"
#include "core/camera.h"

/* One row of the frame as the kernel reads it (input values). */
typedef struct crack_row {
    const float *rgb, *a, *z;
    const uint32_t *src;
} crack_row;

/* The best agreeing pair seen so far for one pixel. */
typedef struct crack_best {
    float diff, lo;              /* |z1 - z2| and min(z1, z2); diff < 0: none yet */
    const crack_row *r1, *r2;
    size_t i1, i2;
} crack_best;

int crack_buf_init(crack_buf *b, int w, ldir_err *e)
{
    if (!b) return err_set(e, LDIR_EUSAGE, NULL, 0, "crack_buf_init: NULL buffer");
    memset(b, 0, sizeof *b);
    if (w <= 0 || w > CAM_MAX_RES)
        return err_set(e, LDIR_ERANGE, NULL, 0, "crack_buf_init: width %d out of range 1..%d", w,
                       CAM_MAX_RES);
    size_t nf, ns, ng;
    if (alloc_size3((size_t)w, 2 * 5, sizeof(float), &nf) || alloc_size3((size_t)w, 2, sizeof(uint32_t), &ns) ||
        alloc_size3((size_t)w, 1, sizeof(int32_t), &ng))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "crack_buf_init: width %d too large", w);
    b->f = ldir_malloc(nf);
    b->src = ldir_malloc(ns);
    b->flag = ldir_malloc(ng);
    if (!b->f || !b->src || !b->flag) {
        crack_buf_free(b);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "crack_buf_init: out of memory for width %d", w);
    }
    b->w = w;
    return 0;
}

void crack_buf_free(crack_buf *b)
{
    if (!b) return;
    ldir_free(b->f);
    ldir_free(b->src);
    ldir_free(b->flag);
    memset(b, 0, sizeof *b);
}

/* Consider the pair (r1[i1], r2[i2]) for a pixel of depth zp (hole: zp unused). Rules 1 and 2. */
static inline __attribute__((always_inline)) void crack_try(const crack_row *r1, size_t i1,
                                                            const crack_row *r2, size_t i2, int hole,
                                                            float zp, float tol, float onep,
                                                            crack_best *best)
{
    if (r1->a[i1] == 0 || r2->a[i2] == 0) return;
    float z1 = r1->z[i1], z2 = r2->z[i2];
    float lo = z1 < z2 ? z1 : z2, hi = z1 < z2 ? z2 : z1;
    float diff = hi - lo;
    /* `!(lo > 0)` also rejects NaN depths */
    if (!(lo > 0) || !(diff <= tol * lo)) return;
    if (!hole && !(zp > hi * onep)) return; /* rule 2: both nearer by more than tol */
    /* smaller diff / lo wins; strict, so the first pair in crack.h's order keeps a tie. The
     * cross products are exact in double (24 + 24 bits), so the comparison is exact: rounding
     * cannot turn a strict order into a tie that would make the result depend on the pair order. */
    if (best->diff >= 0 && !((double)diff * best->lo < (double)best->diff * lo)) return;
    best->diff = diff;
    best->lo = lo;
    best->r1 = r1;
    best->i1 = i1;
    best->r2 = r2;
    best->i2 = i2;
}

/* Rules 1 and 2 for pixel i of the current row C (U above, D below, either NULL at the border;
 * hl/hr: a left/right neighbour exists; hole and zp: the pixel's input). Writes the output row
 * (orgb, oa, oz, osrc) at i. Returns 0, 1 filled, 2 replaced. */
static inline __attribute__((always_inline)) int crack_exact(const crack_row *U, const crack_row *C,
                                                             const crack_row *D, size_t i, int hl,
                                                             int hr, int hole, float zp, float tol,
                                                             float onep, float *orgb, float *oa,
                                                             float *oz, uint32_t *osrc)
{
    crack_best best = {.diff = -1};
    if (hl && hr) crack_try(C, i - 1, C, i + 1, hole, zp, tol, onep, &best);
    if (U && D) {
        crack_try(U, i, D, i, hole, zp, tol, onep, &best);
        if (hl && hr) {
            crack_try(U, i - 1, D, i + 1, hole, zp, tol, onep, &best);
            crack_try(U, i + 1, D, i - 1, hole, zp, tol, onep, &best);
        }
    }
    if (best.diff < 0) return 0;
    const crack_row *r1 = best.r1, *r2 = best.r2;
    size_t i1 = best.i1, i2 = best.i2;
    const float *c1 = r1->rgb + 3 * i1, *c2 = r2->rgb + 3 * i2;
    float *o = orgb + 3 * i;
    o[0] = 0.5f * (c1[0] + c2[0]);
    o[1] = 0.5f * (c1[1] + c2[1]);
    o[2] = 0.5f * (c1[2] + c2[2]);
    float z1 = r1->z[i1], z2 = r2->z[i2];
    uint32_t s1 = r1->src[i1], s2 = r2->src[i2];
    oz[i] = 0.5f * (z1 + z2);
    oa[i] = 1;
    osrc[i] = z1 < z2 ? s1 : z2 < z1 ? s2 : (s1 < s2 ? s1 : s2);
    return hole ? 1 : 2;
}

/* crack_exact for a pixel on the frame's border (some neighbour missing). */
static int crack_border(const crack_row *U, const crack_row *C, const crack_row *D, size_t i, int hl, int hr,
                        float tol, float onep, float *orgb, float *oa, float *oz, uint32_t *osrc)
{
    return crack_exact(U, C, D, i, hl, hr, C->a[i] == 0, C->z[i], tol, onep, orgb, oa, oz, osrc);
}

/* Fast rejects for interior pixels (all eight neighbours exist), each implied by crack_try's
 * acceptance of some pair, so crack_exact decides whatever gets through. Both members of an
 * accepted pair are covered (a != 0; a NaN coverage counts as covered, as in crack_try). For a
 * covered pixel (rule 2) both are also nearer: zp > max(z1, z2) (1 + tol), and since rounding is
 * monotonic, z1 (1 + tol) < zp and z2 (1 + tol) < zp as computed (a NaN depth compares false, and
 * crack_try rejects it anyway). flag[i] (i in [m0, m1)) is nonzero where the pixel gets through,
 * a small minority of the pixels of a rendered frame. Four pixels at a time (GCC/Clang vector
 * extensions: SSE2 on x86-64): the same float compares and products as one at a time. */
typedef float crack_v4 __attribute__((vector_size(16)));
typedef int32_t crack_m4 __attribute__((vector_size(16))); /* lane masks: -1 true, 0 false */

static inline crack_v4 crack_ld(const float *p)
{
    crack_v4 v;
    memcpy(&v, p, sizeof v); /* unaligned */
    return v;
}

static void crack_flags(const crack_row *U, const crack_row *C, const crack_row *D, int m0, int m1, float onep,
                        int32_t *flag)
{
    const crack_v4 zero = {0, 0, 0, 0}, op = {onep, onep, onep, onep};
    int i = m0;
    for (; i + 4 <= m1; i += 4) {
        const crack_v4 zp = crack_ld(C->z + i);
        /* the pairs: left/right, up/down, up-left/down-right, up-right/down-left */
        crack_m4 lr = (crack_ld(C->a + i - 1) != zero) & (crack_ld(C->a + i + 1) != zero);
        crack_m4 ud = (crack_ld(U->a + i) != zero) & (crack_ld(D->a + i) != zero);
        crack_m4 dg = (crack_ld(U->a + i - 1) != zero) & (crack_ld(D->a + i + 1) != zero);
        crack_m4 ad = (crack_ld(U->a + i + 1) != zero) & (crack_ld(D->a + i - 1) != zero);
        crack_m4 pair = lr | ud | dg | ad;
        crack_m4 near = (lr & (crack_ld(C->z + i - 1) * op < zp) & (crack_ld(C->z + i + 1) * op < zp)) |
                        (ud & (crack_ld(U->z + i) * op < zp) & (crack_ld(D->z + i) * op < zp)) |
                        (dg & (crack_ld(U->z + i - 1) * op < zp) & (crack_ld(D->z + i + 1) * op < zp)) |
                        (ad & (crack_ld(U->z + i + 1) * op < zp) & (crack_ld(D->z + i - 1) * op < zp));
        crack_m4 hole = crack_ld(C->a + i) == zero;
        crack_m4 fl = (hole & pair) | (~hole & near);
        memcpy(flag + i, &fl, sizeof fl);
    }
    for (; i < m1; i++) {
        const float zp = C->z[i];
        const size_t im = (size_t)i - 1, ic = (size_t)i, ip = (size_t)i + 1;
        const crack_row *r[8] = {C, C, U, D, U, D, U, D};
        const size_t x[8] = {im, ip, ic, ic, im, ip, ip, im};
        int pair = 0, near = 0;
        for (int k = 0; k < 8; k += 2) {
            int both = (r[k]->a[x[k]] != 0) & (r[k + 1]->a[x[k + 1]] != 0);
            pair |= both;
            near |= both & (r[k]->z[x[k]] * onep < zp) & (r[k + 1]->z[x[k + 1]] * onep < zp);
        }
        flag[i] = C->a[i] == 0 ? pair : near;
    }
}

/* Copy pixels [x0, x1) of row j into a row slot at the same positions (the rest of the slot keeps
 * stale values, which crack_fill_rows never reads: see crack_rows_reach). */
static void crack_row_copy(const warp_out *f, int j, int x0, int x1, float *dst, uint32_t *dsrc, crack_row *r)
{
    size_t w = (size_t)f->w, p = (size_t)j * w;
    float *rgb = dst, *a = dst + 3 * w, *z = dst + 4 * w;
    if (x0 < x1) {
        size_t q = p + (size_t)x0, n = (size_t)(x1 - x0);
        memcpy(rgb + 3 * (size_t)x0, f->rgb + 3 * q, 3 * n * sizeof(float));
        memcpy(a + x0, f->a + q, n * sizeof(float));
        memcpy(z + x0, f->z + q, n * sizeof(float));
        memcpy(dsrc + x0, f->src + q, n * sizeof(uint32_t));
    }
    r->rgb = rgb;
    r->a = a;
    r->z = z;
    r->src = dsrc;
}

/* Row y's span of possibly covered pixels [*x0, *x1), clamped to [0, w); empty (0, 0) outside the
 * frame or for an empty span. span NULL: every pixel. */
static void crack_cov(const int32_t *span, int w, int h, int y, int *x0, int *x1)
{
    *x0 = *x1 = 0;
    if (y < 0 || y >= h) return;
    if (!span) {
        *x1 = w;
        return;
    }
    int lo = span[2 * y] < 0 ? 0 : span[2 * y], hi = span[2 * y + 1] > w ? w : span[2 * y + 1];
    if (lo < hi) {
        *x0 = lo;
        *x1 = hi;
    }
}

/* crack.h. A covered pixel lies in the row's own span; a hole changes only with an agreeing pair,
 * whose two members are covered: left/right lie in the row's span (so the hole does), the other
 * three pairs have one member in the row above and one below, each at most one column away (so the
 * hole lies in both of those spans widened by one). Outside this range every pixel stays a hole,
 * untouched. */
void crack_rows_reach(const int32_t *span, int w, int h, int y, int *x0, int *x1)
{
    int r0, r1, a0, a1, b0, b1;
    crack_cov(span, w, h, y, &r0, &r1);
    crack_cov(span, w, h, y - 1, &a0, &a1);
    crack_cov(span, w, h, y + 1, &b0, &b1);
    if (a0 < a1 && b0 < b1) {
        int d0 = (a0 > b0 ? a0 : b0) - 1, d1 = (a1 < b1 ? a1 : b1) + 1;
        if (d0 < 0) d0 = 0;
        if (d1 > w) d1 = w;
        if (d0 < d1) {
            if (r0 >= r1) {
                r0 = d0;
                r1 = d1;
            } else {
                if (d0 < r0) r0 = d0;
                if (d1 > r1) r1 = d1;
            }
        }
    }
    *x0 = r0;
    *x1 = r1;
}

/* The columns of row y the pass reads from its copy: its own reach and the reach of the row below
 * (as the row above of that one), each widened by one for the left/right and diagonal neighbours. */
static void crack_copy_range(const int32_t *span, int w, int h, int y, int *x0, int *x1)
{
    int p0, p1, q0, q1;
    crack_rows_reach(span, w, h, y, &p0, &p1);
    crack_rows_reach(span, w, h, y + 1, &q0, &q1);
    int c0 = w, c1 = 0;
    if (p0 < p1) {
        c0 = p0 - 1;
        c1 = p1 + 1;
    }
    if (q0 < q1) {
        if (q0 - 1 < c0) c0 = q0 - 1;
        if (q1 + 1 > c1) c1 = q1 + 1;
    }
    *x0 = c0 < 0 ? 0 : c0;
    *x1 = c1 > w ? w : c1;
}

void crack_fill(warp_out *f, crack_buf *b, double rel_tol, crack_stats *st)
{
    crack_fill_rows(f, b, rel_tol, NULL, st);
}

void crack_fill_rows(warp_out *f, crack_buf *b, double rel_tol, const int32_t *span, crack_stats *st)
{
    LDIR_ASSERT(f && b && f->rgb && f->a && f->z && f->src && f->w > 0 && f->h > 0);
    LDIR_ASSERT(b->f && b->src && b->w >= f->w);
    LDIR_ASSERT(isfinite(rel_tol) && rel_tol >= 0);
    if (rel_tol == 0) rel_tol = CRACK_REL_TOL;
    float tol = (float)rel_tol, onep = 1.0f + tol;
    const int w = f->w, h = f->h;
    size_t nfill = 0, nrepl = 0;
    /* two row copies: slot 0 and 1 of b, 5 floats and one src per pixel each */
    float *slot_f[2] = {b->f, b->f + 5 * (size_t)w};
    uint32_t *slot_s[2] = {b->src, b->src + w};
    crack_row rows[2], below;
    int cur = 0, c0, c1;
    crack_copy_range(span, w, h, 0, &c0, &c1);
    crack_row_copy(f, 0, c0, c1, slot_f[0], slot_s[0], &rows[0]);
    for (int j = 0; j < h; j++) {
        const crack_row *U = j > 0 ? &rows[cur ^ 1] : NULL, *C = &rows[cur], *D = NULL;
        size_t p = (size_t)j * (size_t)w;
        int x0, x1;
        crack_rows_reach(span, w, h, j, &x0, &x1);
        if (x0 < x1) {
            if (j + 1 < h) { /* not yet written: read in place */
                size_t q = p + (size_t)w;
                below = (crack_row){f->rgb + 3 * q, f->a + q, f->z + q, f->src + q};
                D = &below;
            }
            float *orgb = f->rgb + 3 * p, *oa = f->a + p, *oz = f->z + p;
            uint32_t *osrc = f->src + p;
            /* counted in registers: an array indexed by the result would chain every pixel
             * through a store and a reload */
            int res;
            if (w == 1) {
                res = crack_border(U, C, D, 0, 0, 0, tol, onep, orgb, oa, oz, osrc);
                nfill += res == 1;
                nrepl += res == 2;
            } else {
                /* the border columns have one horizontal neighbour; the middle has all eight
                 * neighbours when the rows above and below exist */
                int m0 = x0 > 1 ? x0 : 1, m1 = x1 < w - 1 ? x1 : w - 1;
                if (x0 == 0) {
                    res = crack_border(U, C, D, 0, 0, 1, tol, onep, orgb, oa, oz, osrc);
                    nfill += res == 1;
                    nrepl += res == 2;
                }
                if (U && D) {
                    crack_flags(U, C, D, m0, m1, onep, b->flag);
                    for (int i = m0; i < m1; i++) {
                        if (!b->flag[i]) continue;
                        res = crack_exact(U, C, D, (size_t)i, 1, 1, C->a[i] == 0, C->z[i], tol, onep, orgb,
                                          oa, oz, osrc);
                        nfill += res == 1;
                        nrepl += res == 2;
                    }
                } else {
                    for (int i = m0; i < m1; i++) {
                        res = crack_border(U, C, D, (size_t)i, 1, 1, tol, onep, orgb, oa, oz, osrc);
                        nfill += res == 1;
                        nrepl += res == 2;
                    }
                }
                if (x1 == w) {
                    res = crack_border(U, C, D, (size_t)w - 1, 1, 0, tol, onep, orgb, oa, oz, osrc);
                    nfill += res == 1;
                    nrepl += res == 2;
                }
            }
        }
        /* the next row's copy goes into the slot of the row above, which is no longer needed */
        if (j + 1 < h) {
            cur ^= 1;
            crack_copy_range(span, w, h, j + 1, &c0, &c1);
            crack_row_copy(f, j + 1, c0, c1, slot_f[cur], slot_s[cur], &rows[cur]);
        }
    }
    if (st) {
        st->filled = nfill;
        st->replaced = nrepl;
    }
}
