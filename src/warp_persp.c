/* warp_persp.c - the projective warp of a perspective view: each image
 * pixel center (x + 0.5, y + 0.5) is taken back through the inverse of
 * the factorization's homography to intermediate point (u, v) = (u' / w',
 * v' / w') and resampled bilinearly from the fixed-point intermediate
 * image (vw__fiximg, background composited, as the orthographic warp
 * reads it).  A pixel whose ray misses the written box, or meets the
 * reference plane behind the eye (w' <= 0), is the background.  A
 * transparent background (fx->alpha) resamples every lane, C and A, and
 * ends each pixel as every warp does, vw__fix_unpremultiply; its
 * background pixels are 0 (alpha 0). */
#include "camera.h"
#include "persp.h"

#include <math.h>
#include <string.h>

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#define VW_SSE2 1
#endif

#define FIX_SCALE (255.0 * 128.0) /* vw__fiximg's samples: value * 255 * 128 */

typedef struct pwarp_job {
    vw_image *out;
    const vw__fiximg *fx;
    double inv[3][3]; /* image (x, y, 1) -> intermediate (u', v', w') */
    uint8_t bg8[4]; /* all 0 with a transparent background */
} pwarp_job;

static inline uint8_t to8(double s)
{
    int v = (int)(s / 128.0 + 0.5);
    return v < 0 ? 0 : v > 255 ? 255 : (uint8_t)v;
}

/* Narrows [*x0, *x1) to the x with a + b x >= 0 (strictly: > 0). */
static void half_line(double a, double b, int strict, double *x0, double *x1)
{
    if (b == 0) {
        if (strict ? !(a > 0) : !(a >= 0))
            *x1 = *x0;
        return;
    }
    double r = -a / b;
    if (b > 0)
        *x0 = fmax(*x0, r);
    else
        *x1 = fmin(*x1, r);
}

/* Pixels [x0, x1) of an output row of ncol channels: the background. */
static void fill_bg(uint8_t *row, long x0, long x1, int ncol, const uint8_t bg[4])
{
    if (x0 >= x1)
        return;
    int same = 1;
    for (int c = 1; c < ncol; c++)
        same &= bg[c] == bg[0];
    if (same) {
        memset(row + (size_t)x0 * ncol, bg[0], (size_t)(x1 - x0) * ncol);
        return;
    }
    for (long x = x0; x < x1; x++)
        memcpy(row + (size_t)x * ncol, bg, (size_t)ncol);
}

#ifdef VW_SSE2
/* floor of each lane (|x| < 2^31) */
static inline __m128d floor2(__m128d x)
{
    __m128d t = _mm_cvtepi32_pd(_mm_cvttpd_epi32(x));
    return _mm_sub_pd(t, _mm_and_pd(_mm_cmpgt_pd(t, x), _mm_set1_pd(1.0)));
}

/* The pixels of a row's footprint [x0, x1) with an opaque background
 * (ncol channels of L lanes: 1 of 1 or 3 of 4), two at a time, with the
 * operations of the per-pixel loop in warp_rows in each lane (the same
 * bits); returns the first pixel left to it. */
