/* adaptive.h: reference selection of the adaptive renderer (thesis 3.4.1): the patches of
 * DATASET/adaptive/ (data/store.h) that the patch lookup table (data/lookup_table.h, 3.3.5) lists
 * for the camera's position and the y-range it sees, culled to the camera's frustum.
 *
 *     adaptive_set a;
 *     if (adaptive_open(&a, &ds, &e)) ...            // DATASET/adaptive/{patches.bin,lookup.bin}
 *     uint32_t *ids = malloc(a.st.npatch * sizeof *ids), n;
 *     adaptive_stats as;
 *     if (adaptive_select(&a, &cam, guard_px, ids, a.st.npatch, &n, &as, &e)) ...
 *     // ids[0 .. n-1]: patch ids, strictly ascending; a.st.index[id] says view and rectangle
 *     adaptive_close(&a);
 * adaptive_select only reads *a: several threads may share one set (patch pixels are read with
 * pread by whoever loads them, render/cache.h).
 *
 * Selection, a pure function of the camera and the prepped data:
 *  1. the y-range in view: the object box B (union of the patch boxes below); its corners' camera
 *     depths give [z0, z1] (z0 clamped to ADAPTIVE_NEAR); the frustum of the image grown by guard
 *     pixels on every side, cut at depths z0 and z1, has 8 corners: their world y extent, clipped
 *     to B's, is [y_lo, y_hi] (conservative: it holds the y of every point of B in the frustum,
 *     since world y is affine on each cross-section of the frustum);
 *  2. (r, theta) = the camera centre's distance from the axis and azimuth atan2(x, z):
 *     lookup_query(y_lo, y_hi, r, theta), the union of the lists of every band touched, in the
 *     table of the circle it chooses and in every circle inside it (lookup_query_in: prep
 *     keeps a surface in an outer circle's set only where the inner sets lack it, so a camera
 *     beyond an outer circle needs the inner circles' patches too; thesis 3.5.2);
 *  3. culling: a patch stays if its world box (of its valid pixels, unprojected with its view's
 *     camera at adaptive_open) is not entirely behind one of the five planes of that grown frustum
 *     (near plane z = ADAPTIVE_NEAR and the four sides). What the cull removes would fall outside
 *     the LDI camera anyway (the LDI camera is the frame camera grown by the same guard band).
 * If B is empty or nothing is in front of the camera, the set is empty.
 * Errors of adaptive_open: LDIR_EMISSING (no adaptive data: "run ldir prep"), those of store_open,
 * lookup_read and store_load_patch, LDIR_EFORMAT if the store's views disagree with the dataset's.
 */
#ifndef LDIR_ADAPTIVE_H
#define LDIR_ADAPTIVE_H

#include <stdint.h>

#include "data/dataset.h"
#include "core/camera.h"
#include "core/err.h"
#include "data/lookup_table.h"
#include "data/store.h"

/* Near plane (metres, camera depth): a box corner closer than this counts as at this depth. */
#define ADAPTIVE_NEAR 1e-3

/* A circle's lists along the bands of each cell column (ir, ith): a selection ORs the lists of a
 * run of consecutive bands, and the list of band b differs from that of band b - 1 by a few ids
 * (neighbouring bands share nearly all their patches: the additions hold a few percent of the ids
 * of the lists they name). Column col = ir * nth + ith, entry x = col * nband + b: li[x] is
 * the cell's list (t->cell, column-major) and id[off[x] .. off[x + 1]) the ids of list li[x] that
 * list li[x - 1] does not hold (b > 0; none for b = 0). The union of bands b0 .. b1 - 1 is list
 * li[b0] and the additions of b0 + 1 .. b1 - 1: each band's list lies in its predecessor's and its
 * additions. A selection so ORs one whole list per cell (lists as patch bitmaps would take
 * hundreds of MB at 1280x720: docs/decisions.md). */
typedef struct adaptive_bands {
    uint32_t *li;   /* [ncol * nband] */
    uint32_t *off;  /* [ncol * nband + 1] */
    uint32_t *id;   /* [off[ncol * nband]] */
} adaptive_bands;

