/* test_rle_classify.c - the low-memory precompute (vw_rle_classify) gives
 * the encodings of vw_rle_build over vw_classify_volume, byte for byte. */
#include "testutil.h"

#include <math.h>
#include <stdatomic.h>
#include <stdlib.h>
#include <string.h>

#include "shearwarp.h"

/* A smooth blob with noise on a volume of odd size, u16 or u8. */
static vw_volume *blob(vw_ctx *ctx, const size_t dim[3], vw_type type, unsigned seed)
{
    vw_volume *v;
    assert_int_equal(vw_volume_new(ctx, &v, dim, type), VW_OK);
    v->spacing[2] = 1.5;
    srand(seed);
    for (size_t k = 0; k < dim[2]; k++)
        for (size_t j = 0; j < dim[1]; j++)
            for (size_t i = 0; i < dim[0]; i++) {
                double x = (double)i / dim[0] - 0.5, y = (double)j / dim[1] - 0.45,
                       z = (double)k / dim[2] - 0.55;
                double f = exp(-8 * (x * x + y * y + z * z)) + 0.05 * (rand() % 100) / 100.0;
                size_t n = (k * dim[1] + j) * dim[0] + i;
                if (type == VW_U16)
                    ((uint16_t *)v->data)[n] = (uint16_t)(f * 4000);
                else
                    ((uint8_t *)v->data)[n] = (uint8_t)(f * 230);
            }
    return v;
}

static void assert_rle_equal(const vw_rle *a, const vw_rle *b)
{
    assert_int_equal(a->color, b->color);
    assert_int_equal(a->nvox, b->nvox);
    assert_int_equal(a->min_byte, b->min_byte);
    assert_memory_equal(a->dim, b->dim, sizeof a->dim);
    assert_memory_equal(a->spacing, b->spacing, sizeof a->spacing);
    for (int c = 0; c < 3; c++) {
        const vw__rle_axis *x = &a->axis[c], *y = &b->axis[c];
        size_t lines = x->nj * x->nk;
        assert_int_equal(x->ni, y->ni);
        assert_int_equal(lines, y->nj * y->nk);
        assert_int_equal(x->nruns, y->nruns);
        assert_memory_equal(x->run_off, y->run_off, (lines + 1) * sizeof *x->run_off);
        assert_memory_equal(x->vox_off, y->vox_off, (lines + 1) * sizeof *x->vox_off);
        if (x->nruns)
            assert_memory_equal(x->runs, y->runs, x->nruns);
        if (a->nvox)
            assert_memory_equal(x->vox, y->vox, a->nvox * (size_t)a->vbytes);
    }
}

static void check_same(vw_ctx *ctx, const vw_volume *vol, const vw_params *p, double min_op)
{
    vw_classified *cv;
    vw_rle *dense, *streamed;
    assert_int_equal(vw_classify_volume(ctx, &cv, vol, p), VW_OK);
    assert_int_equal(vw_rle_build(ctx, &dense, cv, min_op), VW_OK);
    assert_int_equal(vw_rle_classify(ctx, &streamed, vol, p, min_op), VW_OK);
    assert_true(vw_rle_voxels(streamed) > 0);
    assert_rle_equal(streamed, dense);
    size_t dim[3];
    double sp[3];
    int color;
    vw_rle_info(streamed, dim, sp, &color);
    assert_memory_equal(dim, cv->dim, sizeof dim);
    assert_memory_equal(sp, cv->spacing, sizeof sp);
    assert_int_equal(color, cv->color);
    vw_rle_free(streamed);
    vw_rle_free(dense);
    vw_classified_free(cv);
}

/* Gray and RGB, min opacity 0 and 0.05, odd sizes (more than one slab of
 * slices, rows across 64-voxel mask words), u8 and u16 data. */
