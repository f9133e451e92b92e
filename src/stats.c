/* stats.c - value statistics of a volume: min, max, mean, standard
 * deviation and exact percentiles. */
#include "vw_internal.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define BLOCK 65536

/* One block's part of the two-level summation. */
typedef struct block_sum {
    size_t finite;
    double lo, hi, s, s2;
} block_sum;

static void sum_block(const vw_volume *vol, size_t b, size_t e, block_sum *r)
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
    block_sum *part;
} stats_job;

static void stats_blocks(void *arg, size_t b, size_t e, int worker)
{
    const stats_job *job = arg;
    (void)worker;
    for (size_t k = b; k < e; k++)
        sum_block(job->vol, k * BLOCK, (k + 1) * BLOCK < job->n ? (k + 1) * BLOCK : job->n,
                  &job->part[k]);
}

int vw_volume_stats(vw_ctx *ctx, const vw_volume *vol, vw_stats *st)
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
        stats_job job = { vol, n, part };
        vw__parallel_for(ctx, 0, nb, 4, stats_blocks, &job);
    }
    for (size_t k = 0; k < nb; k++) {
        block_sum *r = part ? &part[k] : &one;
        if (!part)
            sum_block(vol, k * BLOCK, (k + 1) * BLOCK < n ? (k + 1) * BLOCK : n, r);
        finite += r->finite;
        if (r->lo < lo) lo = r->lo;
        if (r->hi > hi) hi = r->hi;
        sum += r->s;
        sum2 += r->s2;
    }
    vw__free(ctx, part);
    memset(st, 0, sizeof *st);
    st->count = n;
    st->finite = finite;
    if (finite) {
        st->min = lo;
        st->max = hi;
        st->mean = sum / (double)finite;
        double var = sum2 / (double)finite - st->mean * st->mean;
        st->stddev = var > 0 ? sqrt(var) : 0;
    }
    return VW_OK;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

/* Value at rank r (0-based) of the sorted finite values, with linear
 * interpolation between ranks for fractional positions. */
static double at_rank(const double *sorted, size_t n, double pos)
{
    size_t r = (size_t)floor(pos);
    if (r + 1 >= n)
        return sorted[n - 1];
    double f = pos - (double)r;
    return sorted[r] + f * (sorted[r + 1] - sorted[r]);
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
    if (vol->type == VW_U8 || vol->type == VW_I8 || vol->type == VW_U16 || vol->type == VW_I16) {
        /* Exact, by a histogram over every possible value. */
        size_t nb = (vol->type == VW_U8 || vol->type == VW_I8) ? 256 : 65536;
        double off = (vol->type == VW_I8) ? 128 : (vol->type == VW_I16) ? 32768 : 0;
        size_t *h = vw__calloc(ctx, nb, sizeof *h);
        if (!h)
            return ctx->status;
        for (size_t i = 0; i < n; i++)
            h[(size_t)(vw_volume_get_index(vol, i) + off)]++;
        vw__hist_percentiles(h, nb, off, n, p, np, out);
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
