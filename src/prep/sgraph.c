/* sgraph.c: elementary arc segments, the subset graph, the greedy critical-segment cover and the
 * sample set of a band's contour (thesis 3.3.4, Algorithm 3.2). */
#include "prep/sgraph.h"

#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "core/alloc.h"
#include "core/vmath.h"

#define SG_TWO_PI (2.0 * LDIR_PI)

/* Every azimuth is reduced to [0, 2 pi) (vmath.h). */
static double sg_wrap(double a) { return ang_wrap(a, SG_TWO_PI); }

double sg_arc_length(sg_arc a)
{
    double d = a.to_rad - a.from_rad;
    if (d >= SG_TWO_PI - SG_EPS_ANGLE) return SG_TWO_PI;
    double len = sg_wrap(d);
    return len < SG_EPS_ANGLE ? 0.0 : len;
}

int sg_arc_contains(sg_arc a, double az)
{
    double len = sg_arc_length(a);
    if (len >= SG_TWO_PI) return 1;
    if (len <= 0) return 0;
    double d = sg_wrap(az - a.from_rad);
    return d <= len + SG_EPS_ANGLE || d >= SG_TWO_PI - SG_EPS_ANGLE;
}

/* Strict membership used to label a segment by its midpoint, which lies at least SG_EPS_ANGLE / 2
 * inside it: no widening, or an arc ending at the segment's start would claim it. */
static int sg_arc_holds_mid(sg_arc a, double len, double mid)
{
    if (len >= SG_TWO_PI) return 1;
    if (len <= 0) return 0;
    return sg_wrap(mid - a.from_rad) < len;
}

void sg_graph_free(sg_graph *g)
{
    ldir_free(g->edge_empty);
    ldir_free(g->segs);
    ldir_free(g->seg_edges);
    ldir_free(g->sup_off);
    ldir_free(g->sup);
    ldir_free(g->crit);
    memset(g, 0, sizeof *g);
}

void sg_samples_free(sg_samples *s)
{
    ldir_free(s->edge_view);
    ldir_free(s->edge_crit);
    ldir_free(s->edge_flags);
    ldir_free(s->views);
    memset(s, 0, sizeof *s);
}

static int sg_cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static size_t sg_popcount_andnot(const uint64_t *a, const uint64_t *notb, size_t nw)
{
    size_t c = 0;
    for (size_t w = 0; w < nw; w++) c += (size_t)__builtin_popcountll(a[w] & ~notb[w]);
    return c;
}

