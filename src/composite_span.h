/* composite_span.h - the compositor's span kernels (composite.c), shared
 * by its baseline build and by composite_avx2.c, which compiles the same
 * kernels for wider vectors and is chosen at run time.
 *
 * A span composites pixels [p, q) of one intermediate row from two
 * decoded voxel lines A (weight fv) and B (weight 1 - fv):
 *   v = w0 A[i] + w1 A[i + 1] + w2 B[i] + w3 B[i + 1],  C += (1 - A_C) v,
 * evaluated in this order for every channel, whatever the vector width:
 * each lane does the same IEEE single operations as the plain-C loop, so
 * every instruction set gives the same bits.  Opaque pixels are skipped
 * by the row's live bits (vw__live_bit), as in composite.c. */
#ifndef VW_COMPOSITE_SPAN_H
#define VW_COMPOSITE_SPAN_H

#include "lit_codes.h"

#include <stddef.h>
#include <stdint.h>
#include <string.h>

typedef void (*vw__span_fn)(float *px, uint64_t *live, const float *A, const float *B,
                            int32_t p, int32_t q, int32_t iu, const float w[4], float early);

/* A span of a row with ssi > 1 pixels per voxel along the scanline
 * (composite.c's span_ss): pixel u (m = u - iu = mq ssi + ph, m >= 0)
 * samples voxels i0 = mq (ph >= 1) or mq - 1 (ph = 0) and i0 + 1 (stored
 * at i0 + 1 and i0 + 2 of A and B) with the weights wt[ph] of its phase;
 * nc = 4 (RGB) or 2 (gray). */
typedef void (*vw__span_ss_fn)(float *px, uint64_t *live, const float *A, const float *B,
                               int32_t p, int32_t q, int32_t iu, int32_t ssi,
                               const float (*wt)[4], int nc, float early);

/* A vw__span_ss_fn `name` calling `rgb` (nc = 4) or `gray`, template
 * instances (SS_NAME below) without the nc argument. */
#define VW__SPAN_SS_BOTH(name, rgb, gray)                                                    \
    static void name(float *px, uint64_t *live, const float *A, const float *B, int32_t p,  \
                     int32_t q, int32_t iu, int32_t ssi, const float (*wt)[4], int nc,      \
                     float early)                                                           \
    {                                                                                       \
        (nc == 4 ? rgb : gray)(px, live, A, B, p, q, iu, ssi, wt, early);                   \
    }

/* A set of kernels.  The band loop of each build calls its own row
 * kernels directly (SPAN_RGB, SPAN_GRAY, SPAN_SS in composite.c); this is
 * what other callers and the tests reach. */
typedef struct vw__span_kernels {
    const char *name; /* "sse2", "avx2" */
    vw__lit_fn lit;   /* the camera mode's table (lit_codes.h); NULL: the baseline's */
    vw__span_ss_fn ss; /* supersampled spans, RGB and gray */
    vw__span_fn rgb, gray; /* one pixel per voxel (SPAN_RGB, SPAN_GRAY) */
} vw__span_kernels;

/* The kernels vw__composite uses now (composite.c): with VOXWARP_SIMD
 * unset, empty or "avx2", AVX2 when built and the CPU has it; with any
 * other value ("sse2") the baseline (SSE2 on x86, else plain C: "c").
 * Their name tells the tests which path ran. */
const vw__span_kernels *vw__span_kernels_pick(void);

/* The AVX2 kernels, or NULL when this build has none (not x86, or a
 * compiler without -mavx2); the caller checks that the CPU has AVX2. */
const vw__span_kernels *vw__span_avx2(void);

/* The band functions of composite.c's AVX2 build (composite_avx2.c: the
 * whole band loop compiled with -mavx2, no FMA, no contraction, so the
 * same bits), for vw__composite to run with the AVX2 kernels; NULL when
 * this build has none.  plain: no clip planes; clip: with them. */
typedef struct vw__band_fns {
    void (*plain)(void *arg, size_t begin, size_t end, int worker);
    void (*clip)(void *arg, size_t begin, size_t end, int worker);
} vw__band_fns;
const vw__band_fns *vw__band_avx2(void);

