/* classify.c - opacity and material color from (value, |grad f|): the
 * isovalue contour surfaces of equation 3, the region boundaries of
 * equation 4 and the ramp-product form of VolPack and VTK, evaluated into a
 * 256 x 256 lookup table and applied with one table reference per voxel
 * (section 5.1). */
#include "pipeline.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#endif

void vw_transfer_init(vw_transfer *t)
{
    memset(t, 0, sizeof *t);
    t->opacity_unit = VW_UNIT_WINDOW;
    for (int c = 0; c < 3; c++)
        t->ramp_color[c] = 1.0;
}

/* ---- units and checks ---- */

static double to_window(double v, int unit, const vw_prep_info *info)
{
    switch (unit) {
    case VW_UNIT_WINDOW: return v;
    case VW_UNIT_SIGMA: v = info->mean + v * info->stddev; break;
    default: break;
    }
    return (v - info->lo) / (info->hi - info->lo);
}

static int check_unit(vw_ctx *ctx, int unit, const vw_prep_info *info, const char *what)
{
    if (unit < VW_UNIT_DATA || unit > VW_UNIT_SIGMA)
        return vw__err(ctx, VW_ERR_ARG, "transfer function: %s has unknown unit %d", what, unit);
    if (unit != VW_UNIT_WINDOW && !info)
        return vw__err(ctx, VW_ERR_ARG, "transfer function: %s is in data or sigma units but "
                       "the window is unknown", what);
    return VW_OK;
}

static int check_color(vw_ctx *ctx, const double c[3], const char *what, int n)
{
    for (int k = 0; k < 3; k++)
        if (!(c[k] >= 0 && c[k] <= 1))
            return vw__err(ctx, VW_ERR_ARG, "transfer function: %s %d color component %g "
                           "must be 0..1", what, n + 1, c[k]);
    return VW_OK;
}

static int check_ramp(vw_ctx *ctx, int n, const double *x, const double *a, const char *what)
{
    if (n < 0 || n > VW_MAX_RAMP)
        return vw__err(ctx, VW_ERR_ARG, "transfer function: %s has %d points (at most %d)",
                       what, n, VW_MAX_RAMP);
    for (int i = 0; i < n; i++) {
        if (!isfinite(x[i]) || !(a[i] >= 0 && a[i] <= 1))
            return vw__err(ctx, VW_ERR_ARG, "transfer function: %s point %d (%g, %g) needs "
                           "a finite position and an opacity 0..1", what, i + 1, x[i], a[i]);
        if (i > 0 && !(x[i] > x[i - 1]))
            return vw__err(ctx, VW_ERR_ARG, "transfer function: %s positions must increase "
                           "(%g after %g)", what, x[i], x[i - 1]);
    }
    return VW_OK;
}

static int cmp_tissue(const void *a, const void *b)
{
    double x = ((const vw_tissue *)a)->value, y = ((const vw_tissue *)b)->value;
    return (x > y) - (x < y);
}

