/* shade.c - Phong shading of every voxel, equation 2 of the paper, and the
 * per-voxel store of section 5.1 (quantized value, quantized gradient
 * magnitude, shading factor) that classification then maps with one table
 * lookup per voxel. */
#include "pipeline.h"
#include "render_common.h"

#include <math.h>
#include <string.h>

void vw_shading_init(vw_shading *s)
{
    memset(s, 0, sizeof *s);
    for (int c = 0; c < 3; c++) {
        s->ambient[c] = 0.15;
        s->diffuse[c] = 0.7;
        s->specular[c] = 0.3;
    }
    s->shininess = 20;
    s->depth_cue[0] = 1;
    s->depth_cue[1] = 0;
    /* Upper left, in front of the reference viewer (eye (-1, 1, 2) with eye
     * x = object x, eye y = object z, eye z = object -y). */
    s->light[0] = -1;
    s->light[1] = -2;
    s->light[2] = 1;
    s->viewer[0] = 0;
    s->viewer[1] = -1;
    s->viewer[2] = 0;
    s->two_sided = 1;
}

static int unit3(const double in[3], double out[3])
{
    double n = sqrt(in[0] * in[0] + in[1] * in[1] + in[2] * in[2]);
    if (!(n > 0) || !isfinite(n))
        return -1;
    for (int a = 0; a < 3; a++)
        out[a] = in[a] / n;
    return 0;
}

int vw_shading_check(vw_ctx *ctx, const vw_shading *s)
{
    static const char *const names[3] = { "ambient", "diffuse", "specular" };
    const double *k[3] = { s->ambient, s->diffuse, s->specular };
    double u[3];
    for (int t = 0; t < 3; t++)
        for (int c = 0; c < 3; c++)
            if (!(k[t][c] >= 0 && k[t][c] <= 10))
                return vw__err(ctx, VW_ERR_ARG, "shading: %s coefficient %g must be 0..10",
                               names[t], k[t][c]);
    if (!(s->shininess >= 1 && s->shininess <= 1000))
        return vw__err(ctx, VW_ERR_ARG, "shading: shininess %g must be 1..1000", s->shininess);
    if (!(s->depth_cue[0] >= 0.1 && s->depth_cue[0] <= 100) ||
        !(s->depth_cue[1] >= 0 && s->depth_cue[1] <= 100))
        return vw__err(ctx, VW_ERR_ARG, "shading: depth cue k1 %g must be 0.1..100 and k2 %g "
                       "0..100", s->depth_cue[0], s->depth_cue[1]);
    if (unit3(s->light, u))
        return vw__err(ctx, VW_ERR_ARG, "shading: the light direction must be a nonzero "
                       "finite vector");
    if (unit3(s->viewer, u))
        return vw__err(ctx, VW_ERR_ARG, "shading: the viewer direction must be a nonzero "
                       "finite vector");
    return VW_OK;
}

/* H = (V + L) / |V + L|; if the light is exactly behind the viewer's
 * opposite (V = -L) there is no highlight direction: use V. */
static void halfway(const double l[3], const double v[3], double h[3])
{
    double s[3] = { l[0] + v[0], l[1] + v[1], l[2] + v[2] };
    if (unit3(s, h))
        memcpy(h, v, sizeof s);
}

void vw_shade(const vw_shading *s, const double n[3], double d, double S[3])
{
    double l[3], v[3], h[3];
    unit3(s->light, l);
    unit3(s->viewer, v);
    halfway(l, v, h);
    double nn[3] = { n[0], n[1], n[2] };
    int zero = n[0] == 0 && n[1] == 0 && n[2] == 0;
    if (s->two_sided && nn[0] * v[0] + nn[1] * v[1] + nn[2] * v[2] < 0)
        for (int a = 0; a < 3; a++)
            nn[a] = -nn[a];
    double nl = nn[0] * l[0] + nn[1] * l[1] + nn[2] * l[2];
    double nh = nn[0] * h[0] + nn[1] * h[1] + nn[2] * h[2];
    double diff = 0, spec = 0;
    if (!zero && nl > 0) {
        diff = nl;
        spec = nh > 0 ? pow(nh, s->shininess) : 0;
    }
    double cue = 1.0 / (s->depth_cue[0] + s->depth_cue[1] * d);
    for (int c = 0; c < 3; c++)
        S[c] = s->ambient[c] + cue * (s->diffuse[c] * diff + s->specular[c] * spec);
}

