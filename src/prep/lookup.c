/* lookup.c: building the patch lookup table, visibility regions over the walk annulus and the
 * (band, r, theta) table with shared lists (thesis 3.3.5, Table 3.2; 3.5.2). The table's query
 * and file format are data/lookup_table.c. */
#include "prep/lookup.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/vmath.h"

#define LOOKUP_TWO_PI (2.0 * LDIR_PI)

/* ------------------------------------------------------------------------------------------ */
/* Visibility of a cell */

int lookup_sector_sees(double r0, double r1, double t0, double t1, double ax, double az, double nx,
                       double nz)
{
    /* n.p = r (nx sin t + nz cos t) = r cos(t - phi), phi = the azimuth of n. */
    double phi = atan2(nx, nz);
    double g0 = cos(t0 - phi), g1 = cos(t1 - phi);
    double g = g0 > g1 ? g0 : g1;
    const double dphi = ang_wrap(phi - t0, LOOKUP_TWO_PI);
    if (dphi <= t1 - t0) g = 1.0; /* the outer arc's extreme point in n's direction */
    double best = g >= 0 ? r1 * g : r0 * g;
    return best >= nx * ax + nz * az - LOOKUP_EPS_FRONT;
}

/* ------------------------------------------------------------------------------------------ */
/* Building: interned lists */

typedef struct lookup_builder {
    lookup_table *t;
    size_t cap_lists, cap_ids, nids;
    uint32_t *slot; /* hash table: list index + 1, 0 = empty */
    uint64_t *slot_hash;
    size_t nslot;
} lookup_builder;

static uint64_t lookup_hash(const uint32_t *ids, size_t n)
{
    uint64_t h = 1469598103934665603ull; /* FNV-1a over the ids' bytes and the length */
    for (size_t i = 0; i < n; i++)
        for (int b = 0; b < 4; b++) { h ^= (ids[i] >> (8 * b)) & 0xff; h *= 1099511628211ull; }
    h ^= (uint64_t)n;
    h *= 1099511628211ull;
    return h;
}

/* ldir_grow from 64 items: nonzero (out of memory or range) is the caller's out of memory. */
static int lookup_grow(void **p, size_t *cap, size_t need, size_t elem)
{
    return ldir_grow(p, cap, need, elem, 64);
}

static int lookup_rehash(lookup_builder *B, size_t nslot)
{
    uint32_t *slot = ldir_calloc(nslot, sizeof *slot);
    uint64_t *sh = ldir_calloc(nslot, sizeof *sh);
    if (!slot || !sh) { ldir_free(slot); ldir_free(sh); return -1; }
    for (size_t i = 0; i < B->nslot; i++) {
        if (!B->slot[i]) continue;
        size_t j = (size_t)B->slot_hash[i] & (nslot - 1);
        while (slot[j]) j = (j + 1) & (nslot - 1);
        slot[j] = B->slot[i];
        sh[j] = B->slot_hash[i];
    }
    ldir_free(B->slot);
    ldir_free(B->slot_hash);
    B->slot = slot;
    B->slot_hash = sh;
    B->nslot = nslot;
    return 0;
}

/* Index of the list equal to ids[0..n) (sorted), adding it if new; -1 on out of memory. */
static int64_t lookup_intern(lookup_builder *B, const uint32_t *ids, size_t n)
{
    lookup_table *t = B->t;
    if ((size_t)t->nlist * 2 + 2 > B->nslot && lookup_rehash(B, B->nslot ? B->nslot * 2 : 256)) return -1;
    uint64_t h = lookup_hash(ids, n);
    size_t j = (size_t)h & (B->nslot - 1);
    for (; B->slot[j]; j = (j + 1) & (B->nslot - 1)) {
        if (B->slot_hash[j] != h) continue;
        uint32_t li = B->slot[j] - 1, a = t->list_off[li], b = t->list_off[li + 1];
        if (b - a == n && !memcmp(t->ids + a, ids, n * sizeof *ids)) return li;
    }
    if (t->nlist >= UINT32_MAX - 1 || B->nids + n > UINT32_MAX) return -1;
    if (lookup_grow((void **)&t->list_off, &B->cap_lists, (size_t)t->nlist + 2, sizeof *t->list_off) ||
        lookup_grow((void **)&t->ids, &B->cap_ids, B->nids + n, sizeof *t->ids))
        return -1;
    if (n) memcpy(t->ids + B->nids, ids, n * sizeof *ids);
    B->nids += n;
    t->nlist++;
    t->list_off[t->nlist] = (uint32_t)B->nids;
    B->slot[j] = t->nlist;
    B->slot_hash[j] = h;
    return t->nlist - 1;
}

