/* png.c - PNG output and input through libpng, and (built with libdeflate)
 * a writer of its own for the default settings.  libpng reports errors
 * with longjmp; every setjmp stays in this file, and libpng allocates
 * through the context (so its memory counts against the limit). */
#include "bytes.h"
#include "vw_internal.h"

#include <errno.h>
#include <png.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>
#ifdef VW_HAVE_LIBDEFLATE
#include "zalloc.h"

#include <libdeflate.h>
#include <limits.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif
#endif

/* The default settings (level -1), chosen by measurement on rendered
 * frames (scripts/bench-png.sh: large black backgrounds, smooth shading).
 * The Paeth filter on every row compresses them within 2% of libpng's
 * adaptive filtering at level 6, and costs one pass instead of five.
 * 8-bit gray: zlib's run-length strategy (Z_RLE) is as small as level 6
 * and faster than any other; it finds only runs of one byte, so on color
 * (smooth shading repeats with the pixel's period) it is up to 1.45x
 * larger.  Color and 16 bits: libdeflate level 3, within a few % of zlib
 * level 6 at about 3x less CPU; without libdeflate, zlib level 4 (libpng's
 * Z_FILTERED for filtered rows) is the speed / size trade. */
#define PNG_DEFLATE_LEVEL 3
#define PNG_ZLIB_DEFAULT_LEVEL 4
#define PNG_RLE(img) ((img)->channels == 1 && (img)->depth == 8)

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

static const int color_type[] = { 0, PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA,
                                  PNG_COLOR_TYPE_RGB, PNG_COLOR_TYPE_RGB_ALPHA };

#ifdef VW_HAVE_LIBDEFLATE
/* The container written by hand (libpng cannot hand its filtered rows to
 * another compressor): signature, IHDR, the image in IDAT chunks, IEND;
 * nothing else, as libpng writes for this file. */

/* IDAT chunks of at most this many bytes (the format allows 2^31 - 1). */
#define PNG_IDAT_MAX ((size_t)1 << 30)

static void put_be32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)(v >> 24);
    p[1] = (unsigned char)(v >> 16);
    p[2] = (unsigned char)(v >> 8);
    p[3] = (unsigned char)v;
}

static int put_chunk(png_glue *g, const char *type, const unsigned char *data, size_t n)
{
    unsigned char head[8], crc[4];
    put_be32(head, (uint32_t)n);
    memcpy(head + 4, type, 4);
    /* libdeflate's CRC (carry-less multiply where the CPU has it) */
    uint32_t c = libdeflate_crc32(0, head + 4, 4);
    if (n)
        c = libdeflate_crc32(c, data, n);
    put_be32(crc, c);
    if (g->write(g->user, head, 8) || (n && g->write(g->user, data, n)) ||
        g->write(g->user, crc, 4))
        return vw__err(g->ctx, VW_ERR_IO, "%s %s: write failed", g->doing, g->name);
    return VW_OK;
}

#ifdef __SSE2__
/* The Paeth predictor of 8 samples (0..255 in 16-bit lanes): a, unless b
 * is strictly nearer, then c if strictly nearer than both (the spec's
 * order on ties, as the scalar loop below). */
static __m128i paeth8(__m128i a, __m128i b, __m128i c)
{
    __m128i z = _mm_setzero_si128();
    __m128i p = _mm_sub_epi16(b, c), q = _mm_sub_epi16(a, c), s = _mm_add_epi16(p, q);
    __m128i pa = _mm_max_epi16(p, _mm_sub_epi16(z, p));
    __m128i pb = _mm_max_epi16(q, _mm_sub_epi16(z, q));
    __m128i pc = _mm_max_epi16(s, _mm_sub_epi16(z, s));
    __m128i m = _mm_cmplt_epi16(pb, pa);
    __m128i best = _mm_or_si128(_mm_and_si128(m, b), _mm_andnot_si128(m, a));
    m = _mm_cmplt_epi16(pc, _mm_min_epi16(pa, pb));
    return _mm_or_si128(_mm_and_si128(m, c), _mm_andnot_si128(m, best));
}
#endif