int vw_transfer_resolve(vw_ctx *ctx, vw_transfer *out, const vw_transfer *in,
                        const vw_prep_info *info)
{
    vw_transfer t = *in;
    int st;
    if (t.niso < 0 || t.niso > VW_MAX_ISO || t.ntissue < 0 || t.ntissue > VW_MAX_TISSUE)
        return vw__err(ctx, VW_ERR_ARG, "transfer function: %d isovalues and %d tissues (at "
                       "most %d and %d)", t.niso, t.ntissue, VW_MAX_ISO, VW_MAX_TISSUE);
    for (int n = 0; n < t.niso; n++) {
        vw_iso *s = &t.iso[n];
        if ((st = check_unit(ctx, s->unit, info, "an isovalue")) ||
            (st = check_color(ctx, s->color, "isovalue", n)))
            return st;
        if (!isfinite(s->value) || !(s->alpha >= 0 && s->alpha <= 1) || !(s->r > 0) ||
            !(s->r <= 1000))
            return vw__err(ctx, VW_ERR_ARG, "transfer function: isovalue %d needs a finite "
                           "value, opacity 0..1 and thickness r in (0, 1000] (got %g, %g, %g)",
                           n + 1, s->value, s->alpha, s->r);
        s->value = to_window(s->value, s->unit, info);
        s->unit = VW_UNIT_WINDOW;
    }
    for (int n = 0; n < t.ntissue; n++) {
        vw_tissue *s = &t.tissue[n];
        if ((st = check_unit(ctx, s->unit, info, "a tissue value")) ||
            (st = check_color(ctx, s->color, "tissue", n)))
            return st;
        if (!isfinite(s->value) || !(s->alpha >= 0 && s->alpha <= 1))
            return vw__err(ctx, VW_ERR_ARG, "transfer function: tissue %d needs a finite value "
                           "and an opacity 0..1 (got %g, %g)", n + 1, s->value, s->alpha);
        s->value = to_window(s->value, s->unit, info);
        s->unit = VW_UNIT_WINDOW;
    }
    qsort(t.tissue, (size_t)t.ntissue, sizeof t.tissue[0], cmp_tissue);
    for (int n = 1; n < t.ntissue; n++)
        if (!(t.tissue[n].value > t.tissue[n - 1].value))
            return vw__err(ctx, VW_ERR_ARG, "transfer function: two tissues have the same "
                           "value");
    if ((st = check_ramp(ctx, t.nopacity, t.opacity_x, t.opacity_a, "the opacity ramp")) ||
        (st = check_ramp(ctx, t.ngradient, t.gradient_x, t.gradient_a, "the gradient ramp")) ||
        (st = check_color(ctx, t.ramp_color, "ramp", 0)))
        return st;
    if (t.nopacity) {
        if ((st = check_unit(ctx, t.opacity_unit, info, "the opacity ramp")))
            return st;
        for (int i = 0; i < t.nopacity; i++)
            t.opacity_x[i] = to_window(t.opacity_x[i], t.opacity_unit, info);
        t.opacity_unit = VW_UNIT_WINDOW;
    }
    if (!(t.gradient_max >= 0) || !isfinite(t.gradient_max))
        return vw__err(ctx, VW_ERR_ARG, "transfer function: gradient_max %g must be >= 0 "
                       "(0 = automatic)", t.gradient_max);
    *out = t;
    return VW_OK;
}

/* ---- the direct formula ---- */

static double ramp_eval(int n, const double *x, const double *a, double v)
{
    if (v <= x[0])
        return a[0];
    for (int i = 1; i < n; i++)
        if (v <= x[i])
            return a[i - 1] + (a[i] - a[i - 1]) * (v - x[i - 1]) / (x[i] - x[i - 1]);
    return a[n - 1];
}

/* Equation 3 for one isovalue. */
static double iso_alpha(const vw_iso *s, double f, double g)
{
    double d = fabs(s->value - f);
    if (g <= 0)
        return d == 0 ? s->alpha : 0.0;
    if (d <= s->r * g)
        return s->alpha * (1.0 - d / (s->r * g));
    return 0.0;
}

/* Equation 4: alpha and color between the two tissues around f. */
static double tissue_alpha(const vw_transfer *t, double f, double G, double color[3])
{
    const vw_tissue *ts = t->tissue;
    int n = t->ntissue;
    if (n == 0 || f < ts[0].value || f > ts[n - 1].value)
        return 0.0;
    if (n == 1) {
        memcpy(color, ts[0].color, 3 * sizeof *color);
        return G * ts[0].alpha;
    }
    int k = 0;
    while (k + 2 < n && f > ts[k + 1].value)
        k++;
    double w = (f - ts[k].value) / (ts[k + 1].value - ts[k].value);
    for (int c = 0; c < 3; c++)
        color[c] = ts[k].color[c] * (1 - w) + ts[k + 1].color[c] * w;
    return G * (ts[k + 1].alpha * w + ts[k].alpha * (1 - w));
}

