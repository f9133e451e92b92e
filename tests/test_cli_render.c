/* test_cli_render.c - voxwarp compare and voxwarp render from the shell:
 * exit codes, messages, outputs. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* tu_tmp and tu_data share one static buffer: keep copies. */
static char *keep(char *buf, const char *path)
{
    snprintf(buf, 512, "%s", path);
    return buf;
}

/* Writes a w x h gray PNG of value `fill`, with pixel 0 set to `first`. */
static const char *gray_png(const char *name, int w, int h, int fill, int first)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, w, h, 1, 8), VW_OK);
    memset(img->data, fill, (size_t)w * h);
    ((uint8_t *)img->data)[0] = (uint8_t)first;
    static char paths[4][512];
    static int next;
    char *path = keep(paths[next++ % 4], tu_tmp(name));
    assert_int_equal(vw_png_write(ctx, path, img, -1), VW_OK);
    vw_image_free(img);
    vw_ctx_free(ctx);
    return path;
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

/* ---- render ---- */

/* The shells phantom (written once per test program) with an isovalue
 * classification: a small, quick input for the render tests. */
static const char *shells(void)
{
    static char path[512];
    if (!path[0]) {
        keep(path, tu_tmp("shells.nrrd"));
        assert_int_equal(tu_run(NULL, NULL, "phantom shells --size 24 -o '%s'", path), 0);
    }
    return path;
}
#define CLASSIFY "--iso 0.5:0.8:1 --window 0,1"

static vw_image *read_png(vw_ctx *ctx, const char *path)
{
    vw_image *img = NULL;
    if (vw_png_read(ctx, &img, path) != VW_OK)
        fail_msg("%s", vw_ctx_error(ctx));
    return img;
}

/* PSNR between two PNG files (in-process: fewer tool runs). */
static double png_psnr(const char *a, const char *b)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *ia = read_png(ctx, a), *ib = read_png(ctx, b);
    vw_image_diff d;
    if (vw_image_compare(ctx, &d, ia, ib, 0) != VW_OK)
        fail_msg("%s", vw_ctx_error(ctx));
    vw_image_free(ia);
    vw_image_free(ib);
    vw_ctx_free(ctx);
    return d.psnr;
}

/* --size sets the image size; --json reports every phase. */
static void test_render_size_and_json(void **state)
{
    (void)state;
    char *out = NULL, png[512];
    keep(png, tu_tmp("size.png"));
    assert_int_equal(tu_run(&out, NULL, "render '%s' " CLASSIFY " --size 40x30 --json -o '%s'",
                            shells(), png), 0);
    const char *keys[] = { "\"load\": ", "\"prep\": ", "\"classify\": ", "\"encode\": ",
                           "\"render\": ", "\"write\": ", "\"total_seconds\": ",
                           "\"renderer\": \"shearwarp\"" };
    for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++)
        if (!strstr(out, keys[k]))
            fail_msg("no %s in %s", keys[k], out);
    free(out);
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img = read_png(ctx, png);
    assert_int_equal(img->width, 40);
    assert_int_equal(img->height, 30);
    assert_int_equal(img->channels, 1);
    vw_image_free(img);
    vw_ctx_free(ctx);
}

/* The ray caster's image does not depend on --threads, to the byte. */
static void test_render_threads_identical(void **state)
{
    (void)state;
    char a[512], b[512];
    keep(a, tu_tmp("t1.png"));
    keep(b, tu_tmp("t3.png"));
    const char *view = "--renderer raycast --azimuth 25 --elevation 30 --size 48";
    assert_int_equal(tu_run(NULL, NULL, "render '%s' " CLASSIFY " %s --threads 1 -o '%s'",
                            shells(), view, a), 0);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' " CLASSIFY " %s --threads 3 -o '%s'",
                            shells(), view, b), 0);
    assert_true(isinf(png_psnr(a, b)));
}

/* Shear-warp (the default) and the ray caster agree at an oblique view,
 * and the camera options change the picture. */
static void test_render_renderers_agree(void **state)
{
    (void)state;
    char sw[512], rc[512], other[512];
    keep(sw, tu_tmp("sw.png"));
    keep(rc, tu_tmp("rc.png"));
    keep(other, tu_tmp("other.png"));
    const char *view = "--azimuth 35 --elevation 20 --size 64 --background 0.2,0.2,0.2";
    assert_int_equal(tu_run(NULL, NULL, "render '%s' " CLASSIFY " %s -o '%s'", shells(), view,
                            sw), 0);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' " CLASSIFY " %s --renderer raycast -o '%s'",
                            shells(), view, rc), 0);
    assert_true(png_psnr(sw, rc) >= 30);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' " CLASSIFY " %s --zoom 1.4 --pan 5,3 "
                            "--roll 20 -o '%s'", shells(), view, other), 0);
    assert_true(png_psnr(sw, other) < 30);
}

