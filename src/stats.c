/* stats.c - value statistics of a volume: min, max, mean, standard
 * deviation and percentiles, for vw_volume_stats, vw_volume_percentiles
 * and the window of the precompute (vw__stats_box), by three passes:
 * one histogram of integer values (types of at most 16 bits), one
 * min-max pass of f32 data, and block sums for the rest. */
#include "pipeline.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#endif

size_t vw__value_bins(vw_type type, double *first)
{
    *first = type == VW_I8 ? -128.0 : type == VW_I16 ? -32768.0 : 0.0;
    return type == VW_U8 || type == VW_I8 ? 256 : type == VW_U16 || type == VW_I16 ? 65536 : 0;
}

/* The statistics of count voxels from their finite count, min, max and
 * sums (0 and 0 where the moments are not wanted: mean and stddev 0). */
static void set_stats(vw_stats *st, size_t count, size_t finite, double lo, double hi,
                      double sum, double sum2)
{
    memset(st, 0, sizeof *st);
    st->count = count;
    st->finite = finite;
    if (finite) {
        st->min = lo;
        st->max = hi;
        st->mean = sum / (double)finite;
        double var = sum2 / (double)finite - st->mean * st->mean;
        st->stddev = var > 0 ? sqrt(var) : 0;
    }
}

/* ---- block sums: any type ---- */

#define BLOCK 65536

/* One block's part of the two-level summation. */
typedef struct block_sum {
    size_t finite;
    double lo, hi, s, s2;
} block_sum;

/* The sums are of v * scale: 1, or (for values whose squares or sums
 * leave the doubles, |v| up to 1e308 or down to denormals) a power of two
 * that brings them near 1, exactly. */
static void sum_block(const vw_volume *vol, size_t b, size_t e, double scale, block_sum *r)
{
    double lo = INFINITY, hi = -INFINITY, s = 0, s2 = 0;
    size_t finite = 0;
#define VW_STATS_BLOCK(GET)                  \
    for (size_t i = b; i < e; i++) {         \
        double v = (GET);                    \
        if (!isfinite(v))                    \
            continue;                        \
        finite++;                            \
        if (v < lo) lo = v;                  \
        if (v > hi) hi = v;                  \
        v *= scale;                          \
        s += v;                              \
        s2 += v * v;                         \
    }
    /* f32 (float data, the phantoms) read directly: the same sums */
    if (vol->type == VW_F32) {
        const float *f = vol->data;
        VW_STATS_BLOCK(f[i])
    } else {
        VW_STATS_BLOCK(vw_volume_get_index(vol, i))
    }
#undef VW_STATS_BLOCK
    r->finite = finite;
    r->lo = lo;
    r->hi = hi;
    r->s = s;
    r->s2 = s2;
}

typedef struct stats_job {
    const vw_volume *vol;
    size_t n;
    double scale;
    block_sum *part;
} stats_job;

static void stats_blocks(void *arg, size_t b, size_t e, int worker)
{
    const stats_job *job = arg;
    (void)worker;
    for (size_t k = b; k < e; k++)
        sum_block(job->vol, k * BLOCK, (k + 1) * BLOCK < job->n ? (k + 1) * BLOCK : job->n,
                  job->scale, &job->part[k]);
}

