/* prep.c - data preparation f0 -> f1: crop, contrast window to [0, 1],
 * Gaussian blur (paper section 5.2: soften over-sharp silhouettes) and
 * cubic B-spline resampling (figure 10: 113 slices expanded to 452). */
#include "pipeline.h"

#include <math.h>
#include <string.h>

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#endif

void vw_prep_opts_init(vw_prep_opts *o)
{
    memset(o, 0, sizeof *o);
    o->window_mode = VW_WINDOW_PERCENTILE;
    o->window[0] = 0.1;
    o->window[1] = 99.9;
    for (int a = 0; a < 3; a++)
        o->supersample[a] = 1.0;
}

/* ---- crop ---- */

int vw_volume_crop(vw_ctx *ctx, vw_volume **out, const vw_volume *in, const size_t lo[3],
                   const size_t hi[3])
{
    size_t dim[3], es = vw_type_size(in->type);
    *out = NULL;
    for (int a = 0; a < 3; a++) {
        if (lo[a] >= hi[a] || hi[a] > in->dim[a])
            return vw__err(ctx, VW_ERR_ARG, "cropping: axis %c range %zu:%zu is empty or "
                           "outside 0:%zu", "xyz"[a], lo[a], hi[a], in->dim[a]);
        dim[a] = hi[a] - lo[a];
    }
    vw_volume *v;
    int st = vw_volume_new(ctx, &v, dim, in->type);
    if (st)
        return vw__err_prefix(ctx, "cropping");
    const uint8_t *src = in->data;
    uint8_t *dst = v->data;
    for (size_t k = 0; k < dim[2]; k++)
        for (size_t j = 0; j < dim[1]; j++) {
            size_t from = (((k + lo[2]) * in->dim[1] + j + lo[1]) * in->dim[0] + lo[0]) * es;
            memcpy(dst + ((k * dim[1] + j) * dim[0]) * es, src + from, dim[0] * es);
        }
    memcpy(v->spacing, in->spacing, sizeof v->spacing);
    memcpy(v->format, in->format, sizeof v->format);
    *out = v;
    return VW_OK;
}

/* ---- window ---- */

typedef struct window_job {
    const vw_volume *in;
    float *out;
    const float *lut; /* for 8- and 16-bit integer types, else NULL */
    double lo, scale;
    size_t slice;
} window_job;

void vw__window_span(const vw_volume *in, size_t start, size_t n, const float *lut, double lo,
                     double scale, float *out)
{
    const void *d = in->data;
    switch (in->type) {
    case VW_U8: {
        const uint8_t *p = (const uint8_t *)d + start;
        size_t i = 0;
        for (; i + 4 <= n; i += 4) { /* unrolled: the loop's own cost was half of it */
            float a = lut[p[i]], b = lut[p[i + 1]], c = lut[p[i + 2]], e = lut[p[i + 3]];
            out[i] = a, out[i + 1] = b, out[i + 2] = c, out[i + 3] = e;
        }
        for (; i < n; i++) out[i] = lut[p[i]];
        break;
    }
    case VW_I8: {
        const int8_t *p = (const int8_t *)d + start;
        for (size_t i = 0; i < n; i++) out[i] = lut[p[i] + 128];
        break;
    }
    case VW_U16: {
        const uint16_t *p = (const uint16_t *)d + start;
        for (size_t i = 0; i < n; i++) out[i] = lut[p[i]];
        break;
    }
    case VW_I16: {
        const int16_t *p = (const int16_t *)d + start;
        for (size_t i = 0; i < n; i++) out[i] = lut[p[i] + 32768];
        break;
    }
    case VW_F32: {
        const float *p = (const float *)d + start;
        size_t i = 0;
#if defined(__SSE2__) && !defined(VW_NO_SIMD)
        /* vw__window_value two at a time in double: max(t, 0) gives 0 for
         * NaN and -0 as !(t > 0) does, min(t, 1) is t >= 1 -> 1 */
        const __m128d l = _mm_set1_pd(lo), sc = _mm_set1_pd(scale), z = _mm_setzero_pd(),
                      one = _mm_set1_pd(1.0);
        for (; i + 4 <= n; i += 4) {
            __m128 x = _mm_loadu_ps(p + i);
            __m128d a = _mm_cvtps_pd(x), b = _mm_cvtps_pd(_mm_movehl_ps(x, x));
            a = _mm_min_pd(_mm_max_pd(_mm_mul_pd(_mm_sub_pd(a, l), sc), z), one);
            b = _mm_min_pd(_mm_max_pd(_mm_mul_pd(_mm_sub_pd(b, l), sc), z), one);
            _mm_storeu_ps(out + i, _mm_movelh_ps(_mm_cvtpd_ps(a), _mm_cvtpd_ps(b)));
        }
#endif
        for (; i < n; i++) out[i] = vw__window_value(p[i], lo, scale);
        break;
    }
    default:
        for (size_t i = 0; i < n; i++)
            out[i] = vw__window_value(vw_volume_get_index(in, start + i), lo, scale);
        break;
    }
}