/* ---- the fast path: rows of voxels ---- */

/* q_g of a squared gradient magnitude (documented with vw_shaded); also
 * the normal's 1/|grad| for the caller. */
static inline int grad_index(float m2, float *inv_out)
{
    if (!(m2 > 1e-20f)) {
        *inv_out = 0.0f;
        return 0;
    }
    float inv = 1.0f / sqrtf(m2), m = m2 * inv;
    *inv_out = inv;
    return (int)(255.0f * sqrtf(m < 1.0f ? m : 1.0f) + 0.5f);
}

/* Voxels [i0, i1) of a row, one at a time: the reference the SIMD path
 * must reproduce bit for bit.  Everything the loop reads is copied into
 * locals first: the stores through uint8_t / uint16_t pointers may alias
 * any object, so reading sd fields inside the loop would reload them for
 * every voxel. */
static void shade_span(const vw__shader *sd, const float *gx, const float *gy, const float *gz,
                       const float *row, size_t i0, size_t i1, float drow, uint16_t *vg,
                       uint8_t *out, size_t *hist, const vw__ctable *tab)
{
    const float l0 = sd->l[0], l1 = sd->l[1], l2 = sd->l[2];
    const float h0 = sd->h[0], h1 = sd->h[1], h2 = sd->h[2];
    const float v0 = sd->v[0], v1 = sd->v[1], v2 = sd->v[2];
    const float k1 = sd->k1, k2 = sd->k2, di = sd->dstep[0], tb = sd->to_byte;
    const int nch = sd->nch, two = sd->two_sided;
    const float *spec_tab = sd->spec;
    float A[3], D[3], K[3];
    for (int c = 0; c < nch; c++) {
        A[c] = sd->ka[c] * tb + 0.5f; /* + 0.5: rounding */
        D[c] = sd->kd[c] * tb;
        K[c] = sd->ks[c] * tb;
    }
    const float cue0 = 1.0f / k1;
    const float *zm2 = tab && !hist ? tab->zero_m2 : NULL;
    for (size_t i = i0; i < i1; i++) {
        float x = gx[i], y = gy[i], z = gz[i];
        float inv, diff = 0.0f, spec = 0.0f, m2 = x * x + y * y + z * z;
        int qf = vw__quant_value(row[i]);
        if (zm2 && m2 < zm2[qf]) {
            /* cell (q_f, q_g) is 0 whatever q_g below zero_g, as is (q_f, 0) */
            vg[i] = (uint16_t)(qf << 8);
            for (int c = 0; c < nch; c++)
                out[(size_t)nch * i + c] = 0;
            continue;
        }
        int qg = grad_index(m2, &inv);
        if (inv > 0.0f) {
            /* N = -grad / |grad| (see vw_shading) */
            float n0 = -x * inv, n1 = -y * inv, n2 = -z * inv;
            float nl = n0 * l0 + n1 * l1 + n2 * l2;
            float nh = n0 * h0 + n1 * h1 + n2 * h2;
            if (two && n0 * v0 + n1 * v1 + n2 * v2 < 0.0f) {
                nl = -nl;
                nh = -nh;
            }
            if (nl > 0.0f) {
                diff = nl;
                spec = nh > 0.0f ? spec_tab[(int)(fminf(nh, 1.0f) * VW__SPEC_N + 0.5f)] : 0.0f;
            }
        }
        if (hist)
            hist[qg]++;
        vg[i] = (uint16_t)(qf << 8 | qg);
        if (tab && vw__ctable_colorless(tab, vg[i])) {
            for (int c = 0; c < nch; c++)
                out[(size_t)nch * i + c] = 0;
            continue;
        }
        float cue = k2 == 0.0f ? cue0 : 1.0f / (k1 + k2 * (drow + di * (float)i));
        for (int c = 0; c < nch; c++) {
            int q = (int)(A[c] + cue * (D[c] * diff + K[c] * spec));
            out[(size_t)nch * i + c] = (uint8_t)(q > 255 ? 255 : q);
        }
    }
}

void vw__shade_row_ref(const vw__shader *sd, const float *gx, const float *gy, const float *gz,
                       const float *row, size_t nx, float drow, uint16_t *vg, uint8_t *out,
                       size_t *hist)
{
    shade_span(sd, gx, gy, gz, row, 0, nx, drow, vg, out, hist, NULL);
}

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>

