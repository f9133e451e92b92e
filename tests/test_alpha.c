/* test_alpha.c - transparent backgrounds: both renderers' straight-alpha
 * output composited over a color equals the same view rendered over that
 * color (to within one level), gray and RGB, baked and camera lighting,
 * early termination, both warp filters; the projection modes through the
 * colormap; the alpha-weighted reduction; and the command line (PNG,
 * raw rgba streams, the outputs without alpha refused). */
#include "tu_cli.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vw_internal.h"
#include "vw_oiio.h"

static const double BGS[3][3] = { { 0, 0, 0 }, { 1, 1, 1 }, { 0.2, 0.6, 0.9 } };

/* A semi-transparent Marschner-Lobb volume: a soft isosurface of
 * opacity 0.5 and a colored one, so that most covered pixels have
 * partial opacity and RGB channels differ. */
static vw_classified *ml_cv(vw_ctx *ctx, int channels, int lighting)
{
    vw_volume *vol = NULL;
    vw_classified *cv = NULL;
    vw_params p;
    assert_int_equal(vw_phantom(ctx, &vol, "ml", 33), VW_OK);
    vw_params_init(&p);
    p.prep.window_mode = VW_WINDOW_VALUE;
    p.prep.window[0] = 0;
    p.prep.window[1] = 1;
    p.transfer.nopacity = p.transfer.ngradient = 0;
    p.transfer.niso = 2;
    p.transfer.iso[0] = (vw_iso){ 0.5, VW_UNIT_WINDOW, 0.5, 1.5, { 1.0, 0.6, 0.2 } };
    p.transfer.iso[1] = (vw_iso){ 0.8, VW_UNIT_WINDOW, 0.3, 1.0, { 0.2, 0.5, 1.0 } };
    p.channels = channels;
    p.lighting = lighting;
    assert_int_equal(vw_classify_volume(ctx, &cv, vol, &p), VW_OK);
    vw_volume_free(vol);
    return cv;
}

static vw_view view_at(int n, double az, double el)
{
    vw_view v = tu_view(n, az, el);
    v.zoom = 0.8;
    return v;
}

/* Straight-alpha pixel (color c, alpha a, 8 bits) over background b
 * (0..1), the usual "over": c a + (1 - a) b, in levels (not rounded). */
static double over(int c, int a, double b)
{
    return c * (a / 255.0) + (1 - a / 255.0) * b * 255.0;
}

/* The largest |round(rgba over bg) - opaque| over all pixels and
 * channels; *partial counts the pixels with 0 < alpha < 255. */
static size_t over1; /* composite_diff: samples more than one level off */
static int composite_diff(const vw_image *rgba, const vw_image *opaque, const double bg[3],
                          size_t *partial)
{
    int nc = opaque->channels, worst = 0;
    assert_int_equal(rgba->channels, nc + 1);
    double b[3] = { bg[0], bg[1], bg[2] };
    if (nc == 1)
        b[0] = (bg[0] + bg[1] + bg[2]) / 3.0;
    *partial = 0;
    for (int y = 0; y < rgba->height; y++)
        for (int x = 0; x < rgba->width; x++) {
            const uint8_t *p = (const uint8_t *)rgba->data + (size_t)y * rgba->stride +
                               (size_t)x * (size_t)(nc + 1);
            const uint8_t *q = (const uint8_t *)opaque->data + (size_t)y * opaque->stride +
                               (size_t)x * (size_t)nc;
            int a = p[nc];
            *partial += a > 0 && a < 255;
            for (int c = 0; c < nc && a == 0; c++)
                assert_int_equal(p[c], 0); /* alpha 0: color 0 (no C / A of a tiny A) */
            for (int c = 0; c < nc; c++) {
                int d = abs((int)floor(over(p[c], a, b[c]) + 0.5) - q[c]);
                worst = d > worst ? d : worst;
                over1 += d > 1;
            }
        }
    return worst;
}

static void render(vw_ctx *ctx, vw_renderer *r, vw_image *img, const vw_view *v)
{
    if (vw_renderer_render(r, img, v) != VW_OK)
        fail_msg("render: %s", vw_ctx_error(ctx));
}

/* One configuration: the alpha image against opaque renders over three
 * backgrounds. */