/* The statistics of vol by block sums of v * scale. */
static void block_pass(vw_ctx *ctx, const vw_volume *vol, double scale, vw_stats *st)
{
    size_t n = vw_volume_count(vol), nb = (n + BLOCK - 1) / BLOCK;
    double lo = INFINITY, hi = -INFINITY, sum = 0, sum2 = 0;
    size_t finite = 0;
    /* Two-level summation keeps the mean accurate for 10^8 voxels.  The
     * blocks are summed by the worker pool and added in block order, so the
     * result does not depend on the threads (without memory for the block
     * results: one block at a time). */
    block_sum one, *part = nb > 1 ? vw__malloc_optional(ctx, nb * sizeof *part) : NULL;
    if (part) {
        stats_job job = { vol, n, scale, part };
        vw__parallel_for(ctx, 0, nb, 4, stats_blocks, &job);
    }
    for (size_t k = 0; k < nb; k++) {
        block_sum *r = part ? &part[k] : &one;
        if (!part)
            sum_block(vol, k * BLOCK, (k + 1) * BLOCK < n ? (k + 1) * BLOCK : n, scale, r);
        finite += r->finite;
        if (r->lo < lo) lo = r->lo;
        if (r->hi > hi) hi = r->hi;
        sum += r->s;
        sum2 += r->s2;
    }
    vw__free(ctx, part);
    set_stats(st, n, finite, lo, hi, sum, sum2);
    st->mean /= scale;
    st->stddev /= scale;
}

/* Count, finite, min, max, mean and stddev of any volume by block sums:
 * once unscaled (every volume whose sums of squares stay normal doubles:
 * |v| in about 1e-150 .. 1e150), again scaled by a power of two when the
 * values are so large or small that they do not. */
static void block_stats(vw_ctx *ctx, const vw_volume *vol, vw_stats *st)
{
    block_pass(ctx, vol, 1.0, st);
    double m = fmax(fabs(st->min), fabs(st->max));
    if (st->finite && m > 0 && (m > 0x1p500 || m < 0x1p-500)) {
        int e = -ilogb(m); /* 2^e m in [1, 2); |e| <= 1000 keeps 2^e a double */
        block_pass(ctx, vol, ldexp(1.0, e < -1000 ? -1000 : e > 1000 ? 1000 : e), st);
    }
}

/* ---- min and max of f32 data ---- */

/* Finite count, min and max of f32 data (what the percentile window of
 * float data needs when nothing reads the mean). */
static void float_range(const vw_volume *v, vw_stats *s)
{
    const float *f = v->data;
    double lo = INFINITY, hi = -INFINITY;
    size_t n = vw_volume_count(v), finite = 0, i = 0;
#if defined(__SSE2__) && !defined(VW_NO_SIMD)
    /* four lanes; x - x is 0 exactly for finite x (NaN for inf and NaN).
     * The order of equal minima (-0, +0) may differ from the scalar loop,
     * which the window does not see (it uses min only in x - min). */
    __m128 vlo = _mm_set1_ps(INFINITY), vhi = _mm_set1_ps(-INFINITY);
    __m128i cnt = _mm_setzero_si128();
    for (; i + 4 <= n; i += 4) {
        __m128 x = _mm_loadu_ps(f + i);
        __m128 ok = _mm_cmpeq_ps(_mm_sub_ps(x, x), _mm_setzero_ps());
        vlo = _mm_min_ps(_mm_or_ps(_mm_and_ps(ok, x), _mm_andnot_ps(ok, vlo)), vlo);
        vhi = _mm_max_ps(_mm_or_ps(_mm_and_ps(ok, x), _mm_andnot_ps(ok, vhi)), vhi);
        cnt = _mm_sub_epi32(cnt, _mm_castps_si128(ok));
        if ((i & ((1u << 30) - 4)) == 0) { /* before a lane's count could overflow */
            int c[4];
            _mm_storeu_si128((__m128i *)c, cnt);
            finite += (size_t)(unsigned)c[0] + (unsigned)c[1] + (unsigned)c[2] + (unsigned)c[3];
            cnt = _mm_setzero_si128();
        }
    }
    float l4[4], h4[4];
    int c[4];
    _mm_storeu_ps(l4, vlo);
    _mm_storeu_ps(h4, vhi);
    _mm_storeu_si128((__m128i *)c, cnt);
    for (int t = 0; t < 4; t++) {
        finite += (unsigned)c[t];
        if (l4[t] < lo) lo = l4[t];
        if (h4[t] > hi) hi = h4[t];
    }
#endif
    for (; i < n; i++) {
        double x = f[i];
        if (!isfinite(x))
            continue;
        finite++;
        if (x < lo) lo = x;
        if (x > hi) hi = x;
    }
    set_stats(s, n, finite, lo, hi, 0, 0);
}

