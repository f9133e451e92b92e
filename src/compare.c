/* compare.c - image comparison metrics (RMSE, PSNR, max difference, count
 * of differing pixels), used to check shear-warp against the ray caster
 * and rendered images against golden files. */
#include "vw_internal.h"

#include <math.h>
#include <string.h>

static double sample_at(const vw_image *img, const uint8_t *row, size_t s)
{
    if (img->depth == 16) {
        uint16_t v;
        memcpy(&v, row + 2 * s, 2);
        return v;
    }
    return row[s];
}

int vw_image_compare(vw_ctx *ctx, vw_image_diff *out, const vw_image *a, const vw_image *b,
                     double threshold)
{
    memset(out, 0, sizeof *out);
    if (!a || !b || !a->data || !b->data)
        return vw__err(ctx, VW_ERR_ARG, "comparing images: missing image");
    if (a->width != b->width || a->height != b->height || a->channels != b->channels ||
        a->depth != b->depth)
        return vw__err(ctx, VW_ERR_ARG,
                       "comparing images: %dx%d with %d channel(s) of %d bits vs %dx%d with "
                       "%d channel(s) of %d bits: shapes differ", a->width, a->height,
                       a->channels, a->depth, b->width, b->height, b->channels, b->depth);
    if (!(threshold >= 0) || !isfinite(threshold))
        return vw__err(ctx, VW_ERR_ARG, "comparing images: threshold %g: must be >= 0",
                       threshold);
    size_t nc = (size_t)a->channels, w = (size_t)a->width;
    double sum = 0, maxd = 0;
    size_t differing = 0;
    for (int y = 0; y < a->height; y++) {
        const uint8_t *ra = (const uint8_t *)a->data + (size_t)y * a->stride;
        const uint8_t *rb = (const uint8_t *)b->data + (size_t)y * b->stride;
        double rowsum = 0; /* per row, so long sums keep their precision */
        for (size_t x = 0; x < w; x++) {
            int off = 0;
            for (size_t c = 0; c < nc; c++) {
                double d = fabs(sample_at(a, ra, x * nc + c) - sample_at(b, rb, x * nc + c));
                rowsum += d * d;
                if (d > maxd)
                    maxd = d;
                if (d > threshold)
                    off = 1;
            }
            differing += (size_t)off;
        }
        sum += rowsum;
    }
    double peak = a->depth == 16 ? 65535.0 : 255.0;
    out->pixels = w * (size_t)a->height;
    out->rmse = sqrt(sum / ((double)out->pixels * (double)nc));
    out->psnr = out->rmse > 0 ? 20.0 * log10(peak / out->rmse) : INFINITY;
    out->max_abs = maxd;
    out->differing = differing;
    return VW_OK;
}
