/* warp.c - the 2-D affine warp of the intermediate image to the final
 * image (Lacroute and Levoy 1994, section 3: the "warp" factor), with the
 * opaque background composited: pixel = C + (1 - A) * background.
 *
 * The background is composited before resampling, not after: the filter
 * is linear, so filter(C) + (1 - filter(A)) bg = filter(C + (1 - A) bg),
 * and the warp then resamples a plain color image whose border (VW__PAD
 * pixels) is the background.  That image is stored as 15-bit fixed point
 * (value * 255 * 128), so the bilinear filter runs in 16-bit integer
 * lanes (SSE2 pmaddwd on x86-64, the same arithmetic in plain C
 * elsewhere: the images are identical on every machine).  Positions step
 * across a row in 32.32 fixed point, and each row is split exactly into
 * the span whose filter footprint touches the image and the background
 * outside it, so the inner loop has no bounds checks and no floor().
 * Catmull-Rom bicubic (for magnified views) uses the same image.
 *
 * A transparent background (fx->alpha) composites nothing: the same image
 * holds the premultiplied C and A (the opacity the background compositing
 * would use, early termination included), the same filters resample both,
 * and each output pixel is divided back, color = C / A rounded to nearest
 * from the 15-bit resampled values, alpha = A rounded as a color is: the
 * straight alpha image files want.  Dividing after the filter is what
 * makes it exact: filter(C) / filter(A) composited over any B is
 * filter(C) + (1 - filter(A)) B, the opaque path's pixel. */
#include "shearwarp.h"
#include "warp_fix.h"

#include <math.h>
#include <string.h>

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#define VW_SSE2 1
#endif

#define ONE32 ((int64_t)1 << 32)    /* 1.0 in 32.32 fixed point */

/* Intermediate positions (in pixels) the 32.32 fixed-point stepping may
 * reach: |position| * 2^32 stays below 2^61, so a row's positions, steps
 * and clip_span's differences never overflow int64.  A row reaching
 * farther (a tiny zoom of a needle-like volume: thousands of intermediate
 * pixels per image pixel; the view bounds cannot exclude it) is resampled
 * pixel by pixel from double positions instead. */
#define POS_MAX 0x1p29

typedef struct warp_job {
    vw_image *out;
    const vw__fiximg *fx;
    int filter;
    double inv[2][3];  /* image (x, y, 1) -> intermediate (u, v) */
    int steps;         /* the per-pixel steps inv[.][0] fit the fixed point */
} warp_job;

/* --- pass 1 (run by the compositor's bands): C + (1 - A) bg --------- */

static inline int16_t fix15(float x)
{
    x = x < 0 ? 0 : x > 1 ? 1 : x;
    return (int16_t)(x * (float)FIX_SCALE + 0.5f);
}

static void fill_bg(int16_t *o, int a, int b, int L, const int16_t bg[4])
{
    if (L == 4) {
        uint64_t w;
        memcpy(&w, bg, sizeof w);
        for (int u = a; u < b; u++)
            memcpy(o + (size_t)u * 4, &w, sizeof w);
    } else
        for (int u = a; u < b; u++)
            o[u] = bg[0];
}

size_t vw__fix_samples(size_t w, size_t h)
{
    return (w + 2 * VW__PAD) * (h + 2 * VW__PAD) * 4;
}

/* vw__resolve_row for a transparent background: C and A as they are
 * (lanes == nc), zero outside [lo, hi) and in the border. */
static void resolve_alpha(vw__fiximg *fx, const float *src, int nc, long v, int lo, int hi)
{
    const int L = fx->lanes, W = fx->W;
    int16_t *o = fx->fix + (size_t)(v + VW__PAD) * fx->fstride;
    if (!src || lo >= hi)
        lo = hi = 0;
    memset(o, 0, (size_t)(lo + VW__PAD) * (size_t)L * sizeof *o);
    memset(o + (size_t)(hi + VW__PAD) * (size_t)L, 0,
           (size_t)(W + VW__PAD - hi) * (size_t)L * sizeof *o);
    o += (size_t)(VW__PAD + lo) * (size_t)L;
    src += (size_t)lo * (size_t)nc;
    for (int u = lo; u < hi; u++, src += nc, o += L)
        for (int c = 0; c < L; c++)
            o[c] = fix15(src[c]);
}

