/* test_stats.c - statistics and percentiles, histogram and sort paths. */
#include "testutil.h"

#include "pipeline.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>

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

/* An f64 volume of n voxels: value v[i % nv] at voxel i. */
static vw_volume *f64_volume(vw_ctx *ctx, size_t n, const double *v, size_t nv)
{
    vw_volume *vol;
    size_t dim[3] = { n, 1, 1 };
    assert_int_equal(vw_volume_new(ctx, &vol, dim, VW_F64), VW_OK);
    for (size_t i = 0; i < n; i++)
        ((double *)vol->data)[i] = v[i % nv];
    return vol;
}

/* The window statistics of the whole of vol (percentiles p), through the
 * histogram of non-integer data. */
static void window_of(vw_ctx *ctx, const vw_volume *vol, const double p[2], vw_stats *st,
                      double q[2])
{
    const size_t zero[3] = { 0, 0, 0 };
    assert_int_equal(vw__stats_box(ctx, vol, zero, vol->dim, 1, p, st, q), VW_OK);
}

/* A denormal range (all 0 and one 1e-310) is a valid tiny range: its
 * histogram scale NBINS / 1e-310 overflowed to inf and (x - min) * inf
 * gave NaN bins (a NaN cast to long), and the squares of the values
 * underflowed to a zero stddev. */
static void test_denormal_range(void **s)
{
    (void)s;
    vw_ctx *ctx = tu_ctx_new();
    const double v[8] = { 0, 0, 0, 0, 0, 0, 0, 1e-310 };
    vw_volume *vol = f64_volume(ctx, 8, v, 8);
    vw_stats st;
    assert_int_equal(vw_volume_stats(ctx, vol, &st), VW_OK);
    assert_true(st.min == 0 && st.max == 1e-310);
    assert_true(fabs(st.mean / 1.25e-311 - 1) < 1e-9);
    /* population stddev: sqrt(7) / 8 * 1e-310 */
    assert_true(fabs(st.stddev / (sqrt(7.0) / 8 * 1e-310) - 1) < 1e-6);
    const double p[2] = { 0.1, 99.9 };
    double q[2];
    window_of(ctx, vol, p, &st, q);
    /* each value known to half a bin: 1e-310 / (2 * 65536) */
    assert_true(q[0] >= 0 && q[0] < 1e-315);
    assert_true(q[1] > 0.9e-310 && q[1] <= 1e-310);
    vw_volume_free(vol);
    /* many voxels: the histogram, not the exact sort, decides */
    const double w[4] = { 0, 2e-310, 4e-310, 1e-310 };
    vol = f64_volume(ctx, 100000, w, 4);
    const double p2[2] = { 0, 50 };
    window_of(ctx, vol, p2, &st, q);
    assert_true(q[0] >= 0 && q[0] < 4e-310 / 65536);
    if (!(fabs(q[1] / 1.5e-310 - 1) < 1e-3))
        fail_msg("median %g, want 1.5e-310", q[1]);
    vw_volume_free(vol);
    tu_ctx_done(ctx);
}

/* A range that overflows (-1e308 .. 1e308: max - min is inf, and so are
 * the sums of squares) is binned and summed in a scaled domain: finite
 * statistics and percentiles, not inf or NaN. */
static void test_overflowing_range(void **s)
{
    (void)s;
    vw_ctx *ctx = tu_ctx_new();
    const double v[2] = { -1e308, 1e308 };
    vw_volume *vol = f64_volume(ctx, 8, v, 2);
    vw_stats st;
    assert_int_equal(vw_volume_stats(ctx, vol, &st), VW_OK);
    assert_true(st.mean == 0);
    assert_true(fabs(st.stddev / 1e308 - 1) < 1e-12);
    double p[3] = { 1, 50, 99 }, q[3];
    assert_int_equal(vw_volume_percentiles(ctx, vol, p, 3, q), VW_OK);
    assert_true(q[1] == 0); /* halfway between -1e308 and 1e308 */
    assert_true(fabs(q[0] / -1e308 - 1) < 1e-12 && fabs(q[2] / 1e308 - 1) < 1e-12);
    vw_volume_free(vol);
    /* the histogram path: a quarter each at -1e308, -5e307, 5e307, 1e308 */
    const double w[4] = { -1e308, -5e307, 5e307, 1e308 };
    vol = f64_volume(ctx, 100000, w, 4);
    const double pw[2] = { 10, 60 };
    window_of(ctx, vol, pw, &st, q);
    assert_true(isfinite(st.mean) && isfinite(st.stddev) && fabs(st.mean) < 1e295);
    if (!(fabs(q[0] / -1e308 - 1) < 1e-3 && fabs(q[1] / 5e307 - 1) < 1e-3))
        fail_msg("window %g..%g, want -1e308..5e307", q[0], q[1]);
    vw_volume_free(vol);
    tu_ctx_done(ctx);
}

/* A window of data with no finite value is one clear error (the prep
 * stage reported "window nan..nan is not finite" as a usage error). */
static void test_no_finite_window(void **s)
{
    (void)s;
    vw_ctx *ctx = tu_ctx_new();
    const double v[2] = { NAN, INFINITY };
    vw_volume *vol = f64_volume(ctx, 6, v, 2);
    const size_t zero[3] = { 0, 0, 0 };
    const double p[2] = { 1, 99 };
    vw_stats st;
    double q[2];
    assert_int_equal(vw__stats_box(ctx, vol, zero, vol->dim, 0, p, &st, q), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "no finite value for a window: the 6 voxels are "
                                              "all NaN or infinite"));
    vw_volume_free(vol);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_u8), cmocka_unit_test(test_i16),
        cmocka_unit_test(test_f32), cmocka_unit_test(test_nan_skipped),
        cmocka_unit_test(test_earlier_error_kept),
        cmocka_unit_test(test_stats_box),
        cmocka_unit_test(test_denormal_range),
        cmocka_unit_test(test_overflowing_range),
        cmocka_unit_test(test_no_finite_window),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
