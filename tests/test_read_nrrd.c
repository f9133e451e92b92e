/* test_read_nrrd.c - the NRRD reader and writer. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <zlib.h>

static const vw_type all_types[] = { VW_U8, VW_I8, VW_U16, VW_I16, VW_U32, VW_I32, VW_F32, VW_F64 };

/* A small volume whose voxels all differ, with values near each type's
 * extremes, so a swapped or shifted byte shows. */
static vw_volume *pattern(vw_ctx *ctx, vw_type t, size_t x, size_t y, size_t z)
{
    vw_volume *v;
    size_t dim[3] = { x, y, z };
    assert_int_equal(vw_volume_new(ctx, &v, dim, t), VW_OK);
    size_t n = vw_volume_count(v), es = vw_type_size(t);
    unsigned char *p = v->data;
    for (size_t i = 0; i < n * es; i++)
        p[i] = (unsigned char)(i * 151 + 17);
    if (t == VW_F32)
        for (size_t i = 0; i < n; i++)
            ((float *)v->data)[i] = (float)i * 0.37f - 3.0f;
    if (t == VW_F64)
        for (size_t i = 0; i < n; i++)
            ((double *)v->data)[i] = (double)i / 7.0 - 1e10;
    v->spacing[0] = 0.5;
    v->spacing[1] = 1.0 / 3.0;
    v->spacing[2] = 2.5;
    return v;
}

static void assert_same(const vw_volume *a, const vw_volume *b)
{
    assert_int_equal(a->type, b->type);
    for (int k = 0; k < 3; k++) {
        assert_int_equal(a->dim[k], b->dim[k]);
        assert_true(a->spacing[k] == b->spacing[k]);
    }
    assert_memory_equal(a->data, b->data, vw_volume_count(a) * vw_type_size(a->type));
}

static void test_round_trip_every_type(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (size_t t = 0; t < sizeof all_types / sizeof all_types[0]; t++)
        for (int gz = 0; gz < 2; gz++) {
            vw_volume *v = pattern(ctx, all_types[t], 5, 4, 3), *back;
            const char *path = tu_tmp(gz ? "rt.nrrd.gz.nrrd" : "rt.nrrd");
            assert_int_equal(vw_volume_write_nrrd(ctx, v, path, gz), VW_OK);
            assert_int_equal(vw_volume_read(ctx, &back, path, NULL), VW_OK);
            assert_same(v, back);
            assert_string_equal(back->format, "nrrd");
            vw_volume_free(back);
            vw_volume_free(v);
        }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip_every_type),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