static void check_config(vw_ctx *ctx, const vw_classified *cv, vw_renderer_kind kind,
                         int filter, double early, const vw_view *v)
{
    vw_renderer_opts o;
    vw_renderer_opts_init(&o);
    o.warp_filter = (vw_warp_filter)filter;
    o.render.early_termination = early;
    o.render.alpha = 1;
    vw_renderer *r = NULL;
    assert_int_equal(vw_renderer_new(ctx, &r, kind, &o, cv), VW_OK);
    vw_image *ta = NULL, *op = NULL;
    assert_int_equal(vw_image_new(ctx, &ta, v->width, v->height, cv->color + 1, 8), VW_OK);
    assert_int_equal(vw_image_new(ctx, &op, v->width, v->height, cv->color, 8), VW_OK);
    render(ctx, r, ta, v);
    /* the wrong channel count is refused with alpha as without */
    assert_int_equal(vw_renderer_render(r, op, v), VW_ERR_ARG);
    vw_renderer_free(r);
    /* outside the volume: alpha 0 and color 0 */
    const uint8_t *corner = ta->data;
    for (int c = 0; c <= cv->color; c++)
        assert_int_equal(corner[c], 0);
    int worst = 0;
    size_t partial = 0;
    over1 = 0;
    for (int b = 0; b < 3; b++) {
        o.render.alpha = 0;
        memcpy(o.render.background, BGS[b], sizeof BGS[b]);
        assert_int_equal(vw_renderer_new(ctx, &r, kind, &o, cv), VW_OK);
        render(ctx, r, op, v);
        vw_renderer_free(r);
        int d = composite_diff(ta, op, BGS[b], &partial);
        worst = d > worst ? d : worst;
    }
    print_message("%s %s %s lighting, %s, early %.2f: worst %d level(s) (%zu samples > 1), "
                  "%zu partial pixels\n", kind == VW_RENDERER_RAYCAST ? "raycast" : "shear-warp",
                  cv->color == 3 ? "rgb" : "gray", cv->normal ? "camera" : "baked",
                  filter ? "bicubic" : "bilinear", early, worst, over1, partial);
    /* semi-transparent pixels are most of the picture: the case at issue */
    assert_true(partial > (size_t)(v->width * v->height) / 10);
    if (filter == VW_WARP_BICUBIC) {
        /* Catmull-Rom overshoots: an opacity above 1 darkens the opaque
         * picture by (A - 1) B, which no straight alpha can hold (it is
         * clamped to 1); a few levels at the sharpest edges only */
        assert_true(worst <= 8);
        assert_true(over1 * 100 < (size_t)(v->width * v->height));
    } else {
        assert_true(worst <= 1);
    }
    vw_image_free(ta);
    vw_image_free(op);
}

static void test_composite_equals_background(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_view v = view_at(64, 33, 21);
    for (int lighting = 0; lighting < 2; lighting++)
        for (int ch = 1; ch <= 3; ch += 2) {
            vw_classified *cv = ml_cv(ctx, ch, lighting);
            assert_true(!lighting == !cv->normal);
            check_config(ctx, cv, VW_RENDERER_SHEARWARP, VW_WARP_BILINEAR, 1.0, &v);
            check_config(ctx, cv, VW_RENDERER_RAYCAST, VW_WARP_BILINEAR, 1.0, &v);
            if (!lighting) {
                check_config(ctx, cv, VW_RENDERER_SHEARWARP, VW_WARP_BILINEAR, 0.9, &v);
                check_config(ctx, cv, VW_RENDERER_RAYCAST, VW_WARP_BILINEAR, 0.9, &v);
            }
            vw_classified_free(cv);
        }
    tu_ctx_done(ctx);
}

