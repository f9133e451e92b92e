/* test_perspective.c - perspective views (vw_view.fov) in both renderers:
 * the camera against closed forms (a sphere's outline, a plate's edges),
 * the limit of a narrow field of view (the orthographic image), the two
 * renderers against each other, and the command line. */
#include "testutil.h"
#include "persp.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const vw_renderer_kind kinds[2] = { VW_RENDERER_RAYCAST, VW_RENDERER_SHEARWARP };
static const char *kind_name[2] = { "ray caster", "shear-warp" };

/* A gray n^3 volume (spacing sp): white, of opacity inside(i, j, k)
 * (0..1). */
typedef double (*inside_fn)(double i, double j, double k, const double *par);

static vw_classified *make_cv(vw_ctx *ctx, size_t n, const double sp[3], inside_fn inside,
                              const double *par)
{
    vw_classified *cv = NULL;
    size_t dim[3] = { n, n, n };
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, 1), VW_OK);
    uint8_t *v = cv->data;
    for (size_t k = 0; k < n; k++)
        for (size_t j = 0; j < n; j++)
            for (size_t i = 0; i < n; i++) {
                double a = inside((double)i, (double)j, (double)k, par);
                *v++ = a > 0 ? 255 : 0;
                *v++ = (uint8_t)lrint(255 * a);
            }
    return cv;
}

/* par: center (3), radius: opaque inside, with a linear edge two voxels
 * wide (smooth enough that neither renderer's interpolation moves it) */
static double in_ball(double i, double j, double k, const double *par)
{
    double x = i - par[0], y = j - par[1], z = k - par[2];
    double e = 0.5 + (par[3] - sqrt(x * x + y * y + z * z)) / 2;
    return e < 0 ? 0 : e > 1 ? 1 : e;
}

/* par: the plane j = par[0] */
static double in_plane(double i, double j, double k, const double *par)
{
    (void)i, (void)k;
    return j == par[0];
}

/* tests/data/brainsmall.den, in a buffer of its own (tu_data and tu_tmp
 * share theirs) */
static const char *brainsmall(void)
{
    static char path[4096];
    snprintf(path, sizeof path, "%s", tu_data("brainsmall.den"));
    return path;
}

static vw_view view_of(int w, int h, double az, double el, double zoom, double fov)
{
    vw_view v;
    vw_view_init(&v);
    v.width = w;
    v.height = h;
    v.azimuth = az;
    v.elevation = el;
    v.zoom = zoom;
    v.fov = fov;
    return v;
}

static vw_image *render(vw_ctx *ctx, const vw_classified *cv, vw_renderer_kind kind,
                        const vw_view *view)
{
    vw_renderer_opts ro;
    vw_renderer_opts_init(&ro);
    vw_renderer *r = NULL;
    if (vw_renderer_new(ctx, &r, kind, &ro, cv) != VW_OK)
        fail_msg("renderer: %s", vw_ctx_error(ctx));
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, view->width, view->height, cv->channels, 8), VW_OK);
    if (vw_renderer_render(r, img, view) != VW_OK)
        fail_msg("render: %s", vw_ctx_error(ctx));
    vw_renderer_free(r);
    return img;
}

static size_t bright(const vw_image *img, int row)
{
    size_t n = 0;
    const uint8_t *p = img->data;
    for (int v = row < 0 ? 0 : row; v < (row < 0 ? img->height : row + 1); v++)
        for (int u = 0; u < img->width; u++)
            n += p[(size_t)v * img->stride + (size_t)u] > 127;
    return n;
}

/* The camera's closed forms (voxwarp.h, vw_view_perspective). */
static double focal(const vw_view *v)
{
    return 0.5 * v->height / tan(0.5 * v->fov * M_PI / 180);
}

static double eye_distance(const vw_view *v, double R)
{
    int side = v->width < v->height ? v->width : v->height;
    return R * sqrt(1 + pow(2 * focal(v) / (v->zoom * side), 2));
}

