/* fuzz_render.c - libFuzzer harness for the render paths.
 *
 * Reads a volume of any format the readers detect from the input (as
 * fuzz_read.c does for one format), and when it is small (at most 32^3
 * voxels, so an input runs in milliseconds) classifies it with the
 * default parameters and renders a 64 x 64 view with both renderers, the
 * way a program embedding the library would: vw_classify_volume + the ray
 * caster, vw_rle_build + the shear-warp renderer, and the streaming
 * precompute vw_rle_classify + shear-warp, whose encodings the header
 * promises are byte for byte those of vw_rle_build (so both shear-warp
 * images must be equal).  The view's angles, the color mode and the
 * lighting mode (baked or per view) come from the input's last bytes, so
 * the fuzzer also explores them. */
#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "voxwarp.h"

#define SIDE 64

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* renders `rle` into a new image, NULL if any step failed */
static vw_image *shearwarp(vw_ctx *ctx, const vw_rle *rle, const vw_view *view,
                           const vw_render_opts *ro, int color)
{
    vw_shearwarp *sw = NULL;
    vw_image *img = NULL;
    if (vw_shearwarp_new(ctx, &sw, rle) == VW_OK &&
        vw_image_new(ctx, &img, SIDE, SIDE, color, 8) == VW_OK &&
        vw_shearwarp_render(sw, img, view, ro) != VW_OK) {
        vw_image_free(img);
        img = NULL;
    }
    vw_shearwarp_free(sw);
    return img;
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    if (!ctx)
        return 0;
    vw_ctx_set_max_memory(ctx, (size_t)256 << 20);
    vw_ctx_set_warning_handler(ctx, NULL, NULL);
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.allow_detached = 0;
    vw_volume *vol = NULL;
    if (vw_volume_read_mem(ctx, &vol, data, size, "fuzz", &o) != VW_OK ||
        vw_volume_count(vol) > 32 * 32 * 32) {
        vw_volume_free(vol);
        vw_ctx_free(ctx);
        return 0;
    }
    vw_params p;
    vw_params_init(&p);
    vw_render_opts ro;
    vw_render_opts_init(&ro);
    vw_view view;
    vw_view_init(&view);
    view.width = view.height = SIDE;
    if (size >= 3) {
        view.azimuth = data[size - 1] * (360.0 / 256);
        view.elevation = data[size - 2] * (180.0 / 256) - 90;
        view.up_axis = data[size - 3] % 3;
    }
    /* and the color mode and the lighting mode (the camera mode's
     * per-view table and its decoding) */
    if (size >= 4) {
        p.channels = data[size - 4] & 1 ? 3 : 1;
        p.lighting = data[size - 4] & 2 ? VW_LIGHTING_CAMERA : VW_LIGHTING_BAKED;
    }
    vw_classified *cv = NULL;
    vw_rle *rle = NULL, *streamed = NULL;
    vw_image *ray = NULL, *sw = NULL, *sw2 = NULL;
    if (vw_classify_volume(ctx, &cv, vol, &p) == VW_OK) {
        if (vw_image_new(ctx, &ray, SIDE, SIDE, cv->color, 8) == VW_OK)
            vw_raycast(ctx, ray, cv, &view, &ro);
        if (vw_rle_build(ctx, &rle, cv, ro.min_opacity) == VW_OK)
            sw = shearwarp(ctx, rle, &view, &ro, cv->color);
        if (vw_rle_classify(ctx, &streamed, vol, &p, ro.min_opacity) == VW_OK)
            sw2 = shearwarp(ctx, streamed, &view, &ro, cv->color);
        /* the same encodings give the same picture */
        if (sw && sw2 && memcmp(sw->data, sw2->data, sw->stride * SIDE) != 0)
            abort();
    }
    vw_image_free(ray);
    vw_image_free(sw);
    vw_image_free(sw2);
    vw_rle_free(rle);
    vw_rle_free(streamed);
    vw_classified_free(cv);
    vw_volume_free(vol);
    vw_ctx_free(ctx);
    return 0;
}
