/* test_read_mrc.c - the MRC / CCP4 reader. */
#include "tu_read.h"

#include <math.h>

static void put32(unsigned char *p, uint32_t u, int big)
{
    for (int b = 0; b < 4; b++)
        p[big ? b : 3 - b] = (unsigned char)(u >> (24 - 8 * b));
}

static void put_word(unsigned char *h, int word, int32_t v, int big)
{
    put32(h + 4 * word, (uint32_t)v, big);
}

static void put_float(unsigned char *h, int word, float f, int big)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    put32(h + 4 * word, u, big);
}

/* Writes v as a map whose columns, rows and sections run along the axes
 * map[0..2] (1 = x, 2 = y, 3 = z), with nsymbt extended-header bytes.
 * stamp = 0 leaves the machine stamp empty. */
static void write_map(const char *path, const vw_volume *v, const int map[3], int mode, int big,
                      int nsymbt, int stamp)
{
    size_t es = vw_type_size(v->type), n[3];
    for (int f = 0; f < 3; f++)
        n[f] = v->dim[map[f] - 1];
    size_t total = 1024 + (size_t)nsymbt + vw_volume_count(v) * es;
    unsigned char *buf = calloc(1, total), *h = buf;
    for (int f = 0; f < 3; f++) {
        put_word(h, f, (int32_t)n[f], big);
        put_word(h, 7 + f, (int32_t)v->dim[f], big); /* MX MY MZ = the map's own grid */
        put_float(h, 10 + f, (float)(v->dim[f] * (f + 1) * 0.5), big); /* spacing 0.5, 1, 1.5 */
        put_float(h, 13 + f, 90, big);
        put_word(h, 16 + f, map[f], big);
    }
    put_word(h, 3, mode, big);
    put_word(h, 23, nsymbt, big);
    memcpy(h + 208, "MAP ", 4);
    if (stamp) {
        h[212] = big ? 0x11 : 0x44;
        h[213] = big ? 0x11 : 0x44;
    }
    /* file element (c, r, s) is voxel x, y, z with coordinate map[f]-1 = index f */
    unsigned char *out = buf + 1024 + nsymbt;
    size_t idx[3];
    for (idx[2] = 0; idx[2] < n[2]; idx[2]++)
        for (idx[1] = 0; idx[1] < n[1]; idx[1]++)
            for (idx[0] = 0; idx[0] < n[0]; idx[0]++, out += es) {
                size_t xyz[3];
                for (int f = 0; f < 3; f++)
                    xyz[map[f] - 1] = idx[f];
                const unsigned char *src = (const unsigned char *)v->data +
                                           ((xyz[2] * v->dim[1] + xyz[1]) * v->dim[0] + xyz[0]) * es;
                for (size_t b = 0; b < es; b++)
                    out[b] = src[big == tr_host_big() ? b : es - 1 - b];
            }
    tu_write(path, buf, total);
    free(buf);
}