/* A ball's outline is a circle of radius f r / sqrt(D^2 - r^2) pixels
 * about the image center.  What "inside the outline" means for a sampled
 * ball (where its interpolated edge makes a ray half opaque) is taken
 * from the orthographic image: its outline's radius over the scale gives
 * the effective radius r, as the chord a ray cuts through a ball depends
 * only on the ray's distance from its center. */
static void check_ball_outline(int k)
{
    vw_ctx *ctx = tu_ctx_new();
    const size_t n = 41;
    const double sp[3] = { 1, 1, 1 }, par[4] = { 20, 20, 20, 13.3 };
    vw_classified *cv = make_cv(ctx, n, sp, in_ball, par);
    double R = 0.5 * sqrt(3.0) * (double)(n - 1);
    vw_view o = view_of(256, 256, 17, 23, 1, 0);
    vw_image *img = render(ctx, cv, kinds[k], &o);
    double scale = 256 / (2 * R), r = sqrt((double)bright(img, -1) / M_PI) / scale;
    vw_image_free(img);
    const double cases[][5] = {
        /* azimuth, elevation, zoom, fov, height */
        { 0, 0, 1, 20, 256 },   { 30, 20, 1, 40, 256 },  { 77, -35, 1.5, 60, 256 },
        { 200, 60, 0.8, 90, 256 }, { 10, 5, 2.2, 30, 200 }, { 315, -80, 1, 120, 256 },
    };
    for (size_t c = 0; c < sizeof cases / sizeof cases[0]; c++) {
        vw_view v = view_of(256, (int)cases[c][4], cases[c][0], cases[c][1], cases[c][2],
                            cases[c][3]);
        img = render(ctx, cv, kinds[k], &v);
        double got = sqrt((double)bright(img, -1) / M_PI), D = eye_distance(&v, R);
        double want = focal(&v) * r / sqrt(D * D - r * r);
        print_message("%s: fov %g zoom %g: outline radius %.3f px, expected %.3f\n",
                      kind_name[k], v.fov, v.zoom, got, want);
        assert_true(fabs(got - want) < 0.5);
        vw_image_free(img);
    }
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

static void test_ball_outline_raycast(void **state)
{
    (void)state;
    check_ball_outline(0);
}

static void test_ball_outline_shearwarp(void **state)
{
    (void)state;
    check_ball_outline(1);
}

/* A one-voxel plate facing the viewer (the default view looks along +j,
 * the viewer on the -j side) spans the box of voxel centers across: its
 * image is f h / w pixels to either side of the center, h its half-width
 * and w = D + (j - c) its distance in front of the eye, so the near plate
 * looks larger than the far one by their distances' ratio.  Shear-warp
 * slices fade out over one voxel past the box (as orthographic ones do),
 * so there the half-opaque edge is h + 1/2 from the center. */
static void check_plate_edges(int k)
{
    vw_ctx *ctx = tu_ctx_new();
    const size_t n = 33;
    const double sp[3] = { 1, 1, 1 }, c = 16, R = 0.5 * sqrt(3.0) * 32;
    const double planes[2] = { 3, 29 }, fovs[3] = { 30, 50, 75 };
    for (int p = 0; p < 2; p++) {
        vw_classified *cv = make_cv(ctx, n, sp, in_plane, &planes[p]);
        for (int q = 0; q < 3; q++) {
            vw_view v = view_of(256, 256, 0, 0, 1, fovs[q]);
            vw_image *img = render(ctx, cv, kinds[k], &v);
            double w = eye_distance(&v, R) + (planes[p] - c);
            double a = focal(&v) * (16 + (kinds[k] == VW_RENDERER_SHEARWARP ? 0.5 : 0)) / w;
            /* the pixel centers u + 0.5 within a of the center 128 */
            double row = (double)bright(img, 128) / 2, col = 0;
            for (int y = 0; y < 256; y++)
                col += ((const uint8_t *)img->data)[(size_t)y * img->stride + 128] > 127;
            col /= 2;
            print_message("%s: plate j = %g, fov %g: half-width %.1f x %.1f px, "
                          "expected %.2f\n", kind_name[k], planes[p], v.fov, row, col, a);
            assert_true(fabs(row - a) <= 1.0);
            assert_true(fabs(col - a) <= 1.0);
            vw_image_free(img);
        }
        vw_classified_free(cv);
    }
    tu_ctx_done(ctx);
}

static void test_plate_edges_raycast(void **state)
{
    (void)state;
    check_plate_edges(0);
}

static void test_plate_edges_shearwarp(void **state)
{
    (void)state;
    check_plate_edges(1);
}

/* A smooth, partly transparent volume for image comparisons. */
static vw_classified *blob(vw_ctx *ctx, size_t n, const double sp[3])
{
    vw_classified *cv = NULL;
    size_t dim[3] = { n, n, n };
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, 3), VW_OK);
    uint8_t *v = cv->data;
    double h = 0.5 * (double)(n - 1);
    for (size_t k = 0; k < n; k++)
        for (size_t j = 0; j < n; j++)
            for (size_t i = 0; i < n; i++) {
                double x = (i - h) / h, y = (j - h) / h, z = (k - h) / h;
                double r = sqrt(x * x + y * y + z * z);
                double a = r < 0.85 ? 0.5 + 0.5 * cos(6 * x) * cos(5 * y) * cos(4 * z) : 0;
                *v++ = (uint8_t)lrint(255 * (0.5 + 0.5 * x * x));
                *v++ = (uint8_t)lrint(255 * (0.5 + 0.4 * y));
                *v++ = (uint8_t)lrint(255 * (0.5 - 0.4 * z));
                *v++ = (uint8_t)lrint(255 * 0.12 * a * a);
            }
    return cv;
}

