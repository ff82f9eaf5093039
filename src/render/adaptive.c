/* adaptive.c: the adaptive renderer's reference selection (adaptive.h; thesis 3.4.1 "a mere look
 * up of the patch lookup table", 3.3.5): y-range in view, lookup, union, frustum cull. */
#include "render/adaptive.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/fsutil.h"
#include "core/lex.h"
#include "core/log.h"
#include "core/vmath.h"
#include "data/layout.h"
#include "data/prep_source.h"

#define ADAPTIVE_IDS_FIRST 1024 /* first capacity of a band's id list (ldir_grow) */

void adaptive_bands_free(adaptive_bands *b)
{
    if (!b) return;
    ldir_free(b->li);
    ldir_free(b->off);
    ldir_free(b->id);
    ldir_free(b);
}

int adaptive_bands_make(const lookup_table *t, adaptive_bands **out, ldir_err *e)
{
    *out = NULL;
    const size_t ncol = (size_t)t->nr * t->nth, n = ncol * t->nband;
    if (!n) return 0;
    adaptive_bands *B = ldir_calloc(1, sizeof *B);
    size_t cap = 0, m = 0;
    if (!B || !(B->li = ldir_calloc(n, sizeof *B->li)) || !(B->off = ldir_calloc(n + 1, sizeof *B->off)))
        goto oom;
    for (size_t col = 0; col < ncol; col++)
        for (uint32_t b = 0; b < t->nband; b++) {
            const size_t x = col * t->nband + b;
            const uint32_t li = t->cell[(size_t)b * ncol + col];
            B->li[x] = li;
            if (b > 0 && li != B->li[x - 1]) { /* ids of li not in the previous band's list */
                const uint32_t lp = B->li[x - 1];
                const uint32_t *l = t->ids + t->list_off[li], nl = t->list_off[li + 1] - t->list_off[li];
                const uint32_t *pr = t->ids + t->list_off[lp], np = t->list_off[lp + 1] - t->list_off[lp];
                for (uint32_t i = 0, j = 0; i < nl; i++) { /* both ascending (lookup.h) */
                    while (j < np && pr[j] < l[i]) j++;
                    if (j < np && pr[j] == l[i]) continue;
                    if (m >= UINT32_MAX) goto skip; /* (no dataset comes near) */
                    if (ldir_grow((void **)&B->id, &cap, m + 1, sizeof *B->id, ADAPTIVE_IDS_FIRST)) goto oom;
                    B->id[m++] = l[i];
                }
            }
            B->off[x + 1] = (uint32_t)m;
        }
    *out = B;
    return 0;
skip:
    adaptive_bands_free(B);
    return 0;
oom:
    adaptive_bands_free(B);
    return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for the lookup's band additions");
}

/* Each circle's band additions (adaptive.h). */
static int adaptive_bands_all(adaptive_set *a, ldir_err *e)
{
    int rc = 0;
    for (uint32_t c = 0; c < a->lut.ncircle && !rc; c++) rc = adaptive_bands_make(&a->lut.circles[c], &a->bands[c], e);
    return rc;
}

/* Patch boxes (6 doubles each): world AABB of the valid pixels, unprojected through pixel centres
 * with the view's camera (store.h: patch pixel (a, b) is view pixel (x0 + a, y0 + b)). */
