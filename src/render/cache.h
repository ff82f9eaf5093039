/* cache.h: the renderer's byte-limited cache of reference pixels: dataset views (whole depth
 * images, render/frame.h's baseline modes) and adaptive patches (data/store.h), least recently used
 * out first. A dataset larger than memory still renders: only what the current frames reference
 * has to be resident.
 *
 *     cache c;
 *     if (cache_init(&c, ds.nviews, store_or_NULL ? s.npatch : 0, 64 << 20, &e)) ...  // 64 MiB
 *     cache_epoch(&c);                           // start one reference set (an LDI build)
 *     const dataset_pixels *px; const store_patch *sp; int loaded = 0;
 *     cache_view(&c, &ds, id, &px, &loaded, &e);      // view id of ds
 *     cache_patch(&c, &s, pid, &sp, &loaded, &e);     // patch pid of store s
 *     ... use every pointer returned since the last cache_epoch ...
 *     cache_free(&c);
 *
 * Pinning: everything asked for since the last cache_epoch stays resident (pointers stay valid)
 * until the next cache_epoch, even if that exceeds the limit: one reference set must be in memory
 * at once for ldi_build. Before loading, unpinned entries are evicted from the least recently used
 * end until the new entry fits under max_bytes (or nothing unpinned is left). Counted bytes are the
 * pixel arrays: views keep rgb, depth and valid only (17 bytes a pixel: positions and normals are
 * dropped after loading; normals kept if keep_normals, 29 bytes), patches 17 bytes a pixel. Every entry costs one lookup slot (direct
 * index by id: O(1)); not thread-safe: one cache per renderer (thread).
 * Errors: those of dataset_load_view / store_load_patch, LDIR_ERANGE for an id out of range.
 *
 * Surface data (render/ldi.h, ldi_src_surface) is not cached: the build reads it only for kept
 * boxes and occlusion edges, a few of the pixels it lands, and computes those itself (ldi_view.surf
 * NULL); computing it for every pixel of a patch at load would cost more than it saves
 * (docs/decisions.md, "Surface data on the fly").
 *
 * Back-face bound (render/ldi.h, ldi_cone): cache_patch_cone(&c, pid, &lv, &k, &e) gives the
 * whole-patch view lv's cone, computed once per load under the same rules (no bytes counted). A
 * renderer asks for the cone first: a patch ldi_cone_back drops is not handed to the build.
 */
#ifndef LDIR_CACHE_H
#define LDIR_CACHE_H

#include <stddef.h>
#include <stdint.h>

#include "data/dataset.h"
#include "core/err.h"
#include "data/store.h"
#include "render/ldi.h"

/* Default limit of `ldir render --cache-mb` (MiB). */
#define CACHE_DEFAULT_MB 256

typedef struct cache_ent {
    int resident;           /* 1 = loaded */
    unsigned long epoch;    /* last epoch it was asked for (== cache epoch: pinned) */
    int prev, next;         /* LRU list of resident entries, head = most recent; -1 = none */
    size_t bytes;           /* its pixels */
    int has_cone;           /* cone valid (cache_patch_cone), computed for cone_cam, cone_nrm */
    ldi_cone cone;
    cam cone_cam;
    const float *cone_nrm;
    union {
        dataset_pixels view;
        store_patch patch;
    } u;
} cache_ent;

typedef struct cache {
    int nviews;
    uint32_t npatch;
    cache_ent *ent;        /* [nviews + npatch]: views first, then patches */
    int head, tail;
    size_t max_bytes, bytes, peak_bytes;
    unsigned long epoch;
    long loads, evictions;  /* totals since init */
    int keep_normals;       /* set after cache_init: views keep nrm (12 bytes a pixel more) */
} cache;

/* max_bytes 0 = CACHE_DEFAULT_MB MiB. LDIR_ENOMEM. */
int cache_init(cache *c, int nviews, uint32_t npatch, size_t max_bytes, ldir_err *e);
void cache_epoch(cache *c);
int cache_view(cache *c, const dataset *ds, int id, const dataset_pixels **px, int *loaded,
                ldir_err *e);
int cache_patch(cache *c, const store *s, uint32_t id, const store_patch **p, int *loaded,
                 ldir_err *e);
int cache_patch_cone(cache *c, uint32_t id, const ldi_view *v, const ldi_cone **k, ldir_err *e);
void cache_free(cache *c);

#endif
