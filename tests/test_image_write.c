/* test_image_write.c - output by extension (PNG, TIFF 8/16, EXR float,
 * JPEG) and animated GIF.  Files are read back with vw_png_read or through
 * OpenImageIO (vw_multipage_read); the GIF's frame delay is read from the
 * file's bytes (Graphic Control Extension, GIF89a). */
#include "testutil.h"

#include <ctype.h>

#include <dirent.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "vw_internal.h"
#include "vw_oiio.h"

static unsigned sample(int x, int y, int c, int depth)
{
    unsigned v = (unsigned)(x * 9 + y * 4 + c * 60);
    return depth == 16 ? v * 257u + 1u : v & 0xFF;
}

static vw_image *make_image(vw_ctx *ctx, int w, int h, int channels, int depth)
{
    vw_image *img;
    assert_int_equal(vw_image_new(ctx, &img, w, h, channels, depth), VW_OK);
    for (int y = 0; y < h; y++)
        for (int x = 0; x < w; x++)
            for (int c = 0; c < channels; c++) {
                size_t n = (size_t)x * channels + c;
                if (depth == 16)
                    ((uint16_t *)((char *)img->data + y * img->stride))[n] =
                        (uint16_t)sample(x, y, c, 16);
                else
                    ((uint8_t *)img->data + y * img->stride)[n] = (uint8_t)sample(x, y, c, 8);
            }
    return img;
}

/* Files in the folder whose name starts with `prefix` (temporary files
 * left behind would show up here). */
static int count_files(const char *dir, const char *prefix)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        n += strncmp(e->d_name, prefix, strlen(prefix)) == 0;
    closedir(d);
    return n;
}

static void test_png_by_extension(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img = make_image(ctx, 10, 7, 3, 16), *back;
    const char *path = tu_tmp("out.PNG");
    assert_int_equal(vw_image_write(ctx, path, img, NULL), VW_OK);
    assert_int_equal(vw_png_read(ctx, &back, path), VW_OK);
    assert_int_equal(back->depth, 16);
    assert_int_equal(back->channels, 3);
    for (int y = 0; y < 7; y++)
        assert_memory_equal((char *)back->data + y * back->stride,
                            (char *)img->data + y * img->stride, 10 * 3 * 2);
    vw_image_free(back);
    vw_image_free(img);
    tu_ctx_done(ctx);
}

static void test_bad_names(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img = make_image(ctx, 4, 4, 1, 8);
    assert_int_equal(vw_image_write(ctx, tu_tmp("noext"), img, NULL), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "extension"));
    int st = vw_image_write(ctx, tu_tmp("bad.nosuchformat"), img, NULL);
    assert_int_equal(st, VW_ERR_UNSUPPORTED);
    assert_int_equal(count_files(tu_tmpdir(), "bad.nosuchformat"), 0);
    assert_int_equal(vw_image_write(ctx, tu_tmp("missing/dir/x.png"), img, NULL), VW_ERR_IO);
    vw_image_free(img);
    tu_ctx_done(ctx);
}

/* TIFF keeps 8 and 16 bits exactly (read back through OpenImageIO). */
static void test_tiff_8_and_16(void **state)
{
    (void)state;
    if (!vw_have_oiio())
        tu_skip("needs OpenImageIO (built with OIIO=0 or no plugin found)");
    vw_ctx *ctx = tu_ctx_new();
    for (int depth = 8; depth <= 16; depth += 8) {
        vw_image *img = make_image(ctx, 12, 5, 1, depth);
        const char *path = tu_tmp(depth == 8 ? "o8.tif" : "o16.tiff");
        assert_int_equal(vw_image_write(ctx, path, img, NULL), VW_OK);
        vw_volume *v;
        assert_int_equal(vw_multipage_read(ctx, &v, path, NULL), VW_OK);
        assert_int_equal(v->type, depth == 8 ? VW_U8 : VW_U16);
        assert_int_equal(v->dim[2], 1);
        for (int y = 0; y < 5; y++)
            for (int x = 0; x < 12; x++)
                assert_int_equal((unsigned)vw_volume_get(v, x, y, 0), sample(x, y, 0, depth));
        vw_volume_free(v);
        vw_image_free(img);
    }
    tu_ctx_done(ctx);
}

/* EXR stores float: 16-bit samples come back as v / 65535. */
static void test_exr_float(void **state)
{
    (void)state;
    if (!vw_have_oiio())
        tu_skip("needs OpenImageIO (built with OIIO=0 or no plugin found)");
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img = make_image(ctx, 8, 6, 1, 16);
    const char *path = tu_tmp("o.exr");
    assert_int_equal(vw_image_write(ctx, path, img, NULL), VW_OK);
    vw_volume *v;
    assert_int_equal(vw_multipage_read(ctx, &v, path, NULL), VW_OK);
    assert_int_equal(v->type, VW_F32);
    for (int y = 0; y < 6; y++)
        for (int x = 0; x < 8; x++)
            assert_true(fabs(vw_volume_get(v, x, y, 0) - sample(x, y, 0, 16) / 65535.0) < 1e-6);
    vw_volume_free(v);
    vw_image_free(img);
    tu_ctx_done(ctx);
}