static void window_slices(void *arg, size_t k0, size_t k1, int worker)
{
    const window_job *job = arg;
    size_t b = k0 * job->slice, e = k1 * job->slice;
    (void)worker;
    vw__window_span(job->in, b, e - b, job->lut, job->lo, job->scale, job->out + b);
}

/* Integer types of at most 16 bits: one table entry per possible value
 * instead of arithmetic per voxel. */
float *vw__window_lut(vw_ctx *ctx, vw_type type, double lo, double hi)
{
    double off, scale = 1.0 / (hi - lo);
    size_t nlut = vw__value_bins(type, &off);
    float *lut = vw__malloc(ctx, nlut * sizeof *lut);
    if (lut)
        for (size_t n = 0; n < nlut; n++)
            lut[n] = vw__window_value((double)n + off, lo, scale);
    return lut;
}

int vw_volume_window(vw_ctx *ctx, vw_volume **out, const vw_volume *in, double lo, double hi)
{
    *out = NULL;
    if (!isfinite(lo) || !isfinite(hi) || !(hi > lo))
        return vw__err(ctx, VW_ERR_ARG, "windowing: window %g..%g must have low < high", lo,
                       hi);
    vw_volume *v;
    int st = vw_volume_new(ctx, &v, in->dim, VW_F32);
    if (st)
        return vw__err_prefix(ctx, "windowing");
    window_job job = { in, v->data, NULL, lo, 1.0 / (hi - lo), in->dim[0] * in->dim[1] };
    float *lut = NULL;
    double off;
    if (vw__value_bins(in->type, &off)) {
        lut = vw__window_lut(ctx, in->type, lo, hi);
        if (!lut) {
            vw_volume_free(v);
            return vw__err_prefix(ctx, "windowing");
        }
        job.lut = lut;
    }
    vw__parallel_for(ctx, 0, in->dim[2], 1, window_slices, &job);
    vw__free(ctx, lut);
    memcpy(v->spacing, in->spacing, sizeof v->spacing);
    memcpy(v->format, in->format, sizeof v->format);
    *out = v;
    return VW_OK;
}

/* ---- separable filters: a plan of taps per output position ---- */

/* Output position p of an axis is sum_t w[p*T+t] * in[idx[p*T+t]].  Both the
 * blur and the B-spline are such sums once their border rules have been
 * folded into the indices and weights. */
typedef struct plan {
    size_t n, m;  /* input and output lengths along the axis */
    int taps;
    size_t *idx;
    float *w;
} plan;

