/* test_geometry.c - extreme geometry through both renderers: the bounds
 * of voxwarp.h (spacing, spacing ratio, zoom, pan) are checked once, with
 * a message naming the cause, and everything inside them renders without
 * an overflowing conversion (the UBSan build traps float-cast-overflow and
 * signed overflow) and without a hang. */
#include "testutil.h"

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

/* Renders cv with view v by `kind`; returns the status (the image, when
 * wanted, into *img, else freed). */
static int render(vw_ctx *ctx, vw_renderer_kind kind, const vw_classified *cv,
                  const vw_view *v, vw_image **img)
{
    vw_image *out = NULL;
    vw_renderer *r = NULL;
    assert_int_equal(vw_image_new(ctx, &out, v->width, v->height, 1, 8), VW_OK);
    assert_int_equal(vw_renderer_new(ctx, &r, kind, NULL, cv), VW_OK);
    int st = vw_renderer_render(r, out, v);
    vw_renderer_free(r);
    if (img && st == VW_OK)
        *img = out;
    else
        vw_image_free(out);
    return st;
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_spacing_bounds),
        cmocka_unit_test(test_spacing_at_render),
        cmocka_unit_test(test_view_bounds),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
