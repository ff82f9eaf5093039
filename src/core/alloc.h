/* alloc.h: overflow-checked sizes for every count*size that comes from a file (stb's
 * stbi__mad3sizes_valid), and a malloc hook for fault injection in tests. */
#ifndef LDIR_ALLOC_H
#define LDIR_ALLOC_H

#include <stddef.h>
#include <stdint.h>

/* Largest single allocation a reader may ask for: 4 GiB keeps absurd headers from reaching malloc. */
#define LDIR_ALLOC_MAX ((size_t)1 << 32)

/* *out = a*b*c; returns 0 if it fits in LDIR_ALLOC_MAX, else -1 (and *out = 0). */
int alloc_size3(size_t a, size_t b, size_t c, size_t *out);

/* Grow the array *p (items of elem bytes, *cap items allocated) so it holds at least need items. The
 * capacity doubles, starting from *cap or, for an empty array, from first, until it holds need; the
 * content is kept (ldir_realloc). Returns 0; LDIR_GROW_NOMEM if the allocation fails; LDIR_GROW_RANGE
 * if the bytes would exceed LDIR_ALLOC_MAX. On failure *p and *cap are unchanged (the caller still
 * owns *p). need <= *cap is a no-op, even for need == 0 with *p NULL. */
#define LDIR_GROW_NOMEM (-1)
#define LDIR_GROW_RANGE (-2)
int ldir_grow(void **p, size_t *cap, size_t need, size_t elem, size_t first);

/* malloc/calloc/realloc that can be made to fail on the N-th call (tests). NULL on failure. */
void *ldir_malloc(size_t n);
void *ldir_calloc(size_t count, size_t size);
void *ldir_realloc(void *p, size_t n);
void ldir_free(void *p);

/* Fault injection: fail the n-th allocation from now on (1 = next); 0 disables. Returns calls made. */
void alloc_fail_at(long n);
long alloc_calls(void);

#endif
