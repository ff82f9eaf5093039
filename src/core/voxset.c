/* voxset.c: the hash set of world-space voxels (voxset.h): open addressing with linear probing,
 * keys packed from the voxel's integer coordinates. */
#include "core/voxset.h"

#include <math.h>
#include <string.h>

#include "core/alloc.h"

#define VOXSET_INIT_CAP 4096
/* Grow when more than this share of the slots is used: linear probing stays short. */
#define VOXSET_MAX_LOAD 0.5

static uint64_t voxset_hash(uint64_t k)
{
    /* splitmix64 finaliser: neighbouring voxels land far apart */
    k ^= k >> 30;
    k *= 0xbf58476d1ce4e5b9ull;
    k ^= k >> 27;
    k *= 0x94d049bb133111ebull;
    return k ^ (k >> 31);
}

int voxset_init(voxset *m, double voxel, ldir_err *e)
{
    memset(m, 0, sizeof *m);
    if (!(voxel > 0) || !isfinite(voxel))
        return err_set(e, LDIR_ERANGE, NULL, 0, "voxset: voxel size %g must be positive", voxel);
    m->voxel = voxel;
    m->cap = VOXSET_INIT_CAP;
    m->keys = ldir_calloc(m->cap, sizeof *m->keys);
    m->val = ldir_calloc(m->cap, sizeof *m->val);
    m->score = ldir_calloc(m->cap, sizeof *m->score);
    if (!m->keys || !m->val || !m->score) {
        voxset_free(m);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "voxset: out of memory");
    }
    return 0;
}

void voxset_free(voxset *m)
{
    if (!m) return;
    ldir_free(m->keys);
    ldir_free(m->val);
    ldir_free(m->score);
    memset(m, 0, sizeof *m);
}

static uint64_t voxset_pack(int64_t ix, int64_t iy, int64_t iz)
{
    const int64_t off = (int64_t)1 << (VOXSET_COORD_BITS - 1);
    const uint64_t mask = ((uint64_t)1 << VOXSET_COORD_BITS) - 1;
    /* +1 on x keeps every key nonzero (0 marks an empty slot); ix + off + 1 < 2^21 is ensured */
    return ((uint64_t)(ix + off + 1) & mask) | ((uint64_t)(iy + off) & mask) << VOXSET_COORD_BITS |
           ((uint64_t)(iz + off) & mask) << (2 * VOXSET_COORD_BITS);
}

static int voxset_coord(double x, double voxel, int64_t *out)
{
    const double lim = (double)(((int64_t)1 << (VOXSET_COORD_BITS - 1)) - 3); /* room for the dilation */
    double q = floor(x / voxel);
    if (!(q >= -lim && q <= lim)) return -1; /* also false for NaN */
    *out = (int64_t)q;
    return 0;
}

int voxset_key(const voxset *m, double x, double y, double z, uint64_t *key)
{
    int64_t ix, iy, iz;
    if (voxset_coord(x, m->voxel, &ix) || voxset_coord(y, m->voxel, &iy) ||
        voxset_coord(z, m->voxel, &iz))
        return -1;
    *key = voxset_pack(ix, iy, iz);
    return 0;
}

long voxset_find(const voxset *m, uint64_t key)
{
    const size_t mask = m->cap - 1;
    for (size_t s = voxset_hash(key) & mask;; s = (s + 1) & mask) {
        if (m->keys[s] == key) return (long)s;
        if (m->keys[s] == 0) return -1;
    }
}

static int voxset_grow(voxset *m, ldir_err *e)
{
    const size_t nc = 2 * m->cap;
    uint64_t *nk = ldir_calloc(nc, sizeof *nk);
    uint32_t *nv = ldir_calloc(nc, sizeof *nv);
    float *ns = ldir_calloc(nc, sizeof *ns);
    if (!nk || !nv || !ns) {
        ldir_free(nk);
        ldir_free(nv);
        ldir_free(ns);
        return err_set(e, LDIR_ENOMEM, NULL, 0, "voxset: out of memory (%zu voxels)", m->n);
    }
    for (size_t s = 0; s < m->cap; s++) {
        if (!m->keys[s]) continue;
        size_t t = voxset_hash(m->keys[s]) & (nc - 1);
        while (nk[t]) t = (t + 1) & (nc - 1);
        nk[t] = m->keys[s];
        nv[t] = m->val[s];
        ns[t] = m->score[s];
    }
    ldir_free(m->keys);
    ldir_free(m->val);
    ldir_free(m->score);
    m->keys = nk;
    m->val = nv;
    m->score = ns;
    m->cap = nc;
    return 0;
}

int voxset_put(voxset *m, uint64_t key, long *slot, ldir_err *e)
{
    LDIR_ASSERT(key != 0);
    if ((double)(m->n + 1) > VOXSET_MAX_LOAD * (double)m->cap && voxset_grow(m, e)) return -1;
    const size_t mask = m->cap - 1;
    size_t s = voxset_hash(key) & mask;
    for (; m->keys[s]; s = (s + 1) & mask)
        if (m->keys[s] == key) {
            if (slot) *slot = (long)s;
            return 0;
        }
    m->keys[s] = key;
    m->val[s] = 0;
    m->score[s] = 0;
    m->n++;
    if (slot) *slot = (long)s;
    return 1;
}

int voxset_has_point(const voxset *m, const float *p)
{
    uint64_t k;
    if (voxset_key(m, p[0], p[1], p[2], &k)) return 0;
    return voxset_find(m, k) >= 0;
}

int voxset_add_dilated(voxset *m, const float *p, ldir_err *e)
{
    int64_t ix, iy, iz;
    if (voxset_coord(p[0], m->voxel, &ix) || voxset_coord(p[1], m->voxel, &iy) ||
        voxset_coord(p[2], m->voxel, &iz))
        return 0;
    for (int dz = -1; dz <= 1; dz++)
        for (int dy = -1; dy <= 1; dy++)
            for (int dx = -1; dx <= 1; dx++)
                if (voxset_put(m, voxset_pack(ix + dx, iy + dy, iz + dz), NULL, e) < 0)
                    return LDIR_ENOMEM;
    return 0;
}
