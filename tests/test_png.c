/* test_png.c - PNG output through libpng and back. */
#include "testutil.h"

#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include <zlib.h>

/* Fills an image with a pattern that differs in every sample. */
static void fill(vw_image *img)
{
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width * img->channels; x++) {
            unsigned v = (unsigned)(y * 977 + x * 131 + 7);
            unsigned char *row = (unsigned char *)img->data + (size_t)y * img->stride;
            if (img->depth == 8)
                row[x] = (unsigned char)v;
            else
                ((uint16_t *)row)[x] = (uint16_t)(v * 37);
        }
}

static void check_same(const vw_image *a, const vw_image *b)
{
    assert_int_equal(a->width, b->width);
    assert_int_equal(a->height, b->height);
    assert_int_equal(a->channels, b->channels);
    assert_int_equal(a->depth, b->depth);
    size_t row = (size_t)a->width * a->channels * a->depth / 8;
    for (int y = 0; y < a->height; y++)
        assert_memory_equal((const char *)a->data + y * a->stride,
                            (const char *)b->data + y * b->stride, row);
}

static void round_trip(int channels, int depth, int level)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img, *back = NULL;
    assert_int_equal(vw_image_new(ctx, &img, 13, 7, channels, depth), VW_OK);
    fill(img);
    const char *path = tu_tmp("rt.png");
    assert_int_equal(vw_png_write(ctx, path, img, level), VW_OK);
    assert_int_equal(vw_png_read(ctx, &back, path), VW_OK);
    check_same(img, back);
    vw_image_free(back);
    vw_image_free(img);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

static void test_round_trip_8bit(void **state)
{
    (void)state;
    for (int c = 1; c <= 4; c++)
        round_trip(c, 8, -1);
}

static void test_round_trip_16bit(void **state)
{
    (void)state;
    for (int c = 1; c <= 4; c++)
        round_trip(c, 16, 1);
}

static void test_levels(void **state)
{
    (void)state;
    for (int l = 0; l <= 9; l += 3)
        round_trip(3, 8, l);
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img;
    assert_int_equal(vw_image_new(ctx, &img, 4, 4, 1, 8), VW_OK);
    assert_int_equal(vw_png_write(ctx, tu_tmp("bad.png"), img, 10), VW_ERR_ARG);
    assert_int_not_equal(access(tu_tmp("bad.png"), F_OK), 0);
    vw_image_free(img);
    vw_ctx_free(ctx);
}

/* A caller's buffer with padding between rows: only the pixels are written. */
static void test_stride(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    unsigned char buf[5 * 20];
    memset(buf, 0xee, sizeof buf);
    vw_image img = { ctx, 6, 5, 3, 8, 20, buf, 0 };
    for (int y = 0; y < 5; y++)
        for (int x = 0; x < 18; x++)
            buf[y * 20 + x] = (unsigned char)(y * 18 + x);
    vw_image *back;
    assert_int_equal(vw_png_write(ctx, tu_tmp("stride.png"), &img, 6), VW_OK);
    assert_int_equal(vw_png_read(ctx, &back, tu_tmp("stride.png")), VW_OK);
    check_same(&img, back);
    assert_int_equal(back->stride, 18);
    vw_image_free(back);
    vw_ctx_free(ctx);
}

typedef struct { unsigned char *p; size_t n, cap; int fail_after; } membuf;
static int mem_write(void *user, const void *data, size_t n)
{
    membuf *m = user;
    if (m->fail_after >= 0 && m->n + n > (size_t)m->fail_after)
        return -1;
    if (m->n + n > m->cap)
        return -1;
    memcpy(m->p + m->n, data, n);
    m->n += n;
    return 0;
}

