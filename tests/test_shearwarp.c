/* test_shearwarp.c - the shear-warp renderer: the compositor against a
 * slice-aligned ray caster (exact up to float rounding), the axis-aligned
 * slab against its closed form, thread-count independence, no allocation
 * per frame. */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "shearwarp.h"
#include "vw_test.h" /* vw_factor */

/* A soft ball with a hollow core, colored by position: opacity ramps over
 * two voxels at each shell surface, like a classified isosurface. */
/* v clamped to 0..255: converting an out-of-range double to uint8_t is
 * undefined (x86 wraps, ARM saturates: the test volume would differ). */
static uint8_t byte_of(double v)
{
    return (uint8_t)fmin(fmax(v, 0), 255);
}

static vw_classified *ball(vw_ctx *ctx, const size_t dim[3], const double sp[3], int color)
{
    vw_classified *cv;
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, color), VW_OK);
    int vb = color + 1;
    double r0 = 0.42 * (double)(dim[0] < dim[1] ? dim[0] : dim[1]) * sp[0];
    for (size_t k = 0; k < dim[2]; k++)
        for (size_t j = 0; j < dim[1]; j++)
            for (size_t i = 0; i < dim[0]; i++) {
                double x = (i - 0.5 * (dim[0] - 1)) * sp[0], y = (j - 0.5 * (dim[1] - 1)) * sp[1],
                       z = (k - 0.5 * (dim[2] - 1)) * sp[2];
                double r = sqrt(x * x + y * y + z * z);
                double a = fmin(fmax((r0 - r) / 2.0, 0), 1) * fmin(fmax((r - 0.5 * r0) / 2, 0), 1);
                uint8_t *p = cv->data + ((k * dim[1] + j) * dim[0] + i) * vb;
                p[0] = byte_of(128 + 127 * x / (r0 + 1));
                if (color == 3) {
                    p[1] = byte_of(128 + 127 * y / (r0 + 1));
                    p[2] = byte_of(200 - 60 * z / (r0 + 1));
                }
                p[color] = (uint8_t)(a * 180 + (i + j + k) % 7 * 10 * (a > 0));
            }
    return cv;
}

/* A slice-aligned reference ray caster: a ray through the center of
 * each intermediate pixel, one sample on each slice plane (there
 * trilinear interpolation is bilinear within the slice), the same
 * premultiplied, opacity-corrected voxel values, front to back.  Returns
 * the largest difference from the compositor's intermediate image. */
static double slice_aligned_error(const vw_classified *cv, vw_shearwarp *sw,
                                  const vw_render_opts *o)
{
    size_t stride;
    int nc;
    vw_factor f;
    const float *img = vw__shearwarp_intermediate(sw, &stride, &nc, &f);
    assert_non_null(img);
    double l0 = fmin(cv->spacing[0], fmin(cv->spacing[1], cv->spacing[2]));
    float alpha[256], cs[256];
    vw__opacity_tables(alpha, cs, f.sample_length / l0, vw__opacity_threshold(o->min_opacity));
    size_t st[3] = { 1, cv->dim[0], cv->dim[0] * cv->dim[1] };
    int vb = cv->color + 1;
    double kmax = (double)f.nk - 1, worst = 0;
    for (int v = 0; v < f.height; v++)
        for (int u = 0; u < f.width; u++) {
            double C[4] = { 0 }, A = 0;
            long k = f.kfirst;
            for (size_t n = 0; n < f.nk && A < o->early_termination; n++, k += f.kstep) {
                double ou = fmin(fmax(f.si * k + f.ti, 0), fabs(f.si) * kmax);
                double ov = fmin(fmax(f.sj * k + f.tj, 0), fabs(f.sj) * kmax);
                /* pixel (u, v) is voxel (u / ssi, v / ss) of the sheared
                 * slice */
                double x = (double)u / f.ssi - ou, y = (double)v / f.ss - ov, s[4] = { 0 };
                /* supersampled axes sample only within the voxels */
                if (f.ss > 1 && (y < -1e-9 || y > (double)f.nj - 1 + 1e-9))
                    continue;
                if (f.ssi > 1 && (x < -1e-9 || x > (double)f.ni - 1 + 1e-9))
                    continue;
                long x0 = (long)floor(x), y0 = (long)floor(y);
                for (int t = 0; t < 4; t++) {
                    long xi = x0 + (t & 1), yi = y0 + (t >> 1);
                    if (xi < 0 || yi < 0 || xi >= (long)f.ni || yi >= (long)f.nj)
                        continue;
                    double w = ((t & 1) ? x - x0 : 1 - (x - x0)) * ((t >> 1) ? y - y0 : 1 - (y - y0));
                    const uint8_t *p = cv->data + (xi * st[f.perm[0]] + yi * st[f.perm[1]] +
                                                   k * st[f.perm[2]]) * vb;
                    int a = p[vb - 1];
                    for (int c = 0; c < nc - 1; c++)
                        s[c] += w * p[c] * cs[a];
                    s[nc - 1] += w * alpha[a];
                }
                for (int c = 0; c < nc - 1; c++)
                    C[c] += (1 - A) * s[c];
                A += (1 - A) * s[nc - 1];
            }
            const float *px = img + (size_t)v * stride + (size_t)u * nc;
            for (int c = 0; c < nc - 1; c++)
                worst = fmax(worst, fabs(px[c] - C[c]));
            worst = fmax(worst, fabs(px[nc - 1] - A));
        }
    return worst;
}

