/* test_colormap.c - named colormaps, the text table and ParaView's JSON
 * format: values, interpolation, and clear errors for every bad input. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static vw_colormap *parse_ok(vw_ctx *ctx, const char *text, int json)
{
    vw_colormap *cm = NULL;
    if (vw_colormap_parse(ctx, &cm, text, strlen(text), json, "t") != VW_OK)
        fail_msg("parse: %s", vw_ctx_error(ctx));
    return cm;
}

/* The error text for a bad table (json 0) or JSON (1) must contain `want`. */
static void parse_bad(vw_ctx *ctx, const char *text, size_t n, int json, const char *want)
{
    vw_colormap *cm = NULL;
    int st = vw_colormap_parse(ctx, &cm, text, n, json, "t");
    if (st == VW_OK)
        fail_msg("accepted: '%s'", text);
    assert_null(cm);
    if (!strstr(vw_ctx_error(ctx), want))
        fail_msg("for '%s': message '%s' lacks '%s'", text, vw_ctx_error(ctx), want);
}

static void near(const double got[4], double r, double g, double b, double a)
{
    const double want[4] = { r, g, b, a };
    for (int c = 0; c < 4; c++)
        if (fabs(got[c] - want[c]) > 1e-5)
            fail_msg("channel %d: %g, expected %g", c, got[c], want[c]);
}

static void test_named(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    int n = 0;
    for (; vw_colormap_name(n); n++) {
        vw_colormap *cm = NULL;
        assert_int_equal(vw_colormap_new(ctx, &cm, vw_colormap_name(n)), VW_OK);
        assert_int_equal(vw_colormap_channels(cm), n == 0 ? 1 : 3);
        vw_colormap_free(cm);
    }
    assert_int_equal(n, 7);
    assert_null(vw_colormap_name(-1));
    vw_colormap *cm = NULL;
    double c[4];
    /* gray: the identity */
    assert_int_equal(vw_colormap_new(ctx, &cm, "gray"), VW_OK);
    vw_colormap_eval(cm, 0.25, c);
    near(c, 0.25, 0.25, 0.25, 1);
    vw_colormap_free(cm);
    /* viridis: matplotlib's first, last and entry 128 (a table, not a fit) */
    assert_int_equal(vw_colormap_new(ctx, &cm, "viridis"), VW_OK);
    vw_colormap_eval(cm, 0, c);
    near(c, 0.267004, 0.004874, 0.329415, 1);
    vw_colormap_eval(cm, 1, c);
    near(c, 0.993248, 0.906157, 0.143936, 1);
    vw_colormap_eval(cm, 128 / 255.0, c);
    near(c, 0.127568, 0.566949, 0.550556, 1);
    vw_colormap_eval(cm, 2.0, c); /* clamped */
    near(c, 0.993248, 0.906157, 0.143936, 1);
    vw_colormap_eval(cm, NAN, c);
    near(c, 0.267004, 0.004874, 0.329415, 1);
    vw_colormap_free(cm);
    /* hot: red ramps to 1 at 0.365079, then green, then blue */
    assert_int_equal(vw_colormap_new(ctx, &cm, "hot"), VW_OK);
    vw_colormap_eval(cm, 0.365079, c);
    near(c, 1, 0, 0, 1);
    vw_colormap_eval(cm, 0.746032, c);
    near(c, 1, 1, 0, 1);
    vw_colormap_free(cm);
    /* cividis and magma start where matplotlib's do */
    assert_int_equal(vw_colormap_new(ctx, &cm, "cividis"), VW_OK);
    vw_colormap_eval(cm, 0, c);
    near(c, 0, 0.135112, 0.304751, 1);
    vw_colormap_free(cm);
    /* an unknown name lists the named maps */
    assert_int_equal(vw_colormap_new(ctx, &cm, "jet"), VW_ERR_ARG);
    assert_null(cm);
    assert_non_null(strstr(vw_ctx_error(ctx), "'jet': not a named map (gray, hot, viridis"));
    tu_ctx_done(ctx);
}