/* The compositors' live pixels of a row (composite.c, composite_persp.c):
 * bit u of word u / 64 set while pixel u is live (its opacity below the
 * early-termination one), in vw__live_words(W) words for pixels 0 .. W,
 * the last a sentinel that is always set (vw__live_init). */
static inline size_t vw__live_words(size_t w) { return w / 64 + 1; }

static inline void vw__live_init(uint64_t *live, int32_t w)
{
    const size_t n = vw__live_words((size_t)w);
    for (size_t t = 0; t < n; t++) /* bits 0 .. w */
        live[t] = ~UINT64_C(0) >> (t + 1 < n ? 0 : 63 - w % 64);
}

/* The first pixel at or after p (<= the row's width W) whose bit is set:
 * W at the latest.  A count of trailing zeros, where a walk along
 * Lacroute's opaque-pixel links takes a chain of dependent loads of a
 * length the CPU cannot predict. */
static inline int32_t vw__next_live(const uint64_t *lv, int32_t p)
{
    size_t t = (size_t)p >> 6;
    uint64_t x = lv[t] & (~UINT64_C(0) << (p & 63));
    while (!x)
        x = lv[++t];
    return (int32_t)(t * 64 + (size_t)__builtin_ctzll(x));
}

/* Whether pixel u is live */
static inline int vw__live_bit(const uint64_t *live, int32_t u)
{
    return (int)(live[u >> 6] >> (u & 63) & 1);
}

/* u if pixel u is live, else the next live pixel after it (the skip at
 * the start of each live stretch in the span kernels) */
static inline int32_t vw__live_from(const uint64_t *live, int32_t u)
{
    return vw__live_bit(live, u) ? u : vw__next_live(live, u);
}

/* Clears pixel u's bit if `opaque`.  A branch, taken once in a pixel's
 * life: a store of the word every time would put a store-to-load
 * forwarding on the path to the span's test of the next pixel, which
 * reads the same word. */
static inline void vw__live_clear(uint64_t *live, int32_t u, int opaque)
{
    if (opaque)
        live[u >> 6] &= ~(UINT64_C(1) << (u & 63));
}

/* Whether pixels u .. u + 3 are all live, when they share a word (else
 * 0: the caller goes pixel by pixel) */
static inline int vw__live4(const uint64_t *live, int32_t u)
{
    return (live[u >> 6] >> (u & 63) & 15) == 15;
}

/* The compositors' decoded lines: a float buffer (voxel i at (i + 1) nc,
 * zero elsewhere) and its decoded voxel intervals [iv[2n], iv[2n + 1]),
 * niv of them, `gap` voxels between them in all (vw__line_add keeps
 * both). */

/* Adds the decoded voxels [i, i + len) to a line's intervals: to the last
 * one if at most `join` voxels lie between them (zeros in the buffer:
 * compositing them changes no pixel, and one interval is one span less). */
static inline void vw__line_add(int32_t *iv, int *niv, int32_t *gap, int32_t i, int32_t len,
                                int32_t join)
{
    const int n = *niv;
    if (n > 0 && iv[2 * n - 1] >= i - join)
        iv[2 * n - 1] = i + len;
    else {
        *gap += n > 0 ? i - iv[2 * n - 1] : 0;
        iv[2 * n] = i;
        iv[2 * n + 1] = i + len;
        *niv = n + 1;
    }
}

/* Zeroes a line's decoded intervals again: with one memset over all of
 * them, gaps included (zero already), where the gaps are few bytes for
 * the calls saved, else one per interval.  A short memset costs little
 * in stores but mispredicts a branch on its size about once a call
 * (alternating runs over the benchmark rows, one thread: one call per
 * line whatever its gaps 0.971x the CPU time on gray, 0.993x on RGB,
 * 1.03-1.06x on lung1's wide RGB lines; at most 40 RGB voxels (640
 * bytes) of gap per call saved 0.972x on RGB). */
static inline void vw__line_zero(float *buf, const int32_t *iv, int niv, int32_t gap, int nc)
{
    if (niv > 0 && (nc == 2 || gap <= (niv - 1) * 40))
        memset(buf + (size_t)(iv[0] + 1) * nc, 0,
               (size_t)(iv[2 * niv - 1] - iv[0]) * nc * sizeof(float));
    else
        for (int n = 0; n < niv; n++)
            memset(buf + (size_t)(iv[2 * n] + 1) * nc, 0,
                   (size_t)(iv[2 * n + 1] - iv[2 * n]) * nc * sizeof(float));
}

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>

