/* warp_persp.c - the projective warp of a perspective view: each image
 * pixel center (x + 0.5, y + 0.5) is taken back through the inverse of
 * the factorization's homography to intermediate point (u, v) = (u' / w',
 * v' / w') and resampled bilinearly from the fixed-point intermediate
 * image (vw__fiximg, background composited, as the orthographic warp
 * reads it) by the orthographic warp's integer filter (warp_fix.h): the
 * position in doubles, two pixels per SSE2 step, its fraction truncated
 * to the filter's weights.  A pixel whose ray misses the written box, or
 * meets the reference plane behind the eye (w' <= 0), is the background.
 * A transparent background (fx->alpha) resamples every lane, C and A, and
 * ends each pixel as every warp does, vw__fix_unpremultiply; its
 * background pixels are 0 (alpha 0). */
#include "camera.h"
#include "persp.h"
#include "warp_fix.h"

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
    int offsets32;  /* every sample's offset in the image fits an int32 */
} pwarp_job;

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

/* Pixel x's footprint from its homogeneous position (u', v', w') = (a +
 * b xc), xc = x + 0.5: the top left sample (iu, iv) and the bilinear
 * weights (fu, fv in 0..WONE, truncated as the affine warp's 32.32
 * positions truncate) of (u, v) = (u' / w', v' / w').  The row's bounds
 * hold up to rounding, so the footprint is clamped into the written box
 * [ulo, uhi) x [vlo, vhi) (ulo = u0 - 1, vlo = v0 - 1). */
typedef struct pspan {
    double au, bu, av, bv, aw, bw;
    double ulo, uhi, vlo, vhi;
} pspan;

static inline void footprint(const pspan *s, long x, long *iu, long *iv, int32_t *fu, int32_t *fv)
{
    double xc = (double)x + 0.5, w = 1 / (s->aw + s->bw * xc);
    double u = (s->au + s->bu * xc) * w, v = (s->av + s->bv * xc) * w;
    double cu = vw__floor(u), cv = vw__floor(v);
    cu = cu < s->ulo ? s->ulo : cu > s->uhi - 1 ? s->uhi - 1 : cu;
    cv = cv < s->vlo ? s->vlo : cv > s->vhi - 1 ? s->vhi - 1 : cv;
    double wu = u - cu, wv = v - cv;
    wu = wu < 0 ? 0 : wu > 1 ? 1 : wu;
    wv = wv < 0 ? 0 : wv > 1 ? 1 : wv;
    *iu = (long)cu;
    *iv = (long)cv;
    *fu = (int32_t)(wu * WONE);
    *fv = (int32_t)(wv * WONE);
}

#ifdef VW_SSE2
/* floor of each lane (|x| < 2^31) */
static inline __m128d floor2(__m128d x)
{
    __m128d t = _mm_cvtepi32_pd(_mm_cvttpd_epi32(x));
    return _mm_sub_pd(t, _mm_and_pd(_mm_cmpgt_pd(t, x), _mm_set1_pd(1.0)));
}

/* footprint() of pixels x and x + 1, each lane the same operations (the
 * same bits), in the low two int32 lanes: the top left sample's offset
 * iv fs + iu L from pixel (0, 0) (exact in double; the caller checks
 * that every offset of the image fits an int32), fu, fv. */