static double psnr(vw_ctx *ctx, const vw_image *a, const vw_image *b)
{
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_OK);
    return d.psnr;
}

/* As the field of view narrows the eye moves away and the focal length
 * grows with it: the picture converges to the orthographic one. */
static void check_narrow_fov(int k)
{
    vw_ctx *ctx = tu_ctx_new();
    const double sp[3] = { 1, 1.2, 0.9 };
    vw_classified *cv = blob(ctx, 40, sp);
    vw_view o = view_of(160, 128, 35, 25, 1.2, 0);
    vw_image *ortho = render(ctx, cv, kinds[k], &o);
    double last = 0;
    const double fovs[3] = { 10, 1, 0.01 };
    for (int q = 0; q < 3; q++) {
        vw_view v = o;
        v.fov = fovs[q];
        vw_image *img = render(ctx, cv, kinds[k], &v);
        double p = psnr(ctx, img, ortho);
        print_message("%s: fov %g against orthographic: %.1f dB\n", kind_name[k], v.fov, p);
        assert_true(p > last - 0.1); /* better, or as good within noise */
        last = p;
        vw_image_free(img);
    }
    assert_true(last >= 45);
    vw_image_free(ortho);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

static void test_narrow_fov_raycast(void **state)
{
    (void)state;
    check_narrow_fov(0);
}

static void test_narrow_fov_shearwarp(void **state)
{
    (void)state;
    check_narrow_fov(1);
}

static double full(double i, double j, double k, const double *par)
{
    (void)i, (void)j, (void)k, (void)par;
    return 1;
}

/* Close up (the eye near the volume, which fills the picture), an opaque
 * white volume is white to the picture's last row and column in both
 * renderers (the warp's clipping of each row to the written box). */
static void test_close_up_fills_picture(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double sp[3] = { 1, 1.5, 1 };
    vw_classified *cv = make_cv(ctx, 24, sp, full, NULL);
    const double views[3][4] = { { 10, 15, 4, 70 }, { 200, -40, 6, 30 }, { 95, 80, 6, 40 } };
    for (int k = 0; k < 2; k++)
        for (int q = 0; q < 3; q++) {
            vw_view v = view_of(97, 61, views[q][0], views[q][1], views[q][2], views[q][3]);
            v.roll = 20 * q;
            vw_image *img = render(ctx, cv, kinds[k], &v);
            print_message("%s: close up %d: %zu of %d pixels white\n", kind_name[k], q,
                          bright(img, -1), 97 * 61);
            assert_int_equal(bright(img, -1), 97 * 61);
            vw_image_free(img);
        }
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* Zoomed in far along a diagonal, the eye reaches a corner of the box of
 * voxel centers: no principal axis has the volume on one side of the eye,
 * and shear-warp says so (the ray caster still renders the view). */
static void test_eye_inside(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double sp[3] = { 1, 1, 1 };
    vw_classified *cv = make_cv(ctx, 16, sp, full, NULL);
    vw_view v = view_of(32, 32, 45, atan(1 / sqrt(2.0)) * 180 / M_PI, 1e4, 60);
    vw_renderer_opts ro;
    vw_renderer_opts_init(&ro);
    vw_renderer *r = NULL;
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, 32, 32, 1, 8), VW_OK);
    assert_int_equal(vw_renderer_new(ctx, &r, VW_RENDERER_SHEARWARP, &ro, cv), VW_OK);
    assert_int_equal(vw_renderer_render(r, img, &v), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "eye is inside the volume"));
    vw_renderer_free(r);
    assert_int_equal(vw_renderer_new(ctx, &r, VW_RENDERER_RAYCAST, &ro, cv), VW_OK);
    assert_int_equal(vw_renderer_render(r, img, &v), VW_OK);
    vw_renderer_free(r);
    vw_image_free(img);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* Each pixel depends on nothing but the pixel: one thread and three give
 * the same perspective images, in both renderers, gray and RGB. */