/* bit k: lane 4 k + 3 of two four-lane masks (m = m0 | m1 << 4, the
 * opacities of two RGB pixels) */
static inline unsigned vw__opaque_rgb2(unsigned m)
{
    return (m >> 3 & 1) | (m >> 6 & 2);
}

static inline __m128 vw__ld2(const float *p)
{
    return _mm_castpd_ps(_mm_load_sd((const double *)(const void *)p));
}

/* One pixel of a span: nc = 4, (r, g, b, a) in one vector; nc = 2,
 * (g, a) in the low two lanes (a constant: the branches fold away). */
static inline __m128 vw__span_ld(const float *p, int nc)
{
    return nc == 4 ? _mm_load_ps(p) : vw__ld2(p);
}

static inline void vw__span_one(float *d, const float *a, const float *b, __m128 w0, __m128 w1,
                                __m128 w2, __m128 w3, __m128 one, int nc)
{
    __m128 v = _mm_add_ps(_mm_add_ps(_mm_add_ps(_mm_mul_ps(w0, vw__span_ld(a, nc)),
                                                _mm_mul_ps(w1, vw__span_ld(a + nc, nc))),
                                     _mm_mul_ps(w2, vw__span_ld(b, nc))),
                          _mm_mul_ps(w3, vw__span_ld(b + nc, nc)));
    __m128 c = vw__span_ld(d, nc);
    __m128 t = _mm_sub_ps(one, nc == 4 ? _mm_shuffle_ps(c, c, 0xff) : _mm_shuffle_ps(c, c, 0x55));
    c = _mm_add_ps(c, _mm_mul_ps(t, v));
    if (nc == 4)
        _mm_store_ps(d, c);
    else
        _mm_storel_pi((__m64 *)(void *)d, c);
}
#endif

#endif

/* ---- the kernel template ----
 * Defined when SPAN_NAME is: one span function named SPAN_NAME for NC
 * floats per pixel (2 or 4) over vectors of SPAN_VW floats (SPAN_VW / NC
 * pixels per group), with the vector operations below given as macros.
 * The pixels of a group are independent, so clearing the live bits of
 * those that turned opaque after the group is what the pixel-by-pixel
 * loop does.  Stretches shorter than a group go
 * one pixel at a time through vw__span_one, with
 * SPAN_LO(x) the 128-bit vector of x's lowest four lanes.  SPAN_MASK(c, e)
 * is the lane mask of c >= e, SPAN_ALPHA_LANES its bits of the pixels'
 * opacities and SPAN_OPAQUE(m) those bits packed (bit k: pixel k).
 *
 * With SPAN_MASKED defined, a group starts at every live pixel and takes
 * the next SPAN_P pixels whatever their bits: those already opaque keep
 * their value (SPAN_BLEND(c, n, lm) picks n in the lanes of lm,
 * SPAN_LANES(bits, SPAN_SEL) the lanes of the live pixels in `bits`,
 * SPAN_MASKM(n, e, lm) SPAN_MASK within lm).  No choice between a group
 * and a single pixel and no end of a live stretch to mispredict, for a
 * blend per group: it pays where groups are four pixels (AVX2 gray), not
 * two (RGB, SSE2 gray), where most groups are whole anyway. */
