/* test_prep.c - window, blur, B-spline resampling, crop and vw_prep. */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static vw_volume *f32_volume(vw_ctx *ctx, size_t nx, size_t ny, size_t nz)
{
    vw_volume *v;
    size_t dim[3] = { nx, ny, nz };
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_F32), VW_OK);
    return v;
}

static float at(const vw_volume *v, size_t i, size_t j, size_t k)
{
    return ((const float *)v->data)[(k * v->dim[1] + j) * v->dim[0] + i];
}

static void test_window_maps_and_clamps(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v, *w;
    size_t dim[3] = { 5, 1, 1 };
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_I16), VW_OK);
    int16_t hu[5] = { -2000, -1000, 500, 2000, 3000 };
    memcpy(v->data, hu, sizeof hu);
    assert_int_equal(vw_volume_window(ctx, &w, v, -1000, 2000), VW_OK);
    float want[5] = { 0, 0, 0.5f, 1, 1 };
    for (int i = 0; i < 5; i++)
        assert_true(fabsf(((float *)w->data)[i] - want[i]) < 1e-6f);
    vw_volume_free(w);
    assert_int_equal(vw_volume_window(ctx, &w, v, 5, 5), VW_ERR_ARG);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_default_window_is_percentiles(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v, *f1;
    size_t dim[3] = { 10, 10, 10 };
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_U16), VW_OK);
    for (int n = 0; n < 1000; n++)
        ((uint16_t *)v->data)[n] = (uint16_t)n;
    vw_prep_opts o;
    vw_prep_info info;
    vw_prep_opts_init(&o);
    assert_int_equal(vw_prep(ctx, &f1, &info, v, &o), VW_OK);
    /* ranks 0..999: the 0.1st percentile is 0.999, the 99.9th 998.001 */
    assert_true(fabs(info.lo - 0.999) < 1e-9 && fabs(info.hi - 998.001) < 1e-9);
    assert_true(fabs(info.mean - 499.5) < 1e-9);
    assert_true(((float *)f1->data)[0] == 0.0f && ((float *)f1->data)[999] == 1.0f);
    vw_volume_free(f1);
    /* a sigma window: mean +- 1 sd */
    o.window_mode = VW_WINDOW_SIGMA;
    o.window[0] = -1;
    o.window[1] = 1;
    assert_int_equal(vw_prep(ctx, &f1, &info, v, &o), VW_OK);
    assert_true(fabs(info.lo - (499.5 - info.stddev)) < 1e-9);
    assert_true(fabs(at(f1, 9, 9, 4) - (499 - info.lo) / (info.hi - info.lo)) < 1e-6);
    vw_volume_free(f1);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* Float data: percentiles from a fine histogram, within range / 65536 of
 * the exact (interpolated-rank) value. */
