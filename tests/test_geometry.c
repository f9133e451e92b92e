/* test_geometry.c - extreme geometry through both renderers: the bounds
 * of voxwarp.h (spacing, spacing ratio, zoom, pan) are checked once, with
 * a message naming the cause, and everything inside them renders without
 * an overflowing conversion (the UBSan build traps float-cast-overflow and
 * signed overflow) and without a hang. */
#include "testutil.h"
#include "vw_test.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* An n x n x n gray classified volume: an opaque-ish ball. */
static vw_classified *ball(vw_ctx *ctx, size_t n, const double sp[3])
{
    vw_classified *cv = NULL;
    size_t dim[3] = { n, n, n };
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, 1), VW_OK);
    uint8_t *v = cv->data;
    double c = 0.5 * (double)(n - 1);
    for (size_t k = 0; k < n; k++)
        for (size_t j = 0; j < n; j++)
            for (size_t i = 0; i < n; i++, v += 2) {
                double d = hypot(hypot((double)i - c, (double)j - c), (double)k - c);
                v[0] = (uint8_t)(100 + 20 * (i % 5));
                v[1] = d <= c ? 160 : 0;
            }
    return cv;
}

/* An nx x ny x nz classified volume of one straight color c (gray or
 * RGB) and opacity a. */
static vw_classified *uniform(vw_ctx *ctx, size_t nx, size_t ny, size_t nz, const double sp[3],
                              int color, int c, int a)
{
    vw_classified *cv = NULL;
    size_t dim[3] = { nx, ny, nz };
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, color), VW_OK);
    uint8_t *v = cv->data;
    for (size_t n = 0; n < nx * ny * nz; n++) {
        for (int ch = 0; ch < color; ch++)
            *v++ = (uint8_t)(c + 10 * ch);
        *v++ = (uint8_t)a;
    }
    return cv;
}

/* Renders cv with view v by `kind` (opts may be NULL); returns the status
 * (the image, when wanted, into *img, else freed). */
static int render_opts(vw_ctx *ctx, vw_renderer_kind kind, const vw_renderer_opts *opts,
                       const vw_classified *cv, const vw_view *v, vw_image **img)
{
    vw_image *out = NULL;
    vw_renderer *r = NULL;
    assert_int_equal(vw_image_new(ctx, &out, v->width, v->height, cv->color, 8), VW_OK);
    assert_int_equal(vw_renderer_new(ctx, &r, kind, opts, cv), VW_OK);
    int st = vw_renderer_render(r, out, v);
    vw_renderer_free(r);
    if (img && st == VW_OK)
        *img = out;
    else
        vw_image_free(out);
    return st;
}

static int render(vw_ctx *ctx, vw_renderer_kind kind, const vw_classified *cv,
                  const vw_view *v, vw_image **img)
{
    return render_opts(ctx, kind, NULL, cv, v, img);
}

static const vw_renderer_kind kinds[2] = { VW_RENDERER_SHEARWARP, VW_RENDERER_RAYCAST };

/* Spacings out of bounds are refused where volumes are made, with the
 * axis, the value and the bound in the message. */
static void test_spacing_bounds(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *cv = NULL;
    size_t dim[3] = { 2, 2, 2 };
    const struct { double sp[3]; const char *msg; } bad[] = {
        { { 1e300, 1, 1 }, "classified volume: spacing 1e+300 along x: must be in 1e-100 .. "
                           "1e+100" },
        { { 1, 5e-324, 1 }, "spacing 4.94066e-324 along y: must be in" },
        { { 1, 1, INFINITY }, "spacing inf along z: must be in" },
        { { 1, NAN, 1 }, "spacing nan along y: must be in" },
        { { 1, 1e-30, 1 }, "spacing 1 along x is 1e+30 times the 1e-30 along y: at most 10000 "
                           "times" },
        { { 2e4, 1, 1.5 }, "spacing 20000 along x is 20000 times the 1 along y" },
    };
    for (size_t t = 0; t < sizeof bad / sizeof bad[0]; t++) {
        assert_int_equal(vw_classified_new(ctx, &cv, dim, bad[t].sp, 1), VW_ERR_ARG);
        assert_null(cv);
        if (!strstr(vw_ctx_error(ctx), bad[t].msg))
            fail_msg("'%s', want '%s'", vw_ctx_error(ctx), bad[t].msg);
    }
    const double ok[][3] = { { 1e4, 1, 1 }, { 1e-100, 1e-100, 1e-100 }, { 1e100, 1e100, 1e96 } };
    for (size_t t = 0; t < 3; t++) {
        assert_int_equal(vw_classified_new(ctx, &cv, dim, ok[t], 1), VW_OK);
        vw_classified_free(cv);
    }
    tu_ctx_done(ctx);
}

