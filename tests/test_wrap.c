/* test_wrap.c - vw_volume_wrap: a volume over the caller's buffer. */
#include "testutil.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

static void test_wrap_borrows(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t dim[3] = { 5, 4, 3 };
    uint16_t *buf = malloc(60 * sizeof *buf); /* not through ctx: never its to free */
    assert_non_null(buf);
    for (int n = 0; n < 60; n++)
        buf[n] = (uint16_t)(1000 + n);
    vw_volume *vol = NULL;
    assert_int_equal(vw_volume_wrap(ctx, &vol, dim, VW_U16, buf, 60 * sizeof *buf), VW_OK);
    assert_ptr_equal(vol->data, buf);
    assert_int_equal(vol->owned, 0);
    assert_true(vol->spacing[0] == 1 && vol->spacing[1] == 1 && vol->spacing[2] == 1);
    assert_true(vw_volume_get(vol, 4, 3, 2) == 1059);
    assert_true(vw_volume_get(vol, 1, 2, 1) == 1000 + (1 * 4 + 2) * 5 + 1);
    /* no copy: the context holds only the volume object */
    assert_true(vw_ctx_memory_in_use(ctx) <= sizeof *vol);
    vw_volume_free(vol); /* a freed buffer would fail here under ASan */
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    assert_int_equal(buf[59], 1059);
    free(buf);
    tu_ctx_done(ctx);
}

/* The pipeline reads a wrapped volume exactly like one it made. */
static void test_wrap_classifies_like_a_copy(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *own = NULL, *lent = NULL;
    assert_int_equal(vw_phantom(ctx, &own, "sphere", 12), VW_OK);
    assert_int_equal(own->owned, 1);
    size_t bytes = vw_volume_count(own) * vw_type_size(own->type);
    assert_int_equal(vw_volume_wrap(ctx, &lent, own->dim, own->type, own->data, bytes), VW_OK);
    vw_params p;
    vw_params_init(&p);
    vw_classified *a = NULL, *b = NULL;
    assert_int_equal(vw_classify_volume(ctx, &a, own, &p), VW_OK);
    assert_int_equal(vw_classify_volume(ctx, &b, lent, &p), VW_OK);
    assert_int_equal(a->channels, b->channels);
    assert_memory_equal(a->data, b->data, vw_volume_count(own) * (size_t)(a->channels + 1));
    vw_classified_free(a);
    vw_classified_free(b);
    vw_volume_free(lent);
    vw_volume_free(own); /* still owns its data: ASan would see a double free */
    tu_ctx_done(ctx);
}

static void expect_error(vw_ctx *ctx, int st, int want, const char *text)
{
    assert_int_equal(st, want);
    assert_non_null(strstr(vw_ctx_error(ctx), text));
    vw_ctx_clear_error(ctx);
}

static void test_wrap_refuses(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    static double buf[64];
    const size_t dim[3] = { 4, 4, 4 };
    vw_volume *vol = (vw_volume *)&buf; /* must come back NULL */
    expect_error(ctx, vw_volume_wrap(ctx, &vol, dim, VW_F64, buf, sizeof buf - 1), VW_ERR_ARG,
                 "buffer of 511 bytes, 512 needed");
    assert_null(vol);
    expect_error(ctx, vw_volume_wrap(ctx, &vol, dim, VW_F64, NULL, sizeof buf), VW_ERR_ARG,
                 "no buffer");
    expect_error(ctx, vw_volume_wrap(ctx, &vol, dim, VW_U16, (char *)buf + 1, 200), VW_ERR_ARG,
                 "not aligned for u16");
    expect_error(ctx, vw_volume_wrap(ctx, &vol, dim, (vw_type)99, buf, sizeof buf), VW_ERR_ARG,
                 "unknown voxel type");
    const size_t zero[3] = { 4, 0, 4 };
    expect_error(ctx, vw_volume_wrap(ctx, &vol, zero, VW_U8, buf, sizeof buf), VW_ERR_ARG,
                 "each must be >= 1");
    /* the byte count overflows, though the voxel count does not */
    const size_t huge[3] = { SIZE_MAX / 4, 1, 1 };
    expect_error(ctx, vw_volume_wrap(ctx, &vol, huge, VW_F64, buf, SIZE_MAX), VW_ERR_LIMIT,
                 "overflow");
    const size_t huge3[3] = { SIZE_MAX / 2, 3, 1 };
    expect_error(ctx, vw_volume_wrap(ctx, &vol, huge3, VW_U8, buf, SIZE_MAX), VW_ERR_LIMIT,
                 "overflow");
    assert_null(vol);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_wrap_borrows),
        cmocka_unit_test(test_wrap_classifies_like_a_copy),
        cmocka_unit_test(test_wrap_refuses),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
