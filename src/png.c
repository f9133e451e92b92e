/* png.c - PNG output and input through libpng.  libpng reports errors with
 * longjmp; every setjmp stays in this file, and libpng allocates through
 * the context (so its memory counts against the limit). */
#include "bytes.h"
#include "vw_internal.h"

#include <errno.h>
#include <png.h>
#include <string.h>

/* libpng's error and memory callbacks reach the context through this. */
typedef struct png_glue {
    vw_ctx *ctx;
    const char *name;  /* file name for messages */
    const char *doing; /* "writing" / "reading" */
    vw_write_fn write;
    void *user;
    int status; /* the first error seen in a callback */
} png_glue;

static void glue_error(png_structp png, png_const_charp msg)
{
    png_glue *g = png_get_error_ptr(png);
    if (!g->status)
        g->status = vw__err(g->ctx, VW_ERR_FORMAT, "%s %s: %s", g->doing, g->name, msg);
    png_longjmp(png, 1);
}

static void glue_warning(png_structp png, png_const_charp msg)
{
    (void)png;
    (void)msg; /* libpng's warnings (bad CRC in an ancillary chunk...) are benign */
}

static png_voidp glue_malloc(png_structp png, png_alloc_size_t n)
{
    png_glue *g = png_get_mem_ptr(png);
    void *p = vw__malloc(g->ctx, n ? n : 1);
    if (!p && !g->status)
        g->status = vw__err_prefix(g->ctx, "%s %s", g->doing, g->name);
    return p;
}

static void glue_free(png_structp png, png_voidp p)
{
    png_glue *g = png_get_mem_ptr(png);
    vw__free(g->ctx, p);
}

static void glue_write(png_structp png, png_bytep data, size_t n)
{
    png_glue *g = png_get_io_ptr(png);
    errno = 0; /* a reason only if the writer gives one */
    if (g->write(g->user, data, n)) {
        int e = errno;
        if (!g->status)
            g->status = vw__err(g->ctx, VW_ERR_IO, "%s %s: %s", g->doing, g->name,
                                e ? strerror(e) : "write failed");
        png_error(png, "write failed");
    }
}

static void glue_flush(png_structp png)
{
    (void)png;
}

static int check_image(vw_ctx *ctx, const vw_image *img, const char *name)
{
    if (!img || !img->data || img->width < 1 || img->height < 1 || img->channels < 1 ||
        img->channels > 4 || (img->depth != 8 && img->depth != 16) ||
        img->stride < (size_t)img->width * (size_t)img->channels * (size_t)(img->depth / 8))
        return vw__err(ctx, VW_ERR_ARG, "writing %s: invalid image", name);
    return VW_OK;
}

static int write_png(png_glue *g, const vw_image *img, int level)
{
    static const int color_type[] = { 0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA,
                                      PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA };
    int st = check_image(g->ctx, img, g->name);
    if (st)
        return st;
    if (level < -1 || level > 9)
        return vw__err(g->ctx, VW_ERR_ARG, "writing %s: compression level %d not in -1..9",
                       g->name, level);
    png_structp png = png_create_write_struct_2(PNG_LIBPNG_VER_STRING, g, glue_error,
                                                glue_warning, g, glue_malloc, glue_free);
    if (!png)
        return vw__err(g->ctx, VW_ERR_NOMEM, "writing %s: cannot start libpng", g->name);
    png_infop info = png_create_info_struct(png);
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_write_struct(&png, &info);
        return g->status ? g->status
                         : vw__err(g->ctx, VW_ERR_NOMEM, "writing %s: libpng failed", g->name);
    }
    png_set_write_fn(png, g, glue_write, glue_flush);
    png_set_IHDR(png, info, (png_uint_32)img->width, (png_uint_32)img->height, img->depth,
                 color_type[img->channels], PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
                 PNG_FILTER_TYPE_DEFAULT);
    png_set_compression_level(png, level < 0 ? 6 : level);
    /* Adaptive filtering tries five filters per row; at fast levels the Sub
     * filter alone compresses rendered images nearly as well, much faster. */
    if (level >= 0 && level <= 3)
        png_set_filter(png, PNG_FILTER_TYPE_BASE, level == 0 ? PNG_FILTER_NONE : PNG_FILTER_SUB);
    png_write_info(png, info);
    if (img->depth == 16 && !vw__host_big_endian())
        png_set_swap(png);
    for (int y = 0; y < img->height; y++)
        png_write_row(png, (png_const_bytep)img->data + (size_t)y * img->stride);
    png_write_end(png, info);
    png_destroy_write_struct(&png, &info);
    return VW_OK;
}