int sg_build(const sg_arc *arcs, size_t nedge, sg_graph *g, ldir_err *e)
{
    memset(g, 0, sizeof *g);
    sg_graph t = {0};
    double *len = NULL, *pt = NULL;
    uint64_t *bits = NULL, *covered = NULL;
    size_t *cnt = NULL;
    int rc = 0;
    for (size_t k = 0; k < nedge; k++)
        if (!isfinite(arcs[k].from_rad) || !isfinite(arcs[k].to_rad))
            return err_set(e, LDIR_ERANGE, NULL, 0, "sampling arc of edge %zu is not finite", k);

    size_t ne = nedge ? nedge : 1, np = 0, bytes;
    t.nedge = nedge;
    t.edge_empty = ldir_calloc(ne, 1);
    len = ldir_calloc(ne, sizeof *len);
    pt = ldir_calloc(2 * ne, sizeof *pt);
    if (!t.edge_empty || !len || !pt) goto nomem;
    for (size_t k = 0; k < nedge; k++) {
        len[k] = sg_arc_length(arcs[k]);
        if (len[k] <= 0) { t.edge_empty[k] = 1; t.nempty++; continue; }
        if (len[k] >= SG_TWO_PI) continue;
        pt[np++] = sg_wrap(arcs[k].from_rad);
        pt[np++] = sg_wrap(arcs[k].from_rad + len[k]);
    }
    /* Cut the circle at every arc end point (Fig. 3.9 b); close points merge, also across 0. */
    qsort(pt, np, sizeof *pt, sg_cmp_double);
    size_t m = 0;
    for (size_t k = 0; k < np; k++)
        if (m == 0 || pt[k] - pt[m - 1] > SG_EPS_ANGLE) pt[m++] = pt[k];
    while (m > 1 && pt[0] + SG_TWO_PI - pt[m - 1] <= SG_EPS_ANGLE) m--;

    size_t ncand = m ? m : 1;
    size_t nw = (nedge + 63) / 64;
    if (nw == 0) nw = 1;
    if (alloc_size3(ncand, nw, sizeof *bits, &bytes)) goto nomem;
    bits = ldir_calloc(1, bytes);
    cnt = ldir_calloc(ncand, sizeof *cnt);
    t.segs = ldir_calloc(ncand, sizeof *t.segs);
    if (!bits || !cnt || !t.segs) goto nomem;
    size_t total = 0;
    for (size_t s = 0; s < ncand; s++) {
        double a = m ? pt[s] : 0.0;
        double b = m == 0 ? SG_TWO_PI : (s + 1 < m ? pt[s + 1] : pt[0] + SG_TWO_PI);
        double mid = 0.5 * (a + b);
        uint64_t *row = bits + t.nseg * nw;
        size_t c = 0;
        for (size_t k = 0; k < nedge; k++)
            if (sg_arc_holds_mid(arcs[k], len[k], mid)) { row[k / 64] |= (uint64_t)1 << (k % 64); c++; }
        if (c == 0) continue; /* a stretch of the circle no edge is sampled from: not a node */
        t.segs[t.nseg].from_rad = a;
        t.segs[t.nseg].to_rad = b;
        t.segs[t.nseg].count = c;
        t.segs[t.nseg].first = total;
        cnt[t.nseg] = c;
        total += c;
        t.nseg++;
    }
    t.seg_edges = ldir_calloc(total ? total : 1, sizeof *t.seg_edges);
    t.sup_off = ldir_calloc(t.nseg + 1, sizeof *t.sup_off);
    if (!t.seg_edges || !t.sup_off) goto nomem;
    for (size_t s = 0; s < t.nseg; s++) {
        size_t o = t.segs[s].first;
        for (size_t k = 0; k < nedge; k++)
            if (bits[s * nw + k / 64] >> (k % 64) & 1) t.seg_edges[o++] = k;
    }

    /* Subset graph (Fig. 3.10): a -> b iff edges(a) is a strict subset of edges(b). Two passes:
     * count, then fill, so the edges sit in one CSR array. */
    for (int pass = 0; pass < 2; pass++) {
        size_t nsup = 0;
        for (size_t a = 0; a < t.nseg; a++) {
            if (pass == 0) t.sup_off[a] = nsup;
            for (size_t b = 0; b < t.nseg; b++) {
                if (b == a || cnt[a] >= cnt[b]) continue;
                if (sg_popcount_andnot(bits + a * nw, bits + b * nw, nw) != 0) continue;
                if (pass == 1) t.sup[nsup] = b;
                nsup++;
            }
        }
        if (pass == 0) {
            t.sup_off[t.nseg] = nsup;
            t.sup = ldir_calloc(nsup ? nsup : 1, sizeof *t.sup);
            if (!t.sup) goto nomem;
        }
    }
    for (size_t s = 0; s < t.nseg; s++) {
        t.segs[s].is_leaf = t.sup_off[s + 1] == t.sup_off[s];
        t.nleaf += (size_t)t.segs[s].is_leaf;
    }

    /* Greedy cover over the leaves (3.3.4): each step takes the leaf adding the most uncovered
     * edges, the lowest index on ties. Every segment lies under some leaf, so leaves cover every
     * edge that has an arc. */
    covered = ldir_calloc(nw, sizeof *covered);
    t.crit = ldir_calloc(t.nleaf ? t.nleaf : 1, sizeof *t.crit);
    if (!covered || !t.crit) goto nomem;
    for (;;) {
        size_t best = SIZE_MAX, gain = 0;
        for (size_t s = 0; s < t.nseg; s++) {
            if (!t.segs[s].is_leaf) continue;
            size_t gs = sg_popcount_andnot(bits + s * nw, covered, nw);
            if (gs > gain) { gain = gs; best = s; }
        }
        if (best == SIZE_MAX) break;
        t.crit[t.ncrit++] = best;
        for (size_t w = 0; w < nw; w++) covered[w] |= bits[best * nw + w];
    }
    for (size_t k = 0; k < nedge; k++)
        LDIR_ASSERT(t.edge_empty[k] || (covered[k / 64] >> (k % 64) & 1));
    *g = t;
    goto done;
nomem:
    sg_graph_free(&t);
    rc = err_set(e, LDIR_ENOMEM, NULL, 0, "sampling graph of %zu edges: out of memory", nedge);
done:
    ldir_free(len);
    ldir_free(pt);
    ldir_free(bits);
    ldir_free(covered);
    ldir_free(cnt);
    return rc;
}

/* Circular distance from az to the segment [from, to] (0 inside). */
static double sg_dist_to_segment(const sg_segment *sg, double az)
{
    double l = sg->to_rad - sg->from_rad, d = sg_wrap(az - sg->from_rad);
    if (d <= l) return 0.0;
    double after = d - l, before = SG_TWO_PI - d;
    return after < before ? after : before;
}

/* Algorithm 3.2 with the captured views as its candidate points j (THESIS-NOTES.md: a turntable
 * has no orientation loop i). A point inside a critical segment lies inside the arc of every edge
 * of the segment, so one view normally samples them all; the while loop stays for the case where
 * float noise at an arc end leaves an edge out. */
