/* test_compare.c - image comparison metrics on images with known
 * differences. */
#include "testutil.h"

#include <math.h>
#include <string.h>

static vw_image *image(vw_ctx *ctx, int w, int h, int channels, int depth, int fill)
{
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, w, h, channels, depth), VW_OK);
    size_t n = (size_t)w * h * channels;
    for (size_t i = 0; i < n; i++) {
        if (depth == 8)
            ((uint8_t *)img->data)[i] = (uint8_t)fill;
        else
            ((uint16_t *)img->data)[i] = (uint16_t)fill;
    }
    return img;
}

static void test_identical(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *a = image(ctx, 7, 5, 3, 8, 99), *b = image(ctx, 7, 5, 3, 8, 99);
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_OK);
    assert_int_equal(d.pixels, 35);
    assert_true(d.rmse == 0 && d.max_abs == 0 && d.differing == 0);
    assert_true(isinf(d.psnr) && d.psnr > 0);
    vw_image_free(a);
    vw_image_free(b);
    vw_ctx_free(ctx);
}

/* 4 x 4 gray: one pixel off by 8, one by 2.  Sum of squares 68 over 16
 * samples: RMSE sqrt(4.25); PSNR 20 log10(255 / RMSE); with threshold 2
 * only the first pixel counts, with threshold 1 both. */
static void test_known_differences(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *a = image(ctx, 4, 4, 1, 8, 100), *b = image(ctx, 4, 4, 1, 8, 100);
    ((uint8_t *)b->data)[5] = 108;
    ((uint8_t *)a->data)[15] = 102;
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 2), VW_OK);
    assert_true(fabs(d.rmse - sqrt(4.25)) < 1e-12);
    assert_true(fabs(d.psnr - 20 * log10(255 / sqrt(4.25))) < 1e-9);
    assert_true(d.max_abs == 8);
    assert_int_equal(d.differing, 1);
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 1), VW_OK);
    assert_int_equal(d.differing, 2);
    vw_image_free(a);
    vw_image_free(b);
    vw_ctx_free(ctx);
}

/* A pixel counts once however many of its channels differ; RMSE is over
 * all samples; the stride's padding bytes are ignored. */
static void test_rgb_pixels_and_stride(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *a = image(ctx, 3, 2, 3, 8, 10);
    uint8_t buf[2 * 12];
    memset(buf, 10, sizeof buf);
    buf[3] = buf[4] = buf[5] = 13;       /* pixel (1, 0): all three channels */
    buf[9] = buf[10] = buf[11] = 200;    /* row padding: not part of the image */
    buf[12 + 8] = 4;                     /* pixel (2, 1), blue */
    vw_image b = { ctx, 3, 2, 3, 8, 12, buf, 0 };
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, &b, 0), VW_OK);
    assert_int_equal(d.differing, 2);
    assert_true(d.max_abs == 6);
    assert_true(fabs(d.rmse - sqrt((3 * 9 + 36) / 18.0)) < 1e-12);
    vw_image_free(a);
    vw_ctx_free(ctx);
}

/* 16-bit images: the PSNR peak is 65535. */
static void test_sixteen_bit(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *a = image(ctx, 2, 2, 1, 16, 1000), *b = image(ctx, 2, 2, 1, 16, 1000);
    ((uint16_t *)b->data)[0] = 1300;
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_OK);
    assert_true(fabs(d.rmse - 150) < 1e-9);
    assert_true(fabs(d.psnr - 20 * log10(65535 / 150.0)) < 1e-9);
    vw_image_free(a);
    vw_image_free(b);
    vw_ctx_free(ctx);
}

static void test_shape_mismatch(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *a = image(ctx, 4, 4, 1, 8, 0), *b = image(ctx, 4, 5, 1, 8, 0);
    vw_image *c = image(ctx, 4, 4, 3, 8, 0);
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "4x4"));
    assert_non_null(strstr(vw_ctx_error(ctx), "4x5"));
    assert_int_equal(vw_image_compare(ctx, &d, a, c, 0), VW_ERR_ARG);
    assert_int_equal(vw_image_compare(ctx, &d, a, a, -1), VW_ERR_ARG);
    vw_image_free(a);
    vw_image_free(b);
    vw_image_free(c);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_identical),
        cmocka_unit_test(test_known_differences),
        cmocka_unit_test(test_rgb_pixels_and_stride),
        cmocka_unit_test(test_sixteen_bit),
        cmocka_unit_test(test_shape_mismatch),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
