/* cache.c: byte-limited LRU of reference views and patches (cache.h). Entries are indexed directly
 * by id (views 0 .. nviews-1, then patches), so a hit is one array access; resident entries form a
 * doubly linked list by recency, so eviction takes the tail. */
#include "render/cache.h"

#include <string.h>

#include "core/alloc.h"

/* Bytes a pixel costs once loaded: rgb (3 floats) + depth (1 float) + valid (1 byte). */
#define CACHE_PIXEL_BYTES (3 * sizeof(float) + sizeof(float) + 1)

int cache_init(cache *c, int nviews, uint32_t npatch, size_t max_bytes, ldir_err *e)
{
    memset(c, 0, sizeof *c);
    if (nviews < 0) return err_set(e, LDIR_EUSAGE, NULL, 0, "cache_init: negative view count");
    size_t n = (size_t)nviews + npatch, bytes;
    if (alloc_size3(n ? n : 1, sizeof *c->ent, 1, &bytes))
        return err_set(e, LDIR_ERANGE, NULL, 0, "cache: %zu entries are too many", n);
    c->ent = ldir_calloc(n ? n : 1, sizeof *c->ent);
    if (!c->ent) return err_set(e, LDIR_ENOMEM, NULL, 0, "out of memory for the reference cache");
    for (size_t i = 0; i < n; i++) c->ent[i].prev = c->ent[i].next = -1;
    c->nviews = nviews;
    c->npatch = npatch;
    c->head = c->tail = -1;
    c->max_bytes = max_bytes ? max_bytes : (size_t)CACHE_DEFAULT_MB << 20;
    c->epoch = 1;
    return 0;
}

void cache_epoch(cache *c) { c->epoch++; }

static void cache_unlink(cache *c, int i)
{
    cache_ent *x = &c->ent[i];
    if (x->prev >= 0) c->ent[x->prev].next = x->next; else c->head = x->next;
    if (x->next >= 0) c->ent[x->next].prev = x->prev; else c->tail = x->prev;
    x->prev = x->next = -1;
}

static void cache_push_front(cache *c, int i)
{
    cache_ent *x = &c->ent[i];
    x->prev = -1;
    x->next = c->head;
    if (c->head >= 0) c->ent[c->head].prev = i;
    c->head = i;
    if (c->tail < 0) c->tail = i;
}

static void cache_drop(cache *c, int i)
{
    cache_ent *x = &c->ent[i];
    cache_unlink(c, i);
    if (i < c->nviews) dataset_pixels_free(&x->u.view);
    else store_patch_free(&x->u.patch);
    x->has_cone = 0;
    c->bytes -= x->bytes;
    x->bytes = 0;
    x->resident = 0;
    c->evictions++;
}

/* Make room for `need` more bytes: evict from the tail while it is not pinned. Pinned entries were
 * all touched in this epoch, so they sit at the head: reaching one means nothing else can go. */
static void cache_make_room(cache *c, size_t need)
{
    while (c->tail >= 0 && c->bytes + need > c->max_bytes && c->ent[c->tail].epoch != c->epoch)
        cache_drop(c, c->tail);
}

/* Hit: refresh and pin. Returns 1 if resident. */
static int cache_touch(cache *c, int i)
{
    cache_ent *x = &c->ent[i];
    x->epoch = c->epoch;
    if (!x->resident) return 0;
    if (c->head != i) {
        cache_unlink(c, i);
        cache_push_front(c, i);
    }
    return 1;
}

static void cache_insert(cache *c, int i, size_t bytes)
{
    cache_ent *x = &c->ent[i];
    x->resident = 1;
    x->bytes = bytes;
    c->bytes += bytes;
    if (c->bytes > c->peak_bytes) c->peak_bytes = c->bytes;
    c->loads++;
    cache_push_front(c, i);
}

