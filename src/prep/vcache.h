/* vcache.h: a byte-bounded cache of compact views, so that prep's later passes (selection and
 * cutting, coverage) need not decode the view EXRs again (docs/prep-pipeline.md, "Memory").
 *
 *     vcache vc;  vcache_init(&vc, ds.nviews, budget_bytes, &e);
 *     // pass 1, in capture order, after a view is done with:
 *     vcache_put(&vc, view, &px);                 // 1 = kept, 0 = over the budget (not kept)
 *     // later passes:
 *     dataset_pixels px;
 *     int hit = vcache_get(&vc, view, &px, &e);   // 1: px filled (caller frees), 0: not cached
 *                                                 // (load it from disk), < 0: out of memory
 *     vcache_free(&vc);
 *
 * A cached view holds only its valid pixels: their indices (j * w + i, ascending) and per pixel
 * rgb, depth and world position, 32 bytes each, plus a small header. vcache_get expands it back
 * into a full dataset_pixels that is bit for bit what dataset_load_view gave, except that nrm is
 * always NULL (prep never reads the files' optional normals; it computes its own, normals.h).
 *
 * Budget: vcache_put refuses a view that would take the total above budget_bytes (first come,
 * first kept: the views of capture order up to the budget); budget 0 keeps nothing. An allocation
 * failure in vcache_put also just leaves the view out: the cache only saves work.
 * Threads: vcache_get may run in several threads at once while no vcache_put / vcache_free runs.
 */
#ifndef LDIR_PREP_VCACHE_H
#define LDIR_PREP_VCACHE_H

#include <stddef.h>
#include <stdint.h>

#include "data/dataset.h"
#include "core/err.h"

/* Bytes one cached valid pixel takes: index (4) + rgb (12) + depth (4) + position (12). */
#define VCACHE_PIXEL_BYTES 32

typedef struct vcache_view {
    int w, h;           /* 0: not cached */
    size_t n;           /* valid pixels */
    uint32_t *idx;      /* n pixel indices, ascending */
    float *data;        /* 7 floats per valid pixel: r g b depth x y z */
} vcache_view;

typedef struct vcache {
    int nviews;
    vcache_view *v;     /* nviews entries */
    size_t budget, bytes;
    long kept, refused; /* views vcache_put kept / left out */
} vcache;

int vcache_init(vcache *vc, int nviews, size_t budget_bytes, ldir_err *e);
void vcache_free(vcache *vc);
/* Keep a compact copy of px as view `view` (0 <= view < nviews, not yet cached). */
int vcache_put(vcache *vc, int view, const dataset_pixels *px);
/* See above. Reads the cache only: safe in several threads at once. */
int vcache_get(const vcache *vc, int view, dataset_pixels *out, ldir_err *e);
/* Bytes a view of n valid pixels takes in the cache. */
size_t vcache_view_bytes(size_t n);

#endif