static void test_threads_same_image(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double sp[3] = { 1, 1.3, 0.8 }, par[4] = { 14, 11, 15, 9 };
    vw_classified *cvs[2] = { blob(ctx, 30, sp), make_cv(ctx, 30, sp, in_ball, par) };
    for (int c = 0; c < 2; c++)
        for (int k = 0; k < 2; k++) {
            vw_image *img[2];
            for (int t = 0; t < 2; t++) {
                vw_renderer_opts ro;
                vw_renderer_opts_init(&ro);
                ro.render.threads = t ? 3 : 1;
                vw_renderer *r = NULL;
                assert_int_equal(vw_renderer_new(ctx, &r, kinds[k], &ro, cvs[c]), VW_OK);
                vw_view v = view_of(90, 70, 123, -33, 1.7, 55);
                assert_int_equal(vw_image_new(ctx, &img[t], 90, 70, cvs[c]->channels, 8), VW_OK);
                assert_int_equal(vw_renderer_render(r, img[t], &v), VW_OK);
                vw_renderer_free(r);
            }
            vw_image_diff d;
            assert_int_equal(vw_image_compare(ctx, &d, img[0], img[1], 0), VW_OK);
            assert_true(d.max_abs == 0);
            vw_image_free(img[0]);
            vw_image_free(img[1]);
        }
    vw_classified_free(cvs[0]);
    vw_classified_free(cvs[1]);
    tu_ctx_done(ctx);
}

/* The library's checks on the field of view. */
static void test_bad_fov(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t dim[3] = { 8, 8, 8 };
    const double sp[3] = { 1, 1, 1 };
    double P[3][4], M[3][4], eye[3];
    const double bad[] = { -1, 180, 200, NAN, INFINITY };
    for (size_t b = 0; b < sizeof bad / sizeof bad[0]; b++) {
        vw_view v = view_of(64, 64, 0, 0, 1, bad[b]);
        assert_int_equal(vw_view_matrix(ctx, M, &v, dim, sp), VW_ERR_ARG);
        assert_non_null(strstr(vw_ctx_error(ctx), "field of view"));
        assert_int_equal(vw_view_perspective(ctx, P, eye, &v, dim, sp), VW_ERR_ARG);
    }
    vw_view v = view_of(64, 64, 0, 0, 1, 0);
    assert_int_equal(vw_view_perspective(ctx, P, eye, &v, dim, sp), VW_ERR_ARG);
    /* the eye on the -j side at D from the center, looking along +j */
    v.fov = 60;
    assert_int_equal(vw_view_perspective(ctx, P, eye, &v, dim, sp), VW_OK);
    double R = 0.5 * sqrt(3.0) * 7, D = eye_distance(&v, R);
    assert_true(fabs(eye[0] - 3.5) < 1e-9 && fabs(eye[2] - 3.5) < 1e-9);
    assert_true(fabs(eye[1] - (3.5 - D)) < 1e-9);
    /* the center lands on the image center, D in front of the eye */
    double c[3];
    for (int r = 0; r < 3; r++)
        c[r] = P[r][0] * 3.5 + P[r][1] * 3.5 + P[r][2] * 3.5 + P[r][3];
    assert_true(fabs(c[2] - D) < 1e-9);
    assert_true(fabs(c[0] / c[2] - 32) < 1e-9 && fabs(c[1] / c[2] - 32) < 1e-9);
    tu_ctx_done(ctx);
}

