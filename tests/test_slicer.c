/* test_slicer.c - the streaming classifier (src/slicer.c, set up by the
 * precompute's entry, src/precompute.c): the same bytes as the two-stage
 * path of section 5.1 (vw_prep + vw_shaded_new + vw_shaded_classify) for
 * every input type, crop, blur, color mode and way of cutting the slice
 * range, and only a few slices of working memory. */
#include "testutil.h"

#include "precompute.h"

#include <math.h>
#include <string.h>

/* A Marschner-Lobb-like signal on a non-cubic grid with non-uniform
 * spacing, scaled to the type's range (so every type sees structure). */
static vw_volume *make_volume(vw_ctx *ctx, vw_type type, size_t nx, size_t ny, size_t nz)
{
    vw_volume *v;
    size_t dim[3] = { nx, ny, nz };
    assert_int_equal(vw_volume_new(ctx, &v, dim, type), VW_OK);
    v->spacing[0] = 1.0;
    v->spacing[1] = 1.5;
    v->spacing[2] = 0.75;
    for (size_t k = 0; k < nz; k++)
        for (size_t j = 0; j < ny; j++)
            for (size_t i = 0; i < nx; i++) {
                double x = 2.0 * i / (nx - 1) - 1, y = 2.0 * j / (ny - 1) - 1,
                       z = 2.0 * k / (nz - 1) - 1, r = sqrt(x * x + y * y);
                double f = (1 - sin(M_PI * z / 2) + 0.25 * (1 + cos(12 * M_PI * cos(M_PI * r / 2)))) /
                           2.5; /* 0..1 */
                size_t n = (k * ny + j) * nx + i;
                switch (type) {
                case VW_U8: ((uint8_t *)v->data)[n] = (uint8_t)(255 * f); break;
                case VW_I16: ((int16_t *)v->data)[n] = (int16_t)(3000 * f - 1000); break;
                case VW_U16: ((uint16_t *)v->data)[n] = (uint16_t)(60000 * f); break;
                case VW_F32: /* with a few non-finite values (windowed to 0) */
                    ((float *)v->data)[n] = n % 97 == 5 ? NAN : n % 89 == 3 ? INFINITY
                                            : n % 83 == 1 ? -INFINITY : (float)(4 * f - 1);
                    break;
                case VW_F64: ((double *)v->data)[n] = 100 * f; break;
                default: fail();
                }
            }
    return v;
}

static vw_classified *two_stage(vw_ctx *ctx, const vw_volume *v, const vw_params *p)
{
    vw_volume *f1;
    vw_prep_info info;
    vw_shaded *sh;
    vw_classified *cv = NULL;
    assert_int_equal(vw_prep(ctx, &f1, &info, v, &p->prep), VW_OK);
    assert_int_equal(vw_shaded_new(ctx, &sh, f1, &info, &p->shading, p->color), VW_OK);
    assert_int_equal(vw_shaded_classify(ctx, &cv, sh, &p->transfer, p->blur_opacity), VW_OK);
    vw_shaded_free(sh);
    vw_volume_free(f1);
    return cv;
}

/* The slicer's slices in the given pieces (cuts[] ascending, ending at 0
 * = the end) equal the two-stage result; and vw_classify_volume too. */