static vw_image *image_for(vw_ctx *ctx, const vw_view *view, int color)
{
    vw_image *img;
    assert_int_equal(vw_image_new(ctx, &img, view->width, view->height, color, 8), VW_OK);
    return img;
}

/* ss: the supersampling (0 automatic); want_ss: the rows per voxel row
 * some view must have had (so the check covers the supersampled rows). */
static void check_slice_aligned_ss(int color, const double sp[3], double early, double min_op,
                                   int ss, int want_ss)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 24, 20, 18 };
    vw_classified *cv = ball(ctx, dim, sp, color);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, min_op), VW_OK);
    vw_shearwarp *sw;
    assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_supersample(sw, ss), VW_OK);
    /* the compositor against one sample per voxel slice (the slices are
     * tests/test_slices.c's) */
    assert_int_equal(vw_shearwarp_set_slices(sw, 1), VW_OK);
    int seen = 0;
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.early_termination = early;
    o.min_opacity = min_op;
    vw_view view;
    vw_view_init(&view);
    view.width = view.height = 48;
    vw_image *img = image_for(ctx, &view, color);
    const double angles[] = { 0, 30, 45, 60, 89, 91, 135, 180, 225, 300 };
    srand(11);
    for (int a = 0; a < 3; a++)
        for (size_t n = 0; n < sizeof angles / sizeof *angles + 4; n++) {
            view.up_axis = a;
            view.azimuth = n < 10 ? angles[n] : rand() % 360;
            view.elevation = n < 10 ? 0 : rand() % 180 - 90;
            view.roll = n < 10 ? 0 : rand() % 360;
            assert_int_equal(vw_shearwarp_render(sw, img, &view, &o), VW_OK);
            assert_true(slice_aligned_error(cv, sw, &o) < 2e-5);
            size_t stride;
            int nc;
            vw_factor f;
            vw__shearwarp_intermediate(sw, &stride, &nc, &f);
            seen |= f.ss == want_ss && (want_ss != 3 || f.ssi == 3);
        }
    assert_true(seen);
    vw_image_free(img);
    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

static void check_slice_aligned(int color, const double sp[3], double early, double min_op)
{
    check_slice_aligned_ss(color, sp, early, min_op, 0, 1);
}

static void test_slice_aligned_gray(void **state)
{
    (void)state;
    double sp[3] = { 1, 1, 1 };
    check_slice_aligned(1, sp, 1.0, 0.0);
}

static void test_slice_aligned_rgb_thresholds(void **state)
{
    (void)state;
    double sp[3] = { 1, 1, 1 };
    check_slice_aligned(3, sp, 0.95, 0.05);
}

static void test_slice_aligned_anisotropic(void **state)
{
    (void)state;
    double sp[3] = { 0.8, 1, 1.7 };
    check_slice_aligned(3, sp, 1.0, 0.0);
    check_slice_aligned(1, sp, 0.9, 0.1);
}