void vw__fiximg_box(vw__fiximg *fx, const int32_t *row_lo, const int32_t *row_hi, int32_t W,
                    int32_t H)
{
    fx->u0 = W;
    fx->u1 = 0;
    fx->v0 = H;
    fx->v1 = 0;
    for (int32_t v = 0; v < H; v++)
        if (row_lo[v] < row_hi[v]) {
            if (row_lo[v] < fx->u0)
                fx->u0 = row_lo[v];
            if (row_hi[v] > fx->u1)
                fx->u1 = row_hi[v];
            if (v < fx->v0)
                fx->v0 = v;
            fx->v1 = v + 1;
        }
}

void vw__resolve_row(vw__fiximg *fx, const float *src, int nc, long v, int lo, int hi)
{
    if (fx->alpha) {
        resolve_alpha(fx, src, nc, v, lo, hi);
        return;
    }
    const int L = fx->lanes, ncol = L == 4 ? 3 : 1, W = fx->W;
    int16_t bgfix[4] = { 0, 0, 0, 0 };
    for (int c = 0; c < ncol; c++)
        bgfix[c] = fix15(fx->bg[c]);
    int16_t *o = fx->fix + (size_t)(v + VW__PAD) * fx->fstride;
    if (!src || lo >= hi)
        lo = hi = 0;
    /* outside [lo, hi) the image is C = A = 0, which resolves to exactly
     * fix15(bg) (0 + 1 * bg): the background, written directly, a pixel
     * per store (of the padded row, [0, lo + PAD) and [hi + PAD, end)) */
    fill_bg(o, 0, lo + VW__PAD, L, bgfix);
    fill_bg(o, hi + VW__PAD, W + 2 * VW__PAD, L, bgfix);
    if (lo >= hi)
        return;
    o += (size_t)(VW__PAD + lo) * L;
    src += (size_t)lo * nc;
    int n = hi - lo;
#ifdef VW_SSE2
    const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f);
    const __m128 scale = _mm_set1_ps((float)FIX_SCALE), half = _mm_set1_ps(0.5f);
    if (L == 1 && nc == 2) {
        /* four (g, a) pixels at a time: fix15(g + (1 - clamp(a)) bg), the
         * plain-C loop's operations in its order */
        const __m128 bg = _mm_set1_ps(fx->bg[0]);
        for (; n >= 4; n -= 4, src += 8, o += 4) {
            __m128 p0 = _mm_loadu_ps(src), p1 = _mm_loadu_ps(src + 4);
            __m128 g = _mm_shuffle_ps(p0, p1, _MM_SHUFFLE(2, 0, 2, 0));
            __m128 a = _mm_shuffle_ps(p0, p1, _MM_SHUFFLE(3, 1, 3, 1));
            a = _mm_min_ps(_mm_max_ps(a, zero), one);
            __m128 x = _mm_add_ps(g, _mm_mul_ps(_mm_sub_ps(one, a), bg));
            x = _mm_min_ps(_mm_max_ps(x, zero), one);
            __m128i q = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(x, scale), half));
            q = _mm_packs_epi32(q, q);
            _mm_storel_epi64((__m128i *)o, q);
        }
    }
    if (L == 4) {
        const __m128 bg = _mm_setr_ps(fx->bg[0], fx->bg[1], fx->bg[2], 0.0f);
        for (int u = 0; u < n; u++, src += 4, o += 4) {
            __m128 p = _mm_loadu_ps(src);
            __m128 a = _mm_min_ps(_mm_max_ps(_mm_shuffle_ps(p, p, 0xff), zero), one);
            __m128 x = _mm_add_ps(p, _mm_mul_ps(_mm_sub_ps(one, a), bg));
            x = _mm_min_ps(_mm_max_ps(x, zero), one);
            __m128i q = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(x, scale), half));
            q = _mm_packs_epi32(q, q);
            _mm_storel_epi64((__m128i *)o, q);
        }
        return;
    }
