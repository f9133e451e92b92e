/* test_cli_render.c - voxwarp compare and voxwarp render from the shell:
 * exit codes, messages, outputs. */
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Writes a w x h gray PNG of value `fill`, with pixel 0 set to `first`. */
static const char *gray_png(const char *name, int w, int h, int fill, int first)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, w, h, 1, 8), VW_OK);
    memset(img->data, fill, (size_t)w * h);
    ((uint8_t *)img->data)[0] = (uint8_t)first;
    static char paths[4][512]; /* tu_tmp's buffer is reused: keep copies */
    static int next;
    char *keep = paths[next++ % 4];
    snprintf(keep, 512, "%s", tu_tmp(name));
    assert_int_equal(vw_png_write(ctx, keep, img, -1), VW_OK);
    vw_image_free(img);
    vw_ctx_free(ctx);
    return keep;
}

static void test_compare_identical(void **state)
{
    (void)state;
    const char *a = gray_png("a.png", 8, 6, 50, 50), *b = gray_png("b.png", 8, 6, 50, 50);
    char *out = NULL;
    assert_int_equal(tu_run(&out, NULL, "compare '%s' '%s' --min-psnr 99", a, b), 0);
    assert_non_null(strstr(out, "psnr inf"));
    assert_non_null(strstr(out, "differing 0 of 48"));
    free(out);
}

/* One pixel of 48 off by 12: RMSE sqrt(144 / 48) = 1.732, PSNR 43.4 dB. */
static void test_compare_thresholds(void **state)
{
    (void)state;
    const char *a = gray_png("a.png", 8, 6, 50, 50), *b = gray_png("c.png", 8, 6, 50, 62);
    char *out = NULL, *err = NULL;
    assert_int_equal(tu_run(&out, NULL, "compare '%s' '%s' --json", a, b), 0);
    assert_non_null(strstr(out, "\"rmse\": 1.73205"));
    assert_non_null(strstr(out, "\"max_abs\": 12"));
    assert_non_null(strstr(out, "\"differing\": 1,"));
    free(out);
    assert_int_equal(tu_run(NULL, NULL, "compare '%s' '%s' --min-psnr 43", a, b), 0);
    assert_int_equal(tu_run(NULL, &err, "compare '%s' '%s' --min-psnr 44", a, b), 1);
    assert_non_null(strstr(err, "voxwarp compare: PSNR"));
    free(err);
    assert_int_equal(tu_run(NULL, NULL, "compare '%s' '%s' --max-rmse 1.8", a, b), 0);
    assert_int_equal(tu_run(NULL, NULL, "compare '%s' '%s' --max-rmse 1.7", a, b), 1);
    assert_int_equal(tu_run(&out, NULL, "compare '%s' '%s' --threshold 12", a, b), 0);
    assert_non_null(strstr(out, "differing 0 of 48"));
    free(out);
}

static void test_compare_errors(void **state)
{
    (void)state;
    const char *a = gray_png("a.png", 8, 6, 50, 50), *b = gray_png("d.png", 6, 8, 50, 50);
    char *err = NULL;
    assert_int_equal(tu_run(NULL, &err, "compare '%s' '%s'", a, b), 1);
    assert_non_null(strstr(err, "8x6"));
    assert_non_null(strstr(err, "6x8"));
    free(err);
    assert_int_equal(tu_run(NULL, &err, "compare '%s' '%s'", a, tu_tmp("missing.png")), 1);
    assert_non_null(strstr(err, "missing.png"));
    free(err);
    assert_int_equal(tu_run(NULL, NULL, "compare '%s'", a), 2);
    assert_int_equal(tu_run(NULL, NULL, "compare '%s' '%s' --min-psnr lots", a, a), 2);
    assert_int_equal(tu_run(NULL, NULL, "compare --help"), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_compare_identical),
        cmocka_unit_test(test_compare_thresholds),
        cmocka_unit_test(test_compare_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
