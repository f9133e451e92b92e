/* test_stack.c - slice stacks (folder, glob, printf pattern; natural
 * order), color slices, multi-page TIFF, and the minimal build's errors.
 * Every file is written by the test: PNG with vw_png_write, TIFF byte by
 * byte (uncompressed strips, TIFF 6.0 baseline). */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "read_internal.h"
#include "vw_oiio.h"

/* The value slice k of a test stack holds at pixel (x, y). */
static unsigned value(int x, int y, int k, int depth)
{
    unsigned v = (unsigned)(x * 7 + y * 13 + k * 29);
    return depth == 16 ? v * 251u + 3u : v & 0xFFu;
}

static void write_png(vw_ctx *ctx, const char *path, int w, int h, int channels, int depth,
                      int k)
{
    vw_image *img;
    assert_int_equal(vw_image_new(ctx, &img, w, h, channels, depth), VW_OK);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int c = 0; c < channels; c++) {
                unsigned v = value(x, y, k, depth) + (unsigned)c * 5u;
                size_t n = (size_t)x * channels + c;
                if (depth == 16)
                    ((uint16_t *)((char *)img->data + y * img->stride))[n] = (uint16_t)v;
                else
                    ((uint8_t *)img->data + y * img->stride)[n] = (uint8_t)v;
            }
    assert_int_equal(vw_png_write(ctx, path, img, 1), VW_OK);
    vw_image_free(img);
}

static const char *path_in(const char *dir, const char *name)
{
    static char buf[4096];
    snprintf(buf, sizeof buf, "%s/%s", dir, name);
    return buf;
}

static void check_stack(const vw_volume *v, int w, int h, const int *ks, int n, int depth)
{
    assert_int_equal(v->dim[0], w);
    assert_int_equal(v->dim[1], h);
    assert_int_equal(v->dim[2], n);
    assert_int_equal(v->type, depth == 16 ? VW_U16 : VW_U8);
    for (int k = 0; k < n; k++)
        for (int y = 0; y < h; y++)
            for (int x = 0; x < w; x++)
                assert_int_equal((unsigned)vw_volume_get(v, x, y, k),
                                 value(x, y, ks[k], depth));
}

static void test_natural_order(void **state)
{
    (void)state;
    assert_true(vw__natcmp("img2.png", "img10.png") < 0);
    assert_true(vw__natcmp("img10.png", "img2.png") > 0);
    assert_true(vw__natcmp("img002.png", "img10.png") < 0);
    assert_true(vw__natcmp("a9b3", "a9b12") < 0);
    assert_true(vw__natcmp("slice", "slice1") < 0);
    assert_int_equal(vw__natcmp("x7", "x7"), 0);
    /* the same value with more leading zeros sorts after, never equal */
    assert_true(vw__natcmp("x7", "x007") < 0);
}

/* Folder of PNG slices named so that byte order would be wrong: natural
 * order must give slices 1, 2, 10; a non-image file is ignored. */
static void test_png_folder_natural_order(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("pngdir");
    int ks[3] = { 1, 2, 10 };
    for (int i = 0; i < 3; i++) {
        char name[32];
        snprintf(name, sizeof name, "img%d.png", ks[i]);
        write_png(ctx, path_in(dir, name), 16, 12, 1, 8, ks[i]);
    }
    tu_write(path_in(dir, "notes.txt"), "x", 1);
    vw_volume *v;
    assert_int_equal(vw_stack_read(ctx, &v, dir, NULL), VW_OK);
    check_stack(v, 16, 12, ks, 3, 8);
    assert_string_equal(v->format, "stack");
    assert_true(v->spacing[0] == 1 && v->spacing[1] == 1 && v->spacing[2] == 1);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

static void test_png16_pattern_and_glob(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("png16");
    int ks[4] = { 0, 1, 2, 3 };
    for (int i = 0; i < 4; i++) {
        char name[32];
        snprintf(name, sizeof name, "s_%03d.png", i);
        write_png(ctx, path_in(dir, name), 9, 7, 1, 16, i);
    }
    vw_stack_opts o;
    vw_stack_opts_init(&o);
    o.spacing[2] = 2.5;
    vw_volume *v;
    assert_int_equal(vw_stack_read(ctx, &v, path_in(dir, "s_%03d.png"), &o), VW_OK);
    check_stack(v, 9, 7, ks, 4, 16);
    assert_true(v->spacing[2] == 2.5 && v->spacing[0] == 1.0);
    vw_volume_free(v);
    assert_int_equal(vw_stack_read(ctx, &v, path_in(dir, "s_*.png"), NULL), VW_OK);
    check_stack(v, 9, 7, ks, 4, 16);
    vw_volume_free(v);
    /* two conversions are refused */
    assert_int_equal(vw_stack_read(ctx, &v, path_in(dir, "s_%d_%d.png"), NULL), VW_ERR_ARG);
    tu_ctx_done(ctx);
}

static void test_color_slices(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("rgb");
    write_png(ctx, path_in(dir, "c1.png"), 5, 4, 3, 8, 1);
    write_png(ctx, path_in(dir, "c2.png"), 5, 4, 3, 8, 2);
    vw_volume *v;
    assert_int_equal(vw_stack_read(ctx, &v, dir, NULL), VW_OK);
    for (int k = 0; k < 2; k++)
        for (int y = 0; y < 4; y++)
            for (int x = 0; x < 5; x++) {
                double r = (uint8_t)value(x, y, k + 1, 8);
                double g = (uint8_t)(value(x, y, k + 1, 8) + 5);
                double b = (uint8_t)(value(x, y, k + 1, 8) + 10);
                long want = lround(0.2126 * r + 0.7152 * g + 0.0722 * b);
                assert_int_equal((long)vw_volume_get(v, x, y, k), want);
            }
    vw_volume_free(v);
    vw_stack_opts o;
    vw_stack_opts_init(&o);
    o.channel = 3; /* blue */
    assert_int_equal(vw_stack_read(ctx, &v, dir, &o), VW_OK);
    assert_int_equal((int)vw_volume_get(v, 2, 3, 1), (uint8_t)(value(2, 3, 2, 8) + 10));
    vw_volume_free(v);
    o.channel = 4;
    assert_int_equal(vw_stack_read(ctx, &v, dir, &o), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "channel 4"));
    tu_ctx_done(ctx);
}