/* Four voxels at a time with the same operations in the same order as
 * shade_span (SSE2 sqrt and division are correctly rounded like their
 * scalar forms; no fused multiply-add), so the bytes are the same. */
void vw__shade_row(const vw__shader *sd, const float *gx, const float *gy, const float *gz,
                   const float *row, size_t nx, float drow, uint16_t *vg, uint8_t *out,
                   size_t *hist, const vw__ctable *tab)
{
    const __m128 l0 = _mm_set1_ps(sd->l[0]), l1 = _mm_set1_ps(sd->l[1]),
                 l2 = _mm_set1_ps(sd->l[2]);
    const __m128 h0 = _mm_set1_ps(sd->h[0]), h1 = _mm_set1_ps(sd->h[1]),
                 h2 = _mm_set1_ps(sd->h[2]);
    const __m128 v0 = _mm_set1_ps(sd->v[0]), v1 = _mm_set1_ps(sd->v[1]),
                 v2 = _mm_set1_ps(sd->v[2]);
    const __m128 zero = _mm_setzero_ps(), one = _mm_set1_ps(1.0f), half = _mm_set1_ps(0.5f);
    const __m128 tiny = _mm_set1_ps(1e-20f), c255 = _mm_set1_ps(255.0f);
    const __m128 specn = _mm_set1_ps((float)VW__SPEC_N);
    const __m128 sign = _mm_set1_ps(-0.0f);
    const __m128 k1 = _mm_set1_ps(sd->k1), k2 = _mm_set1_ps(sd->k2),
                 di = _mm_set1_ps(sd->dstep[0]), dr = _mm_set1_ps(drow);
    const int nch = sd->nch, two = sd->two_sided, cue_const = sd->k2 == 0.0f;
    const float *spec_tab = sd->spec;
    const float tb = sd->to_byte;
    __m128 A[3], D[3], K[3];
    for (int c = 0; c < nch; c++) {
        A[c] = _mm_set1_ps(sd->ka[c] * tb + 0.5f);
        D[c] = _mm_set1_ps(sd->kd[c] * tb);
        K[c] = _mm_set1_ps(sd->ks[c] * tb);
    }
    const __m128 cue0 = _mm_set1_ps(1.0f / sd->k1);
    /* (a local: stores may alias) only when it tells more than zm2 */
    const uint8_t *colored = tab && (tab->dark || hist) ? tab->colored : NULL;
    const float *zm2 = tab && !hist ? tab->zero_m2 : NULL;
    static const uint8_t zeros[12];
    size_t n4 = nx & ~(size_t)3, i = 0;
    for (; i < n4; i += 4) {
        __m128 x = _mm_loadu_ps(gx + i), y = _mm_loadu_ps(gy + i), z = _mm_loadu_ps(gz + i);
        __m128 m2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)), _mm_mul_ps(z, z));
        /* q_f clamped to 0..255 as vw__quant_value: bytes 0..3, and << 8 */
        __m128i qf = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(_mm_loadu_ps(row + i), c255), half));
        qf = _mm_packs_epi32(qf, qf);
        qf = _mm_packus_epi16(qf, qf);
        __m128i qf16 = _mm_unpacklo_epi8(_mm_setzero_si128(), qf);
        if (zm2) {
            unsigned b = (unsigned)_mm_cvtsi128_si32(qf);
            __m128 t = _mm_setr_ps(zm2[b & 255], zm2[(b >> 8) & 255], zm2[(b >> 16) & 255],
                                   zm2[b >> 24]);
            if (_mm_movemask_ps(_mm_cmplt_ps(m2, t)) == 15) {
                /* all four classify to 0 (see shade_span): no roots, no shading */
                _mm_storel_epi64((__m128i *)(vg + i), qf16);
                if (nch == 1)
                    memcpy(out + i, zeros, 4);
                else
                    memcpy(out + 3 * i, zeros, 12);
                continue;
            }
        }
        __m128 ok = _mm_cmpgt_ps(m2, tiny);
        __m128 inv = _mm_and_ps(ok, _mm_div_ps(one, _mm_sqrt_ps(m2)));
        __m128 m = _mm_min_ps(_mm_mul_ps(m2, inv), one);
        __m128i qg = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(c255, _mm_sqrt_ps(m)), half));
        qg = _mm_and_si128(qg, _mm_castps_si128(ok));
        __m128i v16 = _mm_or_si128(qf16, _mm_packs_epi32(qg, qg)); /* q_f << 8 | q_g */
        _mm_storel_epi64((__m128i *)(vg + i), v16);
        if (hist) {
            int q[4];
            _mm_storeu_si128((__m128i *)q, qg);
            hist[q[0]]++, hist[q[1]]++, hist[q[2]]++, hist[q[3]]++;
        }
        if (colored && !(vw__bit(colored, (unsigned)_mm_extract_epi16(v16, 0)) |
                         vw__bit(colored, (unsigned)_mm_extract_epi16(v16, 1)) |
                         vw__bit(colored, (unsigned)_mm_extract_epi16(v16, 2)) |
                         vw__bit(colored, (unsigned)_mm_extract_epi16(v16, 3)))) {
            if (nch == 1)
                memcpy(out + i, zeros, 4);
            else
                memcpy(out + 3 * i, zeros, 12);
            continue;
        }
        __m128 n0 = _mm_mul_ps(_mm_xor_ps(x, sign), inv), n1 = _mm_mul_ps(_mm_xor_ps(y, sign), inv),
               n2 = _mm_mul_ps(_mm_xor_ps(z, sign), inv);
        __m128 nl = _mm_add_ps(_mm_add_ps(_mm_mul_ps(n0, l0), _mm_mul_ps(n1, l1)),
                               _mm_mul_ps(n2, l2));
        __m128 nh = _mm_add_ps(_mm_add_ps(_mm_mul_ps(n0, h0), _mm_mul_ps(n1, h1)),
                               _mm_mul_ps(n2, h2));
        if (two) {
            __m128 nv = _mm_add_ps(_mm_add_ps(_mm_mul_ps(n0, v0), _mm_mul_ps(n1, v1)),
                                   _mm_mul_ps(n2, v2));
            __m128 flip = _mm_and_ps(_mm_cmplt_ps(nv, zero), sign);
            nl = _mm_xor_ps(nl, flip);
            nh = _mm_xor_ps(nh, flip);
        }
        /* inv = 0 (zero gradient) gives nl = nh = 0: no diffuse, no specular */
        __m128 lit = _mm_cmpgt_ps(nl, zero);
        __m128 diff = _mm_and_ps(lit, nl);
        __m128 shine = _mm_and_ps(lit, _mm_cmpgt_ps(nh, zero));
        /* (N.H)^n from the table where lit and nh > 0, else 0: the index
         * of max(nh, 0) is always in the table, so load all four lanes
         * (no branch per lane) and mask */
        __m128i si = _mm_cvttps_epi32(
            _mm_add_ps(_mm_mul_ps(_mm_min_ps(_mm_max_ps(nh, zero), one), specn), half));
        int i0 = _mm_cvtsi128_si32(si), i1 = _mm_cvtsi128_si32(_mm_shuffle_epi32(si, 0x55)),
            i2 = _mm_cvtsi128_si32(_mm_shuffle_epi32(si, 0xaa)),
            i3 = _mm_cvtsi128_si32(_mm_shuffle_epi32(si, 0xff));
        __m128 spec = _mm_and_ps(shine, _mm_setr_ps(spec_tab[i0], spec_tab[i1], spec_tab[i2],
                                                    spec_tab[i3]));
        __m128 cue = cue0;
        if (!cue_const) {
            __m128 fi = _mm_cvtepi32_ps(_mm_setr_epi32((int)i, (int)i + 1, (int)i + 2, (int)i + 3));
            cue = _mm_div_ps(one, _mm_add_ps(k1, _mm_mul_ps(k2, _mm_add_ps(dr, _mm_mul_ps(di, fi)))));
        }
        if (nch == 1) {
            __m128i q = _mm_cvttps_epi32(_mm_add_ps(
                A[0], _mm_mul_ps(cue, _mm_add_ps(_mm_mul_ps(D[0], diff), _mm_mul_ps(K[0], spec)))));
            q = _mm_packs_epi32(q, q);
            q = _mm_packus_epi16(q, q);
            int w = _mm_cvtsi128_si32(q);
            memcpy(out + i, &w, 4);
        } else {
            int qc[3][4];
            for (int c = 0; c < 3; c++)
                _mm_storeu_si128((__m128i *)qc[c], _mm_cvttps_epi32(_mm_add_ps(
                    A[c], _mm_mul_ps(cue, _mm_add_ps(_mm_mul_ps(D[c], diff),
                                                     _mm_mul_ps(K[c], spec))))));
            for (int t = 0; t < 4; t++)
                for (int c = 0; c < 3; c++)
                    out[3 * (i + (size_t)t) + (size_t)c] =
                        (uint8_t)(qc[c][t] > 255 ? 255 : qc[c][t]);
        }
    }
    shade_span(sd, gx, gy, gz, row, i, nx, drow, vg, out, hist, tab);
}