void vw_transfer_eval(const vw_transfer *t, double f, double g, double *alpha,
                      double color[3])
{
    double keep = 1.0, wsum = 0.0, c[3] = { 0, 0, 0 }, tc[3];
    double G = t->gradient_max > 0 ? fmin(1.0, g / t->gradient_max) : 0.0;
    for (int n = 0; n < t->niso; n++) {
        double a = iso_alpha(&t->iso[n], f, g);
        keep *= 1.0 - a;
        wsum += a;
        for (int k = 0; k < 3; k++)
            c[k] += a * t->iso[n].color[k];
    }
    double a = tissue_alpha(t, f, G, tc);
    keep *= 1.0 - a;
    wsum += a;
    for (int k = 0; k < 3 && a > 0; k++)
        c[k] += a * tc[k];
    if (t->nopacity) {
        a = ramp_eval(t->nopacity, t->opacity_x, t->opacity_a, f);
        if (t->ngradient)
            a *= ramp_eval(t->ngradient, t->gradient_x, t->gradient_a, G);
        keep *= 1.0 - a;
        wsum += a;
        for (int k = 0; k < 3; k++)
            c[k] += a * t->ramp_color[k];
    }
    *alpha = 1.0 - keep;
    for (int k = 0; k < 3; k++)
        color[k] = wsum > 0 ? c[k] / wsum : 0.0;
}

/* ---- the lookup-table path ---- */

static inline uint8_t scale_color(uint32_t K, uint32_t S)
{
    uint32_t c = (K * S + 128) >> 8;
    return (uint8_t)(c > 255 ? 255 : c);
}

/* Whether cell v of the table is 0 by its row's zero_g (a group of cells
 * that all are is classified 0 without reading the table). */
static inline unsigned zero_cell(const uint16_t *zg, unsigned v)
{
    return (v & 255u) < zg[v >> 8];
}

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
/* Gray, four voxels at a time: K S + 128 < 2^24 is exact in float and
 * the division by 256 too, so this is scale_color's integer result. */
static size_t classify_gray4(const uint32_t *lut, const uint16_t *zg, const uint16_t *vg,
                             const uint8_t *S, size_t n, uint8_t *o)
{
    const __m128 c128 = _mm_set1_ps(128.0f), inv256 = _mm_set1_ps(1.0f / 256.0f);
    const __m128i lo8 = _mm_set1_epi32(0xff), z = _mm_setzero_si128();
    size_t i = 0;
    for (; i + 4 <= n; i += 4) {
        if (zero_cell(zg, vg[i]) & zero_cell(zg, vg[i + 1]) & zero_cell(zg, vg[i + 2]) &
            zero_cell(zg, vg[i + 3])) {
            _mm_storel_epi64((__m128i *)(o + 2 * i), z);
            continue;
        }
        __m128i x = _mm_setr_epi32((int)lut[vg[i]], (int)lut[vg[i + 1]], (int)lut[vg[i + 2]],
                                   (int)lut[vg[i + 3]]);
        int s4;
        memcpy(&s4, S + i, 4);
        __m128i s = _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128(s4), z), z);
        __m128 prod = _mm_mul_ps(_mm_cvtepi32_ps(_mm_srli_epi32(x, 8)), _mm_cvtepi32_ps(s));
        __m128i c = _mm_cvttps_epi32(_mm_mul_ps(_mm_add_ps(prod, c128), inv256));
        c = _mm_packs_epi32(c, c);
        c = _mm_packus_epi16(c, c); /* > 255 -> 255 */
        __m128i a = _mm_and_si128(x, lo8);
        a = _mm_packs_epi32(a, a);
        a = _mm_packus_epi16(a, a);
        _mm_storel_epi64((__m128i *)(o + 2 * i), _mm_unpacklo_epi8(c, a));
    }
    return i;
}

/* RGB, one voxel per vector: lanes (Kr, Kg, Kb, 0) times (S_r, S_g, S_b) as
 * in classify_gray4; the alpha byte from the cell.  nshade 1 or 3. */
static size_t classify_rgb1(const uint64_t *lut, const uint16_t *zg, const uint16_t *vg,
                            const uint8_t *S, int nshade, size_t n, uint8_t *o)
{
    const __m128 c128 = _mm_set1_ps(128.0f), inv256 = _mm_set1_ps(1.0f / 256.0f);
    const __m128i z = _mm_setzero_si128();
    size_t i = 0;
    for (; i + 1 < n; i++) { /* the last voxel scalar: 4-byte loads of S */
        if (zero_cell(zg, vg[i])) {
            memset(o + 4 * i, 0, 4);
            continue;
        }
        __m128i x = _mm_loadl_epi64((const __m128i *)(lut + vg[i]));
        __m128i K = _mm_unpacklo_epi16(_mm_srli_si128(x, 1), z);
        uint32_t s3;
        if (nshade == 1) {
            s3 = S[i] * 0x010101u;
        } else {
            memcpy(&s3, S + 3 * i, 4);
            s3 &= 0xffffffu;
        }
        __m128i sv = _mm_unpacklo_epi16(_mm_unpacklo_epi8(_mm_cvtsi32_si128((int)s3), z), z);
        __m128 prod = _mm_mul_ps(_mm_cvtepi32_ps(K), _mm_cvtepi32_ps(sv));
        __m128i c = _mm_cvttps_epi32(_mm_mul_ps(_mm_add_ps(prod, c128), inv256));
        c = _mm_packs_epi32(c, c);
        c = _mm_packus_epi16(c, c);
        uint32_t w = ((uint32_t)_mm_cvtsi128_si32(c) & 0xffffffu) |
                     (uint32_t)(_mm_cvtsi128_si32(x) & 0xff) << 24;
        memcpy(o + 4 * i, &w, 4);
    }
    return i;
}