/* ---- the histogram of integer values ---- */

/* Workers for per-worker histograms of nb bins over n values: no more
 * than leave each a few dozen values per bin, so the histograms together
 * stay under 1/8 byte per value whatever the thread count (a small
 * 16-bit volume is counted by one worker in one histogram). */
static int hist_workers(vw_ctx *ctx, size_t n, size_t nb)
{
    size_t most = n / (64 * nb);
    int threads = vw__threads(ctx, 0);
    return most < 1 ? 1 : most < (size_t)threads ? (int)most : threads;
}

typedef struct hist_job {
    const vw_volume *in;
    size_t lo[3], dim[3];
    size_t nb;
    size_t *hist; /* nb per worker */
} hist_job;

static void hist_slices(void *arg, size_t k0, size_t k1, int worker)
{
    const hist_job *job = arg;
    size_t *h = job->hist + (size_t)worker * job->nb;
    const size_t nx = job->in->dim[0], ny = job->in->dim[1], n = job->dim[0];
    for (size_t k = k0; k < k1; k++)
        for (size_t j = 0; j < job->dim[1]; j++) {
            size_t base = ((k + job->lo[2]) * ny + j + job->lo[1]) * nx + job->lo[0];
            switch (job->in->type) {
            case VW_U8: {
                /* four counters per value: neighbouring voxels of equal
                 * value (most of them) do not wait for each other's
                 * increment; summed below */
                const uint8_t *d = (const uint8_t *)job->in->data + base;
                size_t *h4 = h + 256, i = 0;
                for (; i + 4 <= n; i += 4) {
                    h4[d[i]]++;
                    h4[256 + d[i + 1]]++;
                    h4[512 + d[i + 2]]++;
                    h4[768 + d[i + 3]]++;
                }
                for (; i < n; i++) h[d[i]]++;
                break;
            }
            case VW_I8: {
                const int8_t *d = (const int8_t *)job->in->data + base;
                for (size_t i = 0; i < n; i++) h[d[i] + 128]++;
                break;
            }
            case VW_U16: {
                const uint16_t *d = (const uint16_t *)job->in->data + base;
                for (size_t i = 0; i < n; i++) h[d[i]]++;
                break;
            }
            default: {
                const int16_t *d = (const int16_t *)job->in->data + base;
                for (size_t i = 0; i < n; i++) h[d[i] + 32768]++;
                break;
            }
            }
        }
}

/* The one histogram of integer values: the box [lo, lo + dim) of an
 * integer volume of at most 16 bits counted per worker over z-slices and
 * summed (so the counts do not depend on who counted what) into the first
 * vw__value_bins entries of the array it returns (vw__free it); bin b
 * holds the value b + first.  NULL if the memory is not there, with the
 * context's error unless `optional`. */
static size_t *int_hist(vw_ctx *ctx, const vw_volume *in, const size_t lo[3],
                        const size_t dim[3], int optional)
{
    double first;
    size_t nb = vw__value_bins(in->type, &first);
    hist_job job = { in, { lo[0], lo[1], lo[2] }, { dim[0], dim[1], dim[2] }, nb, NULL };
    if (in->type == VW_U8)
        job.nb = 5 * 256; /* the histogram and four partial ones (hist_slices) */
    int threads = hist_workers(ctx, dim[0] * dim[1] * dim[2], job.nb);
    size_t count = job.nb * (size_t)threads;
    if (!optional)
        job.hist = vw__calloc(ctx, count, sizeof *job.hist);
    else if ((job.hist = vw__malloc_optional(ctx, count * sizeof *job.hist)))
        memset(job.hist, 0, count * sizeof *job.hist);
    if (!job.hist)
        return NULL;
    vw__parallel_for(ctx, threads, dim[2], 4, hist_slices, &job);
    size_t *h = job.hist, stride = job.nb;
    for (int w = 0; w < threads; w++)
        for (size_t b = w ? 0 : nb; b < stride; b++)
            h[b % nb] += job.hist[(size_t)w * stride + b];
    return h;
}