static int lookup_cmp_u32(const void *a, const void *b)
{
    uint32_t x = *(const uint32_t *)a, y = *(const uint32_t *)b;
    return (x > y) - (x < y);
}

/* Visibility graph (Fig. 3.11) discretised: each cell of each band gets the patches whose
 * half-plane meets it. */
int lookup_set_add(lookup_set *L, const contour_set *c, const lookup_opts *o, ldir_err *e)
{
    if (!(isfinite(o->radius) && o->radius > 0 && isfinite(o->r_in) && isfinite(o->r_out) &&
          o->r_in >= 0 && o->r_in < o->r_out))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: need radius > 0 and 0 <= r_in < r_out, got %g, %g, %g",
                       o->radius, o->r_in, o->r_out);
    if (o->nr < 1 || o->nth < 1 || (uint64_t)o->nr * o->nth > LOOKUP_MAX_CELLS_PER_BAND)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: %u x %u cells per band (1 to %u allowed)",
                       o->nr, o->nth, LOOKUP_MAX_CELLS_PER_BAND);
    if (L->ncircle >= LOOKUP_MAX_CIRCLES)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: more than %u sampling circles", LOOKUP_MAX_CIRCLES);
    if (L->ncircle && !(o->radius > L->circles[L->ncircle - 1].radius))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: circle radius %g is not above the previous %g",
                       o->radius, L->circles[L->ncircle - 1].radius);
    if (c->nband > UINT32_MAX) return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: too many bands");
    for (size_t k = 0; k < c->nedge; k++)
        if (c->edges[k].id < 0 || (uint32_t)c->edges[k].id >= L->npatch)
            return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: patch id %d out of range (%u patches)",
                           c->edges[k].id, L->npatch);

    lookup_table t = {0};
    lookup_builder B = {.t = &t};
    uint32_t *tmp = NULL;
    size_t ncell_band = (size_t)o->nr * o->nth, bytes;
    int rc = 0;
    t.radius = o->radius;
    t.r_in = o->r_in;
    t.r_out = o->r_out;
    t.nr = o->nr;
    t.nth = o->nth;
    t.nband = (uint32_t)c->nband;
    if (alloc_size3(c->nband, ncell_band, sizeof *t.cell, &bytes)) goto nomem;
    t.cell = ldir_malloc(bytes);
    t.band_y = ldir_calloc(2 * (c->nband ? c->nband : 1), sizeof *t.band_y);
    t.list_off = ldir_calloc(1, sizeof *t.list_off);
    B.cap_lists = 1;
    size_t maxe = 1;
    for (size_t b = 0; b < c->nband; b++) if (c->bands[b].count > maxe) maxe = c->bands[b].count;
    tmp = ldir_calloc(maxe, sizeof *tmp);
    if (!t.cell || !t.band_y || !t.list_off || !tmp) goto nomem;

    double dr = (o->r_out - o->r_in) / o->nr, dt = LOOKUP_TWO_PI / o->nth;
    for (size_t b = 0; b < c->nband; b++) {
        const contour_band *cb = &c->bands[b];
        t.band_y[2 * b] = cb->y0;
        t.band_y[2 * b + 1] = cb->y1;
        for (uint32_t i = 0; i < o->nr; i++) {
            double r0 = o->r_in + i * dr, r1 = i + 1 == o->nr ? o->r_out : o->r_in + (i + 1) * dr;
            for (uint32_t j = 0; j < o->nth; j++) {
                double t0 = j * dt, t1 = j + 1 == o->nth ? LOOKUP_TWO_PI : (j + 1) * dt;
                size_t n = 0;
                for (size_t k = 0; k < cb->count; k++) {
                    const contour_edge *ed = &c->edges[c->band_edges[cb->first + k]];
                    if (lookup_sector_sees(r0, r1, t0, t1, ed->seg.x0, ed->seg.z0, ed->nx, ed->nz))
                        tmp[n++] = (uint32_t)ed->id;
                }
                qsort(tmp, n, sizeof *tmp, lookup_cmp_u32);
                size_t u = 0; /* two patches may carry one id: list it once */
                for (size_t k = 0; k < n; k++) if (u == 0 || tmp[k] != tmp[u - 1]) tmp[u++] = tmp[k];
                int64_t li = lookup_intern(&B, tmp, u);
                if (li < 0) goto nomem;
                t.cell[(b * o->nr + i) * o->nth + j] = (uint32_t)li;
            }
        }
    }
    size_t nc = (size_t)L->ncircle + 1;
    lookup_table *nt = ldir_realloc(L->circles, nc * sizeof *nt);
    if (!nt) goto nomem;
    L->circles = nt;
    L->circles[L->ncircle++] = t;
    goto done;
