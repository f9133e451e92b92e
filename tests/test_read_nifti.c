/* test_read_nifti.c - the NIfTI-1 reader (.nii and .nii.gz). */
#include "tu_read.h"

#include <math.h>
#include <unistd.h>

static void put16(unsigned char *p, int v, int big)
{
    uint16_t u = (uint16_t)v;
    p[big ? 0 : 1] = (unsigned char)(u >> 8);
    p[big ? 1 : 0] = (unsigned char)u;
}

static void put32(unsigned char *p, uint32_t u, int big)
{
    for (int b = 0; b < 4; b++)
        p[big ? b : 3 - b] = (unsigned char)(u >> (24 - 8 * b));
}

static void putf(unsigned char *p, float f, int big)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    put32(p, u, big);
}

static int nii_code(vw_type t)
{
    static const int codes[] = { 0, 2, 256, 512, 4, 768, 8, 16, 64 };
    return codes[t];
}

/* A 352-byte NIfTI-1 header (+ 4 bytes of extension flag). */
static void header(unsigned char h[352], const size_t dim[3], int code, int big,
                   const float pix[3], float slope, float inter)
{
    memset(h, 0, 352);
    put32(h, 348, big);
    put16(h + 40, 3, big);
    for (int a = 0; a < 3; a++) {
        put16(h + 42 + 2 * a, (int)dim[a], big);
        putf(h + 80 + 4 * a, pix[a], big);
    }
    put16(h + 70, code, big);
    putf(h + 76, 1, big);
    putf(h + 108, 352, big);
    putf(h + 112, slope, big);
    putf(h + 116, inter, big);
    memcpy(h + 344, "n+1", 4);
}

/* Writes a .nii (gz = 0) or .nii.gz of v in byte order `big`. */
static void write_nii(const char *path, const vw_volume *v, int big, int gz, float slope,
                      float inter)
{
    static const float pix[3] = { 0.5f, 0.25f, 3.0f };
    unsigned char h[352];
    header(h, v->dim, nii_code(v->type), big, pix, slope, inter);
    size_t n;
    unsigned char *raw = tr_bytes(v, big, &n);
    unsigned char *all = malloc(352 + n);
    memcpy(all, h, 352);
    memcpy(all + 352, raw, n);
    if (gz) {
        size_t zn;
        unsigned char *z = tr_deflate(all, 352 + n, 1, &zn);
        tu_write(path, z, zn);
        free(z);
    } else {
        tu_write(path, all, 352 + n);
    }
    free(all);
    free(raw);
}

/* A .nii.gz must end where its header says: more data is refused, but
 * a 4-D file's further volumes are what it declares. */
