/* test_rle.c - the three run-length encodings decode to the dense volume. */
#include "testutil.h"

#include <stdlib.h>
#include <string.h>

#include "shearwarp.h"

/* A random classified volume: blocks of opacity noise, some runs longer
 * than 255 voxels (split runs), some all-transparent scanlines. */
static vw_classified *noise_volume(vw_ctx *ctx, const size_t dim[3], int color, unsigned seed)
{
    vw_classified *cv;
    double sp[3] = { 1, 1, 1 };
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, color), VW_OK);
    srand(seed);
    size_t n = dim[0] * dim[1] * dim[2];
    int vb = color + 1;
    int mode = 0;
    for (size_t v = 0; v < n; v++) {
        if (rand() % 40 == 0)
            mode = rand() % 3; /* 0: transparent stretch, 1: opaque, 2: noise */
        uint8_t *p = cv->data + v * vb;
        for (int c = 0; c < color; c++)
            p[c] = (uint8_t)rand();
        p[color] = mode == 0 ? (uint8_t)(rand() % 3) : mode == 1 ? 255 : (uint8_t)rand();
    }
    return cv;
}

static void check_roundtrip(const size_t dim[3], int color, double min_opacity, unsigned seed)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv = noise_volume(ctx, dim, color, seed), *dec;
    double sp[3] = { 1, 1, 1 };
    assert_int_equal(vw_classified_new(ctx, &dec, dim, sp, color), VW_OK);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, min_opacity), VW_OK);
    /* the expected decoding: transparent voxels all zero */
    int vb = color + 1;
    size_t n = dim[0] * dim[1] * dim[2], opaque = 0;
    for (size_t v = 0; v < n; v++) {
        uint8_t *p = cv->data + v * vb;
        if (p[color] / 255.0 <= min_opacity)
            memset(p, 0, (size_t)vb);
        else
            opaque++;
    }
    assert_int_equal(vw_rle_voxels(rle), opaque);
    for (int axis = 0; axis < 3; axis++) {
        memset(dec->data, 0x5a, n * vb);
        assert_int_equal(vw_rle_decode(rle, axis, dec), VW_OK);
        assert_memory_equal(dec->data, cv->data, n * vb);
        size_t lines = rle->axis[axis].nj * rle->axis[axis].nk;
        assert_int_equal(vw_rle_bytes(rle, axis),
                         rle->axis[axis].nruns + opaque * vb + 8 * (lines + 1));
    }
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_classified_free(dec);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

static void test_rle_gray_roundtrip(void **state)
{
    (void)state;
    size_t dim[3] = { 23, 17, 11 };
    check_roundtrip(dim, 1, 0.0, 1);
    check_roundtrip(dim, 1, 0.05, 2);
}

static void test_rle_rgb_roundtrip(void **state)
{
    (void)state;
    size_t dim[3] = { 13, 19, 29 };
    check_roundtrip(dim, 3, 0.0, 3);
    check_roundtrip(dim, 3, 0.3, 4);
}

/* Scanlines longer than 255 voxels along each axis in turn. */
static void test_rle_long_runs(void **state)
{
    (void)state;
    size_t a[3] = { 600, 3, 2 }, b[3] = { 2, 600, 3 }, c[3] = { 3, 2, 600 };
    check_roundtrip(a, 1, 0.0, 5);
    check_roundtrip(b, 3, 0.0, 6);
    check_roundtrip(c, 1, 0.01, 7);
}

/* An all-opaque volume costs the voxel bytes plus a few run bytes per
 * scanline; an empty one holds no voxels. */
static void test_rle_size(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 32, 32, 32 };
    double sp[3] = { 1, 1, 1 };
    vw_classified *cv;
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, 3), VW_OK);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    assert_int_equal(vw_rle_voxels(rle), 0);
    vw_rle_free(rle);
    for (size_t v = 0; v < 32 * 32 * 32; v++)
        cv->data[4 * v + 3] = 200;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    assert_int_equal(vw_rle_voxels(rle), 32 * 32 * 32);
    for (int axis = 0; axis < 3; axis++)
        assert_true(vw_rle_bytes(rle, axis) <= 5 * vw_rle_voxels(rle));
    vw_rle_free(rle);
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 1.5), VW_ERR_ARG);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rle_gray_roundtrip),
        cmocka_unit_test(test_rle_rgb_roundtrip),
        cmocka_unit_test(test_rle_long_runs),
        cmocka_unit_test(test_rle_size),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
