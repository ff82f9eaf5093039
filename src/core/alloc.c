/* alloc.c: checked sizes and the fault-injecting allocator (see alloc.h). */
#include "core/alloc.h"

#include <stdlib.h>

#include <stdatomic.h>

/* Atomic: prep and render call the allocator from several threads. */
static atomic_long alloc_count;   /* allocations since alloc_fail_at */
static atomic_long alloc_fail_n;  /* fail when alloc_count reaches this; 0 = never */

int alloc_size3(size_t a, size_t b, size_t c, size_t *out)
{
    *out = 0;
    if (a && b > LDIR_ALLOC_MAX / a) return -1;
    size_t ab = a * b;
    if (ab && c > LDIR_ALLOC_MAX / ab) return -1;
    *out = ab * c;
    return 0;
}

int ldir_grow(void **p, size_t *cap, size_t need, size_t elem, size_t first)
{
    if (need <= *cap) return 0;
    size_t n = *cap ? *cap : (first ? first : 1), bytes;
    while (n < need) {
        if (n > LDIR_ALLOC_MAX / 2) return LDIR_GROW_RANGE; /* would pass any size we allocate */
        n *= 2;
    }
    if (alloc_size3(n, elem, 1, &bytes)) return LDIR_GROW_RANGE;
    void *q = ldir_realloc(*p, bytes);
    if (!q) return LDIR_GROW_NOMEM;
    *p = q;
    *cap = n;
    return 0;
}

static int alloc_should_fail(void)
{
    long n = atomic_fetch_add(&alloc_count, 1) + 1;
    long f = atomic_load(&alloc_fail_n);
    return f > 0 && n >= f;
}

void *ldir_malloc(size_t n)
{
    if (alloc_should_fail() || n > LDIR_ALLOC_MAX) return NULL;
    return malloc(n ? n : 1);
}

void *ldir_calloc(size_t count, size_t size)
{
    size_t n;
    if (alloc_should_fail() || alloc_size3(count, size, 1, &n)) return NULL;
    return calloc(n ? n : 1, 1);
}

void *ldir_realloc(void *p, size_t n)
{
    if (alloc_should_fail() || n > LDIR_ALLOC_MAX) return NULL;
    return realloc(p, n ? n : 1);
}

void ldir_free(void *p) { free(p); }

void alloc_fail_at(long n)
{
    atomic_store(&alloc_count, 0);
    atomic_store(&alloc_fail_n, n);
}

long alloc_calls(void) { return atomic_load(&alloc_count); }