static inline void footprint2(const pspan *s, long x, double fs, double L, __m128i *off,
                              __m128i *fu, __m128i *fv)
{
    const __m128d one = _mm_set1_pd(1.0), zero = _mm_setzero_pd(), W = _mm_set1_pd(WONE);
    __m128d xc = _mm_add_pd(_mm_cvtepi32_pd(_mm_setr_epi32((int)x, (int)x + 1, 0, 0)),
                            _mm_set1_pd(0.5));
    __m128d w = _mm_div_pd(one, _mm_add_pd(_mm_set1_pd(s->aw), _mm_mul_pd(_mm_set1_pd(s->bw), xc)));
    __m128d u = _mm_mul_pd(_mm_add_pd(_mm_set1_pd(s->au), _mm_mul_pd(_mm_set1_pd(s->bu), xc)), w);
    __m128d v = _mm_mul_pd(_mm_add_pd(_mm_set1_pd(s->av), _mm_mul_pd(_mm_set1_pd(s->bv), xc)), w);
    __m128d cu = _mm_min_pd(_mm_max_pd(floor2(u), _mm_set1_pd(s->ulo)), _mm_set1_pd(s->uhi - 1));
    __m128d cv = _mm_min_pd(_mm_max_pd(floor2(v), _mm_set1_pd(s->vlo)), _mm_set1_pd(s->vhi - 1));
    __m128d wu = _mm_min_pd(_mm_max_pd(_mm_sub_pd(u, cu), zero), one);
    __m128d wv = _mm_min_pd(_mm_max_pd(_mm_sub_pd(v, cv), zero), one);
    *off = _mm_cvttpd_epi32(_mm_add_pd(_mm_mul_pd(cv, _mm_set1_pd(fs)), _mm_mul_pd(cu, _mm_set1_pd(L))));
    *fu = _mm_cvttpd_epi32(_mm_mul_pd(wu, W));
    *fv = _mm_cvttpd_epi32(_mm_mul_pd(wv, W));
}

/* The weight pairs (f << 16) | (WONE - f) of int32 lanes f. */
static inline __m128i wpairs(__m128i f)
{
    return _mm_or_si128(_mm_slli_epi32(f, 16), _mm_sub_epi32(_mm_set1_epi32(WONE), f));
}

static inline int lane(__m128i x, int k)
{
    return _mm_cvtsi128_si32(k ? _mm_srli_si128(x, 4) : x);
}

/* The pixels [x0, x1) of an opaque background's row, gray: four a step
 * (two footprint2), vw__fix_gray4; returns the first pixel left. */
static long gray_pixels(const vw__fiximg *fx, const pspan *s, uint8_t *o, long x0, long x1)
{
    const int16_t *fix = fx->fix + (size_t)VW__PAD * fx->fstride + VW__PAD;
    const size_t fs = fx->fstride;
    long x = x0;
    for (; x + 4 <= x1; x += 4, o += 4) {
        __m128i off[2], fu[2], fv[2];
        footprint2(s, x, (double)fs, 1, &off[0], &fu[0], &fv[0]);
        footprint2(s, x + 2, (double)fs, 1, &off[1], &fu[1], &fv[1]);
        int32_t tp[4], bp[4];
        for (int m = 0; m < 4; m++) {
            const int16_t *p = fix + lane(off[m >> 1], m & 1);
            memcpy(&tp[m], p, 4);
            memcpy(&bp[m], p + fs, 4);
        }
        __m128i wh = wpairs(_mm_unpacklo_epi64(fu[0], fu[1]));
        __m128i wv = wpairs(_mm_unpacklo_epi64(fv[0], fv[1]));
        uint32_t px = vw__fix_gray4(_mm_setr_epi32(tp[0], tp[1], tp[2], tp[3]),
                                    _mm_setr_epi32(bp[0], bp[1], bp[2], bp[3]), wh, wv);
        memcpy(o, &px, 4);
    }
    return x;
}

/* The same for RGB (lanes 4, 3 bytes out): two a step, vw__fix_rgb4;
 * each pixel one 4-byte store whose 4th byte the next pixel rewrites,
 * so the step stops before the row's last pixel. */
