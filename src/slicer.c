/* slicer.c - the streaming classifier: window -> gradient (central
 * differences, section 3) -> normal -> equation 2 -> table of section 5.1
 * -> classified voxel, in one pass over z-slabs with a 3-slice window per
 * worker, without the f32 copy of the prepared volume or the per-voxel
 * store of section 5.1 (nobody reclassifies this result).  The row kernels
 * are the ones of the two-stage path (vw_prep + vw_shaded_new +
 * vw_shaded_classify), so both give the same bytes.  It only drives the
 * kernels: the window, the shading and the table come set up from the
 * precompute's entry (precompute.c). */
#include "slicer.h"

#include <string.h>

/* Slices per work item at most: every item windows up to two slices
 * beyond its own (unless its worker just windowed them). */
#define SLAB 16

struct vw__slicer {
    vw_ctx *ctx;
    const vw_volume *src;  /* the input, or the prepared f32 copy (read in place) */
    size_t lo[3];          /* the box of src that is classified */
    size_t dim[3];
    int color;
    const float *wlut;     /* window table of integer types up to 16 bits */
    double wlo, wscale;    /* the window of other types */
    const vw__shader *sd;
    const vw__ctable *tab; /* NULL until vw__slicer_set_table */
    int threads;
    size_t slice;          /* voxels per slice */
    size_t row_pad;        /* per-worker row stride of grad, vg, shade (voxels) */
    float *ring;           /* per worker: 3 windowed slices (NULL: read src in place) */
    size_t (*ring_k)[3];   /* per worker: the slice in each ring slot (SIZE_MAX: none) */
    float *grad;           /* per worker: gx, gy, gz rows */
    uint16_t *vg;          /* per worker: one row */
    uint8_t *shade;        /* per worker: one row, nch per voxel */
    size_t (*hist)[4 * 256]; /* per worker: the gradient pre-pass */
};

/* Windowed slice k of the box into dst (nx * ny floats). */
static void window_slice(const vw__slicer *s, size_t k, float *dst)
{
    const vw_volume *v = s->src;
    for (size_t j = 0; j < s->dim[1]; j++) {
        size_t base = ((k + s->lo[2]) * v->dim[1] + j + s->lo[1]) * v->dim[0] + s->lo[0];
        vw__window_span(v, base, s->dim[0], s->wlut, s->wlo, s->wscale, dst + j * s->dim[0]);
    }
}

/* Slice k of the working values for worker w, windowed if need be. */
static const float *slice_at(const vw__slicer *s, int w, size_t k)
{
    if (!s->ring)
        return (const float *)s->src->data + k * s->slice;
    size_t slot = k % 3;
    float *dst = s->ring + ((size_t)w * 3 + slot) * s->slice;
    if (s->ring_k[w][slot] != k) {
        window_slice(s, k, dst);
        s->ring_k[w][slot] = k;
    }
    return dst;
}

typedef struct slab_job {
    vw__slicer *s;
    size_t k0, k1, slab;
    uint8_t *out;  /* classified slices k0.., or NULL: the gradient pre-pass */
    uint16_t *nrm; /* normal codes of slices k0.. (camera mode), or NULL */
} slab_job;

/* The normal codes of a classified row: N = -grad f / |grad f| where the
 * voxel is not transparent (o: its classified bytes, vb each), else 0. */
static void normal_row(const float *gx, const float *gy, const float *gz, const uint8_t *o,
                       size_t vb, size_t nx, uint16_t *nrm)
{
    for (size_t i = 0; i < nx; i++) {
        uint16_t q = vw__normal_code(-gx[i], -gy[i], -gz[i]);
        nrm[i] = o[i * vb + vb - 1] ? q : 0;
    }
}

static void slab_run(void *arg, size_t b, size_t e, int w)
{
    const slab_job *job = arg;
    const vw__slicer *s = job->s;
    const vw__shader *sd = s->sd;
    const size_t nx = s->dim[0], ny = s->dim[1], nz = s->dim[2];
    const size_t vb = (size_t)s->color + 1;
    const size_t np = s->row_pad;
    float *gx = s->grad + (size_t)w * 3 * np, *gy = gx + np, *gz = gy + np;
    uint16_t *vg = s->vg + (size_t)w * np;
    uint8_t *S = s->shade + (size_t)w * 3 * np;
    for (size_t item = b; item < e; item++) {
        size_t ka = job->k0 + item * job->slab;
        size_t kb = ka + job->slab < job->k1 ? ka + job->slab : job->k1;
        for (size_t k = ka; k < kb; k++) {
            int lo_edge = k == 0, hi_edge = k + 1 >= nz;
            const float *zm = slice_at(s, w, lo_edge ? k : k - 1);
            const float *z0 = slice_at(s, w, k);
            const float *zp = slice_at(s, w, hi_edge ? k : k + 1);
            float cz = lo_edge || hi_edge ? 2.0f * sd->gs[2] : sd->gs[2];
            for (size_t j = 0; j < ny; j++) {
                uint8_t *o = job->out ? job->out + ((k - job->k0) * ny + j) * nx * vb : NULL;
                uint16_t *nr = job->nrm ? job->nrm + ((k - job->k0) * ny + j) * nx : NULL;
                if (o && vw__ctable_row_zero(s->tab, z0 + j * nx, nx)) {
                    /* 0 bytes whatever the gradients: skip them and the shading */
                    memset(o, 0, nx * vb);
                    if (nr)
                        memset(nr, 0, nx * sizeof *nr);
                    continue;
                }
                vw__gradient_row(zm, z0, zp, cz, nx, ny, j, sd->gs, gx, gy, gz);
                if (!job->out) {
                    vw__gradient_hist_row(gx, gy, gz, nx, s->hist[w]);
                    continue;
                }
                vw__shade_row(sd, gx, gy, gz, z0 + j * nx, nx, vw__shader_depth(sd, j, k), vg,
                              S, NULL, s->tab);
                vw__classify_span(s->tab, vg, S, nx, o);
                if (nr)
                    normal_row(gx, gy, gz, o, vb, nx, nr);
            }
        }
    }
}

