/* test_gradient.c - the central-difference gradient: exact for a linear
 * function (interior and, by the one-sided border rule, borders) and
 * aware of the voxel spacing. */
#include "testutil.h"

#include <math.h>

/* f = a i + b j + c k (index units) with the given spacing. */
static vw_volume *linear(vw_ctx *ctx, double a, double b, double c, const double sp[3])
{
    vw_volume *v;
    size_t dim[3] = { 6, 5, 4 };
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_F32), VW_OK);
    for (int x = 0; x < 3; x++)
        v->spacing[x] = sp[x];
    float *d = v->data;
    for (size_t k = 0; k < 4; k++)
        for (size_t j = 0; j < 5; j++)
            for (size_t i = 0; i < 6; i++)
                d[(k * 5 + j) * 6 + i] = (float)(a * i + b * j + c * k);
    return v;
}

static void test_linear_exact_everywhere(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    double sp[3] = { 1, 1, 1 };
    vw_volume *v = linear(ctx, 0.5, -0.25, 2, sp);
    for (size_t k = 0; k < 4; k++)
        for (size_t j = 0; j < 5; j++)
            for (size_t i = 0; i < 6; i++) {
                double g[3];
                vw_gradient_at(v, i, j, k, g);
                assert_true(fabs(g[0] - 0.5) < 1e-6);
                assert_true(fabs(g[1] + 0.25) < 1e-6);
                assert_true(fabs(g[2] - 2) < 1e-6);
            }
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_spacing_divides_the_derivative(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    /* the same samples with spacing 2 along z: half the z-derivative */
    double sp[3] = { 0.5, 1, 2 };
    vw_volume *v = linear(ctx, 1, 1, 1, sp);
    double g[3];
    vw_gradient_at(v, 2, 2, 1, g);
    assert_true(fabs(g[0] - 2.0) < 1e-6);
    assert_true(fabs(g[1] - 1.0) < 1e-6);
    assert_true(fabs(g[2] - 0.5) < 1e-6);
    vw_gradient_at(v, 0, 4, 3, g); /* a corner: one-sided differences */
    assert_true(fabs(g[0] - 2.0) < 1e-6 && fabs(g[2] - 0.5) < 1e-6);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_central_difference_of_a_quadratic(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    size_t dim[3] = { 7, 1, 1 };
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_F32), VW_OK);
    float *d = v->data;
    for (int i = 0; i < 7; i++)
        d[i] = (float)(i * i);
    double g[3];
    vw_gradient_at(v, 3, 0, 0, g);   /* (16 - 4) / 2 */
    assert_true(fabs(g[0] - 6) < 1e-6);
    assert_true(g[1] == 0 && g[2] == 0); /* axes of one voxel */
    vw_gradient_at(v, 6, 0, 0, g);   /* one-sided: 36 - 25 */
    assert_true(fabs(g[0] - 11) < 1e-6);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_linear_exact_everywhere),
        cmocka_unit_test(test_spacing_divides_the_derivative),
        cmocka_unit_test(test_central_difference_of_a_quadratic),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