void vw__gradient_hist_row(const float *gx, const float *gy, const float *gz, size_t nx,
                           size_t *hist)
{
    const __m128 one = _mm_set1_ps(1.0f), half = _mm_set1_ps(0.5f);
    const __m128 tiny = _mm_set1_ps(1e-20f), c255 = _mm_set1_ps(255.0f);
    size_t n4 = nx & ~(size_t)3, i = 0;
    for (; i < n4; i += 4) {
        __m128 x = _mm_loadu_ps(gx + i), y = _mm_loadu_ps(gy + i), z = _mm_loadu_ps(gz + i);
        __m128 m2 = _mm_add_ps(_mm_add_ps(_mm_mul_ps(x, x), _mm_mul_ps(y, y)), _mm_mul_ps(z, z));
        __m128 ok = _mm_cmpgt_ps(m2, tiny);
        __m128 inv = _mm_and_ps(ok, _mm_div_ps(one, _mm_sqrt_ps(m2)));
        __m128 m = _mm_min_ps(_mm_mul_ps(m2, inv), one);
        __m128i qg = _mm_cvttps_epi32(_mm_add_ps(_mm_mul_ps(c255, _mm_sqrt_ps(m)), half));
        int q[4];
        _mm_storeu_si128((__m128i *)q, _mm_and_si128(qg, _mm_castps_si128(ok)));
        /* a counter array per lane: neighbours (often of equal q_g) do not
         * wait for each other's increment */
        hist[q[0]]++, hist[256 + q[1]]++, hist[512 + q[2]]++, hist[768 + q[3]]++;
    }
    for (; i < nx; i++) {
        float inv;
        hist[grad_index(gx[i] * gx[i] + gy[i] * gy[i] + gz[i] * gz[i], &inv)]++;
    }
}