#ifdef SPAN_NAME
#define SPAN_P (SPAN_VW / SPAN_NC)
static void SPAN_NAME(float *px, uint64_t *live, const float *A, const float *B, int32_t p,
                      int32_t q, int32_t iu, const float w[4], float early)
{
    const SPAN_V w0 = SPAN_SET1(w[0]), w1 = SPAN_SET1(w[1]), w2 = SPAN_SET1(w[2]),
                 w3 = SPAN_SET1(w[3]), one = SPAN_SET1(1.0f), e = SPAN_SET1(early);
    const uint64_t all = (UINT64_C(1) << SPAN_P) - 1;
#ifdef SPAN_MASKED
    const SPAN_VI sel = SPAN_SEL;
    int32_t u = p;
    for (;;) {
        u = vw__live_from(live, u);
        if (u + SPAN_P > q)
            break;
        const unsigned sh = (unsigned)u & 63;
        const float *a = A + (size_t)(u - iu) * SPAN_NC, *b = B + (size_t)(u - iu) * SPAN_NC;
        float *d = px + (size_t)u * SPAN_NC;
        if (sh > 64 - SPAN_P) {
            /* a group would cross into the next word: one pixel, until
             * the groups start at its first bit */
            vw__span_one(d, a, b, SPAN_LO(w0), SPAN_LO(w1), SPAN_LO(w2), SPAN_LO(w3),
                         SPAN_LO(one), SPAN_NC);
            vw__live_clear(live, u, d[SPAN_NC - 1] >= early);
            u++;
            continue;
        }
        SPAN_V v = SPAN_ADD(SPAN_ADD(SPAN_ADD(SPAN_MUL(w0, SPAN_LOAD(a)),
                                              SPAN_MUL(w1, SPAN_LOAD(a + SPAN_NC))),
                                     SPAN_MUL(w2, SPAN_LOAD(b))),
                            SPAN_MUL(w3, SPAN_LOAD(b + SPAN_NC)));
        SPAN_V c = SPAN_LOAD(d);
        const SPAN_V lm = SPAN_LANES((unsigned)(live[u >> 6] >> sh & all), sel);
        c = SPAN_BLEND(c, SPAN_ADD(c, SPAN_MUL(SPAN_SUB(one, SPAN_ALPHA(c)), v)), lm);
        SPAN_STORE(d, c);
        unsigned mk = SPAN_MASKM(c, e, lm);
        if (mk & SPAN_ALPHA_LANES)
            live[u >> 6] &= ~((uint64_t)SPAN_OPAQUE(mk) << sh);
        u += SPAN_P;
    }
    /* the last one to SPAN_P - 1 pixels */
    for (; u < q; u++)
        if (vw__live_bit(live, u)) {
            const float *a = A + (size_t)(u - iu) * SPAN_NC, *b = B + (size_t)(u - iu) * SPAN_NC;
            float *d = px + (size_t)u * SPAN_NC;
            vw__span_one(d, a, b, SPAN_LO(w0), SPAN_LO(w1), SPAN_LO(w2), SPAN_LO(w3),
                         SPAN_LO(one), SPAN_NC);
            vw__live_clear(live, u, d[SPAN_NC - 1] >= early);
        }
#else
    int32_t u = p;
    while (u < q) {
        u = vw__live_from(live, u);
        if (u >= q)
            break;
        /* a stretch of live pixels, by pointers */
        const float *a = A + (size_t)(u - iu) * SPAN_NC, *b = B + (size_t)(u - iu) * SPAN_NC;
        float *d = px + (size_t)u * SPAN_NC;
        do {
            /* the group's live bits, from u's word: a group that crosses
             * into the next word reads zeros there and goes pixel by pixel */
            const uint64_t bits = live[u >> 6] >> (u & 63);
            if (u + SPAN_P <= q && (bits & all) == all) {
                SPAN_V v = SPAN_ADD(SPAN_ADD(SPAN_ADD(SPAN_MUL(w0, SPAN_LOAD(a)),
                                                      SPAN_MUL(w1, SPAN_LOAD(a + SPAN_NC))),
                                             SPAN_MUL(w2, SPAN_LOAD(b))),
                                    SPAN_MUL(w3, SPAN_LOAD(b + SPAN_NC)));
                SPAN_V c = SPAN_LOAD(d);
                c = SPAN_ADD(c, SPAN_MUL(SPAN_SUB(one, SPAN_ALPHA(c)), v));
                SPAN_STORE(d, c);
                /* the compare's lane mask tested as it is, packed only
                 * when a pixel turned opaque: rare, and the packing
                 * costs a few shifts per group */
                unsigned mk = SPAN_MASK(c, e);
                if (mk & SPAN_ALPHA_LANES) /* bit k: pixel k's opacity reached `early` */
                    live[u >> 6] &= ~((uint64_t)SPAN_OPAQUE(mk) << (u & 63));
                u += SPAN_P, a += SPAN_VW, b += SPAN_VW, d += SPAN_VW;
            } else {
                vw__span_one(d, a, b, SPAN_LO(w0), SPAN_LO(w1), SPAN_LO(w2), SPAN_LO(w3),
                             SPAN_LO(one), SPAN_NC);
                vw__live_clear(live, u, d[SPAN_NC - 1] >= early);
                u++, a += SPAN_NC, b += SPAN_NC, d += SPAN_NC;
            }
        } while (u < q && vw__live_bit(live, u));
    }
#endif
}
#undef SPAN_P
#endif

