/* shearwarp_persp.c - a perspective frame of the shear-warp renderer:
 * factor the camera (factor_persp.c), build the per-view opacity tables
 * (one per sample-spacing ratio) and the camera mode's shading table,
 * composite (composite_persp.c), warp (warp_persp.c).  Its buffers grow
 * to the largest frame and are kept, as the orthographic path's are.
 *
 * The camera mode shades every voxel for the central viewing direction
 * (the specular term's eye vector and the depth cue's planes are those
 * of the orthographic view with the same angles), as the ray caster does
 * in perspective: the two renderers agree, and the highlights do not
 * follow the eye's per-voxel direction. */
#include "camera.h"
#include "persp.h"

#include <math.h>
#include <string.h>

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#define VW_SSE2 1
#endif

struct vw__swp {
    float *img;
    size_t img_floats;
    int16_t *fix;
    size_t fix_samples;
    int32_t *rows;
    size_t rows_cap;     /* int32 items: row_lo and row_hi */
    char *scratch;
    size_t scratch_bytes, scratch_all;
    /* VW__PERSP_TABLES x (256 alphas, 256 cscales), then the same per
     * alpha as (cscale x 3, alpha) for RGB and as (cscale, alpha) for
     * gray (vw__pcomposite_job's tab, tab4, tab2) */
    float *tab;
    vw__lit_buf lit;     /* the camera mode's shading table and its cache */
};

void vw__swp_free(vw_ctx *ctx, vw__swp *s)
{
    if (!s)
        return;
    vw__free(ctx, s->img);
    vw__free(ctx, s->fix);
    vw__free(ctx, s->rows);
    vw__free(ctx, s->scratch);
    vw__free(ctx, s->tab);
    vw__lit_buf_free(ctx, &s->lit);
    vw__free(ctx, s);
}

/* Grows *p to hold n items of `size` bytes (*cap counts items), with an
 * eighth to spare, since a turn's views need slightly different sizes.
 * Every buffer is rewritten each frame, so nothing is copied. */
static int grow(vw_ctx *ctx, void **p, size_t *cap, size_t n, size_t size)
{
    if (n <= *cap)
        return VW_OK;
    size_t bytes;
    if (n <= SIZE_MAX - n / 8)
        n += n / 8;
    if (!vw__mul(n, size, &bytes))
        return vw__err(ctx, VW_ERR_LIMIT, "perspective shear-warp: buffer too large");
    vw__free(ctx, *p);
    *cap = 0;
    if (!(*p = vw__malloc(ctx, bytes)))
        return vw__err_prefix(ctx, "perspective shear-warp: allocating its buffers");
    *cap = n;
    return VW_OK;
}

/* exp(z) = 2^k exp(d), z = k ln 2 + d, |d| <= ln 2 / 2 (ln 2 in two
 * parts, so that d is exact to rounding), exp(d) by its Taylor series to
 * d^13 / 13! (the rest below 2e-16), 2^k from the exponent bits.  The
 * SSE2 lanes do the plain-C operations in their order: the same bits
 * either way. */
/* 1 / m!, the Taylor coefficients of exp */
static const double taylor[14] = {
    1.0, 1.0, 1.0 / 2, 1.0 / 6, 1.0 / 24, 1.0 / 120, 1.0 / 720, 1.0 / 5040, 1.0 / 40320,
    1.0 / 362880, 1.0 / 3628800, 1.0 / 39916800, 1.0 / 479001600, 1.0 / 6227020800.0,
};

