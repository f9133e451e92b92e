/* slicer.c - the streaming classifier: window -> gradient (central
 * differences, section 3) -> normal -> equation 2 -> table of section 5.1
 * -> classified voxel, in one pass over z-slabs with a 3-slice window per
 * worker, without the f32 copy of the prepared volume or the per-voxel
 * store of section 5.1 (nobody reclassifies this result).  The row kernels
 * are the ones of the two-stage path (vw_prep + vw_shaded_new +
 * vw_shaded_classify), so both give the same bytes. */
#include "slicer.h"

#include <string.h>

/* Slices per work item at most: every item windows up to two slices
 * beyond its own (unless its worker just windowed them). */
#define SLAB 16

struct vw__slicer {
    vw_ctx *ctx;
    const vw_volume *src; /* the input, or `own` */
    vw_volume *own;       /* the prepared f32 copy (blur, resample, crop of wide types) */
    size_t lo[3];         /* the box of src that is classified */
    size_t dim[3];
    double spacing[3];
    int color;
    const float *wlut;    /* window table of integer types up to 16 bits */
    float *wlut_own;
    double wlo, wscale;   /* the window of other types */
    vw__shader sd;
    vw__ctable tab;
    int threads;
    size_t slice;         /* voxels per slice */
    size_t row_pad;       /* per-worker row stride of grad, vg, shade (voxels) */
    float *ring;          /* per worker: 3 windowed slices (NULL: read own in place) */
    size_t (*ring_k)[3];  /* per worker: the slice in each ring slot (SIZE_MAX: none) */
    float *grad;          /* per worker: gx, gy, gz rows */
    uint16_t *vg;         /* per worker: one row */
    uint8_t *shade;       /* per worker: one row, nch per voxel */
    size_t (*hist)[4 * 256]; /* per worker: the gradient pre-pass */
    vw_classified *whole; /* with an opacity blur: the whole result */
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
        return (const float *)s->own->data + k * s->slice;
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
} slab_job;

static void slab_run(void *arg, size_t b, size_t e, int w)
{
    const slab_job *job = arg;
    const vw__slicer *s = job->s;
    const vw__shader *sd = &s->sd;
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
                if (o && vw__ctable_row_zero(&s->tab, z0 + j * nx, nx)) {
                    /* 0 bytes whatever the gradients: skip them and the shading */
                    memset(o, 0, nx * vb);
                    continue;
                }
                vw__gradient_row(zm, z0, zp, cz, nx, ny, j, sd->gs, gx, gy, gz);
                if (!job->out) {
                    vw__gradient_hist_row(gx, gy, gz, nx, s->hist[w]);
                    continue;
                }
                vw__shade_row(sd, gx, gy, gz, z0 + j * nx, nx, vw__shader_depth(sd, j, k), vg,
                              S, NULL, &s->tab);
                vw__classify_span(&s->tab, vg, S, nx, o);
            }
        }
    }
}

/* Slices [k0, k1) computed (out != NULL) or gradient-counted (out NULL). */
static int run(vw__slicer *s, size_t k0, size_t k1, uint8_t *out)
{
    size_t n = k1 - k0;
    if (n == 0)
        return VW_OK;
    /* one item per thread (each windows two slices beyond its own), but at
     * most SLAB slices, so that a slow worker does not hold up the rest */
    size_t slab = (n + (size_t)s->threads - 1) / (size_t)s->threads;
    slab = slab < 1 ? 1 : slab > SLAB ? SLAB : slab;
    slab_job job = { s, k0, k1, slab, out };
    return vw__parallel_for(s->ctx, s->threads, (n + slab - 1) / slab, 1, slab_run, &job);
}

static int check_crop(vw_ctx *ctx, const vw_volume *in, const vw_prep_opts *o)
{
    for (int a = 0; a < 3 && o->crop; a++)
        if (o->crop_lo[a] >= o->crop_hi[a] || o->crop_hi[a] > in->dim[a])
            return vw__err(ctx, VW_ERR_ARG, "cropping: axis %c range %zu:%zu is empty or "
                           "outside 0:%zu", "xyz"[a], o->crop_lo[a], o->crop_hi[a],
                           in->dim[a]);
    return VW_OK;
}

/* The source: the input read through its crop box and window, or (for
 * whole-volume preparation) the prepared copy. */
