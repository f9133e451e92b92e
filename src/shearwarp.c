/* shearwarp.c - the shear-warp renderer object: factor the view, build the
 * per-view opacity tables, composite the slices, warp.  The intermediate
 * image and the per-worker scratch are sized on the first frame for the
 * largest view of any principal axis, so a rotation sequence allocates
 * nothing after its first frame, except, with intermediate slices, on the
 * first oblique view of each principal axis (its denser encoding, which
 * the first renderer of the vw_rle to need it builds and keeps there for
 * all of them). */
#include "rle_slices.h"
#include "persp.h"

#include <math.h>
#include <string.h>

struct vw_shearwarp {
    vw_ctx *ctx;
    const vw_rle *rle;
    int filter;
    int ss;              /* vw_shearwarp_set_supersample's setting */
    float *img;          /* intermediate image (premultiplied, padded) */
    size_t img_floats;
    int16_t *fix;        /* the warp's fixed-point image */
    size_t fix_samples;
    int32_t *rows;       /* per intermediate row: span written (2 x h_max) */
    size_t rows_cap;     /* rows allocated for (h_max of the largest frame) */
    char *scratch;       /* per-worker compositor scratch */
    size_t scratch_bytes; /* per worker */
    int workers;
    size_t ni_max, w_max, h_max;
    vw__lit_buf lit;     /* camera mode: the per-view shading table and its cache */
    vw__swp *persp;      /* perspective frames' buffers (persp.h), made on first use */
    int slices;          /* vw_shearwarp_set_slices's setting */
    const vw__rle_axis *dense[3]; /* per principal axis: the vw_rle's encoding with
                              intermediate slices this renderer last used */
    int dense_m[3];      /* its slices per voxel slice (0: none yet; -1: it
                            would exceed the memory limit, automatic setting) */
    /* the last frame, for the tests */
    vw_factor f;
    size_t stride;
    int have_frame;
};

int vw_shearwarp_new(vw_ctx *ctx, vw_shearwarp **out, const vw_rle *rle)
{
    *out = NULL;
    if (!rle)
        return vw__err(ctx, VW_ERR_ARG, "shear-warp renderer: no run-length encoding");
    vw_shearwarp *sw = vw__calloc(ctx, 1, sizeof *sw);
    if (!sw)
        return ctx->status;
    sw->ctx = ctx;
    sw->rle = rle;
    sw->slices = 1; /* intermediate slices off unless asked (vw_shearwarp_set_slices) */
    *out = sw;
    return VW_OK;
}

/* Bounds over the three axes: |shear| <= 1, so the intermediate image is
 * at most ssi (ni + nk + 1) x ss (nj + nk + 1). */
static void size_bounds(vw_shearwarp *sw)
{
    const vw_rle *rle = sw->rle;
    sw->ni_max = sw->w_max = sw->h_max = 0;
    for (int c = 0; c < 3; c++) {
        const vw__rle_axis *ax = &rle->axis[c];
        size_t ssi = (size_t)vw__supersample_pick(sw->ss, rle->spacing, c, 0);
        size_t ss = (size_t)vw__supersample_pick(sw->ss, rle->spacing, c, 1);
        size_t w = ssi * (ax->ni + ax->nk + 2), h = ss * (ax->nj + ax->nk + 2);
        if (ax->ni > sw->ni_max)
            sw->ni_max = ax->ni;
        if (w > sw->w_max)
            sw->w_max = w;
        if (h > sw->h_max)
            sw->h_max = h;
    }
}

void vw_shearwarp_free(vw_shearwarp *sw)
{
    if (!sw)
        return;
    vw__free(sw->ctx, sw->img);
    vw__free(sw->ctx, sw->fix);
    vw__free(sw->ctx, sw->rows);
    vw__free(sw->ctx, sw->scratch);
    vw__lit_buf_free(sw->ctx, &sw->lit);
    vw__swp_free(sw->ctx, sw->persp);
    vw__free(sw->ctx, sw);
}