/* Supersampled rows and columns (automatic: 4 rows per 4-unit voxel row
 * of a 1,1,4 volume, 2 for 0.8,1,1.7, 3 x 3 for 1,3,3 viewed along x;
 * forced: 3 x 3 on cubic voxels) composite the same sums as the
 * slice-aligned ray caster through their centers. */
static void test_slice_aligned_supersampled(void **state)
{
    (void)state;
    double sp4[3] = { 1, 1, 4 }, sp2[3] = { 0.8, 1, 1.7 }, sp1[3] = { 1, 1, 1 };
    double sp33[3] = { 1, 3, 3 };
    check_slice_aligned_ss(3, sp4, 1.0, 0.0, 0, 4);
    check_slice_aligned_ss(1, sp4, 0.95, 0.05, 0, 4);
    check_slice_aligned_ss(3, sp2, 0.9, 0.1, 0, 2);
    check_slice_aligned_ss(3, sp33, 0.95, 0.05, 0, 3);
    check_slice_aligned_ss(1, sp33, 1.0, 0.0, 0, 3);
    check_slice_aligned_ss(3, sp1, 1.0, 0.0, 3, 3);
    check_slice_aligned_ss(1, sp1, 0.95, 0.05, 3, 3);
}

/* Viewed along an axis, a uniform slab n voxels thick gives
 * C = c (1 - (1 - a)^n), A = 1 - (1 - a)^n, over the background. */
/* Raising the supersampling after a first frame widens the intermediate
 * image: the renderer regrows everything that depends on the width (its
 * per-worker compositing scratch was once kept: ASan saw the overflow) and
 * renders what a renderer set up that way from the start renders. */
static void test_supersample_raised_after_first_frame(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_threads(ctx, 2);
    size_t dim[3] = { 16, 16, 16 };
    double sp[3] = { 1, 1, 1 };
    vw_classified *cv = ball(ctx, dim, sp, 3);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.05), VW_OK);
    vw_shearwarp *a, *b;
    assert_int_equal(vw_shearwarp_new(ctx, &a, rle), VW_OK);
    assert_int_equal(vw_shearwarp_new(ctx, &b, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_supersample(b, 4), VW_OK);
    vw_view view;
    vw_view_init(&view);
    view.width = view.height = 64;
    view.azimuth = 33;
    view.elevation = 21;
    vw_image *ia = image_for(ctx, &view, 3), *ib = image_for(ctx, &view, 3);
    assert_int_equal(vw_shearwarp_render(a, ia, &view, NULL), VW_OK);
    assert_int_equal(vw_shearwarp_set_supersample(a, 4), VW_OK);
    assert_int_equal(vw_shearwarp_render(a, ia, &view, NULL), VW_OK);
    assert_int_equal(vw_shearwarp_render(b, ib, &view, NULL), VW_OK);
    assert_memory_equal(ia->data, ib->data, (size_t)64 * 64 * 3);
    vw_image_free(ia);
    vw_image_free(ib);
    vw_shearwarp_free(a);
    vw_shearwarp_free(b);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

static void test_slab_closed_form(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 20, 20, 20 };
    double sp[3] = { 1, 1, 1 };
    vw_classified *cv;
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, 3), VW_OK);
    const int nslab = 6, rgb[3] = { 250, 120, 30 }, a8 = 60;
    for (size_t k = 0; k < 20; k++)
        for (size_t j = 7; j < 7 + (size_t)nslab; j++)
            for (size_t i = 0; i < 20; i++) {
                uint8_t *p = cv->data + ((k * 20 + j) * 20 + i) * 4;
                p[0] = rgb[0];
                p[1] = rgb[1];
                p[2] = rgb[2];
                p[3] = a8;
            }
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    vw_shearwarp *sw;
    assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
    vw_view view;
    vw_view_init(&view); /* the viewer looks along the j axis */
    view.width = view.height = 64;
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.background[0] = 0.2;
    o.background[1] = 0.5;
    o.background[2] = 1.0;
    vw_image *img = image_for(ctx, &view, 3);
    assert_int_equal(vw_shearwarp_render(sw, img, &view, &o), VW_OK);
    double T = pow(1 - a8 / 255.0, nslab);
    const uint8_t *px = (const uint8_t *)img->data + 32 * img->stride + 32 * 3;
    for (int c = 0; c < 3; c++) {
        double want = 255 * (rgb[c] / 255.0 * (1 - T) + T * o.background[c]);
        assert_true(fabs(px[c] - want) <= 0.5 + 1e-3);
    }
    /* a corner pixel misses the volume: background */
    px = (const uint8_t *)img->data;
    assert_int_equal(px[0], 51);
    assert_int_equal(px[2], 255);
    vw_image_free(img);
    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* Renders a few views with `threads` workers into buffers of `out`. */
