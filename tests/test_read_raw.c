/* test_read_raw.c - headerless data, the --raw spec, format detection and
 * dispatch (read.c). */
#include "tu_read.h"

static void test_parse_raw_spec(void **state)
{
    (void)state;
    vw_read_opts o;
    vw_read_opts_init(&o);
    assert_int_equal(vw_read_opts_parse_raw(&o, "256,128,64:i16:big:1024"), VW_OK);
    assert_int_equal(o.raw_dim[0], 256);
    assert_int_equal(o.raw_dim[1], 128);
    assert_int_equal(o.raw_dim[2], 64);
    assert_int_equal(o.raw_type, VW_I16);
    assert_int_equal(o.raw_big_endian, 1);
    assert_int_equal(o.raw_offset, 1024);
    assert_string_equal(o.format, "raw");
    assert_int_equal(vw_read_opts_parse_raw(&o, "2,3,4:float"), VW_OK);
    assert_int_equal(o.raw_type, VW_F32);
    assert_int_equal(o.raw_big_endian, 0);
    assert_int_equal(o.raw_offset, 0);
    assert_int_equal(vw_read_opts_parse_raw(&o, "2,3,4:u8:16"), VW_OK);
    assert_int_equal(o.raw_offset, 16);
    static const char *bad[] = { "", "2,3:u8", "2,3,4", "2,3,4:u9", "0,3,4:u8", "-2,3,4:u8",
                                 "2,3,4,5:u8", "2,3,4:u8:middle", "2,3,4:u8:big:x",
                                 "2,3,4:u8:16:big", "2,3,4:u8:big:1:2", "a,b,c:u8",
                                 "99999999999999999999,1,1:u8" };
    for (size_t k = 0; k < sizeof bad / sizeof bad[0]; k++)
        assert_int_equal(vw_read_opts_parse_raw(&o, bad[k]), VW_ERR_ARG);
}

static void test_read_raw_every_type(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (size_t t = 0; t < TR_NTYPES; t++)
        for (int big = 0; big < 2; big++) {
            vw_volume *v = tr_pattern(ctx, tr_types[t], 3, 4, 5);
            size_t n;
            unsigned char *raw = tr_bytes(v, big, &n);
            tr_write2(tu_tmp("a.raw"), "0123456789", raw, n);
            vw_read_opts o;
            vw_read_opts_init(&o);
            char spec[64];
            snprintf(spec, sizeof spec, "3,4,5:%s:%s:10", vw_type_name(tr_types[t]),
                     big ? "big" : "little");
            assert_int_equal(vw_read_opts_parse_raw(&o, spec), VW_OK);
            o.spacing_set = 1;
            o.spacing[0] = 0.5, o.spacing[1] = 1, o.spacing[2] = 2;
            vw_volume *back = tr_read(ctx, tu_tmp("a.raw"), &o);
            tr_same_voxels(v, back);
            assert_true(back->spacing[2] == 2);
            assert_string_equal(back->format, "raw");
            vw_volume_free(back);
            vw_volume_free(v);
            free(raw);
        }
    vw_ctx_free(ctx);
}

static void test_raw_errors(void **state)
{
    (void)state;
    unsigned char d[100] = { 0 };
    tu_write(tu_tmp("b.raw"), d, sizeof d);
    vw_read_opts o;
    vw_read_opts_init(&o);
    assert_int_equal(vw_read_opts_parse_raw(&o, "5,5,5:u8"), VW_OK);
    tr_fails(tu_tmp("b.raw"), &o, VW_ERR_FORMAT, "need 125 bytes after offset 0, found 100");
    assert_int_equal(vw_read_opts_parse_raw(&o, "2,2,2:u8:200"), VW_OK);
    tr_fails(tu_tmp("b.raw"), &o, VW_ERR_FORMAT, "past the end");
    /* each size fits a 32-bit size_t, the product overflows a 64-bit one */
    assert_int_equal(vw_read_opts_parse_raw(&o, "4294967295,4294967295,2:u16"), VW_OK);
    tr_fails(tu_tmp("b.raw"), &o, VW_ERR_LIMIT, "overflow");
    vw_read_opts_init(&o);
    o.format = "raw"; /* no dimensions given */
    tr_fails(tu_tmp("b.raw"), &o, VW_ERR_ARG, "--raw");
    vw_read_opts_init(&o);
    tr_fails(tu_tmp("b.raw"), &o, VW_ERR_FORMAT, "unknown format");
    o.format = "bogus";
    tr_fails(tu_tmp("b.raw"), &o, VW_ERR_ARG, "unknown format 'bogus'");
    assert_int_equal(vw_read_opts_parse_raw(&o, "2,2,2:u8"), VW_OK);
    o.spacing_set = 1;
    o.spacing[1] = -1;
    tr_fails(tu_tmp("b.raw"), &o, VW_ERR_ARG, "spacing override");
    tr_fails(tu_tmp("no-such-file.raw"), NULL, VW_ERR_IO, "no-such-file.raw");
}