/* Count, min, max, mean and standard deviation of the n voxels of
 * histogram h (nb bins, bin b the value b + first), summed per bin. */
static void hist_moments(const size_t *h, size_t nb, double first, size_t n, vw_stats *s)
{
    double sum = 0, sum2 = 0;
    size_t lo = nb, hi = 0;
    for (size_t b = 0; b < nb; b++)
        if (h[b]) {
            double v = (double)b + first, c = (double)h[b];
            sum += v * c;
            sum2 += v * v * c;
            if (lo == nb)
                lo = b;
            hi = b;
        }
    set_stats(s, n, n, (double)lo + first, (double)hi + first, sum, sum2);
}

/* ---- percentiles ---- */

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* a + f (b - a) for f in [0, 1]; weighted when b - a overflows (values
 * of both signs near 1e308). */
static double lerp(double a, double b, double f)
{
    double d = b - a;
    return isfinite(d) ? a + f * d : a * (1 - f) + b * f;
}

/* Value at rank r (0-based) of the sorted finite values, with linear
 * interpolation between ranks for fractional positions. */
static double at_rank(const double *sorted, size_t n, double pos)
{
    size_t r = (size_t)floor(pos);
    if (r + 1 >= n)
        return sorted[n - 1];
    return lerp(sorted[r], sorted[r + 1], pos - (double)r);
}

void vw__hist_percentiles(const size_t *h, size_t nb, double off, size_t n, const double *p,
                          int np, double *out)
{
    for (int q = 0; q < np; q++) {
        double pos = p[q] / 100.0 * (double)(n - 1);
        size_t r = (size_t)floor(pos), acc = 0, b = 0;
        while (acc + h[b] <= r)
            acc += h[b++];
        double v0 = (double)b - off;
        /* the next rank's value, for interpolation */
        double v1 = v0;
        if (acc + h[b] == r + 1 && r + 1 < n) {
            size_t c = b + 1;
            while (c < nb && h[c] == 0)
                c++;
            if (c < nb)
                v1 = (double)c - off;
        }
        out[q] = v0 + (pos - (double)r) * (v1 - v0);
    }
}

int vw_volume_percentiles(vw_ctx *ctx, const vw_volume *vol, const double *p, int np,
                          double *out)
{
    size_t n = vw_volume_count(vol);
    for (int q = 0; q < np; q++)
        if (!(p[q] >= 0 && p[q] <= 100))
            return vw__err(ctx, VW_ERR_ARG, "percentile %g: must be in 0..100", p[q]);
    double first;
    size_t nb = vw__value_bins(vol->type, &first);
    if (nb) {
        /* Exact, by a histogram over every possible value. */
        const size_t zero[3] = { 0, 0, 0 };
        size_t *h = int_hist(ctx, vol, zero, vol->dim, 0);
        if (!h)
            return ctx->status;
        vw__hist_percentiles(h, nb, -first, n, p, np, out);
        vw__free(ctx, h);
        return VW_OK;
    }
    double *all = vw__malloc(ctx, (n ? n : 1) * sizeof *all);
    if (!all)
        return vw__err_prefix(ctx, "computing percentiles");
    size_t m = 0;
    for (size_t i = 0; i < n; i++) {
        double v = vw_volume_get_index(vol, i);
        if (isfinite(v))
            all[m++] = v;
    }
    if (m == 0) {
        for (int q = 0; q < np; q++)
            out[q] = NAN;
    } else {
        qsort(all, m, sizeof *all, cmp_double);
        for (int q = 0; q < np; q++)
            out[q] = at_rank(all, m, p[q] / 100.0 * (double)(m - 1));
    }
    vw__free(ctx, all);
    return VW_OK;
}