nomem:
    lookup_table_free(&t);
    rc = err_set(e, LDIR_ENOMEM, NULL, 0, "lookup table: out of memory");
done:
    ldir_free(B.slot);
    ldir_free(B.slot_hash);
    ldir_free(tmp);
    return rc;
}

/* ------------------------------------------------------------------------------------------ */
/* Conservative tables from surface points (lookup.h) */

int lookup_ring_interval(double r0, double r1, double phi, double beta, double *half)
{
    (void)phi;
    /* u.c = r cos(theta - phi): the best r is r1 where the cosine is >= 0, else r0 */
    double A;
    if (beta > 0) {
        if (!(beta <= r1)) return 0;
        A = isinf(r1) ? 0.5 * LDIR_PI : acos(fmin(1.0, beta / r1));
    } else if (!(r0 > 0)) {
        A = LDIR_PI;
    } else {
        A = acos(fmax(-1.0, beta / r0));
    }
    *half = A + LOOKUP_EPS_ANGLE;
    return 1;
}

/* Set the bits of the cells j (of nth) whose sector meets [lo, hi] (radians, hi >= lo). */
static void lookup_mark_interval(uint64_t *bits, uint32_t nth, double lo, double hi)
{
    const double dt = LOOKUP_TWO_PI / nth;
    if (hi - lo >= LOOKUP_TWO_PI - dt) {
        for (uint32_t j = 0; j < nth; j++) bits[j >> 6] |= (uint64_t)1 << (j & 63);
        return;
    }
    double j0f = floor(lo / dt), j1f = floor(hi / dt);
    long j0 = (long)j0f, n = (long)(j1f - j0f) + 1;
    long jj = j0 % (long)nth;
    if (jj < 0) jj += nth;
    for (long k = 0; k < n; k++) {
        bits[jj >> 6] |= (uint64_t)1 << (jj & 63);
        if (++jj == (long)nth) jj = 0;
    }
}

/* The two half-planes of one point's wedge on ring i, marked into bits (one ring of a patch);
 * returns 1 if the whole ring sees the point. */