static int plan_alloc(vw_ctx *ctx, plan *pl, size_t n, size_t m, int taps)
{
    pl->n = n;
    pl->m = m;
    pl->taps = taps;
    pl->idx = vw__calloc(ctx, m * (size_t)taps, sizeof *pl->idx);
    pl->w = vw__calloc(ctx, m * (size_t)taps, sizeof *pl->w);
    if (!pl->idx || !pl->w) {
        vw__free(ctx, pl->idx);
        vw__free(ctx, pl->w);
        pl->idx = NULL;
        pl->w = NULL;
        return ctx->status;
    }
    return VW_OK;
}

static void plan_free(vw_ctx *ctx, plan *pl)
{
    vw__free(ctx, pl->idx);
    vw__free(ctx, pl->w);
}

/* Half-sample mirror: ... f1 f0 | f0 f1 ... | f(n-1) f(n-2) ..., periodic
 * with period 2n, so any kernel length works. */
static size_t mirror(long x, size_t n)
{
    long p = 2 * (long)n;
    long r = x % p;
    if (r < 0)
        r += p;
    return r < (long)n ? (size_t)r : (size_t)(p - 1 - r);
}

static int plan_gauss(vw_ctx *ctx, plan *pl, size_t n, double sigma)
{
    int R = (int)ceil(3.0 * sigma);
    int taps = 2 * R + 1;
    int st = plan_alloc(ctx, pl, n, n, taps);
    if (st)
        return st;
    double kern[2 * 3 * 64 + 1], sum = 0;
    for (int t = -R; t <= R; t++) {
        kern[t + R] = exp(-0.5 * t * t / (sigma * sigma));
        sum += kern[t + R];
    }
    for (size_t p = 0; p < n; p++)
        for (int t = -R; t <= R; t++) {
            pl->idx[p * taps + t + R] = mirror((long)p + t, n);
            pl->w[p * taps + t + R] = (float)(kern[t + R] / sum);
        }
    return VW_OK;
}

/* Approximating cubic B-spline at x = base + t, t in [0, 1): weights of
 * samples base-1 .. base+2.  Outside the volume, f(-k) = 2 f(0) - f(k) (and
 * the same at the far end), which a linear function satisfies, so lines
 * are reproduced at the borders too. */
static size_t plan_bspline_len(size_t n, double s)
{
    return (size_t)floor((double)(n - 1) * s + 1e-9) + 1;
}

static int plan_bspline(vw_ctx *ctx, plan *pl, size_t n, double s)
{
    size_t m = plan_bspline_len(n, s);
    int st = plan_alloc(ctx, pl, n, m, 8);
    if (st)
        return st;
    for (size_t p = 0; p < m; p++) {
        double x = (double)p / s;
        long base = (long)floor(x);
        if (base > (long)n - 1)
            base = (long)n - 1;
        double t = x - (double)base, u = 1 - t;
        double w[4] = { u * u * u / 6, (3 * t * t * t - 6 * t * t + 4) / 6,
                        (3 * u * u * u - 6 * u * u + 4) / 6, t * t * t / 6 };
        int nt = 0;
        for (int q = 0; q < 4; q++) {
            long x0 = base - 1 + q;
            if (n == 1)
                x0 = 0;
            size_t *ix = &pl->idx[p * 8 + nt];
            float *wt = &pl->w[p * 8 + nt];
            if (x0 < 0 || x0 > (long)n - 1) {
                /* antisymmetric about the end sample e: f(e + d) =
                 * 2 f(e) - f(e - d) */
                long e = x0 < 0 ? 0 : (long)n - 1;
                long r = 2 * e - x0;
                if (r < 0) r = 0;
                if (r > (long)n - 1) r = (long)n - 1;
                ix[0] = (size_t)e;
                wt[0] = (float)(2 * w[q]);
                ix[1] = (size_t)r;
                wt[1] = (float)(-w[q]);
                nt += 2;
            } else {
                ix[0] = (size_t)x0;
                wt[0] = (float)w[q];
                ix[1] = (size_t)x0;
                wt[1] = 0.0f;
                nt += 2;
            }
        }
    }
    return VW_OK;
}

