/* test_read_den.c - the VolPack .den reader. */
#include "tu_read.h"

static void put16(unsigned char *p, int v, int big)
{
    p[big ? 0 : 1] = (unsigned char)((unsigned)v >> 8);
    p[big ? 1 : 0] = (unsigned char)v;
}

/* A .den file: 62-byte header (map_len at byte 50, map_length at 58). */
static size_t make_den(unsigned char *buf, int x, int y, int z, int big, long length)
{
    memset(buf, 0, 62);
    put16(buf, 1, big);
    int len[3] = { x, y, z };
    for (int a = 0; a < 3; a++) {
        put16(buf + 14 + 2 * a, len[a], big); /* orig_len */
        put16(buf + 32 + 2 * a, len[a], big); /* extr_len */
        put16(buf + 44 + 2 * a, len[a] - 1, big); /* map_max */
        put16(buf + 50 + 2 * a, len[a], big); /* map_len */
    }
    uint32_t l = (uint32_t)length;
    for (int b = 0; b < 4; b++)
        buf[58 + (big ? b : 3 - b)] = (unsigned char)(l >> (24 - 8 * b));
    size_t n = (size_t)x * y * z;
    if (n > 64) /* the caller's buffer holds at most 64 voxels: header only */
        return 62;
    for (size_t i = 0; i < n; i++)
        buf[62 + i] = (unsigned char)(i * 37 + 1);
    return 62 + n;
}

static void test_both_orders(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    static unsigned char buf[62 + 64];
    for (int big = 0; big < 2; big++) {
        size_t n = make_den(buf, 5, 4, 3, big, 60);
        tu_write(tu_tmp("a.den"), buf, n);
        vw_volume *v = tr_read(ctx, tu_tmp("a.den"), NULL);
        assert_int_equal(v->type, VW_U8);
        assert_int_equal(v->dim[0], 5);
        assert_int_equal(v->dim[1], 4);
        assert_int_equal(v->dim[2], 3);
        assert_memory_equal(v->data, buf + 62, 60);
        assert_string_equal(v->format, "den");
        vw_volume_free(v);
        /* detected by content, whatever the name */
        tu_write(tu_tmp("a.vol"), buf, n);
        v = tr_read(ctx, tu_tmp("a.vol"), NULL);
        assert_string_equal(v->format, "den");
        vw_volume_free(v);
    }
    vw_ctx_free(ctx);
}

/* VolPack's demo head; cross-checked with numpy.fromfile(offset=62)
 * reshaped (84, 128, 128): b[3,2,1] = 3, b[40,64,64] = 28,
 * b[83,127,127] = 2, max 202. */
static void test_brainsmall(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = tr_read(ctx, tu_data("brainsmall.den"), NULL);
    assert_int_equal(v->dim[0], 128);
    assert_int_equal(v->dim[1], 128);
    assert_int_equal(v->dim[2], 84);
    assert_int_equal(vw_volume_get(v, 1, 2, 3), 3);
    assert_int_equal(vw_volume_get(v, 64, 64, 40), 28);
    assert_int_equal(vw_volume_get(v, 127, 127, 83), 2);
    vw_stats st;
    assert_int_equal(vw_volume_stats(ctx, v, &st), VW_OK);
    assert_true(st.min == 0 && st.max == 202);
    assert_true(v->spacing[0] == 1 && v->spacing[2] == 1);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_bad_files(void **state)
{
    (void)state;
    static unsigned char buf[62 + 64];
    size_t n = make_den(buf, 4, 4, 4, 1, 64);
    tu_write(tu_tmp("t.den"), buf, n - 1);
    tr_fails(tu_tmp("t.den"), NULL, VW_ERR_FORMAT, "need 64 bytes, found 63");
    tu_write(tu_tmp("h.den"), buf, 40);
    tr_fails(tu_tmp("h.den"), NULL, VW_ERR_FORMAT, "62 bytes expected, found 40");
    make_den(buf, 4, 4, 4, 1, 65);
    tu_write(tu_tmp("l.den"), buf, n);
    tr_fails(tu_tmp("l.den"), NULL, VW_ERR_FORMAT, "map_length");
    make_den(buf, 4, 0, 4, 1, 0);
    tu_write(tu_tmp("z.den"), buf, n);
    tr_fails(tu_tmp("z.den"), NULL, VW_ERR_FORMAT, "map_len[1]: 0");
    make_den(buf, 4, -3, 4, 1, 64);
    tu_write(tu_tmp("n.den"), buf, n);
    tr_fails(tu_tmp("n.den"), NULL, VW_ERR_FORMAT, "map_len[1]: -3");
    make_den(buf, 4, 4, 4, 1, 64);
    buf[1] = 2; /* map_version 2 */
    tu_write(tu_tmp("m.den"), buf, n);
    tr_fails(tu_tmp("m.den"), NULL, VW_ERR_FORMAT, "map_version");
    /* the largest header (32767^3) against a short file: no allocation */
    make_den(buf, 32767, 32767, 32767, 1, 2147483647L); /* the int32 field cannot hold 32767^3 */
    tu_write(tu_tmp("o.den"), buf, n);
    tr_fails(tu_tmp("o.den"), NULL, VW_ERR_FORMAT, "map_length");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_both_orders),
        cmocka_unit_test(test_brainsmall),
        cmocka_unit_test(test_bad_files),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