int vw_shearwarp_set_filter(vw_shearwarp *sw, vw_warp_filter filter)
{
    if (filter != VW_WARP_BILINEAR && filter != VW_WARP_BICUBIC)
        return vw__err(sw->ctx, VW_ERR_ARG, "shear-warp: unknown warp filter %d", (int)filter);
    sw->filter = filter;
    return VW_OK;
}

int vw_shearwarp_set_supersample(vw_shearwarp *sw, int ss)
{
    if (ss < -VW_SUPERSAMPLE_MAX || ss > VW_SUPERSAMPLE_MAX)
        return vw__err(sw->ctx, VW_ERR_ARG, "shear-warp: supersampling %d: must be -%d "
                       "(automatic, capped) .. %d", ss, VW_SUPERSAMPLE_MAX, VW_SUPERSAMPLE_MAX);
    sw->ss = ss;
    return VW_OK;
}

int vw_shearwarp_set_slices(vw_shearwarp *sw, int slices)
{
    if (slices < 0 || slices > VW_SLICES_MAX)
        return vw__err(sw->ctx, VW_ERR_ARG, "shear-warp: intermediate slices %d: must be 0 "
                       "(automatic), 1 (off) or 2..%d", slices, VW_SLICES_MAX);
    sw->slices = slices;
    for (int c = 0; c < 3; c++)
        if (sw->dense_m[c] < 0)
            sw->dense_m[c] = 0; /* a new setting may try again */
    return VW_OK;
}

size_t vw_shearwarp_slice_bytes(const vw_shearwarp *sw)
{
    size_t n = 0;
    for (int c = 0; c < 3; c++)
        if (sw->dense[c])
            n += vw__rle_axis_bytes(sw->dense[c], sw->rle->vbytes);
    return n;
}

/* The view with m - 1 intermediate slices between voxel slices: the
 * principal axis's denser encoding (the vw_rle's, built now if no
 * renderer of it has yet) and the factorization of the volume it encodes,
 * whose index k' is m times the voxel slice's (M's column c over m), with
 * the sample length of the 1 / m step.  The supersampling is the one of
 * the voxel volume (its spacing), and so is the axis order (which depends
 * only on the slice axes' spacings).  The automatic setting renders
 * without slices (*ax unchanged, VW_OK, the context's error as it was)
 * where they would exceed the memory limit, and does not try that axis
 * again; an allocation that fails is an error as anywhere else. */
static int dense_view(vw_shearwarp *sw, vw_factor *f, const double M[3][4], int m,
                      int threads, const vw__rle_axis **ax)
{
    vw_ctx *ctx = sw->ctx;
    const vw_rle *rle = sw->rle;
    int c = f->axis, st, automatic = sw->slices == 0;
    if (automatic && sw->dense_m[c] < 0)
        return VW_OK;
    if (sw->dense_m[c] != m) {
        sw->dense[c] = NULL;
        sw->dense_m[c] = 0;
        int status = ctx->status;
        char saved[VW_ERRLEN];
        memcpy(saved, ctx->err, sizeof saved);
        st = vw__rle_dense_get(ctx, rle, c, m, threads, &sw->dense[c]);
        if (st == VW_ERR_LIMIT && automatic) {
            ctx->status = status;
            memcpy(ctx->err, saved, sizeof saved);
            sw->dense_m[c] = -1;
            return VW_OK;
        }
        if (st != VW_OK)
            return st;
        sw->dense_m[c] = m;
    }
    double Md[3][4];
    memcpy(Md, M, sizeof Md);
    for (int r = 0; r < 3; r++)
        Md[r][c] /= m;
    size_t dim[3] = { rle->dim[0], rle->dim[1], rle->dim[2] };
    dim[c] = sw->dense[c]->nk;
    if ((st = vw__factor(ctx, f, Md, dim, rle->spacing, sw->ss)) != VW_OK)
        return st;
    if (f->axis != c)
        return vw__err(ctx, VW_ERR_ARG, "shear-warp: intermediate slices changed the "
                       "principal axis");
    double li = f->si * rle->spacing[f->perm[0]], lj = f->sj * rle->spacing[f->perm[1]],
           lk = rle->spacing[c] / m;
    f->sample_length = sqrt(li * li + lj * lj + lk * lk);
    *ax = sw->dense[c];
    return VW_OK;
}

