/* test_read_formats.c - the registry of volume formats (formats.c): one
 * table that detection, --format, its error and the help texts use. */
#include "tu_read.h"

#include "read_internal.h"

/* Every name and alias resolves to its own row, no name is taken twice,
 * and the public list agrees with the table. */
static void test_names_and_aliases(void **state)
{
    (void)state;
    size_t n = 0;
    while (vw_format_name(n))
        n++;
    assert_non_null(vw__format_at(n - 1));
    assert_null(vw__format_at(n));
    assert_null(vw_format_about(n));
    for (size_t i = 0; i < n; i++) {
        const vw__format *f = vw__format_at(i);
        assert_string_equal(vw_format_name(i), f->name);
        assert_non_null(vw_format_about(i));
        assert_true(f->read_buf || f->read_path);
        assert_ptr_equal(vw__format_find(f->name), f);
        char up[32];
        snprintf(up, sizeof up, "%s", f->name);
        up[0] = (char)(up[0] - 'a' + 'A');
        assert_string_equal(vw_format_canonical(up), f->name);
        char words[128];
        snprintf(words, sizeof words, "%s", f->aliases);
        for (char *w = strtok(words, " "); w; w = strtok(NULL, " ")) {
            assert_ptr_equal(vw__format_find(w), f);
            assert_string_equal(vw_format_canonical(w), f->name);
        }
        for (size_t j = 0; j < i; j++)
            assert_true(strcmp(f->name, vw__format_at(j)->name) != 0);
        /* help texts say which formats need the plugin, and name the
         * first extension the row claims */
        if (f->flags & VW__FMT_OIIO)
            assert_non_null(strstr(f->about, "OpenImageIO"));
        if (f->exts[0]) {
            char ext[16] = ".";
            size_t k = strcspn(f->exts, " ");
            memcpy(ext + 1, f->exts, k);
            ext[k + 1] = 0;
            assert_non_null(strstr(f->about, ext));
        }
    }
    static const char *accepted[] = { "nrrd", "nii", "mhd", "mha", "metaimage", "ccp4", "map",
                                      "dcm", "tif", "stack", "dicom", "tiff", "vdb",
                                      "multipage", "openvdb", "raw", "den" };
    for (size_t k = 0; k < sizeof accepted / sizeof accepted[0]; k++)
        assert_non_null(vw_format_canonical(accepted[k]));
    assert_string_equal(vw_format_canonical("multipage"), "tiff");
    assert_null(vw_format_canonical("bogus"));
    assert_null(vw_format_canonical(""));
    assert_null(vw_format_canonical("nrr"));
    assert_null(vw_format_canonical(NULL));
}

/* The list holds every name and alias, and reports its full length when
 * the buffer is short (like snprintf). */
static void test_list(void **state)
{
    (void)state;
    char list[512], small[8];
    size_t len = vw_format_list(list, sizeof list);
    assert_int_equal(len, strlen(list));
    assert_int_equal(vw_format_list(small, sizeof small), len);
    assert_int_equal(strlen(small), sizeof small - 1);
    assert_int_equal(vw_format_list(NULL, 0), len);
    assert_true(strncmp(list, "nrrd, nifti (nii), ", 19) == 0);
    const vw__format *f;
    for (size_t i = 0; (f = vw__format_at(i)) != NULL; i++) {
        assert_non_null(strstr(list, f->name));
        char words[128];
        snprintf(words, sizeof words, "%s", f->aliases);
        for (char *w = strtok(words, " "); w; w = strtok(NULL, " "))
            assert_non_null(strstr(list, w));
    }
}

/* Detection order is the table's: magic first, in row order (an MRC
 * header whose first bytes also look like a MetaImage key would not be
 * MetaImage, and a MetaImage header with "MAP" at 208 is MRC), then
 * extensions, then gzip for NIfTI. */
static void test_detection_order(void **state)
{
    (void)state;
    static unsigned char b[1024];
    memset(b, ' ', sizeof b);
    memcpy(b, "NDims = 3\n", 10);
    assert_string_equal(vw_format_detect(b, sizeof b, "x.nrrd"), "meta");
    memcpy(b + 208, "MAP", 3);
    assert_string_equal(vw_format_detect(b, sizeof b, "x.mha"), "mrc");
    assert_string_equal(vw_format_detect(b, 1023, "x.mha"), "meta");
    static const unsigned char gz[] = { 0x1f, 0x8b, 8, 0 };
    assert_string_equal(vw_format_detect(gz, sizeof gz, NULL), "nifti");
    assert_string_equal(vw_format_detect(gz, sizeof gz, "a.gz"), "nifti");
    assert_string_equal(vw_format_detect(gz, sizeof gz, "a.mrc"), "mrc");
    assert_string_equal(vw_format_detect("xx", 2, "A.NHDR"), "nrrd");
    assert_string_equal(vw_format_detect("xx", 2, "a.rec"), "mrc");
    assert_string_equal(vw_format_detect("xx", 2, "a.den"), "den");
    assert_string_equal(vw_format_detect("xx", 2, ".nii"), "nifti");
    /* path readers are never detected from bytes alone */
    assert_null(vw_format_detect("xx", 2, "a.png"));
    assert_null(vw_format_detect("xx", 2, "a.tif"));
    assert_null(vw_format_detect("xx", 2, "nrrd"));
    /* DICOM's probe */
    memset(b, 0, 132);
    memcpy(b + 128, "DICM", 4);
    assert_true(vw__dicom_probe(b, 132));
    assert_false(vw__dicom_probe(b, 131));
}