static void test_mixed_sizes_rejected(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("mixed");
    write_png(ctx, path_in(dir, "m1.png"), 8, 8, 1, 8, 0);
    write_png(ctx, path_in(dir, "m2.png"), 8, 8, 1, 8, 1);
    write_png(ctx, path_in(dir, "m3.png"), 8, 7, 1, 8, 2);
    vw_volume *v = (vw_volume *)1;
    assert_int_equal(vw_stack_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_null(v);
    assert_non_null(strstr(vw_ctx_error(ctx), "m3.png"));
    assert_non_null(strstr(vw_ctx_error(ctx), "8x7"));
    /* a different sample depth is a mismatch too */
    write_png(ctx, path_in(dir, "m3.png"), 8, 8, 1, 16, 2);
    assert_int_equal(vw_stack_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "u16"));
    tu_ctx_done(ctx);
}

static void test_missing_stack(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *v;
    assert_int_equal(vw_stack_read(ctx, &v, tu_tmp("none_%04d.png"), NULL), VW_ERR_IO);
    assert_non_null(strstr(vw_ctx_error(ctx), "none_0001.png"));
    assert_int_equal(vw_stack_read(ctx, &v, tu_tmp("nothing*.png"), NULL), VW_ERR_IO);
    const char *dir = tu_mkdir("empty");
    assert_int_equal(vw_stack_read(ctx, &v, dir, NULL), VW_ERR_IO);
    assert_non_null(strstr(vw_ctx_error(ctx), "no image files"));
    tu_ctx_done(ctx);
}

/* ---- multi-page TIFF, written byte by byte ---- */

static void put16(unsigned char *p, unsigned v) { p[0] = v & 0xFF; p[1] = (v >> 8) & 0xFF; }
static void put32(unsigned char *p, uint32_t v)
{
    for (int i = 0; i < 4; i++)
        p[i] = (v >> (8 * i)) & 0xFF;
}

/* pages x (w*h) samples of `bits` (8 or 16), signed if sformat == 2;
 * resolution `dpcm` pixels per cm in x and 2 * dpcm in y (0: unit none) */