/* A volume whose spacing was set out of bounds after it was made reaches
 * the renderers' one check (vw_view_matrix): an error naming the cause,
 * at once (1e300 sent the ray caster into ~2^63 samples per ray, and
 * made the shear-warp's view "singular"). */
static void test_spacing_at_render(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double one[3] = { 1, 1, 1 };
    vw_classified *cv = ball(ctx, 6, one);
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = 16;
    const double bad[][3] = { { 1e300, 1, 1 }, { 5e-324, 1, 1 }, { 1, 1, 1e-30 } };
    for (int k = 0; k < 2; k++)
        for (int t = 0; t < 3; t++) {
            memcpy(cv->spacing, bad[t], sizeof cv->spacing);
            assert_int_equal(render(ctx, kinds[k], cv, &v, NULL), VW_ERR_ARG);
            const char *e = vw_ctx_error(ctx);
            if (!strstr(e, "the volume: spacing") || strstr(e, "singular"))
                fail_msg("kind %d, spacing %g %g %g: '%s'", k, bad[t][0], bad[t][1], bad[t][2], e);
        }
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

static void test_view_bounds(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double one[3] = { 1, 1, 1 };
    vw_classified *cv = ball(ctx, 6, one);
    const struct { double zoom, px, py; const char *msg; } bad[] = {
        { 1e300, 0, 0, "zoom 1e+300: must be in 0.0001 .. 10000" },
        { 1e-300, 0, 0, "zoom 1e-300: must be in" },
        { 1e15, 0, 0, "zoom 1e+15: must be in" },
        { 1e-15, 0, 0, "zoom 1e-15: must be in" },
        { 1, 1e15, 0, "pan 1e+15 pixels: must be within +-1e+09" },
        { 1, 0, -1.5e9, "pan -1.5e+09 pixels: must be within" },
    };
    for (int k = 0; k < 2; k++)
        for (size_t t = 0; t < sizeof bad / sizeof bad[0]; t++) {
            vw_view v;
            vw_view_init(&v);
            v.width = v.height = 16;
            v.zoom = bad[t].zoom;
            v.pan[0] = bad[t].px;
            v.pan[1] = bad[t].py;
            assert_int_equal(render(ctx, kinds[k], cv, &v, NULL), VW_ERR_ARG);
            if (!strstr(vw_ctx_error(ctx), bad[t].msg))
                fail_msg("'%s', want '%s'", vw_ctx_error(ctx), bad[t].msg);
        }
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* Every view at the bounds, of volumes at the bounds, renders: no
 * conversion or integer step overflows (the UBSan build traps them; a tiny
 * zoom of a needle once overflowed the warp's 32.32 positions), whatever
 * the renderer, filter or color. */
static void test_extreme_views_render(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const struct { size_t n[3]; double sp[3]; } vols[] = {
        { { 2, 2, 16 }, { 1, 1, 1e4 } },     { { 5, 3, 2 }, { 1e4, 3, 1 } },
        { { 3, 3, 3 }, { 1e-30, 1e-30, 1e-30 } }, { { 3, 4, 3 }, { 3e38, 3e38, 3e38 } },
        { { 4, 3, 3 }, { 1e-100, 1e-100, 1e-100 } }, { { 3, 3, 4 }, { 1e100, 1e100, 1e100 } },
    };
    const struct { int w, h; double zoom, px, py, az, el, roll; } views[] = {
        { 2, 1, 1e-4, 0, 0, 0, 0, 0 },        { 7, 1, 1e-4, 0, 0, 30, 45, 0 },
        { 16, 16, 1e-4, 1e9, 1e9, 10, 20, 30 }, { 16, 9, 1e-4, -1e9, 3, 0, 90, 0 },
        { 16, 16, 1e4, 1e9, -1e9, 20, 30, 40 }, { 9, 16, 1e4, 0, 0, 33, 12, 5 },
        { 16, 16, 1e4, -1e9, 1e9, 0, 90, 0 },  { 1, 1, 1e-4, 0.5, -0.5, 45, 45, 45 },
    };
    for (size_t t = 0; t < sizeof vols / sizeof vols[0]; t++)
        for (int color = 1; color <= 3; color += 2) {
            vw_classified *cv = uniform(ctx, vols[t].n[0], vols[t].n[1], vols[t].n[2],
                                        vols[t].sp, color, 150, 200);
            for (size_t w = 0; w < sizeof views / sizeof views[0]; w++)
                for (int k = 0; k < 2; k++)
                    for (int filter = 0; filter < 2; filter++) {
                        vw_view v;
                        vw_view_init(&v);
                        v.width = views[w].w;
                        v.height = views[w].h;
                        v.zoom = views[w].zoom;
                        v.pan[0] = views[w].px;
                        v.pan[1] = views[w].py;
                        v.azimuth = views[w].az;
                        v.elevation = views[w].el;
                        v.roll = views[w].roll;
                        vw_renderer_opts o;
                        vw_renderer_opts_init(&o);
                        o.warp_filter = filter ? VW_WARP_BICUBIC : VW_WARP_BILINEAR;
                        if (render_opts(ctx, kinds[k], &o, cv, &v, NULL) != VW_OK)
                            fail_msg("volume %zu, view %zu, kind %d: %s", t, w, k,
                                     vw_ctx_error(ctx));
                    }
            vw_classified_free(cv);
        }
    tu_ctx_done(ctx);
}

/* A needle (spacing 1, 1, 1e4) seen end-on at zoom 1e-4 is a speck at the
 * image center, ~1e9 intermediate pixels per image pixel: the warp's
 * positions leave the fixed point's reach, and the pixel-by-pixel path
 * still finds the speck where the ray caster does, and the background
 * everywhere else. */
static void test_far_warp_speck(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double sp[3] = { 1, 1, 1e4 };
    for (int color = 1; color <= 3; color += 2) {
        vw_classified *cv = uniform(ctx, 3, 3, 16, sp, color, 200, 255);
        vw_view v;
        vw_view_init(&v);
        v.width = v.height = 3;
        v.zoom = 1e-4;
        v.elevation = 90;
        vw_renderer_opts o;
        vw_renderer_opts_init(&o);
        for (int c = 0; c < 3; c++)
            o.render.background[c] = 0.2;
        for (int filter = 0; filter < 2; filter++) {
            o.warp_filter = filter ? VW_WARP_BICUBIC : VW_WARP_BILINEAR;
            vw_image *img[2] = { NULL, NULL };
            for (int k = 0; k < 2; k++)
                assert_int_equal(render_opts(ctx, kinds[k], &o, cv, &v, &img[k]), VW_OK);
            for (int y = 0; y < 3; y++)
                for (int x = 0; x < 3; x++)
                    for (int c = 0; c < color; c++) {
                        int s = ((uint8_t *)img[0]->data)[y * img[0]->stride + x * color + c];
                        int r = ((uint8_t *)img[1]->data)[y * img[1]->stride + x * color + c];
                        int want = x == 1 && y == 1 ? 200 + 10 * c : 51;
                        if (abs(s - want) > 1 || abs(r - want) > 1)
                            fail_msg("color %d filter %d pixel (%d, %d) channel %d: shear-warp "
                                     "%d, ray caster %d, want %d", color, filter, x, y, c, s, r,
                                     want);
                    }
            vw_image_free(img[0]);
            vw_image_free(img[1]);
        }
        vw_classified_free(cv);
    }
    tu_ctx_done(ctx);
}

/* A volume too long for an intermediate image whose sides are ints (and
 * whose 32.32 positions fit int64) is refused by the factorization, not
 * overflowed; the factorization needs no voxels, so no memory is
 * involved. */
static void test_factor_too_wide(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t dims[][3] = { { (size_t)1 << 30, 2, 2 }, { 2, (size_t)1 << 29, 2 },
                               { 2, 3, (size_t)1 << 31 } };
    const double sp[3] = { 1, 1, 1 };
    for (int t = 0; t < 3; t++) {
        vw_view v;
        vw_view_init(&v);
        v.azimuth = 20;
        v.elevation = 30;
        double M[3][4];
        vw_factor f;
        assert_int_equal(vw_view_matrix(ctx, M, &v, dims[t], sp), VW_OK);
        assert_int_equal(vw_factor_view(ctx, &f, M, dims[t], sp), VW_ERR_LIMIT);
        assert_non_null(strstr(vw_ctx_error(ctx), "would be wider than 2.68435e+08 pixels"));
    }
    const size_t fine[3] = { 1000, 1000, 1000 };
    double M[3][4];
    vw_factor f;
    vw_view v;
    vw_view_init(&v);
    assert_int_equal(vw_view_matrix(ctx, M, &v, fine, sp), VW_OK);
    assert_int_equal(vw_factor_view(ctx, &f, M, fine, sp), VW_OK);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_spacing_bounds),
        cmocka_unit_test(test_spacing_at_render),
        cmocka_unit_test(test_view_bounds),
        cmocka_unit_test(test_extreme_views_render),
        cmocka_unit_test(test_far_warp_speck),
        cmocka_unit_test(test_factor_too_wide),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