static void render_views(vw_ctx *ctx, vw_shearwarp *sw, int threads, uint8_t *out, size_t each)
{
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.threads = threads;
    o.early_termination = 0.95;
    vw_view view;
    vw_view_init(&view);
    view.width = 70;
    view.height = 50;
    vw_image *img = image_for(ctx, &view, 3);
    for (int n = 0; n < 6; n++) {
        view.azimuth = 37 * n + 5;
        view.elevation = 23 * n - 50;
        assert_int_equal(vw_shearwarp_render(sw, img, &view, &o), VW_OK);
        for (int y = 0; y < view.height; y++)
            memcpy(out + n * each + (size_t)y * view.width * 3,
                   (uint8_t *)img->data + y * img->stride, (size_t)view.width * 3);
    }
    vw_image_free(img);
}

/* Threads 1, 2, 3 give the same bytes, without and with supersampling
 * (automatic 3 rows per voxel row along y; forced 5 on cubic voxels). */
static void test_threads_bit_identical(void **state)
{
    (void)state;
    const struct {
        double sp[3];
        int ss;
    } cases[] = { { { 1, 1, 1.2 }, 0 }, { { 1, 3, 1 }, 0 }, { { 1, 1, 1 }, 5 } };
    for (size_t c = 0; c < sizeof cases / sizeof *cases; c++) {
        vw_ctx *ctx = vw_ctx_new(NULL);
        size_t dim[3] = { 40, 36, 30 };
        if (cases[c].sp[1] > 1)
            dim[1] = 14;
        vw_classified *cv = ball(ctx, dim, cases[c].sp, 3);
        vw_rle *rle;
        assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
        vw_shearwarp *sw;
        assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
        assert_int_equal(vw_shearwarp_set_supersample(sw, cases[c].ss), VW_OK);
        size_t each = 70 * 50 * 3;
        uint8_t *ref = malloc(6 * each), *got = malloc(6 * each);
        render_views(ctx, sw, 1, ref, each);
        for (int t = 2; t <= 3; t++) {
            render_views(ctx, sw, t, got, each);
            assert_memory_equal(ref, got, 6 * each);
        }
        free(ref);
        free(got);
        vw_shearwarp_free(sw);
        vw_rle_free(rle);
        vw_classified_free(cv);
        vw_ctx_free(ctx);
    }
}

/* After the first frame, frames of any view (any principal axis) make no
 * allocation. */
static void check_no_allocation_per_frame(const double sp[3])
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_threads(ctx, 2);
    size_t dim[3] = { 30, 20, 16 };
    vw_classified *cv = ball(ctx, dim, sp, 1);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    vw_shearwarp *sw;
    assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
    /* intermediate slices allocate on a principal axis's first oblique
     * view (tests/test_slices.c) */
    assert_int_equal(vw_shearwarp_set_slices(sw, 1), VW_OK);
    vw_view view;
    vw_view_init(&view);
    view.width = view.height = 40;
    vw_image *img = image_for(ctx, &view, 1);
    assert_int_equal(vw_shearwarp_render(sw, img, &view, NULL), VW_OK);
    size_t count = vw_ctx_alloc_count(ctx);
    for (int n = 0; n < 12; n++) {
        view.azimuth = 31 * n;
        view.elevation = 17 * n - 80;
        view.zoom = 0.5 + 0.3 * n;
        assert_int_equal(vw_shearwarp_render(sw, img, &view, NULL), VW_OK);
    }
    assert_int_equal(vw_ctx_alloc_count(ctx), count);
    /* a wrong output image is refused with a message */
    view.width = 41;
    assert_int_equal(vw_shearwarp_render(sw, img, &view, NULL), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "output image"));
    /* and a bad supersampling is refused */
    assert_int_equal(vw_shearwarp_set_supersample(sw, VW_SUPERSAMPLE_MAX + 1), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "supersampling"));
    vw_image_free(img);
    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* Also when the principal axes have different supersampling (x and y
 * views: 3 rows per voxel row along z; z views: none). */