#else

void vw__shade_row(const vw__shader *sd, const float *gx, const float *gy, const float *gz,
                   const float *row, size_t nx, float drow, uint16_t *vg, uint8_t *out,
                   size_t *hist, const vw__ctable *tab)
{
    shade_span(sd, gx, gy, gz, row, 0, nx, drow, vg, out, hist, tab);
}

void vw__gradient_hist_row(const float *gx, const float *gy, const float *gz, size_t nx,
                           size_t *hist)
{
    for (size_t i = 0; i < nx; i++) {
        float inv;
        hist[grad_index(gx[i] * gx[i] + gy[i] * gy[i] + gz[i] * gz[i], &inv)]++;
    }
}

#endif

/* The depth d of equation 2 as a linear function of the voxel index:
 * distance from the picture plane (perpendicular to the viewer direction),
 * 0 at the nearest voxel, 1 at the farthest. */
static void depth_plane(vw__shader *sd, const double v[3], const size_t dim[3],
                        const double sp[3])
{
    double d0, dstep[3];
    vw__depth_plane(v, dim, sp, &d0, dstep);
    sd->d0 = (float)d0;
    for (int a = 0; a < 3; a++)
        sd->dstep[a] = (float)dstep[a];
}

/* Channel coefficients used: gray = the mean of r, g, b; RGB with equal
 * coefficients per channel = one shading byte serves all three. */
static void setup_coefficients(vw__shader *sd, const vw_shading *s, int color)
{
    int same = 1;
    for (int c = 1; c < 3; c++)
        if (s->ambient[c] != s->ambient[0] || s->diffuse[c] != s->diffuse[0] ||
            s->specular[c] != s->specular[0])
            same = 0;
    int nch = color == 3 && !same ? 3 : 1;
    for (int c = 0; c < nch; c++) {
        const int k = nch == 3 ? c : 0;
        double ka = nch == 3 || same ? s->ambient[k]
                    : (s->ambient[0] + s->ambient[1] + s->ambient[2]) / 3;
        double kd = nch == 3 || same ? s->diffuse[k]
                    : (s->diffuse[0] + s->diffuse[1] + s->diffuse[2]) / 3;
        double ks = nch == 3 || same ? s->specular[k]
                    : (s->specular[0] + s->specular[1] + s->specular[2]) / 3;
        sd->ka[c] = (float)ka;
        sd->kd[c] = (float)kd;
        sd->ks[c] = (float)ks;
    }
    sd->nch = nch;
}

