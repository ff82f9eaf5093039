/* contour.c: top-view segments of patches and the y-band sweep (thesis 3.3.1, Algorithm 3.1). */
#include "prep/contour.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"

/* Total least squares: the segment's direction is the covariance's principal eigenvector, which
 * minimises the sum of squared perpendicular distances (3.3.1: "each patch ... can be represented
 * as one line"); the extreme projections give its ends so the segment spans every point. */
int contour_fit_segment(const double *xz, size_t n, contour_seg *out, ldir_err *e)
{
    if (n < 2) return err_set(e, LDIR_EDEGENERATE, NULL, 0, "segment fit needs 2 points, got %zu", n);
    double mx = 0, mz = 0;
    for (size_t i = 0; i < n; i++) {
        if (!isfinite(xz[2 * i]) || !isfinite(xz[2 * i + 1]))
            return err_set(e, LDIR_ERANGE, NULL, 0, "segment fit: point %zu is not finite", i);
        mx += xz[2 * i];
        mz += xz[2 * i + 1];
    }
    mx /= (double)n;
    mz /= (double)n;
    double sxx = 0, sxz = 0, szz = 0;
    for (size_t i = 0; i < n; i++) {
        double dx = xz[2 * i] - mx, dz = xz[2 * i + 1] - mz;
        sxx += dx * dx;
        sxz += dx * dz;
        szz += dz * dz;
    }
    /* Angle of the major axis of the 2x2 symmetric matrix [[sxx, sxz], [sxz, szz]]. */
    double th = 0.5 * atan2(2.0 * sxz, sxx - szz);
    double ux = cos(th), uz = sin(th);
    double tmin = INFINITY, tmax = -INFINITY;
    for (size_t i = 0; i < n; i++) {
        double t = (xz[2 * i] - mx) * ux + (xz[2 * i + 1] - mz) * uz;
        if (t < tmin) tmin = t;
        if (t > tmax) tmax = t;
    }
    if (!(tmax - tmin > CONTOUR_EPS_LEN))
        return err_set(e, LDIR_EDEGENERATE, NULL, 0, "segment fit: all %zu points coincide", n);
    out->x0 = mx + tmin * ux;
    out->z0 = mz + tmin * uz;
    out->x1 = mx + tmax * ux;
    out->z1 = mz + tmax * uz;
    return 0;
}

void contour_free(contour_set *c)
{
    ldir_free(c->edges);
    ldir_free(c->bands);
    ldir_free(c->band_edges);
    ldir_free(c->skipped);
    ldir_free(c->skip_reason);
    memset(c, 0, sizeof *c);
}

static int contour_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Index of the last demarcation <= v + CONTOUR_EPS_Y (d is sorted, d[0] <= v + eps holds). */
static size_t contour_demarcation_index(const double *d, size_t m, double v)
{
    size_t lo = 0, hi = m; /* answer in [lo, hi) */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (d[mid] <= v + CONTOUR_EPS_Y) lo = mid; else hi = mid;
    }
    return lo;
}

/* Unit normal of the segment on the side of the facing direction; 0 if there is no such side. */
static int contour_edge_normal(const contour_patch *p, double *nx, double *nz)
{
    double dx = p->seg.x1 - p->seg.x0, dz = p->seg.z1 - p->seg.z0;
    double len = hypot(dx, dz), nl = hypot(p->nx, p->nz);
    if (!(len > CONTOUR_EPS_LEN) || !(nl > 0)) return 0;
    double px = -dz / len, pz = dx / len; /* perpendicular in the XZ plane */
    double s = (px * p->nx + pz * p->nz) / nl;
    if (fabs(s) < CONTOUR_EPS_SIN) return 0;
    *nx = s > 0 ? px : -px;
    *nz = s > 0 ? pz : -pz;
    return 1;
}

static int contour_add_skip(contour_set *c, size_t i, int why)
{
    c->skipped[c->nskip] = i;
    c->skip_reason[c->nskip] = why;
    c->nskip++;
    return 0;
}

