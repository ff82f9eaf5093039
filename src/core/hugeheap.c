/* hugeheap.c: the main heap on transparent huge pages (hugeheap.h has the why and the how). */
#include "core/hugeheap.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#if defined(__linux__) && defined(__GLIBC__)
#include <malloc.h>
#include <sys/mman.h>
#endif

/* Blocks the heap is grown by: below the mmap threshold set here, so malloc takes them from the
 * heap, and big enough that a 2 MiB page lost at each block's unaligned ends matters little. */
#define HUGEHEAP_BLOCK (((size_t)16 << 20) - ((size_t)64 << 10))
#define HUGEHEAP_MAX_BLOCKS 64
#define HUGEHEAP_PAGE ((uintptr_t)2 << 20) /* x86-64's transparent huge page */
/* Two consecutive blocks are contiguous when the second starts within malloc's chunk header of the
 * first one's end (16 bytes in glibc; a generous bound). */
#define HUGEHEAP_GAP_MAX 256

#if defined(__linux__) && defined(__GLIBC__)
/* madvise the whole huge pages inside [lo, hi); returns the bytes advised (0 if none or refused). */
static size_t hugeheap_advise(uintptr_t lo, uintptr_t hi)
{
    uintptr_t a0 = (lo + HUGEHEAP_PAGE - 1) & ~(HUGEHEAP_PAGE - 1), a1 = hi & ~(HUGEHEAP_PAGE - 1);
    if (a1 <= a0) return 0;
    return madvise((void *)a0, a1 - a0, MADV_HUGEPAGE) == 0 ? (size_t)(a1 - a0) : 0;
}
#endif

size_t hugeheap_reserve(size_t bytes, const char **why)
{
    const char *dummy;
    if (!why) why = &dummy;
    *why = NULL;
    const char *env = getenv("LDIR_HUGEHEAP");
    if (env && strcmp(env, "0") == 0) {
        *why = "LDIR_HUGEHEAP=0";
        return 0;
    }
#if defined(__linux__) && defined(__GLIBC__)
    size_t nb = bytes / HUGEHEAP_BLOCK;
    if (nb > HUGEHEAP_MAX_BLOCKS) nb = HUGEHEAP_MAX_BLOCKS;
    if (nb == 0) {
        *why = "nothing to reserve";
        return 0;
    }
    /* the sanitizers' allocators return 0 here: they keep their own heaps */
    if (!mallopt(M_MMAP_THRESHOLD, (int)HUGEHEAP_MMAP_MAX) || !mallopt(M_TRIM_THRESHOLD, 1 << 30) ||
        !mallopt(M_TOP_PAD, 0)) {
        *why = "malloc does not take the heap options (a sanitizer's allocator?)";
        return 0;
    }
    void *b[HUGEHEAP_MAX_BLOCKS];
    size_t got = 0;
    while (got < nb && (b[got] = malloc(HUGEHEAP_BLOCK)) != NULL) got++;
    int contiguous = got > 0;
    for (size_t i = 1; i < got && contiguous; i++) {
        uintptr_t end = (uintptr_t)b[i - 1] + HUGEHEAP_BLOCK, next = (uintptr_t)b[i];
        contiguous = next >= end && next - end <= HUGEHEAP_GAP_MAX;
    }
    size_t adv = 0;
    if (contiguous) {
        adv = hugeheap_advise((uintptr_t)b[0], (uintptr_t)b[got - 1] + HUGEHEAP_BLOCK);
    } else {
        for (size_t i = 0; i < got; i++) adv += hugeheap_advise((uintptr_t)b[i], (uintptr_t)b[i] + HUGEHEAP_BLOCK);
    }
    for (size_t i = got; i-- > 0;) free(b[i]);
    if (!got) *why = "the heap did not grow";
    else if (!adv) *why = "the kernel refused MADV_HUGEPAGE (no transparent huge pages?)";
    return adv;
#else
    (void)bytes;
    *why = "not glibc on Linux";
    return 0;
#endif
}
