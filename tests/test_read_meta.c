/* test_read_meta.c - the MetaImage reader (.mha and .mhd + data file). */
#include "tu_read.h"

static const char *met_names[] = { NULL, "MET_UCHAR", "MET_CHAR", "MET_USHORT", "MET_SHORT",
                                   "MET_UINT", "MET_INT", "MET_FLOAT", "MET_DOUBLE" };

/* An .mha (attached) or .mhd + .raw (detached) of v, raw or zlib. */
static void write_meta(const char *path, const vw_volume *v, int big, int zlib, int detached)
{
    size_t n, zn = 0;
    unsigned char *raw = tr_bytes(v, big, &n), *z = zlib ? tr_deflate(raw, n, 0, &zn) : NULL;
    char hdr[1024];
    snprintf(hdr, sizeof hdr,
             "ObjectType = Image\nNDims = 3\nBinaryData = True\n"
             "BinaryDataByteOrderMSB = %s\nCompressedData = %s\n%s"
             "TransformMatrix = 1 0 0 0 1 0 0 0 1\nOffset = 0 0 0\n"
             "ElementSpacing = 0.5 0.25 3\nDimSize = %zu %zu %zu\nElementType = %s\n"
             "ElementDataFile = %s\n",
             big ? "True" : "False", zlib ? "True" : "False",
             zlib ? "CompressedDataSize = 0\n" : "", v->dim[0], v->dim[1], v->dim[2],
             met_names[v->type], detached ? "data.bin" : "LOCAL");
    if (detached) {
        tr_write2(path, hdr, NULL, 0);
        tu_write(tu_tmp("data.bin"), zlib ? z : raw, zlib ? zn : n);
    } else {
        tr_write2(path, hdr, zlib ? z : raw, zlib ? zn : n);
    }
    free(raw);
    free(z);
}

