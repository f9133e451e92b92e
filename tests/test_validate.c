/* test_validate.c - the converged reference of scripts/validate.sh (the
 * ray caster at step 0.25 with 4 x 4 rays per pixel) is a reference: on an
 * oblique slab, whose continuous image has a closed form, the ray caster's
 * error is first order in the step, and at the reference's settings it is
 * within a level of 8 bits of the closed form for a slab two voxels thick
 * (cubic and anisotropic voxels). */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>

#define N 33 /* voxels per axis */

/* A gray slab across the volume: voxel layers k0..k1 along z of opacity
 * a8 / 255 and color 1, transparent elsewhere. */
static vw_classified *slab(vw_ctx *ctx, const double sp[3], int k0, int k1, int a8)
{
    vw_classified *cv = NULL;
    size_t dim[3] = { N, N, N };
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, 1), VW_OK);
    for (size_t k = 0; k < N; k++)
        for (size_t v = 0; v < N * N; v++) {
            uint8_t *p = cv->data + 2 * (k * N * N + v);
            int in = (int)k >= k0 && (int)k <= k1;
            p[0] = in ? 255 : 0;
            p[1] = in ? (uint8_t)a8 : 0;
        }
    return cv;
}

/* The image the ray caster converges to as step -> 0.  Per voxel the
 * opacity for a step s is a' = 1 - (1 - a)^s = s sigma + O(s^2), sigma =
 * -ln(1 - a) per L0, and a' is interpolated trilinearly: in the limit the
 * ray integrates sigma interpolated linearly along z, a plateau over the
 * k1 - k0 layer gaps with a ramp one layer wide on each side, so
 * integral = sigma (k1 - k0 + 1) h_z / L0 along z, divided by sin(elevation)
 * along the ray.  Color 1 over a black background: pixel = 1 - exp(-tau). */
static double closed_form(const double sp[3], int k0, int k1, int a8, double elevation)
{
    double l0 = fmin(sp[0], fmin(sp[1], sp[2]));
    double sigma = -log(1 - a8 / 255.0);
    double tau = sigma * (k1 - k0 + 1) * sp[2] / l0 / sin(elevation * M_PI / 180);
    return 1 - exp(-tau);
}

/* Mean absolute error, in 8-bit levels, over the central 24 x 24 pixels of
 * a 64 x 64 image (rays that cross the whole slab inside the volume). */
static double slab_error(vw_ctx *ctx, const vw_classified *cv, double step, int rays,
                         double elevation, double expect)
{
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = 64;
    v.zoom = 2; /* the central pixels' rays cross the slab far from the sides */
    v.azimuth = 20;
    v.elevation = elevation;
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.step = step;
    o.rays_per_pixel = rays;
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, 64, 64, 1, 8), VW_OK);
    if (vw_raycast(ctx, img, cv, &v, &o) != VW_OK)
        fail_msg("vw_raycast: %s", vw_ctx_error(ctx));
    double sum = 0;
    for (int y = 20; y < 44; y++)
        for (int x = 20; x < 44; x++)
            sum += fabs(((const uint8_t *)img->data)[(size_t)y * img->stride + x] -
                        255 * expect);
    vw_image_free(img);
    return sum / (24 * 24);
}

/* The ray caster's error against the closed form at steps 1, 1/2, 1/4,
 * 1/8 and at the reference's settings (step 0.25, 4 x 4 rays per pixel,
 * returned). */
static double converges(const double sp[3], int k0, int k1, int a8, double elevation)
{
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *cv = slab(ctx, sp, k0, k1, a8);
    double expect = closed_form(sp, k0, k1, a8, elevation);
    double e[4], step = 1;
    for (int n = 0; n < 4; n++, step /= 2) {
        e[n] = slab_error(ctx, cv, step, 1, elevation, expect);
        print_message("spacing %g,%g,%g layers %d..%d opacity %d/255 elevation %g: step %g "
                      "error %.3f levels\n", sp[0], sp[1], sp[2], k0, k1, a8, elevation, step,
                      e[n]);
    }
    /* the default step is visibly off (so the closed form can tell), and
     * the error is first order in the step (the linearization of the
     * opacity correction on the slab's edges), until the 8-bit rounding
     * (half a level) is all that is left */
    assert_true(e[0] > 2.0);
    for (int n = 1; n < 4; n++)
        assert_true(e[n] <= 0.6 * e[n - 1] + 0.5);
    assert_true(e[3] <= e[0] / 8 * 1.2 + 0.5);
    double r = slab_error(ctx, cv, 0.25, 4, elevation, expect);
    print_message("  reference (step 0.25, 4 x 4 rays): %.3f levels\n", r);
    assert_true(r <= e[0] / 4 * 1.2 + 0.5);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
    return r;
}

static void test_converges_cubic(void **state)
{
    (void)state;
    const double sp[3] = { 1, 1, 1 };
    /* two layers: the reference within a level of the truth */
    assert_true(converges(sp, 15, 16, 128, 50) < 1.0);
    /* one nearly opaque layer, the worst case of a thin isosurface: first
     * order still, 3.4 levels off at the reference's step */
    converges(sp, 16, 16, 160, 35);
}

/* Voxels twice as tall as wide: the slab is twice as thick physically, and
 * opacity is per L0 = 1 (the smallest spacing). */
static void test_converges_anisotropic(void **state)
{
    (void)state;
    const double sp[3] = { 1, 1, 2 };
    assert_true(converges(sp, 15, 16, 100, 55) < 1.0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_converges_cubic),
        cmocka_unit_test(test_converges_anisotropic),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