int sg_sample(const sg_graph *g, const sg_arc *arcs, const double *view_az_rad, size_t nview,
              sg_samples *s, ldir_err *e)
{
    memset(s, 0, sizeof *s);
    sg_samples t = {0};
    double *az = NULL;
    size_t *rem = NULL;
    unsigned char *used = NULL;
    int rc = 0;
    if (g->nedge > g->nempty && nview == 0)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "%zu edges need a sample but no view was captured",
                       g->nedge - g->nempty);
    for (size_t v = 0; v < nview; v++)
        if (!isfinite(view_az_rad[v]))
            return err_set(e, LDIR_ERANGE, NULL, 0, "azimuth of view %zu is not finite", v);
    if (nview > (size_t)INT32_MAX)
        return err_set(e, LDIR_ERANGE, NULL, 0, "%zu views: too many", nview);
    size_t ne = g->nedge ? g->nedge : 1, nv = nview ? nview : 1;
    t.nedge = g->nedge;
    t.edge_view = ldir_calloc(ne, sizeof *t.edge_view);
    t.edge_crit = ldir_calloc(ne, sizeof *t.edge_crit);
    t.edge_flags = ldir_calloc(ne, sizeof *t.edge_flags);
    az = ldir_calloc(nv, sizeof *az);
    rem = ldir_calloc(ne, sizeof *rem);
    used = ldir_calloc(nv, 1);
    if (!t.edge_view || !t.edge_crit || !t.edge_flags || !az || !rem || !used) goto nomem;
    for (size_t v = 0; v < nview; v++) az[v] = sg_wrap(view_az_rad[v]);
    for (size_t k = 0; k < g->nedge; k++) {
        t.edge_view[k] = -1;
        t.edge_crit[k] = -1;
        if (g->edge_empty[k]) t.edge_flags[k] = SG_SAMPLE_EMPTY_ARC;
    }
    /* Each edge belongs to the first critical segment (greedy order) that holds it. */
    for (size_t c = 0; c < g->ncrit; c++) {
        const sg_segment *sg = &g->segs[g->crit[c]];
        for (size_t i = 0; i < sg->count; i++) {
            size_t k = g->seg_edges[sg->first + i];
            if (t.edge_crit[k] < 0) t.edge_crit[k] = (int)c;
        }
    }
    for (size_t c = 0; c < g->ncrit; c++) {
        const sg_segment *sg = &g->segs[g->crit[c]];
        double l = sg->to_rad - sg->from_rad, half = 0.5 * l;
        size_t nrem = 0;
        for (size_t i = 0; i < sg->count; i++) {
            size_t k = g->seg_edges[sg->first + i];
            if (t.edge_crit[k] == (int)c) rem[nrem++] = k;
        }
        while (nrem > 0) {
            size_t best = SIZE_MAX, bestn = 0;
            double bestd = 0;
            for (size_t v = 0; v < nview; v++) {
                double d = sg_wrap(az[v] - sg->from_rad);
                if (d > l) continue;
                size_t n = 0;
                for (size_t i = 0; i < nrem; i++) n += (size_t)sg_arc_contains(arcs[rem[i]], az[v]);
                double dm = fabs(d - half);
                if (n > bestn || (n == bestn && n > 0 && dm < bestd)) { best = v; bestn = n; bestd = dm; }
            }
            int flag = 0;
            if (best == SIZE_MAX) {
                /* No view inside the segment covers anything: take the nearest captured azimuth for
                 * all that remain and say so. */
                double bd = INFINITY, bm = INFINITY;
                for (size_t v = 0; v < nview; v++) {
                    double d = sg_dist_to_segment(sg, az[v]);
                    double dm = fabs(sg_wrap(az[v] - sg->from_rad - half + LDIR_PI) - LDIR_PI);
                    if (d < bd || (d == bd && dm < bm)) { bd = d; bm = dm; best = v; }
                }
                flag = SG_SAMPLE_NEAREST;
            }
            LDIR_ASSERT(best != SIZE_MAX);
            size_t keep = 0;
            for (size_t i = 0; i < nrem; i++) {
                size_t k = rem[i];
                int in = sg_arc_contains(arcs[k], az[best]);
                if (!in && !flag) { rem[keep++] = k; continue; }
                t.edge_view[k] = (int)best;
                t.edge_flags[k] |= flag | (in ? 0 : SG_SAMPLE_OBLIQUE);
                if (t.edge_flags[k] & (SG_SAMPLE_NEAREST | SG_SAMPLE_OBLIQUE)) t.nflagged++;
            }
            nrem = keep;
            used[best] = 1;
        }
    }
    for (size_t v = 0; v < nview; v++) t.nviews += used[v];
    t.views = ldir_calloc(t.nviews ? t.nviews : 1, sizeof *t.views);
    if (!t.views) goto nomem;
    for (size_t v = 0, i = 0; v < nview; v++)
        if (used[v]) t.views[i++] = (int)v;
    *s = t;
    goto done;
nomem:
    sg_samples_free(&t);
    rc = err_set(e, LDIR_ENOMEM, NULL, 0, "sample set of %zu edges: out of memory", g->nedge);
done:
    ldir_free(az);
    ldir_free(rem);
    ldir_free(used);
    return rc;
}
