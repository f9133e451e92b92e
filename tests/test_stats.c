/* test_stats.c - statistics and percentiles, histogram and sort paths. */
#include "testutil.h"

#include "pipeline.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>

static void check_ramp(vw_type type)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    size_t dim[3] = { 10, 5, 2 };
    assert_int_equal(vw_volume_new(ctx, &v, dim, type), VW_OK);
    for (int n = 0; n < 100; n++) {
        /* values 99, 98, ..., 0 in memory: order must not matter */
        double x = 99 - n;
        switch (type) {
        case VW_U8: ((uint8_t *)v->data)[n] = (uint8_t)x; break;
        case VW_I16: ((int16_t *)v->data)[n] = (int16_t)(x - 50); break;
        case VW_F32: ((float *)v->data)[n] = (float)x; break;
        default: fail();
        }
    }
    double off = type == VW_I16 ? -50 : 0;
    vw_stats st;
    assert_int_equal(vw_volume_stats(ctx, v, &st), VW_OK);
    assert_true(fabs(st.min - off) < 1e-12 && fabs(st.max - (99 + off)) < 1e-12);
    assert_true(fabs(st.mean - (49.5 + off)) < 1e-12);
    /* population standard deviation of 0..99 */
    assert_true(fabs(st.stddev - sqrt((100.0 * 100.0 - 1) / 12.0)) < 1e-9);
    double p[4] = { 0, 1, 50, 100 }, q[4];
    assert_int_equal(vw_volume_percentiles(ctx, v, p, 4, q), VW_OK);
    assert_true(fabs(q[0] - off) < 1e-12);
    assert_true(fabs(q[1] - (0.99 + off)) < 1e-9);
    assert_true(fabs(q[2] - (49.5 + off)) < 1e-9);
    assert_true(fabs(q[3] - (99 + off)) < 1e-12);
    double bad = 101;
    assert_int_equal(vw_volume_percentiles(ctx, v, &bad, 1, q), VW_ERR_ARG);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* The one statistics entry (vw__stats_box) over a box of an integer
 * volume gives what vw_volume_stats and vw_volume_percentiles give for the
 * cropped copy, and its range-only pass of f32 data the min and max of
 * the full pass. */
static void test_stats_box(void **s)
{
    (void)s;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v, *c;
    size_t dim[3] = { 13, 11, 9 }, lo[3] = { 2, 3, 1 }, hi[3] = { 12, 7, 8 }, box[3];
    for (int a = 0; a < 3; a++)
        box[a] = hi[a] - lo[a];
    double pct[2] = { 3, 97.5 }, q[2], qc[2];
    vw_stats st, sc;
    for (int t = 0; t < 4; t++) {
        vw_type type = t == 0 ? VW_U8 : t == 1 ? VW_I8 : t == 2 ? VW_U16 : VW_I16;
        assert_int_equal(vw_volume_new(ctx, &v, dim, type), VW_OK);
        for (size_t n = 0; n < 13 * 11 * 9; n++) {
            unsigned x = (unsigned)(n * 2654435761u >> 7);
            switch (type) {
            case VW_U8: ((uint8_t *)v->data)[n] = (uint8_t)x; break;
            case VW_I8: ((int8_t *)v->data)[n] = (int8_t)(uint8_t)x; break;
            case VW_U16: ((uint16_t *)v->data)[n] = (uint16_t)x; break;
            default: ((int16_t *)v->data)[n] = (int16_t)(uint16_t)x; break;
            }
        }
        assert_int_equal(vw__stats_box(ctx, v, lo, box, 1, pct, &st, q), VW_OK);
        assert_int_equal(vw_volume_crop(ctx, &c, v, lo, hi), VW_OK);
        assert_int_equal(vw_volume_stats(ctx, c, &sc), VW_OK);
        assert_int_equal(vw_volume_percentiles(ctx, c, pct, 2, qc), VW_OK);
        assert_int_equal(st.count, box[0] * box[1] * box[2]);
        assert_int_equal(st.finite, sc.finite);
        assert_true(st.min == sc.min && st.max == sc.max && st.mean == sc.mean &&
                    st.stddev == sc.stddev);
        assert_true(q[0] == qc[0] && q[1] == qc[1]);
        assert_true((st.min < 0) == (type == VW_I8 || type == VW_I16));
        vw_volume_free(c);
        vw_volume_free(v);
    }
    const size_t zero[3] = { 0, 0, 0 };
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_F32), VW_OK);
    for (size_t n = 0; n < 13 * 11 * 9; n++)
        ((float *)v->data)[n] = n % 17 == 5 ? NAN : (float)sin((double)n) * 40.0f;
    assert_int_equal(vw__stats_box(ctx, v, zero, dim, 0, pct, &st, q), VW_OK);
    assert_int_equal(vw_volume_stats(ctx, v, &sc), VW_OK);
    assert_int_equal(st.finite, sc.finite);
    assert_true(st.finite < st.count);
    assert_true(st.min == sc.min && st.max == sc.max && st.mean == 0 && st.stddev == 0);
    assert_true(sc.stddev > 0);
    assert_true(q[0] > sc.min && q[0] < q[1] && q[1] < sc.max);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_u8(void **s) { (void)s; check_ramp(VW_U8); }