#endif
    for (int u = 0; u < n; u++, src += nc, o += L) {
        float t = 1 - (src[ncol] < 0 ? 0 : src[ncol] > 1 ? 1 : src[ncol]);
        for (int c = 0; c < ncol; c++)
            o[c] = fix15(src[c] + t * fx->bg[c]);
        if (L == 4)
            o[3] = fix15(src[3]);
    }
}

/* --- pass 2: resampling ---------------------------------------------- */

static inline uint8_t to8(int32_t v) /* 15-bit sample -> 8 bits, rounded */
{
    return vw__fix_to8(v);
}

/* floor(a / b) for b > 0 */
static inline int64_t floordiv(int64_t a, int64_t b)
{
    int64_t q = a / b;
    return (a % b != 0 && a < 0) ? q - 1 : q;
}

/* Narrows [*x0, *x1) to the x with lo <= P0 + x * dP < hi (integers). */
static void clip_span(int64_t P0, int64_t dP, int64_t lo, int64_t hi, long *x0, long *x1)
{
    if (dP == 0) {
        if (P0 < lo || P0 >= hi)
            *x1 = *x0;
        return;
    }
    int64_t a, b; /* x in [a, b) */
    if (dP > 0) {
        a = -floordiv(-(lo - P0), dP);    /* ceil((lo - P0) / dP) */
        b = -floordiv(-(hi - P0), dP);    /* first x with P >= hi */
    } else {
        /* P decreasing: P >= lo while x <= (P0 - lo) / -dP */
        a = floordiv(P0 - hi, -dP) + 1;   /* first x with P < hi */
        b = floordiv(P0 - lo, -dP) + 1;
    }
    if (a > *x0)
        *x0 = a > *x1 ? *x1 : (long)a;
    if (b < *x1)
        *x1 = b < *x0 ? *x0 : (long)b;
}

static inline void bilinear_gray(const warp_job *j, int64_t U, int64_t V, uint8_t *o)
{
    long iu = (long)(U >> 32), iv = (long)(V >> 32);
    int32_t fu = (int32_t)((U >> (32 - WBITS)) & (WONE - 1));
    int32_t fv = (int32_t)((V >> (32 - WBITS)) & (WONE - 1));
    const int16_t *p = j->fx->fix + (size_t)(iv + VW__PAD) * j->fx->fstride + (size_t)(iu + VW__PAD);
    o[0] = to8(vw__fix_bilinear(p, j->fx->fstride, 1, 0, fu, fv));
}

#ifndef VW_SSE2
static inline void bilinear_rgb(const warp_job *j, int64_t U, int64_t V, uint8_t *o)
{
    long iu = (long)(U >> 32), iv = (long)(V >> 32);
    int32_t fu = (int32_t)((U >> (32 - WBITS)) & (WONE - 1));
    int32_t fv = (int32_t)((V >> (32 - WBITS)) & (WONE - 1));
    const int16_t *p = j->fx->fix + (size_t)(iv + VW__PAD) * j->fx->fstride + (size_t)(iu + VW__PAD) * 4;
    for (int c = 0; c < 3; c++)
        o[c] = to8(vw__fix_bilinear(p, j->fx->fstride, 4, c, fu, fv));
}
#endif

void vw__fix_unpremultiply(const int32_t *s, int lanes, uint8_t *o)
{
    const int32_t one = (int32_t)FIX_SCALE;
    int32_t a = s[lanes - 1] < 0 ? 0 : s[lanes - 1] > one ? one : s[lanes - 1];
    o[lanes - 1] = to8(a);
    if (o[lanes - 1] == 0)
        a = 0; /* alpha 0 in the file: color 0, not C / A of a tiny A */
    for (int c = 0; c < lanes - 1; c++) {
        int32_t x = s[c] < 0 ? 0 : s[c];
        int32_t y = a > 0 ? (x * 255 + a / 2) / a : 0;
        o[c] = (uint8_t)(y > 255 ? 255 : y);
    }
}

