/* test_raycast.c - the reference ray caster: closed forms, geometry,
 * symmetry, threads, anisotropic spacing, super-sampling. */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

/* A voxel's straight color (0..1) and opacity (0..1) at index (i, j, k). */
typedef void (*fill_fn)(const double p[3], const void *user, double rgb[3], double *a);

static vw_classified *make_cv(vw_ctx *ctx, size_t nx, size_t ny, size_t nz, const double sp[3],
                              int color, fill_fn fill, const void *user)
{
    vw_classified *cv = NULL;
    size_t dim[3] = { nx, ny, nz };
    double one[3] = { 1, 1, 1 };
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp ? sp : one, color), VW_OK);
    uint8_t *v = cv->data;
    for (size_t k = 0; k < nz; k++)
        for (size_t j = 0; j < ny; j++)
            for (size_t i = 0; i < nx; i++) {
                double p[3] = { (double)i, (double)j, (double)k }, rgb[3] = { 0, 0, 0 }, a = 0;
                fill(p, user, rgb, &a);
                for (int c = 0; c < color; c++)
                    *v++ = (uint8_t)lrint(255 * rgb[c]);
                *v++ = (uint8_t)lrint(255 * a);
            }
    return cv;
}

static vw_image *render(vw_ctx *ctx, const vw_classified *cv, const vw_view *view,
                        const vw_render_opts *o)
{
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, view->width, view->height, cv->color, 8), VW_OK);
    int st = vw_raycast(ctx, img, cv, view, o);
    if (st != VW_OK)
        fail_msg("vw_raycast: %s", vw_ctx_error(ctx));
    return img;
}

static vw_view view_at(int w, int h, double azimuth, double elevation)
{
    vw_view v;
    vw_view_init(&v);
    v.width = w;
    v.height = h;
    v.azimuth = azimuth;
    v.elevation = elevation;
    return v;
}

static uint8_t px(const vw_image *img, int u, int v, int c)
{
    return ((const uint8_t *)img->data)[(size_t)v * img->stride + (size_t)u * img->channels + c];
}

static int max_diff(const vw_image *a, const vw_image *b)
{
    int m = 0;
    for (int v = 0; v < a->height; v++)
        for (int u = 0; u < a->width; u++)
            for (int c = 0; c < a->channels; c++) {
                int d = abs(px(a, u, v, c) - px(b, u, v, c));
                if (d > m)
                    m = d;
            }
    return m;
}

/* ---- slab: equation 1's closed form ---- */

typedef struct { int axis; double lo, hi, a, rgb[3]; } slab_arg;

static void fill_slab(const double p[3], const void *user, double rgb[3], double *a)
{
    const slab_arg *s = user;
    if (p[s->axis] >= s->lo && p[s->axis] <= s->hi) {
        memcpy(rgb, s->rgb, sizeof s->rgb);
        *a = s->a;
    }
}

static uint8_t expect8(double v) { return (uint8_t)floor(v * 255 + 0.5); }

/* n voxels of opacity a along the ray composite to 1 - (1 - a)^n, and the
 * background shows through by (1 - a)^n; along y (the default view) and
 * along z (seen from above). */
static void test_slab_closed_form(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (int axis = 1; axis <= 2; axis++) {
        slab_arg s = { axis, 2, 6, 51 / 255.0, { 1, 128 / 255.0, 0 } };
        vw_classified *cv = make_cv(ctx, 9, 9, 9, NULL, 3, fill_slab, &s);
        vw_view v;
        vw_view_init(&v);
        v.width = v.height = 9; /* pixel 4's center is the volume's center */
        v.elevation = axis == 2 ? 90 : 0;
        vw_render_opts o;
        vw_render_opts_init(&o);
        o.background[0] = 0.25;
        o.background[1] = 0.5;
        o.background[2] = 1.0;
        vw_image *img = render(ctx, cv, &v, &o);
        double T = pow(1 - s.a, 5); /* transparency of the 5-voxel slab */
        for (int c = 0; c < 3; c++)
            assert_int_equal(px(img, 4, 4, c), expect8(s.rgb[c] * (1 - T) + o.background[c] * T));
        vw_image_free(img);
        vw_classified_free(cv);
    }
    vw_ctx_free(ctx);
}