/* Bicubic and a magnified, far-off-center view (the warp's other paths). */
static void test_composite_bicubic_magnified(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *cv = ml_cv(ctx, 3, VW_LIGHTING_BAKED);
    vw_view v = view_at(72, 127, -34);
    v.zoom = 2.5;
    v.pan[0] = 9;
    check_config(ctx, cv, VW_RENDERER_SHEARWARP, VW_WARP_BICUBIC, 1.0, &v);
    check_config(ctx, cv, VW_RENDERER_SHEARWARP, VW_WARP_BILINEAR, 1.0, &v);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* A perspective view: the projective warp ends its pixels as the
 * orthographic one does, so the same compositing holds. */
static void test_composite_perspective(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_view v = view_at(64, 41, 17);
    v.fov = 45;
    for (int ch = 1; ch <= 3; ch += 2) {
        vw_classified *cv = ml_cv(ctx, ch, VW_LIGHTING_BAKED);
        check_config(ctx, cv, VW_RENDERER_SHEARWARP, VW_WARP_BILINEAR, 1.0, &v);
        check_config(ctx, cv, VW_RENDERER_RAYCAST, VW_WARP_BILINEAR, 1.0, &v);
        vw_classified_free(cv);
    }
    tu_ctx_done(ctx);
}

/* The projection modes: the colormap's alpha output against its opaque
 * output, from the shear-warp projector and the ray caster. */
static void test_projection_modes(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *f1 = NULL; /* f32 in 0..1: vw_prep's output already */
    assert_int_equal(vw_phantom(ctx, &f1, "ml", 33), VW_OK);
    vw_view v = view_at(60, 40, 25);
    size_t n = 60 * 60;
    float *value = calloc(n, sizeof *value), *cov = calloc(n, sizeof *cov);
    assert_non_null(value);
    assert_non_null(cov);
    const char *maps[2] = { "gray", "hot" };
    for (int mode = VW_PROJECT_MIP; mode <= VW_PROJECT_AVERAGE; mode++)
        for (int ray = 0; ray < 2; ray++) {
            if (ray) {
                assert_int_equal(vw_project_raycast(ctx, value, cov, f1, (vw_project_mode)mode,
                                                    &v, 1.0, 2, 0), VW_OK);
            } else {
                vw_projector *p = NULL;
                assert_int_equal(vw_projector_new(ctx, &p, f1, (vw_project_mode)mode), VW_OK);
                assert_int_equal(vw_projector_render(p, value, cov, &v, 0), VW_OK);
                vw_projector_free(p);
            }
            for (int m = 0; m < 2; m++) {
                vw_colormap *cm = NULL;
                assert_int_equal(vw_colormap_new(ctx, &cm, maps[m]), VW_OK);
                int nc = vw_colormap_channels(cm);
                vw_image *ta = NULL, *op = NULL;
                assert_int_equal(vw_image_new(ctx, &ta, 60, 60, nc + 1, 8), VW_OK);
                assert_int_equal(vw_image_new(ctx, &op, 60, 60, nc, 8), VW_OK);
                assert_int_equal(vw_colormap_apply(ctx, ta, cm, value, cov, NULL), VW_OK);
                int worst = 0;
                size_t partial = 0, covered = 0;
                for (int b = 0; b < 3; b++) {
                    assert_int_equal(vw_colormap_apply(ctx, op, cm, value, cov, BGS[b]), VW_OK);
                    int d = composite_diff(ta, op, BGS[b], &partial);
                    worst = d > worst ? d : worst;
                }
                for (size_t i = 0; i < n; i++)
                    covered += ((uint8_t *)ta->data)[i * (size_t)(nc + 1) + (size_t)nc] == 255;
                print_message("%s %s %s: worst %d, %zu partial, %zu opaque\n",
                              vw_project_mode_name((vw_project_mode)mode),
                              ray ? "raycast" : "shear-warp", maps[m], worst, partial, covered);
                assert_true(worst <= 1);
                /* the box's silhouette is partial (2 x 2 rays or the warp's
                 * coverage), its inside opaque, its outside transparent */
                assert_true(partial > 0 && covered > n / 4 && covered < n);
                vw_image_free(ta);
                vw_image_free(op);
                vw_colormap_free(cm);
            }
        }
    free(value);
    free(cov);
    vw_volume_free(f1);
    tu_ctx_done(ctx);
}

/* vw_image_reduce of straight alpha: colors weighted by alpha. */
static void test_reduce_alpha(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_image *in = NULL, *out = NULL;
    assert_int_equal(vw_image_new(ctx, &in, 2, 2, 4, 8), VW_OK);
    assert_int_equal(vw_image_new(ctx, &out, 1, 1, 4, 8), VW_OK);
    /* one opaque red pixel, one half-transparent blue, two transparent
     * (their color must not count) */
    const uint8_t px[16] = { 255, 0, 0, 255, 0, 0, 255, 128, 9, 99, 9, 0, 77, 77, 77, 0 };
    memcpy(in->data, px, sizeof px);
    assert_int_equal(vw_image_reduce(ctx, out, in, 2), VW_OK);
    const uint8_t *o = out->data;
    /* alpha (255 + 128) / 4 = 95.75; red 255 * 255 / 383, blue 255 * 128 / 383 */
    assert_int_equal(o[3], 96);
    assert_int_equal(o[0], 170);
    assert_int_equal(o[1], 0);
    assert_int_equal(o[2], 85);
    vw_image_free(out);
    /* gray + alpha: all transparent gives 0, 0 */
    vw_image_free(in);
    assert_int_equal(vw_image_new(ctx, &in, 2, 2, 2, 8), VW_OK);
    assert_int_equal(vw_image_new(ctx, &out, 1, 1, 2, 8), VW_OK);
    memset(in->data, 0, 8);
    ((uint8_t *)in->data)[0] = 200;
    assert_int_equal(vw_image_reduce(ctx, out, in, 2), VW_OK);
    assert_int_equal(((uint8_t *)out->data)[0], 0);
    assert_int_equal(((uint8_t *)out->data)[1], 0);
    vw_image_free(in);
    vw_image_free(out);
    tu_ctx_done(ctx);
}

/* Through OpenImageIO: TIFF keeps the alpha marked unassociated and EXR
 * stores it premultiplied; OpenImageIO reads both back premultiplied
 * (its default), so both must read back as color * alpha.  JPEG, which
 * cannot hold alpha, is refused. */
static void test_oiio_formats(void **state)
{
    (void)state;
    if (!vw_have_oiio())
        tu_skip("needs OpenImageIO (built with OIIO=0 or no plugin found)");
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, 4, 2, 4, 8), VW_OK);
    uint8_t *p = img->data;
    for (int i = 0; i < 8; i++) {
        p[4 * i] = (uint8_t)(200 - 20 * i);
        p[4 * i + 1] = (uint8_t)(30 * i);
        p[4 * i + 2] = 255;
        p[4 * i + 3] = (uint8_t)(i * 36); /* 0 (transparent) .. 252 */
    }
    const char *ext[2] = { "a.tif", "a.exr" };
    for (int f = 0; f < 2; f++) {
        const char *path = tu_tmp(ext[f]);
        if (vw_image_write(ctx, path, img, NULL) != VW_OK)
            fail_msg("%s: %s", path, vw_ctx_error(ctx));
        vw__slice s;
        assert_int_equal(vw__oiio_read(ctx, path, 0, &s), VW_OK);
        assert_int_equal(s.channels, 4);
        for (int i = 0; i < 8; i++)
            for (int c = 0; c < 4; c++) {
                double want = c == 3 ? p[4 * i + 3] : p[4 * i + c] * (p[4 * i + 3] / 255.0);
                double got = s.type == VW_F32 ? ((float *)s.data)[4 * i + c] * 255.0
                                              : ((uint8_t *)s.data)[4 * i + c];
                if (fabs(got - want) > 1)
                    fail_msg("%s: pixel %d channel %d: %g, expected %g", ext[f], i, c, got, want);
            }
        vw__slice_free(ctx, &s);
    }
    assert_int_equal(vw_image_write(ctx, tu_tmp("a.jpg"), img, NULL), VW_ERR_UNSUPPORTED);
    assert_non_null(strstr(vw_ctx_error(ctx), "no alpha channel"));
    vw_image_free(img);
    tu_ctx_done(ctx);
}