/* An isovalue beyond the data's values (in data, sigma or window units)
 * warns that the image will be empty, and it is; one inside does not. */
static void test_render_iso_beyond_data_warns(void **state)
{
    (void)state;
    char png[512];
    keep(png, tu_tmp("iso_empty.png"));
    static const char *const beyond[][2] = {
        { "--iso 300:1:1", "--iso 300 is above the data's values (0..202)" },
        { "--iso -5:1:1", "--iso -5 is below the data's values (0..202)" },
        { "--iso 20s:1:1", "--iso 20s (= " },
        { "--iso 1.5w:1:1", "--iso 1.5w is above the window (0..1)" },
    };
    for (size_t i = 0; i < sizeof beyond / sizeof beyond[0]; i++) {
        char *err = NULL;
        assert_int_equal(tu_run(NULL, &err, "render '%s' %s --size 32 -o '%s'",
                                tu_data("brainsmall.den"), beyond[i][0], png), 0);
        if (!strstr(err, beyond[i][1]) || !strstr(err, "will be empty"))
            fail_msg("%s: no warning '%s': %s", beyond[i][0], beyond[i][1], err);
        free(err);
    }
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img = read_png(ctx, png);
    const uint8_t *p = img->data;
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width * img->channels; x++)
            assert_int_equal(p[(size_t)y * img->stride + (size_t)x], 0);
    vw_image_free(img);
    vw_ctx_free(ctx);
    char *err = NULL;
    assert_int_equal(tu_run(NULL, &err, "render '%s' --iso 100:1:1 --iso 0.5w:1:1 --size 32 "
                            "-o '%s'", tu_data("brainsmall.den"), png), 0);
    assert_string_equal(err, "");
    free(err);
}

/* Outside the volume the image is the background, exactly. */
static void test_render_background(void **state)
{
    (void)state;
    char png[512];
    keep(png, tu_tmp("bg.png"));
    assert_int_equal(tu_run(NULL, NULL, "render '%s' " CLASSIFY " --renderer raycast --size 32 "
                            "--zoom 0.5 --background 1,1,1 --color rgb -o '%s'", shells(), png),
                     0);
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img = read_png(ctx, png);
    assert_int_equal(img->channels, 3);
    const uint8_t *p = img->data;
    assert_true(p[0] == 255 && p[1] == 255 && p[2] == 255);
    vw_image_free(img);
    vw_ctx_free(ctx);
}

/* A .den file stands upright with -y by default; --up overrides it. */
static void test_render_default_up(void **state)
{
    (void)state;
    char def[512], my[512], pz[512];
    keep(def, tu_tmp("def.png"));
    keep(my, tu_tmp("my.png"));
    keep(pz, tu_tmp("pz.png"));
    char den[512];
    keep(den, tu_data("brainsmall.den"));
    const char *opts = "--preset mri-head --size 32 --renderer raycast";
    assert_int_equal(tu_run(NULL, NULL, "render '%s' %s -o '%s'", den, opts, def), 0);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' %s --up -y -o '%s'", den, opts, my), 0);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' %s --up +z -o '%s'", den, opts, pz), 0);
    assert_true(isinf(png_psnr(def, my)));
    assert_false(isinf(png_psnr(def, pz)));
}

/* The head of brainsmall.den with the preset of the golden image's .args
 * file matches the golden image (made by scripts/make-golden.sh) within
 * 40 dB PSNR; a view 20 degrees away does not. */
static void test_render_golden(void **state)
{
    (void)state;
    char args[256] = "", golden[512], out[512], turned[512];
    FILE *fp = fopen(tu_data("golden/brainsmall-face.args"), "r");
    assert_non_null(fp);
    assert_non_null(fgets(args, sizeof args, fp));
    fclose(fp);
    args[strcspn(args, "\n")] = 0;
    keep(golden, tu_data("golden/brainsmall-face.png"));
    keep(out, tu_tmp("face.png"));
    keep(turned, tu_tmp("turned.png"));
    char den[512];
    keep(den, tu_data("brainsmall.den"));
    assert_int_equal(tu_run(NULL, NULL, "render '%s' %s -o '%s'", den, args, out), 0);
    char *msg = NULL;
    int rc = tu_run(&msg, NULL, "compare '%s' '%s' --min-psnr 40", out, golden);
    if (rc != 0)
        fail_msg("against the golden image: %s(regenerate with scripts/make-golden.sh if the "
                 "change is deliberate)", msg);
    free(msg);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' %s --roll 20 -o '%s'", den, args,
                            turned), 0);
    assert_true(png_psnr(turned, golden) < 40);
}

