/* test_cli_modes.c - render --mode, --colormap and --antialias from the
 * shell: the tool's picture is the library's, both renderers agree,
 * antialiasing is rendering larger and reducing, and every misuse is a
 * clear error with the right exit status. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static char *keep(char *buf, const char *path)
{
    snprintf(buf, 512, "%s", path);
    return buf;
}

static vw_image *read_png(vw_ctx *ctx, const char *path)
{
    vw_image *img = NULL;
    if (vw_png_read(ctx, &img, path) != VW_OK)
        fail_msg("reading %s: %s", path, vw_ctx_error(ctx));
    return img;
}

static void render_ok(const char *args)
{
    char *err = NULL;
    int st = tu_run(NULL, &err, "render %s", args);
    if (st != 0)
        fail_msg("render %s: status %d: %s", args, st, err);
    free(err);
}

static void expect(int status, const char *args, const char *needle)
{
    char *err = NULL;
    int st = tu_run(NULL, &err, "render %s", args);
    if (st != status || !strstr(err, needle))
        fail_msg("render %s: status %d (expected %d), stderr '%s' lacks '%s'", args, st, status,
                 err, needle);
    free(err);
}

/* The tool's MIP through viridis is exactly the library's: vw_prep with
 * the default window, the projector, the colormap. */
static void test_mip_equals_library(void **state)
{
    (void)state;
    char in[512], out[512], args[2400];
    keep(in, tu_data("1C3W_10.mrc"));
    keep(out, tu_tmp("mip.png"));
    snprintf(args, sizeof args, "'%s' --mode mip --colormap viridis --azimuth 30 "
             "--elevation 20 --size 96x80 -o '%s'", in, out);
    render_ok(args);
    vw_ctx *ctx = tu_ctx_new();
    vw_image *got = read_png(ctx, out);
    assert_int_equal(got->channels, 3);
    vw_volume *raw = NULL, *f = NULL;
    assert_int_equal(vw_volume_read(ctx, &raw, in, NULL), VW_OK);
    vw_prep_opts po;
    vw_prep_opts_init(&po);
    assert_int_equal(vw_prep(ctx, &f, NULL, raw, &po), VW_OK);
    vw_projector *p = NULL;
    assert_int_equal(vw_projector_new(ctx, &p, f, VW_PROJECT_MIP), VW_OK);
    vw_view v;
    vw_view_init(&v);
    v.azimuth = 30;
    v.elevation = 20;
    v.width = 96;
    v.height = 80;
    float *val = calloc(96 * 80, sizeof *val), *cov = calloc(96 * 80, sizeof *cov);
    assert_int_equal(vw_projector_render(p, val, cov, &v, 0), VW_OK);
    vw_colormap *cm = NULL;
    assert_int_equal(vw_colormap_new(ctx, &cm, "viridis"), VW_OK);
    vw_image *want = NULL;
    assert_int_equal(vw_image_new(ctx, &want, 96, 80, 3, 8), VW_OK);
    assert_int_equal(vw_colormap_apply(ctx, want, cm, val, cov, NULL), VW_OK);
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, got, want, 0), VW_OK);
    assert_int_equal(d.differing, 0);
    free(val);
    free(cov);
    vw_image_free(got);
    vw_image_free(want);
    vw_colormap_free(cm);
    vw_projector_free(p);
    vw_volume_free(f);
    vw_volume_free(raw);
    tu_ctx_done(ctx);
}

/* Each mode: shear-warp and the ray caster give nearly the same picture
 * (gray by default: one channel). */
static void test_modes_both_renderers(void **state)
{
    (void)state;
    const char *modes[3] = { "mip", "minip", "average" };
    char in[512], a[512], b[512], args[2400];
    keep(in, tu_data("1C3W_10.mrc"));
    keep(a, tu_tmp("sw.png"));
    keep(b, tu_tmp("rc.png"));
    vw_ctx *ctx = tu_ctx_new();
    for (int m = 0; m < 3; m++) {
        snprintf(args, sizeof args, "'%s' --mode %s --azimuth 50 --elevation -30 --size 96 "
                 "-o '%s'", in, modes[m], a);
        render_ok(args);
        snprintf(args, sizeof args, "'%s' --mode %s --azimuth 50 --elevation -30 --size 96 "
                 "--renderer raycast -o '%s'", in, modes[m], b);
        render_ok(args);
        vw_image *ia = read_png(ctx, a), *ib = read_png(ctx, b);
        assert_int_equal(ia->channels, 1);
        vw_image_diff d;
        assert_int_equal(vw_image_compare(ctx, &d, ia, ib, 0), VW_OK);
        print_message("%s: shear-warp vs ray caster %.1f dB\n", modes[m], d.psnr);
        assert_true(d.psnr > 35);
        vw_image_free(ia);
        vw_image_free(ib);
    }
    tu_ctx_done(ctx);
}

/* --antialias N is the N x N larger picture reduced by N (pan scaled with
 * it), for a composite and for a projection. */