static int adaptive_boxes(adaptive_set *a, ldir_err *e)
{
    const store *s = &a->st;
    a->box = ldir_calloc((size_t)(s->npatch ? s->npatch : 1), 6 * sizeof *a->box);
    if (!a->box) return err_set(e, LDIR_ENOMEM, s->path, 0, "out of memory for patch boxes");
    for (int k = 0; k < 3; k++) {
        a->lo[k] = INFINITY;
        a->hi[k] = -INFINITY;
    }
    for (uint32_t i = 0; i < s->npatch; i++) {
        store_patch p;
        if (store_load_patch(s, i, &p, e)) return e ? e->code : 1;
        const cam *c = &a->ds->views[p.view].cam;
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (int y = 0; y < p.h; y++)
            for (int x = 0; x < p.w; x++) {
                size_t k = (size_t)y * (size_t)p.w + (size_t)x;
                if (!p.valid[k]) continue;
                v3 w = cam_unproject(c, p.x0 + x + 0.5, p.y0 + y + 0.5, p.depth[k]);
                const double q[3] = {w.x, w.y, w.z};
                for (int d = 0; d < 3; d++) {
                    if (q[d] < lo[d]) lo[d] = q[d];
                    if (q[d] > hi[d]) hi[d] = q[d];
                }
            }
        store_patch_free(&p);
        for (int d = 0; d < 3; d++) {
            a->box[6 * i + d] = lo[d];
            a->box[6 * i + 3 + d] = hi[d];
            if (lo[d] < a->lo[d]) a->lo[d] = lo[d];
            if (hi[d] > a->hi[d]) a->hi[d] = hi[d];
        }
    }
    return 0;
}

int adaptive_open(adaptive_set *a, const dataset *ds, ldir_err *e)
{
    memset(a, 0, sizeof *a);
    a->ds = ds;
    char dir[DATASET_PATH_MAX], lut[DATASET_PATH_MAX + 32];
    if (fs_join(dir, sizeof dir, ds->dir, PREP_DIR, e)) return e ? e->code : 1;
    if (!fs_is_dir(dir))
        return err_set(e, LDIR_EMISSING, ds->dir, 0, "no adaptive data: run ldir prep");
    int rc = prep_source_check(dir, ds, e); /* before a byte of its files is parsed */
    if (rc) return rc;
    if ((rc = store_open(dir, &a->st, e))) return rc;
    if (a->st.nview != (uint32_t)ds->nviews) {
        rc = err_set(e, LDIR_EFORMAT, a->st.path, 0, "%u views, the dataset has %d: run ldir prep again",
                     a->st.nview, ds->nviews);
        goto fail;
    }
    for (uint32_t v = 0; v < a->st.nview; v++)
        if (a->st.view_w[v] != (uint32_t)ds->views[v].cam.w || a->st.view_h[v] != (uint32_t)ds->views[v].cam.h) {
            rc = err_set(e, LDIR_EFORMAT, a->st.path, 0, "view %u is %ux%u, the dataset's is %dx%d", v,
                         a->st.view_w[v], a->st.view_h[v], ds->views[v].cam.w, ds->views[v].cam.h);
            goto fail;
        }
    snprintf(lut, sizeof lut, "%s/%s", dir, PREP_LOOKUP);
    if ((rc = lookup_read(lut, a->st.npatch, &a->lut, e))) goto fail;
    if ((rc = adaptive_boxes(a, e))) goto fail;
    if ((rc = adaptive_bands_all(a, e))) goto fail;
    return 0;
fail:
    adaptive_close(a);
    return rc;
}

void adaptive_close(adaptive_set *a)
{
    if (!a) return;
    store_close(&a->st);
    for (uint32_t c = 0; c < LOOKUP_MAX_CIRCLES; c++) {
        adaptive_bands_free(a->bands[c]);
    }
    lookup_set_free(&a->lut);
    ldir_free(a->box);
    memset(a, 0, sizeof *a);
}

/* The five planes of the camera's frustum grown by g pixels, in camera space, as n . p + d >= 0
 * inside (camera.h: u = fx x / z + cx, so u >= -g <=> fx x + (cx + g) z >= 0, and so on). */
static void adaptive_planes(const cam *c, int g, double pl[5][4])
{
    const double G = g;
    const double P[5][4] = {
        {c->fx, 0, c->cx + G, 0},                 /* u >= -g */
        {-c->fx, 0, c->w + G - c->cx, 0},         /* u <= w + g */
        {0, c->fy, c->cy + G, 0},                 /* v >= -g */
        {0, -c->fy, c->h + G - c->cy, 0},         /* v <= h + g */
        {0, 0, 1, -ADAPTIVE_NEAR},                /* z >= near */
    };
    memcpy(pl, P, sizeof P);
}

