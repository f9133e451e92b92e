/* embed.c - voxwarp inside a program that owns its memory.
 *
 * The situation of an instrument's board or an application with its own
 * framebuffer: the voxels come from the program (here: computed, in
 * practice read from a sensor), the picture goes to the program's own
 * buffer, and nothing touches a file.  The library allocates only through
 * the hooks given to its context, within a memory limit, and a rotation
 * allocates nothing once the renderer's buffers exist.
 *
 *   cc embed.c -lvoxwarp -lpng -lz -lm -pthread   (built by `make` as
 *                                                   build/examples/embed)
 *   ./embed        prints a picture of the volume as text, and the figures
 */
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "voxwarp.h"

#define N 48          /* volume: N x N x N voxels */
#define W 64          /* framebuffer: W x H gray pixels */
#define H 32

/* 1. Allocation hooks: here they wrap malloc and count, an embedded
 * program would carve blocks out of a static arena instead. */
typedef struct { size_t calls, live; } counter;

static void *my_malloc(size_t size, void *user)
{
    counter *c = user;
    void *p = malloc(size);
    if (p) {
        c->calls++;
        c->live++;
    }
    return p;
}

static void my_free(void *p, void *user)
{
    counter *c = user;
    if (p)
        c->live--;
    free(p);
}

static int fail(vw_ctx *ctx, const char *what)
{
    fprintf(stderr, "embed: %s: %s\n", what, vw_ctx_error(ctx));
    return 1;
}

int main(void)
{
    counter count = { 0, 0 };
    /* no realloc hook: the library then does malloc + copy + free */
    vw_allocator hooks = { my_malloc, NULL, my_free, &count };
    vw_ctx *ctx = vw_ctx_new(&hooks);
    if (!ctx)
        return 1;
    vw_ctx_set_max_memory(ctx, 16u << 20); /* never more than 16 MiB */
    vw_ctx_set_threads(ctx, 1);            /* the calling thread only */

    /* 2. The program's voxels: a 16-bit "measurement" of two blobs. */
    static uint16_t voxels[N * N * N];
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                int x = i - N / 2, y = j - N / 2, z = k - N / 2;
                int inner = x * x + y * y + (z - 6) * (z - 6) < 100;
                int outer = (x - 8) * (x - 8) + y * y + (z + 8) * (z + 8) < 64;
                voxels[(k * N + j) * N + i] = (uint16_t)(inner || outer ? 1000 : 50);
            }
    /* A volume that borrows the buffer: no copy, and vw_volume_free
     * leaves `voxels` alone. */
    const size_t dim[3] = { N, N, N };
    vw_volume *vol = NULL;
    if (vw_volume_wrap(ctx, &vol, dim, VW_U16, voxels, sizeof voxels))
        return fail(ctx, "wrapping the voxels");

    /* 3. Classify and encode: Levoy's pipeline with the default transfer
     * function (a surface where the value rises through the middle of the
     * window), straight into the run-length encodings the shear-warp
     * renderer reads, slab by slab: the low-memory precompute, which never
     * holds a dense classified volume (vw_classify_volume + vw_rle_build
     * give the same encodings when the dense volume is wanted too). */
    vw_params params;
    vw_params_init(&params);
    vw_render_opts ropts;
    vw_render_opts_init(&ropts);
    vw_rle *rle = NULL;
    if (vw_rle_classify(ctx, &rle, vol, &params, ropts.min_opacity))
        return fail(ctx, "classifying");

    /* 4. The shear-warp renderer: a renderer holding the per-view buffers. */
    vw_shearwarp *sw = NULL;
    if (vw_shearwarp_new(ctx, &sw, rle))
        return fail(ctx, "making the renderer");
    /* Intermediate slices off: they would build a denser encoding (about
     * twice a principal axis's) the first time an oblique view needs one,
     * an allocation after the first frame that a fixed budget may not have
     * room for. */
    if (vw_shearwarp_set_slices(sw, 1))
        return fail(ctx, "setting the renderer up");

    /* 5. The program's framebuffer, described to the library (owned = 0:
     * the library never frees it); its channels are the encodings'. */
    static uint8_t fb[H][W];
    int channels;
    vw_rle_info(rle, NULL, NULL, &channels);
    vw_image img = { .ctx = ctx, .width = W, .height = H, .channels = channels, .depth = 8,
                     .stride = W, .data = fb, .owned = 0 };

    vw_view view;
    vw_view_init(&view);
    view.width = W;
    view.height = H;
    view.elevation = 20;
    view.zoom = 1.6;
    size_t before = 0;
    for (int f = 0; f < 36; f++) { /* a full turn, 10 degrees a frame */
        view.azimuth = 10.0 * f;
        if (vw_shearwarp_render(sw, &img, &view, &ropts))
            return fail(ctx, "rendering");
        if (f == 0)
            before = vw_ctx_alloc_count(ctx);
    }
    size_t per_rotation = vw_ctx_alloc_count(ctx) - before;

    /* The last frame, as text (the program would show fb on its display). */
    static const char ramp[] = " .:-=+*#%@";
    size_t lit = 0;
    for (int y = 0; y < H; y++) {
        for (int x = 0; x < W; x++) {
            lit += fb[y][x] > 0;
            putchar(ramp[fb[y][x] * 9 / 255]);
        }
        putchar('\n');
    }
    printf("lit pixels: %zu of %d\n", lit, W * H);
    printf("allocations while rendering 35 more frames: %zu\n", per_rotation);
    printf("peak memory held by the library: %zu bytes\n", vw_ctx_memory_peak(ctx));

    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_volume_free(vol);
    vw_ctx_free(ctx);
    printf("hook calls: %zu, blocks left: %zu\n", count.calls, count.live);
    return count.live == 0 && per_rotation == 0 && lit > 0 ? 0 : 1;
}