static void test_text_table(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    /* values rescaled: -1000 -> 0, 1000 -> 1; A defaults to 1 */
    vw_colormap *cm = parse_ok(ctx, "# a CT map\n\n-1000 0 0 0 0\n0, 1, 0, 0  # red\n"
                                    "1000 1 1 1\r\n", 0);
    double c[4];
    vw_colormap_eval(cm, 0.25, c);
    near(c, 0.5, 0, 0, 0.5);
    vw_colormap_eval(cm, 0.75, c);
    near(c, 1, 0.5, 0.5, 1);
    assert_int_equal(vw_colormap_channels(cm), 3);
    vw_colormap_free(cm);
    parse_bad(ctx, "0 0 0 0\n", strlen("0 0 0 0\n"), 0, "1 point(s): a map needs at least 2");
    parse_bad(ctx, "", strlen(""), 0, "0 point(s)");
    parse_bad(ctx, "0 0 0 0\n1 0 0\n", strlen("0 0 0 0\n1 0 0\n"), 0, "line 2: 3 number(s): give VALUE R G B [A]");
    parse_bad(ctx, "0 0 0 0\n1 255 0 0\n", strlen("0 0 0 0\n1 255 0 0\n"), 0,
              "line 2: component 255 is outside 0..1 (R G B A are fractions, not bytes)");
    parse_bad(ctx, "0 0 0 0\n0 1 1 1\n", strlen("0 0 0 0\n0 1 1 1\n"), 0, "line 2: value 0 after 0: values must increase");
    parse_bad(ctx, "0 0 0 0\n1 1 x 1\n", strlen("0 0 0 0\n1 1 x 1\n"), 0, "line 2: not a number: 'x 1'");
    parse_bad(ctx, "0 0 0 0\n1 1 1 1 1 1\n", strlen("0 0 0 0\n1 1 1 1 1 1\n"), 0, "line 2: more than 5 numbers");
    parse_bad(ctx, "0 0 0 0\n1 nan 1 1\n", strlen("0 0 0 0\n1 nan 1 1\n"), 0, "line 2: not a number");
    parse_bad(ctx, "0 0 0 0\n1 1e999 1 1\n", strlen("0 0 0 0\n1 1e999 1 1\n"), 0, "line 2: not a number");
    parse_bad(ctx, "0 0 0 0\n1 1 1 1\0", 16, 0, "a NUL byte");
    tu_ctx_done(ctx);
}