typedef struct pass_job {
    const float *in;
    float *out;
    size_t din[3], dout[3];
    int axis;
    const plan *pl;
} pass_job;

static void pass_slices(void *arg, size_t k0, size_t k1, int worker)
{
    const pass_job *job = arg;
    const plan *pl = job->pl;
    size_t nx = job->dout[0], ny = job->dout[1];
    int T = pl->taps;
    (void)worker;
    for (size_t k = k0; k < k1; k++)
        for (size_t j = 0; j < ny; j++) {
            float *o = job->out + (k * ny + j) * nx;
            if (job->axis == 0) {
                const float *row = job->in + (k * job->din[1] + j) * job->din[0];
                for (size_t p = 0; p < nx; p++) {
                    float s = 0;
                    for (int t = 0; t < T; t++)
                        s += pl->w[p * T + t] * row[pl->idx[p * T + t]];
                    o[p] = s;
                }
                continue;
            }
            /* Along y or z: a weighted sum of whole input rows, walked in
             * memory order. */
            size_t p = job->axis == 1 ? j : k;
            memset(o, 0, nx * sizeof *o);
            for (int t = 0; t < T; t++) {
                float w = pl->w[p * T + t];
                if (w == 0.0f)
                    continue;
                size_t q = pl->idx[p * T + t];
                size_t jj = job->axis == 1 ? q : j, kk = job->axis == 1 ? k : q;
                const float *row = job->in + (kk * job->din[1] + jj) * job->din[0];
                for (size_t i = 0; i < nx; i++)
                    o[i] += w * row[i];
            }
        }
}

/* Applies plan pl along `axis` of f32 volume in, giving *out. */
static int run_pass(vw_ctx *ctx, vw_volume **out, const vw_volume *in, int axis, const plan *pl)
{
    size_t dim[3] = { in->dim[0], in->dim[1], in->dim[2] };
    dim[axis] = pl->m;
    vw_volume *v;
    int st = vw_volume_new(ctx, &v, dim, VW_F32);
    if (st)
        return st;
    pass_job job = { in->data, v->data, { in->dim[0], in->dim[1], in->dim[2] },
                     { dim[0], dim[1], dim[2] }, axis, pl };
    vw__parallel_for(ctx, 0, dim[2], 1, pass_slices, &job);
    memcpy(v->spacing, in->spacing, sizeof v->spacing);
    memcpy(v->format, in->format, sizeof v->format);
    *out = v;
    return VW_OK;
}

static int check_f32(vw_ctx *ctx, const vw_volume *in, const char *what)
{
    if (in->type != VW_F32)
        return vw__err(ctx, VW_ERR_ARG, "%s: needs an f32 volume (window it first), not %s",
                       what, vw_type_name(in->type));
    return VW_OK;
}

static int copy_f32(vw_ctx *ctx, vw_volume **out, const vw_volume *in)
{
    vw_volume *v;
    int st = vw_volume_new(ctx, &v, in->dim, VW_F32);
    if (st)
        return st;
    memcpy(v->data, in->data, vw_volume_count(in) * sizeof(float));
    memcpy(v->spacing, in->spacing, sizeof v->spacing);
    memcpy(v->format, in->format, sizeof v->format);
    *out = v;
    return VW_OK;
}

