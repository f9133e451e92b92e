/* test_cache.c - the .vwc cache: bit-exact round trip, and clear errors for
 * damaged files. */
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static vw_classified *make_cv(vw_ctx *ctx, int color)
{
    vw_classified *cv;
    size_t dim[3] = { 7, 5, 3 };
    double sp[3] = { 1, 0.5, 2.25 };
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, color), VW_OK);
    size_t n = 7 * 5 * 3 * (size_t)(color + 1);
    for (size_t i = 0; i < n; i++)
        cv->data[i] = (uint8_t)(i * 37 + 11);
    return cv;
}

static void test_round_trip_bit_for_bit(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (int color = 1; color <= 3; color += 2) {
        vw_classified *cv = make_cv(ctx, color), *back;
        char path[512], params[64];
        snprintf(path, sizeof path, "%s", tu_tmp("a.vwc"));
        assert_int_equal(vw_cache_write(ctx, path, cv, "window=value:0,1 iso=0.5"), VW_OK);
        assert_true(vw_cache_probe(path));
        assert_int_equal(vw_cache_read(ctx, &back, path, params, sizeof params), VW_OK);
        assert_string_equal(params, "window=value:0,1 iso=0.5");
        assert_int_equal(back->color, color);
        assert_memory_equal(back->dim, cv->dim, sizeof cv->dim);
        assert_memory_equal(back->spacing, cv->spacing, sizeof cv->spacing);
        assert_memory_equal(back->data, cv->data, 7 * 5 * 3 * (size_t)(color + 1));
        vw_classified_free(back);
        vw_classified_free(cv);
    }
    vw_ctx_free(ctx);
}

/* Writes a good cache, applies `damage` to its bytes, expects a format
 * error whose message contains `what`. */
static void check_damage(void (*damage)(unsigned char *b, size_t *len), const char *what)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv = make_cv(ctx, 3), *back = NULL;
    char path[512];
    size_t len;
    snprintf(path, sizeof path, "%s", tu_tmp("d.vwc"));
    assert_int_equal(vw_cache_write(ctx, path, cv, "p"), VW_OK);
    unsigned char *b = tu_slurp(path, &len);
    damage(b, &len);
    tu_write(path, b, len);
    free(b);
    assert_int_equal(vw_cache_read(ctx, &back, path, NULL, 0), VW_ERR_FORMAT);
    assert_null(back);
    assert_non_null(strstr(vw_ctx_error(ctx), path));
    if (!strstr(vw_ctx_error(ctx), what))
        fail_msg("message '%s' lacks '%s'", vw_ctx_error(ctx), what);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

static void flip_payload(unsigned char *b, size_t *len) { b[*len - 20] ^= 0x10; }
static void flip_header(unsigned char *b, size_t *len) { (void)len; b[44] ^= 0x01; }
static void truncate_end(unsigned char *b, size_t *len) { (void)b; *len -= 9; }
static void truncate_head(unsigned char *b, size_t *len) { (void)b; *len = 30; }
static void bump_version(unsigned char *b, size_t *len) { (void)len; b[8] = 3; }
static void bad_magic(unsigned char *b, size_t *len) { (void)len; b[0] = 'X'; }

static void test_flipped_payload_byte(void **state) { (void)state; check_damage(flip_payload, "checksum"); }
static void test_flipped_header_byte(void **state) { (void)state; check_damage(flip_header, "checksum"); }
static void test_truncated(void **state)
{
    (void)state;
    check_damage(truncate_end, "truncated");
    check_damage(truncate_head, "truncated");
}
static void test_wrong_version(void **state) { (void)state; check_damage(bump_version, "version 3"); }
static void test_wrong_magic(void **state) { (void)state; check_damage(bad_magic, "magic"); }

static void test_missing_file_is_io_error(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv;
    assert_int_equal(vw_cache_read(ctx, &cv, tu_tmp("none.vwc"), NULL, 0), VW_ERR_IO);
    assert_false(vw_cache_probe(tu_tmp("none.vwc")));
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip_bit_for_bit),
        cmocka_unit_test(test_flipped_payload_byte),
        cmocka_unit_test(test_flipped_header_byte),
        cmocka_unit_test(test_truncated),
        cmocka_unit_test(test_wrong_version),
        cmocka_unit_test(test_wrong_magic),
        cmocka_unit_test(test_missing_file_is_io_error),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