/* 1 if the world box lies entirely on the outer side of one plane. The corners in camera space
 * are m4_mul_point(w2c, corner) term for term (the same products summed in the same order, so the
 * same doubles), with the 18 products computed once instead of 8 times. */
static int adaptive_box_out(const cam *c, const double pl[5][4], const double *lo, const double *hi)
{
    const double(*M)[4] = c->w2c.m;
    double P[3][3][2]; /* P[row][axis][0: lo, 1: hi] = M[row][axis] * corner coordinate */
    for (int r = 0; r < 3; r++)
        for (int a = 0; a < 3; a++) {
            P[r][a][0] = M[r][a] * lo[a];
            P[r][a][1] = M[r][a] * hi[a];
        }
    v3 q[8];
    for (int k = 0; k < 8; k++) {
        const int bx = k & 1, by = (k >> 1) & 1, bz = (k >> 2) & 1;
        q[k] = v3_make(P[0][0][bx] + P[0][1][by] + P[0][2][bz] + M[0][3],
                       P[1][0][bx] + P[1][1][by] + P[1][2][bz] + M[1][3],
                       P[2][0][bx] + P[2][1][by] + P[2][2][bz] + M[2][3]);
    }
    for (int p = 0; p < 5; p++) {
        int k = 0;
        for (; k < 8; k++)
            if (pl[p][0] * q[k].x + pl[p][1] * q[k].y + pl[p][2] * q[k].z + pl[p][3] >= 0.0) break;
        if (k == 8) return 1;
    }
    return 0;
}

/* Step 1 of adaptive.h: the world y-range of the object box inside the grown frustum. Returns 0
 * if the box is wholly behind the near plane. */
static int adaptive_y_range(const adaptive_set *a, const cam *c, int g, double *y_lo, double *y_hi)
{
    double z0 = INFINITY, z1 = -INFINITY;
    for (int k = 0; k < 8; k++) {
        v3 w = v3_make(k & 1 ? a->hi[0] : a->lo[0], k & 2 ? a->hi[1] : a->lo[1], k & 4 ? a->hi[2] : a->lo[2]);
        double z = m4_mul_point(c->w2c, w).z;
        if (z < z0) z0 = z;
        if (z > z1) z1 = z;
    }
    if (z1 < ADAPTIVE_NEAR) return 0;
    if (z0 < ADAPTIVE_NEAR) z0 = ADAPTIVE_NEAR;
    double lo = INFINITY, hi = -INFINITY;
    const double us[2] = {-(double)g, c->w + (double)g}, vs[2] = {-(double)g, c->h + (double)g};
    const double zs[2] = {z0, z1};
    for (int k = 0; k < 8; k++) {
        v3 w = cam_unproject(c, us[k & 1], vs[(k >> 1) & 1], zs[k >> 2]);
        if (w.y < lo) lo = w.y;
        if (w.y > hi) hi = w.y;
    }
    if (lo < a->lo[1]) lo = a->lo[1];
    if (hi > a->hi[1]) hi = a->hi[1];
    if (lo > hi) return 0;
    *y_lo = lo;
    *y_hi = hi;
    return 1;
}

/* Marks of one selection: the patch bitmap and, per circle, which lists are already in it. */
typedef struct adaptive_marks {
    uint64_t *bits;                         /* [ceil(npatch / 64)] */
    uint64_t *seen;                         /* lists already ORed in, all circles */
    size_t seen_off[LOOKUP_MAX_CIRCLES + 1]; /* circle c's list bits start at word seen_off[c] */
} adaptive_marks;

/* Mark the lists of every band [q.band0, q.band1) of the cell at (r, az). A list is ORed in once
 * however many bands and cells name it: identical lists are stored once (lookup.h), and bands and
 * the widening's neighbouring cells share many; the union, hence the selection, is unchanged. */
