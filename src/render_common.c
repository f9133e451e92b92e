/* render_common.c - the rendering convention both renderers share (see
 * render_common.h and vw_raycast in voxwarp.h). */
#include "render_common.h"
#include "composite_span.h"

#include <math.h>
#include <string.h>

double vw__spacing_min(const double spacing[3])
{
    double l0 = spacing[0];
    for (int a = 1; a < 3; a++)
        if (spacing[a] < l0)
            l0 = spacing[a];
    return l0;
}

int vw__spacing_check(vw_ctx *ctx, int status, const double spacing[3])
{
    int lo = 0, hi = 0;
    for (int a = 0; a < 3; a++) {
        double s = spacing[a];
        if (!(s >= VW_SPACING_MIN && s <= VW_SPACING_MAX))
            return vw__err(ctx, status, "spacing %g along %c: must be in %g .. %g", s, "xyz"[a],
                           VW_SPACING_MIN, VW_SPACING_MAX);
        if (s < spacing[lo])
            lo = a;
        if (s > spacing[hi])
            hi = a;
    }
    if (spacing[hi] / spacing[lo] > VW_SPACING_RATIO_MAX)
        return vw__err(ctx, status, "spacing %g along %c is %g times the %g along %c: at most "
                       "%g times", spacing[hi], "xyz"[hi], spacing[hi] / spacing[lo],
                       spacing[lo], "xyz"[lo], VW_SPACING_RATIO_MAX);
    return VW_OK;
}

int vw__opacity_threshold(double min_opacity)
{
    int t = -1;
    for (int a = 0; a < 256; a++)
        if (a / 255.0 <= min_opacity)
            t = a;
    return t;
}

void vw__opacity_correct(double alpha[256], double cscale[256], double ratio, int min_byte)
{
    for (int a = 0; a < 256; a++) {
        alpha[a] = a <= min_byte ? 0.0 : 1.0 - pow(1.0 - a / 255.0, ratio);
        cscale[a] = alpha[a] / 255.0;
    }
}

void vw__opacity_tables(float alpha[256], float cscale[256], double ratio, int min_byte)
{
    double ad[256], cd[256];
    vw__opacity_correct(ad, cd, ratio, min_byte);
    for (int a = 0; a < 256; a++) {
        alpha[a] = (float)ad[a];
        cscale[a] = (float)cd[a];
    }
}

void vw_render_opts_init(vw_render_opts *opts)
{
    memset(opts, 0, sizeof *opts);
    opts->early_termination = 1.0;
    opts->min_opacity = 0.0;
    opts->step = 1.0;
    opts->rays_per_pixel = 1;
    vw_lighting_init(&opts->lighting);
}

int vw__render_opts_check(vw_ctx *ctx, const char *who, const vw_render_opts *o)
{
    if (!(o->early_termination > 0 && o->early_termination <= 1))
        return vw__err(ctx, VW_ERR_ARG, "%s: early termination %g: must be in (0, 1]", who,
                       o->early_termination);
    if (!(o->min_opacity >= 0 && o->min_opacity < 1))
        return vw__err(ctx, VW_ERR_ARG, "%s: minimum opacity %g: must be in [0, 1)", who,
                       o->min_opacity);
    for (int c = 0; c < 3; c++)
        if (!(o->background[c] >= 0 && o->background[c] <= 1))
            return vw__err(ctx, VW_ERR_ARG, "%s: background %g: must be in 0..1", who,
                           o->background[c]);
    return VW_OK;
}

void vw__depth_plane(const double v[3], const size_t dim[3], const double sp[3], double *d0,
                     double dstep[3])
{
    double dmin = INFINITY, dmax = -INFINITY;
    for (int c = 0; c < 8; c++) {
        double e = 0;
        for (int a = 0; a < 3; a++)
            e -= ((c >> a) & 1 ? (double)(dim[a] - 1) * sp[a] : 0.0) * v[a];
        dmin = fmin(dmin, e);
        dmax = fmax(dmax, e);
    }
    double span = dmax - dmin > 0 ? dmax - dmin : 1.0;
    *d0 = -dmin / span;
    for (int a = 0; a < 3; a++)
        dstep[a] = -v[a] * sp[a] / span;
}

/* ---- the camera mode's table ---- */

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#include <xmmintrin.h>
#define VW_SSE2 1
#endif