/* RGB with one shading byte, two voxels per vector in 16-bit lanes
 * (Kr, Kg, Kb, alpha): K S < 2^24, so its high 16 bits are <= 254 and
 * (K S + 128) >> 8 = (hi << 8) + ((lo + 128) >> 8) fits 16 bits; the
 * average instruction forms lo + 128 without overflow.  Exactly
 * scale_color, clamp included. */
static size_t classify_rgb2(const uint64_t *lut, const uint16_t *zg, const uint16_t *vg,
                            const uint8_t *S, size_t n, uint8_t *o)
{
    const __m128i c127 = _mm_set1_epi16(127), c255 = _mm_set1_epi16(255);
    const __m128i alpha = _mm_set_epi32(0, 0xff, 0, 0xff);
    size_t i = 0;
    for (; i + 2 <= n; i += 2) {
        if (zero_cell(zg, vg[i]) & zero_cell(zg, vg[i + 1])) {
            _mm_storel_epi64((__m128i *)(o + 4 * i), _mm_setzero_si128());
            continue;
        }
        __m128i x = _mm_set_epi64x((long long)lut[vg[i + 1]], (long long)lut[vg[i]]);
        __m128i K = _mm_srli_epi64(_mm_slli_epi64(x, 8), 16); /* Kr Kg Kb 0 */
        short s0 = S[i], s1 = S[i + 1];
        __m128i sv = _mm_setr_epi16(s0, s0, s0, s0, s1, s1, s1, s1);
        __m128i lo = _mm_mullo_epi16(K, sv), hi = _mm_mulhi_epu16(K, sv);
        __m128i r = _mm_add_epi16(_mm_slli_epi16(hi, 8), _mm_srli_epi16(_mm_avg_epu16(lo, c127), 7));
        r = _mm_sub_epi16(r, _mm_subs_epu16(r, c255)); /* min(r, 255) */
        r = _mm_or_si128(r, _mm_slli_epi64(_mm_and_si128(x, alpha), 48));
        _mm_storel_epi64((__m128i *)(o + 4 * i), _mm_packus_epi16(r, r));
    }
    return i;
}
#else
static size_t classify_rgb2(const uint64_t *lut, const uint16_t *zg, const uint16_t *vg,
                            const uint8_t *S, size_t n, uint8_t *o)
{
    (void)lut, (void)zg, (void)vg, (void)S, (void)n, (void)o;
    return 0;
}

static size_t classify_rgb1(const uint64_t *lut, const uint16_t *zg, const uint16_t *vg,
                            const uint8_t *S, int nshade, size_t n, uint8_t *o)
{
    (void)lut, (void)zg, (void)vg, (void)S, (void)nshade, (void)n, (void)o;
    return 0;
}

static size_t classify_gray4(const uint32_t *lut, const uint16_t *zg, const uint16_t *vg,
                             const uint8_t *S, size_t n, uint8_t *o)
{
    (void)lut, (void)zg, (void)vg, (void)S, (void)n, (void)o;
    return 0;
}
#endif