static void write_tiff_res(const char *path, int w, int h, int pages, int bits, int sformat,
                           int (*val)(int x, int y, int k), unsigned dpcm)
{
    enum { NTAGS = 13 };
    size_t npix = (size_t)w * h, bps = (size_t)bits / 8, ifd = 2 + NTAGS * 12 + 4 + 16;
    size_t page = npix * bps + ifd, size = 8 + page * pages;
    unsigned char *f = calloc(1, size);
    assert_non_null(f);
    memcpy(f, "II*\0", 4);
    put32(f + 4, 8 + (uint32_t)(npix * bps));
    for (int k = 0; k < pages; k++) {
        size_t data = 8 + page * k, dir = data + npix * bps, rat = dir + ifd - 16;
        for (size_t n = 0; n < npix; n++) {
            int v = val((int)(n % w), (int)(n / w), k);
            if (bits == 8)
                f[data + n] = (unsigned char)v;
            else
                put16(f + data + 2 * n, (unsigned)v & 0xFFFF);
        }
        /* XResolution and YResolution are RATIONALs stored after the IFD */
        put32(f + rat, dpcm ? dpcm : 1);
        put32(f + rat + 4, 1);
        put32(f + rat + 8, dpcm ? 2 * dpcm : 1);
        put32(f + rat + 12, 1);
        static const unsigned tags[NTAGS] = { 256, 257, 258, 259, 262, 273, 277,
                                              278, 279, 282, 283, 296, 339 };
        static const unsigned types[NTAGS] = { 4, 4, 3, 3, 3, 4, 3, 3, 4, 5, 5, 3, 3 };
        uint32_t vals[NTAGS] = { (uint32_t)w, (uint32_t)h, (uint32_t)bits, 1, 1,
                                 (uint32_t)data, 1, (uint32_t)h, (uint32_t)(npix * bps),
                                 (uint32_t)rat, (uint32_t)rat + 8, dpcm ? 3 : 1,
                                 (uint32_t)sformat };
        unsigned char *p = f + dir;
        put16(p, NTAGS);
        for (int t = 0; t < NTAGS; t++) {
            unsigned char *e = p + 2 + 12 * t;
            put16(e, tags[t]);
            put16(e + 2, types[t]);
            put32(e + 4, 1);
            if (types[t] == 3)
                put16(e + 8, vals[t]);
            else
                put32(e + 8, vals[t]);
        }
        put32(p + 2 + NTAGS * 12, k + 1 < pages ? (uint32_t)(dir + ifd + npix * bps) : 0);
    }
    tu_write(path, f, size);
    free(f);
}

static void write_tiff(const char *path, int w, int h, int pages, int bits, int sformat,
                       int (*val)(int x, int y, int k))
{
    write_tiff_res(path, w, h, pages, bits, sformat, val, 0);
}

static int tiff_val8(int x, int y, int k) { return (x * 3 + y * 11 + k * 40) & 0xFF; }
static int tiff_val16s(int x, int y, int k) { return x * 300 - y * 700 + k * 1000 - 2000; }