static int fp_write(void *user, const void *data, size_t n)
{
    return fwrite(data, 1, n, user) == n ? 0 : -1;
}

int vw_png_write_cb(vw_ctx *ctx, vw_write_fn write, void *user, const vw_image *img, int level)
{
    png_glue g = { ctx, "PNG stream", "writing", write, user, VW_OK };
    return write_png(&g, img, level);
}

int vw_png_write(vw_ctx *ctx, const char *path, const vw_image *img, int level)
{
    vw_outfile of;
    int st = check_image(ctx, img, path);
    if (st)
        return st;
    if ((st = vw__out_open(ctx, &of, path)))
        return st;
    png_glue g = { ctx, of.path, "writing", fp_write, of.fp, 0 }; /* "-": standard output */
    st = write_png(&g, img, level);
    if (st) {
        vw__out_abort(ctx, &of);
        return st;
    }
    return vw__out_commit(ctx, &of);
}

static int read_png(png_glue *g, FILE *fp, vw_image **out)
{
    vw_image *volatile img = NULL;
    png_structp png = png_create_read_struct_2(PNG_LIBPNG_VER_STRING, g, glue_error,
                                               glue_warning, g, glue_malloc, glue_free);
    if (!png)
        return vw__err(g->ctx, VW_ERR_NOMEM, "reading %s: cannot start libpng", g->name);
    png_infop info = png_create_info_struct(png);
    if (!info || setjmp(png_jmpbuf(png))) {
        png_destroy_read_struct(&png, &info, NULL);
        vw_image_free(img);
        return g->status ? g->status
                         : vw__err(g->ctx, VW_ERR_NOMEM, "reading %s: libpng failed", g->name);
    }
    png_init_io(png, fp);
    png_read_info(png, info);
    png_set_expand(png);   /* palette -> RGB, gray < 8 bits -> 8, tRNS -> alpha */
    png_set_packing(png);
    if (png_get_bit_depth(png, info) == 16 && !vw__host_big_endian())
        png_set_swap(png);
    int passes = png_set_interlace_handling(png);
    png_read_update_info(png, info);
    int w = (int)png_get_image_width(png, info), h = (int)png_get_image_height(png, info);
    int ch = png_get_channels(png, info), depth = png_get_bit_depth(png, info);
    vw_image *im;
    if (vw_image_new(g->ctx, &im, w, h, ch, depth)) {
        png_destroy_read_struct(&png, &info, NULL);
        return vw__err_prefix(g->ctx, "reading %s", g->name);
    }
    img = im;
    for (int p = 0; p < passes; p++)
        for (int y = 0; y < h; y++)
            png_read_row(png, (png_bytep)img->data + (size_t)y * img->stride, NULL);
    png_read_end(png, NULL);
    png_destroy_read_struct(&png, &info, NULL);
    *out = img;
    return VW_OK;
}

int vw_png_read(vw_ctx *ctx, vw_image **out, const char *path)
{
    unsigned char sig[8];
    *out = NULL;
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return vw__err(ctx, VW_ERR_IO, "reading %s: %s", path, strerror(errno));
    if (fread(sig, 1, 8, fp) != 8 || png_sig_cmp(sig, 0, 8)) {
        fclose(fp);
        return vw__err(ctx, VW_ERR_FORMAT, "reading %s: not a PNG file", path);
    }
    png_glue g = { ctx, path, "reading", NULL, NULL, 0 };
    fseek(fp, 0, SEEK_SET);
    int st = read_png(&g, fp, out);
    fclose(fp);
    return st;
}
