/* hugeheap.h: back the process heap with transparent huge pages (Linux THP in "madvise" or
 * "always" mode), for the commands whose speed is measured (render, bench).
 *
 *     const char *why = NULL;
 *     size_t adv = hugeheap_reserve(HUGEHEAP_DEFAULT_BYTES, &why);  // once, before big allocations
 *     if (!adv) log_verbose("no huge pages: %s", why);
 *
 * Why: the adaptive renderer reads a thousand or more cached patches per LDI build (their pixels:
 * render/cache.h; surface data is not cached) in an order no prefetcher follows, and its first
 * frame allocates and touches all of them. On 4 KiB pages that is a TLB miss per read and a page
 * fault per 4 KiB, and both are dear in a virtual machine (nested page walks, paravirtual
 * faults). The pixels do not change (docs/render.md, "Huge pages"; the figures in
 * docs/decisions.md).
 *
 * How: glibc takes no such option at run time (its glibc.malloc.hugetlb tunable is read from the
 * environment before main), so this grows the main heap once by `bytes` (in blocks below the mmap
 * threshold, so they come from the heap), marks the range MADV_HUGEPAGE and frees it again with
 * trimming disabled: later allocations of the main thread's arena are carved from that range.
 * Nothing is touched, so nothing is committed until used. Mappings that are not ours are never
 * advised: only whole 2 MiB pages inside the blocks, and across blocks only when they are
 * contiguous. Side effects for the rest of the process: freed memory is not returned to the
 * system (M_TRIM_THRESHOLD), and allocations up to HUGEHEAP_MMAP_MAX come from the heap.
 *
 * Returns the bytes advised (0: none, *why says why: not glibc on Linux, LDIR_HUGEHEAP=0 in the
 * environment, malloc refused the options (the sanitizers' allocators do), the heap did not grow,
 * or the kernel refused the advice (no THP)). why may be NULL. Call it at most once, from one
 * thread, before other threads start. */
#ifndef LDIR_HUGEHEAP_H
#define LDIR_HUGEHEAP_H

#include <stddef.h>

/* What render and bench reserve: the renderer's default cache (256 MiB) fits. Virtual only. */
#define HUGEHEAP_DEFAULT_BYTES ((size_t)256 << 20)
/* glibc's largest mmap threshold on 64-bit (4 * 1024 * 1024 * sizeof(long)). */
#define HUGEHEAP_MMAP_MAX ((size_t)32 << 20)

size_t hugeheap_reserve(size_t bytes, const char **why);

#endif