/* One row with the filter byte first: Paeth, except row 0 (no row above),
 * Sub, which is what Paeth reduces to there.  `up` and `cur` are the rows
 * in the file's byte order (16-bit samples big-endian). */
static void filter_row(unsigned char *out, const unsigned char *cur, const unsigned char *up,
                       size_t n, size_t bpp)
{
    size_t i;
    if (!up) {
        *out++ = 1;
        for (i = 0; i < bpp; i++)
            out[i] = cur[i];
        for (; i < n; i++)
            out[i] = (unsigned char)(cur[i] - cur[i - bpp]);
        return;
    }
    *out++ = 4;
    for (i = 0; i < bpp; i++)
        out[i] = (unsigned char)(cur[i] - up[i]);
#ifdef __SSE2__
    /* Encoding's predictions depend on the input bytes only (not on the
     * outputs, as decoding's do): 16 at a time, in 16-bit lanes. */
    for (; i + 16 <= n; i += 16) {
        __m128i x = _mm_loadu_si128((const __m128i *)(cur + i));
        __m128i a = _mm_loadu_si128((const __m128i *)(cur + i - bpp));
        __m128i b = _mm_loadu_si128((const __m128i *)(up + i));
        __m128i c = _mm_loadu_si128((const __m128i *)(up + i - bpp));
        __m128i z = _mm_setzero_si128();
        __m128i pred = _mm_packus_epi16(paeth8(_mm_unpacklo_epi8(a, z), _mm_unpacklo_epi8(b, z),
                                               _mm_unpacklo_epi8(c, z)),
                                        paeth8(_mm_unpackhi_epi8(a, z), _mm_unpackhi_epi8(b, z),
                                               _mm_unpackhi_epi8(c, z)));
        _mm_storeu_si128((__m128i *)(out + i), _mm_sub_epi8(x, pred));
    }
#endif
    while (i < n) {
        /* Rendered frames are mostly black: where this row and the one
         * above are zero from i - bpp to i + 7, the 8 outputs are zero. */
        if (i + 8 <= n) {
            uint64_t c0, c1, u0, u1;
            memcpy(&c0, cur + i - bpp, 8);
            memcpy(&c1, cur + i, 8);
            memcpy(&u0, up + i - bpp, 8);
            memcpy(&u1, up + i, 8);
            if (!(c0 | c1 | u0 | u1)) {
                memset(out + i, 0, 8);
                i += 8;
                continue;
            }
        }
        size_t end = i + 8 < n ? i + 8 : n;
        for (; i < end; i++) {
            int a = cur[i - bpp], b = up[i], c = up[i - bpp];
            int p = b - c, q = a - c;
            int pa = abs(p), pb = abs(q), pc = abs(p + q);
            /* the spec's order on ties: a, then b, then c */
            if (pb < pa)
                pa = pb, a = b;
            if (pc < pa)
                a = c;
            out[i] = (unsigned char)(cur[i] - a);
        }
    }
}

/* The signature and IHDR. */
static int put_head(png_glue *g, const vw_image *img)
{
    static const unsigned char sig[8] = { 137, 80, 78, 71, 13, 10, 26, 10 };
    unsigned char ihdr[13];
    put_be32(ihdr, (uint32_t)img->width);
    put_be32(ihdr + 4, (uint32_t)img->height);
    ihdr[8] = (unsigned char)img->depth;
    ihdr[9] = (unsigned char)color_type[img->channels];
    ihdr[10] = ihdr[11] = ihdr[12] = 0; /* deflate, adaptive filtering, no interlace */
    if (g->write(g->user, sig, 8))
        return vw__err(g->ctx, VW_ERR_IO, "%s %s: write failed", g->doing, g->name);
    return put_chunk(g, "IHDR", ihdr, sizeof ihdr);
}