static void adaptive_mark_in(const adaptive_set *a, uint32_t circle, double y_lo, double y_hi, double r,
                             double az, adaptive_marks *mk, int *flags)
{
    lookup_result q;
    lookup_query_in(&a->lut, circle, y_lo, y_hi, r, az, &q);
    *flags |= q.flags;
    if (q.band0 >= q.band1) return;
    const lookup_table *t = &a->lut.circles[q.circle];
    LDIR_ASSERT(q.band1 <= t->nband && q.ir < t->nr && q.ith < t->nth);
    uint64_t *seen = mk->seen + mk->seen_off[q.circle];
    const adaptive_bands *B = a->bands[q.circle];
    const size_t x0 = ((size_t)q.ir * t->nth + q.ith) * t->nband; /* the column in B */
    for (uint32_t b = q.band0; b < q.band1; b++) {
        const uint32_t li = B ? B->li[x0 + b] : t->cell[((size_t)b * t->nr + q.ir) * t->nth + q.ith];
        LDIR_ASSERT(li < t->nlist);
        const uint64_t bit = (uint64_t)1 << (li & 63);
        if (seen[li >> 6] & bit) continue; /* in the bitmap already */
        seen[li >> 6] |= bit;
        if (B && b > q.band0) { /* the previous band's list is in: only what this one adds */
            for (uint32_t k = B->off[x0 + b]; k < B->off[x0 + b + 1]; k++)
                mk->bits[B->id[k] >> 6] |= (uint64_t)1 << (B->id[k] & 63);
            continue;
        }
        const uint32_t *l = t->ids + t->list_off[li], m = t->list_off[li + 1] - t->list_off[li];
        for (uint32_t i = 0; i < m; i++) mk->bits[l[i] >> 6] |= (uint64_t)1 << (l[i] & 63);
    }
}

/* The circle a camera at distance r from the axis queries (lookup_query's: the largest radius
 * <= r, or the smallest) with its flags. The camera needs that circle's samples and those of
 * every circle inside it: theirs are denser (3.5.2), and prep keeps a surface in an outer circle's
 * set only where the inner ones do not hold it, so an outer circle's table alone leaves holes. */
static uint32_t adaptive_circle(const adaptive_set *a, double y_lo, double y_hi, double r, int *flags)
{
    lookup_result q;
    lookup_query(&a->lut, y_lo, y_hi, r, 0.0, &q);
    *flags |= q.flags & LOOKUP_F_CIRCLE_CLAMPED;
    return q.circle;
}

/* Mark the lists of the cell at (r, az) in every circle the camera needs (adaptive_circle). */
static void adaptive_mark(const adaptive_set *a, double y_lo, double y_hi, double r, double az,
                          adaptive_marks *mk, int *flags)
{
    const uint32_t top = adaptive_circle(a, y_lo, y_hi, r, flags);
    for (uint32_t ci = 0; ci <= top; ci++) adaptive_mark_in(a, ci, y_lo, y_hi, r, az, mk, flags);
}

/* Words of the patch bitmap and list offsets per circle (adaptive_marks layout). */
static size_t adaptive_words(const adaptive_set *a, size_t seen_off[LOOKUP_MAX_CIRCLES + 1])
{
    const uint32_t nc = a->lut.ncircle;
    LDIR_ASSERT(nc <= LOOKUP_MAX_CIRCLES);
    seen_off[0] = 0;
    for (uint32_t ci = 0; ci < nc; ci++)
        seen_off[ci + 1] = seen_off[ci] + ((size_t)a->lut.circles[ci].nlist + 63) / 64;
    return ((size_t)a->st.npatch + 63) / 64;
}

/* Is patch id culled by the grown frustum of c (planes pl), or without valid pixels? */
static int adaptive_culled(const adaptive_set *a, const cam *c, const double pl[5][4], uint32_t id)
{
    const double *bx = a->box + 6 * (size_t)id;
    return !(bx[0] <= bx[3]) || adaptive_box_out(c, pl, bx, bx + 3);
}

