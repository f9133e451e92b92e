/* composite_persp_avx2.c - the perspective compositor (composite_persp.c)
 * compiled again with -mavx2 (Makefile: no FMA, no contraction, so the
 * same bits as the baseline): the same source, with three-operand VEX
 * instructions in place of SSE2's register copies.  vw__pcomposite runs
 * its band function where the CPU has AVX2; elsewhere this file compiles
 * to a stub and the baseline runs. */
#if defined(__AVX2__) && !defined(VW_NO_SIMD)
#define VW_PERSP_AVX2_BUILD 1
#include "composite_persp.c"
#else
#include "persp.h"

vw__pband_fn vw__pband_avx2(void)
{
    return NULL;
}
#endif