static int lookup_point_ring(const lookup_point *q, double r0, double r1, uint32_t nth,
                             double sin_tol, const lookup_opts *o, uint64_t *bits)
{
    const double h = hypot(q->nx, q->nz), dq = hypot(q->x, q->z), rho = r0 - dq;
    if (!(h > 0) || !(rho > LOOKUP_MIN_DIST)) return 1;
    /* m.(c - x) >= 0 with m within tol of n: n.w >= -sin_tol |w|, w = (wh, v), v = c_y - y, so
     * nh.wh >= -n_y v - sin_tol |w|. A necessary condition (the region may only grow): with
     * T >= |v| / |wh|, |w| <= |wh| sqrt(1 + T^2), and -n_y v >= -M |wh| where M |wh| bounds the
     * most the height can help, max(n_y v) over the camera heights (a downward normal is seen from
     * below). So h cos(psi) >= -s h, psi the top-view angle between wh and n's horizontal part
     * (3.3.5's "in front of the edge", widened by asin(s)). */
    double T, M;
    if (o->has_cam_y) {
        const double vlo = o->cam_y_lo - q->y, vhi = o->cam_y_hi - q->y;
        T = fmax(fabs(vlo), fabs(vhi)) / rho;
        M = fmax(q->ny * vlo, q->ny * vhi) / rho;
    } else {
        T = LOOKUP_DEFAULT_TAN_ELEV;
        M = fabs(q->ny) * T;
    }
    const double s = (fmax(0.0, M) + sin_tol * sqrt(1.0 + T * T)) / h;
    if (s >= 1.0) return 1;
    const double sigma = asin(s), phin = atan2(q->nx, q->nz);
    for (int side = -1; side <= 1; side += 2) {
        const double phi = phin + side * sigma;
        const double beta = sin(phi) * q->x + cos(phi) * q->z;
        double A;
        if (!lookup_ring_interval(r0, r1, phi, beta, &A)) continue;
        if (A >= LDIR_PI) return 1;
        lookup_mark_interval(bits, nth, phi - A, phi + A);
    }
    return 0;
}

static int lookup_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Index of d[k] == v in the sorted unique d[0..m) (v is one of them). */
static size_t lookup_find_y(const double *d, size_t m, double v)
{
    size_t lo = 0, hi = m;
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (d[mid] <= v) lo = mid; else hi = mid;
    }
    return lo;
}