int cache_view(cache *c, const dataset *ds, int id, const dataset_pixels **px, int *loaded,
               ldir_err *e)
{
    if (id < 0 || id >= c->nviews || id >= ds->nviews)
        return err_set(e, LDIR_ERANGE, ds->dir, 0, "view %d outside 0..%d", id, ds->nviews - 1);
    if (cache_touch(c, id)) {
        *px = &c->ent[id].u.view;
        return 0;
    }
    const dataset_view *v = &ds->views[id];
    const size_t per = CACHE_PIXEL_BYTES + (c->keep_normals ? 3 * sizeof(float) : 0);
    cache_make_room(c, (size_t)v->cam.w * (size_t)v->cam.h * per);
    dataset_pixels p;
    if (dataset_load_view(ds, id, &p, e)) return e ? e->code : 1;
    /* The warp needs rgb, depth and valid only (splats: normals): positions would double it. */
    ldir_free(p.pos);
    p.pos = NULL;
    if (!c->keep_normals) {
        ldir_free(p.nrm);
        p.nrm = NULL;
    }
    c->ent[id].u.view = p;
    cache_insert(c, id, (size_t)p.w * (size_t)p.h * per);
    if (loaded) (*loaded)++;
    *px = &c->ent[id].u.view;
    return 0;
}

int cache_patch(cache *c, const store *s, uint32_t id, const store_patch **p, int *loaded,
                ldir_err *e)
{
    if (id >= c->npatch || id >= s->npatch)
        return err_set(e, LDIR_ERANGE, s->path, 0, "patch %u outside 0..%u", id, c->npatch - 1);
    int i = c->nviews + (int)id;
    if (cache_touch(c, i)) {
        *p = &c->ent[i].u.patch;
        return 0;
    }
    const store_entry *en = &s->index[id];
    size_t npx = (size_t)(en->x1 - en->x0) * (size_t)(en->y1 - en->y0);
    /* a file with normals (store.h) decodes them to 3 floats per pixel */
    const size_t per = CACHE_PIXEL_BYTES + (s->flags & STORE_FLAG_NORMALS ? 3 * sizeof(float) : 0);
    cache_make_room(c, npx * per);
    store_patch sp;
    if (store_load_patch(s, id, &sp, e)) return e ? e->code : 1;
    c->ent[i].u.patch = sp;
    cache_insert(c, i, npx * per);
    if (loaded) (*loaded)++;
    *p = &c->ent[i].u.patch;
    return 0;
}

/* The camera has no padding (two ints, then doubles), so memcmp compares exactly its fields. */
_Static_assert(sizeof(cam) == 2 * sizeof(int) + 4 * sizeof(double) + 2 * sizeof(m4), "cam is padded");

int cache_patch_cone(cache *c, uint32_t id, const ldi_view *v, const ldi_cone **k, ldir_err *e)
{
    if (id >= c->npatch) return err_set(e, LDIR_ERANGE, NULL, 0, "patch %u outside 0..%u", id, c->npatch - 1);
    int i = c->nviews + (int)id;
    cache_ent *x = &c->ent[i];
    const store_patch *p = &x->u.patch;
    if (!x->resident || x->epoch != c->epoch)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "cache: the cone of entry %d, which is not pinned", i);
    if (!v || !v->c || v->depth != p->depth || v->valid != p->valid || v->c->w != p->w || v->c->h != p->h ||
        v->x0 || v->y0 || v->x1 || v->y1)
        return err_set(e, LDIR_EUSAGE, NULL, 0, "cache: the LDI view is not made from entry %d", i);
    if (!x->has_cone || x->cone_nrm != v->normal || memcmp(&x->cone_cam, v->c, sizeof(cam))) {
        int rc = ldi_cone_compute(v, &x->cone, e);
        if (rc) return rc;
        x->has_cone = 1;
        x->cone_cam = *v->c;
        x->cone_nrm = v->normal;
    }
    *k = &x->cone;
    return 0;
}

void cache_free(cache *c)
{
    if (!c) return;
    if (c->ent)
        while (c->head >= 0) cache_drop(c, c->head);
    ldir_free(c->ent);
    memset(c, 0, sizeof *c);
}