/* Catmull-Rom weights for fraction t. */
static inline void cubic_w(float t, float w[4])
{
    float t2 = t * t, t3 = t2 * t;
    w[0] = 0.5f * (-t3 + 2 * t2 - t);
    w[1] = 0.5f * (3 * t3 - 5 * t2 + 2);
    w[2] = 0.5f * (-3 * t3 + 4 * t2 + t);
    w[3] = 0.5f * (t3 - t2);
}

/* The Catmull-Rom sums (15-bit units, unclamped) of lanes [0, n) at
 * (U, V). */
static void bicubic_sums(const warp_job *j, int64_t U, int64_t V, int n, int32_t *out)
{
    long iu = (long)(U >> 32), iv = (long)(V >> 32);
    float wu[4], wv[4];
    cubic_w((float)(U & 0xffffffffu) / 4294967296.0f, wu);
    cubic_w((float)(V & 0xffffffffu) / 4294967296.0f, wv);
    const int L = j->fx->lanes;
    const int16_t *p = j->fx->fix + (size_t)(iv - 1 + VW__PAD) * j->fx->fstride +
                       (size_t)(iu - 1 + VW__PAD) * L;
    for (int c = 0; c < n; c++) {
        float s = 0;
        for (int r = 0; r < 4; r++) {
            const int16_t *q = p + (size_t)r * j->fx->fstride + c;
            s += wv[r] * (wu[0] * q[0] + wu[1] * q[L] + wu[2] * q[2 * L] + wu[3] * q[3 * L]);
        }
        out[c] = (int32_t)lrintf(s);
    }
}

static void bicubic(const warp_job *j, int64_t U, int64_t V, uint8_t *o)
{
    int32_t s[3];
    int n = j->fx->lanes == 4 ? 3 : 1;
    bicubic_sums(j, U, V, n, s);
    for (int c = 0; c < n; c++)
        o[c] = to8(s[c]);
}

/* A transparent background's pixel at (U, V): every lane resampled by
 * the job's filter (bilinear_gray's integer arithmetic per lane), then
 * alpha = A and color = C / A rounded to nearest (0 where A is 0). */
static void alpha_pixel(const warp_job *j, int64_t U, int64_t V, uint8_t *o)
{
    const vw__fiximg *fx = j->fx;
    const int L = fx->lanes;
    int32_t s[4];
    if (j->filter == VW_WARP_BICUBIC) {
        bicubic_sums(j, U, V, L, s);
    } else {
        long iu = (long)(U >> 32), iv = (long)(V >> 32);
        int32_t fu = (int32_t)((U >> (32 - WBITS)) & (WONE - 1));
        int32_t fv = (int32_t)((V >> (32 - WBITS)) & (WONE - 1));
        const int16_t *p = fx->fix + (size_t)(iv + VW__PAD) * fx->fstride +
                           (size_t)(iu + VW__PAD) * L;
        for (int c = 0; c < L; c++)
            s[c] = vw__fix_bilinear(p, fx->fstride, L, c, fu, fv);
    }
    vw__fix_unpremultiply(s, L, o);
}

#ifdef VW_SSE2
/* Four pixels a step: the low 32 bits of a 32.32 position step in uint32
 * lanes exactly as in the int64 (their top WBITS bits are the fraction
 * bilinear_gray/rgb use).  ramp4: (0, 1, 2, 3) steps; weights4: per lane
 * the weight pair (f << 16) | (WONE - f) of positions P + ramp. */
static inline __m128i ramp4(int64_t dP)
{
    uint32_t d = (uint32_t)dP;
    return _mm_setr_epi32(0, (int)d, (int)(2 * d), (int)(3 * d));
}

static inline __m128i weights4(int64_t P, __m128i ramp)
{
    __m128i f = _mm_srli_epi32(_mm_add_epi32(_mm_set1_epi32((int)(uint32_t)P), ramp), 32 - WBITS);
    return _mm_or_si128(_mm_slli_epi32(f, 16), _mm_sub_epi32(_mm_set1_epi32(WONE), f));
}

/* One RGB pixel at (U, V) (32.32) of fix (pixel (0, 0) first, rows of
 * fstride samples) with horizontal and vertical weight pairs wh, wv
 * (vw__fix_wpair): the 8-bit r, g, b (and a 4th byte) of bilinear_rgb. */