static void test_rle_classify_equals_two_step(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    static const size_t dims[][3] = { { 37, 23, 19 }, { 70, 9, 31 }, { 5, 66, 3 } };
    for (size_t d = 0; d < 3; d++) {
        vw_volume *vol = blob(ctx, dims[d], d == 1 ? VW_U8 : VW_U16, (unsigned)d + 1);
        for (int color = 1; color <= 3; color += 2)
            for (int m = 0; m < 2; m++) {
                vw_params p;
                vw_params_init(&p);
                p.color = color;
                check_same(ctx, vol, &p, m ? 0.05 : 0.0);
            }
        vw_volume_free(vol);
    }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* Options that need whole volumes (blur, opacity blur, crop, resampling)
 * take the same path to the same bytes. */
static void test_rle_classify_with_options(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 30, 27, 25 };
    vw_volume *vol = blob(ctx, dim, VW_U16, 7);
    for (int o = 0; o < 4; o++) {
        vw_params p;
        vw_params_init(&p);
        if (o == 0)
            p.prep.blur = 1.0;
        if (o == 1)
            p.blur_opacity = 0.8;
        if (o == 2) {
            p.prep.crop = 1;
            size_t lo[3] = { 2, 3, 1 }, hi[3] = { 29, 20, 24 };
            memcpy(p.prep.crop_lo, lo, sizeof lo);
            memcpy(p.prep.crop_hi, hi, sizeof hi);
        }
        if (o == 3)
            p.prep.supersample[2] = 2;
        check_same(ctx, vol, &p, 0.05);
    }
    vw_volume_free(vol);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* Bad arguments are errors with a message; nothing is made. */
static void test_rle_classify_bad_arguments(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 8, 8, 8 };
    vw_volume *vol = blob(ctx, dim, VW_U8, 3);
    vw_params p;
    vw_params_init(&p);
    vw_rle *rle = (vw_rle *)vol;
    assert_int_equal(vw_rle_classify(ctx, &rle, vol, &p, 1.5), VW_ERR_ARG);
    assert_null(rle);
    assert_non_null(strstr(vw_ctx_error(ctx), "minimum opacity"));
    p.color = 2;
    assert_int_not_equal(vw_rle_classify(ctx, &rle, vol, &p, 0.1), VW_OK);
    assert_null(rle);
    vw_volume_free(vol);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* Interrupted before it starts: its own status, nothing left allocated
 * (the slab buffer of the streamed path once leaked). */
static void test_rle_classify_interrupted(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 16, 16, 24 };
    vw_volume *vol = blob(ctx, dim, VW_U8, 3);
    size_t base = vw_ctx_memory_in_use(ctx);
    vw_params p;
    vw_params_init(&p);
    vw_ctx_interrupt(ctx);
    vw_rle *rle = (vw_rle *)vol;
    assert_int_equal(vw_rle_classify(ctx, &rle, vol, &p, 0.05), VW_ERR_INTERRUPTED);
    assert_null(rle);
    assert_int_equal(vw_ctx_memory_in_use(ctx), base);
    vw_volume_free(vol);
    vw_ctx_free(ctx);
}

/* The memory limit: a limit below what the work needs fails cleanly with
 * a message, leaving nothing allocated. */
static void test_rle_classify_memory_limit(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 40, 40, 40 };
    vw_volume *vol = blob(ctx, dim, VW_U16, 5);
    size_t base = vw_ctx_memory_in_use(ctx);
    vw_params p;
    vw_params_init(&p);
    vw_rle *rle;
    int made = 0;
    for (size_t limit = base + 1024; limit < base + (8u << 20) && !made; limit += limit / 8) {
        vw_ctx_set_max_memory(ctx, limit);
        int st = vw_rle_classify(ctx, &rle, vol, &p, 0.05);
        if (st == VW_OK) {
            vw_rle_free(rle);
            made = 1;
            continue;
        }
        assert_int_equal(st, VW_ERR_LIMIT);
        assert_null(rle);
        assert_non_null(strstr(vw_ctx_error(ctx), "memory limit"));
        assert_int_equal(vw_ctx_memory_in_use(ctx), base);
    }
    assert_true(made);
    vw_ctx_set_max_memory(ctx, 0);
    vw_volume_free(vol);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_rle_classify_equals_two_step),
        cmocka_unit_test(test_rle_classify_with_options),
        cmocka_unit_test(test_rle_classify_bad_arguments),
        cmocka_unit_test(test_rle_classify_interrupted),
        cmocka_unit_test(test_rle_classify_memory_limit),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