/* Size cov for a and clear it (an empty selection). */
static int adaptive_cover_reset(const adaptive_set *a, adaptive_cover *cov, ldir_err *e)
{
    size_t off[LOOKUP_MAX_CIRCLES + 1];
    const size_t pw = adaptive_words(a, off), words = pw + off[a->lut.ncircle];
    if (cov->words != words || cov->np != a->st.npatch) {
        adaptive_cover_free(cov);
        cov->bits = ldir_calloc(words ? words : 1, sizeof *cov->bits);
        cov->culled = ldir_calloc(a->st.npatch ? a->st.npatch : 1, sizeof *cov->culled);
        if (!cov->bits || !cov->culled) {
            adaptive_cover_free(cov);
            return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for a selection's cover");
        }
        cov->words = words;
        cov->np = a->st.npatch;
    } else if (words) {
        memset(cov->bits, 0, words * sizeof *cov->bits);
    }
    cov->nculled = 0;
    return 0;
}

int adaptive_select(const adaptive_set *a, const cam *c, int guard, uint32_t *ids, uint32_t cap,
                    uint32_t *n, adaptive_stats *st, ldir_err *e)
{
    return adaptive_select_cover(a, c, guard, 0.0, 1.0, ids, cap, n, st, NULL, e);
}

int adaptive_select_wide(const adaptive_set *a, const cam *c, int guard, double widen_deg,
                         double widen_ratio, uint32_t *ids, uint32_t cap, uint32_t *n,
                         adaptive_stats *st, ldir_err *e)
{
    return adaptive_select_cover(a, c, guard, widen_deg, widen_ratio, ids, cap, n, st, NULL, e);
}

int adaptive_select_cover(const adaptive_set *a, const cam *c, int guard, double widen_deg,
                          double widen_ratio, uint32_t *ids, uint32_t cap, uint32_t *n,
                          adaptive_stats *stp, adaptive_cover *cov, ldir_err *e)
{
    adaptive_stats st0, *st = stp ? stp : &st0;
    memset(st, 0, sizeof *st);
    *n = 0;
    const uint32_t np = a->st.npatch;
    if (cap < np) return err_set(e, LDIR_EUSAGE, NULL, 0, "adaptive_select: %u ids for %u patches", cap, np);
    if (guard < 0) guard = 0;
    if (!(widen_deg >= 0.0 && widen_deg <= 180.0) || !(widen_ratio >= 1.0 && isfinite(widen_ratio)))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "adaptive_select: bad widening %g deg, ratio %g",
                       widen_deg, widen_ratio);
    if (cov && adaptive_cover_reset(a, cov, e)) return e ? e->code : 1;
    if (np == 0 || !(a->lo[0] <= a->hi[0])) return 0;
    double y_lo, y_hi;
    if (!adaptive_y_range(a, c, guard, &y_lo, &y_hi)) return 0;
    st->y_lo = y_lo;
    st->y_hi = y_hi;
    v3 o = cam_center(c);
    const double r = hypot(o.x, o.z), az = atan2(o.x, o.z);
    /* union of the bands' lists: a bitmap, read back in ascending order; then the lists' bits
     * (the cover's own block when one is asked for: it keeps both) */
    adaptive_marks mk;
    const size_t pw = adaptive_words(a, mk.seen_off);
    uint64_t *bits = cov ? cov->bits : ldir_calloc(pw + mk.seen_off[a->lut.ncircle], sizeof *bits);
    if (!bits) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory selecting patches");
    mk.bits = bits;
    mk.seen = bits + pw;
    adaptive_mark(a, y_lo, y_hi, r, az, &mk, &st->flags);
    if (a->frustum_only) /* diagnostics: every patch, the cull alone decides */
        for (uint32_t i = 0; i < np; i++) bits[i >> 6] |= (uint64_t)1 << (i & 63);
    if (widen_deg > 0.0 || widen_ratio > 1.0) {
        /* every cell the range [az -+ widen] x [r / ratio, r * ratio] meets: sample it at half
         * the cell size, ends included (cells are convex in (r, az)) */
        int fl = 0;
        const uint32_t top = adaptive_circle(a, y_lo, y_hi, r * widen_ratio, &fl);
        double dth = INFINITY, dr = INFINITY; /* half the smallest cell of the circles in use */
        for (uint32_t ci = 0; ci <= top; ci++) {
            const lookup_table *t = &a->lut.circles[ci];
            dth = fmin(dth, LDIR_PI / t->nth);
            dr = fmin(dr, 0.5 * (t->r_out - t->r_in) / t->nr);
        }
        const double A = widen_deg * LDIR_PI / 180.0, r0 = r / widen_ratio, r1 = r * widen_ratio;
        const int nth = (int)ceil(2.0 * A / dth), nr = (int)ceil((r1 - r0) / dr);
        for (int i = 0; i <= nr; i++)
            for (int j = 0; j <= nth; j++)
                adaptive_mark(a, y_lo, y_hi, nr ? r0 + (r1 - r0) * i / nr : r,
                              nth ? az - A + 2.0 * A * j / nth : az, &mk, &st->flags);
    }
    double pl[5][4];
    adaptive_planes(c, guard, pl);
    uint32_t k = 0;
    for (size_t w = 0; w < pw; w++) {
        for (uint64_t m = bits[w]; m; m &= m - 1) {
            uint32_t id = (uint32_t)w * 64 + (uint32_t)__builtin_ctzll(m);
            st->listed++;
            if (adaptive_culled(a, c, pl, id)) {
                st->culled++;
                if (cov) cov->culled[cov->nculled++] = id;
                continue;
            }
            ids[k++] = id;
        }
    }
    if (!cov) ldir_free(bits);
    *n = k;
    return 0;
}