static long rgb_pixels(const vw__fiximg *fx, const pspan *s, uint8_t *o, long x0, long x1)
{
    const int16_t *fix = fx->fix + (size_t)VW__PAD * fx->fstride + VW__PAD * 4;
    const size_t fs = fx->fstride;
    long x = x0;
    for (; x + 2 < x1; x += 2, o += 6) {
        __m128i off, fu, fv;
        footprint2(s, x, (double)fs, 4, &off, &fu, &fv);
        __m128i wh = wpairs(fu), wv = wpairs(fv);
        const int16_t *p = fix + lane(off, 0);
        uint32_t px = vw__fix_rgb4(p, fs, _mm_shuffle_epi32(wh, 0x00), _mm_shuffle_epi32(wv, 0x00));
        memcpy(o, &px, 4);
        p = fix + lane(off, 1);
        px = vw__fix_rgb4(p, fs, _mm_shuffle_epi32(wh, 0x55), _mm_shuffle_epi32(wv, 0x55));
        memcpy(o + 3, &px, 4);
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
        pspan s = { .au = I[0][1] * yc + I[0][2], .av = I[1][1] * yc + I[1][2],
                    .aw = I[2][1] * yc + I[2][2], .bu = I[0][0], .bv = I[1][0], .bw = I[2][0],
                    .ulo = fx->u0 - 1, .uhi = fx->u1, .vlo = fx->v0 - 1, .vhi = fx->v1 };
        double lo = 0, hi = width; /* in xc (all centers lie in [0, width)), then x */
        half_line(s.aw, s.bw, 1, &lo, &hi);
        half_line(s.au - s.ulo * s.aw, s.bu - s.ulo * s.bw, 0, &lo, &hi);
        half_line(s.uhi * s.aw - s.au, s.uhi * s.bw - s.bu, 1, &lo, &hi);
        half_line(s.av - s.vlo * s.aw, s.bv - s.vlo * s.bw, 0, &lo, &hi);
        half_line(s.vhi * s.aw - s.av, s.vhi * s.bw - s.bv, 1, &lo, &hi);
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
        long x = x0;
#ifdef VW_SSE2
        if (j->offsets32 && !fx->alpha)
            x = L == 1 ? gray_pixels(fx, &s, row + x0, x0, x1)
                       : rgb_pixels(fx, &s, row + (size_t)x0 * 3, x0, x1);
#endif
        for (uint8_t *o = row + (size_t)x * ncol; x < x1; x++, o += ncol) {
            long iu, iv;
            int32_t fu, fv, sum[4];
            footprint(&s, x, &iu, &iv, &fu, &fv);
            const int16_t *p = fx->fix + (size_t)(iv + VW__PAD) * fx->fstride +
                               (size_t)(iu + VW__PAD) * L;
            for (int c = 0; c < (fx->alpha ? L : ncol); c++)
                sum[c] = vw__fix_bilinear(p, fx->fstride, L, c, fu, fv);
            if (fx->alpha)
                vw__fix_unpremultiply(sum, L, o);
            else
                for (int c = 0; c < ncol; c++)
                    o[c] = vw__fix_to8(sum[c]);
        }
    }
}

int vw__warp_persp(vw_ctx *ctx, vw_image *out, vw__fiximg *fx, const vw__pfactor *f,
                   int threads)
{
    pwarp_job j = { .out = out, .fx = fx };
    j.offsets32 = (double)fx->fstride * (fx->H + 2 * VW__PAD) < 0x1p31;
    double det = vw__invert3x3(j.inv, f->H);
    if (!(fabs(det) > 0) || !isfinite(det))
        return vw__err(ctx, VW_ERR_ARG, "warping: the view's homography is singular");
    for (int c = 0; c < 3 && !fx->alpha; c++) {
        /* the background as the border pixels hold it */
        double b = fx->bg[c] < 0 ? 0 : fx->bg[c] > 1 ? 1 : fx->bg[c];
        j.bg8[c] = vw__fix_to8((int16_t)(b * FIX_SCALE + 0.5));
    }
    for (long p = 0; p < VW__PAD; p++) {
        vw__resolve_row(fx, NULL, 0, -1 - p, 0, 0);
        vw__resolve_row(fx, NULL, 0, fx->H + p, 0, 0);
    }
    return vw__parallel_for(ctx, threads, (size_t)out->height, 8, warp_rows, &j);
}