/* --perspective: bad values are usage errors naming the option, in both
 * commands; a raycast render differs from the orthographic one. */
static void test_cli_option(void **state)
{
    (void)state;
    const char *bad[] = { "-1", "180", "500", "wide", "nan" };
    char png[4096], pat[4096];
    snprintf(png, sizeof png, "%s", tu_tmp("bad.png"));
    snprintf(pat, sizeof pat, "%s", tu_tmp("bad_%02d.png"));
    for (size_t b = 0; b < sizeof bad / sizeof bad[0]; b++) {
        char *err = NULL;
        assert_int_equal(tu_run(NULL, &err, "render '%s' --size 32 --perspective %s -o '%s'",
                                brainsmall(), bad[b], png), 2);
        assert_non_null(strstr(err, "--perspective"));
        free(err);
        assert_int_equal(tu_run(NULL, &err, "rotate '%s' --frames 2 --size 32 --perspective "
                                "%s -o '%s'", brainsmall(), bad[b], pat), 2);
        assert_non_null(strstr(err, "--perspective"));
        free(err);
    }
    char *out = NULL;
    assert_int_equal(tu_run(&out, NULL, "render --help"), 0);
    assert_non_null(strstr(out, "--perspective FOV"));
    free(out);
    char o[4096], p[4096], z[4096]; /* tu_tmp's buffer is static */
    snprintf(o, sizeof o, "%s", tu_tmp("o.png"));
    snprintf(p, sizeof p, "%s", tu_tmp("p.png"));
    snprintf(z, sizeof z, "%s", tu_tmp("z.png"));
    const char *fmt = "render '%s' --size 64 --renderer raycast %s -o '%s'";
    assert_int_equal(tu_run(NULL, NULL, fmt, brainsmall(), "", o), 0);
    assert_int_equal(tu_run(NULL, NULL, fmt, brainsmall(), "--perspective 50", p),
                     0);
    assert_int_equal(tu_run(NULL, NULL, fmt, brainsmall(), "--perspective 0", z),
                     0);
    size_t no, np, nz;
    unsigned char *bo = tu_slurp(o, &no), *bp = tu_slurp(p, &np), *bz = tu_slurp(z, &nz);
    assert_true(no != np || memcmp(bo, bp, no) != 0);
    assert_true(no == nz && memcmp(bo, bz, no) == 0);
    free(bo);
    free(bp);
    free(bz);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

static double png_psnr(const char *a, const char *b)
{
    vw_ctx *ctx = tu_ctx_new();
    vw_image *ia = NULL, *ib = NULL;
    assert_int_equal(vw_png_read(ctx, &ia, a), VW_OK);
    assert_int_equal(vw_png_read(ctx, &ib, b), VW_OK);
    double p = psnr(ctx, ia, ib);
    vw_image_free(ia);
    vw_image_free(ib);
    tu_ctx_done(ctx);
    return p;
}

/* Shear-warp against the ray caster in perspective on real data at
 * `nfov` fields of view from 20, 40, 60 degrees, `frames` views each (a
 * turn at 25 degrees of elevation from an azimuth of 11: no view along an
 * axis), with the orthographic goals: median >= 35 dB, worst >= 30 dB. */
static void check_real(const char *file, const char *prep, int nfov, int frames, int size)
{
    char vwc[4096], pat[2][4096], a[4096], b[4096];
    snprintf(vwc, sizeof vwc, "%s", tu_tmp("real.vwc"));
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' --preset mri-head %s -o '%s'",
                            tu_data(file), prep, vwc), 0);
    const double fovs[3] = { 20, 40, 60 };
    double p[64];
    int n = 0;
    for (int q = 0; q < 3; q++) {
        if (nfov == 1 && q != 1)
            continue;
        for (int k = 0; k < 2; k++) {
            snprintf(pat[k], sizeof pat[k], "%s", tu_tmp(k ? "rc_%d.png" : "sw_%d.png"));
            assert_int_equal(tu_run(NULL, NULL, "rotate '%s' --frames %d --size %d --azimuth 11 "
                                    "--elevation 25 --perspective %g --renderer %s --quiet "
                                    "-o '%s'", vwc, frames, size, fovs[q],
                                    k ? "raycast" : "shearwarp", pat[k]), 0);
        }
        for (int f = 0; f < frames; f++) {
            snprintf(a, sizeof a, pat[0], f);
            snprintf(b, sizeof b, pat[1], f);
            p[n++] = png_psnr(a, b);
        }
    }
    qsort(p, (size_t)n, sizeof p[0], cmp_double);
    double med = (p[(n - 1) / 2] + p[n / 2]) / 2;
    print_message("%s %s, perspective shear-warp vs ray caster: PSNR %.1f .. %.1f dB, "
                  "median %.1f\n", file, prep, p[0], p[n - 1], med);
    assert_true(med >= 35);
    assert_true(p[0] >= 30);
}

