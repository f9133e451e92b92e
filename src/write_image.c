/* write_image.c - rendered images to files, the format chosen by the
 * extension (PNG through libpng, everything else through OpenImageIO),
 * and animated GIFs for rotation sequences.  Every file is written under
 * a temporary name in the same folder and renamed into place at the end,
 * like vw_png_write, so a failed or interrupted write leaves nothing (a
 * device, FIFO or "-" gets the finished file copied in, see fileio.c). */
#include "vw_oiio.h"
#include "vw_internal.h"

#include <errno.h>
#include <string.h>
#include <strings.h>
#include <sys/stat.h>
#include <unistd.h>

static const char *extension(const char *path)
{
    const char *slash = strrchr(path, '/'), *dot = strrchr(path, '.');
    return dot && (!slash || dot > slash) && dot[1] ? dot + 1 : NULL;
}

/* A reserved temporary name (created empty, so no other writer can take
 * it); the format library then rewrites it by name. */
static int temp_finish(vw_ctx *ctx, vw_outfile *out, int status)
{
    if (status) {
        vw__out_abort(ctx, out);
        return status;
    }
    return vw__out_commit(ctx, out); /* renames it, or copies it to a device */
}

/* Standard output ("-"), a character device or a FIFO: names that need
 * no extension (/dev/stdout, a pipe); they get PNG. */
static int in_place(const char *path)
{
    struct stat st;
    return strcmp(path, "-") == 0 ||
           (stat(path, &st) == 0 && (S_ISCHR(st.st_mode) || S_ISFIFO(st.st_mode)));
}

static int check_image(vw_ctx *ctx, const char *path, const vw_image *img)
{
    if (!img || !img->data || img->width < 1 || img->height < 1 || img->channels < 1 ||
        img->channels > 4 || (img->depth != 8 && img->depth != 16) ||
        img->stride < (size_t)img->width * img->channels * (size_t)(img->depth / 8))
        return vw__err(ctx, VW_ERR_ARG, "writing %s: invalid image", path);
    return VW_OK;
}

int vw_image_write(vw_ctx *ctx, const char *path, const vw_image *img,
                   const vw_image_write_opts *opts)
{
    const char *ext = extension(path);
    int st = check_image(ctx, path, img);
    if (st)
        return st;
    if (!ext && in_place(path))
        return vw_png_write(ctx, path, img, -1); /* a stream: the default format */
    if (!ext)
        return vw__err(ctx, VW_ERR_ARG, "writing %s: no extension to choose the format by "
                       "(.png, .tif, .exr, .jpg, ...)", path);
    if (strcasecmp(ext, "png") == 0)
        return vw_png_write(ctx, path, img, -1);
    if (strcasecmp(ext, "gif") == 0)
        return vw__err(ctx, VW_ERR_ARG, "writing %s: GIF is written as an animation "
                       "(vw_gif_open)", path);
    if (!vw_have_oiio())
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "writing %s: .%s needs OpenImageIO: %s "
                       "(PNG works)", path, ext, vw_oiio_why());
    int quality = opts && opts->quality > 0 ? opts->quality : 90;
    if (quality > 100)
        quality = 100;
    vw_outfile out;
    st = vw__out_open_named(ctx, &out, path);
    if (st)
        return st;
    st = vw__oiio_write(ctx, out.tmp, ext, img, quality);
    if (st)
        vw__err_prefix(ctx, "%s", path);
    return temp_finish(ctx, &out, st);
}

struct vw_gif {
    vw_ctx *ctx;
    vw_outfile out;
    vw__oiio_gif *w;
    int width, height, frames;
    uint8_t *rgb; /* one frame as 8-bit RGB */
};

int vw_gif_open(vw_ctx *ctx, vw_gif **out, const char *path, int width, int height,
                double fps)
{
    *out = NULL;
    if (width < 1 || height < 1 || width > 65535 || height > 65535)
        return vw__err(ctx, VW_ERR_ARG, "writing %s: GIF frames of %dx%d: each side must be "
                       "1..65535", path, width, height);
    if (!(fps > 0 && fps <= 100))
        return vw__err(ctx, VW_ERR_ARG, "writing %s: %g frames per second: GIF needs 0 < "
                       "fps <= 100", path, fps);
    vw_gif *g = vw__calloc(ctx, 1, sizeof *g);
    if (!g)
        return ctx->status;
    g->ctx = ctx;
    g->width = width;
    g->height = height;
    g->rgb = vw__malloc(ctx, (size_t)width * (size_t)height * 3);
    int st = g->rgb ? vw__out_open_named(ctx, &g->out, path) : ctx->status;
    if (!st) {
        st = vw__oiio_gif_open(ctx, &g->w, g->out.tmp, width, height, fps);
        if (st)
            vw__out_abort(ctx, &g->out);
    }
    if (st) {
        vw__free(ctx, g->rgb);
        vw__free(ctx, g);
        return st;
    }
    *out = g;
    return VW_OK;
}

/* The frame as 8-bit RGB: gray is replicated, alpha dropped, 16-bit
 * samples take their high byte. */
static void to_rgb(uint8_t *dst, const vw_image *img)
{
    int c = img->channels, color = c >= 3;
    for (int y = 0; y < img->height; y++) {
        const uint8_t *r8 = (const uint8_t *)img->data + (size_t)y * img->stride;
        const uint16_t *r16 = (const uint16_t *)(const void *)r8;
        for (int x = 0; x < img->width; x++) {
            for (int k = 0; k < 3; k++) {
                int ch = color ? k : 0;
                size_t n = (size_t)x * c + ch;
                *dst++ = img->depth == 16 ? (uint8_t)(r16[n] >> 8) : r8[n];
            }
        }
    }
}

int vw_gif_add(vw_gif *g, const vw_image *frame)
{
    vw_ctx *ctx = g->ctx;
    int st = check_image(ctx, g->out.path, frame);
    if (st)
        return st;
    if (frame->width != g->width || frame->height != g->height)
        return vw__err(ctx, VW_ERR_ARG, "writing %s: frame %d is %dx%d, the animation is "
                       "%dx%d", g->out.path, g->frames, frame->width, frame->height,
                       g->width, g->height);
    to_rgb(g->rgb, frame);
    st = vw__oiio_gif_add(ctx, g->w, g->rgb);
    if (!st)
        g->frames++;
    return st;
}

int vw_gif_close(vw_gif *g)
{
    if (!g)
        return VW_OK;
    vw_ctx *ctx = g->ctx;
    int st = g->frames ? VW_OK
                       : vw__err(ctx, VW_ERR_ARG, "writing %s: no frames", g->out.path);
    int cst = vw__oiio_gif_close(ctx, g->w);
    g->w = NULL;
    if (!st)
        st = cst;
    st = temp_finish(ctx, &g->out, st);
    vw__free(ctx, g->rgb);
    vw__free(ctx, g);
    return st;
}

void vw_gif_free(vw_gif *g)
{
    if (!g)
        return;
    vw_ctx *ctx = g->ctx;
    int status = vw_ctx_status(ctx);
    char saved[VW_ERRLEN];
    snprintf(saved, sizeof saved, "%s", vw_ctx_error(ctx));
    vw__oiio_gif_close(ctx, g->w);
    vw__out_abort(ctx, &g->out);
    vw__free(ctx, g->rgb);
    vw__free(ctx, g);
    /* discarding must not replace the error that made the caller give up */
    if (status)
        vw__err(ctx, status, "%s", saved);
    else
        vw_ctx_clear_error(ctx);
}