static inline uint32_t bilinear_rgb4(const int16_t *fix, size_t fstride, int64_t U, int64_t V,
                                     __m128i wh, __m128i wv)
{
    long iu = (long)(U >> 32), iv = (long)(V >> 32);
    return vw__fix_rgb4(fix + iv * (long)fstride + iu * 4, fstride, wh, wv);
}
#endif

#ifdef VW_SSE2
/* bilinear_rgb4 at (U, V) with the weights of its own fraction. */
static inline uint32_t rgb_px(const int16_t *fix, size_t fstride, int64_t U, int64_t V)
{
    uint32_t fu = (uint32_t)(U >> (32 - WBITS)) & (WONE - 1);
    uint32_t fv = (uint32_t)(V >> (32 - WBITS)) & (WONE - 1);
    return bilinear_rgb4(fix, fstride, U, V, vw__fix_wpair((int32_t)fu), vw__fix_wpair((int32_t)fv));
}
#endif

/* One pixel at (U, V) (32.32, its footprint inside the padded image) by
 * the job's filter. */
static void warp_pixel(const warp_job *j, int64_t U, int64_t V, uint8_t *o)
{
    if (j->fx->alpha) {
        alpha_pixel(j, U, V, o);
    } else if (j->filter == VW_WARP_BICUBIC) {
        bicubic(j, U, V, o);
    } else if (j->fx->lanes == 1) {
        bilinear_gray(j, U, V, o);
    } else {
#ifdef VW_SSE2
        const int16_t *fix = j->fx->fix + (size_t)VW__PAD * j->fx->fstride + VW__PAD * 4;
        uint32_t px = rgb_px(fix, j->fx->fstride, U, V);
        o[0] = (uint8_t)px;
        o[1] = (uint8_t)(px >> 8);
        o[2] = (uint8_t)(px >> 16);
#else
        bilinear_rgb(j, U, V, o);
#endif
    }
}

/* Row y when its positions are out of the fixed point's reach: each
 * pixel's position from doubles, converted only when its footprint
 * touches the written box (floor(u) in [u0 - 1, u1 - 1], as clip_span
 * keeps it; non-finite positions are background). */
static void warp_row_far(const warp_job *j, uint8_t *row, double u0, double v0,
                         const uint8_t bg8[4])
{
    const vw__fiximg *fx = j->fx;
    const int ncol = j->out->channels;
    const double F = 4294967296.0; /* 2^32 */
    for (long x = 0; x < j->out->width; x++) {
        uint8_t *o = row + x * ncol;
        double u = u0 + (double)x * j->inv[0][0], v = v0 + (double)x * j->inv[1][0];
        if (u >= fx->u0 - 1 && u < fx->u1 && v >= fx->v0 - 1 && v < fx->v1) {
            int64_t U = (int64_t)llrint(u * F), V = (int64_t)llrint(v * F);
            long iu = (long)(U >> 32), iv = (long)(V >> 32);
            if (iu >= fx->u0 - 1 && iu < fx->u1 && iv >= fx->v0 - 1 && iv < fx->v1) {
                warp_pixel(j, U, V, o);
                continue;
            }
        }
        memcpy(o, bg8, (size_t)ncol);
    }
}

