/* lit_codes.h - the kernel of the camera mode's shading table
 * (vw__lit_build in render_common.c), shared by its SSE2 build and by
 * composite_avx2.c, which compiles it for 256-bit vectors and is chosen at
 * run time with the compositor's kernels.  Each lane does the same IEEE
 * single operations in the same order whatever the width, so every
 * instruction set builds the same table.
 *
 * Included once without LIT_NAME for the job it reads, then once per
 * kernel with LIT_NAME and the LIT_* vector macros defined. */
#ifndef VW_LIT_CODES_H
#define VW_LIT_CODES_H

#include "render_common.h"

#include <stddef.h>

typedef struct vw__lit_job vw__lit_job;
/* Codes [q, end) of the table, LIT_VW at a time while that many remain;
 * returns the first code not done (the caller finishes in plain C). */
typedef size_t (*vw__lit_fn)(const vw__lit_job *J, size_t q, size_t end);

struct vw__lit_job {
    vw__lit_fn kernel;   /* the vector kernel for this CPU, or NULL */
    vw__lit *L;
    const vw__lit_cache *dirs;
    const float *spec;   /* x^n for x = t / VW__SPEC_TAB, t = 0..VW__SPEC_TAB */
    int nl, nch, two;
    float v[3];
    float l[VW_MAX_LIGHTS][3], h[VW_MAX_LIGHTS][3];
    float kd[3][VW_MAX_LIGHTS], ks[3][VW_MAX_LIGHTS]; /* k * intensity * light color */
    float add[3], mul;   /* entry = add + mul * T: (k_a, 1 / k1) or (0, 1) */
};

#endif

#ifdef LIT_NAME
/* LIT_VW codes at a time from q; nch (1 or 3) a constant in each caller,
 * so that the sums stay in registers. */
static inline __attribute__((always_inline)) size_t LIT_NAME(const vw__lit_job *J, size_t q,
                                                             size_t end, const int nch)
{
    const int nl = J->nl;
    const float *spec = J->spec, *dirs = J->dirs->d;
    float *tab = J->L->tab;
    const LIT_V zero = LIT_SET1(0.0f), one = LIT_SET1(1.0f), half = LIT_SET1(0.5f);
    const LIT_V sn = LIT_SET1((float)VW__SPEC_TAB);
    const LIT_V vx = LIT_SET1(J->v[0]), vy = LIT_SET1(J->v[1]), vz = LIT_SET1(J->v[2]);
    const LIT_V two = J->two ? LIT_SET1(-0.0f) : zero, mul = LIT_SET1(J->mul);
    for (; q + LIT_VW <= end; q += LIT_VW) {
        LIT_V x = LIT_LOAD(dirs + q), y = LIT_LOAD(dirs + VW__NCODES + q),
              z = LIT_LOAD(dirs + 2 * VW__NCODES + q);
        LIT_V nv = LIT_ADD(LIT_ADD(LIT_MUL(x, vx), LIT_MUL(y, vy)), LIT_MUL(z, vz));
        LIT_V flip = LIT_AND(LIT_LT(nv, zero), two);
        x = LIT_XOR(x, flip);
        y = LIT_XOR(y, flip);
        z = LIT_XOR(z, flip);
        LIT_V acc[3] = { zero, zero, zero };
        for (int k = 0; k < nl; k++) {
            LIT_V nL = LIT_ADD(LIT_ADD(LIT_MUL(x, LIT_SET1(J->l[k][0])),
                                       LIT_MUL(y, LIT_SET1(J->l[k][1]))),
                               LIT_MUL(z, LIT_SET1(J->l[k][2])));
            LIT_V lit = LIT_GT(nL, zero);
            if (!LIT_ANY(lit))
                continue;
            LIT_V nh = LIT_ADD(LIT_ADD(LIT_MUL(x, LIT_SET1(J->h[k][0])),
                                       LIT_MUL(y, LIT_SET1(J->h[k][1]))),
                               LIT_MUL(z, LIT_SET1(J->h[k][2])));
            LIT_V sp = LIT_AND(LIT_AND(lit, LIT_GT(nh, zero)),
                               LIT_SPEC(spec, LIT_ADD(LIT_MUL(LIT_MIN(LIT_MAX(nh, zero), one), sn),
                                                      half)));
            LIT_V diff = LIT_AND(lit, nL);
            for (int c = 0; c < nch; c++)
                acc[c] = LIT_ADD(acc[c], LIT_ADD(LIT_MUL(LIT_SET1(J->kd[c][k]), diff),
                                                 LIT_MUL(LIT_SET1(J->ks[c][k]), sp)));
        }
        for (int c = 0; c < nch; c++)
            acc[c] = LIT_ADD(LIT_SET1(J->add[c]), LIT_MUL(mul, acc[c]));
        if (nch == 1)
            LIT_STORE(tab + q, acc[0]);
        else
            LIT_STORE_RGB(tab + 4 * q, acc[0], acc[1], acc[2]);
    }
    return q;
}
#endif
