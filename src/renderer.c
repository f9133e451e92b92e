/* renderer.c - one renderer object over both renderers: a kind, its
 * options and its input, rendered by one call, so a program that offers
 * both (the command-line tool) picks the kind once and never again. */
#include "vw_internal.h"

struct vw_renderer {
    vw_ctx *ctx;
    vw_renderer_kind kind;
    vw_renderer_opts opts;
    const vw_classified *cv; /* ray caster: the volume it samples */
    vw_rle *own_rle;         /* shear-warp from cv: the encodings made here */
    vw_shearwarp *sw;        /* shear-warp: its per-view buffers */
};

void vw_renderer_opts_init(vw_renderer_opts *opts)
{
    vw_render_opts_init(&opts->render);
    opts->warp_filter = VW_WARP_BILINEAR;
    opts->supersample = 0;
    opts->slices = 1; /* off: see vw_shearwarp_set_slices */
}

/* The renderer without its input. */
static int renderer_alloc(vw_ctx *ctx, vw_renderer **out, vw_renderer_kind kind,
                          const vw_renderer_opts *opts)
{
    *out = NULL;
    if (kind != VW_RENDERER_SHEARWARP && kind != VW_RENDERER_RAYCAST)
        return vw__err(ctx, VW_ERR_ARG, "renderer: unknown kind %d", (int)kind);
    vw_renderer *r = vw__calloc(ctx, 1, sizeof *r);
    if (!r)
        return ctx->status;
    r->ctx = ctx;
    r->kind = kind;
    if (opts)
        r->opts = *opts;
    else
        vw_renderer_opts_init(&r->opts);
    *out = r;
    return VW_OK;
}

/* Sets up the shear-warp renderer over rle; frees r on failure. */
static int shearwarp_setup(vw_renderer **out, const vw_rle *rle)
{
    vw_renderer *r = *out;
    if (vw_shearwarp_new(r->ctx, &r->sw, rle) != VW_OK ||
        vw_shearwarp_set_filter(r->sw, r->opts.warp_filter) != VW_OK ||
        vw_shearwarp_set_supersample(r->sw, r->opts.supersample) != VW_OK ||
        vw_shearwarp_set_slices(r->sw, r->opts.slices) != VW_OK) {
        int st = r->ctx->status;
        vw_renderer_free(r);
        *out = NULL;
        return st;
    }
    return VW_OK;
}

int vw_renderer_new(vw_ctx *ctx, vw_renderer **out, vw_renderer_kind kind,
                    const vw_renderer_opts *opts, const vw_classified *cv)
{
    int st = renderer_alloc(ctx, out, kind, opts);
    if (st != VW_OK)
        return st;
    vw_renderer *r = *out;
    if (!cv) {
        vw_renderer_free(r);
        *out = NULL;
        return vw__err(ctx, VW_ERR_ARG, "renderer: no classified volume");
    }
    if (kind == VW_RENDERER_RAYCAST) {
        r->cv = cv;
        return VW_OK;
    }
    st = vw_rle_build(ctx, &r->own_rle, cv, r->opts.render.min_opacity);
    if (st != VW_OK) {
        vw_renderer_free(r);
        *out = NULL;
        return st;
    }
    return shearwarp_setup(out, r->own_rle);
}

int vw_renderer_new_rle(vw_ctx *ctx, vw_renderer **out, const vw_renderer_opts *opts,
                        const vw_rle *rle)
{
    int st = renderer_alloc(ctx, out, VW_RENDERER_SHEARWARP, opts);
    if (st != VW_OK)
        return st;
    return shearwarp_setup(out, rle);
}

int vw_renderer_render(vw_renderer *r, vw_image *out, const vw_view *view)
{
    if (r->kind == VW_RENDERER_SHEARWARP)
        return vw_shearwarp_render(r->sw, out, view, &r->opts.render);
    return vw_raycast(r->ctx, out, r->cv, view, &r->opts.render);
}

vw_renderer_kind vw_renderer_get_kind(const vw_renderer *r) { return r->kind; }

void vw_renderer_free(vw_renderer *r)
{
    if (!r)
        return;
    vw_shearwarp_free(r->sw);
    vw_rle_free(r->own_rle);
    vw__free(r->ctx, r);
}