/* ---- the command line ---- */

static vw_image *read_png(vw_ctx *ctx, const char *path)
{
    vw_image *img = NULL;
    if (vw_png_read(ctx, &img, path) != VW_OK)
        fail_msg("reading %s: %s", path, vw_ctx_error(ctx));
    return img;
}

static void test_cli_render(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    char den[512]; /* tu_data's buffer is tu_tmp's */
    snprintf(den, sizeof den, "%s", tu_data("brainsmall.den"));
    const char *modes[4] = { "", "--mode mip", "--renderer raycast --lighting camera",
                             "--antialias 2" };
    for (int m = 0; m < 4; m++)
        for (int rgb = 0; rgb < 2; rgb++) {
            RUN_OK("render '%s' --preset mri-head --size 48 --azimuth 30 %s %s "
                   "--background transparent -o '%s'", den, modes[m],
                   rgb ? (m == 1 ? "--colormap hot" : "--color rgb") : "", T("ta.png"));
            RUN_OK("render '%s' --preset mri-head --size 48 --azimuth 30 %s %s "
                   "--background 1,0.5,0 -o '%s'", den, modes[m],
                   rgb ? (m == 1 ? "--colormap hot" : "--color rgb") : "", T("op.png"));
            vw_image *ta = read_png(ctx, T("ta.png")), *op = read_png(ctx, T("op.png"));
            assert_int_equal(ta->channels, rgb ? 4 : 2);
            size_t partial;
            static const double bg[3] = { 1, 0.5, 0 };
            int d = composite_diff(ta, op, bg, &partial);
            print_message("render %s %s: worst %d\n", modes[m], rgb ? "rgb" : "gray", d);
            assert_true(d <= 1);
            vw_image_free(ta);
            vw_image_free(op);
        }
    /* a format without alpha is refused, not flattened (OpenImageIO
     * writes JPEG, and says which formats hold alpha) */
    char args[1024];
    snprintf(args, sizeof args, "render '%s' --size 16 --background transparent -o '%s'", den,
             T("never.jpg"));
    if (vw_have_oiio())
        expect(1, "no alpha channel", args);
    expect(2, "--background 'transparentx'", "render x --background transparentx");
    tu_ctx_done(ctx);
}