int vw__shader_init(vw_ctx *ctx, vw__shader *sd, const vw_shading *s, int color,
                    const size_t dim[3], const double spacing[3])
{
    if (color != 1 && color != 3)
        return vw__err(ctx, VW_ERR_ARG, "shading: color must be 1 (gray) or 3 (RGB), not %d",
                       color);
    int st = vw_shading_check(ctx, s);
    if (st)
        return st;
    memset(sd, 0, sizeof *sd);
    setup_coefficients(sd, s, color);
    double l[3], v[3], h[3], smin = fmin(spacing[0], fmin(spacing[1], spacing[2]));
    unit3(s->light, l);
    unit3(s->viewer, v);
    halfway(l, v, h);
    double smax = 0;
    for (int a = 0; a < 3; a++) {
        sd->gs[a] = (float)(smin / (2.0 * spacing[a]));
        sd->l[a] = (float)l[a];
        sd->v[a] = (float)v[a];
        sd->h[a] = (float)h[a];
    }
    for (int c = 0; c < sd->nch; c++)
        smax = fmax(smax, sd->ka[c] + (sd->kd[c] + sd->ks[c]) / s->depth_cue[0]);
    sd->shade_max = smax > 0 ? smax : 1.0;
    sd->to_byte = (float)(255.0 / sd->shade_max);
    sd->k1 = (float)s->depth_cue[0];
    sd->k2 = (float)s->depth_cue[1];
    sd->two_sided = s->two_sided;
    depth_plane(sd, v, dim, spacing);
    for (int t = 0; t <= VW__SPEC_N; t++)
        sd->spec[t] = (float)pow((double)t / VW__SPEC_N, s->shininess);
    return VW_OK;
}

/* ---- the store of section 5.1 ---- */

void vw__shading_unlit(const vw_shading *s, vw_shading *out)
{
    *out = *s;
    for (int c = 0; c < 3; c++) {
        out->ambient[c] = 1;
        out->diffuse[c] = out->specular[c] = 0;
    }
    out->depth_cue[0] = 1;
    out->depth_cue[1] = 0;
}

typedef struct shade_job {
    const vw_volume *f1;
    vw_shaded *sh;
    const vw__shader *sd;
    float *scratch;           /* 3 * nx floats per worker */
    size_t (*hist)[256];      /* per worker */
} shade_job;

static void shade_slices(void *arg, size_t k0, size_t k1, int worker)
{
    const shade_job *job = arg;
    const vw_shaded *sh = job->sh;
    const vw__shader *sd = job->sd;
    const size_t nx = sh->dim[0], ny = sh->dim[1], nz = sh->dim[2], slice = nx * ny;
    const float *f = job->f1->data;
    float *gx = job->scratch + (size_t)worker * 3 * nx, *gy = gx + nx, *gz = gy + nx;
    size_t *hist = job->hist[worker];
    for (size_t k = k0; k < k1; k++) {
        const float *z0 = f + k * slice;
        const float *zm = k == 0 ? z0 : z0 - slice, *zp = k + 1 >= nz ? z0 : z0 + slice;
        float cz = (k == 0 || k + 1 >= nz) ? 2.0f * sd->gs[2] : sd->gs[2];
        for (size_t j = 0; j < ny; j++) {
            size_t base = k * slice + j * nx;
            vw__gradient_row(zm, z0, zp, cz, nx, ny, j, sd->gs, gx, gy, gz);
            vw__shade_row(sd, gx, gy, gz, f + base, nx, vw__shader_depth(sd, j, k),
                          sh->vg + base, sh->shade + base * (size_t)sd->nch, hist, NULL);
            if (sh->normal) /* N = -grad f / |grad f|, as the slicer's */
                for (size_t i = 0; i < nx; i++)
                    sh->normal[base + i] = vw__normal_code(-gx[i], -gy[i], -gz[i]);
        }
    }
}