static inline __attribute__((always_inline)) long
pixel_pairs(const vw__fiximg *fx, uint8_t *o, long x0, long x1, double au, double bu, double av,
            double bv, double aw, double bw, int L, int ncol)
{
    const __m128d one = _mm_set1_pd(1.0), zero = _mm_setzero_pd(), half = _mm_set1_pd(0.5);
    const __m128d AU = _mm_set1_pd(au), BU = _mm_set1_pd(bu), AV = _mm_set1_pd(av),
                  BV = _mm_set1_pd(bv), AW = _mm_set1_pd(aw), BW = _mm_set1_pd(bw);
    const __m128d ULO = _mm_set1_pd(fx->u0 - 1), UHI = _mm_set1_pd(fx->u1 - 1.0),
                  VLO = _mm_set1_pd(fx->v0 - 1), VHI = _mm_set1_pd(fx->v1 - 1.0),
                  S = _mm_set1_pd(1 / 128.0);
    const size_t fs = fx->fstride;
    long x = x0;
    for (; x + 2 <= x1; x += 2, o += 2 * ncol) {
        __m128d xc = _mm_add_pd(_mm_cvtepi32_pd(_mm_setr_epi32((int)x, (int)x + 1, 0, 0)), half);
        __m128d w = _mm_div_pd(one, _mm_add_pd(AW, _mm_mul_pd(BW, xc)));
        __m128d u = _mm_mul_pd(_mm_add_pd(AU, _mm_mul_pd(BU, xc)), w);
        __m128d v = _mm_mul_pd(_mm_add_pd(AV, _mm_mul_pd(BV, xc)), w);
        __m128d fu = _mm_min_pd(_mm_max_pd(floor2(u), ULO), UHI);
        __m128d fv = _mm_min_pd(_mm_max_pd(floor2(v), VLO), VHI);
        __m128d wu = _mm_min_pd(_mm_max_pd(_mm_sub_pd(u, fu), zero), one);
        __m128d wv = _mm_min_pd(_mm_max_pd(_mm_sub_pd(v, fv), zero), one);
        __m128i iu = _mm_cvttpd_epi32(fu), iv = _mm_cvttpd_epi32(fv);
        long u0 = _mm_cvtsi128_si32(iu), u1 = _mm_cvtsi128_si32(_mm_srli_si128(iu, 4));
        long v0 = _mm_cvtsi128_si32(iv), v1 = _mm_cvtsi128_si32(_mm_srli_si128(iv, 4));
        const int16_t *p = fx->fix + (size_t)(v0 + VW__PAD) * fs + (size_t)(u0 + VW__PAD) * L;
        const int16_t *r = fx->fix + (size_t)(v1 + VW__PAD) * fs + (size_t)(u1 + VW__PAD) * L;
        __m128d mu = _mm_sub_pd(one, wu), mv = _mm_sub_pd(one, wv);
        for (int c = 0; c < ncol; c++) {
            __m128d P0 = _mm_setr_pd(p[c], r[c]), P1 = _mm_setr_pd(p[L + c], r[L + c]);
            __m128d Q0 = _mm_setr_pd(p[fs + c], r[fs + c]),
                    Q1 = _mm_setr_pd(p[fs + L + c], r[fs + L + c]);
            __m128d t = _mm_add_pd(_mm_mul_pd(mu, P0), _mm_mul_pd(wu, P1));
            __m128d b = _mm_add_pd(_mm_mul_pd(mu, Q0), _mm_mul_pd(wu, Q1));
            __m128d sum = _mm_add_pd(_mm_mul_pd(mv, t), _mm_mul_pd(wv, b));
            /* to8: (int)(s / 128 + 0.5) clamped to 0..255 */
            __m128i q = _mm_cvttpd_epi32(_mm_add_pd(_mm_mul_pd(sum, S), half));
            q = _mm_packus_epi16(_mm_packs_epi32(q, q), q);
            uint32_t two = (uint32_t)_mm_cvtsi128_si32(q);
            o[c] = (uint8_t)two;
            o[ncol + c] = (uint8_t)(two >> 8);
        }
    }
    return x;
}
#endif