static void check_same(const vw_volume *v, const vw_params *p, int threads, const size_t *cuts)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_threads(ctx, threads);
    vw_classified *ref = two_stage(ctx, v, p);
    size_t vb = (size_t)ref->color + 1, slice = ref->dim[0] * ref->dim[1] * vb;
    size_t bytes = slice * ref->dim[2], visible = 0;
    for (size_t n = vb - 1; n < bytes; n += vb)
        visible += ref->data[n] > 0;
    assert_true(visible > 0 && visible < bytes / vb); /* a real test: some, not all */

    vw__precompute *s;
    assert_int_equal(vw__precompute_new(ctx, &s, v, p), VW_OK);
    size_t dim[3];
    double sp[3];
    int color;
    vw__precompute_info(s, dim, sp, &color, NULL);
    assert_memory_equal(dim, ref->dim, sizeof dim);
    assert_memory_equal(sp, ref->spacing, sizeof sp);
    assert_int_equal(color, ref->color);
    uint8_t *buf = test_malloc(bytes);
    memset(buf, 0xab, bytes);
    size_t k0 = 0;
    for (int c = 0; k0 < dim[2]; c++) {
        size_t k1 = cuts && cuts[c] && cuts[c] < dim[2] ? cuts[c] : dim[2];
        assert_int_equal(vw__precompute_slices(s, k0, k1, buf + k0 * slice, NULL), VW_OK);
        k0 = k1;
    }
    assert_memory_equal(buf, ref->data, bytes);
    vw__precompute_free(s);

    vw_classified *cv;
    assert_int_equal(vw_classify_volume(ctx, &cv, v, p), VW_OK);
    assert_memory_equal(cv->data, ref->data, bytes);
    vw_classified_free(cv);
    test_free(buf);
    vw_classified_free(ref);
    vw_ctx_free(ctx);
}