/* 8-bit gray: zlib's Z_RLE fed a band of filtered rows at a time (no copy
 * of the whole image), its output in IDATs of up to PNG_RLE_OUT bytes (one
 * for a 512^2 frame).  zlib writes a raw deflate stream and the zlib
 * header and Adler-32 are put here: libdeflate's Adler-32 (SIMD) is
 * several times faster than zlib's, and the bytes are the same. */
#define PNG_RLE_BAND ((size_t)1 << 15)
#define PNG_RLE_OUT ((size_t)1 << 16)

static int write_png_rle(png_glue *g, const vw_image *img)
{
    vw_ctx *ctx = g->ctx;
    size_t n = (size_t)img->width, h = (size_t)img->height;
    size_t rows = PNG_RLE_BAND / (n + 1) ? PNG_RLE_BAND / (n + 1) : 1;
    if (rows > h)
        rows = h;
    if (n + 1 > SIZE_MAX / rows)
        return vw__err(ctx, VW_ERR_ARG, "writing %s: image too large", g->name);
    z_stream zs;
    memset(&zs, 0, sizeof zs);
    zs.zalloc = vw__zalloc;
    zs.zfree = vw__zfree;
    zs.opaque = ctx;
    /* level 1 with Z_RLE: zlib's header would be 78 01 */
    if (deflateInit2(&zs, 1, Z_DEFLATED, -15, 8, Z_RLE) != Z_OK)
        return vw__err_prefix(ctx, "writing %s: starting zlib", g->name);
    unsigned char *band = vw__malloc(ctx, rows * (n + 1));
    unsigned char *out = band ? vw__malloc(ctx, PNG_RLE_OUT) : NULL;
    int st = VW_OK;
    if (!out) {
        st = vw__err_prefix(ctx, "writing %s", g->name);
        goto done;
    }
    if ((st = put_head(g, img)))
        goto done;
    out[0] = 0x78;
    out[1] = 0x01;
    zs.next_out = out + 2;
    zs.avail_out = (uInt)(PNG_RLE_OUT - 2);
    uint32_t adler = 1;
    const unsigned char *up = NULL;
    for (size_t y0 = 0; y0 < h; y0 += rows) {
        size_t k = h - y0 < rows ? h - y0 : rows;
        for (size_t j = 0; j < k; j++) {
            const unsigned char *cur = (const unsigned char *)img->data + (y0 + j) * img->stride;
            filter_row(band + j * (n + 1), cur, up, n, 1);
            up = cur;
        }
        adler = libdeflate_adler32(adler, band, k * (n + 1));
        zs.next_in = band;
        zs.avail_in = (uInt)(k * (n + 1));
        int flush = y0 + k == h ? Z_FINISH : Z_NO_FLUSH, r;
        do {
            r = deflate(&zs, flush);
            if (r != Z_OK && r != Z_STREAM_END && r != Z_BUF_ERROR) {
                st = vw__err(ctx, VW_ERR_FORMAT, "writing %s: compression failed", g->name);
                goto done;
            }
            if (!zs.avail_out) {
                if ((st = put_chunk(g, "IDAT", out, PNG_RLE_OUT)))
                    goto done;
                zs.next_out = out;
                zs.avail_out = (uInt)PNG_RLE_OUT;
            }
        } while (r != Z_STREAM_END && (zs.avail_in || flush == Z_FINISH));
    }
    size_t used = PNG_RLE_OUT - zs.avail_out;
    if (PNG_RLE_OUT - used < 4) {
        if ((st = put_chunk(g, "IDAT", out, used)))
            goto done;
        used = 0;
    }
    put_be32(out + used, adler);
    if ((st = put_chunk(g, "IDAT", out, used + 4)))
        goto done;
    st = put_chunk(g, "IEND", NULL, 0);
done:
    vw__free(ctx, out);
    vw__free(ctx, band);
    deflateEnd(&zs);
    return st;
}

