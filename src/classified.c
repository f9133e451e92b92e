/* classified.c - the classified (color + opacity) volume. */
#include "render_common.h"

#include <math.h>
#include <string.h>

int vw_classified_new(vw_ctx *ctx, vw_classified **out, const size_t dim[3],
                      const double spacing[3], int color)
{
    size_t count;
    *out = NULL;
    if (color != 1 && color != 3)
        return vw__err(ctx, VW_ERR_ARG, "classified volume: color must be 1 (gray) or 3 (RGB), "
                       "not %d", color);
    for (int a = 0; a < 3; a++) {
        if (dim[a] < 1)
            return vw__err(ctx, VW_ERR_ARG, "classified volume: dimension %d is zero", a);
    }
    if (vw__spacing_check(ctx, VW_ERR_ARG, spacing) != VW_OK)
        return vw__err_prefix(ctx, "classified volume");
    if (!vw__mul3(dim[0], dim[1], dim[2], &count))
        return vw__err(ctx, VW_ERR_LIMIT, "classified volume %zux%zux%zu: too large", dim[0],
                       dim[1], dim[2]);
    vw_classified *cv = vw__calloc(ctx, 1, sizeof *cv);
    if (!cv)
        return ctx->status;
    cv->data = vw__calloc(ctx, count, (size_t)color + 1);
    if (!cv->data) {
        vw__free(ctx, cv);
        return vw__err_prefix(ctx, "allocating a %zux%zux%zu classified volume", dim[0], dim[1],
                              dim[2]);
    }
    cv->ctx = ctx;
    memcpy(cv->dim, dim, sizeof cv->dim);
    memcpy(cv->spacing, spacing, sizeof cv->spacing);
    cv->color = color;
    *out = cv;
    return VW_OK;
}

void vw_classified_free(vw_classified *cv)
{
    if (!cv)
        return;
    vw__free(cv->ctx, cv->data);
    vw__free(cv->ctx, cv->normal);
    vw__free(cv->ctx, cv);
}

int vw_classified_add_normals(vw_classified *cv)
{
    if (cv->normal)
        return VW_OK;
    cv->normal = vw__calloc(cv->ctx, cv->dim[0] * cv->dim[1] * cv->dim[2], sizeof *cv->normal);
    return cv->normal ? VW_OK : vw__err_prefix(cv->ctx, "allocating the normal plane");
}
