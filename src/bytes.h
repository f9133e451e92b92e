/* bytes.h - byte order: reading integers and floats stored in either
 * order, and swapping arrays in place.  Library-private; a header of its
 * own so that writers (png.c, write_nrrd.c) need not see the readers'
 * private declarations. */
#ifndef VW_BYTES_H
#define VW_BYTES_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

static inline int vw__host_big_endian(void)
{
    const uint16_t one = 1;
    unsigned char b;
    memcpy(&b, &one, 1);
    return b == 0;
}

/* Reads unsigned integers and IEEE floats from a byte buffer stored
 * big-endian (big = 1) or little-endian. */
static inline uint16_t vw__get16(const unsigned char *p, int big)
{
    return big ? (uint16_t)(p[0] << 8 | p[1]) : (uint16_t)(p[1] << 8 | p[0]);
}

static inline uint32_t vw__get32(const unsigned char *p, int big)
{
    if (big)
        return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
    return (uint32_t)p[3] << 24 | (uint32_t)p[2] << 16 | (uint32_t)p[1] << 8 | p[0];
}

static inline float vw__getf32(const unsigned char *p, int big)
{
    uint32_t u = vw__get32(p, big);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

/* Swaps n elements of `size` bytes in place (size 1: nothing). */
static inline void vw__swap(void *data, size_t n, size_t size)
{
    unsigned char *p = data;
    if (size < 2)
        return;
    for (size_t e = 0; e < n; e++, p += size)
        for (size_t a = 0, b = size - 1; a < b; a++, b--) {
            unsigned char t = p[a];
            p[a] = p[b];
            p[b] = t;
        }
}

#endif