typedef struct adaptive_set {
    store st;             /* the patch store, index in memory, pixels on disk */
    lookup_set lut;       /* the lookup table */
    double *box;          /* [6 * npatch]: xmin ymin zmin xmax ymax zmax of the valid pixels;
                             a patch without valid pixels has xmin > xmax (never selected) */
    double lo[3], hi[3];  /* the object box B: union of the patch boxes (lo > hi: empty) */
    const dataset *ds;
    int frustum_only;     /* set after adaptive_open, before sharing: 1 = skip step 2, every patch
                             goes to the cull (diagnostics: the lookup's recall vs cracks) */
    adaptive_bands *bands[LOOKUP_MAX_CIRCLES]; /* per circle, NULL or its band additions */
} adaptive_set;

typedef struct adaptive_stats {
    double y_lo, y_hi;    /* the y-range queried */
    uint32_t listed;      /* distinct patches the lookup listed */
    uint32_t culled;      /* of those, removed by the frustum */
    int flags;            /* lookup_result.flags */
} adaptive_stats;

int adaptive_open(adaptive_set *a, const dataset *ds, ldir_err *e);
/* (adaptive_open's, exposed for tests) Table t's band additions (adaptive_bands) in *out, or NULL
 * where they would need 2^32 ids or more. LDIR_ENOMEM. */
int adaptive_bands_make(const lookup_table *t, adaptive_bands **out, ldir_err *e);
void adaptive_bands_free(adaptive_bands *b);
/* ids[cap] with cap >= a->st.npatch (LDIR_EUSAGE otherwise); st may be NULL. */
int adaptive_select(const adaptive_set *a, const cam *c, int guard, uint32_t *ids, uint32_t cap,
                    uint32_t *n, adaptive_stats *st, ldir_err *e);
/* The same with step 2 widened to every lookup cell that a camera at azimuth within widen_deg
 * and distance ratio within widen_ratio (>= 1) of c's would query (the same y-range and cull):
 * the reference set of an LDI that frames near c reuse (render/frame.h). widen 0, 1 = above. */
int adaptive_select_wide(const adaptive_set *a, const cam *c, int guard, double widen_deg,
                         double widen_ratio, uint32_t *ids, uint32_t cap, uint32_t *n,
                         adaptive_stats *st, ldir_err *e);

/* A selection's cover: what adaptive_covers needs to decide, without a selection of its own,
 * whether another camera's set is a subset of it. Zero-initialise; adaptive_select_cover fills
 * (and sizes) it; adaptive_cover_free frees it. Layout: bits = the listed patches (the union of
 * the lookup lists, before the cull; ceil(npatch / 64) words), then per circle which lists were
 * ORed in (ceil(nlist / 64) words each); culled[0..nculled) the listed ids the cull removed,
 * ascending. */
typedef struct adaptive_cover {
    uint64_t *bits;
    uint32_t *culled;      /* [np] */
    uint32_t nculled;
    size_t words;          /* of bits */
    uint32_t np;           /* the set's patch count it was sized for */
} adaptive_cover;

/* adaptive_select_wide that also fills cov (may be NULL). */
int adaptive_select_cover(const adaptive_set *a, const cam *c, int guard, double widen_deg,
                          double widen_ratio, uint32_t *ids, uint32_t cap, uint32_t *n,
                          adaptive_stats *st, adaptive_cover *cov, ldir_err *e);
/* *yes = 1 iff adaptive_select(a, c, guard) is a subset of the selection cov was filled by
 * (exactly: the same answer as selecting and comparing, at the cost of reading only the lookup
 * lists that selection did not read). LDIR_EUSAGE if cov was not filled from a. */
int adaptive_covers(const adaptive_set *a, const adaptive_cover *cov, const cam *c, int guard, int *yes,
                    ldir_err *e);
int adaptive_cover_copy(adaptive_cover *dst, const adaptive_cover *src, ldir_err *e);
void adaptive_cover_free(adaptive_cover *cov);
void adaptive_close(adaptive_set *a);

#endif