static void test_multipage_tiff(void **state)
{
    (void)state;
    if (!vw_have_oiio()) /* test_without_oiio checks that build */
        tu_skip("needs OpenImageIO (built with OIIO=0 or no plugin found)");
    vw_ctx *ctx = tu_ctx_new();
    const char *path = tu_tmp("pages.tif");
    write_tiff(path, 11, 6, 5, 8, 1, tiff_val8);
    vw_volume *v;
    assert_int_equal(vw_multipage_read(ctx, &v, path, NULL), VW_OK);
    assert_int_equal(v->dim[0], 11);
    assert_int_equal(v->dim[1], 6);
    assert_int_equal(v->dim[2], 5);
    assert_int_equal(v->type, VW_U8);
    for (int k = 0; k < 5; k++)
        for (int y = 0; y < 6; y++)
            for (int x = 0; x < 11; x++)
                assert_int_equal((int)vw_volume_get(v, x, y, k), tiff_val8(x, y, k));
    vw_volume_free(v);
    path = tu_tmp("pages16.tif");
    write_tiff(path, 4, 3, 3, 16, 2, tiff_val16s);
    assert_int_equal(vw_multipage_read(ctx, &v, path, NULL), VW_OK);
    assert_int_equal(v->type, VW_I16);
    assert_int_equal(v->dim[2], 3);
    for (int k = 0; k < 3; k++)
        for (int y = 0; y < 3; y++)
            for (int x = 0; x < 4; x++)
                assert_int_equal((int)vw_volume_get(v, x, y, k), tiff_val16s(x, y, k));
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* Pixel size from TIFF resolution (pixels per cm -> mm); the slice
 * distance is not in a plain TIFF: the caller's, else 1. */
static void test_tiff_resolution_spacing(void **state)
{
    (void)state;
    if (!vw_have_oiio())
        tu_skip("needs OpenImageIO (built with OIIO=0 or no plugin found)");
    vw_ctx *ctx = tu_ctx_new();
    const char *path = tu_tmp("res.tif");
    write_tiff_res(path, 4, 4, 2, 8, 1, tiff_val8, 20); /* 20 and 40 px/cm */
    vw_volume *v;
    assert_int_equal(vw_multipage_read(ctx, &v, path, NULL), VW_OK);
    assert_true(fabs(v->spacing[0] - 0.5) < 1e-6);
    assert_true(fabs(v->spacing[1] - 0.25) < 1e-6);
    assert_true(v->spacing[2] == 1.0);
    vw_volume_free(v);
    vw_stack_opts o;
    vw_stack_opts_init(&o);
    o.spacing[0] = 2;
    o.spacing[2] = 3;
    assert_int_equal(vw_multipage_read(ctx, &v, path, &o), VW_OK);
    assert_true(v->spacing[0] == 2 && fabs(v->spacing[1] - 0.25) < 1e-6 && v->spacing[2] == 3);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* A TIFF stack (one file per slice) goes through OpenImageIO too. */
static void test_tiff_folder(void **state)
{
    (void)state;
    if (!vw_have_oiio())
        tu_skip("needs OpenImageIO (built with OIIO=0 or no plugin found)");
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("tifdir");
    char p[4096];
    snprintf(p, sizeof p, "%s/b.tif", dir);
    write_tiff(p, 4, 4, 1, 8, 1, tiff_val8);
    snprintf(p, sizeof p, "%s/a.tif", dir);
    write_tiff(p, 4, 4, 2, 8, 1, tiff_val8);
    vw_volume *v;
    assert_int_equal(vw_stack_read(ctx, &v, dir, NULL), VW_OK);
    assert_int_equal(v->dim[2], 2);
    assert_int_equal((int)vw_volume_get(v, 3, 2, 1), tiff_val8(3, 2, 0));
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* vw_volume_read dispatches folders, patterns and image files here. */
static void test_volume_read_hook(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("hook");
    int ks[2] = { 0, 1 };
    write_png(ctx, path_in(dir, "h0.png"), 6, 5, 3, 8, 0);
    write_png(ctx, path_in(dir, "h1.png"), 6, 5, 3, 8, 1);
    vw_read_opts ro;
    vw_read_opts_init(&ro);
    ro.channel = 1;
    vw_volume *v;
    assert_int_equal(vw_volume_read(ctx, &v, dir, &ro), VW_OK);
    check_stack(v, 6, 5, ks, 2, 8);
    vw_volume_free(v);
    ro.spacing_set = 1;
    ro.spacing[2] = 3;
    assert_int_equal(vw_volume_read(ctx, &v, path_in(dir, "h%d.png"), &ro), VW_OK);
    check_stack(v, 6, 5, ks, 2, 8);
    assert_true(v->spacing[2] == 3);
    vw_volume_free(v);
    /* one PNG file is a one-slice volume */
    assert_int_equal(vw_volume_read(ctx, &v, path_in(dir, "h1.png"), &ro), VW_OK);
    check_stack(v, 6, 5, ks + 1, 1, 8);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* OpenVDB through OpenImageIO's dense access (tests/data/tiny.vdb, made
 * by tests/data/make_tiny_vdb.py): the active bounding box, not the
 * tile-padded data window, with the grid's voxel size as spacing. */
static void test_openvdb_dense(void **state)
{
    (void)state;
    if (!vw_have_oiio())
        tu_skip("needs OpenImageIO (built with OIIO=0 or no plugin found)");
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *v;
    assert_int_equal(vw_volume_read(ctx, &v, tu_data("tiny.vdb"), NULL), VW_OK);
    assert_int_equal(v->dim[0], 5);
    assert_int_equal(v->dim[1], 4);
    assert_int_equal(v->dim[2], 3);
    assert_int_equal(v->type, VW_F32);
    assert_true(v->spacing[0] == 0.5 && v->spacing[2] == 0.5);
    for (int k = 0; k < 3; k++)
        for (int j = 0; j < 4; j++)
            for (int i = 0; i < 5; i++)
                assert_true(vw_volume_get(v, i, j, k) == 1 + i + 10 * j + 100 * k);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

static void test_without_oiio(void **state)
{
    (void)state;
    if (vw_have_oiio())
        tu_skip("OpenImageIO present: only a build without it checks these messages");
    vw_ctx *ctx = tu_ctx_new();
    const char *path = tu_tmp("x.tif");
    write_tiff(path, 4, 4, 2, 8, 1, tiff_val8);
    vw_volume *v;
    assert_int_equal(vw_multipage_read(ctx, &v, path, NULL), VW_ERR_UNSUPPORTED);
    assert_non_null(strstr(vw_ctx_error(ctx), "built without OpenImageIO"));
    assert_int_equal(vw_stack_read(ctx, &v, path, NULL), VW_ERR_UNSUPPORTED);
    assert_non_null(strstr(vw_ctx_error(ctx), "built without OpenImageIO"));
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_natural_order),
        cmocka_unit_test(test_png_folder_natural_order),
        cmocka_unit_test(test_png16_pattern_and_glob),
        cmocka_unit_test(test_color_slices),
        cmocka_unit_test(test_mixed_sizes_rejected),
        cmocka_unit_test(test_missing_stack),
        cmocka_unit_test(test_multipage_tiff),
        cmocka_unit_test(test_tiff_resolution_spacing),
        cmocka_unit_test(test_tiff_folder),
        cmocka_unit_test(test_volume_read_hook),
        cmocka_unit_test(test_openvdb_dense),
        cmocka_unit_test(test_without_oiio),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