static void test_gzip_longer_than_declared(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = tr_pattern(ctx, VW_U8, 4, 3, 2);
    static const float pix[3] = { 1, 1, 1 };
    unsigned char all[352 + 2 * 24];
    header(all, v->dim, nii_code(VW_U8), 0, pix, 0, 0);
    memcpy(all + 352, v->data, 24);
    memcpy(all + 352 + 24, v->data, 24);
    size_t zn;
    unsigned char *z = tr_deflate(all, sizeof all, 1, &zn);
    tu_write(tu_tmp("more.nii.gz"), z, zn);
    free(z);
    tr_fails(tu_tmp("more.nii.gz"), NULL, VW_ERR_FORMAT,
             "voxel data inflates to more than the 376 bytes the header declares");
    put16(all + 40, 4, 0); /* dim[0] = 4, dim[4] = 2: two volumes */
    put16(all + 48, 2, 0);
    z = tr_deflate(all, sizeof all, 1, &zn);
    tu_write(tu_tmp("two.nii.gz"), z, zn);
    free(z);
    vw_ctx_set_warning_handler(ctx, NULL, NULL);
    vw_volume *back = tr_read(ctx, tu_tmp("two.nii.gz"), NULL);
    assert_memory_equal(back->data, v->data, 24);
    vw_volume_free(back);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_every_type_both_orders(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (size_t t = 0; t < TR_NTYPES; t++)
        for (int big = 0; big < 2; big++)
            for (int gz = 0; gz < 2; gz++) {
                vw_volume *v = tr_pattern(ctx, tr_types[t], 4, 3, 5);
                const char *path = tu_tmp(gz ? "a.nii.gz" : "a.nii");
                write_nii(path, v, big, gz, 0, 0);
                vw_volume *back = tr_read(ctx, path, NULL);
                tr_same_voxels(v, back);
                assert_true(back->spacing[0] == 0.5 && back->spacing[1] == 0.25 &&
                            back->spacing[2] == 3);
                assert_string_equal(back->format, "nifti");
                vw_volume_free(back);
                vw_volume_free(v);
            }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* scl_slope / scl_inter turn the values into f32; (1, 0) and 0 do not. */
static void test_scaling(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = tr_pattern(ctx, VW_I16, 3, 2, 2);
    write_nii(tu_tmp("s.nii"), v, 0, 0, 0.5f, -10);
    vw_volume *back = tr_read(ctx, tu_tmp("s.nii"), NULL);
    assert_int_equal(back->type, VW_F32);
    for (size_t i = 0; i < vw_volume_count(v); i++)
        assert_true(vw_volume_get_index(back, i) == vw_volume_get_index(v, i) * 0.5 - 10);
    vw_volume_free(back);
    write_nii(tu_tmp("s.nii"), v, 0, 0, 1, 0);
    back = tr_read(ctx, tu_tmp("s.nii"), NULL);
    assert_int_equal(back->type, VW_I16);
    vw_volume_free(back);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* Colin27 from mricron-data, cross-checked with nibabel 5
 * (nib.load(...).dataobj): shape (181, 217, 181) uint8, zooms (1, 1, 1),
 * a[90,100,80] = 37, a[100,120,90] = 31, max 254; the sform is the
 * identity in RAS, so in LPS voxel (i, j, k) is at (180 - i, 216 - j, k). */
static void test_ch2(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    char hints[128];
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.hints = hints;
    o.hints_size = sizeof hints;
    o.file_order = 1;
    vw_volume *v = tr_read(ctx, tu_data("ch2.nii.gz"), &o);
    assert_string_equal(hints, "qform_code 0 (unknown), sform_code 4 (MNI)");
    assert_string_equal(v->orient.axes, "RAS");
    assert_int_equal(vw_volume_get(v, 90, 100, 80), 37);
    assert_int_equal(vw_volume_get(v, 100, 120, 90), 31);
    /* srow_*[3] = (-90, -125, -71) in RAS */
    assert_true(v->origin[0] == 90 && v->origin[1] == 125 && v->origin[2] == -71);
    vw_volume_free(v);
    o.file_order = 0;
    v = tr_read(ctx, tu_data("ch2.nii.gz"), &o);
    assert_string_equal(v->orient.stored, "RAS");
    assert_string_equal(v->orient.axes, "LPS");
    assert_string_equal(v->orient.source, "NIfTI sform");
    assert_int_equal(v->type, VW_U8);
    assert_int_equal(v->dim[0], 181);
    assert_int_equal(v->dim[1], 217);
    assert_int_equal(v->dim[2], 181);
    assert_true(v->spacing[0] == 1 && v->spacing[1] == 1 && v->spacing[2] == 1);
    assert_int_equal(vw_volume_get(v, 180 - 90, 216 - 100, 80), 37);
    assert_int_equal(vw_volume_get(v, 180 - 100, 216 - 120, 90), 31);
    /* voxel 0 is stored voxel (180, 216, 0): RAS (90, 91, -71) */
    assert_true(v->origin[0] == -90 && v->origin[1] == -91 && v->origin[2] == -71);
    vw_stats st;
    assert_int_equal(vw_volume_stats(ctx, v, &st), VW_OK);
    assert_true(st.min == 0 && st.max == 254);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void bad_nii(const unsigned char *h, size_t data, int status, const char *what)
{
    unsigned char *buf = calloc(1, 352 + data);
    memcpy(buf, h, 352);
    tu_write(tu_tmp("bad.nii"), buf, 352 + data);
    tr_fails(tu_tmp("bad.nii"), NULL, status, what);
    free(buf);
}

static void test_bad_headers(void **state)
{
    (void)state;
    unsigned char h[352];
    static const size_t dim[3] = { 4, 4, 4 };
    static const float pix[3] = { 1, 1, 1 };
    header(h, dim, 2, 0, pix, 0, 0);
    bad_nii(h, 63, VW_ERR_FORMAT, "need 64 bytes, found 63"); /* truncated data */
    tu_write(tu_tmp("hdr.nii"), h, 200);
    tr_fails(tu_tmp("hdr.nii"), NULL, VW_ERR_FORMAT, "348 bytes expected, found 200");
    memcpy(h + 344, "n+2", 4); /* wrong magic */
    bad_nii(h, 64, VW_ERR_FORMAT, "magic");
    header(h, dim, 2, 0, pix, 0, 0);
    put16(h + 70, 999, 0);
    bad_nii(h, 64, VW_ERR_FORMAT, "datatype: unknown code 999");
    put16(h + 70, 1024, 0);
    bad_nii(h, 512, VW_ERR_UNSUPPORTED, "datatype");
    header(h, dim, 2, 0, pix, 0, 0);
    put16(h + 44, 0, 0);
    bad_nii(h, 64, VW_ERR_FORMAT, "dim[2]: 0");
    put16(h + 44, -5, 0);
    bad_nii(h, 64, VW_ERR_FORMAT, "dim[2]: -5");
    header(h, dim, 2, 0, pix, 0, 0);
    putf(h + 108, 100, 0);
    bad_nii(h, 64, VW_ERR_FORMAT, "vox_offset");
}

/* 800^3 x 8 bytes (4.1e9) fits size_t even on 32 bits (armhf; 32767^3
 * would overflow there); it must fail on the file length, not by
 * allocating. */
static void test_huge_dims(void **state)
{
    (void)state;
    unsigned char h[352];
    static const size_t dim[3] = { 800, 800, 800 };
    static const float pix[3] = { 1, 1, 1 };
    header(h, dim, 64, 0, pix, 0, 0);
    bad_nii(h, 64, VW_ERR_FORMAT, "found 64");
    /* and compressed: the stream cannot hold it */
    size_t zn;
    unsigned char *z = tr_deflate(h, 352, 1, &zn);
    tu_write(tu_tmp("huge.nii.gz"), z, zn);
    tr_fails(tu_tmp("huge.nii.gz"), NULL, VW_ERR_FORMAT, "cannot hold");
    free(z);
}

/* A .hdr / .img pair (magic "ni1"), both byte orders. */
static void test_hdr_img_pair(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    static const float pix[3] = { 2, 2, 2 };
    for (int big = 0; big < 2; big++) {
        vw_volume *v = tr_pattern(ctx, VW_U16, 3, 4, 2);
        unsigned char h[352];
        header(h, v->dim, 512, big, pix, 0, 0);
        memcpy(h + 344, "ni1", 4);
        putf(h + 108, 0, big);
        tu_write(tu_tmp("pair.hdr"), h, 348);
        size_t n;
        unsigned char *raw = tr_bytes(v, big, &n);
        tu_write(tu_tmp("pair.img"), raw, n);
        vw_volume *back = tr_read(ctx, tu_tmp("pair.hdr"), NULL);
        tr_same_voxels(v, back);
        assert_true(back->spacing[1] == 2);
        vw_volume_free(back);
        free(raw);
        vw_volume_free(v);
    }
    unlink(tu_tmp("pair.img"));
    tr_fails(tu_tmp("pair.hdr"), NULL, VW_ERR_IO, "pair.img");
    vw_ctx_free(ctx);
}

static void put64(unsigned char *p, uint64_t u, int big)
{
    put32(p + (big ? 0 : 4), (uint32_t)(u >> 32), big);
    put32(p + (big ? 4 : 0), (uint32_t)u, big);
}

static void putd(unsigned char *p, double d, int big)
{
    uint64_t u;
    memcpy(&u, &d, 8);
    put64(p, u, big);
}

/* NIfTI-2 (540-byte header, 64-bit dims, double pixdim), both byte
 * orders, plain and gzip. */
static void test_nifti2(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (int big = 0; big < 2; big++)
        for (int gz = 0; gz < 2; gz++) {
            vw_volume *v = tr_pattern(ctx, VW_F64, 3, 2, 4);
            unsigned char h[544];
            memset(h, 0, sizeof h);
            put32(h, 540, big);
            memcpy(h + 4, "n+2\0\r\n\032\n", 8);
            put16(h + 12, 64, big);
            put64(h + 16, 3, big);
            for (int a = 0; a < 3; a++) {
                put64(h + 24 + 8 * a, v->dim[a], big);
                putd(h + 112 + 8 * a, 0.125 * (a + 1), big);
            }
            put64(h + 168, 544, big);
            put32(h + 348, 1, big); /* sform_code */
            for (int a = 0; a < 3; a++) { /* srow_x/y/z at 400: RAS, the pixdims */
                putd(h + 400 + 32 * a + 8 * a, 0.125 * (a + 1), big);
                putd(h + 400 + 32 * a + 24, a + 1.0, big); /* voxel 0 at RAS (1, 2, 3) */
            }
            size_t n;
            unsigned char *raw = tr_bytes(v, big, &n), *all = malloc(544 + n);
            memcpy(all, h, 544);
            memcpy(all + 544, raw, n);
            size_t zn = 544 + n;
            unsigned char *z = gz ? tr_deflate(all, 544 + n, 1, &zn) : all;
            tu_write(tu_tmp(gz ? "v2.nii.gz" : "v2.nii"), z, zn);
            vw_read_opts o;
            vw_read_opts_init(&o);
            o.file_order = 1;
            vw_volume *back = tr_read(ctx, tu_tmp(gz ? "v2.nii.gz" : "v2.nii"), &o);
            tr_same_voxels(v, back);
            assert_true(back->spacing[0] == 0.125 && back->spacing[2] == 0.375);
            assert_string_equal(back->orient.axes, "RAS");
            assert_string_equal(back->orient.source, "NIfTI sform");
            assert_true(back->origin[0] == -1 && back->origin[1] == -2 && back->origin[2] == 3);
            vw_volume_free(back);
            /* in LPS, x and y run the other way: voxel 0 is stored (2, 1, 0),
             * at LPS (-1 - 2 * 0.125, -2 - 1 * 0.25, 3) */
            back = tr_read(ctx, tu_tmp(gz ? "v2.nii.gz" : "v2.nii"), NULL);
            assert_true(vw_volume_get(back, 0, 0, 3) == vw_volume_get(v, 2, 1, 3));
            assert_true(vw_volume_get(back, 2, 0, 1) == vw_volume_get(v, 0, 1, 1));
            assert_true(back->origin[0] == -1.25 && back->origin[1] == -2.25 &&
                        back->origin[2] == 3);
            vw_volume_free(back);
            if (!gz) { /* the same frame as the qform (identity: RAS), qoffset at 376 */
                unsigned char *q = malloc(544 + n);
                memcpy(q, all, 544 + n);
                put32(q + 344, 1, big); /* qform_code */
                put32(q + 348, 0, big); /* sform_code */
                for (int a = 0; a < 3; a++)
                    putd(q + 376 + 8 * a, a + 1.0, big);
                tu_write(tu_tmp("v2q.nii"), q, 544 + n);
                free(q);
                back = tr_read(ctx, tu_tmp("v2q.nii"), NULL);
                assert_string_equal(back->orient.source, "NIfTI qform");
                assert_true(back->origin[0] == -1.25 && back->origin[1] == -2.25 &&
                            back->origin[2] == 3);
                vw_volume_free(back);
            }
            tu_write(tu_tmp("v2t.nii"), all, 500); /* truncated NIfTI-2 header */
            tr_fails(tu_tmp("v2t.nii"), NULL, VW_ERR_FORMAT, "540 bytes expected, found 500");
            if (gz)
                free(z);
            free(all);
            free(raw);
            vw_volume_free(v);
        }
    vw_ctx_free(ctx);
}

static void test_bad_spacing(void **state)
{
    (void)state;
    unsigned char h[352];
    static const size_t dim[3] = { 2, 2, 2 };
    const float pixes[3][3] = { { 1, 0, 1 }, { -1, 1, 1 }, { 1, 1, NAN } };
    for (int k = 0; k < 3; k++) {
        header(h, dim, 2, 0, pixes[k], 0, 0);
        bad_nii(h, 8, VW_ERR_FORMAT, "pixdim");
    }
}

static void test_corrupt_gzip(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = tr_pattern(ctx, VW_U8, 16, 16, 16);
    write_nii(tu_tmp("c.nii.gz"), v, 0, 1, 0, 0);
    unsigned char *buf;
    FILE *fp = fopen(tu_tmp("c.nii.gz"), "rb");
    fseek(fp, 0, SEEK_END);
    long n = ftell(fp);
    rewind(fp);
    buf = malloc((size_t)n);
    assert_int_equal(fread(buf, 1, (size_t)n, fp), (size_t)n);
    fclose(fp);
    tu_write(tu_tmp("t.nii.gz"), buf, (size_t)n / 2);
    tr_fails(tu_tmp("t.nii.gz"), NULL, VW_ERR_FORMAT, "t.nii.gz");
    buf[n / 2] ^= 0xff;
    buf[n / 2 + 1] ^= 0xff;
    tu_write(tu_tmp("x.nii.gz"), buf, (size_t)n);
    tr_fails(tu_tmp("x.nii.gz"), NULL, VW_ERR_FORMAT, "x.nii.gz");
    free(buf);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gzip_longer_than_declared),
        cmocka_unit_test(test_every_type_both_orders), cmocka_unit_test(test_scaling),
        cmocka_unit_test(test_ch2),                    cmocka_unit_test(test_bad_headers),
        cmocka_unit_test(test_huge_dims),              cmocka_unit_test(test_bad_spacing),
        cmocka_unit_test(test_corrupt_gzip),           cmocka_unit_test(test_hdr_img_pair),
        cmocka_unit_test(test_nifti2),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