/* Percentiles for the window.  Integer types of up to 16 bits: exact
 * (vw_volume_percentiles uses a histogram).  Others: a histogram of
 * NBINS bins between min and max; a value of a given rank is taken as
 * the center of its bin, so the error is below (max - min) / (2 NBINS):
 * invisible in a display window and far cheaper than sorting a copy of
 * 10^7 values. */
#define NBINS 65536

/* The bins split [min, max] of the values x * pre evenly: pre is 1 but
 * for ranges that the doubles cannot hold (max - min overflows: 1/2) or
 * whose NBINS-th part is not a normal double (a denormal range: 2^600),
 * powers of two that keep the bins exact. */
typedef struct fhist_job {
    const vw_volume *v;
    double min, scale, pre; /* bin of x: (x pre - min pre) scale */
    size_t *h; /* NBINS per worker */
} fhist_job;

static double value_at_rank(const size_t *h, size_t r, const vw_stats *s, const fhist_job *job)
{
    size_t acc = 0;
    int b = 0;
    while (b < NBINS - 1 && acc + h[b] <= r)
        acc += h[b++];
    double pre = job->pre, lo = s->min * pre, d = s->max * pre - lo;
    /* (b + 0.5) d of a range near 1e308 would overflow: d / NBINS first
     * there, and only there (the rounding of every other window stays) */
    double v = (pre == 1 ? lo + (b + 0.5) * d / NBINS : lo + (b + 0.5) * (d / NBINS)) / pre;
    return v < s->min ? s->min : v > s->max ? s->max : v;
}

static void fhist_range(void *arg, size_t b, size_t e, int worker)
{
    const fhist_job *job = arg;
    const vw_volume *v = job->v;
    size_t *h = job->h + (size_t)worker * NBINS;
#if defined(__SSE2__) && !defined(VW_NO_SIMD)
    if (v->type == VW_F32 && job->pre == 1) { /* f32 ranges never need pre */
        /* the scalar loop's (long)((x - min) scale) four at a time: finite
         * x lies in [min, max], so the truncation fits 32 bits */
        const float *f = v->data;
        const __m128d mn = _mm_set1_pd(job->min), sc = _mm_set1_pd(job->scale),
                      top = _mm_set1_pd(NBINS - 1);
        for (; b + 4 <= e; b += 4) {
            __m128 x = _mm_loadu_ps(f + b);
            int ok = _mm_movemask_ps(_mm_cmpeq_ps(_mm_sub_ps(x, x), _mm_setzero_ps()));
            if (ok != 15) { /* a non-finite value among them: one at a time */
                for (size_t i = b; i < b + 4; i++)
                    if (isfinite(f[i])) {
                        long bin = (long)(((double)f[i] - job->min) * job->scale);
                        h[bin < 0 ? 0 : bin >= NBINS ? NBINS - 1 : bin]++;
                    }
                continue;
            }
            /* finite: (x - min) scale is in [0, NBINS]; the clamp to
             * NBINS - 1 before the truncation gives the same bin */
            __m128i lo = _mm_cvttpd_epi32(
                _mm_min_pd(_mm_mul_pd(_mm_sub_pd(_mm_cvtps_pd(x), mn), sc), top));
            __m128i hi = _mm_cvttpd_epi32(_mm_min_pd(
                _mm_mul_pd(_mm_sub_pd(_mm_cvtps_pd(_mm_movehl_ps(x, x)), mn), sc), top));
            h[_mm_cvtsi128_si32(lo)]++;
            h[_mm_cvtsi128_si32(_mm_shuffle_epi32(lo, 0x55))]++;
            h[_mm_cvtsi128_si32(hi)]++;
            h[_mm_cvtsi128_si32(_mm_shuffle_epi32(hi, 0x55))]++;
        }
    }
#endif
    const double pre = job->pre, mp = job->min * pre;
    for (size_t i = b; i < e; i++) {
        double x = v->type == VW_F32 ? ((const float *)v->data)[i] : vw_volume_get_index(v, i);
        if (!isfinite(x))
            continue;
        /* finite x lies in [min, max]: t in [0, NBINS], up to rounding */
        double t = (x * pre - mp) * job->scale;
        long bin = t < NBINS ? (long)t : NBINS - 1;
        h[bin < 0 ? 0 : bin]++;
    }
}