static void test_u8_default_auto_gradient_max(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = make_volume(ctx, VW_U8, 23, 19, 17);
    vw_params p;
    vw_params_init(&p); /* the default ramp needs the automatic gradient_max */
    static const size_t cuts[] = { 1, 2, 7, 16, 0 };
    check_same(v, &p, 1, NULL);
    check_same(v, &p, 2, cuts);
    check_same(v, &p, 3, NULL);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_i16_rgb_preset_depth_cue_per_channel(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = make_volume(ctx, VW_I16, 20, 22, 18);
    vw_params p;
    vw_params_init(&p);
    assert_int_equal(vw_preset_apply(ctx, &p, "ct-skin-bone"), VW_OK);
    check_same(v, &p, 2, NULL); /* value window, data units: no statistics read */
    p.prep.window_mode = VW_WINDOW_PERCENTILE;
    p.prep.window[0] = 1;
    p.prep.window[1] = 99;
    p.shading.depth_cue[1] = 1.5;
    p.shading.ambient[1] = 0.3; /* per-channel: three shading bytes */
    static const size_t cuts[] = { 5, 6, 0 };
    check_same(v, &p, 2, cuts);
    p.shading.ambient[1] = p.shading.ambient[0]; /* one byte for three channels */
    p.shading.two_sided = 0;
    check_same(v, &p, 1, cuts);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_u16_crop_sigma_window_isovalues(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = make_volume(ctx, VW_U16, 26, 21, 19);
    vw_params p;
    vw_params_init(&p);
    assert_int_equal(vw_preset_apply(ctx, &p, "density-shells"), VW_OK);
    p.prep.crop = 1;
    size_t lo[3] = { 2, 3, 1 }, hi[3] = { 24, 21, 15 };
    memcpy(p.prep.crop_lo, lo, sizeof lo);
    memcpy(p.prep.crop_hi, hi, sizeof hi);
    static const size_t cuts[] = { 3, 0 };
    check_same(v, &p, 2, cuts);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_float_types_crop_blur_resample(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *f = make_volume(ctx, VW_F32, 21, 18, 16), *d = make_volume(ctx, VW_F64, 17, 16, 20);
    vw_params p;
    vw_params_init(&p);
    check_same(f, &p, 2, NULL);   /* windowed while streaming */
    check_same(d, &p, 1, NULL);
    p.prep.crop = 1;              /* crop of f32: the prepared copy */
    size_t lo[3] = { 1, 0, 2 }, hi[3] = { 20, 18, 14 };
    memcpy(p.prep.crop_lo, lo, sizeof lo);
    memcpy(p.prep.crop_hi, hi, sizeof hi);
    check_same(f, &p, 2, NULL);
    p.prep.crop = 0;
    p.prep.blur = 0.8;            /* blur and resampling: the prepared copy */
    p.prep.supersample[2] = 1.5;
    static const size_t cuts[] = { 4, 9, 0 };
    check_same(d, &p, 2, cuts);
    vw_volume_free(f);
    vw_volume_free(d);
    vw_ctx_free(ctx);
}

static void test_opacity_blur_and_gradient_max_given(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = make_volume(ctx, VW_U8, 18, 20, 17);
    vw_params p;
    vw_params_init(&p);
    p.transfer.gradient_max = 0.05;
    check_same(v, &p, 2, NULL);
    p.prep.window_mode = VW_WINDOW_VALUE; /* the side-by-side benchmark's case */
    p.prep.window[0] = 0;
    p.prep.window[1] = 255;
    p.transfer.opacity_unit = VW_UNIT_DATA;
    p.transfer.opacity_x[0] = 60;
    p.transfer.opacity_x[1] = 120;
    check_same(v, &p, 1, NULL);
    p.blur_opacity = 1.2;
    static const size_t cuts[] = { 8, 0 };
    check_same(v, &p, 2, cuts);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* Working memory beyond the input: the tables and a few slices per
 * thread, far less than the f32 copy (4 bytes per voxel). */
static void test_working_memory_is_a_few_slices(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_threads(ctx, 2);
    vw_volume *v = make_volume(ctx, VW_U8, 32, 32, 256);
    vw_params p;
    vw_params_init(&p);
    size_t base = vw_ctx_memory_in_use(ctx), slice = 32 * 32;
    vw__precompute *s;
    assert_int_equal(vw__precompute_new(ctx, &s, v, &p), VW_OK);
    size_t used = vw_ctx_memory_in_use(ctx) - base;
    size_t bound = 65536 * sizeof(uint32_t) + 2 * 3 * slice * sizeof(float) + 32768;
    assert_true(used <= bound);
    assert_true(used < slice * 256 * sizeof(float) / 3);
    uint8_t *buf = test_malloc(2 * slice * 10);
    assert_int_equal(vw__precompute_slices(s, 100, 110, buf, NULL), VW_OK);
    assert_int_equal(vw_ctx_memory_in_use(ctx) - base, used); /* no allocation per call */
    test_free(buf);
    vw__precompute_free(s);
    assert_int_equal(vw_ctx_memory_in_use(ctx), base);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_bad_range_and_bad_crop(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = make_volume(ctx, VW_U8, 8, 8, 8);
    vw_params p;
    vw_params_init(&p);
    vw__precompute *s;
    uint8_t buf[8 * 8 * 2];
    assert_int_equal(vw__precompute_new(ctx, &s, v, &p), VW_OK);
    assert_int_equal(vw__precompute_slices(s, 7, 9, buf, NULL), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "slices 7..9"));
    assert_int_equal(vw__precompute_slices(s, 3, 2, buf, NULL), VW_ERR_ARG);
    vw__precompute_free(s);
    p.prep.crop = 1;
    p.prep.crop_hi[0] = p.prep.crop_hi[1] = 8;
    p.prep.crop_hi[2] = 9;
    assert_int_equal(vw__precompute_new(ctx, &s, v, &p), VW_ERR_ARG);
    assert_null(s);
    assert_non_null(strstr(vw_ctx_error(ctx), "axis z range 0:9"));
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_u8_default_auto_gradient_max),
        cmocka_unit_test(test_i16_rgb_preset_depth_cue_per_channel),
        cmocka_unit_test(test_u16_crop_sigma_window_isovalues),
        cmocka_unit_test(test_float_types_crop_blur_resample),
        cmocka_unit_test(test_opacity_blur_and_gradient_max_given),
        cmocka_unit_test(test_working_memory_is_a_few_slices),
        cmocka_unit_test(test_bad_range_and_bad_crop),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
