/* warp_fix.h - the bilinear filter on the warp's 15-bit fixed-point image
 * (vw__fiximg), shared by the affine warp (warp.c) and the projective
 * one (warp_persp.c), so that both resample with the same integer
 * arithmetic: weights of WBITS bits, each filter pass rounded, then the
 * 15-bit result rounded to 8 bits.  Gray and each RGB channel go through
 * the same operations, so a gray image and an RGB one of gray data are
 * equal channel for channel. */
#ifndef VW_WARP_FIX_H
#define VW_WARP_FIX_H

#include <stddef.h>
#include <stdint.h>

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#endif

#define FIX_SCALE (255.0 * 128.0) /* a 15-bit sample is value * 255 * 128 */
#define WBITS 14                   /* filter weights: 0..1 << 14 */
#define WONE (1 << WBITS)
#define WROUND (1 << (WBITS - 1))

/* 15-bit sample -> 8 bits, rounded */
static inline uint8_t vw__fix_to8(int32_t v)
{
    v = (v + 64) >> 7;
    return v < 0 ? 0 : v > 255 ? 255 : (uint8_t)v;
}

/* Lane c of the bilinear filter at the pixel whose footprint's top left
 * sample is p (L samples per pixel, rows fstride apart), weights fu, fv
 * (0..WONE): 15-bit units. */
static inline int32_t vw__fix_bilinear(const int16_t *p, size_t fstride, int L, int c, int32_t fu,
                                       int32_t fv)
{
    const int16_t *q = p + fstride;
    int32_t t = (p[c] * (WONE - fu) + p[L + c] * fu + WROUND) >> WBITS;
    int32_t b = (q[c] * (WONE - fu) + q[L + c] * fu + WROUND) >> WBITS;
    return (t * (WONE - fv) + b * fv + WROUND) >> WBITS;
}

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
/* A weight f as the pmaddwd pair (f << 16) | (WONE - f) in every lane. */
static inline __m128i vw__fix_wpair(int32_t f)
{
    return _mm_set1_epi32((int)(((uint32_t)f << 16) | (uint32_t)(WONE - f)));
}

/* One RGB pixel (4 lanes) of top left sample p with horizontal and
 * vertical weight pairs wh, wv (vw__fix_wpair): the 8-bit r, g, b (and a
 * 4th byte) of vw__fix_to8(vw__fix_bilinear(p, fstride, 4, c, fu, fv)).
 * Its two roundings, (s + WROUND) >> WBITS then (s + 64) >> 7, are one:
 * floor(floor(y / m) + 64) / n) = floor((y + 64 m) / (m n)) for
 * integers. */
static inline uint32_t vw__fix_rgb4(const int16_t *p, size_t fstride, __m128i wh, __m128i wv)
{
    const __m128i round = _mm_set1_epi32(WROUND);
    const __m128i round2 = _mm_set1_epi32(WROUND + (64 << WBITS));
    /* [p0 | p1] -> [p0r p1r p0g p1g p0b p1b p0x p1x] */
    __m128i t = _mm_loadu_si128((const __m128i *)(const void *)p);
    __m128i b = _mm_loadu_si128((const __m128i *)(const void *)(p + fstride));
    t = _mm_unpacklo_epi16(t, _mm_shuffle_epi32(t, 0x4e));
    b = _mm_unpacklo_epi16(b, _mm_shuffle_epi32(b, 0x4e));
    t = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(t, wh), round), WBITS);
    b = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(b, wh), round), WBITS);
    /* [t | b] -> [tr br tg bg tb bb tx bx] */
    __m128i tb = _mm_packs_epi32(t, b);
    tb = _mm_unpacklo_epi16(tb, _mm_shuffle_epi32(tb, 0x4e));
    __m128i s = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(tb, wv), round2), WBITS + 7);
    s = _mm_packs_epi32(s, s);
    s = _mm_packus_epi16(s, s);
    return (uint32_t)_mm_cvtsi128_si32(s);
}

/* Four gray pixels: lane m of t and of b holds pixel m's sample pairs
 * (p[0], p[1]) and (p[fstride], p[fstride + 1]), lane m of wh and wv its
 * weight pairs: vw__fix_to8(vw__fix_bilinear(p, fstride, 1, 0, fu, fv))
 * of each, the 4 bytes in pixel order. */
static inline uint32_t vw__fix_gray4(__m128i t, __m128i b, __m128i wh, __m128i wv)
{
    const __m128i round = _mm_set1_epi32(WROUND);
    const __m128i round2 = _mm_set1_epi32(WROUND + (64 << WBITS));
    t = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(t, wh), round), WBITS);
    b = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(b, wh), round), WBITS);
    __m128i tb = _mm_unpacklo_epi16(_mm_packs_epi32(t, t), _mm_packs_epi32(b, b));
    __m128i v = _mm_srai_epi32(_mm_add_epi32(_mm_madd_epi16(tb, wv), round2), WBITS + 7);
    v = _mm_packs_epi32(v, v);
    v = _mm_packus_epi16(v, v);
    return (uint32_t)_mm_cvtsi128_si32(v);
}
#endif

#endif
