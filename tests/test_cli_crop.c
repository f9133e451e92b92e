/* test_cli_crop.c - --crop keeps the whole volume's frame (the camera, the
 * window statistics) unless --crop-reframe cuts the grid to the box. */
#include "tu_cli.h"

#include <stdarg.h>

static char phantom[512];

/* A command line for expect, in one of 4 buffers. */
static const char *cmdline(const char *fmt, ...) __attribute__((format(printf, 1, 2)));
static const char *cmdline(const char *fmt, ...)
{
    static char buf[4][2048];
    static int next;
    char *b = buf[next++ % 4];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(b, sizeof buf[0], fmt, ap);
    va_end(ap);
    return b;
}

static int setup(void **state)
{
    (void)state;
    snprintf(phantom, sizeof phantom, "%s", tu_tmp("shells.nrrd"));
    return tu_run(NULL, NULL, "phantom shells --size 40 -o '%s'", phantom) == 0 ? 0 : -1;
}

static vw_image *png(vw_ctx *ctx, const char *path)
{
    vw_image *img = NULL;
    if (vw_png_read(ctx, &img, path))
        fail_msg("%s: %s", path, vw_ctx_error(ctx));
    return img;
}

static int sample(const vw_image *img, int x, int y, int c)
{
    return ((const uint8_t *)img->data)[(size_t)y * img->stride + (size_t)(x * img->channels + c)];
}

/* Whether the 3x3 pixels about (x, y) of img are all black: no voxel of
 * it on a ray that reaches the pixel (or its warp's neighbours). */
static int dark_about(const vw_image *img, int x, int y)
{
    for (int dy = -1; dy <= 1; dy++)
        for (int dx = -1; dx <= 1; dx++) {
            int u = x + dx, v = y + dy;
            if (u < 0 || v < 0 || u >= img->width || v >= img->height)
                continue;
            for (int c = 0; c < img->channels; c++)
                if (sample(img, u, v, c))
                    return 0;
        }
    return 1;
}

/* The crop x >= 14 of the shells: the cropped image equals the whole one
 * pixel for pixel wherever the removed part (rendered alone) puts nothing,
 * and differs where it does; --crop-reframe moves the picture. */
static void crop_overlays(const char *view)
{
    const char *crop = "--crop 14:,:,:";
    RUN_OK("render '%s' %s -o '%s'", phantom, view, T("whole.png"));
    RUN_OK("render '%s' %s %s -o '%s'", phantom, view, crop, T("crop.png"));
    RUN_OK("render '%s' %s --keep box:0,0,0,13,39,39 -o '%s'", phantom, view, T("gone.png"));
    RUN_OK("render '%s' %s %s --crop-reframe -o '%s'", phantom, view, crop, T("reframe.png"));
    vw_ctx *ctx = tu_ctx_new();
    vw_image *w = png(ctx, T("whole.png")), *c = png(ctx, T("crop.png")),
             *g = png(ctx, T("gone.png")), *r = png(ctx, T("reframe.png"));
    size_t same = 0, lit = 0, differ = 0, moved = 0;
    for (int y = 0; y < w->height; y++)
        for (int x = 0; x < w->width; x++) {
            int d = 0, dr = 0;
            for (int k = 0; k < w->channels; k++) {
                d |= sample(w, x, y, k) != sample(c, x, y, k);
                dr |= sample(w, x, y, k) != sample(r, x, y, k);
            }
            if (dark_about(g, x, y)) {
                if (d)
                    fail_msg("%s: pixel %d,%d differs though no removed voxel is on its ray",
                             view, x, y);
                same++;
                lit += sample(w, x, y, 0) > 20;
                moved += dr;
            } else {
                differ += d;
            }
        }
    assert_true(lit > 500);    /* the kept part is in the picture */
    assert_true(differ > 300); /* the removed part was */
    assert_true(moved > 300);  /* reframing shifts the kept part */
    vw_image_free(w);
    vw_image_free(c);
    vw_image_free(g);
    vw_image_free(r);
    tu_ctx_done(ctx);
}

static void test_crop_keeps_frame(void **state)
{
    (void)state;
    crop_overlays("--size 96 --azimuth 30 --elevation 15");
    crop_overlays("--size 96 --azimuth 30 --elevation 15 --renderer raycast");
    crop_overlays("--size 96 --azimuth 200 --elevation -40 --color rgb --lighting camera");
}

/* A crop of every voxel is no crop (the dense path encodes what the fused
 * one does), in the whole frame; --crop-reframe is the cut of the volume
 * itself, as rendering a file holding only the box. */