/* --slice-supersample auto:MAX caps the automatic rows: on voxels 4 tall
 * seen from the side, auto gives 4 rows per voxel row, auto:2 two (not
 * the forced 2 x 2), auto:1 none (= 1). */
static void test_render_supersample_cap(void **state)
{
    (void)state;
    const char *set[] = { "auto", "auto:2", "2", "auto:1", "1" };
    char png[5][512];
    for (int n = 0; n < 5; n++) {
        char name[32];
        snprintf(name, sizeof name, "cap%d.png", n);
        keep(png[n], tu_tmp(name));
        assert_int_equal(tu_run(NULL, NULL, "render '%s' " CLASSIFY " --spacing 1,1,4 "
                                "--azimuth 20 --elevation 10 --size 64 --slice-supersample %s "
                                "-o '%s'", shells(), set[n], png[n]), 0);
    }
    assert_true(isinf(png_psnr(png[3], png[4])));
    assert_false(isinf(png_psnr(png[0], png[1])));
    assert_false(isinf(png_psnr(png[1], png[2])));
    assert_false(isinf(png_psnr(png[1], png[4])));
}

static void test_render_usage_errors(void **state)
{
    (void)state;
    char png[512];
    keep(png, tu_tmp("never.png"));
    const char *bad[] = {
        "--up +w", "--renderer fast", "--size 0x10", "--background 2,0,0",
        "--rays-per-pixel 17", "--early-termination 0", "--pan 3", "--slice-supersample 17",
        "--slice-supersample 0", "--slice-supersample x", "--slice-supersample auto:0",
        "--slice-supersample auto:17", "--slice-supersample auto:",
    };
    for (size_t b = 0; b < sizeof bad / sizeof bad[0]; b++) {
        char *err = NULL;
        int rc = tu_run(NULL, &err, "render '%s' %s -o '%s'", shells(), bad[b], png);
        if (rc != 2 || !strstr(err, "voxwarp render: --"))
            fail_msg("%s: exit %d, %s", bad[b], rc, err);
        free(err);
    }
    assert_int_equal(tu_run(NULL, NULL, "render '%s'", shells()), 2); /* no -o */
    assert_int_equal(tu_run(NULL, NULL, "render -o '%s'", png), 2);   /* no input */
    char *err = NULL;
    char none[512];
    keep(none, tu_tmp("none.nrrd"));
    assert_int_equal(tu_run(NULL, &err, "render '%s' -o '%s'", none, png), 1);
    assert_non_null(strstr(err, "none.nrrd"));
    free(err);
    assert_int_equal(tu_run(NULL, NULL, "render --help"), 0);
    FILE *fp = fopen(png, "rb");
    assert_null(fp); /* no output appeared for any failed run */
}

/* An output name whose format cannot hold one picture: a usage error
 * before any work, saying what to do, naming no library function. */
static void test_render_output_format(void **state)
{
    (void)state;
    static const char *const cases[][2] = {
        { "one.gif", "one.png, or use voxwarp rotate -o " },
        { "noext", "the extension chooses the format: give a name ending in .png" },
        { "d.x/noext", "the extension chooses the format" },
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        char out[512], *err = NULL;
        keep(out, tu_tmp(cases[c][0]));
        int st = tu_run(NULL, &err, "render '%s' -o '%s'", tu_tmp("nothing.nrrd"), out);
        if (st != 2 || !strstr(err, cases[c][1]) || strstr(err, "vw_") || strstr(err, "nothing"))
            fail_msg("-o %s: exit %d, %s", cases[c][0], st, err);
        free(err);
        assert_null(fopen(out, "rb"));
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_compare_identical),
        cmocka_unit_test(test_compare_thresholds),
        cmocka_unit_test(test_compare_errors),
        cmocka_unit_test(test_render_size_and_json),
        cmocka_unit_test(test_render_iso_beyond_data_warns),
        cmocka_unit_test(test_render_threads_identical),
        cmocka_unit_test(test_render_renderers_agree),
        cmocka_unit_test(test_render_background),
        cmocka_unit_test(test_render_default_up),
        cmocka_unit_test(test_render_golden),
        cmocka_unit_test(test_render_supersample_cap),
        cmocka_unit_test(test_render_usage_errors),
        cmocka_unit_test(test_render_output_format),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