/* Opacity correction: the whole 9-voxel ray sampled every half voxel (17
 * samples of 1 - (1 - a)^0.5) lets (1 - a)^8.5 of the background through. */
static void test_slab_half_step(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    slab_arg s = { 1, 0, 8, 40 / 255.0, { 0, 0, 0 } };
    vw_classified *cv = make_cv(ctx, 9, 9, 9, NULL, 1, fill_slab, &s);
    vw_view v = view_at(9, 9, 0, 0);
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.background[0] = o.background[1] = o.background[2] = 1;
    o.step = 0.5;
    vw_image *img = render(ctx, cv, &v, &o);
    assert_int_equal(px(img, 4, 4, 0), expect8(pow(1 - s.a, 8.5)));
    o.step = 1;
    vw_image *one = render(ctx, cv, &v, &o);
    assert_int_equal(px(one, 4, 4, 0), expect8(pow(1 - s.a, 9)));
    vw_image_free(one);
    vw_image_free(img);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* Early termination stops a ray at the first sample that brings its
 * opacity to the threshold: 9 voxels of 0.2 stop after 4 (1 - 0.8^4 =
 * 0.59 >= 0.5) instead of reaching 1 - 0.8^9. */
static void test_early_termination(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    slab_arg s = { 1, 0, 8, 51 / 255.0, { 1, 1, 1 } };
    vw_classified *cv = make_cv(ctx, 9, 9, 9, NULL, 1, fill_slab, &s);
    vw_view v = view_at(9, 9, 0, 0);
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.early_termination = 0.5;
    vw_image *img = render(ctx, cv, &v, &o);
    assert_int_equal(px(img, 4, 4, 0), expect8(1 - pow(1 - s.a, 4)));
    vw_image_free(img);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* ---- transparent volumes ---- */

static void fill_faint(const double p[3], const void *user, double rgb[3], double *a)
{
    (void)user;
    rgb[0] = p[0] / 16;
    rgb[1] = p[1] / 16;
    rgb[2] = 1;
    *a = *(const double *)user;
}

/* Opacity 0 (or at most the minimum opacity) everywhere: every pixel is
 * exactly the background, whatever the colors. */
static void test_transparent_is_background(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    double alphas[2] = { 0, 10 / 255.0 };
    for (int t = 0; t < 2; t++) {
        vw_classified *cv = make_cv(ctx, 16, 12, 10, NULL, 3, fill_faint, &alphas[t]);
        vw_view v;
        vw_view_init(&v);
        v.width = 40;
        v.height = 30;
        v.azimuth = 33;
        v.elevation = -21;
        v.roll = 7;
        vw_render_opts o;
        vw_render_opts_init(&o);
        o.background[0] = 0.2;
        o.background[1] = 0.4;
        o.background[2] = 0.6;
        o.min_opacity = t ? 10.5 / 255.0 : 0;
        vw_image *img = render(ctx, cv, &v, &o);
        for (int y = 0; y < v.height; y++)
            for (int x = 0; x < v.width; x++)
                for (int c = 0; c < 3; c++)
                    assert_int_equal(px(img, x, y, c), expect8(o.background[c]));
        vw_image_free(img);
        vw_classified_free(cv);
    }
    vw_ctx_free(ctx);
}

/* Just above the minimum opacity the same volume is no longer invisible
 * (so the test above tests the threshold, not an empty render). */
static void test_min_opacity_threshold(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    double a = 10 / 255.0;
    vw_classified *cv = make_cv(ctx, 16, 12, 10, NULL, 3, fill_faint, &a);
    vw_view v = view_at(32, 32, 0, 0);
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.min_opacity = 9.5 / 255.0;
    vw_image *img = render(ctx, cv, &v, &o);
    assert_true(px(img, 16, 16, 2) > 0);
    vw_image_free(img);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* ---- sphere silhouette ---- */

typedef struct { double c[3], r, sp[3]; } sphere_arg;

static void fill_sphere(const double p[3], const void *user, double rgb[3], double *a)
{
    const sphere_arg *s = user;
    double d2 = 0;
    for (int k = 0; k < 3; k++) {
        double d = (p[k] - s->c[k]) * s->sp[k];
        d2 += d * d;
    }
    rgb[0] = rgb[1] = rgb[2] = 1;
    *a = d2 <= s->r * s->r ? 1 : 0;
}

/* Radius of the silhouette from its area: the sum of the pixels' opacity
 * (white on black), super-sampled so that the pixel grid does not
 * quantize it. */
static double silhouette_radius(const vw_image *img)
{
    double n = 0;
    for (int v = 0; v < img->height; v++)
        for (int u = 0; u < img->width; u++)
            n += px(img, u, v, 0) / 255.0;
    return sqrt(n / M_PI);
}

/* An opaque sphere of radius 28.5 voxels (its surface midway between the
 * voxels inside and outside) is a disk of radius 28.5 * scale pixels,
 * within half a pixel, at several zooms and oblique views.  (Grazing rays
 * through the interpolated one-voxel edge accumulate opacity, which widens
 * the disk by about 0.4 voxel; voxels stay smaller than pixels here, so
 * that is at most 0.35 pixel.) */
static void test_sphere_silhouette(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    sphere_arg s = { { 31.5, 31.5, 31.5 }, 28.5, { 1, 1, 1 } };
    vw_classified *cv = make_cv(ctx, 64, 64, 64, NULL, 1, fill_sphere, &s);
    const struct { double zoom, az, el; } cases[] = {
        { 0.6, 0, 0 }, { 1.2, 0, 0 }, { 1.8, 0, 0 }, { 1.2, 37, 23 }, { 1.5, -70, 61 },
    };
    for (size_t t = 0; t < sizeof cases / sizeof cases[0]; t++) {
        vw_view v = view_at(48, 48, 0, 0);
        v.zoom = cases[t].zoom;
        v.azimuth = cases[t].az;
        v.elevation = cases[t].el;
        vw_render_opts o;
        vw_render_opts_init(&o);
        o.rays_per_pixel = 4;
        vw_image *img = render(ctx, cv, &v, &o);
        double want = s.r * vw_view_scale(&v, cv->dim, cv->spacing);
        double got = silhouette_radius(img);
        if (getenv("VW_TEST_VERBOSE"))
            print_message("zoom %g: radius %.3f px, expected %.3f\n", v.zoom, got, want);
        if (fabs(got - want) > 0.5)
            fail_msg("zoom %g az %g: radius %.3f px, expected %.3f", v.zoom, v.azimuth, got,
                     want);
        vw_image_free(img);
    }
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* ---- threads ---- */

static void fill_blobs(const double p[3], const void *user, double rgb[3], double *a)
{
    (void)user;
    double x = p[0] - 10, y = p[1] - 12, z = p[2] - 8;
    double r2 = x * x + 0.7 * y * y + 1.3 * z * z;
    rgb[0] = 0.5 + 0.5 * sin(p[0] * 0.4);
    rgb[1] = 0.5 + 0.5 * cos(p[1] * 0.3 + p[2] * 0.2);
    rgb[2] = p[2] / 20;
    *a = r2 < 70 ? 0.05 + 0.6 * (1 - r2 / 70) : (fmod(p[0] + p[1] + p[2], 5) < 1 ? 0.1 : 0);
}

/* The image does not depend on the thread count, to the byte. */
static void test_threads_identical(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv = make_cv(ctx, 21, 25, 17, NULL, 3, fill_blobs, NULL);
    vw_view v = view_at(37, 29, 20, 35);
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.rays_per_pixel = 2;
    o.early_termination = 0.95;
    vw_image *img[3];
    for (int t = 0; t < 3; t++) {
        o.threads = t + 1;
        img[t] = render(ctx, cv, &v, &o);
    }
    size_t bytes = (size_t)v.height * img[0]->stride;
    assert_memory_equal(img[0]->data, img[1]->data, bytes);
    assert_memory_equal(img[0]->data, img[2]->data, bytes);
    for (int t = 0; t < 3; t++)
        vw_image_free(img[t]);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* ---- 90-degree symmetry ---- */

/* A pinwheel: invariant under a 90-degree turn about z (through the
 * center of the 24 x 24 x 16 grid) but not under mirroring. */
static void fill_pinwheel(const double p[3], const void *user, double rgb[3], double *a)
{
    (void)user;
    double x = p[0] - 11.5, y = p[1] - 11.5, z = p[2] - 7.5;
    while (!(x > 0 && y >= 0)) { /* turn into the first quadrant */
        double t = x;
        x = -y;
        y = t;
    }
    int arm = y < 0.5 * x && x < 10 && fabs(z) < 5 + 0.3 * x;
    rgb[0] = x / 12;
    rgb[1] = 0.5 + z / 16;
    rgb[2] = 1 - y / 12;
    *a = arm ? 0.3 + 0.05 * x : 0;
}

/* Four 90-degree azimuth steps of a phantom with 90-degree symmetry about
 * the up axis give the same image each time (within rounding). */
static void test_pinwheel_azimuth_steps(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv = make_cv(ctx, 24, 24, 16, NULL, 3, fill_pinwheel, NULL);
    vw_view v = view_at(40, 40, 0, 0);
    v.elevation = 25;
    v.azimuth = 10;
    vw_image *first = render(ctx, cv, &v, NULL);
    for (int step = 1; step <= 4; step++) {
        v.azimuth = 10 + 90 * step;
        vw_image *img = render(ctx, cv, &v, NULL);
        assert_true(max_diff(first, img) <= 1);
        vw_image_free(img);
    }
    /* ...and a turn that is not a symmetry changes it */
    v.azimuth = 55;
    vw_image *other = render(ctx, cv, &v, NULL);
    assert_true(max_diff(first, other) > 20);
    vw_image_free(other);
    vw_image_free(first);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* dst(u, v) = src rotated 90 degrees clockwise on screen (square images). */
static void rotate_cw(vw_image *dst, const vw_image *src)
{
    int n = src->width;
    for (int v = 0; v < n; v++)
        for (int u = 0; u < n; u++)
            for (int c = 0; c < src->channels; c++)
                ((uint8_t *)dst->data)[(size_t)v * dst->stride + (size_t)u * dst->channels + c] =
                    px(src, v, n - 1 - u, c);
}

/* Seen from above (elevation 90) the azimuth turns the picture clockwise,
 * and a roll of 90 degrees turns it counterclockwise: a rotated asymmetric
 * phantom gives the rotated image, step by step, four steps returning to
 * the start. */
static void test_top_view_rotates_picture(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv = make_cv(ctx, 21, 21, 17, NULL, 3, fill_blobs, NULL);
    vw_view v = view_at(36, 36, 0, 0);
    v.elevation = 90;
    vw_image *start = render(ctx, cv, &v, NULL), *expect = NULL, *prev = start;
    assert_int_equal(vw_image_new(ctx, &expect, 36, 36, 3, 8), VW_OK);
    for (int step = 1; step <= 4; step++) {
        v.azimuth = 90 * step;
        vw_image *img = render(ctx, cv, &v, NULL);
        rotate_cw(expect, prev);
        assert_true(max_diff(expect, img) <= 1);
        if (prev != start)
            vw_image_free(prev);
        prev = img;
    }
    assert_true(max_diff(prev, start) <= 1);
    vw_image_free(prev);
    /* roll +90 at azimuth 0 undoes one clockwise turn: rolling back the
     * azimuth-90 picture gives the start */
    v.azimuth = 90;
    v.roll = 90;
    vw_image *rolled = render(ctx, cv, &v, NULL);
    assert_true(max_diff(rolled, start) <= 1);
    vw_image_free(rolled);
    vw_image_free(expect);
    vw_image_free(start);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* ---- anisotropic spacing ---- */

/* A smooth ellipsoidal cloud, in physical coordinates about the center
 * (16, 16, 16), with color varying along z. */
static void fill_cloud(const double p[3], const void *user, double rgb[3], double *a)
{
    const double *sp = user;
    double x = p[0] * sp[0] - 16, y = p[1] * sp[1] - 16, z = p[2] * sp[2] - 16;
    double r2 = (x * x + y * y) / 100 + z * z / 144;
    rgb[0] = 0.5 + 0.5 * sin(z / 4);
    rgb[1] = 0.5 + 0.4 * cos(x / 5);
    rgb[2] = 0.8;
    *a = 0.25 * exp(-2 * r2);
}

/* The same object sampled at spacing (1, 1, 2) and (1, 1, 1) renders the
 * same (the spacing is in the camera matrix; no resampling): RMSE below 2
 * and no sample off by more than 12 of 255, at a side and an oblique view,
 * while the (1, 1, 2) volume drawn as if cubic is far off. */
static void test_anisotropic_spacing(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    double s1[3] = { 1, 1, 1 }, s2[3] = { 1, 1, 2 };
    vw_classified *fine = make_cv(ctx, 33, 33, 33, s1, 3, fill_cloud, s1);
    vw_classified *thick = make_cv(ctx, 33, 33, 17, s2, 3, fill_cloud, s2);
    const double views[2][2] = { { 0, 0 }, { 35, 25 } };
    for (int t = 0; t < 2; t++) {
        vw_view v = view_at(48, 48, 0, 0);
        v.azimuth = views[t][0];
        v.elevation = views[t][1];
        vw_image *a = render(ctx, fine, &v, NULL), *b = render(ctx, thick, &v, NULL);
        vw_image_diff d;
        assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_OK);
        if (d.rmse > 2 || d.max_abs > 12)
            fail_msg("view %d: rmse %.3f, max %.0f", t, d.rmse, d.max_abs);
        vw_image_free(b);
        vw_image_free(a);
    }
    /* the same slices taken as cubic voxels: a squashed object */
    thick->spacing[2] = 1;
    vw_view v = view_at(48, 48, 0, 0);
    vw_image *a = render(ctx, fine, &v, NULL), *b = render(ctx, thick, &v, NULL);
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_OK);
    assert_true(d.rmse > 6);
    vw_image_free(b);
    vw_image_free(a);
    vw_classified_free(thick);
    vw_classified_free(fine);
    vw_ctx_free(ctx);
}

/* --pan moves the picture by whole pixels: X to the right, Y up. */
static void test_pan_shifts_picture(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv = make_cv(ctx, 21, 25, 17, NULL, 3, fill_blobs, NULL);
    vw_view v = view_at(40, 32, 30, 20);
    vw_image *a = render(ctx, cv, &v, NULL);
    v.pan[0] = 3;
    v.pan[1] = 2;
    vw_image *b = render(ctx, cv, &v, NULL);
    int worst = 0;
    for (int y = 0; y < 30; y++)
        for (int x = 3; x < 40; x++)
            for (int c = 0; c < 3; c++) {
                int d = abs(px(b, x, y, c) - px(a, x - 3, y + 2, c));
                worst = d > worst ? d : worst;
            }
    assert_true(worst <= 1);
    assert_true(max_diff(a, b) > 20); /* and it did move */
    vw_image_free(b);
    vw_image_free(a);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* ---- super-sampling ---- */

/* N x N rays per pixel average the sub-pixel centers: a 2x2 render equals
 * the 2x larger render (same zoom, so the same sub-pixel positions)
 * averaged over 2 x 2 blocks, within rounding. */
static void test_rays_per_pixel(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv = make_cv(ctx, 21, 25, 17, NULL, 3, fill_blobs, NULL);
    vw_view v = view_at(20, 16, 50, -15);
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.rays_per_pixel = 2;
    vw_image *small = render(ctx, cv, &v, &o);
    vw_view big = v;
    big.width *= 2;
    big.height *= 2;
    vw_image *large = render(ctx, cv, &big, NULL);
    int worst = 0, edges = 0;
    for (int y = 0; y < v.height; y++)
        for (int x = 0; x < v.width; x++)
            for (int c = 0; c < 3; c++) {
                int s = px(large, 2 * x, 2 * y, c) + px(large, 2 * x + 1, 2 * y, c) +
                        px(large, 2 * x, 2 * y + 1, c) + px(large, 2 * x + 1, 2 * y + 1, c);
                int d = abs(4 * px(small, x, y, c) - s);
                worst = d > worst ? d : worst;
                edges += px(large, 2 * x, 2 * y, c) != px(large, 2 * x + 1, 2 * y + 1, c);
            }
    assert_true(worst <= 4);  /* 4 x 0.5 (small pixel) + 4 x 0.5 (large) */
    assert_true(edges > 100); /* sub-pixels do differ: the average matters */
    vw_image_free(large);
    vw_image_free(small);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* ---- arguments ---- */

static void test_bad_arguments(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv = make_cv(ctx, 8, 8, 8, NULL, 1, fill_blobs, NULL);
    vw_view v = view_at(16, 16, 0, 0);
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, 16, 16, 3, 8), VW_OK); /* gray volume */
    assert_int_equal(vw_raycast(ctx, img, cv, &v, NULL), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "ray casting"));
    vw_image_free(img);
    assert_int_equal(vw_image_new(ctx, &img, 16, 16, 1, 8), VW_OK);
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.step = 0;
    assert_int_equal(vw_raycast(ctx, img, cv, &v, &o), VW_ERR_ARG);
    vw_render_opts_init(&o);
    o.rays_per_pixel = 0;
    assert_int_equal(vw_raycast(ctx, img, cv, &v, &o), VW_ERR_ARG);
    vw_render_opts_init(&o);
    o.background[1] = 2;
    assert_int_equal(vw_raycast(ctx, img, cv, &v, &o), VW_ERR_ARG);
    v.zoom = -1;
    assert_int_equal(vw_raycast(ctx, img, cv, &v, NULL), VW_ERR_ARG);
    vw_image_free(img);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

static void test_interrupt(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv = make_cv(ctx, 8, 8, 8, NULL, 1, fill_blobs, NULL);
    vw_view v = view_at(16, 16, 0, 0);
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, 16, 16, 1, 8), VW_OK);
    vw_ctx_interrupt(ctx);
    assert_int_equal(vw_raycast(ctx, img, cv, &v, NULL), VW_ERR_INTERRUPTED);
    vw_image_free(img);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_slab_closed_form),
        cmocka_unit_test(test_slab_half_step),
        cmocka_unit_test(test_early_termination),
        cmocka_unit_test(test_transparent_is_background),
        cmocka_unit_test(test_min_opacity_threshold),
        cmocka_unit_test(test_sphere_silhouette),
        cmocka_unit_test(test_threads_identical),
        cmocka_unit_test(test_pinwheel_azimuth_steps),
        cmocka_unit_test(test_top_view_rotates_picture),
        cmocka_unit_test(test_anisotropic_spacing),
        cmocka_unit_test(test_pan_shifts_picture),
        cmocka_unit_test(test_rays_per_pixel),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_interrupt),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
