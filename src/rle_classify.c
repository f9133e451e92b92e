/* rle_classify.c - the low-memory precompute (issue 10): classified
 * z-slices go straight from the streaming classifier (slicer.c) into the
 * run-length encoder (rle.c), so the dense classified volume never
 * exists. */
#include "pipeline.h"
#include "rle_build.h"

static int slicer_get(void *user, size_t k0, size_t k1, uint8_t *buf, const uint8_t **out)
{
    *out = buf;
    return vw__slicer_slices(user, k0, k1, buf);
}

int vw_rle_classify(vw_ctx *ctx, vw_rle **out, const vw_volume *vol, const vw_params *p,
                    double min_opacity)
{
    *out = NULL;
    if (!vol || !p)
        return vw__err(ctx, VW_ERR_ARG, "classifying into run-length encodings: no volume "
                       "or no parameters");
    if (!(min_opacity >= 0 && min_opacity <= 1))
        return vw__err(ctx, VW_ERR_ARG, "run-length encoding: minimum opacity %g is not in "
                       "0..1", min_opacity);
    vw__slicer *s;
    int st = vw__slicer_new(ctx, &s, vol, p);
    if (st)
        return st;
    size_t dim[3];
    double spacing[3];
    int color;
    vw__slicer_info(s, dim, spacing, &color);
    vw__slice_src src = { slicer_get, s, 0 };
    st = vw__rle_stream(ctx, out, dim, spacing, color, min_opacity, &src);
    vw__slicer_free(s);
    return st;
}