/* Is id in the ascending list l[0..m)? */
static int adaptive_in_list(const uint32_t *l, uint32_t m, uint32_t id)
{
    uint32_t lo = 0, hi = m;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (l[mid] < id) lo = mid + 1;
        else hi = mid;
    }
    return lo < m && l[lo] == id;
}

/* own = adaptive_select(c), W = the covered selection, U_W its listed set, C_W = U_W \ W (culled
 * at W's camera), U_c the lists c's query names. own is a subset of W iff every p in U_c outside
 * W is culled at c, and U_c \ W = (U_c \ U_W) + (U_c n C_W): the first part lies in the lists W
 * did not OR in (a list it did is inside U_W), the second is tested patch by patch (C_W is short). */
/* adaptive_covers for one circle's table: *yes = 0 if a patch its lists name at c's cell (every
 * band [y_lo, y_hi] meets) is outside W and not culled at c. */
static void adaptive_covers_in(const adaptive_set *a, const adaptive_cover *cov, uint32_t circle, size_t pw,
                               const size_t *off, const cam *c, double pl[5][4], double y_lo, double y_hi,
                               int *yes)
{
    const v3 o = cam_center(c);
    lookup_result q;
    lookup_query_in(&a->lut, circle, y_lo, y_hi, hypot(o.x, o.z), atan2(o.x, o.z), &q);
    if (q.band0 >= q.band1) return; /* no list: U_c is empty */
    const uint64_t *listed = cov->bits;
    const lookup_table *t = &a->lut.circles[q.circle];
    LDIR_ASSERT(q.band1 <= t->nband && q.ir < t->nr && q.ith < t->nth);
    const uint64_t *seen = listed + pw + off[q.circle];
    const adaptive_bands *B = a->bands[q.circle];
    const size_t x0 = ((size_t)q.ir * t->nth + q.ith) * t->nband; /* the column in B */
    for (uint32_t b = q.band0; b < q.band1 && *yes; b++) {
        const uint32_t li = B ? B->li[x0 + b] : t->cell[((size_t)b * t->nr + q.ir) * t->nth + q.ith];
        if (seen[li >> 6] >> (li & 63) & 1) continue; /* W has all of it */
        if (B && b > q.band0) { /* the previous band's list is checked or in W: what this one adds */
            for (uint32_t k = B->off[x0 + b]; k < B->off[x0 + b + 1] && *yes; k++) {
                const uint32_t p = B->id[k];
                if (!(listed[p >> 6] >> (p & 63) & 1) && !adaptive_culled(a, c, pl, p)) *yes = 0;
            }
            continue;
        }
        const uint32_t *l = t->ids + t->list_off[li], m = t->list_off[li + 1] - t->list_off[li];
        for (uint32_t i = 0; i < m && *yes; i++)
            if (!(listed[l[i] >> 6] >> (l[i] & 63) & 1) && !adaptive_culled(a, c, pl, l[i])) *yes = 0;
    }
    for (uint32_t i = 0; i < cov->nculled && *yes; i++) {
        const uint32_t p = cov->culled[i];
        if (adaptive_culled(a, c, pl, p)) continue;
        for (uint32_t b = q.band0; b < q.band1; b++) {
            const uint32_t li = t->cell[((size_t)b * t->nr + q.ir) * t->nth + q.ith];
            if (adaptive_in_list(t->ids + t->list_off[li], t->list_off[li + 1] - t->list_off[li], p)) {
                *yes = 0;
                break;
            }
        }
    }
}