/* Slices [k0, k1) computed (out != NULL) or gradient-counted (out NULL). */
static int run(vw__slicer *s, size_t k0, size_t k1, uint8_t *out, uint16_t *nrm)
{
    size_t n = k1 - k0;
    if (n == 0)
        return VW_OK;
    /* one item per thread (each windows two slices beyond its own), but at
     * most SLAB slices, so that a slow worker does not hold up the rest */
    size_t slab = (n + (size_t)s->threads - 1) / (size_t)s->threads;
    slab = slab < 1 ? 1 : slab > SLAB ? SLAB : slab;
    slab_job job = { s, k0, k1, slab, out, nrm };
    return vw__parallel_for_int(s->ctx, s->threads, (n + slab - 1) / slab, 1, slab_run, &job);
}

static int alloc_workers(vw__slicer *s, int in_place)
{
    vw_ctx *ctx = s->ctx;
    size_t T = (size_t)s->threads, nx = s->dim[0];
    s->slice = s->dim[0] * s->dim[1];
    if (!in_place) {
        size_t bytes;
        if (!vw__mul3(T * 3, s->slice, sizeof(float), &bytes))
            return vw__err(ctx, VW_ERR_LIMIT, "classifying: slices of %zu voxels are too "
                           "large", s->slice);
        s->ring = vw__malloc(ctx, bytes);
        s->ring_k = s->ring ? vw__malloc(ctx, T * sizeof *s->ring_k) : NULL;
        if (!s->ring_k)
            return ctx->status;
        for (size_t w = 0; w < T; w++)
            for (int slot = 0; slot < 3; slot++)
                s->ring_k[w][slot] = SIZE_MAX;
    }
    /* rows padded to 64 voxels: no two workers write one cache line */
    size_t np = s->row_pad = (nx + 63) & ~(size_t)63;
    s->grad = vw__malloc(ctx, T * 3 * np * sizeof *s->grad);
    s->vg = s->grad ? vw__malloc(ctx, T * np * sizeof *s->vg) : NULL;
    s->shade = s->vg ? vw__malloc(ctx, T * 3 * np) : NULL;
    return s->shade ? VW_OK : ctx->status;
}

int vw__slicer_new(vw_ctx *ctx, vw__slicer **out, const vw__slicer_src *src,
                   const vw__shader *sd, int color)
{
    *out = NULL;
    vw__slicer *s = vw__calloc(ctx, 1, sizeof *s);
    if (!s)
        return ctx->status;
    s->ctx = ctx;
    s->src = src->vol;
    memcpy(s->lo, src->lo, sizeof s->lo);
    memcpy(s->dim, src->dim, sizeof s->dim);
    s->color = color;
    s->wlut = src->wlut;
    s->wlo = src->wlo;
    s->wscale = src->wscale;
    s->sd = sd;
    s->threads = vw__threads(ctx, 0);
    int st = alloc_workers(s, src->in_place);
    if (st) {
        vw__slicer_free(s);
        return st;
    }
    *out = s;
    return VW_OK;
}

int vw__slicer_gradient_hist(vw__slicer *s, size_t hist[256])
{
    s->hist = vw__calloc(s->ctx, (size_t)s->threads, sizeof *s->hist);
    int st = s->hist ? run(s, 0, s->dim[2], NULL, NULL) : vw__err_prefix(s->ctx, "classifying");
    for (int w = 0; w < s->threads && !st; w++)
        for (int q = w ? 0 : 256; q < 4 * 256; q++)
            s->hist[0][q % 256] += s->hist[w][q];
    if (!st)
        memcpy(hist, s->hist[0], 256 * sizeof *hist);
    vw__free(s->ctx, s->hist);
    s->hist = NULL;
    return st;
}

void vw__slicer_set_table(vw__slicer *s, const vw__ctable *tab)
{
    s->tab = tab;
}

int vw__slicer_slices(vw__slicer *s, size_t k0, size_t k1, uint8_t *out, uint16_t *nrm)
{
    if (k0 > k1 || k1 > s->dim[2])
        return vw__err(s->ctx, VW_ERR_ARG, "classifying: slices %zu..%zu outside 0..%zu", k0,
                       k1, s->dim[2]);
    return run(s, k0, k1, out, nrm);
}

void vw__slicer_free(vw__slicer *s)
{
    if (!s)
        return;
    vw_ctx *ctx = s->ctx;
    vw__free(ctx, s->ring);
    vw__free(ctx, s->ring_k);
    vw__free(ctx, s->grad);
    vw__free(ctx, s->vg);
    vw__free(ctx, s->shade);
    vw__free(ctx, s->hist);
    vw__free(ctx, s);
}