static int shaded_alloc(vw_ctx *ctx, vw_shaded **out, const vw_volume *f1, int color,
                        int nshade, int camera)
{
    size_t count = vw_volume_count(f1);
    vw_shaded *sh = vw__calloc(ctx, 1, sizeof *sh);
    if (!sh)
        return ctx->status;
    sh->ctx = ctx;
    sh->vg = vw__malloc(ctx, count * sizeof *sh->vg);
    sh->shade = sh->vg ? vw__calloc(ctx, count, (size_t)nshade) : NULL;
    if (sh->shade && camera)
        sh->normal = vw__malloc(ctx, count * sizeof *sh->normal);
    if (!sh->shade || (camera && !sh->normal)) {
        vw_shaded_free(sh);
        return ctx->status;
    }
    memcpy(sh->dim, f1->dim, sizeof sh->dim);
    memcpy(sh->spacing, f1->spacing, sizeof sh->spacing);
    sh->color = color;
    sh->nshade = nshade;
    *out = sh;
    return VW_OK;
}

int vw_shaded_new(vw_ctx *ctx, vw_shaded **out, const vw_volume *f1, const vw_prep_info *info,
                  const vw_shading *s, int color)
{
    return vw_shaded_new_lighting(ctx, out, f1, info, s, color, VW_LIGHTING_BAKED);
}

int vw_shaded_new_lighting(vw_ctx *ctx, vw_shaded **out, const vw_volume *f1,
                           const vw_prep_info *info, const vw_shading *shading, int color,
                           int lighting)
{
    *out = NULL;
    if (lighting != VW_LIGHTING_BAKED && lighting != VW_LIGHTING_CAMERA)
        return vw__err(ctx, VW_ERR_ARG, "shading: unknown lighting mode %d", lighting);
    int camera = lighting == VW_LIGHTING_CAMERA;
    vw_shading unlit;
    const vw_shading *s = shading;
    if (camera) { /* as vw_classify_volume's camera mode */
        vw__shading_unlit(shading, &unlit);
        s = &unlit;
    }
    if (f1->type != VW_F32)
        return vw__err(ctx, VW_ERR_ARG, "shading: needs the f32 output of vw_prep, not %s",
                       vw_type_name(f1->type));
    int threads = vw__threads(ctx, 0);
    shade_job *job = vw__calloc(ctx, 1, sizeof *job);
    vw__shader *sd = job ? vw__malloc(ctx, sizeof *sd) : NULL;
    if (!sd) {
        vw__free(ctx, job);
        return vw__err_prefix(ctx, "shading");
    }
    int st = vw__shader_init(ctx, sd, s, color, f1->dim, f1->spacing);
    if (st) {
        vw__free(ctx, sd);
        vw__free(ctx, job);
        return st;
    }
    st = shaded_alloc(ctx, out, f1, color, sd->nch, camera);
    job->scratch = st ? NULL : vw__malloc(ctx, (size_t)threads * 3 * f1->dim[0] * sizeof(float));
    job->hist = job->scratch ? vw__calloc(ctx, (size_t)threads, sizeof *job->hist) : NULL;
    if (!job->hist) {
        vw_shaded_free(*out);
        *out = NULL;
        vw__free(ctx, job->scratch);
        vw__free(ctx, sd);
        vw__free(ctx, job);
        return vw__err_prefix(ctx, "shading");
    }
    vw_shaded *sh = *out;
    if (info) {
        sh->info = *info;
        sh->have_info = 1;
    }
    sh->shade_max = sd->shade_max;
    job->f1 = f1;
    job->sh = sh;
    job->sd = sd;
    vw__parallel_for(ctx, threads, f1->dim[2], 1, shade_slices, job);
    for (int w = 0; w < threads; w++)
        for (int q = 0; q < 256; q++)
            sh->ghist[q] += job->hist[w][q];
    vw__free(ctx, job->hist);
    vw__free(ctx, job->scratch);
    vw__free(ctx, sd);
    vw__free(ctx, job);
    return VW_OK;
}

void vw_shaded_free(vw_shaded *sh)
{
    if (!sh)
        return;
    vw__free(sh->ctx, sh->vg);
    vw__free(sh->ctx, sh->shade);
    vw__free(sh->ctx, sh->normal);
    vw__free(sh->ctx, sh);
}

double vw__gradient_max(const size_t hist[256])
{
    /* the 99th percentile of the nonzero gradient magnitudes */
    size_t nonzero = 0, acc = 0;
    for (int q = 1; q < 256; q++)
        nonzero += hist[q];
    if (!nonzero)
        return 1.0;
    size_t want = (size_t)ceil(0.99 * (double)nonzero);
    for (int q = 1; q < 256; q++) {
        acc += hist[q];
        if (acc >= want)
            return vw__dequant_grad(q);
    }
    return 1.0;
}