/* Color and 16 bits: the whole filtered image to libdeflate at once. */
static int write_png_deflate(png_glue *g, const vw_image *img)
{
    vw_ctx *ctx = g->ctx;
    size_t bpp = (size_t)img->channels * (size_t)(img->depth / 8);
    size_t n = (size_t)img->width * bpp, h = (size_t)img->height;
    int swap = img->depth == 16 && !vw__host_big_endian();
    if (n + 1 > SIZE_MAX / h)
        return vw__err(ctx, VW_ERR_ARG, "writing %s: image too large", g->name);
    size_t raw_n = h * (n + 1), bound;
    /* libdeflate 1.14 allocates its state (0.7 MB) with malloc, outside
     * the context's memory limit */
    struct libdeflate_compressor *z = libdeflate_alloc_compressor(PNG_DEFLATE_LEVEL);
    if (!z)
        return vw__err(ctx, VW_ERR_NOMEM, "writing %s: cannot start libdeflate", g->name);
    bound = libdeflate_zlib_compress_bound(z, raw_n);
    unsigned char *raw = vw__malloc(ctx, raw_n);
    unsigned char *zbuf = raw ? vw__malloc(ctx, bound) : NULL;
    unsigned char *rows = zbuf && swap ? vw__malloc(ctx, 2 * n) : NULL;
    int st = VW_OK;
    if (!zbuf || (swap && !rows)) {
        st = vw__err_prefix(ctx, "writing %s", g->name);
        goto done;
    }
    const unsigned char *up = NULL;
    for (size_t y = 0; y < h; y++) {
        const unsigned char *cur = (const unsigned char *)img->data + y * img->stride;
        if (swap) { /* two row copies in turn: this one and the one above */
            unsigned char *c = rows + (y & 1) * n;
            memcpy(c, cur, n);
            vw__swap(c, n / 2, 2);
            cur = c;
        }
        filter_row(raw + y * (n + 1), cur, up, n, bpp);
        up = cur;
    }
    size_t zn = libdeflate_zlib_compress(z, raw, raw_n, zbuf, bound);
    if (!zn) { /* cannot happen with the bound's room; kept as an error, not a bad file */
        st = vw__err(ctx, VW_ERR_FORMAT, "writing %s: compression failed", g->name);
        goto done;
    }
    if ((st = put_head(g, img)))
        goto done;
    for (size_t off = 0; off < zn; off += PNG_IDAT_MAX)
        if ((st = put_chunk(g, "IDAT", zbuf + off, zn - off < PNG_IDAT_MAX ? zn - off
                                                                          : PNG_IDAT_MAX)))
            goto done;
    st = put_chunk(g, "IEND", NULL, 0);
done:
    vw__free(ctx, rows);
    vw__free(ctx, zbuf);
    vw__free(ctx, raw);
    libdeflate_free_compressor(z);
    return st;
}
#endif

static int write_png(png_glue *g, const vw_image *img, int level)
{
    int st = check_image(g->ctx, img, g->name);
    if (st)
        return st;
    if (level < -1 || level > 9)
        return vw__err(g->ctx, VW_ERR_ARG, "writing %s: compression level %d not in -1..9",
                       g->name, level);
#ifdef VW_HAVE_LIBDEFLATE
    if (level < 0)
        return PNG_RLE(img) ? write_png_rle(g, img) : write_png_deflate(g, img);
#endif
    png_structp png = png_create_write_struct_2(PNG_LIBPNG_VER_STRING, g, glue_error,
                                                glue_warning, g, glue_malloc, glue_free);
    if (!png) /* glue_malloc has said why when it was the memory limit */
        return g->status ? g->status
                         : vw__err(g->ctx, VW_ERR_NOMEM, "writing %s: cannot start libpng", g->name);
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
    png_set_compression_level(png, level < 0 ? PNG_ZLIB_DEFAULT_LEVEL : level);
    /* Adaptive filtering tries five filters per row; at fast levels the Sub
     * filter alone compresses rendered images nearly as well, much faster. */
    if (level < 0) {
        png_set_filter(png, PNG_FILTER_TYPE_BASE, PNG_FILTER_PAETH);
        if (PNG_RLE(img))
            png_set_compression_strategy(png, Z_RLE);
    } else if (level <= 3)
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