static void test_real_brainsmall(void **state)
{
    (void)state;
    check_real("brainsmall.den", "", 3, 4, 128);
    /* the camera mode (shaded per view for the central direction, in both) */
    check_real("brainsmall.den", "--lighting camera", 1, 4, 128);
}

static void test_real_ch2(void **state)
{
    (void)state;
    check_real("ch2.nii.gz", "", 3, 3, 96);
}

/* A gray classification rendered gray and RGB (the same opacities, r = g
 * = b = the gray value) gives the same perspective shear-warp image
 * channel for channel: the compositor's and the warp's gray and RGB
 * paths (vectors of different widths, their one-pixel or one-voxel
 * remainders: odd sizes, runs of any length) do the same arithmetic per
 * channel, so a slip in one of them shows here. */
/* The opacity tables' 1 - (1 - a / 255)^r, as vw__one_minus_exp computes
 * it, against libm's -expm1 for every byte and ratios from the nearest
 * to the thickest slices (and beyond its clamp); an odd count runs the
 * SIMD pairs and the plain-C tail. */
static void test_one_minus_exp(void **state)
{
    (void)state;
    double x[255], y[255];
    for (int a = 0; a < 255; a++)
        x[a] = log1p(-a / 255.0);
    const double r[] = { 0.05, 0.5, 1, 1.2247, 1.7321, 3, 8.8, 60, 200 };
    double worst = 0;
    for (size_t t = 0; t < sizeof r / sizeof r[0]; t++) {
        vw__one_minus_exp(y, x, r[t], 255);
        for (int a = 0; a < 255; a++) {
            double want = -expm1(fmax(r[t] * x[a], -700.0));
            worst = fmax(worst, fabs(y[a] - want));
        }
        assert_true(y[0] == 0);
    }
    assert_true(worst < 1e-15);
    double big = -1000, one;
    vw__one_minus_exp(&one, &big, 1, 1);
    assert_true(one == 1);
}