/* ---- the supersampled span template ----
 * Defined when SS_NAME is: vw__span_ss_fn's work for SS_NC floats per
 * pixel, named SS_NAME (without the nc argument).  Every pixel is the
 * scalar loop's operations in its order (vw__span_one with its phase's
 * weights), so any grouping gives the same bits.  With ssi = 2 the
 * phases alternate and pixels 2k + 1 (phase 1) and 2k + 2 (phase 0)
 * read the same two voxels: a group of SS_P live pixels starting at
 * phase 1 is SS_P / 2 such pairs.  SS_GROUP(d, a, b, gw, one, e)
 * composites one, with the weight vectors (at most 8) SS_WEIGHTS(gw, wt)
 * set, and returns the lane mask of c >= e (SS_ALPHA_LANES its
 * opacities' bits, SS_OPAQUE(m) those packed: bit k pixel k).  Live bits
 * as in the span template.  The SS_ parameters are undefined after it,
 * the vector ones (SS_V, SS_SET1) kept. */
#ifdef SS_NAME
static void SS_NAME(float *px, uint64_t *live, const float *A, const float *B, int32_t p,
                    int32_t q, int32_t iu, int32_t ssi, const float (*wt)[4], float early)
{
    __m128 w[VW_SUPERSAMPLE_MAX][4];
    for (int h = 0; h < ssi; h++)
        for (int j = 0; j < 4; j++)
            w[h][j] = _mm_set1_ps(wt[h][j]);
    const __m128 one = _mm_set1_ps(1.0f);
    SS_V gw[8];
    SS_WEIGHTS(gw, wt);
    const SS_V gone = SS_SET1(1.0f), ge = SS_SET1(early);
    const uint64_t all = (UINT64_C(1) << SS_P) - 1;
    int32_t u = p;
    while (u < q) {
        u = vw__live_from(live, u);
        if (u >= q)
            break;
        int32_t m = u - iu, mq = m / ssi, ph = m - mq * ssi;
        /* voxel i0 at i0 + 1; it moves on after each phase 0 */
        size_t bi = (size_t)(ph == 0 ? mq : mq + 1) * SS_NC;
        const float *a = A + bi, *b = B + bi;
        float *d = px + (size_t)u * SS_NC;
        do {
            if (ssi == 2 && ph == 1) {
                /* groups while they are whole and live (a group crossing
                 * into the next word reads zeros there and goes pixel by
                 * pixel); phase 1 again after each */
                while (u + SS_P <= q && (live[u >> 6] >> (u & 63) & all) == all) {
                    unsigned mk = SS_GROUP(d, a, b, gw, gone, ge);
                    if (mk & SS_ALPHA_LANES)
                        live[u >> 6] &= ~((uint64_t)SS_OPAQUE(mk) << (u & 63));
                    u += SS_P, d += SS_P * SS_NC;
                    a += SS_P / 2 * SS_NC, b += SS_P / 2 * SS_NC;
                }
                if (u >= q || !vw__live_bit(live, u))
                    break;
            }
            vw__span_one(d, a, b, w[ph][0], w[ph][1], w[ph][2], w[ph][3], one, SS_NC);
            vw__live_clear(live, u, d[SS_NC - 1] >= early);
            if (ph == 0)
                a += SS_NC, b += SS_NC;
            ph = ph + 1 == ssi ? 0 : ph + 1;
            u++, d += SS_NC;
        } while (u < q && vw__live_bit(live, u));
    }
}
#undef SS_NAME
#undef SS_NC
#undef SS_P
#undef SS_WEIGHTS
#undef SS_GROUP
#undef SS_ALPHA_LANES
#undef SS_OPAQUE
#endif