static void test_modes_orders_permutations(void **state)
{
    (void)state;
    static const int perms[6][3] = { { 1, 2, 3 }, { 1, 3, 2 }, { 2, 1, 3 },
                                     { 2, 3, 1 }, { 3, 1, 2 }, { 3, 2, 1 } };
    static const struct { int mode; vw_type type; } modes[] = {
        { 0, VW_I8 }, { 1, VW_I16 }, { 2, VW_F32 }, { 6, VW_U16 } };
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (int m = 0; m < 4; m++)
        for (int p = 0; p < 6; p++)
            for (int big = 0; big < 2; big++) {
                vw_volume *v = tr_pattern(ctx, modes[m].type, 5, 3, 4);
                write_map(tu_tmp("p.mrc"), v, perms[p], modes[m].mode, big, 8 * p, p & 1);
                vw_volume *back = tr_read(ctx, tu_tmp("p.mrc"), NULL);
                tr_same_voxels(v, back);
                assert_true(tr_close(back->spacing[0], 0.5, 1e-6) &&
                            tr_close(back->spacing[1], 1, 1e-6) &&
                            tr_close(back->spacing[2], 1.5, 1e-6));
                vw_volume_free(back);
                vw_volume_free(v);
            }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* Values cross-checked with mrcfile 1.5 (mrcfile.open(..).data, which is in
 * file order [section][row][column], transposed by MAPC/MAPR/MAPS to
 * x, y, z) and its voxel_size. */
static void check_map(const char *name, size_t x, size_t y, size_t z, const double sp[3],
                      const double (*probe)[4], int nprobe, int warn)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    tr_warnings w = { 0, "" };
    vw_ctx_set_warning_handler(ctx, tr_warn, &w);
    vw_volume *v = tr_read(ctx, tu_data(name), NULL);
    assert_int_equal(v->type, VW_F32);
    assert_int_equal(v->dim[0], x);
    assert_int_equal(v->dim[1], y);
    assert_int_equal(v->dim[2], z);
    for (int a = 0; a < 3; a++)
        assert_true(tr_close(v->spacing[a], sp[a], 1e-6));
    for (int k = 0; k < nprobe; k++) {
        double got = vw_volume_get(v, (size_t)probe[k][0], (size_t)probe[k][1],
                                   (size_t)probe[k][2]);
        if (!tr_close(got, probe[k][3], 1e-7))
            print_error("%s (%g,%g,%g): %.9g, want %.9g\n", name, probe[k][0], probe[k][1],
                        probe[k][2], got, probe[k][3]);
        assert_true(tr_close(got, probe[k][3], 1e-7));
    }
    assert_int_equal(w.count, warn);
    if (warn)
        assert_non_null(strstr(w.last, "not orthogonal"));
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_emd3001(void **state)
{
    (void)state;
    /* MAPC/MAPR/MAPS 3 1 2, NSYMBT 160, beta 94.3: file 73x43x25 -> x,y,z 43x25x73 */
    static const double sp[3] = { 0.44825, 0.3925, 0.45874998 };
    static const double probe[][4] = { { 0, 0, 0, 0.042834472 }, { 1, 2, 3, 0.08857872 },
                                       { 42, 24, 72, 0.06724498 }, { 5, 3, 7, -0.039380778 },
                                       { 24, 9, 15, 0.72161025 } };
    check_map("EMD-3001.map", 43, 25, 73, sp, probe, 5, 1);
}

static void test_5i55(void **state)
{
    (void)state;
    /* MAPC/MAPR/MAPS 2 1 3, monoclinic: file 8x6x10 -> x,y,z 6x8x10 */
    static const double sp[3] = { 0.49083334, 0.4375, 0.495 };
    static const double probe[][4] = { { 0, 0, 0, 0.054934993 }, { 1, 2, 3, -0.10986999 },
                                       { 5, 7, 9, -0.29298663 }, { 5, 3, 7, 0.47610328 },
                                       { 5, 5, 6, 2.398828 } };
    check_map("5i55_tiny.ccp4", 6, 8, 10, sp, probe, 5, 1);
}

static void test_1c3w(void **state)
{
    (void)state;
    static const double sp[3] = { 1, 1, 1 };
    static const double probe[][4] = { { 0, 0, 0, 0 }, { 35, 26, 26, 0.51104075 } };
    check_map("1C3W_10.mrc", 72, 72, 72, sp, probe, 2, 0);
}

/* A header with a blank machine stamp: the byte order that gives a sane
 * header is chosen. */
static void test_stamp_fallback(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    static const int id[3] = { 1, 2, 3 };
    for (int big = 0; big < 2; big++) {
        vw_volume *v = tr_pattern(ctx, VW_I16, 3, 4, 5);
        write_map(tu_tmp("s.mrc"), v, id, 1, big, 0, 0);
        vw_volume *back = tr_read(ctx, tu_tmp("s.mrc"), NULL);
        tr_same_voxels(v, back);
        vw_volume_free(back);
        vw_volume_free(v);
    }
    vw_ctx_free(ctx);
}

/* Builds a valid 2x2x2 mode-2 map, lets `edit` spoil it, then checks. */
static void bad_map(int word, int32_t value, int is_float, size_t cut, int status,
                    const char *what)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = tr_pattern(ctx, VW_F32, 2, 2, 2);
    static const int id[3] = { 1, 2, 3 };
    write_map(tu_tmp("bad.mrc"), v, id, 2, 0, 0, 1);
    FILE *fp = fopen(tu_tmp("bad.mrc"), "rb");
    unsigned char buf[1100];
    size_t n = fread(buf, 1, sizeof buf, fp);
    fclose(fp);
    if (word >= 0) {
        if (is_float)
            put_float(buf, word, (float)value, 0);
        else
            put_word(buf, word, value, 0);
    }
    tu_write(tu_tmp("bad.mrc"), buf, n - cut);
    tr_fails(tu_tmp("bad.mrc"), NULL, status, what);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_bad_maps(void **state)
{
    (void)state;
    bad_map(-1, 0, 0, 1, VW_ERR_FORMAT, "need 32 bytes, found 31"); /* truncated data */
    bad_map(-1, 0, 0, 32 + 500, VW_ERR_FORMAT, "1024 bytes expected, found 524");
    bad_map(3, 7, 0, 0, VW_ERR_FORMAT, "MODE: unknown mode 7");
    bad_map(3, 4, 0, 0, VW_ERR_UNSUPPORTED, "complex");
    bad_map(1, 0, 0, 0, VW_ERR_FORMAT, "NY (rows): 0");
    bad_map(2, -4, 0, 0, VW_ERR_FORMAT, "NZ (sections): -4");
    /* 250000000x2x2 floats: 4e9 bytes, within a 32-bit size_t too (armhf):
     * refused on the file length, not by overflow or allocation */
    bad_map(0, 250000000, 0, 0, VW_ERR_FORMAT, "found 32");
    bad_map(17, 1, 0, 0, VW_ERR_FORMAT, "not a permutation");
    bad_map(23, 5000, 0, 0, VW_ERR_FORMAT, "NSYMBT");
    bad_map(11, -2, 1, 0, VW_ERR_FORMAT, "cell b / MY");
    bad_map(10, 0, 1, 0, VW_ERR_FORMAT, "cell a / MX");
}

static void test_nan_cell_and_wrong_magic(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = tr_pattern(ctx, VW_F32, 2, 2, 2);
    static const int id[3] = { 1, 2, 3 };
    write_map(tu_tmp("n.mrc"), v, id, 2, 0, 0, 1);
    unsigned char buf[1056];
    FILE *fp = fopen(tu_tmp("n.mrc"), "rb");
    assert_int_equal(fread(buf, 1, sizeof buf, fp), sizeof buf);
    fclose(fp);
    put_float(buf, 12, NAN, 0);
    tu_write(tu_tmp("n.mrc"), buf, sizeof buf);
    tr_fails(tu_tmp("n.mrc"), NULL, VW_ERR_FORMAT, "cell c / MZ");
    /* no "MAP " and a header that makes no sense in either byte order */
    memset(buf, 0xff, 1024);
    tu_write(tu_tmp("w.map"), buf, sizeof buf);
    tr_fails(tu_tmp("w.map"), NULL, VW_ERR_FORMAT, "not an MRC");
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_modes_orders_permutations),
        cmocka_unit_test(test_emd3001),
        cmocka_unit_test(test_5i55),
        cmocka_unit_test(test_1c3w),
        cmocka_unit_test(test_stamp_fallback),
        cmocka_unit_test(test_bad_maps),
        cmocka_unit_test(test_nan_cell_and_wrong_magic),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
