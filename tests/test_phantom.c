/* test_phantom.c - the analytic test volumes. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static float at(const vw_volume *v, size_t i, size_t j, size_t k)
{
    return ((const float *)v->data)[(k * v->dim[1] + j) * v->dim[0] + i];
}

static void test_sphere_inside_outside(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    assert_int_equal(vw_phantom(ctx, &v, "sphere", 33), VW_OK);
    assert_int_equal(v->type, VW_F32);
    assert_true(at(v, 16, 16, 16) == 1.0f);  /* center */
    assert_true(at(v, 0, 0, 0) == 0.0f);     /* corner */
    /* u = 0.625 at i = 26 (step 1/16): just outside radius 0.6, within the
     * one-voxel edge: 0.5 + (0.6 - 0.625) * 16 = 0.1 */
    assert_true(fabsf(at(v, 26, 16, 16) - 0.1f) < 1e-5f);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_ramp_is_linear_along_x(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    assert_int_equal(vw_phantom(ctx, &v, "ramp", 17), VW_OK);
    for (size_t i = 0; i < 17; i++)
        assert_true(fabsf(at(v, i, 3, 9) - (float)i / 16.0f) < 1e-6f);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_shells_values_increase_inward(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    assert_int_equal(vw_phantom(ctx, &v, "shells", 41), VW_OK);
    /* along +x from the center (u = (i - 20) / 20): r 0.1 -> 1, r 0.4 -> 2/3,
     * r 0.7 -> 1/3, r 0.9 -> 0 */
    assert_true(fabsf(at(v, 22, 20, 20) - 1.0f) < 1e-6f);
    assert_true(fabsf(at(v, 28, 20, 20) - 2.0f / 3) < 1e-6f);
    assert_true(fabsf(at(v, 34, 20, 20) - 1.0f / 3) < 1e-6f);
    assert_true(at(v, 38, 20, 20) == 0.0f);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_slab_and_marschner_lobb(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    assert_int_equal(vw_phantom(ctx, &v, "slab", 21), VW_OK);
    assert_true(at(v, 10, 0, 20) == 1.0f && at(v, 0, 10, 10) == 0.0f);
    vw_volume_free(v);
    assert_int_equal(vw_phantom(ctx, &v, "ml", 21), VW_OK);
    /* at the origin: (1 - sin 0 + 0.25 (1 + cos(12 pi cos 0))) / 2.5 = 1.5 / 2.5 */
    assert_true(fabsf(at(v, 10, 10, 10) - 0.6f) < 1e-6f);
    /* at (1, 1, 1): r = sqrt 2, rho = cos(12 pi cos(pi sqrt(2) / 2)) */
    double rho = cos(12 * M_PI * cos(M_PI * sqrt(2.0) / 2));
    double want = (1 - sin(M_PI / 2) + 0.25 * (1 + rho)) / 2.5;
    assert_true(fabs(at(v, 20, 20, 20) - want) < 1e-6);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_unknown_kind_lists_valid(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    assert_int_equal(vw_phantom(ctx, &v, "cube", 16), VW_ERR_ARG);
    assert_null(v);
    assert_non_null(strstr(vw_ctx_error(ctx), "sphere, shells"));
    assert_int_equal(vw_phantom(ctx, &v, "sphere", 1), VW_ERR_ARG);
    vw_ctx_free(ctx);
}

static void test_cli_phantom_writes_nrrd(void **state)
{
    (void)state;
    char *err;
    const char *out = tu_tmp("s.nrrd");
    char path[512];
    snprintf(path, sizeof path, "%s", out);
    assert_int_equal(tu_run(NULL, NULL, "phantom sphere --size 20 -o '%s'", path), 0);
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    assert_int_equal(vw_volume_read(ctx, &v, path, NULL), VW_OK);
    assert_int_equal(v->dim[0], 20);
    assert_true(at(v, 10, 10, 10) == 1.0f);
    vw_volume_free(v);
    vw_ctx_free(ctx);
    assert_int_equal(tu_run(NULL, &err, "phantom cube -o '%s'", path), 2);
    assert_non_null(strstr(err, "cube"));
    free(err);
    assert_int_equal(tu_run(NULL, &err, "phantom sphere --size 1 -o '%s'", path), 2);
    assert_non_null(strstr(err, "--size"));
    free(err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sphere_inside_outside),
        cmocka_unit_test(test_ramp_is_linear_along_x),
        cmocka_unit_test(test_shells_values_increase_inward),
        cmocka_unit_test(test_slab_and_marschner_lobb),
        cmocka_unit_test(test_unknown_kind_lists_valid),
        cmocka_unit_test(test_cli_phantom_writes_nrrd),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
