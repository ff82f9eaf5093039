/* le.h: little-endian byte codec for the binary files (data/store.h, data/lookup_table.h).
 *
 *     uint8_t b[8];
 *     le_put_u32(b, 7);  le_put_f64(b, 0.5);
 *     uint32_t n = le_get_u32(b);  double d = le_get_f64(b);
 *
 * Values are written and read byte by byte, least significant first, so a file is the same on
 * every host whatever its byte order or alignment rules; p needs no alignment. Floats are their
 * IEEE-754 bit patterns (binary32, binary64): NaN payloads and -0 survive a round trip. Signed
 * values are two's complement, decoded without an implementation-defined conversion. The caller
 * checks that p has room for the bytes (2, 4 or 8).
 */
#ifndef LDIR_CORE_LE_H
#define LDIR_CORE_LE_H

#include <stdint.h>
#include <string.h>

static inline void le_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static inline void le_put_u32(uint8_t *p, uint32_t v)
{
    for (int i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static inline void le_put_u64(uint8_t *p, uint64_t v)
{
    for (int i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}
/* int16 -> uint16 is defined (reduction modulo 2^16): the two's complement bits. */
static inline void le_put_i16(uint8_t *p, int16_t v) { le_put_u16(p, (uint16_t)v); }
static inline void le_put_f32(uint8_t *p, float f)
{
    uint32_t v;
    memcpy(&v, &f, sizeof v);
    le_put_u32(p, v);
}
static inline void le_put_f64(uint8_t *p, double d)
{
    uint64_t v;
    memcpy(&v, &d, sizeof v);
    le_put_u64(p, v);
}

static inline uint16_t le_get_u16(const uint8_t *p) { return (uint16_t)(p[0] | p[1] << 8); }
static inline uint32_t le_get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}
static inline uint64_t le_get_u64(const uint8_t *p)
{
    return (uint64_t)le_get_u32(p) | (uint64_t)le_get_u32(p + 4) << 32;
}
static inline int16_t le_get_i16(const uint8_t *p)
{
    const int v = le_get_u16(p);
    return (int16_t)(v >= 0x8000 ? v - 0x10000 : v);
}
static inline float le_get_f32(const uint8_t *p)
{
    const uint32_t v = le_get_u32(p);
    float f;
    memcpy(&f, &v, sizeof f);
    return f;
}
static inline double le_get_f64(const uint8_t *p)
{
    const uint64_t v = le_get_u64(p);
    double d;
    memcpy(&d, &v, sizeof d);
    return d;
}

#endif