/* JPEG is lossy: a smooth image comes back close, and a lower quality
 * makes a smaller file. */
static void test_jpeg_quality(void **state)
{
    (void)state;
    if (!vw_have_oiio())
        tu_skip("needs OpenImageIO (built with OIIO=0 or no plugin found)");
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img = make_image(ctx, 32, 24, 3, 8);
    for (int y = 0; y < 24; y++) /* a gradient without wrap-around edges */
        for (int x = 0; x < 32; x++)
            for (int c = 0; c < 3; c++)
                ((uint8_t *)img->data)[y * img->stride + x * 3 + c] =
                    (uint8_t)(x * 4 + y * 3 + c * 20);
    vw_image_write_opts o = { 95 };
    const char *hi = tu_tmp("hi.jpg");
    assert_int_equal(vw_image_write(ctx, hi, img, &o), VW_OK);
    /* noise, so that the quality and not the headers decides the size */
    vw_image *noise = make_image(ctx, 64, 64, 3, 8);
    uint32_t r = 12345;
    for (size_t n = 0; n < 64 * 64 * 3; n++) {
        r = r * 1664525u + 1013904223u;
        ((uint8_t *)noise->data)[n] = (uint8_t)(r >> 24);
    }
    struct stat a, b;
    assert_int_equal(vw_image_write(ctx, tu_tmp("nhi.jpg"), noise, &o), VW_OK);
    o.quality = 10;
    assert_int_equal(vw_image_write(ctx, tu_tmp("nlo.jpeg"), noise, &o), VW_OK);
    assert_int_equal(stat(tu_tmp("nhi.jpg"), &a), 0);
    assert_int_equal(stat(tu_tmp("nlo.jpeg"), &b), 0);
    assert_true(b.st_size * 2 < a.st_size);
    vw_image_free(noise);
    vw_stack_opts so;
    vw_stack_opts_init(&so);
    so.channel = 2;
    vw_volume *v;
    assert_int_equal(vw_stack_read(ctx, &v, tu_tmp("hi.jpg"), &so), VW_OK);
    assert_int_equal(v->type, VW_U8);
    double maxdiff = 0;
    for (int y = 0; y < 24; y++)
        for (int x = 0; x < 32; x++)
            maxdiff = fmax(maxdiff, fabs(vw_volume_get(v, x, y, 0) - (x * 4 + y * 3 + 20)));
    assert_true(maxdiff <= 4);
    vw_volume_free(v);
    vw_image_free(img);
    tu_ctx_done(ctx);
}

/* The first Graphic Control Extension's delay (1/100 s), or -1. */
static int gif_delay(const unsigned char *p, size_t n)
{
    for (size_t i = 0; i + 6 < n; i++)
        if (p[i] == 0x21 && p[i + 1] == 0xF9 && p[i + 2] == 4)
            return p[i + 4] | p[i + 5] << 8;
    return -1;
}

static void test_animated_gif(void **state)
{
    (void)state;
    if (!vw_have_oiio())
        tu_skip("needs OpenImageIO (built with OIIO=0 or no plugin found)");
    vw_ctx *ctx = tu_ctx_new();
    const char *path = tu_tmp("spin.gif");
    vw_gif *g;
    assert_int_equal(vw_gif_open(ctx, &g, path, 16, 8, 24), VW_OK);
    /* nothing at the final name until the GIF is closed */
    struct stat st;
    assert_int_not_equal(stat(path, &st), 0);
    for (int f = 0; f < 3; f++) {
        vw_image *img;
        assert_int_equal(vw_image_new(ctx, &img, 16, 8, 1, 8), VW_OK);
        /* flat frames of one gray level each: quantization keeps them */
        memset(img->data, 40 + 80 * f, img->stride * 8);
        assert_int_equal(vw_gif_add(g, img), VW_OK);
        vw_image_free(img);
    }
    vw_image *wrong;
    assert_int_equal(vw_image_new(ctx, &wrong, 8, 8, 3, 8), VW_OK);
    assert_int_equal(vw_gif_add(g, wrong), VW_ERR_ARG);
    vw_image_free(wrong);
    assert_int_equal(vw_gif_close(g), VW_OK);
    unsigned char *data;
    size_t n;
    assert_int_equal(vw__read_file(ctx, path, &data, &n, 0), VW_OK);
    assert_memory_equal(data, "GIF89a", 6);
    assert_int_equal(gif_delay(data, n), 4); /* 100 / 24 rounded down: 25 fps */
    vw__free(ctx, data);
    int pages;
    assert_int_equal(vw__oiio_pages(ctx, path, &pages), VW_OK);
    assert_int_equal(pages, 3);
    vw__slice s;
    assert_int_equal(vw__oiio_read(ctx, path, 2, &s), VW_OK);
    assert_int_equal(s.width, 16);
    assert_int_equal(s.height, 8);
    assert_true(abs((int)((uint8_t *)s.data)[0] - 200) <= 2);
    vw__slice_free(ctx, &s);
    tu_ctx_done(ctx);
}