/* An unknown --format is an argument error naming every accepted name,
 * before the file is opened (a missing file does not hide it); a path
 * reader forced on bytes in memory says why it cannot. */
static void test_forced_format_errors(void **state)
{
    (void)state;
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.format = "bogus";
    tr_fails(tu_tmp("missing.nrrd"), &o, VW_ERR_ARG, "unknown format 'bogus' (known: nrrd, ");
    tr_fails(tu_tmp("missing.nrrd"), &o, VW_ERR_ARG, "vdb (openvdb), dicom (dcm), stack)");
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *v = (vw_volume *)1;
    assert_int_equal(vw_volume_read_mem(ctx, &v, "NRRD", 4, "m", &o), VW_ERR_ARG);
    assert_null(v);
    assert_non_null(strstr(vw_ctx_error(ctx), "unknown format 'bogus' (known: "));
    o.format = "Stack";
    assert_int_equal(vw_volume_read_mem(ctx, &v, "NRRD", 4, "m", &o), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "m: the stack reader needs a file or folder"));
    /* bytes nothing recognizes: the message names the formats probed */
    assert_int_equal(vw_volume_read_mem(ctx, &v, "hello", 5, "m", NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "unknown format (not NRRD, NIfTI-1, MRC/CCP4, "
                                              "MetaImage or VolPack .den; use --format"));
    tu_ctx_done(ctx);
}

/* Aliases reach the same reader as the name: a NRRD file forced through
 * "NRRD" and a MetaImage header through "mhd"; the volume records the
 * row's name. */
static void test_forced_alias(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *v = tr_pattern(ctx, VW_U8, 2, 3, 2), *back;
    assert_int_equal(vw_volume_write_nrrd(ctx, v, tu_tmp("a.bin"), 0), VW_OK);
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.format = "NRRD";
    back = tr_read(ctx, tu_tmp("a.bin"), &o);
    tr_same_voxels(v, back);
    assert_string_equal(back->format, "nrrd");
    vw_volume_free(back);
    static const char mhd[] = "NDims = 3\nDimSize = 2 3 2\nElementType = MET_UCHAR\n"
                              "ElementDataFile = LOCAL\n";
    unsigned char buf[sizeof mhd - 1 + 12];
    memcpy(buf, mhd, sizeof mhd - 1);
    memcpy(buf + sizeof mhd - 1, v->data, 12);
    tu_write(tu_tmp("m.dat"), buf, sizeof buf);
    o.format = "mhd";
    back = tr_read(ctx, tu_tmp("m.dat"), &o);
    assert_string_equal(back->format, "meta");
    assert_memory_equal(back->data, v->data, 12);
    vw_volume_free(back);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* Path detection, in table order: a folder or a pattern that is not a file
 * is a stack; DICOM is claimed by its preamble before the slice
 * extensions, but only for files that exist (a missing .dcm gets the plain
 * file error); a missing slice name is the stack's. */
static void test_path_detection(void **state)
{
    (void)state;
    unsigned char d[200] = { 0 };
    memcpy(d + 128, "DICM", 4);
    tu_write(tu_tmp("dicom.png"), d, sizeof d);
    tr_fails(tu_tmp("dicom.png"), NULL, VW_ERR_UNSUPPORTED, "transfer syntax");
    tu_write(tu_tmp("dicom.bin"), d, sizeof d);
    tr_fails(tu_tmp("dicom.bin"), NULL, VW_ERR_UNSUPPORTED, "transfer syntax");
    tr_fails(tu_tmp("gone.dcm"), NULL, VW_ERR_IO, "No such file or directory");
    tr_fails(tu_tmp("gone.png"), NULL, VW_ERR_IO, "no such file or folder");
    tr_fails(tu_tmp("s_%03d.png"), NULL, VW_ERR_IO, "tried numbers 0 and 1");
    tr_fails(tu_mkdir("empty"), NULL, VW_ERR_IO, "no image files there");
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.format = "DCM";
    tr_fails(tu_tmp("dicom.bin"), &o, VW_ERR_UNSUPPORTED, "transfer syntax");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_names_and_aliases),   cmocka_unit_test(test_list),
        cmocka_unit_test(test_detection_order),     cmocka_unit_test(test_forced_format_errors),
        cmocka_unit_test(test_forced_alias),        cmocka_unit_test(test_path_detection),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