int lookup_set_add_points(lookup_set *L, const lookup_patch *p, size_t n, const lookup_point *pts,
                          const lookup_opts *o, lookup_build_stats *stp, ldir_err *e)
{
    lookup_build_stats st0, *st = stp ? stp : &st0;
    memset(st, 0, sizeof *st);
    if (!(isfinite(o->radius) && o->radius > 0 && isfinite(o->r_in) && isfinite(o->r_out) &&
          o->r_in >= 0 && o->r_in < o->r_out))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: need radius > 0 and 0 <= r_in < r_out, got %g, %g, %g",
                       o->radius, o->r_in, o->r_out);
    if (o->nr < 1 || o->nth < 1 || (uint64_t)o->nr * o->nth > LOOKUP_MAX_CELLS_PER_BAND)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: %u x %u cells per band (1 to %u allowed)",
                       o->nr, o->nth, LOOKUP_MAX_CELLS_PER_BAND);
    const double tol = o->normal_tol_deg == 0 ? LOOKUP_NORMAL_TOL_DEG : o->normal_tol_deg;
    if (!(tol > 0 && tol < 90))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: normal tolerance %g degrees not in (0, 90)", tol);
    if (o->has_cam_y && !(isfinite(o->cam_y_lo) && isfinite(o->cam_y_hi) && o->cam_y_lo <= o->cam_y_hi))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: camera heights %g to %g", o->cam_y_lo, o->cam_y_hi);
    if (L->ncircle >= LOOKUP_MAX_CIRCLES)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: more than %u sampling circles", LOOKUP_MAX_CIRCLES);
    if (L->ncircle && !(o->radius > L->circles[L->ncircle - 1].radius))
        return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: circle radius %g is not above the previous %g",
                       o->radius, L->circles[L->ncircle - 1].radius);
    for (size_t k = 0; k < n; k++) {
        const lookup_patch *q = &p[k];
        if (q->id >= L->npatch)
            return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: patch id %u out of range (%u patches)", q->id, L->npatch);
        if (!(isfinite(q->ymin) && isfinite(q->ymax) && q->ymin <= q->ymax))
            return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: patch %u: y-range %g to %g", q->id, q->ymin, q->ymax);
        for (size_t i = q->first; i < q->first + q->count; i++) {
            const lookup_point *t = &pts[i];
            if (!(isfinite(t->x) && isfinite(t->y) && isfinite(t->z) && isfinite(t->nx) && isfinite(t->ny) &&
                  isfinite(t->nz)))
                return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: patch %u: point %zu is not finite", q->id, i);
            if (t->y < q->ymin || t->y > q->ymax)
                return err_set(e, LDIR_EUSAGE, NULL, 0, "lookup: patch %u: point y %g outside [%g, %g]", q->id,
                               t->y, q->ymin, q->ymax);
        }
    }

    lookup_table t = {0};
    lookup_builder B = {.t = &t};
    const size_t nn = n ? n : 1, words = ((size_t)o->nth + 63) / 64;
    const size_t ringw = words * o->nr; /* words per patch */
    size_t bytes;
    double *d = NULL;
    uint64_t *mask = NULL;
    unsigned char *omni = NULL;
    uint32_t *tmp = NULL, *prev = NULL;
    size_t *lo = NULL, *hi = NULL, nprev = 0;
    int rc = 0;
    d = ldir_calloc(2 * nn + 1, sizeof *d);
    lo = ldir_calloc(nn, sizeof *lo);
    hi = ldir_calloc(nn, sizeof *hi);
    omni = ldir_calloc(nn, 1);
    tmp = ldir_calloc(nn, sizeof *tmp);
    prev = ldir_calloc(nn, sizeof *prev);
    if (alloc_size3(nn, ringw, sizeof *mask, &bytes)) goto nomem;
    mask = ldir_calloc(1, bytes);
    t.list_off = ldir_calloc(1, sizeof *t.list_off);
    B.cap_lists = 1;
    if (!d || !lo || !hi || !omni || !tmp || !prev || !mask || !t.list_off) goto nomem;

    /* each patch's cells, ring by ring: the union of its points' wedges */
    const double sin_tol = sin(DEG2RAD(tol)), dr = (o->r_out - o->r_in) / o->nr;
    for (size_t k = 0; k < n; k++) {
        uint64_t *mk = mask + k * ringw;
        omni[k] = p[k].count == 0;
        for (uint32_t i = 0; i < o->nr && !omni[k]; i++) {
            const double r0 = o->r_in + i * dr, r1 = i + 1 == o->nr ? INFINITY : o->r_in + (i + 1) * dr;
            for (size_t q = p[k].first; q < p[k].first + p[k].count; q++)
                if (lookup_point_ring(&pts[q], r0, r1, o->nth, sin_tol, o, mk + i * words)) {
                    for (size_t w = 0; w < words; w++) mk[i * words + w] = ~(uint64_t)0;
                    break;
                }
        }
        st->nomni += omni[k];
    }

    /* bands: the sorted y demarcations plus one above the top, so that a patch can be in the band
     * starting at its ymax */
    size_t m = 0;
    for (size_t k = 0; k < n; k++) { d[m++] = p[k].ymin; d[m++] = p[k].ymax; }
    qsort(d, m, sizeof *d, lookup_cmp_double);
    size_t u = 0;
    for (size_t k = 0; k < m; k++) if (u == 0 || d[k] > d[u - 1]) d[u++] = d[k];
    m = u;
    if (m) {
        d[m] = nextafter(d[m - 1], INFINITY);
        m++;
    }
    for (size_t k = 0; k < n; k++) {
        lo[k] = lookup_find_y(d, m, p[k].ymin);
        hi[k] = lookup_find_y(d, m, p[k].ymax);
    }
    const size_t ncell_band = (size_t)o->nr * o->nth;
    size_t nband = 0, capband = 0, capcell = 0;
    t.radius = o->radius;
    t.r_in = o->r_in;
    t.r_out = o->r_out;
    t.nr = o->nr;
    t.nth = o->nth;
    double total = 0;
    for (size_t b = 0; b + 1 < m; b++) {
        /* the patches of [d_b, d_b+1): ymin <= d_b <= ymax */
        size_t na = 0;
        for (size_t k = 0; k < n; k++) if (lo[k] <= b && b <= hi[k]) tmp[na++] = (uint32_t)k;
        if (na == 0) { nprev = 0; continue; }
        if (nprev == na && !memcmp(prev, tmp, na * sizeof *tmp) && t.band_y[2 * nband - 1] == d[b]) {
            t.band_y[2 * nband - 1] = d[b + 1]; /* same patches as the band below: one band */
            continue;
        }
        memcpy(prev, tmp, na * sizeof *tmp);
        nprev = na;
        if (nband >= UINT32_MAX) goto nomem;
        if (lookup_grow((void **)&t.band_y, &capband, 2 * (nband + 1), sizeof *t.band_y)) goto nomem;
        if (alloc_size3(nband + 1, ncell_band, sizeof *t.cell, &bytes) ||
            lookup_grow((void **)&t.cell, &capcell, (nband + 1) * ncell_band, sizeof *t.cell))
            goto nomem;
        t.band_y[2 * nband] = d[b];
        t.band_y[2 * nband + 1] = d[b + 1];
        nband++;
    }
    /* cells of each band (a second sweep, now that the merged bands are known) */
    uint32_t *ids = ldir_calloc(nn, sizeof *ids);
    if (!ids) goto nomem;
    for (size_t b = 0; b < nband; b++) {
        const double y0 = t.band_y[2 * b], y1 = t.band_y[2 * b + 1];
        size_t na = 0;
        for (size_t k = 0; k < n; k++)
            if (p[k].ymin < y1 && p[k].ymax >= y0) tmp[na++] = (uint32_t)k;
        for (uint32_t i = 0; i < o->nr; i++)
            for (uint32_t j = 0; j < o->nth; j++) {
                size_t c = 0;
                for (size_t a = 0; a < na; a++) {
                    const size_t k = tmp[a];
                    if (omni[k] || (mask[k * ringw + i * words + (j >> 6)] >> (j & 63) & 1)) ids[c++] = p[k].id;
                }
                qsort(ids, c, sizeof *ids, lookup_cmp_u32);
                size_t v = 0; /* two patches may carry one id: list it once */
                for (size_t q = 0; q < c; q++) if (v == 0 || ids[q] != ids[v - 1]) ids[v++] = ids[q];
                total += (double)v;
                int64_t li = lookup_intern(&B, ids, v);
                if (li < 0) { ldir_free(ids); goto nomem; }
                t.cell[(b * o->nr + i) * o->nth + j] = (uint32_t)li;
            }
    }
    ldir_free(ids);
    t.nband = (uint32_t)nband;
    if (!t.band_y) t.band_y = ldir_calloc(2, sizeof *t.band_y);
    if (!t.cell) t.cell = ldir_calloc(1, sizeof *t.cell);
    if (!t.band_y || !t.cell) goto nomem;
    lookup_table *nt = ldir_realloc(L->circles, ((size_t)L->ncircle + 1) * sizeof *nt);
    if (!nt) goto nomem;
    L->circles = nt;
    L->circles[L->ncircle++] = t;
    st->nband = (uint32_t)nband;
    st->mean_list = nband ? total / ((double)nband * ncell_band) : 0.0;
    goto done;
nomem:
    lookup_table_free(&t);
    rc = err_set(e, LDIR_ENOMEM, NULL, 0, "lookup table: out of memory");
done:
    ldir_free(B.slot);
    ldir_free(B.slot_hash);
    ldir_free(d);
    ldir_free(lo);
    ldir_free(hi);
    ldir_free(omni);
    ldir_free(tmp);
    ldir_free(prev);
    ldir_free(mask);
    return rc;
}