static void test_cli_rotate(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    char den[512];
    snprintf(den, sizeof den, "%s", tu_data("brainsmall.den"));
    /* raw: rgba by default with the real alpha; frame 1 as PNG the same */
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "%s rotate '%s' --preset mri-head --size 40 --frames 3 "
             "--background transparent --raw -o - >'%s' </dev/null", tu_bin(), den, T("t.raw"));
    if (system(cmd) != 0)
        fail_msg("%s: failed", cmd);
    RUN_OK("rotate '%s' --preset mri-head --size 40 --frames 3 --background transparent "
           "-o '%s'", den, T("t_%d.png"));
    size_t n = 0;
    unsigned char *raw = tu_slurp(T("t.raw"), &n);
    if (n != 3 * 40 * 40 * 4)
        fail_msg("%s: %zu bytes", cmd, n);
    vw_image *f1 = read_png(ctx, T("t_1.png"));
    assert_int_equal(f1->channels, 2);
    size_t partial = 0, clear = 0;
    for (size_t i = 0; i < 40 * 40; i++) {
        const uint8_t *p = raw + 40 * 40 * 4 + i * 4, *q = (const uint8_t *)f1->data + i * 2;
        assert_int_equal(p[0], q[0]);
        assert_int_equal(p[1], q[0]);
        assert_int_equal(p[2], q[0]);
        assert_int_equal(p[3], q[1]);
        partial += p[3] > 0 && p[3] < 255;
        clear += p[3] == 0;
    }
    assert_true(partial > 0 && clear > 0);
    vw_image_free(f1);
    free(raw);
    expect(2, "--y4m has no alpha", "rotate x --background transparent --y4m -o -");
    char args[1024];
    snprintf(args, sizeof args, "rotate x --background transparent -o '%s'", T("never.gif"));
    if (vw_have_oiio()) /* else GIF is refused as needing OpenImageIO */
        expect(2, "GIF has no alpha", args);
    expect(2, "--pix-fmt rgb24 has no alpha",
           "rotate x --background transparent --raw --pix-fmt rgb24 -o -");
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_composite_equals_background),
        cmocka_unit_test(test_composite_bicubic_magnified),
        cmocka_unit_test(test_composite_perspective),
        cmocka_unit_test(test_projection_modes),
        cmocka_unit_test(test_reduce_alpha),
        cmocka_unit_test(test_oiio_formats),
        cmocka_unit_test(test_cli_render),
        cmocka_unit_test(test_cli_rotate),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
