/* test_colortable.c - the 3D Slicer and ITK-SNAP color table readers:
 * the files users have, and every error with a message naming the file
 * and line. */
#include "testutil.h"

#include <stdio.h>
#include <string.h>

static void test_slicer(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_color_table *t = NULL;
    assert_int_equal(vw_color_table_read(ctx, &t, tu_data("slicer-colors.ctbl")), VW_OK);
    assert_int_equal(t->max_label, 7);
    assert_true(t->entry[0].defined && t->entry[0].alpha == 0);
    assert_true(t->entry[2].defined && strcmp(t->entry[2].name, "bone") == 0);
    assert_true(t->entry[2].rgb[0] == 241 / 255.0 && t->entry[2].rgb[2] == 145 / 255.0);
    assert_true(t->entry[2].alpha == 1);
    assert_false(t->entry[3].defined);
    assert_true(t->entry[7].alpha == 128 / 255.0);
    vw_color_table_free(t);
    tu_ctx_done(ctx);
}

static void test_itksnap(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_color_table *t = NULL;
    assert_int_equal(vw_color_table_read(ctx, &t, tu_data("itksnap-labels.txt")), VW_OK);
    assert_int_equal(t->max_label, 3);
    assert_string_equal(t->entry[0].name, "Clear Label");
    assert_true(t->entry[1].rgb[0] == 1 && t->entry[1].rgb[1] == 0 && t->entry[1].alpha == 1);
    assert_true(t->entry[2].alpha == 0.5 && t->entry[2].rgb[1] == 1);
    /* VIS 0: not drawn */
    assert_true(t->entry[3].defined && t->entry[3].alpha == 0);
    vw_color_table_free(t);
    tu_ctx_done(ctx);
}

static void expect_error(const char *text, const char *what)
{
    vw_ctx *ctx = tu_ctx_new();
    vw_color_table *t = NULL;
    int st = vw_color_table_parse(ctx, &t, "t.ctbl", text, strlen(text));
    if (st != VW_ERR_FORMAT || t || !strstr(vw_ctx_error(ctx), what))
        fail_msg("'%s': status %d, message '%s' lacks '%s'", text, st, vw_ctx_error(ctx), what);
    vw_ctx_clear_error(ctx);
    tu_ctx_done(ctx);
}

static void test_errors(void **state)
{
    (void)state;
    expect_error("", "t.ctbl: no labels");
    expect_error("# only a comment\n\n", "no labels");
    expect_error("0 bg 0 0 0 0\n1 a 1 2 3\n", "t.ctbl:2: expected LABEL NAME R G B A");
    expect_error("1 a 256 0 0 255\n", "t.ctbl:1: expected colors R G B in 0..255");
    expect_error("1 a -1 0 0 255\n", "colors R G B");
    expect_error("1 a 1.5 0 0 255\n", "colors R G B");
    expect_error("1 a 0 0 0 300\n", "an opacity A in 0..255");
    expect_error("65536 a 0 0 0 255\n", "a label in 0..65535");
    expect_error("-1 a 0 0 0 255\n", "a label in 0..65535");
    expect_error("99999999999999999999 a 0 0 0 255\n", "a label in 0..65535");
    expect_error("1 a 0 0 0 255\n\n1 b 0 0 0 255\n", "t.ctbl:3: label 1 given twice");
    expect_error("1 0 0 0 1 1 1 \"x\"\n2 b 0 0 0 255\n", "t.ctbl:2: a 3D Slicer line after "
                                                       "ITK-SNAP lines");
    expect_error("1 0 0 0 1.5 1 1 \"x\"\n", "an opacity A in 0..1");
    expect_error("1 0 0 0 nan 1 1 \"x\"\n", "an opacity A in 0..1");
    expect_error("1 0 0 0 1 2 1 \"x\"\n", "VIS and MSH 0 or 1");
    expect_error("1 0 0 0 1 1 1 \"x\n", "t.ctbl:1: a quote not closed");
    expect_error("1 2 3 4 5 6 7 8 9 10 11 12 13\n", "too many fields");
    char long_line[5000];
    memset(long_line, 'x', sizeof long_line - 1);
    long_line[sizeof long_line - 1] = 0;
    expect_error(long_line, "t.ctbl:1: a line longer than 4096 bytes");
    vw_ctx *ctx = tu_ctx_new();
    vw_color_table *t = NULL;
    assert_int_equal(vw_color_table_parse(ctx, &t, "n.ctbl", "1 a\0 0 0 0 0", 13),
                     VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "n.ctbl: a NUL byte"));
    vw_ctx_clear_error(ctx);
    assert_int_not_equal(vw_color_table_read(ctx, &t, tu_tmp("none.ctbl")), VW_OK);
    assert_non_null(strstr(vw_ctx_error(ctx), "none.ctbl"));
    vw_ctx_clear_error(ctx);
    /* a huge label alone allocates only up to it, and Windows line ends
     * read */
    assert_int_equal(vw_color_table_parse(ctx, &t, "w.ctbl", "65535 a 1 2 3 4\r\n", 17), VW_OK);
    assert_int_equal(t->max_label, 65535);
    assert_string_equal(t->entry[65535].name, "a");
    vw_color_table_free(t);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_slicer),
        cmocka_unit_test(test_itksnap),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