#ifdef VW_SSE2
#define LIT_V __m128
#define LIT_VW 4
#define LIT_SET1 _mm_set1_ps
#define LIT_LOAD _mm_loadu_ps
#define LIT_STORE _mm_storeu_ps
#define LIT_ADD _mm_add_ps
#define LIT_MUL _mm_mul_ps
#define LIT_MIN _mm_min_ps
#define LIT_MAX _mm_max_ps
#define LIT_AND _mm_and_ps
#define LIT_XOR _mm_xor_ps
#define LIT_LT _mm_cmplt_ps
#define LIT_GT _mm_cmpgt_ps
#define LIT_ANY _mm_movemask_ps
/* spec[(int)t] for the four lanes of t (> 0) */
static inline __m128 lit_spec(const float *spec, __m128 t)
{
    int32_t ix[4];
    _mm_storeu_si128((__m128i *)(void *)ix, _mm_cvttps_epi32(t));
    return _mm_setr_ps(spec[ix[0]], spec[ix[1]], spec[ix[2]], spec[ix[3]]);
}
#define LIT_SPEC lit_spec
/* (r, g, b, 0) for each of the four codes */
static inline void lit_store_rgb(float *e, __m128 r, __m128 g, __m128 b)
{
    __m128 w = _mm_setzero_ps();
    _MM_TRANSPOSE4_PS(r, g, b, w);
    _mm_storeu_ps(e, r);
    _mm_storeu_ps(e + 4, g);
    _mm_storeu_ps(e + 8, b);
    _mm_storeu_ps(e + 12, w);
}
#define LIT_STORE_RGB lit_store_rgb
#define LIT_NAME lit_codes_sse2
#endif
#include "lit_codes.h"

#ifdef VW_SSE2
static size_t lit_base(const vw__lit_job *J, size_t q, size_t end)
{
    return J->nch == 1 ? lit_codes_sse2(J, q, end, 1) : lit_codes_sse2(J, q, end, 3);
}
#endif

/* Codes [begin, end): equation 2's sum over the lights for each code's
 * direction (dirs), by the vector kernel of this CPU (lit_codes.h: the
 * table is built every frame, and its cost is part of each frame's), the
 * last few in plain C. */
static void lit_codes(void *arg, size_t begin, size_t end, int worker)
{
    (void)worker;
    const vw__lit_job *J = arg;
    const int stride = J->L->stride, nch = J->nch, nl = J->nl;
    const float *spec = J->spec, *dirs = J->dirs->d;
    float *tab = J->L->tab;
    size_t q = J->kernel ? J->kernel(J, begin, end) : begin;
    for (; q < end; q++) {
        float n[3] = { dirs[q], dirs[VW__NCODES + q], dirs[2 * VW__NCODES + q] };
        float T[3] = { 0, 0, 0 };
        if (J->two && n[0] * J->v[0] + n[1] * J->v[1] + n[2] * J->v[2] < 0)
            for (int a = 0; a < 3; a++)
                n[a] = -n[a];
        for (int k = 0; k < nl; k++) {
            float nL = n[0] * J->l[k][0] + n[1] * J->l[k][1] + n[2] * J->l[k][2];
            if (!(nL > 0))
                continue;
            float nh = n[0] * J->h[k][0] + n[1] * J->h[k][1] + n[2] * J->h[k][2];
            float sp = nh > 0 ? spec[(int)((nh < 1 ? nh : 1) * VW__SPEC_TAB + 0.5f)] : 0;
            for (int c = 0; c < nch; c++)
                T[c] += J->kd[c][k] * nL + J->ks[c][k] * sp;
        }
        float *e = tab + q * (size_t)stride;
        for (int c = 0; c < nch; c++)
            e[c] = J->add[c] + J->mul * T[c];
        for (int c = nch; c < stride; c++)
            e[c] = 0;
    }
}

static void lit_dirs(void *arg, size_t begin, size_t end, int worker)
{
    (void)worker;
    float *d = arg;
    for (size_t q = begin; q < end; q++) {
        double n[3];
        vw_normal_decode((uint16_t)q, n);
        for (int a = 0; a < 3; a++)
            d[a * VW__NCODES + q] = (float)n[a];
    }
}

static void lit_spec_fill(vw__lit_cache *s, double shininess)
{
    if (s->valid && s->shininess == shininess)
        return;
    for (int t = 0; t <= VW__SPEC_TAB; t++)
        s->t[t] = (float)pow((double)t / VW__SPEC_TAB, shininess);
    s->shininess = shininess;
    s->valid = 1;
}

/* Unit object-space (physical axes) direction of eye vector e (x right,
 * y up, z toward the viewer) under the view matrix M. */
static void eye_to_object(const double M[3][4], const double sp[3], const double e[3],
                          double o[3])
{
    const double img[3] = { e[0], -e[1], e[2] }; /* image y points down */
    double n = 0;
    for (int a = 0; a < 3; a++) {
        o[a] = 0;
        for (int r = 0; r < 3; r++)
            o[a] += M[r][a] / sp[a] * img[r];
        n += o[a] * o[a];
    }
    n = sqrt(n);
    for (int a = 0; a < 3; a++)
        o[a] = n > 0 ? o[a] / n : 0;
}

static void unit_or_zero(const double in[3], double out[3])
{
    double n = sqrt(in[0] * in[0] + in[1] * in[1] + in[2] * in[2]);
    for (int a = 0; a < 3; a++)
        out[a] = n > 0 ? in[a] / n : 0;
}