void vw__one_minus_exp(double *y, const double *x, double r, int n)
{
    const double ln2hi = 0x1.62e42fee00000p-1, ln2lo = 0x1.a39ef35793c76p-33;
    const double inv_ln2 = 0x1.71547652b82fep0, shift = 0x1.8p52;
    int i = 0;
#ifdef VW_SSE2
    const __m128d R = _mm_set1_pd(r), IL = _mm_set1_pd(inv_ln2), SH = _mm_set1_pd(shift),
                  H = _mm_set1_pd(ln2hi), L = _mm_set1_pd(ln2lo), one = _mm_set1_pd(1.0),
                  LO = _mm_set1_pd(-700.0);
    for (; i + 2 <= n; i += 2) {
        __m128d z = _mm_max_pd(_mm_mul_pd(R, _mm_loadu_pd(x + i)), LO);
        __m128d kd = _mm_sub_pd(_mm_add_pd(_mm_mul_pd(z, IL), SH), SH); /* round(z / ln 2) */
        __m128d d = _mm_sub_pd(_mm_sub_pd(z, _mm_mul_pd(kd, H)), _mm_mul_pd(kd, L));
        __m128d p = _mm_set1_pd(taylor[13]);
#pragma GCC unroll 13
        for (int m = 12; m >= 0; m--)
            p = _mm_add_pd(_mm_mul_pd(p, d), _mm_set1_pd(taylor[m]));
        __m128i k = _mm_cvttpd_epi32(kd);
        __m128i e = _mm_slli_epi64(_mm_unpacklo_epi32(_mm_add_epi32(k, _mm_set1_epi32(1023)),
                                                      _mm_setzero_si128()), 52);
        _mm_storeu_pd(y + i, _mm_sub_pd(one, _mm_mul_pd(p, _mm_castsi128_pd(e))));
    }
#endif
    for (; i < n; i++) {
        double z = r * x[i];
        z = z < -700.0 ? -700.0 : z; /* (_mm_max_pd(z, -700)) */
        double kd = (z * inv_ln2 + shift) - shift;
        double d = (z - kd * ln2hi) - kd * ln2lo;
        double p = taylor[13];
        for (int m = 12; m >= 0; m--)
            p = p * d + taylor[m];
        uint64_t bits = (uint64_t)((int64_t)kd + 1023) << 52;
        double two_k;
        memcpy(&two_k, &bits, sizeof two_k);
        y[i] = 1 - p * two_k;
    }
}

