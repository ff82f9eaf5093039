/* test_hugeheap.c: the heap on transparent huge pages (core/hugeheap.h). A binary of its own: the
 * reservation changes this process's malloc options. Under the sanitizers (make test) their
 * allocator refuses the options and the reservation must say so; in a plain build on a kernel
 * with THP the heap must come back marked for huge pages (/proc/self/smaps: VmFlags "hg"). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/hugeheap.h"

#if defined(__SANITIZE_ADDRESS__)
#define SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define SANITIZED 1
#endif
#endif
#ifndef SANITIZED
#define SANITIZED 0
#endif

/* The kernel's THP mode: 1 if huge pages can be asked for (always or madvise), 0 otherwise. */
static int thp_usable(void)
{
    FILE *f = fopen("/sys/kernel/mm/transparent_hugepage/enabled", "r");
    if (!f) return 0;
    char line[256] = {0};
    int ok = fgets(line, sizeof line, f) != NULL;
    fclose(f);
    return ok && (strstr(line, "[always]") || strstr(line, "[madvise]"));
}

/* Does the mapping holding p carry the MADV_HUGEPAGE flag ("hg" in its VmFlags)? -1: not found. */
static int mapping_is_huge(const void *p)
{
    FILE *f = fopen("/proc/self/smaps", "r");
    if (!f) return -1;
    char line[512];
    int in = 0, found = -1;
    uintptr_t a = (uintptr_t)p;
    while (fgets(line, sizeof line, f)) {
        unsigned long lo, hi;
        if (sscanf(line, "%lx-%lx ", &lo, &hi) == 2 && strchr(line, '-') < strchr(line, ' ')) {
            in = a >= lo && a < hi;
            continue;
        }
        if (in && strncmp(line, "VmFlags:", 8) == 0) {
            found = strstr(line, " hg") != NULL;
            break;
        }
    }
    fclose(f);
    return found;
}

static void test_switched_off(void **st)
{
    (void)st;
    const char *why = NULL;
    assert_int_equal(setenv("LDIR_HUGEHEAP", "0", 1), 0);
    assert_int_equal(hugeheap_reserve(HUGEHEAP_DEFAULT_BYTES, &why), 0);
    assert_non_null(why);
    assert_string_equal(why, "LDIR_HUGEHEAP=0");
    assert_int_equal(unsetenv("LDIR_HUGEHEAP"), 0);
    why = NULL;
    assert_int_equal(hugeheap_reserve(1 << 20, &why), 0); /* less than one block */
    assert_non_null(why);
}

static void test_reserve(void **st)
{
    (void)st;
    const char *why = NULL;
    const size_t want = (size_t)64 << 20;
    size_t adv = hugeheap_reserve(want, &why);
    if (SANITIZED) {
        assert_int_equal(adv, 0);
        assert_non_null(why);
        assert_non_null(strstr(why, "sanitizer"));
    } else if (!thp_usable()) {
        assert_int_equal(adv, 0);
        assert_non_null(why);
    } else {
        assert_true(adv > 0);
        assert_true(adv <= want);
        assert_int_equal(adv % ((size_t)2 << 20), 0);
        /* a later allocation of the main thread comes from the advised heap */
        unsigned char *b = malloc((size_t)8 << 20);
        assert_non_null(b);
        memset(b, 0xa5, (size_t)8 << 20);
        assert_int_equal(mapping_is_huge(b + ((size_t)4 << 20)), 1);
        free(b);
    }
    /* either way the heap still works: many sizes, written through, freed */
    void *p[64];
    for (int i = 0; i < 64; i++) {
        size_t n = (size_t)(i + 1) * 37 * 1024;
        p[i] = malloc(n);
        assert_non_null(p[i]);
        memset(p[i], i, n);
    }
    for (int i = 0; i < 64; i++) free(p[i]);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_switched_off),
        cmocka_unit_test(test_reserve),
    };
    return cmocka_run_group_tests_name("hugeheap", tests, NULL, NULL);
}
