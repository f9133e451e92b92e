/* composite_avx2.c - the compositor's span kernels for AVX2
 * (composite_span.h): two RGB or four gray pixels per 256-bit vector; the
 * camera mode's shading-table kernel (lit_codes.h), eight codes each; and
 * the compositor (composite.c) compiled again around the span kernels, its
 * decoder and band loop with three-operand VEX instructions in place of
 * SSE2's register copies.  Built with -mavx2 (and without FMA or
 * contraction: the same operations in the same order as the baseline, so
 * the same bits); composite.c runs them only on a CPU that has AVX2. */
#include "composite_span.h"

#include <stddef.h>

#if defined(__AVX2__) && !defined(VW_NO_SIMD)
#include <immintrin.h>

#define SPAN_V __m256
#define SPAN_VW 8
#define SPAN_SET1 _mm256_set1_ps
#define SPAN_ADD _mm256_add_ps
#define SPAN_MUL _mm256_mul_ps
#define SPAN_SUB _mm256_sub_ps
#define SPAN_LOAD _mm256_loadu_ps
#define SPAN_STORE _mm256_storeu_ps
#define SPAN_LO _mm256_castps256_ps128
#define SPAN_MASK(c, e) ((unsigned)_mm256_movemask_ps(_mm256_cmp_ps(c, e, _CMP_GE_OQ)))

#define SPAN_NAME span_rgb_avx2
#define SPAN_NC 4
#define SPAN_ALPHA(c) _mm256_shuffle_ps(c, c, 0xff)
#define SPAN_ALPHA_LANES 0x88u
#define SPAN_OPAQUE(m) vw__opaque_rgb2(m) /* lanes 3 and 7 */
#include "composite_span.h"
#undef SPAN_NAME
#undef SPAN_NC
#undef SPAN_ALPHA
#undef SPAN_OPAQUE
#undef SPAN_ALPHA_LANES

#define SPAN_NAME span_gray_avx2
#define SPAN_NC 2
#define SPAN_MASKED 1
#define SPAN_VI __m256i
#define SPAN_SEL _mm256_setr_epi32(1, 1, 2, 2, 4, 4, 8, 8) /* pixel k: lanes 2k, 2k + 1 */
#define SPAN_LANES(bits, sel)                                                                \
    _mm256_castsi256_ps(                                                                     \
        _mm256_cmpeq_epi32(_mm256_and_si256(_mm256_set1_epi32((int)(bits)), sel), sel))
#define SPAN_BLEND(c, n, lm) _mm256_blendv_ps(c, n, lm)
#define SPAN_MASKM(c, e, lm)                                                                 \
    ((unsigned)_mm256_movemask_ps(_mm256_and_ps(_mm256_cmp_ps(c, e, _CMP_GE_OQ), lm)))
#define SPAN_ALPHA(c) _mm256_shuffle_ps(c, c, 0xf5)
#define SPAN_ALPHA_LANES 0xaau
#define SPAN_OPAQUE(m) opaque_gray(m)
static inline unsigned opaque_gray(unsigned m)
{
    return (m >> 1 & 1) | (m >> 2 & 2) | (m >> 3 & 4) | (m >> 4 & 8); /* lanes 1, 3, 5, 7 */
}
#include "composite_span.h"
#undef SPAN_NAME
#undef SPAN_MASKED
#undef SPAN_VI
#undef SPAN_SEL
#undef SPAN_LANES
#undef SPAN_BLEND
#undef SPAN_MASKM

/* Supersampled spans (ssi = 2): RGB two pixels (phases 1 and 0 of one
 * voxel pair) per vector, both halves from the same 128-bit broadcasts;
 * gray four (two voxel pairs).  Lanes of phase 1 then phase 0. */
#define SS_V __m256
#define SS_SET1 _mm256_set1_ps
static inline __m256 ss_blend(const __m256 *w, __m256 a0, __m256 a1, __m256 b0, __m256 b1)
{
    return _mm256_add_ps(
        _mm256_add_ps(_mm256_add_ps(_mm256_mul_ps(w[0], a0), _mm256_mul_ps(w[1], a1)),
                      _mm256_mul_ps(w[2], b0)),
        _mm256_mul_ps(w[3], b1));
}

/* c += (1 - al) v, stored at d; the lane mask of c >= e */
static inline unsigned ss_over(float *d, __m256 c, __m256 al, __m256 v, __m256 one, __m256 e)
{
    c = _mm256_add_ps(c, _mm256_mul_ps(_mm256_sub_ps(one, al), v));
    _mm256_storeu_ps(d, c);
    return (unsigned)_mm256_movemask_ps(_mm256_cmp_ps(c, e, _CMP_GE_OQ));
}

static inline void ss_weights_rgb(__m256 *gw, const float (*wt)[4])
{
    for (int j = 0; j < 4; j++)
        gw[j] = _mm256_setr_ps(wt[1][j], wt[1][j], wt[1][j], wt[1][j], wt[0][j], wt[0][j],
                               wt[0][j], wt[0][j]);
}

static inline unsigned ss_group_rgb(float *d, const float *a, const float *b, const __m256 *gw,
                                    __m256 one, __m256 e)
{
    const __m128 *va = (const __m128 *)(const void *)a, *vb = (const __m128 *)(const void *)b;
    __m256 v = ss_blend(gw, _mm256_broadcast_ps(va), _mm256_broadcast_ps(va + 1),
                        _mm256_broadcast_ps(vb), _mm256_broadcast_ps(vb + 1));
    __m256 c = _mm256_loadu_ps(d);
    return ss_over(d, c, _mm256_shuffle_ps(c, c, 0xff), v, one, e);
}