void vw__classify_span(const vw__ctable *t, const uint16_t *vg, const uint8_t *S, size_t n,
                       uint8_t *o)
{
    if (t->lut1) {
        const uint32_t *lut = t->lut1;
        for (size_t i = classify_gray4(lut, t->zero_g, vg, S, n, o); i < n; i++) {
            uint32_t x = lut[vg[i]];
            o[2 * i] = scale_color(x >> 8, S[i]);
            o[2 * i + 1] = (uint8_t)x;
        }
    } else if (t->nshade == 1) {
        const uint64_t *lut = t->lut3;
        for (size_t i = classify_rgb2(lut, t->zero_g, vg, S, n, o); i < n; i++) {
            uint64_t x = lut[vg[i]];
            uint32_t s = S[i];
            o[4 * i] = scale_color((uint32_t)(x >> 8) & 0xffff, s);
            o[4 * i + 1] = scale_color((uint32_t)(x >> 24) & 0xffff, s);
            o[4 * i + 2] = scale_color((uint32_t)(x >> 40) & 0xffff, s);
            o[4 * i + 3] = (uint8_t)x;
        }
    } else {
        const uint64_t *lut = t->lut3;
        for (size_t i = classify_rgb1(lut, t->zero_g, vg, S, 3, n, o); i < n; i++) {
            uint64_t x = lut[vg[i]];
            o[4 * i] = scale_color((uint32_t)(x >> 8) & 0xffff, S[3 * i]);
            o[4 * i + 1] = scale_color((uint32_t)(x >> 24) & 0xffff, S[3 * i + 1]);
            o[4 * i + 2] = scale_color((uint32_t)(x >> 40) & 0xffff, S[3 * i + 2]);
            o[4 * i + 3] = (uint8_t)x;
        }
    }
}

typedef struct classify_job {
    const vw_shaded *sh;
    uint8_t *out;
    const vw__ctable *tab;
    uint16_t *normal; /* the camera mode's codes out, or NULL */
} classify_job;

static void classify_range(void *arg, size_t b, size_t e, int worker)
{
    const classify_job *job = arg;
    size_t vb = (size_t)job->sh->color + 1, ns = (size_t)job->sh->nshade;
    (void)worker;
    vw__classify_span(job->tab, job->sh->vg + b, job->sh->shade + b * ns, e - b,
                      job->out + b * vb);
    if (job->normal) /* a transparent voxel has no normal, as in the one-stage path */
        for (size_t i = b; i < e; i++)
            job->normal[i] = job->out[i * vb + vb - 1] ? job->sh->normal[i] : 0;
}

static uint32_t color_fixed(double c, double smax)
{
    double K = c * smax * 256.0 + 0.5;
    return K > 65535 ? 65535 : (uint32_t)K;
}

/* A squared gradient magnitude m2 below which the shader's q_g (255
 * sqrt(|grad|) + 0.5 truncated, |grad| = m2 / sqrt(m2) clamped to 1: q_g
 * is about 255 m2^(1/4)) is below g for certain: ((g - 1/2) / 255)^4, less
 * 1e-3 relative, a margin far above the float rounding of the chain (a
 * few 1e-7); a voxel above it gets its exact q_g.  0 for g = 0 (never
 * below), infinity for g = 256 (a zero row: every finite m2). */
static float zero_m2(int g)
{
    if (g == 0)
        return 0.0f;
    if (g >= 256)
        return INFINITY;
    double t = (g - 0.5) / 255.0;
    t *= t;
    return (float)(t * t * (1.0 - 1e-3));
}

typedef struct table_job {
    vw__ctable *tab;
    const vw_transfer *t;
    double shade_max;
    uint8_t dark[256]; /* per row: a cell at or above zero_g with color 0 */
} table_job;

/* Rows qf of the table (a row's 256 cells own 32 bytes of `colored`, so
 * rows can be filled by different workers). */