static void warp_rows(void *varg, size_t begin, size_t end, int worker)
{
    (void)worker;
    const pwarp_job *j = varg;
    const vw__fiximg *fx = j->fx;
    const int L = fx->lanes, width = j->out->width;
    const int ncol = fx->alpha ? L : L == 4 ? 3 : 1; /* output channels */
    const double(*I)[3] = j->inv;
    for (size_t y = begin; y < end; y++) {
        uint8_t *row = (uint8_t *)j->out->data + y * j->out->stride;
        double yc = (double)y + 0.5;
        /* (u', v', w') = (a + b xc) per component, xc = x + 0.5: the pixels
         * whose footprint touches the written box, w' > 0, u in
         * [u0 - 1, u1), v in [v0 - 1, v1), are the x of one interval,
         * each bound a linear inequality in xc (times w' > 0) */
        double au = I[0][1] * yc + I[0][2], av = I[1][1] * yc + I[1][2],
               aw = I[2][1] * yc + I[2][2];
        double bu = I[0][0], bv = I[1][0], bw = I[2][0];
        double lo = 0, hi = width; /* in xc (all centers lie in [0, width)), then x */
        double ulo = fx->u0 - 1, uhi = fx->u1, vlo = fx->v0 - 1, vhi = fx->v1;
        half_line(aw, bw, 1, &lo, &hi);
        half_line(au - ulo * aw, bu - ulo * bw, 0, &lo, &hi);
        half_line(uhi * aw - au, uhi * bw - bu, 1, &lo, &hi);
        half_line(av - vlo * aw, bv - vlo * bw, 0, &lo, &hi);
        half_line(vhi * aw - av, vhi * bw - bv, 1, &lo, &hi);
        long x0 = 0, x1 = 0;
        if (lo < hi) {
            x0 = (long)vw__ceil(lo - 0.5);
            x1 = (long)vw__ceil(hi - 0.5);
            x0 = x0 < 0 ? 0 : x0 > width ? width : x0;
            x1 = x1 < x0 ? x0 : x1 > width ? width : x1;
        }
        /* the background outside [x0, x1), by whole stretches */
        fill_bg(row, 0, x0, ncol, j->bg8);
        fill_bg(row, x1, width, ncol, j->bg8);
        uint8_t *o = row + (size_t)x0 * ncol;
        long x = x0;
#ifdef VW_SSE2
        if (!fx->alpha && L == 1)
            x = pixel_pairs(fx, o, x0, x1, au, bu, av, bv, aw, bw, 1, 1);
        else if (!fx->alpha)
            x = pixel_pairs(fx, o, x0, x1, au, bu, av, bv, aw, bw, 4, 3);
        o = row + (size_t)x * ncol;
#endif
        for (; x < x1; x++, o += ncol) {
            double xc = x + 0.5, w = 1 / (aw + bw * xc);
            double u = (au + bu * xc) * w, v = (av + bv * xc) * w;
            /* the bounds hold up to rounding: clamp the footprint */
            double fu = vw__floor(u), fv = vw__floor(v);
            fu = fu < ulo ? ulo : fu > uhi - 1 ? uhi - 1 : fu;
            fv = fv < vlo ? vlo : fv > vhi - 1 ? vhi - 1 : fv;
            double wu = u - fu, wv = v - fv;
            wu = wu < 0 ? 0 : wu > 1 ? 1 : wu;
            wv = wv < 0 ? 0 : wv > 1 ? 1 : wv;
            const int16_t *p = fx->fix + (size_t)((long)fv + VW__PAD) * fx->fstride +
                               (size_t)((long)fu + VW__PAD) * L;
            const int16_t *q = p + fx->fstride;
            if (fx->alpha) {
                int32_t sum[4];
                for (int c = 0; c < L; c++)
                    sum[c] = (int32_t)lrint((1 - wv) * ((1 - wu) * p[c] + wu * p[L + c]) +
                                            wv * ((1 - wu) * q[c] + wu * q[L + c]));
                vw__fix_unpremultiply(sum, L, o);
                continue;
            }
            for (int c = 0; c < ncol; c++)
                o[c] = to8((1 - wv) * ((1 - wu) * p[c] + wu * p[L + c]) +
                           wv * ((1 - wu) * q[c] + wu * q[L + c]));
        }
    }
}

int vw__warp_persp(vw_ctx *ctx, vw_image *out, vw__fiximg *fx, const vw__pfactor *f,
                   int threads)
{
    pwarp_job j = { .out = out, .fx = fx };
    double det = vw__invert3x3(j.inv, f->H);
    if (!(fabs(det) > 0) || !isfinite(det))
        return vw__err(ctx, VW_ERR_ARG, "warping: the view's homography is singular");
    for (int c = 0; c < 3 && !fx->alpha; c++) {
        /* the background as the border pixels hold it */
        double b = fx->bg[c] < 0 ? 0 : fx->bg[c] > 1 ? 1 : fx->bg[c];
        j.bg8[c] = to8((double)(int16_t)(b * FIX_SCALE + 0.5));
    }
    for (long p = 0; p < VW__PAD; p++) {
        vw__resolve_row(fx, NULL, 0, -1 - p, 0, 0);
        vw__resolve_row(fx, NULL, 0, fx->H + p, 0, 0);
    }
    return vw__parallel_for(ctx, threads, (size_t)out->height, 8, warp_rows, &j);
}
