/* test_le.c: the little-endian codec (core/le.h): the bytes of known values, least significant
 * first whatever the host; round trips that keep every bit (NaN payloads, -0, signed extremes);
 * no alignment needed. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>
#include <string.h>

#include "core/le.h"

static void test_le_known_bytes(void **st)
{
    (void)st;
    uint8_t b[8];
    le_put_u16(b, 0x0102);
    assert_memory_equal(b, "\x02\x01", 2);
    le_put_u32(b, 0x01020304u);
    assert_memory_equal(b, "\x04\x03\x02\x01", 4);
    le_put_u64(b, 0x0102030405060708ull);
    assert_memory_equal(b, "\x08\x07\x06\x05\x04\x03\x02\x01", 8);
    le_put_i16(b, -2);
    assert_memory_equal(b, "\xfe\xff", 2);
    le_put_f32(b, 1.0f); /* binary32 1.0 = 0x3f800000 */
    assert_memory_equal(b, "\x00\x00\x80\x3f", 4);
    le_put_f64(b, -2.0); /* binary64 -2.0 = 0xc000000000000000 */
    assert_memory_equal(b, "\x00\x00\x00\x00\x00\x00\x00\xc0", 8);

    const uint8_t in[8] = {0x08, 0x07, 0x06, 0x05, 0x04, 0x03, 0x02, 0x81};
    assert_int_equal(le_get_u16(in), 0x0708);
    assert_int_equal(le_get_u32(in), 0x05060708u);
    assert_true(le_get_u64(in) == 0x8102030405060708ull);
    assert_int_equal(le_get_i16((const uint8_t *)"\x00\x80"), INT16_MIN);
    assert_int_equal(le_get_i16((const uint8_t *)"\xff\x7f"), INT16_MAX);
    assert_int_equal(le_get_i16((const uint8_t *)"\xff\xff"), -1);
    assert_true(le_get_f32((const uint8_t *)"\x00\x00\xc0\x3f") == 1.5f);
    assert_true(le_get_f64((const uint8_t *)"\x00\x00\x00\x00\x00\x00\xf0\x3f") == 1.0);
}

static void test_le_round_trips_keep_bits(void **st)
{
    (void)st;
    uint8_t buf[9];
    uint8_t *p = buf + 1; /* odd address: the codec must not need alignment */
    const int16_t s16[] = {INT16_MIN, -32767, -1, 0, 1, INT16_MAX};
    for (size_t k = 0; k < sizeof s16 / sizeof *s16; k++) {
        le_put_i16(p, s16[k]);
        assert_int_equal(le_get_i16(p), s16[k]);
    }
    const uint64_t u64[] = {0, 1, 0xffffffffull, 0x100000000ull, UINT64_MAX};
    for (size_t k = 0; k < sizeof u64 / sizeof *u64; k++) {
        le_put_u64(p, u64[k]);
        assert_true(le_get_u64(p) == u64[k]);
        le_put_u32(p, (uint32_t)u64[k]);
        assert_true(le_get_u32(p) == (uint32_t)u64[k]);
    }
    /* a NaN with a payload and -0: the bit pattern comes back, not just the value class */
    const uint64_t nan_bits = 0x7ff4000000000123ull;
    double d;
    memcpy(&d, &nan_bits, sizeof d);
    le_put_f64(p, d);
    const double back = le_get_f64(p);
    uint64_t got;
    memcpy(&got, &back, sizeof got);
    assert_true(got == nan_bits);
    le_put_f64(p, -0.0);
    assert_true(signbit(le_get_f64(p)) && le_get_f64(p) == 0.0);
    const uint32_t fnan_bits = 0x7fc00abcu;
    float f;
    memcpy(&f, &fnan_bits, sizeof f);
    le_put_f32(p, f);
    const float fback = le_get_f32(p);
    uint32_t fgot;
    memcpy(&fgot, &fback, sizeof fgot);
    assert_int_equal(fgot, fnan_bits);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_le_known_bytes),
        cmocka_unit_test(test_le_round_trips_keep_bits),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
