/* test_crop_stats.c - a crop is a view of the data, not new data: the
 * window statistics (percentiles, mean and standard deviation) are those
 * of the whole volume, so thresholds in sigma or percentile units classify
 * every voxel inside the crop box as they do without the crop. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The Marschner-Lobb phantom as `type` (scaled to 0..200 for integers). */
static vw_volume *volume_of(vw_ctx *ctx, vw_type type)
{
    vw_volume *ml, *v;
    assert_int_equal(vw_phantom(ctx, &ml, "ml", 33), VW_OK);
    if (type == VW_F32)
        return ml;
    assert_int_equal(vw_volume_new(ctx, &v, ml->dim, type), VW_OK);
    for (size_t n = 0; n < vw_volume_count(ml); n++) {
        double x = 200 * vw_volume_get_index(ml, n);
        if (type == VW_U8)
            ((uint8_t *)v->data)[n] = (uint8_t)lround(x);
        else
            ((int16_t *)v->data)[n] = (int16_t)lround(x * 10 - 1000);
    }
    vw_volume_free(ml);
    return v;
}

/* Classifies `v` with p, whole and cropped to [lo, hi), and compares the
 * classified voxels inside the box away from its faces (where the crop's
 * one-sided gradient differs from the central difference of the whole). */
static void same_inside(vw_ctx *ctx, const vw_volume *v, vw_params *p, const size_t lo[3],
                        const size_t hi[3])
{
    vw_classified *whole = NULL, *part = NULL;
    p->prep.crop = 0;
    assert_int_equal(vw_classify_volume(ctx, &whole, v, p), VW_OK);
    p->prep.crop = 1;
    memcpy(p->prep.crop_lo, lo, 3 * sizeof *lo);
    memcpy(p->prep.crop_hi, hi, 3 * sizeof *hi);
    assert_int_equal(vw_classify_volume(ctx, &part, v, p), VW_OK);
    size_t bpv = (size_t)whole->channels + 1, opaque = 0;
    for (size_t k = 1; k + 1 < part->dim[2]; k++)
        for (size_t j = 1; j + 1 < part->dim[1]; j++)
            for (size_t i = 1; i + 1 < part->dim[0]; i++) {
                const uint8_t *a = part->data + ((k * part->dim[1] + j) * part->dim[0] + i) * bpv;
                const uint8_t *b = whole->data + (((k + lo[2]) * whole->dim[1] + j + lo[1]) *
                                                      whole->dim[0] + i + lo[0]) * bpv;
                if (memcmp(a, b, bpv))
                    fail_msg("%s voxel %zu,%zu,%zu of the crop: alpha %d cropped, %d whole",
                             vw_type_name(v->type), i, j, k, a[bpv - 1], b[bpv - 1]);
                opaque += a[bpv - 1] > 0;
            }
    assert_true(opaque > 20); /* the surface passes through the box */
    vw_classified_free(whole);
    vw_classified_free(part);
}

static void test_iso_in_sigma_units(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    /* a corner box, darker than the whole on average */
    const size_t lo[3] = { 2, 3, 1 }, hi[3] = { 17, 15, 20 };
    const vw_type types[] = { VW_U8, VW_I16, VW_F32 };
    for (int t = 0; t < 3; t++) {
        vw_volume *v = volume_of(ctx, types[t]);
        vw_params p;
        vw_params_init(&p);
        p.transfer.nopacity = 0;
        p.transfer.ngradient = 0;
        p.transfer.niso = 1;
        p.transfer.iso[0] = (vw_iso){ .value = 0, .unit = VW_UNIT_SIGMA, .alpha = 1, .r = 1,
                                      .color = { 1, 1, 1 } };
        same_inside(ctx, v, &p, lo, hi); /* percentile window, sigma iso */
        p.prep.window_mode = VW_WINDOW_SIGMA;
        p.prep.window[0] = -2;
        p.prep.window[1] = 2;
        p.transfer.iso[0].value = 0.5;
        same_inside(ctx, v, &p, lo, hi); /* sigma window */
        vw_volume_free(v);
    }
    tu_ctx_done(ctx);
}

/* vw_prep reports the statistics of the whole volume with or without a
 * crop, and windows the box with them. */
static void test_prep_info_ignores_crop(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *v = volume_of(ctx, VW_F32), *a, *b;
    vw_prep_opts o;
    vw_prep_opts_init(&o);
    vw_prep_info whole, part;
    assert_int_equal(vw_prep(ctx, &a, &whole, v, &o), VW_OK);
    o.crop = 1;
    const size_t lo[3] = { 0, 0, 0 }, hi[3] = { 10, 33, 33 };
    memcpy(o.crop_lo, lo, sizeof lo);
    memcpy(o.crop_hi, hi, sizeof hi);
    assert_int_equal(vw_prep(ctx, &b, &part, v, &o), VW_OK);
    assert_true(whole.lo == part.lo && whole.hi == part.hi && whole.mean == part.mean &&
                whole.stddev == part.stddev);
    for (size_t k = 0; k < 33; k++)
        for (size_t j = 0; j < 33; j++)
            for (size_t i = 0; i < 10; i++)
                assert_true(vw_volume_get(a, i, j, k) == vw_volume_get(b, i, j, k));
    vw_volume_free(a);
    vw_volume_free(b);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* The tool prints the thresholds it resolved, in data units: render
 * --json as "thresholds", --verbose on stderr (prep and render); a crop
 * leaves them as they are, and 0 sigma is the mean. */
static void test_cli_thresholds(void **state)
{
    (void)state;
    char vol[512], *whole = NULL, *part = NULL, *err = NULL, png[512];
    snprintf(vol, sizeof vol, "%s", tu_data("brainsmall.den")); /* tu_* share a buffer */
    snprintf(png, sizeof png, "%s", tu_tmp("t.png"));
    assert_int_equal(tu_run(&whole, NULL, "render '%s' --iso 0s:1:1 --tissue 2s:0.5 --size 16 "
                            "--json -o '%s'", vol, png), 0);
    assert_int_equal(tu_run(&part, &err, "render '%s' --iso 0s:1:1 --tissue 2s:0.5 --size 16 "
                            "--crop 0:50,:,5: --json --verbose -o '%s'", vol, png), 0);
    const char *a = strstr(whole, "\"thresholds\": {"), *b = strstr(part, "\"thresholds\": {");
    assert_non_null(a);
    assert_non_null(b);
    assert_string_equal(a, b);
    double mean, iso;
    const char *m = strstr(a, "\"mean\": "), *i = strstr(a, "\"iso\": [");
    assert_non_null(m);
    assert_non_null(i);
    mean = strtod(m + 8, NULL);
    iso = strtod(i + 8, NULL);
    assert_true(mean != 0 && fabs(iso - mean) <= 1e-12 * fabs(mean));
    assert_non_null(strstr(a, "\"tissue\": ["));
    assert_non_null(strstr(err, "voxwarp render: window "));
    assert_non_null(strstr(err, "voxwarp render: iso 1 at "));
    assert_non_null(strstr(err, "voxwarp render: tissue 1 at "));
    free(whole);
    free(part);
    free(err);
    err = NULL;
    assert_int_equal(tu_run(NULL, &err, "prep '%s' --preset density-shells --verbose -o '%s'",
                            vol, tu_tmp("t.vwc")), 0);
    assert_non_null(strstr(err, "voxwarp prep: iso 3 at "));
    free(err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_iso_in_sigma_units),
        cmocka_unit_test(test_prep_info_ignores_crop),
        cmocka_unit_test(test_cli_thresholds),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