static void test_paraview_json(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    /* ParaView's export: a list, other keys (any JSON) ignored */
    const char *pv = "[\n {\n  \"ColorSpace\" : \"RGB\",\n  \"Name\" : \"Two \\\"steps\\\"\",\n"
                     "  \"NanColor\" : [1, 1, 0],\n  \"Creator\": {\"x\": [true, false, null]},\n"
                     "  \"RGBPoints\" : [ -1, 0, 0, 1,  0, 1, 1, 1,  1, 1, 0, 0 ]\n }\n]\n";
    vw_colormap *cm = parse_ok(ctx, pv, 1);
    double c[4];
    vw_colormap_eval(cm, 0.25, c);
    near(c, 0.5, 0.5, 1, 1);
    vw_colormap_eval(cm, 1, c);
    near(c, 1, 0, 0, 1);
    vw_colormap_free(cm);
    /* Lab: the middle of black to white is L* = 50, sRGB about 0.4663,
     * not 0.5 as in RGB */
    cm = parse_ok(ctx, "{\"ColorSpace\": \"Lab\", \"RGBPoints\": [0,0,0,0, 1,1,1,1]}", 1);
    vw_colormap_eval(cm, 0.5, c);
    assert_true(fabs(c[0] - 0.4663) < 0.002 && fabs(c[1] - c[0]) < 1e-4);
    vw_colormap_free(cm);
    parse_bad(ctx, "{\"RGBPoints\": [0,0,0,0, 1,1,1]}", strlen("{\"RGBPoints\": [0,0,0,0, 1,1,1]}"), 1,
              "RGBPoints must hold at least 2 points of 4 numbers");
    parse_bad(ctx, "{\"Name\": \"x\"}", strlen("{\"Name\": \"x\"}"), 1, "no \"RGBPoints\" array: not a ParaView colormap");
    parse_bad(ctx, "{\"ColorSpace\": \"Diverging\", \"RGBPoints\": [0,0,0,0, 1,1,1,1]}", strlen("{\"ColorSpace\": \"Diverging\", \"RGBPoints\": [0,0,0,0, 1,1,1,1]}"), 1,
              "ColorSpace 'Diverging' is not supported (RGB or Lab)");
    parse_bad(ctx, "{\"RGBPoints\": [1,0,0,0, 0,1,1,1]}", strlen("{\"RGBPoints\": [1,0,0,0, 0,1,1,1]}"), 1,
              "point 2: x 0 after 1: x must increase");
    parse_bad(ctx, "{\"RGBPoints\": [0,0,0,0, 1,2,1,1]}", strlen("{\"RGBPoints\": [0,0,0,0, 1,2,1,1]}"), 1, "component 2 is outside 0..1");
    parse_bad(ctx, "{\"RGBPoints\": [0,0,0,0, 1,1,1,1]", strlen("{\"RGBPoints\": [0,0,0,0, 1,1,1,1]"), 1, "at byte 32: expected ',' or '}'");
    parse_bad(ctx, "{\"RGBPoints\": [0,0,0,0, 1,1,1,\"a\"]}", strlen("{\"RGBPoints\": [0,0,0,0, 1,1,1,\"a\"]}"), 1, "expected a number");
    parse_bad(ctx, "{\"RGBPoints\": [0,0,0,0, 1,1,1,1]} x", strlen("{\"RGBPoints\": [0,0,0,0, 1,1,1,1]} x"), 1, "text after the colormap");
    parse_bad(ctx, "{\"RGBPoints\": [0,0,0,0], \"RGBPoints\": [1,1,1,1]}", strlen("{\"RGBPoints\": [0,0,0,0], \"RGBPoints\": [1,1,1,1]}"), 1, "given twice");
    parse_bad(ctx, "\"RGBPoints\"", strlen("\"RGBPoints\""), 1, "expected a colormap object or a list of them");
    parse_bad(ctx, "{\"a\": \"unterminated}", strlen("{\"a\": \"unterminated}"), 1, "unterminated string");
    /* nesting is bounded: no stack exhaustion on hostile input */
    char deep[400];
    memset(deep, '[', sizeof deep);
    memcpy(deep, "{\"a\": ", 6);
    parse_bad(ctx, deep, sizeof deep, 1, "nested too deeply");
    tu_ctx_done(ctx);
}

static void test_files(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    char txt[4096], js[4096]; /* tu_tmp's buffer is static */
    snprintf(txt, sizeof txt, "%s", tu_tmp("map.txt"));
    snprintf(js, sizeof js, "%s", tu_tmp("map.json"));
    tu_write(txt, "0 0 0 0\n1 0 1 0\n", 16);
    const char *j = "{\"RGBPoints\": [0,1,0,0, 1,0,0,1]}";
    tu_write(js, j, strlen(j));
    vw_colormap *cm = NULL;
    double c[4];
    assert_int_equal(vw_colormap_new(ctx, &cm, txt), VW_OK);
    vw_colormap_eval(cm, 1, c);
    near(c, 0, 1, 0, 1);
    vw_colormap_free(cm);
    assert_int_equal(vw_colormap_new(ctx, &cm, js), VW_OK);
    vw_colormap_eval(cm, 1, c);
    near(c, 0, 0, 1, 1);
    vw_colormap_free(cm);
    /* a bad file names itself and the line */
    tu_write(txt, "0 0 0 0\n1 0 1\n", 14);
    assert_int_equal(vw_colormap_new(ctx, &cm, txt), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "map.txt line 2"));
    assert_int_not_equal(vw_colormap_new(ctx, &cm, tu_tmp("missing.txt")), VW_OK);
    assert_non_null(strstr(vw_ctx_error(ctx), "missing.txt"));
    assert_int_not_equal(vw_colormap_new(ctx, &cm, tu_tmpdir()), VW_OK);
    assert_non_null(strstr(vw_ctx_error(ctx), "not a regular file"));
    tu_ctx_done(ctx);
}

/* Applying: coverage blends over the background; a gray map makes a gray
 * image; a wrong image shape is refused. */