static void test_gray_rgb_same(void **state)
{
    (void)state;
    const char *sizes[2] = { "97x61", "130" };
    const double fovs[2] = { 25, 60 }, az[2] = { 37, 200 };
    for (int n = 0; n < 8; n++) {
        char path[2][4096];
        vw_image *img[2];
        vw_ctx *ctx = tu_ctx_new();
        for (int c = 0; c < 2; c++) {
            snprintf(path[c], sizeof path[c], "%s", tu_tmp(c ? "rgb.png" : "gray.png"));
            assert_int_equal(tu_run(NULL, NULL, "render '%s' --preset mri-head --size %s "
                                    "--azimuth %g --elevation 20 --perspective %g %s -o '%s'",
                                    brainsmall(), sizes[n & 1], az[n >> 1 & 1], fovs[n >> 2],
                                    c ? "--color rgb" : "", path[c]), 0);
            assert_int_equal(vw_png_read(ctx, &img[c], path[c]), VW_OK);
        }
        assert_int_equal(img[0]->channels, 1);
        assert_int_equal(img[1]->channels, 3);
        assert_int_equal(img[0]->width, img[1]->width);
        assert_int_equal(img[0]->height, img[1]->height);
        size_t differ = 0, lit = 0;
        for (int y = 0; y < img[0]->height; y++) {
            const uint8_t *g = (const uint8_t *)img[0]->data + (size_t)y * img[0]->stride;
            const uint8_t *rgb = (const uint8_t *)img[1]->data + (size_t)y * img[1]->stride;
            for (int x = 0; x < img[0]->width; x++) {
                lit += g[x] != g[0];
                for (int k = 0; k < 3; k++)
                    differ += rgb[3 * x + k] != g[x];
            }
        }
        /* the head is in the picture (a tenth of the smaller one) */
        assert_true(lit > (size_t)img[0]->width * (size_t)img[0]->height / 20);
        assert_int_equal(differ, 0);
        vw_image_free(img[0]);
        vw_image_free(img[1]);
        tu_ctx_done(ctx);
    }
}

/* A perspective rotation's frame k is the render at its angle, in both
 * renderers and in the camera lighting mode. */
static void test_rotate_frame_equals_render(void **state)
{
    (void)state;
    const char *opts[3] = { "", "--renderer raycast", "--lighting camera --depth-cue 1,1" };
    for (int o = 0; o < 3; o++) {
        char pat[4096], frame[4096], single[4096];
        snprintf(pat, sizeof pat, "%s", tu_tmp("rot_%d.png"));
        assert_int_equal(tu_run(NULL, NULL, "rotate '%s' --size 64 --elevation 20 --perspective "
                                "35 --frames 4 %s --quiet -o '%s'", brainsmall(),
                                opts[o], pat), 0);
        snprintf(frame, sizeof frame, pat, 1);
        snprintf(single, sizeof single, "%s", tu_tmp("single.png"));
        assert_int_equal(tu_run(NULL, NULL, "render '%s' --size 64 --elevation 20 --perspective "
                                "35 --azimuth 90 %s -o '%s'", brainsmall(), opts[o],
                                single), 0);
        size_t na, nb;
        unsigned char *a = tu_slurp(frame, &na), *b = tu_slurp(single, &nb);
        assert_true(na == nb && memcmp(a, b, na) == 0);
        free(a);
        free(b);
    }
}

/* Projection modes in perspective: the ray caster projects; the shear-warp
 * projector refuses with a message that says so. */
static void test_modes(void **state)
{
    (void)state;
    char *err = NULL, out[4096];
    snprintf(out, sizeof out, "%s", tu_tmp("m.png"));
    const char *cmd = "render '%s' --mode mip --size 48 --perspective 40 %s -o '%s'";
    assert_int_equal(tu_run(NULL, &err, cmd, brainsmall(), "", out), 1);
    assert_non_null(strstr(err, "orthographic views only"));
    free(err);
    if (tu_run(NULL, &err, cmd, brainsmall(), "--renderer raycast", out) != 0)
        fail_msg("raycast mip: %s", err);
    free(err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ball_outline_raycast),
        cmocka_unit_test(test_ball_outline_shearwarp),
        cmocka_unit_test(test_plate_edges_raycast),
        cmocka_unit_test(test_plate_edges_shearwarp),
        cmocka_unit_test(test_narrow_fov_raycast),
        cmocka_unit_test(test_narrow_fov_shearwarp),
        cmocka_unit_test(test_close_up_fills_picture),
        cmocka_unit_test(test_eye_inside),
        cmocka_unit_test(test_threads_same_image),
        cmocka_unit_test(test_bad_fov),
        cmocka_unit_test(test_cli_option),
        cmocka_unit_test(test_rotate_frame_equals_render),
        cmocka_unit_test(test_one_minus_exp),
        cmocka_unit_test(test_gray_rgb_same),
        cmocka_unit_test(test_modes),
        cmocka_unit_test(test_real_brainsmall),
        cmocka_unit_test(test_real_ch2),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