static void test_no_allocation_per_frame(void **state)
{
    (void)state;
    double sp1[3] = { 1, 1, 1 }, sp3[3] = { 1, 1, 3 };
    check_no_allocation_per_frame(sp1);
    check_no_allocation_per_frame(sp3);
}


/* PSNR of shear-warp against the ray caster (step = the sheared slice
 * spacing, same thresholds) for one view. */
static double psnr_vs_raycast(vw_ctx *ctx, vw_shearwarp *sw, const vw_classified *cv,
                              const vw_view *view, vw_render_opts *o)
{
    vw_image *a = image_for(ctx, view, cv->color), *b = image_for(ctx, view, cv->color);
    assert_int_equal(vw_shearwarp_render(sw, a, view, o), VW_OK);
    size_t stride;
    int nc;
    vw_factor f;
    assert_non_null(vw__shearwarp_intermediate(sw, &stride, &nc, &f));
    double l0 = fmin(cv->spacing[0], fmin(cv->spacing[1], cv->spacing[2]));
    o->step = f.sample_length / l0;
    assert_int_equal(vw_raycast(ctx, b, cv, view, o), VW_OK);
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_OK);
    vw_image_free(a);
    vw_image_free(b);
    return d.psnr;
}

/* At 0, 30, 45, 60, 89, 91 degrees about each axis (and random views) the
 * two renderers agree within 32 dB on a smooth phantom; what is left is
 * the warp's resampling and the slices' bilinear-only interpolation. */
static double vs_raycast_worst(int color, const size_t dim[3], const double sp[3], double early,
                               double min_op, double zoom, int ss)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv = ball(ctx, dim, sp, color);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, min_op), VW_OK);
    vw_shearwarp *sw;
    assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_supersample(sw, ss), VW_OK);
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.early_termination = early;
    o.min_opacity = min_op;
    o.background[2] = 0.3;
    vw_view view;
    vw_view_init(&view);
    view.width = view.height = 64;
    view.zoom = zoom;
    const double angles[] = { 0, 30, 45, 60, 89, 91 };
    double worst = INFINITY;
    srand(5);
    for (int a = 0; a < 3; a++)
        for (size_t n = 0; n < 6 + 3; n++) {
            view.up_axis = a;
            view.azimuth = n < 6 ? angles[n] : rand() % 360;
            view.elevation = n < 6 ? 0 : rand() % 180 - 90;
            view.roll = n < 6 ? 0 : rand() % 360;
            double p = psnr_vs_raycast(ctx, sw, cv, &view, &o);
            if (getenv("VW_VERBOSE"))
                print_message("axis %d az %g el %g: %.1f dB\n", a, view.azimuth, view.elevation,
                              p);
            if (p < worst)
                worst = p;
        }
    print_message("color %d spacing %g,%g,%g zoom %.1f early %.2f supersample %d: worst PSNR "
                  "%.1f dB\n", color, sp[0], sp[1], sp[2], zoom, early, ss, worst);
    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
    return worst;
}

static void check_vs_raycast(int color, const double sp[3], double early, double min_op,
                             double zoom)
{
    size_t dim[3] = { 32, 30, 28 };
    assert_true(vs_raycast_worst(color, dim, sp, early, min_op, zoom, 0) >= 32.0);
}

static void test_vs_raycast_gray(void **state)
{
    (void)state;
    double sp[3] = { 1, 1, 1 };
    check_vs_raycast(1, sp, 1.0, 0.0, 1.0);
}

static void test_vs_raycast_rgb_anisotropic_thresholds(void **state)
{
    (void)state;
    double sp[3] = { 1, 1, 1.5 };
    check_vs_raycast(3, sp, 0.95, 0.05, 1.0);
}

static void test_vs_raycast_magnified(void **state)
{
    (void)state;
    double sp[3] = { 1, 1, 1 };
    check_vs_raycast(3, sp, 1.0, 0.0, 2.5);
}

/* Voxels 4 units tall (a CT's thick slices): side views magnify the
 * intermediate image's rows 4x, and interpolating composited rows is not
 * compositing interpolated samples.  Supersampled (automatic: 4 rows per
 * voxel row) the renderers agree within 33 dB at every angle; without,
 * they do not (measured worst: 35.8 dB RGB, 37.4 gray with; 26.2 RGB
 * without). */
