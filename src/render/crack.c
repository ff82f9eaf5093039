/* crack.c: depth-aware 1-pixel crack fill after the warp (issue 4, fix 3; rules in crack.h).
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
    size_t nf, ns;
    if (alloc_size3((size_t)w, 2 * 5, sizeof(float), &nf) || alloc_size3((size_t)w, 2, sizeof(uint32_t), &ns))
        return err_set(e, LDIR_ENOMEM, NULL, 0, "crack_buf_init: width %d too large", w);
    b->f = ldir_malloc(nf);
    b->src = ldir_malloc(ns);
    if (!b->f || !b->src) {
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

/* Pixel i of the current row C (U above, D below, either NULL at the border; hl/hr: a left/right
 * neighbour exists). Writes the output row (orgb, oa, oz, osrc) at i. Returns 0, 1 filled,
 * 2 replaced. */
static inline __attribute__((always_inline)) int crack_pixel(const crack_row *U, const crack_row *C,
                                                             const crack_row *D, size_t i, int hl,
                                                             int hr, float tol, float onep,
                                                             float *orgb, float *oa, float *oz,
                                                             uint32_t *osrc)
{
    int hole = C->a[i] == 0;
    float zp = C->z[i];
    /* Fast reject for the common case, an interior covered pixel that is not far: every pair has one
     * member among left, up, up-left, up-right, and rule 2 needs that member nearer than
     * zp / (1 + tol). The test uses z only (a hole's z does not matter: it can only let the pixel
     * through to the exact tests); NaN compares false, i.e. as "not nearer", as in crack_try. */
    if (!hole && hl && hr && U && D) {
        int any = (C->z[i - 1] * onep < zp) | (U->z[i] * onep < zp) | (U->z[i - 1] * onep < zp) |
                  (U->z[i + 1] * onep < zp);
        if (!any) return 0;
    }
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

static void crack_row_copy(const warp_out *f, int j, float *dst, uint32_t *dsrc, crack_row *r)
{
    size_t w = (size_t)f->w, p = (size_t)j * w;
    float *rgb = dst, *a = dst + 3 * w, *z = dst + 4 * w;
    memcpy(rgb, f->rgb + 3 * p, 3 * w * sizeof(float));
    memcpy(a, f->a + p, w * sizeof(float));
    memcpy(z, f->z + p, w * sizeof(float));
    memcpy(dsrc, f->src + p, w * sizeof(uint32_t));
    r->rgb = rgb;
    r->a = a;
    r->z = z;
    r->src = dsrc;
}

void crack_fill(warp_out *f, crack_buf *b, double rel_tol, crack_stats *st)
{
    LDIR_ASSERT(f && b && f->rgb && f->a && f->z && f->src && f->w > 0 && f->h > 0);
    LDIR_ASSERT(b->f && b->src && b->w >= f->w);
    LDIR_ASSERT(isfinite(rel_tol) && rel_tol >= 0);
    if (rel_tol == 0) rel_tol = CRACK_REL_TOL;
    float tol = (float)rel_tol, onep = 1.0f + tol;
    size_t w = (size_t)f->w, cnt[3] = {0, 0, 0};
    /* two row copies: slot 0 and 1 of b, 5 floats and one src per pixel each */
    float *slot_f[2] = {b->f, b->f + 5 * w};
    uint32_t *slot_s[2] = {b->src, b->src + w};
    crack_row rows[2], below;
    int cur = 0;
    crack_row_copy(f, 0, slot_f[0], slot_s[0], &rows[0]);
    for (int j = 0; j < f->h; j++) {
        const crack_row *U = j > 0 ? &rows[cur ^ 1] : NULL, *C = &rows[cur], *D = NULL;
        size_t p = (size_t)j * w;
        if (j + 1 < f->h) { /* not yet written: read in place */
            size_t q = p + w;
            below = (crack_row){f->rgb + 3 * q, f->a + q, f->z + q, f->src + q};
            D = &below;
        }
        float *orgb = f->rgb + 3 * p, *oa = f->a + p, *oz = f->z + p;
        uint32_t *osrc = f->src + p;
        if (w == 1) {
            cnt[crack_pixel(U, C, D, 0, 0, 0, tol, onep, orgb, oa, oz, osrc)]++;
        } else {
            cnt[crack_pixel(U, C, D, 0, 0, 1, tol, onep, orgb, oa, oz, osrc)]++;
            for (size_t i = 1; i + 1 < w; i++)
                cnt[crack_pixel(U, C, D, i, 1, 1, tol, onep, orgb, oa, oz, osrc)]++;
            cnt[crack_pixel(U, C, D, w - 1, 1, 0, tol, onep, orgb, oa, oz, osrc)]++;
        }
        /* the next row's copy goes into the slot of the row above, which is no longer needed */
        if (j + 1 < f->h) {
            cur ^= 1;
            crack_row_copy(f, j + 1, slot_f[cur], slot_s[cur], &rows[cur]);
        }
    }
    if (st) {
        st->filled = cnt[1];
        st->replaced = cnt[2];
    }
}
