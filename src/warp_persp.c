/* warp_persp.c - the projective warp of a perspective view: each image
 * pixel center (x + 0.5, y + 0.5) is taken back through the inverse of
 * the factorization's homography to intermediate point (u, v) = (u' / w',
 * v' / w') and resampled bilinearly from the fixed-point intermediate
 * image (vw__fiximg, background composited, as the orthographic warp
 * reads it) by the orthographic warp's integer filter (warp_fix.h): the
 * position in float, four pixels per SSE2 step, its fraction truncated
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


typedef struct pwarp_job {
    vw_image *out;
    const vw__fiximg *fx;
    double inv[3][3]; /* image (x, y, 1) -> intermediate (u', v', w') */
    uint8_t bg8[4]; /* all 0 with a transparent background */
    int offsets16;  /* the image's rows, columns and stride fit int16 */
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
 * b xc), xc = x + 0.5, in float (a few 1e-5 pixels at the widest
 * images, below the filter's 1 / WONE steps; four pixels per SSE2
 * vector): the top left sample (iu, iv) and the bilinear weights (fu, fv
 * in 0..WONE, truncated as the affine warp's 32.32 positions truncate)
 * of (u, v) = (u' / w', v' / w').  The row's bounds (in double) hold up
 * to rounding, so the footprint is clamped into the written box [ulo,
 * uhi) x [vlo, vhi) (ulo = u0 - 1, vlo = v0 - 1). */
typedef struct pspan {
    float au, bu, av, bv, aw, bw;
    float ulo, uhi, vlo, vhi;
} pspan;

static inline float floorf_(float x) /* |x| < 2^31 */
{
    float t = (float)(int32_t)x;
    return t > x ? t - 1 : t;
}

static inline void footprint(const pspan *s, long x, long *iu, long *iv, int32_t *fu, int32_t *fv)
{
    float xc = (float)x + 0.5f, w = 1 / (s->aw + s->bw * xc);
    float u = (s->au + s->bu * xc) * w, v = (s->av + s->bv * xc) * w;
    float cu = floorf_(u), cv = floorf_(v);
    cu = cu < s->ulo ? s->ulo : cu > s->uhi - 1 ? s->uhi - 1 : cu;
    cv = cv < s->vlo ? s->vlo : cv > s->vhi - 1 ? s->vhi - 1 : cv;
    float wu = u - cu, wv = v - cv;
    wu = wu < 0 ? 0 : wu > 1 ? 1 : wu;
    wv = wv < 0 ? 0 : wv > 1 ? 1 : wv;
    *iu = (long)cu;
    *iv = (long)cv;
    *fu = (int32_t)(wu * WONE);
    *fv = (int32_t)(wv * WONE);
}

#ifdef VW_SSE2
/* floor of each lane (|x| < 2^31), as floorf_ */
static inline __m128 floor4(__m128 x)
{
    __m128 t = _mm_cvtepi32_ps(_mm_cvttps_epi32(x));
    return _mm_sub_ps(t, _mm_and_ps(_mm_cmpgt_ps(t, x), _mm_set1_ps(1.0f)));
}

/* footprint() of pixels x .. x + 3, each lane the same operations (the
 * same bits): the top left sample's offset iv fs + iu L from pixel (0,
 * 0) (by pmaddwd: the caller checks that iu, iv, fs and L fit int16),
 * fu, fv. */
static inline void footprint4(const pspan *s, long x, __m128i fsL, __m128i *off, __m128i *fu,
                              __m128i *fv)
{
    const __m128 one = _mm_set1_ps(1.0f), zero = _mm_setzero_ps(), W = _mm_set1_ps(WONE);
    __m128 xc = _mm_add_ps(_mm_cvtepi32_ps(_mm_add_epi32(_mm_set1_epi32((int)x),
                                                         _mm_setr_epi32(0, 1, 2, 3))),
                           _mm_set1_ps(0.5f));
    __m128 w = _mm_div_ps(one, _mm_add_ps(_mm_set1_ps(s->aw), _mm_mul_ps(_mm_set1_ps(s->bw), xc)));
    __m128 u = _mm_mul_ps(_mm_add_ps(_mm_set1_ps(s->au), _mm_mul_ps(_mm_set1_ps(s->bu), xc)), w);
    __m128 v = _mm_mul_ps(_mm_add_ps(_mm_set1_ps(s->av), _mm_mul_ps(_mm_set1_ps(s->bv), xc)), w);
    __m128 cu = _mm_min_ps(_mm_max_ps(floor4(u), _mm_set1_ps(s->ulo)), _mm_set1_ps(s->uhi - 1));
    __m128 cv = _mm_min_ps(_mm_max_ps(floor4(v), _mm_set1_ps(s->vlo)), _mm_set1_ps(s->vhi - 1));
    __m128 wu = _mm_min_ps(_mm_max_ps(_mm_sub_ps(u, cu), zero), one);
    __m128 wv = _mm_min_ps(_mm_max_ps(_mm_sub_ps(v, cv), zero), one);
    __m128i iuv = _mm_or_si128(_mm_and_si128(_mm_cvttps_epi32(cu), _mm_set1_epi32(0xffff)),
                               _mm_slli_epi32(_mm_cvttps_epi32(cv), 16));
    *off = _mm_madd_epi16(iuv, fsL);
    *fu = _mm_cvttps_epi32(_mm_mul_ps(wu, W));
    *fv = _mm_cvttps_epi32(_mm_mul_ps(wv, W));
}

/* The weight pairs (f << 16) | (WONE - f) of int32 lanes f. */
static inline __m128i wpairs(__m128i f)
{
    return _mm_or_si128(_mm_slli_epi32(f, 16), _mm_sub_epi32(_mm_set1_epi32(WONE), f));
}

/* The pixels [x0, x1) of an opaque background's row, gray: four a step,
 * vw__fix_gray4; returns the first pixel left. */
static long gray_pixels(const vw__fiximg *fx, const pspan *s, uint8_t *o, long x0, long x1)
{
    const int16_t *fix = fx->fix + (size_t)VW__PAD * fx->fstride + VW__PAD;
    const size_t fs = fx->fstride;
    const __m128i fsL = _mm_set1_epi32((int)(fs << 16 | 1));
    long x = x0;
    for (; x + 4 <= x1; x += 4, o += 4) {
        __m128i off, fu, fv;
        footprint4(s, x, fsL, &off, &fu, &fv);
        int32_t k[4], tp[4], bp[4];
        _mm_storeu_si128((__m128i *)(void *)k, off);
        for (int m = 0; m < 4; m++) {
            memcpy(&tp[m], fix + k[m], 4);
            memcpy(&bp[m], fix + k[m] + fs, 4);
        }
        uint32_t px = vw__fix_gray4(_mm_setr_epi32(tp[0], tp[1], tp[2], tp[3]),
                                    _mm_setr_epi32(bp[0], bp[1], bp[2], bp[3]), wpairs(fu),
                                    wpairs(fv));
        memcpy(o, &px, 4);
    }
    return x;
}

/* The same for RGB (lanes 4, 3 bytes out): vw__fix_rgb4 per pixel; each
 * pixel one 4-byte store whose 4th byte the next pixel rewrites, so the
 * step stops before the row's last pixel. */
static long rgb_pixels(const vw__fiximg *fx, const pspan *s, uint8_t *o, long x0, long x1)
{
    const int16_t *fix = fx->fix + (size_t)VW__PAD * fx->fstride + VW__PAD * 4;
    const size_t fs = fx->fstride;
    const __m128i fsL = _mm_set1_epi32((int)(fs << 16 | 4));
    long x = x0;
    for (; x + 4 < x1; x += 4, o += 12) {
        __m128i off, fu, fv;
        footprint4(s, x, fsL, &off, &fu, &fv);
        __m128i wh = wpairs(fu), wv = wpairs(fv);
        int32_t k[4];
        _mm_storeu_si128((__m128i *)(void *)k, off);
        uint32_t px[4];
        px[0] = vw__fix_rgb4(fix + k[0], fs, _mm_shuffle_epi32(wh, 0x00), _mm_shuffle_epi32(wv, 0x00));
        px[1] = vw__fix_rgb4(fix + k[1], fs, _mm_shuffle_epi32(wh, 0x55), _mm_shuffle_epi32(wv, 0x55));
        px[2] = vw__fix_rgb4(fix + k[2], fs, _mm_shuffle_epi32(wh, 0xaa), _mm_shuffle_epi32(wv, 0xaa));
        px[3] = vw__fix_rgb4(fix + k[3], fs, _mm_shuffle_epi32(wh, 0xff), _mm_shuffle_epi32(wv, 0xff));
        for (int m = 0; m < 4; m++)
            memcpy(o + 3 * m, &px[m], 4);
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
        pspan s = { .au = (float)au, .av = (float)av, .aw = (float)aw, .bu = (float)bu,
                    .bv = (float)bv, .bw = (float)bw, .ulo = (float)ulo, .uhi = (float)uhi,
                    .vlo = (float)vlo, .vhi = (float)vhi };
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
        if (j->offsets16 && !fx->alpha)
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
    j.offsets16 = fx->fstride < 32768 && fx->H + 2 * VW__PAD < 32768;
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