static void table_rows(void *arg, size_t b, size_t e, int worker)
{
    table_job *job = arg;
    vw__ctable *tab = job->tab;
    (void)worker;
    for (size_t qf = b; qf < e; qf++) {
        int first = 256; /* the row's first nonzero cell */
        for (int qg = 0; qg < 256; qg++) {
            double a, c[3];
            vw_transfer_eval(job->t, vw__dequant_value((int)qf), vw__dequant_grad(qg), &a, c);
            uint32_t a8 = (uint32_t)(a * 255.0 + 0.5);
            size_t cell = qf << 8 | (size_t)qg;
            uint64_t K;
            if (tab->lut1) {
                double lum = 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
                tab->lut1[cell] = color_fixed(lum, job->shade_max) << 8 | a8;
                K = tab->lut1[cell] >> 8;
            } else {
                tab->lut3[cell] = (uint64_t)color_fixed(c[2], job->shade_max) << 40 |
                                  (uint64_t)color_fixed(c[1], job->shade_max) << 24 |
                                  (uint64_t)color_fixed(c[0], job->shade_max) << 8 | a8;
                K = tab->lut3[cell] >> 8;
            }
            if (K)
                tab->colored[cell >> 3] |= (uint8_t)(1u << (cell & 7));
            if (first == 256 && (tab->lut1 ? tab->lut1[cell] != 0 : tab->lut3[cell] != 0))
                first = qg;
        }
        tab->zero_g[qf] = (uint16_t)first;
        tab->zero_m2[qf] = zero_m2(first);
        for (int qg = first; qg < 256 && !job->dark[qf]; qg++)
            job->dark[qf] = !vw__bit(tab->colored, (unsigned)(qf << 8 | (size_t)qg));
    }
}

/* Fills the 65536-cell table: cell (q_f, q_g) = the direct formula at the
 * cell's value and gradient, color pre-scaled by S_max (so that color byte
 * = K * S_byte / 256).  Threads: the context's. */
int vw__ctable_new(vw_ctx *ctx, vw__ctable *tab, const vw_transfer *t, double shade_max,
                   int color, int nshade)
{
    memset(tab, 0, sizeof *tab);
    tab->nshade = nshade;
    if (color == 1)
        tab->lut1 = vw__malloc(ctx, 65536 * sizeof *tab->lut1);
    else
        tab->lut3 = vw__malloc(ctx, 65536 * sizeof *tab->lut3);
    tab->colored = (tab->lut1 || tab->lut3) ? vw__calloc(ctx, 65536 / 8, 1) : NULL;
    if (!tab->colored) {
        vw__ctable_free(ctx, tab);
        return ctx->status;
    }
    table_job job = { tab, t, shade_max, { 0 } };
    vw__parallel_for(ctx, 0, 256, 16, table_rows, &job);
    for (int qf = 0; qf < 256; qf++)
        tab->dark |= job.dark[qf];
    return VW_OK;
}

int vw__ctable_row_zero(const vw__ctable *t, const float *f, size_t n)
{
    size_t i = 0;
#if defined(__SSE2__) && !defined(VW_NO_SIMD)
    /* q_f of four voxels as the shader's SIMD path forms it (== vw__quant_value) */
    const __m128 c255 = _mm_set1_ps(255.0f), half = _mm_set1_ps(0.5f);
    const uint16_t *zg = t->zero_g;
    for (; i + 4 <= n; i += 4) {
        __m128i q = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(_mm_loadu_ps(f + i), c255), half));
        q = _mm_packs_epi32(q, q);
        unsigned b = (unsigned)_mm_cvtsi128_si32(_mm_packus_epi16(q, q));
        if ((zg[b & 255] & zg[(b >> 8) & 255] & zg[(b >> 16) & 255] & zg[b >> 24]) < 256)
            return 0;
    }
#endif
    for (; i < n; i++)
        if (t->zero_g[vw__quant_value(f[i])] < 256)
            return 0;
    return 1;
}

void vw__ctable_free(vw_ctx *ctx, vw__ctable *tab)
{
    vw__free(ctx, tab->lut1);
    vw__free(ctx, tab->lut3);
    vw__free(ctx, tab->colored);
    tab->lut1 = NULL;
    tab->lut3 = NULL;
    tab->colored = NULL;
}

typedef struct unpack_job {
    uint8_t *data;
    float *alpha;
    int stride;
    int to_float;
} unpack_job;

static void unpack_range(void *arg, size_t b, size_t e, int worker)
{
    const unpack_job *job = arg;
    (void)worker;
    for (size_t n = b; n < e; n++) {
        uint8_t *p = job->data + n * (size_t)job->stride + (size_t)job->stride - 1;
        if (job->to_float) {
            job->alpha[n] = *p;
        } else {
            float v = job->alpha[n] + 0.5f;
            *p = (uint8_t)(v < 0 ? 0 : v > 255 ? 255 : v);
        }
    }
}

