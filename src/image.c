/* image.c - image buffers. */
#include "vw_internal.h"

int vw_image_new(vw_ctx *ctx, vw_image **out, int width, int height, int channels, int depth)
{
    size_t row, bytes;
    *out = NULL;
    if (width < 1 || height < 1 || channels < 1 || channels > 4 || (depth != 8 && depth != 16))
        return vw__err(ctx, VW_ERR_ARG, "image %dx%d with %d channels of %d bits: invalid",
                       width, height, channels, depth);
    if (!vw__mul3((size_t)width, (size_t)channels, (size_t)depth / 8, &row) ||
        !vw__mul(row, (size_t)height, &bytes))
        return vw__err(ctx, VW_ERR_LIMIT, "image %dx%d is too large", width, height);
    vw_image *img = vw__calloc(ctx, 1, sizeof *img);
    if (!img)
        return ctx->status;
    img->data = vw__calloc(ctx, 1, bytes);
    if (!img->data) {
        vw__free(ctx, img);
        return ctx->status;
    }
    img->ctx = ctx;
    img->width = width;
    img->height = height;
    img->channels = channels;
    img->depth = depth;
    img->stride = row;
    img->owned = 1;
    *out = img;
    return VW_OK;
}

void vw_image_free(vw_image *img)
{
    if (!img)
        return;
    if (img->owned)
        vw__free(img->ctx, img->data);
    vw__free(img->ctx, img);
}