static void test_i16(void **s) { (void)s; check_ramp(VW_I16); }
static void test_f32(void **s) { (void)s; check_ramp(VW_F32); }

/* A successful vw_volume_stats leaves an earlier error alone, also when
 * its optional block-sum buffer does not fit the memory limit (it then
 * sums one block at a time, to the same result). */
static void test_earlier_error_kept(void **s)
{
    (void)s;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v, *big = NULL;
    size_t dim[3] = { 80, 40, 40 }, huge[3] = { SIZE_MAX / 2, SIZE_MAX / 2, 8 };
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_U8), VW_OK);
    for (size_t n = 0; n < 80 * 40 * 40; n++)
        ((uint8_t *)v->data)[n] = (uint8_t)(n * 7);
    vw_stats full, tight;
    assert_int_equal(vw_volume_stats(ctx, v, &full), VW_OK);
    assert_int_not_equal(vw_volume_new(ctx, &big, huge, VW_U8), VW_OK);
    int status = vw_ctx_status(ctx);
    char msg[1024];
    snprintf(msg, sizeof msg, "%s", vw_ctx_error(ctx));
    assert_int_not_equal(status, VW_OK);
    vw_ctx_set_max_memory(ctx, vw_ctx_memory_in_use(ctx) + 16);
    assert_int_equal(vw_volume_stats(ctx, v, &tight), VW_OK);
    assert_int_equal(vw_ctx_status(ctx), status);
    assert_string_equal(vw_ctx_error(ctx), msg);
    assert_true(tight.mean == full.mean && tight.stddev == full.stddev);
    vw_ctx_set_max_memory(ctx, 0);
    vw_volume *small;
    size_t sd[3] = { 8, 8, 8 };
    assert_int_equal(vw_volume_new(ctx, &small, sd, VW_U8), VW_OK);
    assert_int_not_equal(vw_volume_new(ctx, &big, huge, VW_U8), VW_OK);
    assert_int_equal(vw_volume_stats(ctx, small, &tight), VW_OK);
    assert_int_equal(vw_ctx_status(ctx), status);
    vw_volume_free(small);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_nan_skipped(void **s)
{
    (void)s;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    size_t dim[3] = { 3, 1, 1 };
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_F32), VW_OK);
    float *f = v->data;
    f[0] = 1; f[1] = NAN; f[2] = 3;
    vw_stats st;
    assert_int_equal(vw_volume_stats(ctx, v, &st), VW_OK);
    assert_int_equal(st.finite, 2);
    assert_true(st.mean == 2.0);
    double p = 50, q;
    assert_int_equal(vw_volume_percentiles(ctx, v, &p, 1, &q), VW_OK);
    assert_true(q == 2.0);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_u8), cmocka_unit_test(test_i16),
        cmocka_unit_test(test_f32), cmocka_unit_test(test_nan_skipped),
        cmocka_unit_test(test_earlier_error_kept),
        cmocka_unit_test(test_stats_box),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