static void test_gif_failures_leave_nothing(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_gif *g = NULL;
    assert_int_equal(vw_gif_open(ctx, &g, tu_tmp("x.gif"), 0, 8, 24), VW_ERR_ARG);
    assert_int_equal(vw_gif_open(ctx, &g, tu_tmp("x.gif"), 8, 8, 0), VW_ERR_ARG);
    int st = vw_gif_open(ctx, &g, tu_tmp("empty.gif"), 8, 8, 10);
    if (!vw_have_oiio()) {
        assert_int_equal(st, VW_ERR_UNSUPPORTED);
        assert_non_null(strstr(vw_ctx_error(ctx), "built without OpenImageIO"));
    } else {
        assert_int_equal(st, VW_OK);
        assert_int_equal(vw_gif_close(g), VW_ERR_ARG); /* no frames */
        assert_int_equal(vw_gif_open(ctx, &g, tu_tmp("dropped.gif"), 8, 8, 10), VW_OK);
        vw_image *img;
        assert_int_equal(vw_image_new(ctx, &img, 8, 8, 3, 8), VW_OK);
        assert_int_equal(vw_gif_add(g, img), VW_OK);
        vw_image_free(img);
        vw_gif_free(g);
    }
    assert_int_equal(count_files(tu_tmpdir(), "empty.gif"), 0);
    assert_int_equal(count_files(tu_tmpdir(), "dropped.gif"), 0);
    tu_ctx_done(ctx);
}

/* A TIFF to a FIFO named out.tif: OpenImageIO writes a file by name, so
 * the finished file is copied into the FIFO (which stays one); the bytes
 * read from it are the TIFF a regular write makes. */
/* Blanks, in both files, a TIFF DateTime value ("YYYY:MM:DD HH:MM:SS")
 * found at the same offset: two writes a second apart differ there. */
static void blank_datetime(unsigned char *a, unsigned char *b, size_t n)
{
    static const char shape[] = "dddd:dd:dd dd:dd:dd";
    for (size_t i = 0; i + sizeof shape - 1 <= n; i++) {
        size_t k = 0;
        for (; k < sizeof shape - 1; k++) {
            int digit = shape[k] == 'd';
            if ((digit && !(isdigit(a[i + k]) && isdigit(b[i + k]))) ||
                (!digit && (a[i + k] != (unsigned char)shape[k] || b[i + k] != a[i + k])))
                break;
        }
        if (k == sizeof shape - 1) {
            memset(a + i, 0, k);
            memset(b + i, 0, k);
        }
    }
}

static void test_tiff_to_fifo(void **state)
{
    (void)state;
    if (!vw_have_oiio())
        tu_skip("needs OpenImageIO (built with OIIO=0 or no plugin found)");
    const char *dir = tu_mkdir("fifo");
    char fifo[600], got[600], plain[600];
    snprintf(fifo, sizeof fifo, "%s/out.tif", dir);
    snprintf(got, sizeof got, "%s/got.tif", tu_tmpdir());
    snprintf(plain, sizeof plain, "%s/plain.tif", tu_tmpdir());
    assert_int_equal(mkfifo(fifo, 0600), 0);
    int pid = tu_fifo_drain(fifo, got);
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img = make_image(ctx, 20, 10, 3, 8);
    assert_int_equal(vw_image_write(ctx, fifo, img, NULL), VW_OK);
    tu_fifo_done(pid);
    struct stat st;
    assert_int_equal(lstat(fifo, &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    assert_int_equal(count_files(dir, ""), 3); /* ".", ".." and the FIFO */
    assert_int_equal(vw_image_write(ctx, plain, img, NULL), VW_OK);
    unsigned char *a, *b;
    size_t na, nb;
    assert_int_equal(vw__read_file(ctx, got, &a, &na, 0), VW_OK);
    assert_int_equal(vw__read_file(ctx, plain, &b, &nb, 0), VW_OK);
    assert_true(na > 100);
    assert_int_equal(na, nb);
    blank_datetime(a, b, na);
    assert_memory_equal(a, b, na);
    vw__free(ctx, a);
    vw__free(ctx, b);
    vw_image_free(img);
    tu_ctx_done(ctx);
}

static void test_without_oiio(void **state)
{
    (void)state;
    if (vw_have_oiio())
        tu_skip("OpenImageIO present: only a build without it checks these messages");
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img = make_image(ctx, 4, 4, 3, 8);
    assert_int_equal(vw_image_write(ctx, tu_tmp("a.tif"), img, NULL), VW_ERR_UNSUPPORTED);
    assert_non_null(strstr(vw_ctx_error(ctx), "built without OpenImageIO"));
    assert_int_equal(count_files(tu_tmpdir(), "a.tif"), 0);
    vw_image_free(img);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_png_by_extension),
        cmocka_unit_test(test_bad_names),
        cmocka_unit_test(test_tiff_8_and_16),
        cmocka_unit_test(test_exr_float),
        cmocka_unit_test(test_jpeg_quality),
        cmocka_unit_test(test_animated_gif),
        cmocka_unit_test(test_gif_failures_leave_nothing),
        cmocka_unit_test(test_tiff_to_fifo),
        cmocka_unit_test(test_without_oiio),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