/* Section 5.2: blur the opacities only, leaving the colors sharp. */
int vw__blur_opacity(vw_ctx *ctx, vw_classified *cv, double sigma)
{
    vw_volume *a, *b;
    int st = vw_volume_new(ctx, &a, cv->dim, VW_F32);
    if (st)
        return st;
    memcpy(a->spacing, cv->spacing, sizeof a->spacing);
    size_t count = vw_volume_count(a);
    unpack_job job = { cv->data, a->data, cv->color + 1, 1 };
    vw__parallel_for(ctx, 0, count, 65536, unpack_range, &job);
    st = vw_volume_blur(ctx, &b, a, sigma);
    vw_volume_free(a);
    if (st)
        return st;
    job.alpha = b->data;
    job.to_float = 0;
    vw__parallel_for(ctx, 0, count, 65536, unpack_range, &job);
    vw_volume_free(b);
    return VW_OK;
}

int vw__transfer_uses_sigma(const vw_transfer *t)
{
    int any = t->nopacity > 0 && t->opacity_unit == VW_UNIT_SIGMA;
    for (int n = 0; n < t->niso && n < VW_MAX_ISO; n++)
        any |= t->iso[n].unit == VW_UNIT_SIGMA;
    for (int n = 0; n < t->ntissue && n < VW_MAX_TISSUE; n++)
        any |= t->tissue[n].unit == VW_UNIT_SIGMA;
    return any;
}

int vw__transfer_uses_gmax(const vw_transfer *t)
{
    return t->ntissue > 0 || (t->nopacity > 0 && t->ngradient > 0);
}

int vw__transfer_prepare(vw_ctx *ctx, vw_transfer *t, const vw_transfer *tin,
                         const vw_prep_info *info, double blur)
{
    int st = vw_transfer_resolve(ctx, t, tin, info);
    if (st)
        return vw__err_prefix(ctx, "classifying");
    if (!(blur >= 0 && blur <= 64))
        return vw__err(ctx, VW_ERR_ARG, "classifying: opacity blur sigma %g must be 0..64",
                       blur);
    return VW_OK;
}

int vw_shaded_classify(vw_ctx *ctx, vw_classified **cv, const vw_shaded *sh,
                       const vw_transfer *tin, double blur)
{
    vw_transfer t;
    int st = vw__transfer_prepare(ctx, &t, tin, sh->have_info ? &sh->info : NULL, blur);
    if (st)
        return st;
    if (t.gradient_max == 0)
        t.gradient_max = vw_shaded_gradient_max(sh);
    vw_classified *c = *cv;
    if (c && (memcmp(c->dim, sh->dim, sizeof c->dim) != 0 || c->color != sh->color))
        return vw__err(ctx, VW_ERR_ARG, "classifying: the given classified volume does not "
                       "match the shaded volume's dimensions and color");
    vw__ctable tab;
    if (vw__ctable_new(ctx, &tab, &t, sh->shade_max, sh->color, sh->nshade))
        return vw__err_prefix(ctx, "classifying");
    if (!c && (st = vw_classified_new(ctx, &c, sh->dim, sh->spacing, sh->color))) {
        vw__ctable_free(ctx, &tab);
        return vw__err_prefix(ctx, "classifying");
    }
    if (sh->normal) {
        /* the camera mode: unshaded colors and the normal plane */
        if ((st = vw_classified_add_normals(c))) {
            /* the message is in the volume's context */
            if (c->ctx != ctx)
                vw__err(ctx, st, "classifying: %s", vw_ctx_error(c->ctx));
            else
                vw__err_prefix(ctx, "classifying");
            vw__ctable_free(ctx, &tab);
            if (!*cv)
                vw_classified_free(c);
            return st;
        }
    } else {
        /* a shaded store (the baked mode): a camera-mode volume given to be
         * overwritten loses its normals, which would shade it a second time */
        vw__free(c->ctx, c->normal);
        c->normal = NULL;
    }
    classify_job job = { sh, c->data, &tab, c->normal };
    vw__parallel_for(ctx, 0, sh->dim[0] * sh->dim[1] * sh->dim[2], 65536, classify_range, &job);
    vw__ctable_free(ctx, &tab);
    if (blur > 0 && (st = vw__blur_opacity(ctx, c, blur))) {
        if (!*cv)
            vw_classified_free(c);
        return vw__err_prefix(ctx, "classifying");
    }
    *cv = c;
    return VW_OK;
}