double vw_shaded_gradient_max(const vw_shaded *sh) { return vw__gradient_max(sh->ghist); }

/* ---- the camera mode: lights, normal codes ---- */

static void set_light(vw_light *l, double x, double y, double z, double intensity)
{
    memset(l, 0, sizeof *l);
    l->dir[0] = x;
    l->dir[1] = y;
    l->dir[2] = z;
    l->color[0] = l->color[1] = l->color[2] = 1.0;
    l->intensity = intensity;
}

void vw_lighting_coefficients(vw_lighting *l, const vw_shading *s)
{
    memcpy(l->ambient, s->ambient, sizeof l->ambient);
    memcpy(l->diffuse, s->diffuse, sizeof l->diffuse);
    memcpy(l->specular, s->specular, sizeof l->specular);
    l->shininess = s->shininess;
    memcpy(l->depth_cue, s->depth_cue, sizeof l->depth_cue);
    l->two_sided = s->two_sided;
}

void vw_lighting_init(vw_lighting *l)
{
    vw_shading s;
    vw_shading_init(&s);
    memset(l, 0, sizeof *l);
    vw_lighting_coefficients(l, &s);
    /* the baked mode's default light, in the eye frame of every view */
    l->nlights = 1;
    set_light(&l->light[0], -1, 1, 2, 1.0);
}

int vw_lighting_preset(vw_ctx *ctx, vw_lighting *l, const char *name)
{
    if (name && strcmp(name, "headlight") == 0) {
        l->nlights = 1;
        set_light(&l->light[0], 0, 0, 1, 1.0);
    } else if (name && strcmp(name, "three-point") == 0) {
        /* key: upper left in front; fill: right, lower, weaker; back: behind
         * and above, rimming the silhouette */
        l->nlights = 3;
        set_light(&l->light[0], -1, 1, 2, 1.0);
        set_light(&l->light[1], 2, -0.5, 1.5, 0.4);
        set_light(&l->light[2], 0.5, 2, -1.5, 0.6);
    } else {
        return vw__err(ctx, VW_ERR_ARG, "lights: unknown preset '%s' (headlight, three-point)",
                       name ? name : "(null)");
    }
    return VW_OK;
}

int vw_lighting_check(vw_ctx *ctx, const vw_lighting *l)
{
    vw_shading s;
    vw_shading_init(&s);
    memcpy(s.ambient, l->ambient, sizeof s.ambient);
    memcpy(s.diffuse, l->diffuse, sizeof s.diffuse);
    memcpy(s.specular, l->specular, sizeof s.specular);
    s.shininess = l->shininess;
    memcpy(s.depth_cue, l->depth_cue, sizeof s.depth_cue);
    int st = vw_shading_check(ctx, &s);
    if (st)
        return st;
    if (l->nlights < 0 || l->nlights > VW_MAX_LIGHTS)
        return vw__err(ctx, VW_ERR_ARG, "lights: %d lights: at most %d", l->nlights,
                       VW_MAX_LIGHTS);
    for (int n = 0; n < l->nlights; n++) {
        const vw_light *L = &l->light[n];
        double u[3];
        if (unit3(L->dir, u))
            return vw__err(ctx, VW_ERR_ARG, "light %d: the direction must be a nonzero "
                           "finite vector", n + 1);
        if (!(L->intensity >= 0 && L->intensity <= 100))
            return vw__err(ctx, VW_ERR_ARG, "light %d: intensity %g must be 0..100", n + 1,
                           L->intensity);
        for (int c = 0; c < 3; c++)
            if (!(L->color[c] >= 0 && L->color[c] <= 1))
                return vw__err(ctx, VW_ERR_ARG, "light %d: color %g must be 0..1", n + 1,
                               L->color[c]);
    }
    return VW_OK;
}

uint16_t vw_normal_encode(const double n[3])
{
    return vw__normal_code((float)n[0], (float)n[1], (float)n[2]);
}

void vw_normal_decode(uint16_t code, double n[3])
{
    if (code == 0) {
        n[0] = n[1] = n[2] = 0;
        return;
    }
    float d[3];
    vw__normal_cell(code & 255, code >> 8, d);
    double v[3] = { d[0], d[1], d[2] };
    unit3(v, n);
}