/* Magic bytes win over the extension; the extension decides otherwise;
 * --format forces a reader. */
static void test_detection(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = tr_pattern(ctx, VW_U8, 2, 2, 2), *back;
    assert_int_equal(vw_volume_write_nrrd(ctx, v, tu_tmp("nrrd.mrc"), 0), VW_OK);
    back = tr_read(ctx, tu_tmp("nrrd.mrc"), NULL);
    assert_string_equal(back->format, "nrrd");
    vw_volume_free(back);
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.format = "mrc";
    tr_fails(tu_tmp("nrrd.mrc"), &o, VW_ERR_FORMAT, "MRC");
    assert_string_equal(vw_format_detect("NRRD0004\n", 9, NULL), "nrrd");
    assert_string_equal(vw_format_detect("NDims = 3\n", 10, "x.bin"), "meta");
    assert_string_equal(vw_format_detect("xx", 2, "a.MHA"), "meta");
    assert_string_equal(vw_format_detect("xx", 2, "a.nii.gz"), "nifti");
    assert_string_equal(vw_format_detect("xx", 2, "a.ccp4"), "mrc");
    assert_null(vw_format_detect("xx", 2, "a.txt"));
    assert_null(vw_format_detect("", 0, NULL));
    /* the same file from memory */
    FILE *fp = fopen(tu_tmp("nrrd.mrc"), "rb");
    char buf[4096];
    size_t n = fread(buf, 1, sizeof buf, fp);
    fclose(fp);
    assert_int_equal(vw_volume_read_mem(ctx, &back, buf, n, NULL, NULL), VW_OK);
    tr_same_voxels(v, back);
    vw_volume_free(back);
    vw_volume_free(v);
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* Every shared sample read from memory, each prefix of its first 2 KiB
 * and a few corrupted copies: errors or volumes, never a crash (the
 * sanitizer run checks the memory accesses). */
static void test_prefixes_of_real_files(void **state)
{
    (void)state;
    static const char *names[] = { "brainsmall.den", "5i55_tiny.ccp4", "EMD-3001.map",
                                   "ch2.nii.gz" };
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_warning_handler(ctx, NULL, NULL);
    for (size_t f = 0; f < sizeof names / sizeof names[0]; f++) {
        FILE *fp = fopen(tu_data(names[f]), "rb");
        assert_non_null(fp);
        static unsigned char buf[4096];
        size_t n = fread(buf, 1, sizeof buf, fp);
        fclose(fp);
        for (size_t len = 0; len <= n; len += len < 1100 ? 1 : 97) {
            vw_volume *v;
            if (vw_volume_read_mem(ctx, &v, buf, len, names[f], NULL) == VW_OK)
                vw_volume_free(v);
        }
        for (size_t k = 0; k < 200; k++) {
            unsigned char save = buf[(k * 7919) % n];
            buf[(k * 7919) % n] ^= (unsigned char)(1 + k);
            vw_volume *v;
            if (vw_volume_read_mem(ctx, &v, buf, n, names[f], NULL) == VW_OK)
                vw_volume_free(v);
            buf[(k * 7919) % n] = save;
        }
    }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_parse_raw_spec),  cmocka_unit_test(test_read_raw_every_type),
        cmocka_unit_test(test_raw_errors),      cmocka_unit_test(test_detection),
        cmocka_unit_test(test_prefixes_of_real_files),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