int adaptive_covers(const adaptive_set *a, const adaptive_cover *cov, const cam *c, int guard, int *yes,
                    ldir_err *e)
{
    *yes = 1;
    size_t off[LOOKUP_MAX_CIRCLES + 1];
    const size_t pw = adaptive_words(a, off);
    if (!cov || !cov->bits || cov->np != a->st.npatch || cov->words != pw + off[a->lut.ncircle])
        return err_set(e, LDIR_EUSAGE, NULL, 0, "adaptive_covers: the cover is not of this set");
    if (guard < 0) guard = 0;
    const uint32_t np = a->st.npatch;
    double y_lo, y_hi;
    if (np == 0 || !(a->lo[0] <= a->hi[0]) || !adaptive_y_range(a, c, guard, &y_lo, &y_hi))
        return 0; /* c selects nothing */
    const v3 o = cam_center(c);
    double pl[5][4];
    adaptive_planes(c, guard, pl);
    const uint64_t *listed = cov->bits;
    if (a->frustum_only) { /* U_c is every patch */
        for (uint32_t p = 0; p < np && *yes; p++)
            if (!(listed[p >> 6] >> (p & 63) & 1) && !adaptive_culled(a, c, pl, p)) *yes = 0;
        for (uint32_t i = 0; i < cov->nculled && *yes; i++)
            if (!adaptive_culled(a, c, pl, cov->culled[i])) *yes = 0;
        return 0;
    }
    int flags = 0;
    const uint32_t top = adaptive_circle(a, y_lo, y_hi, hypot(o.x, o.z), &flags);
    for (uint32_t ci = 0; ci <= top && *yes; ci++) adaptive_covers_in(a, cov, ci, pw, off, c, pl, y_lo, y_hi, yes);
    return 0;
}

int adaptive_cover_copy(adaptive_cover *dst, const adaptive_cover *src, ldir_err *e)
{
    if (dst->words != src->words || dst->np != src->np) {
        adaptive_cover_free(dst);
        dst->bits = ldir_calloc(src->words ? src->words : 1, sizeof *dst->bits);
        dst->culled = ldir_calloc(src->np ? src->np : 1, sizeof *dst->culled);
        if (!dst->bits || !dst->culled) {
            adaptive_cover_free(dst);
            return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory copying a selection's cover");
        }
        dst->words = src->words;
        dst->np = src->np;
    }
    if (src->words) memcpy(dst->bits, src->bits, src->words * sizeof *dst->bits);
    if (src->nculled) memcpy(dst->culled, src->culled, src->nculled * sizeof *dst->culled);
    dst->nculled = src->nculled;
    return 0;
}

void adaptive_cover_free(adaptive_cover *cov)
{
    if (!cov) return;
    ldir_free(cov->bits);
    ldir_free(cov->culled);
    memset(cov, 0, sizeof *cov);
}