/* RGB with supersampling `ss` (0 automatic) reaches `min_db` dB and beats
 * no supersampling by 4 dB. */
static void check_supersample_gain(const size_t dim[3], const double sp[3], double early,
                                   double min_op, double zoom, int ss, double min_db)
{
    double with = vs_raycast_worst(3, dim, sp, early, min_op, zoom, ss);
    double without = vs_raycast_worst(3, dim, sp, early, min_op, zoom, 1);
    assert_true(with >= min_db);
    assert_true(with >= without + 4.0);
}

static void test_vs_raycast_supersampled(void **state)
{
    (void)state;
    size_t dim[3] = { 32, 30, 10 };
    double sp[3] = { 1, 1, 4 };
    check_supersample_gain(dim, sp, 0.95, 0.05, 1.0, 0, 33.0);
    assert_true(vs_raycast_worst(1, dim, sp, 1.0, 0.0, 1.0, 0) >= 33.0);
}

/* Cubic voxels magnified 2.5x: forced 2 x 2 intermediate pixels per
 * voxel brings shear-warp much nearer the ray caster (measured worst
 * PSNR: 34.4 dB without, 41.2 with). */
static void test_vs_raycast_supersampled_cubic(void **state)
{
    (void)state;
    size_t dim[3] = { 32, 30, 28 };
    double sp[3] = { 1, 1, 1 };
    check_supersample_gain(dim, sp, 1.0, 0.0, 2.5, 2, 38.0);
}

/* An interrupted compositing writes no pixel, and the spans of written
 * pixels it leaves behind say so (the bands that stop still mark their
 * rows empty), whatever the row arrays held from before. */
static void test_composite_interrupted_spans(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 16, 16, 16 };
    double sp[3] = { 1, 1, 1 };
    vw_classified *cv = ball(ctx, dim, sp, 1);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    vw_view view;
    vw_view_init(&view);
    view.width = view.height = 32;
    view.azimuth = 20;
    double M[3][4];
    vw_factor f;
    assert_int_equal(vw_view_matrix(ctx, M, &view, dim, sp), VW_OK);
    assert_int_equal(vw__factor(ctx, &f, M, dim, sp, 0), VW_OK);
    int nc = 2;
    size_t h = (size_t)f.height;
    float *img = calloc((size_t)f.width * h * nc, sizeof *img);
    int16_t *fix = calloc(vw__fix_samples((size_t)f.width, h), sizeof *fix);
    int32_t *rows = malloc(2 * h * sizeof *rows);
    size_t per = vw__composite_scratch(f.ni, (size_t)f.width);
    char *scratch = malloc(per);
    assert_true(img && fix && rows && scratch);
    for (size_t v = 0; v < h; v++) { /* spans a previous frame left */
        rows[v] = 0;
        rows[h + v] = 7;
    }
    float alpha[256], cscale[256];
    vw__opacity_tables(alpha, cscale, f.sample_length, -1);
    vw__fiximg fx = { .fix = fix, .lanes = 1, .W = f.width, .H = f.height };
    fx.fstride = (size_t)(f.width + 2 * VW__PAD);
    vw__composite_job job = {
        .vb = nc == 4 ? 4 : 2,
        .ax = &rle->axis[f.axis], .f = &f, .nc = nc, .alpha = alpha, .cscale = cscale,
        .early = 1.0f, .img = img, .stride = (size_t)f.width * nc, .fx = &fx,
        .row_lo = rows, .row_hi = rows + h, .scratch = scratch, .scratch_bytes = per,
        .ctx = ctx,
    };
    vw_ctx_interrupt(ctx);
    assert_int_equal(vw__composite(&job, 1), VW_OK);
    for (size_t v = 0; v < h; v++)
        assert_true(rows[v] >= rows[h + v]);
    assert_true(fx.u0 >= fx.u1 && fx.v0 >= fx.v1);
    free(img);
    free(fix);
    free(rows);
    free(scratch);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* An allocator whose fail_at-th call fails (fail_at < 0: every call). */
typedef struct { int calls, fail_at; } nth_fail;
static void *nth_malloc(size_t n, void *u)
{
    nth_fail *c = u;
    return c->fail_at < 0 || ++c->calls == c->fail_at ? NULL : malloc(n);
}