/* Makes sure the buffers hold a frame for `workers` workers. */
static int size_buffers(vw_shearwarp *sw, int workers, int nc)
{
    vw_ctx *ctx = sw->ctx;
    size_bounds(sw);
    size_t floats;
    if (!vw__mul3(sw->w_max, sw->h_max, (size_t)nc, &floats))
        return vw__err(ctx, VW_ERR_LIMIT, "shear-warp: intermediate image too large");
    if (floats > sw->img_floats) {
        float *p = vw__realloc(ctx, sw->img, floats * sizeof(float));
        if (!p)
            return vw__err_prefix(ctx, "allocating the intermediate image");
        sw->img = p;
        sw->img_floats = floats;
    }
    size_t fs = vw__fix_samples(sw->w_max, sw->h_max);
    if (fs > sw->fix_samples) {
        int16_t *p = vw__realloc(ctx, sw->fix, fs * sizeof(int16_t));
        if (!p)
            return vw__err_prefix(ctx, "allocating the warp's image");
        sw->fix = p;
        sw->fix_samples = fs;
    }
    if (sw->h_max > sw->rows_cap) {
        int32_t *p = vw__realloc(ctx, sw->rows, 2 * sw->h_max * sizeof *sw->rows);
        if (!p)
            return vw__err_prefix(ctx, "allocating the row spans");
        sw->rows = p;
        sw->rows_cap = sw->h_max;
    }
    /* per worker; it grows with the intermediate width too (a higher
     * supersampling set after a first frame) */
    size_t per = vw__composite_scratch(sw->ni_max, sw->w_max);
    if (workers > sw->workers || per > sw->scratch_bytes) {
        if (per < sw->scratch_bytes)
            per = sw->scratch_bytes;
        if (workers < sw->workers)
            workers = sw->workers;
        size_t all;
        if (!vw__mul(per, (size_t)workers, &all))
            return vw__err(ctx, VW_ERR_LIMIT, "shear-warp: scratch too large");
        char *p = vw__realloc(ctx, sw->scratch, all);
        if (!p)
            return vw__err_prefix(ctx, "allocating the compositing scratch");
        sw->scratch = p;
        sw->scratch_bytes = per;
        sw->workers = workers;
    }
    return VW_OK;
}