/* Algorithm 3.1, implemented for its intent (docs/prep-graph.md): the set of patches active after
 * demarcation k holds for [d_k, d_{k+1}); the printed version assigns it to [d_{k-1}, d_k) and
 * starts from a fictitious -1000. The sweep stays one function: each demarcation updates the active
 * set, the edges it opens and closes and the output together, and splitting it would pass all of
 * them to every part. */
int contour_form(const contour_patch *p, size_t n, contour_set *out, ldir_err *e)
{
    memset(out, 0, sizeof *out);
    contour_set c = {0};
    double *d = NULL;
    size_t *lo = NULL, *hi = NULL, *start_off = NULL, *end_off = NULL, *start_idx = NULL,
           *end_idx = NULL, *active = NULL;
    unsigned char *ok = NULL;
    int rc = 0;

    for (size_t i = 0; i < n; i++) {
        const contour_patch *q = &p[i];
        if (!isfinite(q->ymin) || !isfinite(q->ymax) || !isfinite(q->seg.x0) || !isfinite(q->seg.z0) ||
            !isfinite(q->seg.x1) || !isfinite(q->seg.z1) || !isfinite(q->nx) || !isfinite(q->nz))
            return err_set(e, LDIR_ERANGE, NULL, 0, "patch %d: a coordinate is not finite", q->id);
        if (q->ymin > q->ymax)
            return err_set(e, LDIR_ERANGE, NULL, 0, "patch %d: ymin %g > ymax %g", q->id, q->ymin, q->ymax);
        if (q->id < 0) return err_set(e, LDIR_ERANGE, NULL, 0, "patch index %zu: negative id %d", i, q->id);
    }
    size_t nn = n ? n : 1;
    c.skipped = ldir_calloc(nn, sizeof *c.skipped);
    c.skip_reason = ldir_calloc(nn, sizeof *c.skip_reason);
    c.edges = ldir_calloc(nn, sizeof *c.edges);
    ok = ldir_calloc(nn, 1);
    d = ldir_calloc(2 * nn, sizeof *d);
    lo = ldir_calloc(nn, sizeof *lo);
    hi = ldir_calloc(nn, sizeof *hi);
    if (!c.skipped || !c.skip_reason || !c.edges || !ok || !d || !lo || !hi) goto nomem;

    size_t nd = 0;
    for (size_t i = 0; i < n; i++) {
        double nx, nz;
        if (!contour_edge_normal(&p[i], &nx, &nz)) continue;
        if (!(p[i].ymax - p[i].ymin > CONTOUR_EPS_Y)) continue;
        ok[i] = 1;
        d[nd++] = p[i].ymin;
        d[nd++] = p[i].ymax;
    }
    qsort(d, nd, sizeof *d, contour_cmp_double);
    size_t m = 0; /* unique demarcations: a run closer than CONTOUR_EPS_Y keeps its first value */
    for (size_t k = 0; k < nd; k++)
        if (m == 0 || d[k] - d[m - 1] > CONTOUR_EPS_Y) d[m++] = d[k];

    for (size_t i = 0; i < n; i++) {
        double nx = 0, nz = 0;
        if (!contour_edge_normal(&p[i], &nx, &nz)) { contour_add_skip(&c, i, CONTOUR_SKIP_NOEDGE); continue; }
        if (!ok[i]) { contour_add_skip(&c, i, CONTOUR_SKIP_FLAT); continue; }
        size_t a = contour_demarcation_index(d, m, p[i].ymin), b = contour_demarcation_index(d, m, p[i].ymax);
        if (a >= b) { contour_add_skip(&c, i, CONTOUR_SKIP_FLAT); continue; }
        contour_edge *ed = &c.edges[c.nedge];
        ed->id = p[i].id;
        ed->patch = i;
        ed->seg = p[i].seg;
        ed->nx = nx;
        ed->nz = nz;
        lo[c.nedge] = a;
        hi[c.nedge] = b;
        c.nedge++;
    }

    /* Bucket edges by the demarcation where they start and end (counting sort keeps edge order). */
    size_t mm = m + 1;
    start_off = ldir_calloc(mm + 1, sizeof *start_off);
    end_off = ldir_calloc(mm + 1, sizeof *end_off);
    start_idx = ldir_calloc(nn, sizeof *start_idx);
    end_idx = ldir_calloc(nn, sizeof *end_idx);
    active = ldir_calloc(nn, sizeof *active);
    c.bands = ldir_calloc(mm, sizeof *c.bands);
    if (!start_off || !end_off || !start_idx || !end_idx || !active || !c.bands) goto nomem;
    for (size_t k = 0; k < c.nedge; k++) {
        start_off[lo[k] + 1]++;
        end_off[hi[k] + 1]++;
    }
    for (size_t k = 0; k < mm; k++) {
        start_off[k + 1] += start_off[k];
        end_off[k + 1] += end_off[k];
    }
    for (size_t k = 0, *cs = start_off, *ce = end_off; k < c.nedge; k++) {
        start_idx[cs[lo[k]]++] = k;
        end_idx[ce[hi[k]]++] = k;
    }
    /* The cursors advanced each bucket's start to the next one's: shift back by one bucket. */
    for (size_t k = mm; k > 0; k--) {
        start_off[k] = start_off[k - 1];
        end_off[k] = end_off[k - 1];
    }
    start_off[0] = end_off[0] = 0;

    size_t nact = 0, cap = 0, used = 0;
    int prev_emitted = 0; /* the previous band (k - 1) was emitted and is c.bands[c.nband - 1] */
    for (size_t k = 0; k + 1 < m; k++) {
        /* remove the edges ending at d_k, then add those starting there (active stays sorted) */
        for (size_t t = end_off[k]; t < end_off[k + 1]; t++) {
            size_t v = end_idx[t], j = 0;
            while (j < nact && active[j] != v) j++;
            LDIR_ASSERT(j < nact);
            memmove(active + j, active + j + 1, (nact - j - 1) * sizeof *active);
            nact--;
        }
        for (size_t t = start_off[k]; t < start_off[k + 1]; t++) {
            size_t v = start_idx[t], j = nact;
            while (j > 0 && active[j - 1] > v) j--;
            memmove(active + j + 1, active + j, (nact - j) * sizeof *active);
            active[j] = v;
            nact++;
        }
        if (nact == 0) { prev_emitted = 0; continue; }
        /* The thesis groups the scan lines with the same patch traversal (3.3.1). Every interior
         * demarcation is some patch's start or end, so adjacent bands never share a set: the
         * grouping is already done by cutting at demarcations only. */
        if (prev_emitted) {
            const contour_band *pb = &c.bands[c.nband - 1];
            LDIR_ASSERT(pb->count != nact || memcmp(c.band_edges + pb->first, active, nact * sizeof *active));
        }
        if (ldir_grow((void **)&c.band_edges, &cap, used + nact, sizeof *c.band_edges, 16)) goto nomem;
        memcpy(c.band_edges + used, active, nact * sizeof *active);
        contour_band *b = &c.bands[c.nband++];
        b->y0 = d[k];
        b->y1 = d[k + 1];
        b->first = used;
        b->count = nact;
        used += nact;
        prev_emitted = 1;
    }
    *out = c;
    goto done;
nomem:
    contour_free(&c);
    rc = err_set(e, LDIR_ENOMEM, NULL, 0, "contours of %zu patches: out of memory", n);
done:
    ldir_free(d);
    ldir_free(lo);
    ldir_free(hi);
    ldir_free(ok);
    ldir_free(start_off);
    ldir_free(end_off);
    ldir_free(start_idx);
    ldir_free(end_idx);
    ldir_free(active);
    return rc;
}