#define SS_NAME ss_rgb_avx2
#define SS_NC 4
#define SS_P 2
#define SS_WEIGHTS ss_weights_rgb
#define SS_GROUP ss_group_rgb
#define SS_ALPHA_LANES 0x88u
#define SS_OPAQUE(m) vw__opaque_rgb2(m)
#include "composite_span.h"

static inline void ss_weights_gray(__m256 *gw, const float (*wt)[4])
{
    for (int j = 0; j < 4; j++)
        gw[j] = _mm256_setr_ps(wt[1][j], wt[1][j], wt[0][j], wt[0][j], wt[1][j], wt[1][j],
                               wt[0][j], wt[0][j]);
}

/* voxels (v0, v1) at p as (v0, v0, v1, v1) */
static inline __m256 ss_pair2(const float *p)
{
    __m256d x = _mm256_castpd128_pd256(_mm_castps_pd(_mm_loadu_ps(p)));
    return _mm256_castpd_ps(_mm256_permute4x64_pd(x, 0x50));
}

static inline unsigned ss_group_gray(float *d, const float *a, const float *b, const __m256 *gw,
                                     __m256 one, __m256 e)
{
    __m256 v = ss_blend(gw, ss_pair2(a), ss_pair2(a + 2), ss_pair2(b), ss_pair2(b + 2));
    __m256 c = _mm256_loadu_ps(d);
    return ss_over(d, c, _mm256_shuffle_ps(c, c, 0xf5), v, one, e);
}

#define SS_NAME ss_gray_avx2
#define SS_NC 2
#define SS_P 4
#define SS_WEIGHTS ss_weights_gray
#define SS_GROUP ss_group_gray
#define SS_ALPHA_LANES 0xaau
#define SS_OPAQUE(m) opaque_gray(m)
#include "composite_span.h"
#undef SS_V
#undef SS_SET1

VW__SPAN_SS_BOTH(ss_avx2, ss_rgb_avx2, ss_gray_avx2)

#define LIT_V __m256
#define LIT_VW 8
#define LIT_SET1 _mm256_set1_ps
#define LIT_LOAD _mm256_loadu_ps
#define LIT_STORE _mm256_storeu_ps
#define LIT_ADD _mm256_add_ps
#define LIT_MUL _mm256_mul_ps
#define LIT_MIN _mm256_min_ps
#define LIT_MAX _mm256_max_ps
#define LIT_AND _mm256_and_ps
#define LIT_XOR _mm256_xor_ps
#define LIT_LT(a, b) _mm256_cmp_ps(a, b, _CMP_LT_OQ)
#define LIT_GT(a, b) _mm256_cmp_ps(a, b, _CMP_GT_OQ)
#define LIT_ANY _mm256_movemask_ps
#define LIT_SPEC(spec, t) _mm256_i32gather_ps(spec, _mm256_cvttps_epi32(t), 4)
/* (r, g, b, 0) for each of the eight codes: two 4 x 4 transposes */
static inline void lit_store_rgb(float *e, __m256 r, __m256 g, __m256 b)
{
    for (int h = 0; h < 2; h++) {
        __m128 x = h ? _mm256_extractf128_ps(r, 1) : _mm256_castps256_ps128(r);
        __m128 y = h ? _mm256_extractf128_ps(g, 1) : _mm256_castps256_ps128(g);
        __m128 z = h ? _mm256_extractf128_ps(b, 1) : _mm256_castps256_ps128(b);
        __m128 w = _mm_setzero_ps();
        _MM_TRANSPOSE4_PS(x, y, z, w);
        _mm_storeu_ps(e + 16 * h, x);
        _mm_storeu_ps(e + 16 * h + 4, y);
        _mm_storeu_ps(e + 16 * h + 8, z);
        _mm_storeu_ps(e + 16 * h + 12, w);
    }
}
#define LIT_STORE_RGB lit_store_rgb
#define LIT_NAME lit_codes_avx2
#include "lit_codes.h"

static size_t lit_avx2(const vw__lit_job *J, size_t q, size_t end)
{
    return J->nch == 1 ? lit_codes_avx2(J, q, end, 1) : lit_codes_avx2(J, q, end, 3);
}

static const vw__span_kernels avx2 = { "avx2", lit_avx2, ss_avx2, span_rgb_avx2,
                                        span_gray_avx2 };

const vw__span_kernels *vw__span_avx2(void)
{
    return &avx2;
}

#undef SPAN_V
#undef SPAN_VW
#undef SPAN_SET1
#undef SPAN_ADD
#undef SPAN_MUL
#undef SPAN_SUB
#undef SPAN_LOAD
#undef SPAN_STORE
#undef SPAN_LO
#undef SPAN_MASK
#undef SPAN_NAME
#undef SPAN_NC
#undef SPAN_ALPHA
#undef SPAN_ALPHA_LANES
#undef SPAN_OPAQUE

/* The compositor itself built again here, calling these kernels */
#define VW_COMPOSITE_AVX2_BUILD 1
#define SPAN_RGB span_rgb_avx2
#define SPAN_GRAY span_gray_avx2
#define SPAN_SS ss_avx2
#include "composite.c"
#else
const vw__span_kernels *vw__span_avx2(void)
{
    return NULL;
}

const vw__band_fns *vw__band_avx2(void)
{
    return NULL;
}
#endif