int vw_volume_blur(vw_ctx *ctx, vw_volume **out, const vw_volume *in, double sigma)
{
    *out = NULL;
    int st = check_f32(ctx, in, "blurring");
    if (st)
        return st;
    if (!(sigma > 0) || sigma > 64)
        return vw__err(ctx, VW_ERR_ARG, "blurring: sigma %g must be in (0, 64] voxels", sigma);
    const vw_volume *cur = in;
    vw_volume *next = NULL;
    for (int a = 0; a < 3 && st == VW_OK; a++) {
        if (in->dim[a] == 1)
            continue;
        plan pl;
        st = plan_gauss(ctx, &pl, in->dim[a], sigma);
        if (st)
            break;
        st = run_pass(ctx, &next, cur, a, &pl);
        plan_free(ctx, &pl);
        if (st)
            break;
        if (cur != in)
            vw_volume_free((vw_volume *)cur);
        cur = next;
    }
    if (st) {
        if (cur != in)
            vw_volume_free((vw_volume *)cur);
        return vw__err_prefix(ctx, "blurring");
    }
    if (cur == in) /* every axis of length 1: a copy */
        return copy_f32(ctx, out, in);
    *out = (vw_volume *)cur;
    return VW_OK;
}

int vw_volume_resample(vw_ctx *ctx, vw_volume **out, const vw_volume *in,
                       const double factor[3])
{
    *out = NULL;
    int st = check_f32(ctx, in, "resampling");
    if (st)
        return st;
    for (int a = 0; a < 3; a++)
        if (!(factor[a] >= 0.1 && factor[a] <= 16))
            return vw__err(ctx, VW_ERR_ARG, "resampling: factor %g along %c must be 0.1..16",
                           factor[a], "xyz"[a]);
    const vw_volume *cur = in;
    vw_volume *next = NULL;
    for (int a = 0; a < 3 && st == VW_OK; a++) {
        if (factor[a] == 1.0 || in->dim[a] == 1)
            continue;
        plan pl;
        st = plan_bspline(ctx, &pl, in->dim[a], factor[a]);
        if (st)
            break;
        st = run_pass(ctx, &next, cur, a, &pl);
        plan_free(ctx, &pl);
        if (st)
            break;
        next->spacing[a] = in->spacing[a] / factor[a];
        if (cur != in)
            vw_volume_free((vw_volume *)cur);
        cur = next;
    }
    if (st) {
        if (cur != in)
            vw_volume_free((vw_volume *)cur);
        return vw__err_prefix(ctx, "resampling");
    }
    if (cur == in)
        return copy_f32(ctx, out, in);
    *out = (vw_volume *)cur;
    return VW_OK;
}

/* ---- the whole preparation ---- */

int vw__prep_window(vw_ctx *ctx, const vw_volume *v, const vw_prep_opts *o,
                    vw_prep_info *info, int moments)
{
    vw_stats s;
    double q[2] = { 0, 0 };
    int st = VW_OK;
    memset(&s, 0, sizeof s);
    if (o->window_mode == VW_WINDOW_VALUE && !moments) {
        /* nothing reads the statistics: mean and stddev stay 0 */
    } else {
        /* over the whole volume, whatever the crop: a crop is a view of the
         * data, and statistics of the box would move a window or an
         * isovalue in sigma or percentile units with the box */
        const size_t lo[3] = { 0, 0, 0 };
        st = vw__stats_box(ctx, v, lo, v->dim, moments || o->window_mode == VW_WINDOW_SIGMA,
                           o->window_mode == VW_WINDOW_PERCENTILE ? o->window : NULL, &s, q);
    }
    if (st)
        return st;
    info->mean = s.mean;
    info->stddev = s.stddev;
    switch (o->window_mode) {
    case VW_WINDOW_VALUE:
        info->lo = o->window[0];
        info->hi = o->window[1];
        break;
    case VW_WINDOW_SIGMA:
        info->lo = s.mean + o->window[0] * s.stddev;
        info->hi = s.mean + o->window[1] * s.stddev;
        break;
    case VW_WINDOW_PERCENTILE:
        info->lo = q[0];
        info->hi = q[1];
        break;
    default:
        return vw__err(ctx, VW_ERR_ARG, "window mode %d is unknown", o->window_mode);
    }
    if (!isfinite(info->lo) || !isfinite(info->hi))
        return vw__err(ctx, VW_ERR_ARG, "window %g..%g is not finite", info->lo, info->hi);
    if (!(info->hi > info->lo)) {
        if (o->window_mode == VW_WINDOW_VALUE)
            return vw__err(ctx, VW_ERR_ARG, "window %g..%g: low must be below high",
                           o->window[0], o->window[1]);
        /* A (nearly) constant volume: everything maps to 0. */
        info->hi = info->lo + 1.0;
    }
    return VW_OK;
}