int vw__lit_build(vw_ctx *ctx, vw__lit *L, float *tab, vw__lit_cache *cache,
                  const vw_lighting *lg, const double M[3][4], const size_t dim[3],
                  const double sp[3], int nch, int threads)
{
    int st = vw_lighting_check(ctx, lg);
    if (st)
        return st;
    vw__lit_job job, *J = &job;
    memset(J, 0, sizeof *J);
    memset(L, 0, sizeof *L);
    if (!cache->have_dirs) {
        vw__parallel_for(ctx, threads, VW__NCODES, 8192, lit_dirs, cache->d);
        cache->have_dirs = 1;
    }
    lit_spec_fill(cache, lg->shininess);
    J->spec = cache->t;
    const vw__span_kernels *kern = vw__span_kernels_pick();
#ifdef VW_SSE2
    J->kernel = kern->lit ? kern->lit : lit_base;
#else
    J->kernel = kern->lit;
#endif
    J->dirs = cache;
    L->on = 1;
    L->tab = tab;
    L->k1 = (float)lg->depth_cue[0];
    L->k2 = (float)lg->depth_cue[1];
    L->cue = lg->depth_cue[1] > 0;
    static const double luma[3] = { 0.299, 0.587, 0.114 };
    double v[3], ez[3] = { 0, 0, 1 };
    eye_to_object(M, sp, ez, v);
    vw__depth_plane(v, dim, sp, &L->d0, L->dstep);
    J->L = L;
    J->nch = nch;
    J->nl = lg->nlights;
    J->two = lg->two_sided;
    for (int a = 0; a < 3; a++)
        J->v[a] = (float)v[a];
    for (int k = 0; k < lg->nlights; k++) {
        const vw_light *li = &lg->light[k];
        double l[3], s[3], h[3];
        if (li->volume)
            unit_or_zero(li->dir, l);
        else
            eye_to_object(M, sp, li->dir, l);
        for (int a = 0; a < 3; a++)
            s[a] = l[a] + v[a];
        unit_or_zero(s, h);
        if (h[0] == 0 && h[1] == 0 && h[2] == 0) /* light exactly behind: no highlight */
            memcpy(h, v, sizeof h);
        for (int a = 0; a < 3; a++) {
            J->l[k][a] = (float)l[a];
            J->h[k][a] = (float)h[a];
        }
        for (int c = 0; c < nch; c++) {
            double col, kd, ks;
            if (nch == 3) {
                col = li->color[c];
                kd = lg->diffuse[c];
                ks = lg->specular[c];
            } else {
                col = luma[0] * li->color[0] + luma[1] * li->color[1] + luma[2] * li->color[2];
                kd = (lg->diffuse[0] + lg->diffuse[1] + lg->diffuse[2]) / 3;
                ks = (lg->specular[0] + lg->specular[1] + lg->specular[2]) / 3;
            }
            J->kd[c][k] = (float)(kd * col * li->intensity);
            J->ks[c][k] = (float)(ks * col * li->intensity);
        }
    }
    for (int c = 0; c < nch; c++)
        L->ka[c] = (float)(nch == 3 ? lg->ambient[c]
                           : (lg->ambient[0] + lg->ambient[1] + lg->ambient[2]) / 3);
    /* RGB without hue in the lights and coefficients: every channel's entry
     * would be the same float, so keep one */
    int hue = 0;
    for (int c = 1; c < nch; c++) {
        hue |= L->ka[c] != L->ka[0];
        for (int k = 0; k < lg->nlights; k++)
            hue |= J->kd[c][k] != J->kd[0][k] || J->ks[c][k] != J->ks[0][k];
    }
    if (!hue)
        J->nch = nch = 1;
    L->stride = nch == 3 ? 4 : 1;
    L->chstep = nch == 3;
    for (int c = 0; c < nch; c++)
        J->add[c] = L->cue ? 0.0f : L->ka[c];
    J->mul = L->cue ? 1.0f : (float)(1.0 / lg->depth_cue[0]);
    vw__parallel_for(ctx, threads, VW__NCODES, 4096, lit_codes, J);
    return VW_OK;
}

int vw__lit_view(vw_ctx *ctx, vw__lit_buf *b, const char *who, vw__lit *L,
                 const vw_lighting *lg, const double M[3][4], const size_t dim[3],
                 const double sp[3], int nch, int threads)
{
    if (!b->tab &&
        (!(b->tab = vw__malloc(ctx, VW__NCODES * (size_t)(nch == 3 ? 4 : 1) * sizeof(float))) ||
         !(b->cache = vw__calloc(ctx, 1, sizeof *b->cache)))) {
        vw__lit_buf_free(ctx, b);
        return vw__err_prefix(ctx, "%s: the shading table", who);
    }
    int st = vw__lit_build(ctx, L, b->tab, b->cache, lg, M, dim, sp, nch, threads);
    return st == VW_OK ? VW_OK : vw__err_prefix(ctx, "%s", who);
}

void vw__lit_buf_free(vw_ctx *ctx, vw__lit_buf *b)
{
    vw__free(ctx, b->tab);
    vw__free(ctx, b->cache);
    b->tab = NULL;
    b->cache = NULL;
}
