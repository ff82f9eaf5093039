/* test_frames.c: frame patterns (#, @, %0Nd as oiiotool reads them) and frame specs (frames.h). */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <stdio.h>
#include <string.h>

#include "core/alloc.h"
#include "core/frames.h"

static void name_is(const char *pattern, long k, const char *want)
{
    char out[256];
    ldir_err e = {0};
    assert_int_equal(frames_name(pattern, k, out, sizeof out, &e), 0);
    assert_string_equal(out, want);
}

static void test_patterns(void **st)
{
    (void)st;
    name_is("out/t/f.####.exr", 7, "out/t/f.0007.exr");
    name_is("a/##.png", 123, "a/123.png");          /* a run is a minimum width */
    name_is("f.#.exr", 7, "f.0007.exr");             /* one '#': oiiotool's 4 digits */
    name_is("f.@@@.exr", 7, "f.007.exr");            /* '@': one digit each */
    name_is("f.@.exr", 12, "f.12.exr");
    name_is("f.%04d.exr", 7, "f.0007.exr");          /* printf */
    name_is("f.%d.exr", 7, "f.7.exr");
    name_is("f.%4d.exr", 7, "f.0007.exr");           /* zero-padded either way: no blanks in names */
    name_is("100%%/f.%03d.png", 5, "100%/f.005.png"); /* %% is a literal '%' */
    name_is("a%%04d.exr", 5, "a%04d.0005.exr");      /* ... and no placeholder */
    name_is("a.b/frame.exr", 3, "a.b/frame.0003.exr"); /* none: .#### before the extension */
    name_is("a.b/frame", 3, "a.b/frame.0003");
    name_is("#/f.@@.exr", 3, "#/f.03.exr");          /* the last placeholder counts */
    name_is("f.%x.exr", 3, "f.%x.0003.exr");         /* not a number conversion: literal */
    assert_true(frames_has_placeholder("d/ldi.@@@@.exr"));
    assert_true(frames_has_placeholder("d/ldi.%02d.exr"));
    assert_false(frames_has_placeholder("d/ldi.exr"));
    assert_false(frames_has_placeholder("d/100%.exr"));

    char out[16];
    ldir_err e = {0};
    assert_int_equal(frames_name("a-long-name.####.exr", 1, out, sizeof out, &e), LDIR_ERANGE);
    assert_int_equal(frames_name("f.####.exr", -1, out, sizeof out, &e), LDIR_ERANGE);
    assert_int_equal(frames_name("f.####.exr", FRAMES_MAX_NUMBER + 1, out, sizeof out, &e), LDIR_ERANGE);
}

static void spec_is(const char *spec, long n, const long *want)
{
    frame_list L;
    ldir_err e = {0};
    assert_int_equal(frames_parse(spec, &L, &e), 0);
    assert_int_equal(L.n, n);
    for (long i = 0; i < n; i++) assert_int_equal(L.k[i], want[i]);
    frames_free(&L);
    assert_null(L.k);
}

static void spec_bad(const char *spec, int code)
{
    frame_list L;
    ldir_err e = {0};
    assert_int_equal(frames_parse(spec, &L, &e), code);
    assert_null(L.k);
    assert_int_equal(L.n, 0);
    assert_true(e.msg[0] != 0);
}

static void test_specs(void **st)
{
    (void)st;
    spec_is("5", 1, (const long[]){5});
    spec_is("3-6", 4, (const long[]){3, 4, 5, 6});
    spec_is("0-9x3", 4, (const long[]){0, 3, 6, 9});
    spec_is("1-10x4", 3, (const long[]){1, 5, 9});         /* B need not be on the step */
    spec_is("20,2-3,7", 4, (const long[]){2, 3, 7, 20});   /* ascending */
    spec_is("4,2-6x2,4", 3, (const long[]){2, 4, 6});      /* repeats dropped */
    spec_is("0", 1, (const long[]){0});
    spec_bad("", LDIR_EUSAGE);
    spec_bad("-3", LDIR_EUSAGE);
    spec_bad("5-3", LDIR_EUSAGE);
    spec_bad("1-5x0", LDIR_EUSAGE);
    spec_bad("1-5x", LDIR_EUSAGE);
    spec_bad("1,,2", LDIR_EUSAGE);
    spec_bad("1,", LDIR_EUSAGE);
    spec_bad("1 2", LDIR_EUSAGE);
    spec_bad("0x2", LDIR_EUSAGE);
    spec_bad("1e3", LDIR_EUSAGE);
    spec_bad("1000000000", LDIR_EUSAGE);                   /* above FRAMES_MAX_NUMBER */
    spec_bad("99999999999999999999", LDIR_EUSAGE);         /* no overflow */
    spec_bad("0-999999999", LDIR_ERANGE);                  /* refused before allocating */
    spec_bad("0-5000000,5000001-9000000,9000001-10000000", LDIR_ERANGE); /* one beyond, summed */
    ldir_err e = {0};
    frame_list L;
    assert_int_equal(frames_parse("2-4x1,9", &L, &e), 0);
    assert_int_equal(L.n, 4);
    frames_free(&L);
    assert_int_equal(frames_all(3, &L, &e), 0);
    assert_int_equal(L.n, 3);
    assert_int_equal(L.k[2], 2);
    frames_free(&L);
}

static void test_spec_alloc_failure(void **st)
{
    (void)st;
    frame_list L;
    ldir_err e = {0};
    alloc_fail_at(1);
    int rc = frames_parse("0-99", &L, &e);
    alloc_fail_at(0);
    assert_int_equal(rc, LDIR_ENOMEM);
    assert_null(L.k);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_patterns),
        cmocka_unit_test(test_specs),
        cmocka_unit_test(test_spec_alloc_failure),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