/* A worker pool that cannot start does not fail the frame: it is rendered
 * on the calling thread, the same image, and the context holds no error. */
static void test_pool_failure_renders(void **state)
{
    (void)state;
    nth_fail c = { 0, 0 };
    vw_allocator al = { nth_malloc, NULL, NULL, &c };
    vw_ctx *ctx = vw_ctx_new(&al);
    vw_ctx_set_threads(ctx, 2);
    size_t dim[3] = { 16, 16, 16 };
    double sp[3] = { 1, 1, 1 };
    vw_classified *cv = ball(ctx, dim, sp, 3);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    vw_shearwarp *sw;
    assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
    vw_view view;
    vw_view_init(&view);
    view.width = view.height = 48;
    view.azimuth = 30;
    view.elevation = 15;
    vw_image *ia = image_for(ctx, &view, 3), *ib = image_for(ctx, &view, 3);
    assert_int_equal(vw_shearwarp_render(sw, ia, &view, NULL), VW_OK);
    vw__pool_free(ctx); /* the next frame starts the pool again */
    c.fail_at = -1;
    assert_int_equal(vw_shearwarp_render(sw, ib, &view, NULL), VW_OK);
    assert_int_equal(vw_ctx_status(ctx), VW_OK);
    assert_int_equal(vw_raycast(ctx, ib, cv, &view, NULL), VW_OK);
    assert_int_equal(vw_ctx_status(ctx), VW_OK);
    assert_int_equal(vw_shearwarp_render(sw, ib, &view, NULL), VW_OK);
    c.fail_at = 0;
    assert_memory_equal(ia->data, ib->data, (size_t)48 * 48 * 3);
    vw_image_free(ia);
    vw_image_free(ib);
    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* The renderer object renders what the renderer of its kind renders with
 * the same options, from a classified volume or from shared encodings,
 * and rejects what they reject when it is made. */
static void test_renderer_object(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 16, 12, 10 };
    double sp[3] = { 1, 1, 2 };
    vw_classified *cv = ball(ctx, dim, sp, 3);
    vw_renderer_opts o;
    vw_renderer_opts_init(&o);
    o.render.min_opacity = 0.05;
    o.render.early_termination = 0.95;
    o.render.background[1] = 0.5;
    o.warp_filter = VW_WARP_BICUBIC;
    o.supersample = 2;
    vw_view view;
    vw_view_init(&view);
    view.width = view.height = 40;
    view.azimuth = 25;
    view.elevation = -15;
    size_t bytes = (size_t)40 * 40 * 3;
    vw_image *want = image_for(ctx, &view, 3), *got = image_for(ctx, &view, 3);

    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, o.render.min_opacity), VW_OK);
    vw_shearwarp *sw;
    assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_filter(sw, VW_WARP_BICUBIC), VW_OK);
    assert_int_equal(vw_shearwarp_set_supersample(sw, 2), VW_OK);
    assert_int_equal(vw_shearwarp_render(sw, want, &view, &o.render), VW_OK);
    vw_renderer *r;
    assert_int_equal(vw_renderer_new(ctx, &r, VW_RENDERER_SHEARWARP, &o, cv), VW_OK);
    assert_int_equal(vw_renderer_get_kind(r), VW_RENDERER_SHEARWARP);
    assert_int_equal(vw_renderer_render(r, got, &view), VW_OK);
    assert_memory_equal(want->data, got->data, bytes);
    vw_renderer_free(r);
    memset(got->data, 0, bytes);
    assert_int_equal(vw_renderer_new_rle(ctx, &r, &o, rle), VW_OK);
    assert_int_equal(vw_renderer_render(r, got, &view), VW_OK);
    assert_memory_equal(want->data, got->data, bytes);
    vw_renderer_free(r);

    o.render.rays_per_pixel = 2;
    assert_int_equal(vw_raycast(ctx, want, cv, &view, &o.render), VW_OK);
    assert_int_equal(vw_renderer_new(ctx, &r, VW_RENDERER_RAYCAST, &o, cv), VW_OK);
    assert_int_equal(vw_renderer_get_kind(r), VW_RENDERER_RAYCAST);
    assert_int_equal(vw_renderer_render(r, got, &view), VW_OK);
    assert_memory_equal(want->data, got->data, bytes);
    vw_renderer_free(r);
    /* the options are copied when it is made */
    vw_renderer_opts bad = o;
    assert_int_equal(vw_renderer_new(ctx, &r, VW_RENDERER_RAYCAST, &bad, cv), VW_OK);
    bad.render.early_termination = 0;
    assert_int_equal(vw_renderer_render(r, got, &view), VW_OK);
    vw_renderer_free(r);
    assert_int_equal(vw_renderer_new(ctx, &r, VW_RENDERER_RAYCAST, &bad, cv), VW_OK);
    assert_int_equal(vw_renderer_render(r, got, &view), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "ray casting: early termination"));
    vw_renderer_free(r);

    size_t before = vw_ctx_memory_in_use(ctx);
    assert_int_equal(vw_renderer_new(ctx, &r, (vw_renderer_kind)7, &o, cv), VW_ERR_ARG);
    assert_null(r);
    assert_int_equal(vw_renderer_new(ctx, &r, VW_RENDERER_RAYCAST, NULL, NULL), VW_ERR_ARG);
    assert_null(r);
    bad = o;
    bad.warp_filter = (vw_warp_filter)5;
    assert_int_equal(vw_renderer_new(ctx, &r, VW_RENDERER_SHEARWARP, &bad, cv), VW_ERR_ARG);
    assert_null(r);
    bad = o;
    bad.supersample = VW_SUPERSAMPLE_MAX + 1;
    assert_int_equal(vw_renderer_new_rle(ctx, &r, &bad, rle), VW_ERR_ARG);
    assert_null(r);
    assert_int_equal(vw_ctx_memory_in_use(ctx), before);
    vw_renderer_free(NULL);

    vw_image_free(want);
    vw_image_free(got);
    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* Whichever allocation fails while a renderer is made, the call fails
 * cleanly: no renderer, every block given back. */
