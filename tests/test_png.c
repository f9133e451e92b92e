/* test_png.c - PNG output through libpng and back. */
#include "testutil.h"

#include <stdio.h>
#include <string.h>
#include <unistd.h>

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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip_8bit), cmocka_unit_test(test_round_trip_16bit),
        cmocka_unit_test(test_levels),          cmocka_unit_test(test_stride),
        cmocka_unit_test(test_callback),        cmocka_unit_test(test_read_errors),
        cmocka_unit_test(test_write_error),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
