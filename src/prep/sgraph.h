/* sgraph.h: prep stage 7, the sampling graph and the sample set of one band's contour
 * (thesis 3.3.4, Table 3.1, Fig. 3.10, Algorithm 3.2).
 *
 * Angles are turntable azimuths in radians (docs/conventions.md: 0 on +Z, growing toward +X). An arc
 * runs from from_rad in the direction of increasing azimuth ("counter-clockwise") to to_rad, with
 * wrap-around at 2 pi. Its length is (to - from) reduced to [0, 2 pi), except that to - from >= 2 pi
 * is the whole circle; a length below SG_EPS_ANGLE is an empty arc: the edge cannot be well sampled
 * from this circle (reported in g.edge_empty, never an error).
 *
 * Usage:
 *     sg_arc arcs[nedge] = ...;                     // one sampling arc per edge of the band
 *     sg_graph g = {0};
 *     sg_build(arcs, nedge, &g, &e);                // segments, subset graph, leaves, critical set
 *     sg_samples s = {0};
 *     sg_sample(&g, arcs, view_az, nview, &s, &e);  // view_az[v]: azimuth of captured view v
 *     s.edge_view[k] ... s.views[0 .. s.nviews)     // per edge its view; the distinct views
 *     sg_samples_free(&s); sg_graph_free(&g);
 *
 * Layout (all owned by the struct, freed by its _free):
 *   g.segs[0 .. nseg): the elementary arc segments that have at least one edge, sorted by from_rad
 *     (in [0, 2 pi)); to_rad = from_rad + length, so it can exceed 2 pi for the segment that wraps.
 *     The edges of segment s are g.seg_edges[segs[s].first .. + count), ascending.
 *   Subset graph (Fig. 3.10): node a -> node b iff edges(a) is a strict subset of edges(b); the
 *     targets of a are g.sup[g.sup_off[a] .. g.sup_off[a + 1]), ascending. A leaf has no target.
 *   g.crit[0 .. ncrit): the critical arc segments in the order the greedy cover chose them.
 */
#ifndef LDIR_PREP_SGRAPH_H
#define LDIR_PREP_SGRAPH_H

#include <stddef.h>

#include "core/err.h"

typedef struct sg_arc {
    double from_rad, to_rad;
} sg_arc;

/* Arc end points closer than this are one point: a sliver segment narrower than any captured-view
 * spacing carries no information, only float noise of the arc computation. */
#define SG_EPS_ANGLE 1e-9

typedef struct sg_segment {
    double from_rad, to_rad;
    size_t first, count; /* range in sg_graph.seg_edges */
    int is_leaf;
} sg_segment;

typedef struct sg_graph {
    size_t nedge;
    unsigned char *edge_empty; /* [nedge]: 1 = empty arc, no segment holds this edge */
    size_t nempty;
    size_t nseg;
    sg_segment *segs;
    size_t *seg_edges;
    size_t *sup_off; /* [nseg + 1] */
    size_t *sup;
    size_t nleaf;
    size_t ncrit;
    size_t *crit;
} sg_graph;

/* Flags per edge in sg_samples.edge_flags. */
enum {
    SG_SAMPLE_EMPTY_ARC = 1, /* no sampling arc: edge_view is -1 */
    SG_SAMPLE_NEAREST = 2,   /* no captured view lies in the critical segment: the nearest was taken */
    SG_SAMPLE_OBLIQUE = 4,   /* the chosen view lies outside this edge's sampling arc */
};

typedef struct sg_samples {
    size_t nedge;
    int *edge_view;      /* [nedge]: view index, -1 if none */
    int *edge_crit;      /* [nedge]: index into g.crit of the segment that sampled it, -1 if none */
    int *edge_flags;     /* [nedge]: SG_SAMPLE_* */
    size_t nviews;
    int *views;          /* the sample set: distinct chosen views, ascending */
    size_t nflagged;     /* edges with SG_SAMPLE_NEAREST or SG_SAMPLE_OBLIQUE */
} sg_samples;

/* Elementary segments, subset graph, leaves and the greedy cover (3.3.4). LDIR_ERANGE for a
 * non-finite angle; LDIR_ENOMEM. nedge may be 0. */
int sg_build(const sg_arc *arcs, size_t nedge, sg_graph *g, ldir_err *e);

/* Algorithm 3.2 on captured views: every edge not empty gets the view that samples it. Each edge
 * is sampled in the first critical segment (greedy order) that covers it; within a segment the
 * candidates are the views whose azimuth falls inside it; the pick maximises the edges covered,
 * then is nearest the segment's middle, then has the lowest index. LDIR_EUSAGE if edges need a
 * view and nview == 0; LDIR_ERANGE for a non-finite azimuth. arcs must be those given to sg_build. */
int sg_sample(const sg_graph *g, const sg_arc *arcs, const double *view_az_rad, size_t nview,
              sg_samples *s, ldir_err *e);

void sg_graph_free(sg_graph *g);
void sg_samples_free(sg_samples *s);

/* Helpers shared with tests: whether the arc contains az (closed arc, widened by SG_EPS_ANGLE); arc
 * length in [0, 2 pi]. */
int sg_arc_contains(sg_arc a, double az);
double sg_arc_length(sg_arc a);

#endif