/* The callback variant produces the same bytes as the file variant. */
static void test_callback(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img;
    assert_int_equal(vw_image_new(ctx, &img, 9, 9, 2, 8), VW_OK);
    fill(img);
    static unsigned char mem[65536], file[65536];
    membuf m = { mem, 0, sizeof mem, -1 };
    assert_int_equal(vw_png_write_cb(ctx, mem_write, &m, img, 6), VW_OK);
    assert_int_equal(vw_png_write(ctx, tu_tmp("cb.png"), img, 6), VW_OK);
    FILE *fp = fopen(tu_tmp("cb.png"), "rb");
    size_t n = fread(file, 1, sizeof file, fp);
    fclose(fp);
    assert_int_equal(n, m.n);
    assert_memory_equal(mem, file, n);
    /* a failing sink is an I/O error, not a crash */
    membuf f = { mem, 0, sizeof mem, 40 };
    assert_int_equal(vw_png_write_cb(ctx, mem_write, &f, img, 6), VW_ERR_IO);
    assert_non_null(strstr(vw_ctx_error(ctx), "write failed"));
    vw_image_free(img);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

static void test_read_errors(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img = NULL, *back = NULL;
    assert_int_equal(vw_png_read(ctx, &back, tu_tmp("missing.png")), VW_ERR_IO);
    tu_write(tu_tmp("text.png"), "hello, not a png", 16);
    assert_int_equal(vw_png_read(ctx, &back, tu_tmp("text.png")), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "text.png"));
    /* a truncated PNG */
    assert_int_equal(vw_image_new(ctx, &img, 32, 32, 3, 8), VW_OK);
    fill(img);
    assert_int_equal(vw_png_write(ctx, tu_tmp("full.png"), img, 6), VW_OK);
    static unsigned char buf[65536];
    FILE *fp = fopen(tu_tmp("full.png"), "rb");
    size_t n = fread(buf, 1, sizeof buf, fp);
    fclose(fp);
    tu_write(tu_tmp("short.png"), buf, n / 2);
    assert_int_not_equal(vw_png_read(ctx, &back, tu_tmp("short.png")), VW_OK);
    assert_null(back);
    vw_image_free(img);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* Writing into a folder that does not exist fails and leaves nothing. */
static void test_write_error(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img;
    assert_int_equal(vw_image_new(ctx, &img, 4, 4, 1, 8), VW_OK);
    assert_int_equal(vw_png_write(ctx, tu_tmp("nodir/x.png"), img, 6), VW_ERR_IO);
    assert_non_null(strstr(vw_ctx_error(ctx), "nodir/x.png"));
    vw_image_free(img);
    vw_ctx_free(ctx);
}

/* Patterns for the default writer: a rendered frame's kind (black border,
 * smooth ramps, a hard edge) and noise (incompressible: the output bound). */
static void fill_kind(vw_image *img, int kind)
{
    uint32_t r = 12345;
    int n = img->width * img->channels;
    for (int y = 0; y < img->height; y++) {
        unsigned char *row = (unsigned char *)img->data + (size_t)y * img->stride;
        for (int x = 0; x < n; x++) {
            unsigned v;
            r = r * 1664525u + 1013904223u;
            if (kind == 0)
                v = (unsigned)(y * 977 + x * 131 + 7);
            else if (kind == 1)
                v = x < n / 4 || y < img->height / 4 ? 0 : (unsigned)(x * 3 + y * 5 + (x > n / 2) * 90);
            else
                v = r >> 8;
            if (img->depth == 8)
                row[x] = (unsigned char)v;
            else
                ((uint16_t *)row)[x] = (uint16_t)(kind == 2 ? v : v * 37);
        }
    }
}

static uint32_t be32(const unsigned char *p)
{
    return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | p[3];
}

/* Checks a PNG's container without libpng: the signature, IHDR first and
 * as the image says, IDATs in one run, IEND last and nothing after it,
 * every CRC, and a zlib stream holding exactly one filter byte (0..4) and
 * the row bytes per row. */
static void check_container(const unsigned char *p, size_t n, const vw_image *img)
{
    static const unsigned char sig[8] = { 137, 80, 78, 71, 13, 10, 26, 10 };
    static const int color_type[] = { 0, 0, 4, 2, 6 };
    assert_true(n >= 8 + 25 + 12 + 12);
    assert_memory_equal(p, sig, 8);
    size_t at = 8, zn = 0;
    int chunks = 0, idat_done = 0, iend = 0;
    unsigned char *z = malloc(n);
    assert_non_null(z);
    while (at < n) {
        assert_false(iend);
        assert_true(n - at >= 12);
        uint32_t len = be32(p + at);
        assert_true(len <= n - at - 12);
        const unsigned char *type = p + at + 4, *data = p + at + 8;
        uLong crc = crc32(crc32(0L, Z_NULL, 0), type, 4);
        crc = crc32(crc, data, len);
        assert_int_equal(be32(data + len), (uint32_t)crc);
        if (chunks == 0) {
            assert_memory_equal(type, "IHDR", 4);
            assert_int_equal(len, 13);
            assert_int_equal(be32(data), img->width);
            assert_int_equal(be32(data + 4), img->height);
            assert_int_equal(data[8], img->depth);
            assert_int_equal(data[9], color_type[img->channels]);
            assert_int_equal(data[10] | data[11] | data[12], 0);
        } else if (!memcmp(type, "IDAT", 4)) {
            assert_false(idat_done);
            memcpy(z + zn, data, len);
            zn += len;
        } else {
            if (zn)
                idat_done = 1;
            iend = !memcmp(type, "IEND", 4);
            if (iend)
                assert_int_equal(len, 0);
        }
        chunks++;
        at += 12 + (size_t)len;
    }
    assert_true(iend);
    assert_true(zn > 0);
    size_t row = (size_t)img->width * img->channels * img->depth / 8;
    uLongf rn = (uLongf)((row + 1) * img->height + 1);
    unsigned char *raw = malloc(rn);
    assert_non_null(raw);
    assert_int_equal(uncompress(raw, &rn, z, (uLong)zn), Z_OK);
    assert_int_equal(rn, (row + 1) * img->height);
    for (int y = 0; y < img->height; y++)
        assert_true(raw[(size_t)y * (row + 1)] <= 4);
    free(raw);
    free(z);
}

/* The default settings (level -1: libdeflate's writer where built with it,
 * else libpng) decode with libpng to exactly the pixels written: every
 * channel count and depth, widths 1 and odd, one row, one pixel, rows with
 * padding, rendered-like, noisy and incompressible content; the callback
 * gives the file's bytes and the container is strict. */
static void test_default_exact(void **state)
{
    (void)state;
    static const int sizes[][2] = { { 1, 1 }, { 1, 6 }, { 7, 1 }, { 13, 7 }, { 101, 9 } };
    static unsigned char mem[1 << 16], file[1 << 16];
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (int depth = 8; depth <= 16; depth += 8)
        for (int c = 1; c <= 4; c++)
            for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++)
                for (int kind = 0; kind < 3; kind++)
                    for (int pad = 0; pad <= 3; pad += 3) {
                        int w = sizes[s][0], h = sizes[s][1];
                        size_t stride = (size_t)w * c * depth / 8 + (size_t)pad * 2;
                        unsigned char *buf = malloc(stride * h);
                        assert_non_null(buf);
                        memset(buf, 0xa5, stride * h);
                        vw_image img = { ctx, w, h, c, depth, stride, buf, 0 };
                        fill_kind(&img, kind);
                        membuf m = { mem, 0, sizeof mem, -1 };
                        assert_int_equal(vw_png_write_cb(ctx, mem_write, &m, &img, -1), VW_OK);
                        check_container(mem, m.n, &img);
                        const char *path = tu_tmp("default.png");
                        assert_int_equal(vw_png_write(ctx, path, &img, -1), VW_OK);
                        FILE *fp = fopen(path, "rb");
                        assert_non_null(fp);
                        size_t n = fread(file, 1, sizeof file, fp);
                        fclose(fp);
                        assert_int_equal(n, m.n);
                        assert_memory_equal(file, mem, n);
                        vw_image *back = NULL;
                        assert_int_equal(vw_png_read(ctx, &back, path), VW_OK);
                        check_same(&img, back);
                        vw_image_free(back);
                        free(buf);
                    }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* The default writer's failures: a sink failing at every point of the
 * file (signature, IHDR, IDAT, IEND, a CRC) is VW_ERR_IO, the memory limit
 * is VW_ERR_LIMIT with no file left, and nothing stays allocated; for both
 * compressors of the default (color or 16 bits, and 8-bit gray). */
static void test_default_errors(void **state)
{
    (void)state;
    static const int kinds[][2] = { { 3, 16 }, { 1, 8 } }; /* libdeflate's and Z_RLE's */
    for (int k = 0; k < 2; k++) {
        vw_ctx *ctx = vw_ctx_new(NULL);
        vw_image *img;
        assert_int_equal(vw_image_new(ctx, &img, 40, 30, kinds[k][0], kinds[k][1]), VW_OK);
        fill_kind(img, 1);
        size_t held = vw_ctx_memory_in_use(ctx);
        static unsigned char mem[1 << 16];
        membuf ok = { mem, 0, sizeof mem, -1 };
        assert_int_equal(vw_png_write_cb(ctx, mem_write, &ok, img, -1), VW_OK);
        for (size_t cut = 0; cut < ok.n; cut += cut < 64 ? 1 : 97) {
            membuf f = { mem, 0, sizeof mem, (int)cut };
            assert_int_equal(vw_png_write_cb(ctx, mem_write, &f, img, -1), VW_ERR_IO);
            assert_non_null(strstr(vw_ctx_error(ctx), "write failed"));
        }
        assert_int_equal(vw_ctx_memory_in_use(ctx), held);
        vw_ctx_set_max_memory(ctx, held + 1000);
        assert_int_equal(vw_png_write(ctx, tu_tmp("limit.png"), img, -1), VW_ERR_LIMIT);
        assert_non_null(strstr(vw_ctx_error(ctx), "limit.png"));
        assert_int_not_equal(access(tu_tmp("limit.png"), F_OK), 0);
        vw_ctx_set_max_memory(ctx, 0);
        vw_image_free(img);
        assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
        vw_ctx_free(ctx);
    }
}

/* Rendered frames (the tool's rotate, an odd size, gray and RGB) decode
 * from the default PNGs and from level 6's to exactly the pixels that the
 * same sequence streams raw. */
static void test_rendered_exact(void **state)
{
    (void)state;
    const char *colors[] = { "", "--color rgb" };
    char vol[512]; /* tu_data's and tu_tmp's buffers are reused */
    snprintf(vol, sizeof vol, "%s", tu_data("brainsmall.den"));
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (int c = 0; c < 2; c++) {
        const char *opts = "--preset mri-head --frames 3 --size 97x61 --quiet";
        char raw_path[512], pattern[512], frame[600];
        snprintf(raw_path, sizeof raw_path, "%s", tu_tmp("rendered.raw"));
        /* tu_run's redirections go to the last command: "&& true" */
        assert_int_equal(tu_run(NULL, NULL, "rotate '%s' %s %s -o - --raw >'%s' && true", vol,
                                opts, colors[c], raw_path), 0);
        FILE *fp = fopen(raw_path, "rb");
        assert_non_null(fp);
        static unsigned char raw[3 * 97 * 61 * 3 + 1];
        size_t frame_bytes = (size_t)97 * 61 * (c ? 3 : 1);
        assert_int_equal(fread(raw, 1, sizeof raw, fp), 3 * frame_bytes);
        fclose(fp);
        for (int level = -1; level <= 6; level += 7) {
            snprintf(pattern, sizeof pattern, "%s", tu_tmp("rendered_%d.png"));
            char lv[32] = ""; /* the default: no --png-level */
            if (level >= 0)
                snprintf(lv, sizeof lv, "--png-level %d", level);
            assert_int_equal(tu_run(NULL, NULL, "rotate '%s' %s %s %s -o '%s'", vol, opts,
                                    colors[c], lv, pattern), 0);
            for (int k = 0; k < 3; k++) {
                snprintf(frame, sizeof frame, pattern, k);
                vw_image *back = NULL;
                assert_int_equal(vw_png_read(ctx, &back, frame), VW_OK);
                assert_int_equal(back->width, 97);
                assert_int_equal(back->height, 61);
                assert_int_equal(back->channels, c ? 3 : 1);
                assert_int_equal(back->depth, 8);
                for (int y = 0; y < 61; y++)
                    assert_memory_equal((unsigned char *)back->data + y * back->stride,
                                        raw + k * frame_bytes + (size_t)y * 97 * (c ? 3 : 1),
                                        (size_t)97 * (c ? 3 : 1));
                vw_image_free(back);
            }
        }
    }
    vw_ctx_free(ctx);
}

/* 8-bit gray goes to zlib a band of rows at a time and comes out in
 * IDATs of up to 64 KiB: noise images of many heights (several bands,
 * several IDATs, the Adler-32 falling at the end of a full IDAT or in a
 * chunk of its own) decode to their pixels with a strict container; the
 * sizes include one where the last IDAT holds only the Adler-32. */
static void test_gray_bands(void **state)
{
    (void)state;
    static unsigned char mem[1 << 18];
    vw_ctx *ctx = vw_ctx_new(NULL);
    int adler_alone = 0, many = 0;
    for (int h = 8640; h < 8660; h++) {
        vw_image *img;
        assert_int_equal(vw_image_new(ctx, &img, 7, h, 1, 8), VW_OK);
        fill_kind(img, 2);
        membuf m = { mem, 0, sizeof mem, -1 };
        assert_int_equal(vw_png_write_cb(ctx, mem_write, &m, img, -1), VW_OK);
        check_container(mem, m.n, img);
#ifdef VW_HAVE_LIBDEFLATE /* (libpng's IDATs are of 8 KiB) */
        /* the IDATs' lengths: 64 KiB but the last, and the one before an
         * Adler-32 alone (that did not fit: up to 3 bytes short) */
        size_t at = 8, len[8];
        int idats = 0;
        while (at + 12 <= m.n) {
            uint32_t l = be32(mem + at);
            if (!memcmp(mem + at + 4, "IDAT", 4)) {
                assert_true(idats < 8);
                len[idats++] = l;
            }
            at += 12 + (size_t)l;
        }
        size_t last = len[idats - 1];
        for (int i = 0; i + 1 < idats; i++)
            if (i + 2 == idats && last == 4)
                assert_true(len[i] > (1 << 16) - 4 && len[i] <= (1 << 16));
            else
                assert_int_equal(len[i], 1 << 16);
        adler_alone |= last == 4;
        many |= idats >= 2;
#endif
        vw_image *back = NULL;
        const char *path = tu_tmp("bands.png");
        assert_int_equal(vw_png_write(ctx, path, img, -1), VW_OK);
        assert_int_equal(vw_png_read(ctx, &back, path), VW_OK);
        check_same(img, back);
        vw_image_free(back);
        vw_image_free(img);
    }
#ifdef VW_HAVE_LIBDEFLATE
    assert_true(adler_alone);
    assert_true(many);
#else
    (void)adler_alone, (void)many;
#endif
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip_8bit), cmocka_unit_test(test_round_trip_16bit),
        cmocka_unit_test(test_levels),          cmocka_unit_test(test_stride),
        cmocka_unit_test(test_callback),        cmocka_unit_test(test_read_errors),
        cmocka_unit_test(test_write_error),     cmocka_unit_test(test_default_exact),
        cmocka_unit_test(test_default_errors),  cmocka_unit_test(test_rendered_exact),
        cmocka_unit_test(test_gray_bands),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