static void test_renderer_new_allocation_failures(void **state)
{
    (void)state;
    nth_fail c = { 0, 0 };
    vw_allocator al = { nth_malloc, NULL, NULL, &c };
    vw_ctx *ctx = vw_ctx_new(&al);
    vw_ctx_set_threads(ctx, 1);
    size_t dim[3] = { 8, 8, 8 };
    double sp[3] = { 1, 1, 1 };
    vw_classified *cv = ball(ctx, dim, sp, 1);
    size_t before = vw_ctx_memory_in_use(ctx);
    int failures = 0;
    for (int n = 1;; n++) {
        c.calls = 0;
        c.fail_at = n;
        vw_renderer *r = NULL;
        int st = vw_renderer_new(ctx, &r, VW_RENDERER_SHEARWARP, NULL, cv);
        c.fail_at = 0;
        if (st == VW_OK) {
            vw_renderer_free(r);
            break;
        }
        assert_int_equal(st, VW_ERR_NOMEM);
        assert_null(r);
        assert_int_equal(vw_ctx_memory_in_use(ctx), before);
        failures++;
        assert_true(n < 1000);
    }
    assert_true(failures >= 3); /* the object, the encodings, the renderer */
    assert_int_equal(vw_ctx_memory_in_use(ctx), before);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_slice_aligned_gray),
        cmocka_unit_test(test_slice_aligned_rgb_thresholds),
        cmocka_unit_test(test_slice_aligned_anisotropic),
        cmocka_unit_test(test_slice_aligned_supersampled),
        cmocka_unit_test(test_supersample_raised_after_first_frame),
        cmocka_unit_test(test_slab_closed_form),
        cmocka_unit_test(test_composite_interrupted_spans),
        cmocka_unit_test(test_pool_failure_renders),
        cmocka_unit_test(test_renderer_object),
        cmocka_unit_test(test_renderer_new_allocation_failures),
        cmocka_unit_test(test_threads_bit_identical),
        cmocka_unit_test(test_no_allocation_per_frame),
        cmocka_unit_test(test_vs_raycast_gray),
        cmocka_unit_test(test_vs_raycast_rgb_anisotropic_thresholds),
        cmocka_unit_test(test_vs_raycast_magnified),
        cmocka_unit_test(test_vs_raycast_supersampled),
        cmocka_unit_test(test_vs_raycast_supersampled_cubic),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