static void warp_rows(void *varg, size_t begin, size_t end, int worker)
{
    (void)worker;
    const warp_job *j = varg;
    const vw__fiximg *fx = j->fx;
    const int ncol = fx->lanes == 4 ? 3 : 1, width = j->out->width;
    uint8_t bg8[4] = { 0, 0, 0, 0 }; /* a transparent background: all 0 */
    for (int c = 0; c < ncol && !fx->alpha; c++)
        bg8[c] = to8(fix15(fx->bg[c]));
    const double F = 4294967296.0; /* 2^32 */
    const int64_t dU = j->steps ? (int64_t)llrint(j->inv[0][0] * F) : 0;
    const int64_t dV = j->steps ? (int64_t)llrint(j->inv[1][0] * F) : 0;
    const double reach[2] = { (double)width * fabs(j->inv[0][0]),
                              (double)width * fabs(j->inv[1][0]) };
    for (size_t y = begin; y < end; y++) {
        uint8_t *row = (uint8_t *)j->out->data + y * j->out->stride;
        double cy = (double)y + 0.5;
        double u0 = j->inv[0][0] * 0.5 + j->inv[0][1] * cy + j->inv[0][2];
        double v0 = j->inv[1][0] * 0.5 + j->inv[1][1] * cy + j->inv[1][2];
        if (!j->steps || !(fabs(u0) + reach[0] < POS_MAX && fabs(v0) + reach[1] < POS_MAX)) {
            warp_row_far(j, row, u0, v0, bg8);
            continue;
        }
        int64_t U0 = (int64_t)llrint(u0 * F), V0 = (int64_t)llrint(v0 * F);
        /* the span whose 2x2 (or 4x4) footprint touches the written box
         * [u0, u1) x [v0, v1): floor(u) in [u0 - 1, u1 - 1], same for v
         * (within the padded image, so the loop needs no bounds checks) */
        long x0 = 0, x1 = width;
        clip_span(U0, dU, (int64_t)(fx->u0 - 1) * ONE32, (int64_t)fx->u1 * ONE32, &x0, &x1);
        clip_span(V0, dV, (int64_t)(fx->v0 - 1) * ONE32, (int64_t)fx->v1 * ONE32, &x0, &x1);
        if (fx->alpha) {
            const size_t och = (size_t)j->out->channels;
            memset(row, 0, (size_t)x0 * och);
            memset(row + (size_t)x1 * och, 0, (size_t)(width - x1) * och);
            int64_t U = U0 + x0 * dU, V = V0 + x0 * dV;
            for (long x = x0; x < x1; x++, U += dU, V += dV)
                alpha_pixel(j, U, V, row + (size_t)x * och);
            continue;
        }
        if (ncol == 1) {
            memset(row, bg8[0], (size_t)x0);
            memset(row + x1, bg8[0], (size_t)(width - x1));
        } else {
            for (long x = 0; x < x0; x++)
                memcpy(row + 3 * x, bg8, 3);
            for (long x = x1; x < width; x++)
                memcpy(row + 3 * x, bg8, 3);
        }
        int64_t U = U0 + x0 * dU, V = V0 + x0 * dV;
        uint8_t *o = row + x0 * ncol;
        if (j->filter == VW_WARP_BICUBIC) {
            for (long x = x0; x < x1; x++, U += dU, V += dV, o += ncol)
                bicubic(j, U, V, o);
        } else if (ncol == 1) {
            long x = x0;
#ifdef VW_SSE2
            /* four pixels a step, bilinear_gray's integer arithmetic in
             * lanes: pmaddwd of the (p0, p1) pairs with (WONE - fu, fu),
             * then of (top, bottom) with (WONE - fv, fv), the final two
             * roundings folded as in bilinear_rgb4 */
            const int16_t *fix = j->fx->fix + (size_t)VW__PAD * j->fx->fstride + VW__PAD;
            const size_t fstride = j->fx->fstride;
            const __m128i rampU = ramp4(dU), rampV = ramp4(dV);
            for (; x + 4 <= x1; x += 4, o += 4) {
                __m128i wh = weights4(U, rampU), wv = weights4(V, rampV);
                int32_t tp[4], bp[4];
                for (int m = 0; m < 4; m++, U += dU, V += dV) {
                    const int16_t *p = fix + (long)(V >> 32) * (long)fstride + (long)(U >> 32);
                    memcpy(&tp[m], p, 4);
                    memcpy(&bp[m], p + fstride, 4);
                }
                uint32_t px = vw__fix_gray4(_mm_setr_epi32(tp[0], tp[1], tp[2], tp[3]),
                                            _mm_setr_epi32(bp[0], bp[1], bp[2], bp[3]), wh, wv);
                memcpy(o, &px, 4);
            }
#endif
            for (; x < x1; x++, U += dU, V += dV, o++)
                bilinear_gray(j, U, V, o);
        } else {
#ifdef VW_SSE2
            /* locals, so that the byte stores (which may alias anything)
             * do not force reloads */
            const int16_t *fix = j->fx->fix + (size_t)VW__PAD * j->fx->fstride + VW__PAD * 4;
            const size_t fstride = j->fx->fstride;
            long x = x0;
            /* four pixels a step: their weights from the low 32 bits of U
             * and V, which step in uint32 lanes exactly as in the int64
             * positions; every pixel of a step has a next pixel, so each
             * is one 4-byte store whose 4th byte the next one rewrites */
            const __m128i rampU = ramp4(dU), rampV = ramp4(dV);
            for (; x + 4 < x1; x += 4, o += 12) {
                __m128i wh = weights4(U, rampU), wv = weights4(V, rampV);
                uint32_t px;
                px = bilinear_rgb4(fix, fstride, U, V, _mm_shuffle_epi32(wh, 0x00),
                                   _mm_shuffle_epi32(wv, 0x00));
                memcpy(o, &px, 4);
                U += dU, V += dV;
                px = bilinear_rgb4(fix, fstride, U, V, _mm_shuffle_epi32(wh, 0x55),
                                   _mm_shuffle_epi32(wv, 0x55));
                memcpy(o + 3, &px, 4);
                U += dU, V += dV;
                px = bilinear_rgb4(fix, fstride, U, V, _mm_shuffle_epi32(wh, 0xaa),
                                   _mm_shuffle_epi32(wv, 0xaa));
                memcpy(o + 6, &px, 4);
                U += dU, V += dV;
                px = bilinear_rgb4(fix, fstride, U, V, _mm_shuffle_epi32(wh, 0xff),
                                   _mm_shuffle_epi32(wv, 0xff));
                memcpy(o + 9, &px, 4);
                U += dU, V += dV;
            }
            for (; x < x1; x++, U += dU, V += dV, o += 3) {
                uint32_t px = rgb_px(fix, fstride, U, V);
                if (x + 1 < x1) {
                    memcpy(o, &px, 4); /* the 4th byte is the next pixel's */
                } else {
                    o[0] = (uint8_t)px;
                    o[1] = (uint8_t)(px >> 8);
                    o[2] = (uint8_t)(px >> 16);
                }
            }
#else
            for (long x = x0; x < x1; x++, U += dU, V += dV, o += 3)
                bilinear_rgb(j, U, V, o);
#endif
        }
    }
}