static void test_antialias_is_reduced_larger_render(void **state)
{
    (void)state;
    const char *kinds[2] = { "--preset density-iso", "--mode average --colormap magma" };
    char in[512], aa[512], big[512], args[2400];
    keep(in, tu_data("1C3W_10.mrc"));
    keep(aa, tu_tmp("aa.png"));
    keep(big, tu_tmp("big.png"));
    vw_ctx *ctx = tu_ctx_new();
    for (int k = 0; k < 2; k++) {
        snprintf(args, sizeof args, "'%s' %s --azimuth 20 --pan 3,-2 --size 40x30 "
                 "--antialias 3 -o '%s'", in, kinds[k], aa);
        render_ok(args);
        snprintf(args, sizeof args, "'%s' %s --azimuth 20 --pan 9,-6 --size 120x90 -o '%s'",
                 in, kinds[k], big);
        render_ok(args);
        vw_image *ia = read_png(ctx, aa), *ib = read_png(ctx, big), *red = NULL;
        assert_int_equal(vw_image_new(ctx, &red, 40, 30, ib->channels, 8), VW_OK);
        assert_int_equal(vw_image_reduce(ctx, red, ib, 3), VW_OK);
        vw_image_diff d;
        assert_int_equal(vw_image_compare(ctx, &d, ia, red, 0), VW_OK);
        assert_int_equal(d.differing, 0);
        vw_image_free(ia);
        vw_image_free(ib);
        vw_image_free(red);
    }
    tu_ctx_done(ctx);
}

/* A colormap file: the text table and ParaView's JSON. */
static void test_colormap_files(void **state)
{
    (void)state;
    char in[512], out[512], txt[512], js[512], args[2400];
    keep(in, tu_data("1C3W_10.mrc"));
    keep(out, tu_tmp("cm.png"));
    keep(txt, tu_tmp("red.txt"));
    keep(js, tu_tmp("blue.json"));
    tu_write(txt, "0 0 0 0\n1 1 0 0\n", 16);
    const char *j = "[{\"Name\": \"blue\", \"RGBPoints\": [0, 0, 0, 0, 1, 0, 0, 1]}]";
    tu_write(js, j, strlen(j));
    vw_ctx *ctx = tu_ctx_new();
    for (int f = 0; f < 2; f++) {
        snprintf(args, sizeof args, "'%s' --mode mip --colormap '%s' --size 48 -o '%s'", in,
                 f ? js : txt, out);
        render_ok(args);
        vw_image *img = read_png(ctx, out);
        assert_int_equal(img->channels, 3);
        int lit = 0;
        const uint8_t *p = img->data;
        for (int i = 0; i < 48 * 48; i++) {
            /* only the map's channel is ever lit */
            assert_int_equal(p[3 * i + (f ? 0 : 2)], 0);
            assert_int_equal(p[3 * i + 1], 0);
            lit += p[3 * i + (f ? 2 : 0)] > 200;
        }
        assert_true(lit > 10);
        vw_image_free(img);
    }
    tu_ctx_done(ctx);
}

static void test_errors(void **state)
{
    (void)state;
    char in[512], out[512], cache[512], bad[512], args[2400];
    keep(in, tu_data("1C3W_10.mrc"));
    keep(out, tu_tmp("e.png"));
    keep(cache, tu_tmp("c.vwc"));
    keep(bad, tu_tmp("bad.txt"));
    snprintf(args, sizeof args, "'%s' --mode max -o '%s'", in, out);
    expect(2, args, "--mode 'max': expected composite, mip, minip or average");
    snprintf(args, sizeof args, "'%s' --mode mip --colormap jet -o '%s'", in, out);
    expect(2, args, "colormap 'jet': not a named map (gray, hot, viridis");
    snprintf(args, sizeof args, "'%s' --mode mip --colormap '%s' -o '%s'", in,
             tu_tmp("none.txt"), out);
    expect(1, args, "none.txt");
    tu_write(bad, "0 0 0 0\n1 2 0 0\n", 16);
    snprintf(args, sizeof args, "'%s' --mode mip --colormap '%s' -o '%s'", in, bad, out);
    expect(1, args, "bad.txt line 2: component 2 is outside 0..1");
    snprintf(args, sizeof args, "'%s' --colormap hot -o '%s'", in, out);
    expect(2, args, "--colormap applies to --mode mip, minip or average");
    snprintf(args, sizeof args, "'%s' --mode minip --iso 1s:1:1 -o '%s'", in, out);
    expect(2, args, "--iso does not apply to --mode minip");
    snprintf(args, sizeof args, "'%s' --mode mip --antialias 9 -o '%s'", in, out);
    expect(2, args, "--antialias '9': expected a whole number 1..8");
    /* the projection's planes count against --max-memory */
    snprintf(args, sizeof args, "'%s' --mode mip --size 2000 --max-memory 8M -o '%s'", in, out);
    expect(1, args, "exceeds the memory limit");
    char *err = NULL;
    assert_int_equal(tu_run(NULL, &err, "prep '%s' -o '%s'", in, cache), 0);
    free(err);
    snprintf(args, sizeof args, "'%s' --mode average -o '%s'", cache, out);
    expect(2, args, "is a classified-volume cache: --mode average needs the data values");
    /* nothing was written by a failed render */
    assert_int_not_equal(access(out, F_OK), 0);
}

/* The window options are the projection's window: a window above every
 * value gives a black MIP. */
static void test_window_applies(void **state)
{
    (void)state;
    char in[512], out[512], args[2400];
    keep(in, tu_data("1C3W_10.mrc"));
    keep(out, tu_tmp("w.png"));
    snprintf(args, sizeof args, "'%s' --mode mip --window 100,200 --size 32 -o '%s'", in, out);
    render_ok(args);
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img = read_png(ctx, out);
    const uint8_t *p = img->data;
    for (int i = 0; i < 32 * 32; i++)
        assert_int_equal(p[i], 0);
    vw_image_free(img);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mip_equals_library),
        cmocka_unit_test(test_modes_both_renderers),
        cmocka_unit_test(test_antialias_is_reduced_larger_render),
        cmocka_unit_test(test_colormap_files),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_window_applies),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