static void test_reframe_is_the_cut(void **state)
{
    (void)state;
    const char *view = "--size 80 --azimuth 60 --elevation 20 --window 0,1";
    RUN_OK("render '%s' %s -o '%s'", phantom, view, T("a.png"));
    RUN_OK("render '%s' %s --crop :,:,: -o '%s'", phantom, view, T("b.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("a.png"), T("b.png"));
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *v = NULL, *box = NULL;
    assert_int_equal(vw_volume_read(ctx, &v, phantom, NULL), VW_OK);
    const size_t lo[3] = { 5, 14, 0 }, hi[3] = { 40, 33, 31 };
    assert_int_equal(vw_volume_crop(ctx, &box, v, lo, hi), VW_OK);
    assert_int_equal(vw_volume_write_nrrd(ctx, box, T("box.nrrd"), 0), VW_OK);
    vw_volume_free(v);
    vw_volume_free(box);
    tu_ctx_done(ctx);
    for (int rc = 0; rc < 2; rc++) {
        const char *r = rc ? "--renderer raycast" : "";
        RUN_OK("render '%s' %s %s -o '%s'", T("box.nrrd"), view, r, T("c.png"));
        RUN_OK("render '%s' %s %s --crop 5:,14:33,:31 --crop-reframe -o '%s'", phantom, view, r,
               T("d.png"));
        RUN_OK("render '%s' %s %s --crop 5:,14:33,:31 -o '%s'", phantom, view, r, T("e.png"));
        RUN_OK("compare '%s' '%s' --max-rmse 0", T("c.png"), T("d.png"));
        expect(1, "", cmdline("compare '%s' '%s' --max-rmse 1", T("c.png"), T("e.png")));
    }
}

/* The cache of prep holds the choice: the whole grid with the box's
 * voxels (and says so), or the cut grid; each renders as the volume with
 * the same options. */
static void test_crop_cache(void **state)
{
    (void)state;
    const char *view = "--size 80 --azimuth 40 --elevation 10";
    RUN_OK("prep '%s' --crop 14:,:,3:37 -o '%s'", phantom, T("keep.vwc"));
    RUN_OK("prep '%s' --crop 14:,:,3:37 --crop-reframe -o '%s'", phantom, T("cut.vwc"));
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *k = NULL, *c = NULL;
    char text[2048];
    assert_int_equal(vw_cache_read(ctx, &k, T("keep.vwc"), text, sizeof text), VW_OK);
    assert_int_equal(k->dim[0], 40);
    assert_int_equal(k->dim[2], 40);
    assert_non_null(strstr(text, " crop=14:40,0:40,3:37 frame=whole"));
    size_t bpv = (size_t)k->channels + 1;
    for (size_t v = 0; v < 40 * 40 * 40; v++) {
        size_t i = v % 40, kk = v / 1600;
        if (i < 14 || kk < 3 || kk >= 37)
            assert_int_equal(k->data[v * bpv + bpv - 1], 0);
    }
    assert_int_equal(vw_cache_read(ctx, &c, T("cut.vwc"), text, sizeof text), VW_OK);
    assert_int_equal(c->dim[0], 26);
    assert_int_equal(c->dim[2], 34);
    assert_non_null(strstr(text, " crop=14:40,0:40,3:37"));
    assert_null(strstr(text, "frame=whole"));
    vw_classified_free(k);
    vw_classified_free(c);
    tu_ctx_done(ctx);
    RUN_OK("render '%s' %s --crop 14:,:,3:37 -o '%s'", phantom, view, T("v.png"));
    RUN_OK("render '%s' %s -o '%s'", T("keep.vwc"), view, T("vc.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("v.png"), T("vc.png"));
    RUN_OK("render '%s' %s --crop 14:,:,3:37 --crop-reframe -o '%s'", phantom, view, T("w.png"));
    RUN_OK("render '%s' %s -o '%s'", T("cut.vwc"), view, T("wc.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("w.png"), T("wc.png"));
}

/* On a resampled grid the box is where the kept input voxels went: x
 * resampled by 2 puts input voxels 10 .. 29 at 20 .. 58. */
static void test_crop_resampled(void **state)
{
    (void)state;
    RUN_OK("prep '%s' --crop 10:30,:,: --supersample 2,1,1 -o '%s'", phantom, T("ss.vwc"));
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *cv = NULL;
    assert_int_equal(vw_cache_read(ctx, &cv, T("ss.vwc"), NULL, 0), VW_OK);
    assert_int_equal(cv->dim[0], 79);
    size_t bpv = (size_t)cv->channels + 1, edge[2] = { 0, 0 };
    for (size_t v = 0; v < 79 * 40 * 40; v++) {
        size_t i = v % 79;
        uint8_t a = cv->data[v * bpv + bpv - 1];
        if (i < 20 || i > 58)
            assert_int_equal(a, 0);
        edge[0] += i == 20 && a;
        edge[1] += i == 58 && a;
    }
    assert_true(edge[0] > 10 && edge[1] > 10); /* the shells reach both faces */
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* The window (percentiles, mean, deviation) is the whole volume's with
 * either crop. */
static void test_crop_statistics(void **state)
{
    (void)state;
    char *e0 = NULL, *e1 = NULL, *e2 = NULL;
    const char *v = "--verbose --sigma-window -1,3 --size 16";
    assert_int_equal(tu_run(NULL, &e0, "render '%s' %s -o '%s'", phantom, v, T("s0.png")), 0);
    assert_int_equal(tu_run(NULL, &e1, "render '%s' %s --crop 25:,:,: -o '%s'", phantom, v,
                            T("s1.png")), 0);
    assert_int_equal(tu_run(NULL, &e2, "render '%s' %s --crop 25:,:,: --crop-reframe -o '%s'",
                            phantom, v, T("s2.png")), 0);
    char *w0 = strstr(e0, "window"), *w1 = strstr(e1, "window"), *w2 = strstr(e2, "window");
    assert_non_null(w0);
    assert_non_null(w1);
    assert_non_null(w2);
    *strchr(w0, '\n') = *strchr(w1, '\n') = *strchr(w2, '\n') = 0;
    assert_string_equal(w0, w1);
    assert_string_equal(w0, w2);
    free(e0);
    free(e1);
    free(e2);
}

static void test_crop_errors(void **state)
{
    (void)state;
    expect(2, "--crop-reframe: give --crop",
           cmdline("render '%s' --crop-reframe -o '%s'", phantom, T("x.png")));
    expect(2, "--crop: axis x range 30:50 is outside",
           cmdline("render '%s' --crop 30:50,:,: -o '%s'", phantom, T("x.png")));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_crop_keeps_frame),
        cmocka_unit_test(test_reframe_is_the_cut),
        cmocka_unit_test(test_crop_cache),
        cmocka_unit_test(test_crop_resampled),
        cmocka_unit_test(test_crop_statistics),
        cmocka_unit_test(test_crop_errors),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