static void test_every_type_both_orders(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (size_t t = 0; t < TR_NTYPES; t++)
        for (int big = 0; big < 2; big++)
            for (int mode = 0; mode < 4; mode++) {
                vw_volume *v = tr_pattern(ctx, tr_types[t], 5, 3, 4);
                char path[512];
                snprintf(path, sizeof path, "%s", tu_tmp(mode & 2 ? "a.mhd" : "a.mha"));
                write_meta(path, v, big, mode & 1, mode & 2);
                vw_volume *back = tr_read(ctx, path, NULL);
                tr_same_voxels(v, back);
                assert_true(back->spacing[0] == 0.5 && back->spacing[1] == 0.25 &&
                            back->spacing[2] == 3);
                assert_string_equal(back->format, "meta");
                vw_volume_free(back);
                vw_volume_free(v);
            }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* ElementDataFile may not point anywhere: /etc/passwd, ../x */
static void test_data_file_confined(void **state)
{
    (void)state;
    tr_data_file_confined("NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
                          "ElementDataFile = %s\n", "mhd");
}

/* HeaderSize skips bytes of the data file; -1 takes its last bytes.
 * ElementSize stands in for a missing ElementSpacing; 2-D pads to 3-D. */
static void test_header_size_and_2d(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    unsigned char d[20];
    for (int i = 0; i < 20; i++)
        d[i] = (unsigned char)(i + 1);
    tu_write(tu_tmp("skip.raw"), d, 20);
    tr_write2(tu_tmp("hs.mhd"), "NDims = 2\nDimSize = 4 2\nElementType = MET_UCHAR\n"
              "HeaderSize = 12\nElementSize = 2 3\nElementDataFile = skip.raw\n", NULL, 0);
    vw_volume *v = tr_read(ctx, tu_tmp("hs.mhd"), NULL);
    assert_int_equal(v->dim[0], 4);
    assert_int_equal(v->dim[1], 2);
    assert_int_equal(v->dim[2], 1);
    assert_int_equal(((uint8_t *)v->data)[0], 13);
    assert_true(v->spacing[0] == 2 && v->spacing[1] == 3 && v->spacing[2] == 1);
    vw_volume_free(v);
    tr_write2(tu_tmp("tail.mhd"), "NDims = 3\nDimSize = 2 2 1\nElementType = MET_UCHAR\n"
              "HeaderSize = -1\nElementDataFile = skip.raw\n", NULL, 0);
    v = tr_read(ctx, tu_tmp("tail.mhd"), NULL);
    assert_int_equal(((uint8_t *)v->data)[0], 17);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* Offset (or its synonyms Origin, Position) is voxel 0's position in ITK's
 * LPS, with or without a frame; reordering moves it to the new voxel 0. */
static void test_offset(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    unsigned char d[24] = { 0 };
    tr_write2(tu_tmp("off.mha"), "NDims = 3\nDimSize = 2 3 4\nOffset = 1.5 -2 3\n"
              "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n", d, 24);
    vw_volume *v = tr_read(ctx, tu_tmp("off.mha"), NULL);
    assert_string_equal(v->orient.axes, "");
    assert_true(v->origin[0] == 1.5 && v->origin[1] == -2 && v->origin[2] == 3);
    vw_volume_free(v);
    /* ITK's "RAS" is LPI in voxwarp's letters: z reverses, voxel 0 is
     * stored slice 3, 3 slices of 0.5 below */
    tr_write2(tu_tmp("off2.mha"), "NDims = 3\nDimSize = 2 3 4\nOrigin = 1.5 -2 3\n"
              "ElementSpacing = 1 1 0.5\nAnatomicalOrientation = RAS\n"
              "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n", d, 24);
    v = tr_read(ctx, tu_tmp("off2.mha"), NULL);
    assert_string_equal(v->orient.stored, "LPI");
    assert_true(v->origin[0] == 1.5 && v->origin[1] == -2 && v->origin[2] == 1.5);
    vw_volume_free(v);
    tr_write2(tu_tmp("off3.mha"), "NDims = 2\nDimSize = 4 6\nPosition = 5 6\n"
              "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n", d, 24);
    v = tr_read(ctx, tu_tmp("off3.mha"), NULL);
    assert_true(v->origin[0] == 5 && v->origin[1] == 6 && v->origin[2] == 0);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void bad_mha(const char *hdr, size_t data, int status, const char *what)
{
    unsigned char *buf = calloc(1, data + 1);
    tr_write2(tu_tmp("bad.mha"), hdr, buf, data);
    tr_fails(tu_tmp("bad.mha"), NULL, status, what);
    free(buf);
}

static void test_bad_headers(void **state)
{
    (void)state;
    bad_mha("NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n",
            7, VW_ERR_FORMAT, "need 8 bytes, found 7");
    bad_mha("NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n", 0, VW_ERR_FORMAT,
            "ElementDataFile: missing"); /* truncated header */
    bad_mha("NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n", 8, VW_ERR_FORMAT,
            "before ElementDataFile");
    bad_mha("NDims = 3\nDimSize = 2 2 2\nElementType = MET_COMPLEX\nElementDataFile = LOCAL\n",
            8, VW_ERR_FORMAT, "MET_COMPLEX");
    bad_mha("NDims = 3\nDimSize = 2 2 2\nElementType = MET_LONG_LONG\n"
            "ElementDataFile = LOCAL\n", 64, VW_ERR_UNSUPPORTED, "MET_LONG_LONG");
    bad_mha("NDims = 3\nDimSize = 2 0 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n",
            8, VW_ERR_FORMAT, "DimSize");
    bad_mha("NDims = 3\nDimSize = 2 -3 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n",
            8, VW_ERR_FORMAT, "DimSize");
    bad_mha("NDims = 3\nDimSize = 2 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n",
            8, VW_ERR_FORMAT, "DimSize lists 2");
    bad_mha("NDims = 3\nDimSize = 4000000000 4000000000 4000000000\nElementType = MET_UCHAR\n"
            "ElementDataFile = LOCAL\n", 8, VW_ERR_LIMIT, "overflow");
    bad_mha("DimSize = 2 2 2\nElementType = MET_UCHAR\nElementDataFile = LOCAL\n", 8,
            VW_ERR_FORMAT, "NDims: missing");
    bad_mha("NDims = 3\nDimSize = 2 2 2\nElementDataFile = LOCAL\n", 8, VW_ERR_FORMAT,
            "ElementType: missing");
    bad_mha("NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nElementNumberOfChannels = 3\n"
            "ElementDataFile = LOCAL\n", 24, VW_ERR_UNSUPPORTED, "ElementNumberOfChannels");
    bad_mha("NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\nHeaderSize = 100\n"
            "ElementDataFile = LOCAL\n", 8, VW_ERR_FORMAT, "HeaderSize");
    /* wrong magic: no MetaImage key, no other format */
    bad_mha("Hello world\n", 0, VW_ERR_FORMAT, "Key = Value");
}

static void test_bad_spacing(void **state)
{
    (void)state;
    static const char *sp[] = { "1 0 1", "1 -1 1", "nan 1 1" };
    for (int k = 0; k < 3; k++) {
        char hdr[256];
        snprintf(hdr, sizeof hdr, "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
                 "ElementSpacing = %s\nElementDataFile = LOCAL\n", sp[k]);
        bad_mha(hdr, 8, VW_ERR_FORMAT, "ElementSpacing");
    }
}

static void test_missing_data_file_and_corrupt_zlib(void **state)
{
    (void)state;
    tr_write2(tu_tmp("m.mhd"), "NDims = 3\nDimSize = 2 2 2\nElementType = MET_UCHAR\n"
              "ElementDataFile = gone.raw\n", NULL, 0);
    tr_fails(tu_tmp("m.mhd"), NULL, VW_ERR_IO, "gone.raw");
    unsigned char d[4096];
    for (int i = 0; i < 4096; i++)
        d[i] = (unsigned char)(i ^ (i >> 5));
    size_t zn;
    unsigned char *z = tr_deflate(d, sizeof d, 0, &zn);
    z[zn / 2] ^= 0xa5;
    z[zn / 2 + 1] ^= 0x5a;
    const char *h = "NDims = 3\nDimSize = 16 16 16\nElementType = MET_UCHAR\n"
                    "CompressedData = True\nElementDataFile = LOCAL\n";
    tr_write2(tu_tmp("z.mha"), h, z, zn);
    tr_fails(tu_tmp("z.mha"), NULL, VW_ERR_FORMAT, "CompressedData");
    tr_write2(tu_tmp("zt.mha"), h, z, zn / 3);
    tr_fails(tu_tmp("zt.mha"), NULL, VW_ERR_FORMAT, "zt.mha");
    free(z);
    /* 4096 bytes where the header declares 8x8x8 = 512 */
    z = tr_deflate(d, sizeof d, 0, &zn);
    tr_write2(tu_tmp("zm.mha"), "NDims = 3\nDimSize = 8 8 8\nElementType = MET_UCHAR\n"
              "CompressedData = True\nElementDataFile = LOCAL\n", z, zn);
    tr_fails(tu_tmp("zm.mha"), NULL, VW_ERR_FORMAT,
             "CompressedData inflates to more than the 512 bytes the header declares");
    free(z);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_every_type_both_orders),
        cmocka_unit_test(test_data_file_confined),
        cmocka_unit_test(test_header_size_and_2d),
        cmocka_unit_test(test_offset),
        cmocka_unit_test(test_bad_headers),
        cmocka_unit_test(test_bad_spacing),
        cmocka_unit_test(test_missing_data_file_and_corrupt_zlib),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