int vw__warp(vw_ctx *ctx, vw_image *out, vw__fiximg *fx, const vw_factor *f, int filter,
             int threads)
{
    warp_job j = { .out = out, .fx = fx, .filter = filter };
    const double(*A)[3] = f->warp;
    double det = A[0][0] * A[1][1] - A[0][1] * A[1][0];
    if (!(fabs(det) > 0))
        return vw__err(ctx, VW_ERR_ARG, "warping: the view's warp is singular");
    j.inv[0][0] = A[1][1] / det;
    j.inv[0][1] = -A[0][1] / det;
    j.inv[1][0] = -A[1][0] / det;
    j.inv[1][1] = A[0][0] / det;
    j.inv[0][2] = -(j.inv[0][0] * A[0][2] + j.inv[0][1] * A[1][2]);
    j.inv[1][2] = -(j.inv[1][0] * A[0][2] + j.inv[1][1] * A[1][2]);
    j.steps = fabs(j.inv[0][0]) < POS_MAX && fabs(j.inv[1][0]) < POS_MAX;
    /* the written box in 32.32 (clip_span's bounds) far inside int64 */
    if (fx->W > VW__SIDE_MAX || fx->H > VW__SIDE_MAX)
        return vw__err(ctx, VW_ERR_LIMIT, "warping: intermediate image %dx%d: too large", fx->W,
                       fx->H);
    /* the border rows (the bands wrote the rest) */
    for (long p = 0; p < VW__PAD; p++) {
        vw__resolve_row(fx, NULL, 0, -1 - p, 0, 0);
        vw__resolve_row(fx, NULL, 0, fx->H + p, 0, 0);
    }
    return vw__parallel_for(ctx, threads, (size_t)out->height, 8, warp_rows, &j);
}
