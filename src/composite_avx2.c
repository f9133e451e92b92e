/* composite_avx2.c - the compositor's span kernels for AVX2
 * (composite_span.h): two RGB or four gray pixels per 256-bit vector.
 * Built with -mavx2 (and without FMA or contraction: the same operations
 * in the same order as the baseline, so the same bits); composite.c calls
 * them only on a CPU that has AVX2. */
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
#define SPAN_OPAQUE(c, e) opaque_rgb(SPAN_MASK(c, e))
#define SPAN_ALL_LIVE(nx, u) ((nx)[1] == (u) + 1)
static inline unsigned opaque_rgb(unsigned m)
{
    return (m >> 3 & 1) | (m >> 6 & 2); /* lanes 3 and 7 */
}
#include "composite_span.h"
#undef SPAN_NAME
#undef SPAN_NC
#undef SPAN_ALPHA
#undef SPAN_OPAQUE
#undef SPAN_ALL_LIVE

#define SPAN_NAME span_gray_avx2
#define SPAN_NC 2
#define SPAN_ALPHA(c) _mm256_shuffle_ps(c, c, 0xf5)
#define SPAN_OPAQUE(c, e) opaque_gray(SPAN_MASK(c, e))
#define SPAN_ALL_LIVE(nx, u) all_live4(nx, u)
/* nx[k] == u + k for k < 4, in one compare */
static inline int all_live4(const int32_t *nx, int32_t u)
{
    __m128i x = _mm_loadu_si128((const __m128i *)(const void *)nx);
    __m128i y = _mm_add_epi32(_mm_set1_epi32(u), _mm_setr_epi32(0, 1, 2, 3));
    return _mm_movemask_epi8(_mm_cmpeq_epi32(x, y)) == 0xffff;
}
static inline unsigned opaque_gray(unsigned m)
{
    return (m >> 1 & 1) | (m >> 2 & 2) | (m >> 3 & 4) | (m >> 4 & 8); /* lanes 1, 3, 5, 7 */
}
#include "composite_span.h"

static const vw__span_kernels avx2 = { "avx2", span_rgb_avx2, span_gray_avx2 };

const vw__span_kernels *vw__span_avx2(void)
{
    return &avx2;
}
#else
const vw__span_kernels *vw__span_avx2(void)
{
    return NULL;
}
#endif