static void test_float_percentile_window(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = f32_volume(ctx, 10, 10, 10), *f1;
    for (int n = 0; n < 1000; n++)
        ((float *)v->data)[n] = (float)((n * 7919) % 1000) * 0.5f; /* 0 .. 499.5 shuffled */
    vw_prep_opts o;
    vw_prep_info info;
    vw_prep_opts_init(&o);
    o.window[0] = 10;
    o.window[1] = 75;
    assert_int_equal(vw_prep(ctx, &f1, &info, v, &o), VW_OK);
    double tol = 499.5 / 65536 / 2 + 1e-9;
    assert_true(fabs(info.lo - 0.5 * 99.9) <= tol);     /* rank 99.9 of 0..999 */
    assert_true(fabs(info.hi - 0.5 * 749.25) <= tol);
    vw_volume_free(f1);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_blur_keeps_the_mean(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = f32_volume(ctx, 17, 12, 9), *b;
    srand(7);
    double sum = 0, sumb = 0;
    size_t n = 17 * 12 * 9;
    for (size_t i = 0; i < n; i++) {
        ((float *)v->data)[i] = (float)rand() / (float)RAND_MAX;
        sum += ((float *)v->data)[i];
    }
    /* sigma 4 needs a kernel longer than the z axis (mirrored twice) */
    for (double sigma = 0.7; sigma < 5; sigma += 3.3) {
        assert_int_equal(vw_volume_blur(ctx, &b, v, sigma), VW_OK);
        sumb = 0;
        for (size_t i = 0; i < n; i++)
            sumb += ((float *)b->data)[i];
        assert_true(fabs(sumb - sum) / sum < 1e-5);
        vw_volume_free(b);
    }
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_blur_smooths_a_step(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = f32_volume(ctx, 16, 4, 4), *b;
    for (size_t n = 0; n < 16 * 16; n++)
        ((float *)v->data)[n] = (n % 16) >= 8 ? 1.0f : 0.0f;
    assert_int_equal(vw_volume_blur(ctx, &b, v, 1.0), VW_OK);
    /* symmetric about the step, constant where far from it, y/z unchanged */
    assert_true(fabsf(at(b, 7, 1, 2) + at(b, 8, 1, 2) - 1.0f) < 1e-6f);
    assert_true(at(b, 7, 1, 2) > 0.2f && at(b, 7, 1, 2) < 0.4f);
    assert_true(fabsf(at(b, 0, 3, 3)) < 1e-6f && fabsf(at(b, 15, 0, 0) - 1) < 1e-6f);
    vw_volume_free(b);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_bspline_keeps_constants_and_ramps(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = f32_volume(ctx, 5, 6, 9), *r;
    v->spacing[2] = 2.5;
    for (size_t k = 0; k < 9; k++)
        for (size_t j = 0; j < 6; j++)
            for (size_t i = 0; i < 5; i++)
                ((float *)v->data)[(k * 6 + j) * 5 + i] = (float)(0.1 + 0.02 * k + 0.05 * i);
    double f[3] = { 1.5, 1, 2.5 };
    assert_int_equal(vw_volume_resample(ctx, &r, v, f), VW_OK);
    /* x: floor(4 * 1.5) + 1 = 7; z: floor(8 * 2.5) + 1 = 21 */
    assert_int_equal(r->dim[0], 7);
    assert_int_equal(r->dim[1], 6);
    assert_int_equal(r->dim[2], 21);
    assert_true(fabs(r->spacing[2] - 1.0) < 1e-12 && fabs(r->spacing[0] - 1 / 1.5) < 1e-12);
    for (size_t k = 0; k < 21; k++)
        for (size_t i = 0; i < 7; i++) {
            double want = 0.1 + 0.02 * (k / 2.5) + 0.05 * (i / 1.5);
            if (fabs(at(r, i, 3, k) - want) > 1e-5)
                fail_msg("ramp at %zu,%zu: %g, want %g", i, k, at(r, i, 3, k), want);
        }
    vw_volume_free(r);
    for (size_t n = 0; n < 5 * 6 * 9; n++)
        ((float *)v->data)[n] = 0.375f;
    assert_int_equal(vw_volume_resample(ctx, &r, v, f), VW_OK);
    for (size_t n = 0; n < vw_volume_count(r); n++)
        assert_true(fabsf(((float *)r->data)[n] - 0.375f) < 1e-6f);
    vw_volume_free(r);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_crop_and_isotropic(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v, *f1;
    size_t dim[3] = { 8, 6, 4 };
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_U8), VW_OK);
    for (size_t n = 0; n < 8 * 6 * 4; n++)
        ((uint8_t *)v->data)[n] = (uint8_t)n;
    v->spacing[2] = 3;
    vw_prep_opts o;
    vw_prep_opts_init(&o);
    o.window_mode = VW_WINDOW_VALUE;
    o.window[0] = 0;
    o.window[1] = 255;
    o.crop = 1;
    size_t lo[3] = { 2, 1, 1 }, hi[3] = { 6, 5, 4 };
    memcpy(o.crop_lo, lo, sizeof lo);
    memcpy(o.crop_hi, hi, sizeof hi);
    assert_int_equal(vw_prep(ctx, &f1, NULL, v, &o), VW_OK);
    assert_int_equal(f1->dim[0], 4);
    assert_int_equal(f1->dim[2], 3);
    /* voxel (0,0,0) of the crop is (2,1,1) of the input: 2 + 8 + 48 = 58 */
    assert_true(fabsf(at(f1, 0, 0, 0) - 58 / 255.0f) < 1e-6f);
    vw_volume_free(f1);
    o.isotropic = 1;     /* z spacing 3 -> 1: 3 voxels become 7 */
    assert_int_equal(vw_prep(ctx, &f1, NULL, v, &o), VW_OK);
    assert_int_equal(f1->dim[2], 7);
    assert_true(fabs(f1->spacing[2] - 1.0) < 1e-12);
    vw_volume_free(f1);
    o.crop_hi[0] = 9;
    assert_int_equal(vw_prep(ctx, &f1, NULL, v, &o), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "crop"));
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* The statistics of integer data come from one histogram pass (per
 * worker, four partial counts for 8 bits): the same percentiles as
 * vw_volume_percentiles and the same mean and standard deviation as
 * vw_volume_stats, of the whole volume even when it is cropped (a crop
 * keeps every threshold), for each integer type and 1 or 3 threads. */
static void test_integer_statistics_by_histogram(void **state)
{
    (void)state;
    const vw_type types[] = { VW_U8, VW_I8, VW_U16, VW_I16 };
    for (int ti = 0; ti < 4; ti++)
        for (int threads = 1; threads <= 3; threads += 2) {
            vw_ctx *ctx = vw_ctx_new(NULL);
            vw_ctx_set_threads(ctx, threads);
            vw_volume *v, *c, *f1;
            size_t dim[3] = { 37, 11, 13 };
            assert_int_equal(vw_volume_new(ctx, &v, dim, types[ti]), VW_OK);
            unsigned seed = 7;
            for (size_t n = 0; n < 37 * 11 * 13; n++) {
                seed = seed * 1103515245u + 12345u;
                int x = (int)((seed >> 9) % 200) - (types[ti] == VW_I8 || types[ti] == VW_I16 ? 90 : 0);
                switch (types[ti]) {
                case VW_U8: ((uint8_t *)v->data)[n] = (uint8_t)x; break;
                case VW_I8: ((int8_t *)v->data)[n] = (int8_t)x; break;
                case VW_U16: ((uint16_t *)v->data)[n] = (uint16_t)(x * 300); break;
                default: ((int16_t *)v->data)[n] = (int16_t)(x * 100); break;
                }
            }
            vw_prep_opts o;
            vw_prep_opts_init(&o);
            o.window[0] = 3.7;
            o.window[1] = 91.2;
            o.crop = 1;
            size_t lo[3] = { 3, 1, 2 }, hi[3] = { 36, 10, 13 };
            memcpy(o.crop_lo, lo, sizeof lo);
            memcpy(o.crop_hi, hi, sizeof hi);
            vw_prep_info info;
            assert_int_equal(vw_prep(ctx, &f1, &info, v, &o), VW_OK);
            assert_int_equal(vw_volume_crop(ctx, &c, v, lo, hi), VW_OK);
            double q[2];
            vw_stats st;
            assert_int_equal(vw_volume_percentiles(ctx, v, o.window, 2, q), VW_OK);
            assert_int_equal(vw_volume_stats(ctx, v, &st), VW_OK);
            assert_int_equal(f1->dim[0], c->dim[0]);
            assert_true(info.lo == q[0] && info.hi == q[1]);
            assert_true(fabs(info.mean - st.mean) <= 1e-12 * fabs(st.mean));
            assert_true(fabs(info.stddev - st.stddev) <= 1e-9 * st.stddev);
            assert_true(st.stddev > 0 && q[1] > q[0]);
            vw_volume_free(f1);
            vw_volume_free(c);
            vw_volume_free(v);
            vw_ctx_free(ctx);
        }
}

/* The window of f32 data (SIMD where the target has it) is exactly
 * clamp((v - lo) / (hi - lo), 0, 1) computed in double, with NaN -> 0,
 * +-inf clamped, -0 -> 0, for a length that leaves a tail. */
static void test_float_window_exact(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v, *w;
    size_t dim[3] = { 23, 3, 2 }, n = 23 * 3 * 2;
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_F32), VW_OK);
    float *d = v->data;
    const float special[] = { NAN, INFINITY, -INFINITY, -0.0f, 0.0f, -3.0f, 1.0f, 5.0f,
                              1.0f + 1e-7f, 5.0f - 1e-6f, 1e30f, -1e30f };
    unsigned seed = 3;
    for (size_t i = 0; i < n; i++) {
        seed = seed * 1103515245u + 12345u;
        d[i] = i < sizeof special / sizeof *special ? special[i]
                                                    : (float)((seed >> 8) % 100000) / 12345.0f - 1;
    }
    const double lo = 1.0, hi = 5.0;
    assert_int_equal(vw_volume_window(ctx, &w, v, lo, hi), VW_OK);
    const float *o = w->data;
    for (size_t i = 0; i < n; i++) {
        double t = ((double)d[i] - lo) * (1.0 / (hi - lo));
        float want = !(t > 0) ? 0.0f : t >= 1 ? 1.0f : (float)t;
        assert_memory_equal(&o[i], &want, sizeof want);
    }
    vw_volume_free(w);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* Non-finite values are not counted by the float histogram (SIMD groups
 * with and without them): the window is the exact percentile of the
 * finite values within half a bin. */
static void test_float_percentile_window_skips_nonfinite(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = f32_volume(ctx, 10, 10, 10), *f1;
    float *d = v->data;
    for (int n = 0; n < 1000; n++)
        d[n] = n % 37 == 3 ? NAN : n % 41 == 7 ? INFINITY : (float)((n * 7919) % 1000) * 0.5f;
    vw_prep_opts o;
    vw_prep_info info;
    vw_prep_opts_init(&o);
    o.window[0] = 10;
    o.window[1] = 75;
    double q[2];
    assert_int_equal(vw_volume_percentiles(ctx, v, o.window, 2, q), VW_OK);
    assert_int_equal(vw_prep(ctx, &f1, &info, v, &o), VW_OK);
    double tol = 499.5 / 65536 / 2 + 1e-9;
    assert_true(fabs(info.lo - q[0]) <= tol);
    assert_true(fabs(info.hi - q[1]) <= tol);
    vw_volume_free(f1);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* The precompute's working memory does not grow with the thread count
 * on a small 16-bit volume (its window statistics once took a 65536-bin
 * histogram per worker: 512 KB more per thread), so whether it fits
 * --max-memory does not depend on --threads. */
static void check_peak_by_threads(vw_type type)
{
    size_t peak[2];
    for (int r = 0; r < 2; r++) {
        vw_ctx *ctx = vw_ctx_new(NULL);
        vw_ctx_set_threads(ctx, r ? 8 : 1);
        size_t dim[3] = { 32, 32, 32 };
        vw_volume *v;
        assert_int_equal(vw_volume_new(ctx, &v, dim, type), VW_OK);
        for (size_t i = 0; i < 32 * 32 * 32; i++) {
            if (type == VW_U16)
                ((uint16_t *)v->data)[i] = (uint16_t)(i * 37 % 4000);
            else
                ((float *)v->data)[i] = (float)(i * 37 % 4000);
        }
        size_t base = vw_ctx_memory_in_use(ctx);
        vw_params p;
        vw_params_init(&p);
        vw_classified *cv;
        assert_int_equal(vw_classify_volume(ctx, &cv, v, &p), VW_OK);
        peak[r] = vw_ctx_memory_peak(ctx) - base;
        vw_classified_free(cv);
        vw_volume_free(v);
        vw_ctx_free(ctx);
    }
    /* 7 more workers' slices and buffers: well under one histogram each */
    if (peak[1] > peak[0] + 7 * 64 * 1024)
        fail_msg("peak %zu bytes with 8 threads, %zu with 1", peak[1], peak[0]);
}
static void test_peak_memory_by_threads_u16(void **state) { (void)state; check_peak_by_threads(VW_U16); }
static void test_peak_memory_by_threads_f32(void **state) { (void)state; check_peak_by_threads(VW_F32); }

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_window_maps_and_clamps),
        cmocka_unit_test(test_default_window_is_percentiles),
        cmocka_unit_test(test_float_percentile_window),
        cmocka_unit_test(test_blur_keeps_the_mean),
        cmocka_unit_test(test_blur_smooths_a_step),
        cmocka_unit_test(test_bspline_keeps_constants_and_ramps),
        cmocka_unit_test(test_crop_and_isotropic),
        cmocka_unit_test(test_integer_statistics_by_histogram),
        cmocka_unit_test(test_float_window_exact),
        cmocka_unit_test(test_float_percentile_window_skips_nonfinite),
        cmocka_unit_test(test_peak_memory_by_threads_u16),
        cmocka_unit_test(test_peak_memory_by_threads_f32),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