/* The resampling factors per axis (supersample, times the isotropic
 * factors). */
static void prep_factors(const vw_prep_opts *o, const double sp[3], double f[3])
{
    for (int a = 0; a < 3; a++)
        f[a] = o->supersample[a];
    if (o->isotropic) {
        double smin = fmin(sp[0], fmin(sp[1], sp[2]));
        for (int a = 0; a < 3; a++)
            f[a] *= sp[a] / smin;
    }
}

int vw__prep_check(vw_ctx *ctx, const vw_prep_opts *o)
{
    if (o->window_mode == VW_WINDOW_PERCENTILE &&
        !(o->window[0] >= 0 && o->window[0] < o->window[1] && o->window[1] <= 100))
        return vw__err(ctx, VW_ERR_ARG, "percentile window %g..%g must satisfy "
                       "0 <= low < high <= 100", o->window[0], o->window[1]);
    if (o->window_mode == VW_WINDOW_SIGMA && !(o->window[0] < o->window[1]))
        return vw__err(ctx, VW_ERR_ARG, "sigma window %g..%g must have low < high",
                       o->window[0], o->window[1]);
    if (!(o->blur >= 0 && o->blur <= 64))
        return vw__err(ctx, VW_ERR_ARG, "blur sigma %g must be 0..64 voxels", o->blur);
    return VW_OK;
}

int vw__prep_is_whole_volume(const vw_prep_opts *o, const double spacing[3])
{
    double f[3];
    prep_factors(o, spacing, f);
    return o->blur > 0 || f[0] != 1 || f[1] != 1 || f[2] != 1;
}

int vw_prep(vw_ctx *ctx, vw_volume **out, vw_prep_info *info, const vw_volume *in,
            const vw_prep_opts *o)
{
    vw_prep_info tmp;
    vw_volume *cropped = NULL, *cur = NULL, *next = NULL;
    const vw_volume *src = in;
    *out = NULL;
    if (!info)
        info = &tmp;
    int st = vw__prep_check(ctx, o);
    if (st)
        return st;
    st = vw__prep_window(ctx, in, o, info, 1); /* of the whole volume */
    if (st)
        return st;
    if (o->crop) {
        st = vw_volume_crop(ctx, &cropped, in, o->crop_lo, o->crop_hi);
        if (st)
            return st;
        src = cropped;
    }
    st = vw_volume_window(ctx, &cur, src, info->lo, info->hi);
    vw_volume_free(cropped);
    if (!st && o->blur > 0) {
        st = vw_volume_blur(ctx, &next, cur, o->blur);
        vw_volume_free(cur);
        cur = next;
    }
    double f[3];
    if (!st)
        prep_factors(o, cur->spacing, f);
    if (!st && (f[0] != 1 || f[1] != 1 || f[2] != 1)) {
        st = vw_volume_resample(ctx, &next, cur, f);
        vw_volume_free(cur);
        cur = next;
        /* The B-spline of values in [0, 1] stays in [0, 1] except where the
         * antisymmetric border extension extrapolates; clamp there. */
        if (!st) {
            float *d = cur->data;
            for (size_t n = 0, c = vw_volume_count(cur); n < c; n++)
                d[n] = d[n] < 0 ? 0 : d[n] > 1 ? 1 : d[n];
        }
    }
    if (st) {
        vw_volume_free(cur);
        return vw__err_prefix(ctx, "preparing the volume");
    }
    *out = cur;
    return VW_OK;
}