int vw__shearwarp_persp(vw_ctx *ctx, vw__swp **state, const vw_rle *rle, vw_image *out,
                        const vw_view *view, const vw_render_opts *opts)
{
    double M[3][4], P[3][4], eye[3];
    int st = vw_view_matrix(ctx, M, view, rle->dim, rle->spacing);
    if (st != VW_OK)
        return st;
    st = vw_view_perspective(ctx, P, eye, view, rle->dim, rle->spacing);
    if (st != VW_OK)
        return st;
    vw__pfactor f;
    st = vw__factor_persp(ctx, &f, P, eye, rle->dim, rle->spacing);
    if (st != VW_OK)
        return st;
    if (!*state && !(*state = vw__calloc(ctx, 1, sizeof **state)))
        return vw__err_prefix(ctx, "perspective shear-warp");
    vw__swp *s = *state;
    const int nc = rle->color + 1, threads = vw__threads(ctx, opts->threads);
    const size_t ni = rle->axis[f.axis].ni;
    size_t W = (size_t)f.width, H = (size_t)f.height, floats, per;
    if (!vw__mul3(W, H, (size_t)nc, &floats))
        return vw__err(ctx, VW_ERR_LIMIT, "perspective shear-warp: intermediate image too large");
    per = vw__pcomposite_scratch(ni, nc, W);
    if (per > s->scratch_bytes)
        s->scratch_bytes = per;
    size_t tabs = (512 + 1024 + 512) * VW__PERSP_TABLES, have_tabs = s->tab ? tabs : 0;
    if ((st = grow(ctx, (void **)&s->img, &s->img_floats, floats, sizeof(float))) != VW_OK ||
        (st = grow(ctx, (void **)&s->fix, &s->fix_samples, vw__fix_samples(W, H),
                   sizeof(int16_t))) != VW_OK ||
        (st = grow(ctx, (void **)&s->rows, &s->rows_cap, 2 * H, sizeof(int32_t))) != VW_OK ||
        (st = grow(ctx, (void **)&s->scratch, &s->scratch_all,
                   s->scratch_bytes * (size_t)threads, 1)) != VW_OK ||
        (st = grow(ctx, (void **)&s->tab, &have_tabs, tabs, sizeof(float))) != VW_OK)
        return st;
    float *const tab4 = s->tab + 512 * VW__PERSP_TABLES,
                *const tab2 = tab4 + 1024 * VW__PERSP_TABLES;

    /* opacity correction per ratio L / L0 of the rays' slice spacing:
     * vw__opacity_tables' 1 - (1 - a / 255)^r as 1 - exp(r log1p(-a / 255))
     * (vw__one_minus_exp), the logarithms once (a pow() per entry cost
     * about as much as a small frame's warp) */
    int min_byte = vw__opacity_threshold(opts->min_opacity);
    if (min_byte < rle->min_byte)
        min_byte = rle->min_byte;
    double lg[256];
    for (int a = 0; a < 255; a++)
        lg[a] = log1p(-a / 255.0);
    lg[255] = 0; /* unused: a = 255 is opaque at every ratio */
    for (int t = 0; t < VW__PERSP_TABLES; t++) {
        double r = sqrt(f.qmin + (t + 0.5) * f.dq), al[256];
        vw__one_minus_exp(al, lg, r, 256);
        for (int a = 0; a < 256; a++) {
            double v = a <= min_byte ? 0.0 : a == 255 ? 1.0 : al[a];
            s->tab[512 * t + a] = (float)v;
            s->tab[512 * t + 256 + a] = (float)(v / 255.0);
            if (nc == 4) {
                float *t4 = tab4 + 1024 * t + 4 * a;
                t4[0] = t4[1] = t4[2] = (float)(v / 255.0);
                t4[3] = (float)v;
            } else {
                float *t2 = tab2 + 512 * t + 2 * a;
                t2[0] = (float)(v / 255.0);
                t2[1] = (float)v;
            }
        }
    }

    /* as the orthographic path: a transparent background keeps C and A */
    vw__fiximg fx = { .fix = s->fix, .lanes = opts->alpha ? nc : nc == 4 ? 4 : 1,
                      .W = f.width, .H = f.height, .alpha = opts->alpha != 0 };
    fx.fstride = (W + 2 * VW__PAD) * (size_t)fx.lanes;
    for (int c = 0; c < 3 && !fx.alpha; c++)
        fx.bg[c] = (float)(nc == 2 ? (opts->background[0] + opts->background[1] +
                                      opts->background[2]) / 3.0
                                   : opts->background[c]);
    vw__lit lit;
    vw__pcomposite_job job = {
        .ax = &rle->axis[f.axis], .f = &f, .nc = nc, .vb = rle->vbytes, .tab = s->tab,
        .tab4 = tab4, .tab2 = tab2,
        .early = (float)opts->early_termination, .img = s->img,
        .stride = W * (size_t)nc, .fx = &fx, .row_lo = s->rows, .row_hi = s->rows + H,
        .scratch = s->scratch, .scratch_bytes = s->scratch_bytes, .ctx = ctx,
    };
    if (rle->lit) {
        if ((st = vw__lit_view(ctx, &s->lit, "perspective shear-warp", &lit, &opts->lighting, M,
                               rle->dim, rle->spacing, rle->color, threads)) != VW_OK)
            return st;
        job.lit = &lit;
        job.cue_d0 = lit.d0;
        for (int a = 0; a < 3; a++)
            job.cue_step[a] = lit.dstep[f.perm[a]];
    }
    st = vw__pcomposite(&job, threads);
    if (st != VW_OK)
        return st;
    if (vw_ctx_interrupted(ctx))
        return vw__err(ctx, VW_ERR_INTERRUPTED, "shear-warp: interrupted");
    st = vw__warp_persp(ctx, out, &fx, &f, threads);
    if (st != VW_OK)
        return st;
    if (vw_ctx_interrupted(ctx))
        return vw__err(ctx, VW_ERR_INTERRUPTED, "shear-warp: interrupted");
    return VW_OK;
}