static int setup_source(vw__slicer *s, const vw_volume *vol, const vw_prep_opts *o,
                        vw_prep_info *info, int moments)
{
    vw_ctx *ctx = s->ctx;
    double off;
    int st = vw__prep_check(ctx, o);
    if (!st)
        st = check_crop(ctx, vol, o);
    if (st)
        return st;
    int lut = vw__value_bins(vol->type, &off) != 0;
    if (vw__prep_is_whole_volume(o, vol->spacing) || (o->crop && !lut)) {
        if ((st = vw_prep(ctx, &s->own, info, vol, o)))
            return st;
        s->src = s->own;
        memcpy(s->dim, s->own->dim, sizeof s->dim);
        memcpy(s->spacing, s->own->spacing, sizeof s->spacing);
        return VW_OK;
    }
    if ((st = vw__prep_window(ctx, vol, o, info, moments)))
        return vw__err_prefix(ctx, "preparing the volume");
    s->src = vol;
    for (int a = 0; a < 3; a++) {
        s->lo[a] = o->crop ? o->crop_lo[a] : 0;
        s->dim[a] = o->crop ? o->crop_hi[a] - o->crop_lo[a] : vol->dim[a];
    }
    memcpy(s->spacing, vol->spacing, sizeof s->spacing);
    s->wlo = info->lo;
    s->wscale = 1.0 / (info->hi - info->lo);
    if (lut) {
        s->wlut = s->wlut_own = vw__window_lut(ctx, vol->type, info->lo, info->hi);
        if (!s->wlut)
            return vw__err_prefix(ctx, "preparing the volume");
    }
    return VW_OK;
}

static int alloc_workers(vw__slicer *s)
{
    vw_ctx *ctx = s->ctx;
    size_t T = (size_t)s->threads, nx = s->dim[0];
    s->slice = s->dim[0] * s->dim[1];
    if (!s->own) {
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

int vw__slicer_new(vw_ctx *ctx, vw__slicer **out, const vw_volume *vol, const vw_params *p)
{
    vw_prep_info info;
    vw_transfer t;
    *out = NULL;
    vw__slicer *s = vw__calloc(ctx, 1, sizeof *s);
    if (!s)
        return ctx->status;
    s->ctx = ctx;
    s->color = p->color;
    s->threads = vw__threads(ctx, 0);
    int st = setup_source(s, vol, &p->prep, &info, vw__transfer_uses_sigma(&p->transfer));
    if (!st)
        st = vw__shader_init(ctx, &s->sd, &p->shading, p->color, s->dim, s->spacing);
    if (!st)
        st = vw__transfer_prepare(ctx, &t, &p->transfer, &info, p->blur_opacity);
    if (!st && (st = alloc_workers(s)))
        vw__err_prefix(ctx, "classifying");
    if (!st && t.gradient_max == 0 && vw__transfer_uses_gmax(&t)) {
        /* the automatic gradient_max needs every voxel's q_g first */
        s->hist = vw__calloc(ctx, (size_t)s->threads, sizeof *s->hist);
        st = s->hist ? run(s, 0, s->dim[2], NULL) : vw__err_prefix(ctx, "classifying");
        for (int w = 0; w < s->threads && !st; w++)
            for (int q = w ? 0 : 256; q < 4 * 256; q++)
                s->hist[0][q % 256] += s->hist[w][q];
        if (!st)
            t.gradient_max = vw__gradient_max(s->hist[0]);
        vw__free(ctx, s->hist);
        s->hist = NULL;
    }
    if (!st && (st = vw__ctable_new(ctx, &s->tab, &t, s->sd.shade_max, s->color, s->sd.nch)))
        vw__err_prefix(ctx, "classifying");
    if (!st && p->blur_opacity > 0) {
        /* section 5.2's opacity blur needs every slice first */
        st = vw_classified_new(ctx, &s->whole, s->dim, s->spacing, s->color);
        if (!st)
            st = run(s, 0, s->dim[2], s->whole->data);
        if (!st)
            st = vw__blur_opacity(ctx, s->whole, p->blur_opacity);
        if (st)
            vw__err_prefix(ctx, "classifying");
    }
    if (st) {
        vw__slicer_free(s);
        return st;
    }
    *out = s;
    return VW_OK;
}

void vw__slicer_info(const vw__slicer *s, size_t dim[3], double spacing[3], int *color)
{
    memcpy(dim, s->dim, sizeof s->dim);
    memcpy(spacing, s->spacing, sizeof s->spacing);
    *color = s->color;
}

int vw__slicer_slices(vw__slicer *s, size_t k0, size_t k1, uint8_t *out)
{
    if (k0 > k1 || k1 > s->dim[2])
        return vw__err(s->ctx, VW_ERR_ARG, "classifying: slices %zu..%zu outside 0..%zu", k0,
                       k1, s->dim[2]);
    if (s->whole) {
        size_t bytes = s->slice * (size_t)(s->color + 1);
        memcpy(out, s->whole->data + k0 * bytes, (k1 - k0) * bytes);
        return VW_OK;
    }
    return run(s, k0, k1, out);
}

void vw__slicer_free(vw__slicer *s)
{
    if (!s)
        return;
    vw_ctx *ctx = s->ctx;
    vw_volume_free(s->own);
    vw__free(ctx, s->wlut_own);
    vw__ctable_free(ctx, &s->tab);
    vw__free(ctx, s->ring);
    vw__free(ctx, s->ring_k);
    vw__free(ctx, s->grad);
    vw__free(ctx, s->vg);
    vw__free(ctx, s->shade);
    vw__free(ctx, s->hist);
    vw_classified_free(s->whole);
    vw__free(ctx, s);
}