int vw_shearwarp_render(vw_shearwarp *sw, vw_image *out, const vw_view *view,
                        const vw_render_opts *opts)
{
    vw_ctx *ctx = sw->ctx;
    const vw_rle *rle = sw->rle;
    vw_render_opts def;
    if (!opts) {
        vw_render_opts_init(&def);
        opts = &def;
    }
    int och = rle->color + (opts->alpha != 0); /* a transparent background: + alpha */
    if (!out || !out->data || out->width != view->width || out->height != view->height ||
        out->channels != och || out->depth != 8)
        return vw__err(ctx, VW_ERR_ARG, "shear-warp: the output image must be %dx%d, %d "
                       "channel(s), 8 bits", view->width, view->height, och);
    int st = vw__render_opts_check(ctx, "shear-warp", opts);
    if (st != VW_OK)
        return st;
    double M[3][4];
    st = vw_view_matrix(ctx, M, view, rle->dim, rle->spacing);
    if (st != VW_OK)
        return st;
    if (view->fov > 0 && opts->nclip != 0)
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "shear-warp: clip planes with a perspective "
                       "view are not supported (the ray caster renders them)");
    if (view->fov > 0) /* its own factorization, compositor and warp */
        return vw__shearwarp_persp(ctx, &sw->persp, rle, out, view, opts);
    vw_factor *f = &sw->f;
    st = vw__factor(ctx, f, M, rle->dim, rle->spacing, sw->ss);
    if (st != VW_OK)
        return st;
    /* oblique views: intermediate slices where one sample per voxel slice
     * would be too sparse along the rays */
    int threads = vw__threads(ctx, opts->threads);
    const vw__rle_axis *ax = &rle->axis[f->axis];
    int m = vw__slices_pick(sw->slices, f, rle->spacing);
    if (m > 1 && (st = dense_view(sw, f, M, m, threads, &ax)) != VW_OK)
        return st;
    if (ax == &rle->axis[f->axis])
        m = 1; /* no slices after all */
    int nc = rle->color + 1;
    st = size_buffers(sw, threads, nc);
    if (st != VW_OK)
        return st;

    /* Opacity correction for the sheared sample spacing, once per view. */
    float alpha[256], cscale[256];
    int min_byte = vw__opacity_threshold(opts->min_opacity);
    if (min_byte < rle->min_byte)
        min_byte = rle->min_byte;
    vw__opacity_tables(alpha, cscale, f->sample_length / vw__spacing_min(rle->spacing),
                       min_byte);

    sw->stride = (size_t)f->width * nc;
    vw__fiximg fx = { .fix = sw->fix, .lanes = opts->alpha ? nc : nc == 4 ? 4 : 1,
                      .W = f->width, .H = f->height, .alpha = opts->alpha != 0 };
    fx.fstride = (size_t)(f->width + 2 * VW__PAD) * fx.lanes;
    /* gray: the mean of the background color, as the ray caster does */
    for (int c = 0; c < 3 && !fx.alpha; c++)
        fx.bg[c] = (float)(nc == 2 ? (opts->background[0] + opts->background[1] +
                                      opts->background[2]) / 3.0
                                   : opts->background[c]);
    /* The camera mode: this view's shading table (vw__lit). */
    vw__lit lit;
    if (rle->lit && (st = vw__lit_view(ctx, &sw->lit, "shear-warp", &lit, &opts->lighting, M,
                                       rle->dim, rle->spacing, rle->color, threads)) != VW_OK)
        return st;
    /* clip planes in the factorization's index space (i', j', k'): k'
     * counts m slices per voxel slice */
    double hv[VW_CLIP_MAX][4];
    vw__clip_cap cap[VW_CLIP_MAX];
    int nclip;
    if ((st = vw__clip_index(ctx, "shear-warp", opts, M, rle->dim, rle->spacing, rle->lit, hv,
                             cap, &nclip)) != VW_OK)
        return st;
    vw__composite_job job = {
        .vb = rle->vbytes, .lit = rle->lit ? &lit : NULL,
        .ax = ax, .f = f, .nc = nc, .alpha = alpha, .cscale = cscale,
        .early = (float)opts->early_termination, .img = sw->img, .stride = sw->stride,
        .fx = &fx, .row_lo = sw->rows, .row_hi = sw->rows + sw->h_max,
        .scratch = sw->scratch, .scratch_bytes = sw->scratch_bytes, .ctx = ctx,
    };
    job.nclip = nclip;
    for (int c = 0; c < nclip; c++) {
        for (int a = 0; a < 3; a++)
            job.clip[c][a] = hv[c][f->perm[a]] / (a == 2 ? m : 1);
        job.clip[c][3] = hv[c][3];
        job.cap[c] = cap[c];
        job.ncap += cap[c].code != 0;
    }
    if (rle->lit) {
        job.cue_d0 = lit.d0;
        for (int a = 0; a < 3; a++)
            job.cue_step[a] = lit.dstep[f->perm[a]];
        job.cue_step[2] /= m; /* k' counts intermediate slices */
    }
    st = vw__composite(&job, threads);
    if (st != VW_OK)
        return st;
    if (vw_ctx_interrupted(ctx))
        return vw__err(ctx, VW_ERR_INTERRUPTED, "shear-warp: interrupted");
    sw->have_frame = 1;
    st = vw__warp(ctx, out, &fx, f, sw->filter, threads);
    if (st != VW_OK)
        return st;
    if (vw_ctx_interrupted(ctx))
        return vw__err(ctx, VW_ERR_INTERRUPTED, "shear-warp: interrupted");
    return VW_OK;
}

const float *vw__shearwarp_intermediate(const vw_shearwarp *sw, size_t *stride, int *nc,
                                        vw_factor *f)
{
    if (!sw->have_frame)
        return NULL;
    *stride = sw->stride;
    *nc = sw->rle->color + 1;
    *f = sw->f;
    return sw->img;
}