static void test_apply(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_colormap *gray = NULL, *hot = NULL;
    assert_int_equal(vw_colormap_new(ctx, &gray, "gray"), VW_OK);
    assert_int_equal(vw_colormap_new(ctx, &hot, "hot"), VW_OK);
    vw_image *g = NULL, *rgb = NULL;
    assert_int_equal(vw_image_new(ctx, &g, 2, 1, 1, 8), VW_OK);
    assert_int_equal(vw_image_new(ctx, &rgb, 2, 1, 3, 8), VW_OK);
    float val[2] = { 1.0f, 0.5f }, cov[2] = { 0.5f, 1.0f };
    const double bg[3] = { 0, 0.6, 0 }; /* gray: their mean, 0.2 */
    assert_int_equal(vw_colormap_apply(ctx, g, gray, val, cov, bg), VW_OK);
    const uint8_t *p = g->data;
    assert_int_equal(p[0], (int)lrint(255 * (0.5 * 1 + 0.5 * 0.2)));
    assert_int_equal(p[1], 128);
    assert_int_equal(vw_colormap_apply(ctx, rgb, hot, val, NULL, NULL), VW_OK);
    p = rgb->data;
    assert_int_equal(p[0], 255);
    assert_int_equal(p[1], 255);
    assert_int_equal(p[2], 255);
    assert_int_equal(vw_colormap_apply(ctx, g, hot, val, NULL, NULL), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "3 channel(s) of 8 bits"));
    vw_image_free(g);
    vw_image_free(rgb);
    vw_colormap_free(gray);
    vw_colormap_free(hot);
    tu_ctx_done(ctx);
}

/* Hostile input: thousands of mutations (byte flips, truncations,
 * insertions of JSON punctuation) of a valid table and a valid ParaView
 * file either parse or fail with a message; never a crash or a leak
 * (this runs under ASan in make SANITIZE=1 test). */
static void test_mutations(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *seeds[2] = {
        "# t\n-1 0 0 0 0\n0.5, 1, 0.5, 0  # c\n2 1 1 1 1\n",
        "[{\"ColorSpace\": \"Lab\", \"Name\": \"a\\\"b\", \"x\": [1, {\"y\": null}],"
        " \"RGBPoints\": [0, 0, 0, 0, 0.5, 1, 0, 0, 1, 1, 1, 1]}]",
    };
    const char punct[] = "[]{},:\"\\0123456789.-eE \n#";
    uint32_t r = 12345;
    int ok = 0, bad = 0;
    for (int json = 0; json < 2; json++) {
        size_t n0 = strlen(seeds[json]);
        for (int it = 0; it < 3000; it++) {
            char buf[256];
            memcpy(buf, seeds[json], n0);
            size_t n = n0;
            int edits = 1 + (int)((r = r * 1103515245 + 12345) >> 16) % 4;
            for (int e = 0; e < edits; e++) {
                r = r * 1103515245 + 12345;
                size_t at = (r >> 8) % (n ? n : 1);
                int kind = (int)(r >> 24) % 3;
                if (kind == 0 && n)
                    buf[at] = punct[(r >> 4) % (sizeof punct - 1)];
                else if (kind == 1)
                    n = at; /* truncate */
                else if (n + 1 < sizeof buf) {
                    memmove(buf + at + 1, buf + at, n - at);
                    buf[at] = punct[(r >> 12) % (sizeof punct - 1)];
                    n++;
                }
            }
            vw_colormap *cm = NULL;
            int st = vw_colormap_parse(ctx, &cm, buf, n, json, "m");
            if (st == VW_OK) {
                double c[4];
                vw_colormap_eval(cm, 0.3, c);
                for (int k = 0; k < 4; k++)
                    assert_true(c[k] >= 0 && c[k] <= 1);
                vw_colormap_free(cm);
                ok++;
            } else {
                assert_null(cm);
                assert_true(strlen(vw_ctx_error(ctx)) > 10);
                bad++;
            }
        }
    }
    print_message("mutations: %d parsed, %d refused\n", ok, bad);
    assert_true(ok > 100 && bad > 1000);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_named),
        cmocka_unit_test(test_text_table),
        cmocka_unit_test(test_paraview_json),
        cmocka_unit_test(test_files),
        cmocka_unit_test(test_apply),
        cmocka_unit_test(test_mutations),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