/* The two percentiles of a window of a volume not of an integer type of
 * at most 16 bits, whose count, min and max are s. */
static int window_percentiles(vw_ctx *ctx, const vw_volume *v, const vw_stats *s,
                              const double p[2], double q[2])
{
    if (s->finite == 0 || !(s->max > s->min))
        return vw_volume_percentiles(ctx, v, p, 2, q);
    /* per-worker histograms, summed: the counts do not depend on who
     * counted what */
    int threads = hist_workers(ctx, vw_volume_count(v), NBINS);
    double pre = !isfinite(s->max - s->min) ? 0.5 : s->max - s->min < 0x1p-900 ? 0x1p600 : 1.0;
    fhist_job job = { v, s->min, NBINS / (s->max * pre - s->min * pre), pre, NULL };
    job.h = vw__calloc(ctx, (size_t)NBINS * (size_t)threads, sizeof *job.h);
    if (!job.h)
        return ctx->status;
    size_t *h = job.h;
    int st = vw__parallel_for(ctx, threads, vw_volume_count(v), (size_t)1 << 18, fhist_range,
                              &job);
    for (int w = 1; w < threads; w++)
        for (size_t i = 0; i < NBINS; i++)
            h[i] += job.h[(size_t)w * NBINS + i];
    for (int k = 0; k < 2 && !st; k++) {
        /* the same convention as vw_volume_percentiles: rank p/100 (N-1),
         * linear between the values of the two ranks around it; each value
         * is known to half a bin (the center of its bin) */
        double rank = p[k] / 100.0 * (double)(s->finite - 1);
        size_t r0 = (size_t)floor(rank);
        double v0 = value_at_rank(h, r0, s, &job);
        double v1 = r0 + 1 < s->finite ? value_at_rank(h, r0 + 1, s, &job) : v0;
        q[k] = lerp(v0, v1, rank - (double)r0);
    }
    vw__free(ctx, job.h);
    return st;
}

/* ---- the one entry ---- */

int vw__stats_box(vw_ctx *ctx, const vw_volume *v, const size_t lo[3], const size_t dim[3],
                  int moments, const double *pct, vw_stats *s, double q[2])
{
    double first;
    size_t nb = vw__value_bins(v->type, &first);
    if (nb) {
        size_t n = dim[0] * dim[1] * dim[2];
        /* Without percentiles, the block sums below give a whole volume's
         * statistics too (the same integer sums, exact below 2^53), so
         * the histogram may be left out when its memory is not there. */
        int optional = !pct && n == vw_volume_count(v);
        size_t *h = int_hist(ctx, v, lo, dim, optional);
        if (h) {
            hist_moments(h, nb, first, n, s);
            if (pct)
                vw__hist_percentiles(h, nb, -first, n, pct, 2, q);
            vw__free(ctx, h);
            return VW_OK;
        }
        if (!optional)
            return ctx->status;
    }
    if (!moments && v->type == VW_F32)
        float_range(v, s); /* min and max are all a percentile window needs */
    else
        block_stats(ctx, v, s);
    if (pct && s->finite == 0)
        return vw__err(ctx, VW_ERR_FORMAT, "no finite value for a window: the %zu voxels are "
                       "all NaN or infinite", s->count);
    return pct ? window_percentiles(ctx, v, s, pct, q) : VW_OK;
}

int vw_volume_stats(vw_ctx *ctx, const vw_volume *vol, vw_stats *st)
{
    const size_t zero[3] = { 0, 0, 0 };
    return vw__stats_box(ctx, vol, zero, vol->dim, 1, NULL, st, NULL);
}
