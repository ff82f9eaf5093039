/* voxset.h: a hash set of world-space voxels, cubes of edge `voxel` metres on a grid through the
 * origin, with a 32-bit value and a float score per voxel free for the caller. Memory grows with
 * the number of voxels held (the surface area of what is put in), never with how many points
 * fall into one voxel. Prep's merging (prep/merge.h, thesis 3.2.4) holds the surface seen so far
 * in one; completeness (eval/complete.h) holds the truth's surface and each sample set's.
 *
 *     voxset s;  if (voxset_init(&s, 0.01, &e)) ...
 *     uint64_t k;  long slot;
 *     if (!voxset_key(&s, x, y, z, &k) && voxset_put(&s, k, &slot, &e) == 1) s.val[slot] = 7;
 *     voxset_add_dilated(&s, p, &e);                 // p's voxel and its 26 neighbours
 *     if (voxset_has_point(&s, p)) ...
 *     voxset_free(&s);
 *
 * Slots: keys[cap] with 0 = empty, val and score beside them; iterate over all cap slots and skip
 * the empty ones. A slot number stays valid until the next voxset_put (which may grow the table).
 * Errors: LDIR_ERANGE for a voxel size that is not finite and positive, LDIR_ENOMEM.
 */
#ifndef LDIR_CORE_VOXSET_H
#define LDIR_CORE_VOXSET_H

#include <stddef.h>
#include <stdint.h>

#include "core/err.h"

/* Voxel coordinates are packed in 21 bits each: points farther than about 2^20 voxels from the
 * origin cannot be held (voxset_key fails; voxset_has_point says no). */
#define VOXSET_COORD_BITS 21

typedef struct voxset {
    double voxel;      /* edge length, metres */
    size_t cap, n;     /* slots (power of two), used */
    uint64_t *keys;    /* 0 = empty slot */
    uint32_t *val;     /* per slot, free for the caller (0 on insert) */
    float *score;      /* per slot, free for the caller (0 on insert) */
} voxset;

int voxset_init(voxset *m, double voxel, ldir_err *e);
/* Safe on a zeroed or freed set. */
void voxset_free(voxset *m);
/* Key of the voxel holding (x, y, z); -1 if out of range or not finite. Keys are never 0. */
int voxset_key(const voxset *m, double x, double y, double z, uint64_t *key);
/* Slot of key, or -1. */
long voxset_find(const voxset *m, uint64_t key);
/* Insert key if absent; *slot (may be NULL) gets its slot; returns 1 if new, 0 if present, -1
 * LDIR_ENOMEM. */
int voxset_put(voxset *m, uint64_t key, long *slot, ldir_err *e);
/* Insert the voxel of p and its 26 neighbours. Out-of-range points are ignored. */
int voxset_add_dilated(voxset *m, const float *p, ldir_err *e);
/* 1 if the voxel of p is in the set. */
int voxset_has_point(const voxset *m, const float *p);

#endif
