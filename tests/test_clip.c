/* test_clip.c - clip planes (vw_render_opts.clip) in both renderers: a
 * ball cut through its center against the closed form of the half ball's
 * outline, shear-warp against the ray caster, planes fixed to the camera
 * or to the volume over a turn, threads, bad planes and the command line. */
#include "tu_cli.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const vw_renderer_kind kinds[2] = { VW_RENDERER_RAYCAST, VW_RENDERER_SHEARWARP };
static const char *kind_name[2] = { "ray caster", "shear-warp" };

#define N 41
#define C 20.0 /* the volume's center, in voxels */

/* A gray N^3 volume of spacing sp: white, of opacity a(i, j, k). */
typedef double (*field_fn)(double i, double j, double k);

static vw_classified *make_cv(vw_ctx *ctx, const double sp[3], field_fn a_of)
{
    vw_classified *cv = NULL;
    size_t dim[3] = { N, N, N };
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, 1), VW_OK);
    uint8_t *v = cv->data;
    for (size_t k = 0; k < N; k++)
        for (size_t j = 0; j < N; j++)
            for (size_t i = 0; i < N; i++) {
                double a = a_of((double)i, (double)j, (double)k);
                *v++ = a > 0 ? 255 : 0;
                *v++ = (uint8_t)lrint(255 * a);
            }
    return cv;
}

/* opaque inside radius 13.3 about the center, a linear edge two voxels wide */
static double ball(double i, double j, double k)
{
    double x = i - C, y = j - C, z = k - C;
    double e = 0.5 + (13.3 - sqrt(x * x + y * y + z * z)) / 2;
    return e < 0 ? 0 : e > 1 ? 1 : e;
}

/* nested translucent shells and a bar: detail for comparing the renderers */
static double shells(double i, double j, double k)
{
    double x = i - C, y = j - C, z = k - C, r = sqrt(x * x + y * y + z * z);
    double a = 0;
    if (fabs(r - 16) < 1.5)
        a = 0.25;
    else if (fabs(r - 10) < 1.5)
        a = 0.5;
    else if (r < 5)
        a = 0.9;
    if (fabs(x - 3) < 2 && fabs(y + 2) < 8)
        a = 0.7;
    return a;
}

static vw_clip_plane plane(double nx, double ny, double nz, double d, int frame)
{
    vw_clip_plane p = { { nx, ny, nz }, d, frame, 0 };
    return p;
}

static vw_image *render_opts(vw_ctx *ctx, const vw_classified *cv, vw_renderer_kind kind,
                             const vw_view *view, const vw_renderer_opts *ro)
{
    vw_renderer *r = NULL;
    if (vw_renderer_new(ctx, &r, kind, ro, cv) != VW_OK)
        fail_msg("renderer: %s", vw_ctx_error(ctx));
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, view->width, view->height, cv->channels, 8), VW_OK);
    if (vw_renderer_render(r, img, view) != VW_OK)
        fail_msg("render: %s", vw_ctx_error(ctx));
    vw_renderer_free(r);
    return img;
}

/* render() with shear-warp's supersampling ss (0: automatic) */
static vw_image *render_ss(vw_ctx *ctx, const vw_classified *cv, vw_renderer_kind kind,
                           const vw_view *view, int nclip, const vw_clip_plane *clip, int ss)
{
    vw_renderer_opts ro;
    vw_renderer_opts_init(&ro);
    ro.supersample = ss;
    ro.render.nclip = nclip;
    for (int c = 0; c < nclip; c++)
        ro.render.clip[c] = clip[c];
    return render_opts(ctx, cv, kind, view, &ro);
}

static vw_image *render(vw_ctx *ctx, const vw_classified *cv, vw_renderer_kind kind,
                        const vw_view *view, int nclip, const vw_clip_plane *clip)
{
    return render_ss(ctx, cv, kind, view, nclip, clip, 0);
}

static int px(const vw_image *img, int u, int v)
{
    return ((const uint8_t *)img->data)[(size_t)v * img->stride + (size_t)u];
}

static size_t bright(const vw_image *img, int u0, int u1)
{
    size_t n = 0;
    for (int v = 0; v < img->height; v++)
        for (int u = u0; u < u1; u++)
            n += px(img, u, v) > 127;
    return n;
}

/* The half ball {|x| <= r, n.x <= 0} seen along -z of the camera frame
 * (nc: the plane's normal there) covers the image point (x, y) when its
 * ray meets it: inside the outline circle and n.x <= 0 somewhere on the
 * chord, whose least n.x is nc_x x + nc_y y - |nc_z| sqrt(r^2 - x^2 - y^2). */
static int half_ball_covers(const double nc[3], double r, double x, double y)
{
    double s = r * r - x * x - y * y;
    return s >= 0 && nc[0] * x + nc[1] * y <= fabs(nc[2]) * sqrt(s);
}

/* the ball's fully opaque core */
#define OPAQUE_R 12.3

/* The length of the chord the half ball keeps of the ray through (x, y). */
static double kept_chord(const double nc[3], double r, double x, double y)
{
    double s = r * r - x * x - y * y;
    if (s < 0)
        return 0;
    s = sqrt(s);
    double lo = -s, hi = s, a = nc[0] * x + nc[1] * y, b = nc[2]; /* a + b z <= 0 */
    if (b > 0)
        hi = fmin(hi, -a / b);
    else if (b < 0)
        lo = fmax(lo, -a / b);
    else if (a > 0)
        return 0;
    return hi > lo ? hi - lo : 0;
}

/* The distance (pixels) from image point (x, y) to the nearest point the
 * closed form classifies otherwise, searched out to 3 pixels. */
static double boundary_distance(const double nc[3], double r, double sc, double x, double y)
{
    int in = half_ball_covers(nc, r, x, y);
    for (double d = 0.02; d <= 3; d += 0.02)
        for (int t = 0; t < 128; t++) {
            double a = 2 * M_PI * t / 128;
            if (half_ball_covers(nc, r, x + d * cos(a) / sc, y + d * sin(a) / sc) != in)
                return d;
        }
    return 3;
}

/* A ball cut by a plane through its center keeps exactly its half: every
 * pixel the renderer shows as covered (> 127) or not agrees with the
 * closed form of the half ball's outline, but for pixels whose center lies
 * within `tol` pixels of it, and for missed pixels whose ray keeps a chord
 * of the half ball's opaque core shorter than the sample spacing (near the
 * rim seen across the cut face, where the chord shrinks to nothing: it
 * holds one opaque sample or none by the sampling phase).  As in the
 * perspective tests, the ball's effective radius (where its interpolated
 * edge makes a ray half opaque) comes from the unclipped image's area.
 * S x S pixels: S / (40 sqrt 3) pixels per voxel; ss: shear-warp's
 * supersampling (0: automatic, none for these cubic voxels). */
static void check_half_ball(int kind, int S, int ss, double tol)
{
    vw_ctx *ctx = tu_ctx_new();
    const double sp[3] = { 1, 1, 1 };
    vw_classified *cv = make_cv(ctx, sp, ball);
    vw_view o = tu_view(S, 17, 23);
    vw_image *img = render_ss(ctx, cv, kinds[kind], &o, 0, NULL, ss);
    double R = 0.5 * sqrt(3.0) * (N - 1), sc = S / (2 * R);
    double r = sqrt((double)bright(img, 0, S) / M_PI) / sc;
    vw_image_free(img);
    const double views[][5] = {
        /* azimuth, elevation, normal (volume axes) */
        { 17, 23, 1, 0, 0 },     { 40, -35, 0.3, 1, 0.2 },  { 63, 50, -1, 0.5, 1 },
        { 110, 12, 0, 0, 1 },    { 200, -60, 1, 1, 1 },     { 250, 33, -0.2, 1, -0.7 },
        { 305, -20, 0.6, -1, 0.4 }, { 330, 75, 1, -0.3, 0 }, { 145, 41, 0.1, 0.2, -1 },
        { 80, -47, -1, -1, 0.5 },
    };
    double worst = 0, shorter = 0;
    for (size_t c = 0; c < sizeof views / sizeof views[0]; c++) {
        vw_view v = tu_view(S, views[c][0], views[c][1]);
        vw_clip_plane pl = plane(views[c][2], views[c][3], views[c][4], 0, VW_CLIP_VOLUME);
        img = render_ss(ctx, cv, kinds[kind], &v, 1, &pl, ss);
        /* the plane's normal in the camera frame: M's rows over the
         * scale, y flipped (vw_view_matrix) */
        double M[3][4], nc[3] = { 0, 0, 0 };
        assert_int_equal(vw_view_matrix(ctx, M, &v, cv->dim, cv->spacing), VW_OK);
        for (int row = 0; row < 3; row++)
            for (int a = 0; a < 3; a++)
                nc[row] += (row == 1 ? -1 : 1) * M[row][a] / sc * pl.normal[a];
        if (getenv("CLIP_DEBUG"))
            print_message("%s view %zu: the plane's normal in the camera frame (%.3f, %.3f, "
                          "%.3f)\n", kind_name[kind], c, nc[0], nc[1], nc[2]);
        size_t bad = 0, covered = 0;
        for (int y = 0; y < S; y++)
            for (int x = 0; x < S; x++) {
                double ex = (x + 0.5 - S / 2.0) / sc, ey = -(y + 0.5 - S / 2.0) / sc;
                int got = px(img, x, y) > 127;
                covered += got;
                if (got == half_ball_covers(nc, r, ex, ey))
                    continue;
                double d = boundary_distance(nc, r, sc, ex, ey);
                /* missed: allowed where the kept chord is shorter than the
                 * sample spacing (1 voxel) */
                double l = got ? INFINITY : kept_chord(nc, OPAQUE_R, ex, ey);
                double *w = l < 1 ? &shorter : &worst;
                *w = d > *w ? d : *w;
                bad += l >= 1 && d > tol;
                if (getenv("CLIP_DEBUG"))
                    print_message("  %s view %zu (%d, %d) got %d, %.2f px, chord %.2f\n",
                                  kind_name[kind], c, x, y,
                                  px(img, x, y), d, l);
            }
        if (bad)
            fail_msg("%s, view %zu: %zu pixels more than %g px off the half ball's outline",
                     kind_name[kind], c, bad, tol);
        /* not an empty or full image passing by accident */
        assert_true(covered > (size_t)(S * S) / 17);
        vw_image_free(img);
    }
    print_message("%s, %dx%d, supersampling %d: half ball, worst pixel %.2f px from the "
                  "outline (%.2f px where the kept chord is shorter than a sample step)\n",
                  kind_name[kind], S, S, ss, worst, shorter);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

static void test_half_ball_raycast(void **state)
{
    (void)state;
    check_half_ball(0, 128, 0, 0.5);
}

/* Shear-warp composites one pixel per voxel and warps that image: a plane
 * seen nearly edge-on cuts it along a row of intermediate pixels, which
 * the warp magnifies (whole pixels kept or removed: a staircase, 0.64 px
 * off at 1.85 pixels per voxel).  The kept row's edge pixels hold the
 * fraction of their footprint on the kept side, so the cut sits within
 * the pixel: at 0.92 pixels per voxel (64 x 64) no pixel is off (measured
 * 0.00), at 1.85 (128 x 128) within 0.35 (0.32; the rest is along the
 * columns, where rows are kept or removed whole), supersampled 2 x 2
 * within 0.15 (0.12). */
static void test_half_ball_shearwarp(void **state)
{
    (void)state;
    check_half_ball(1, 64, 0, 0.05);
    check_half_ball(1, 128, 0, 0.35);
    check_half_ball(1, 128, 2, 0.15);
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

static double psnr(vw_ctx *ctx, const vw_image *a, const vw_image *b)
{
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_OK);
    return d.psnr;
}

/* Shear-warp's PSNR against the ray caster for one view and options. */
static double renderers_psnr(vw_ctx *ctx, const vw_classified *cv, const vw_view *v,
                             const vw_renderer_opts *ro)
{
    vw_image *a = render_opts(ctx, cv, VW_RENDERER_RAYCAST, v, ro);
    vw_image *b = render_opts(ctx, cv, VW_RENDERER_SHEARWARP, v, ro);
    double d = psnr(ctx, a, b);
    vw_image_free(a);
    vw_image_free(b);
    return d;
}

/* The validation goals over np PSNRs p (sorted here): median >= 35 dB,
 * worst >= 30. */
static void psnr_goals(const char *what, double *p, int np)
{
    qsort(p, (size_t)np, sizeof p[0], cmp_double);
    double med = (p[(np - 1) / 2] + p[np / 2]) / 2;
    print_message("%s, shear-warp vs ray caster: PSNR %.1f .. %.1f dB, median %.1f\n", what,
                  p[0], p[np - 1], med);
    assert_true(med >= 35);
    assert_true(p[0] >= 30);
}

/* Shear-warp against the ray caster with clip planes (both frames,
 * through and off the center, one and two at once) at oblique views, on an
 * isotropic and an anisotropic grid (supersampled slices): the validation
 * goals, median >= 35 dB and worst >= 30 dB. */
static void test_renderers_agree(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double sps[2][3] = { { 1, 1, 1 }, { 1, 1, 2.5 } };
    const double views[][2] = { { 20, 30 }, { 55, -40 }, { 130, 25 }, { 200, 60 },
                                { 250, -15 }, { 300, 45 }, { 35, 70 }, { 160, -55 } };
    double p[2 * 8];
    int np = 0;
    for (int g = 0; g < 2; g++) {
        vw_classified *cv = make_cv(ctx, sps[g], shells);
        for (int c = 0; c < 8; c++) {
            vw_view v = tu_view(96, views[c][0], views[c][1]);
            vw_clip_plane pl[2] = { plane(1, 0.3 * c - 1, 0.5, 2.0 * c - 5, VW_CLIP_VOLUME),
                                    plane(0.2, -0.4, 1, 3, VW_CLIP_CAMERA) };
            vw_renderer_opts ro;
            vw_renderer_opts_init(&ro);
            ro.render.nclip = c % 3 == 2 ? 2 : 1;
            ro.render.clip[0] = pl[c % 3 == 1];
            ro.render.clip[1] = pl[1];
            p[np++] = renderers_psnr(ctx, cv, &v, &ro);
        }
        vw_classified_free(cv);
    }
    psnr_goals("clip planes", p, np);
    tu_ctx_done(ctx);
}

/* A plane fixed to the camera (x <= 0: the picture's right half removed)
 * stays put while the volume turns; one fixed to the volume (its x <= 0)
 * turns with it: at azimuth 0 the volume's x is the picture's x, at 90 it
 * points at the viewer and the half ball shows its whole disc. */
static void test_camera_and_volume_frames(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double sp[3] = { 1, 1, 1 };
    vw_classified *cv = make_cv(ctx, sp, ball);
    const int S = 96, h = S / 2 + 2; /* right of the center, past the edge's blur */
    for (int k = 0; k < 2; k++) {
        for (double az = 0; az <= 180; az += 45) {
            vw_view v = tu_view(S, az, 15);
            vw_clip_plane cam = plane(1, 0, 0, 0, VW_CLIP_CAMERA);
            vw_image *img = render(ctx, cv, kinds[k], &v, 1, &cam);
            assert_int_equal(bright(img, h, S), 0);
            assert_true(bright(img, 0, S / 2 - 2) > 300);
            vw_image_free(img);
        }
        vw_clip_plane vol = plane(1, 0, 0, 0, VW_CLIP_VOLUME);
        vw_view v0 = tu_view(S, 0, 0), v90 = tu_view(S, 90, 0);
        vw_image *a = render(ctx, cv, kinds[k], &v0, 1, &vol);
        vw_image *b = render(ctx, cv, kinds[k], &v90, 1, &vol);
        vw_image *full = render(ctx, cv, kinds[k], &v90, 0, NULL);
        assert_int_equal(bright(a, h, S), 0);
        assert_true(bright(b, h, S) > 300);
        /* the whole disc, its radius within half a pixel (the rim of the
         * cut face keeps half the chord of the ball's outline) */
        print_message("%s: the half ball seen along its cut's normal covers %zu pixels, the "
                      "ball %zu\n", kind_name[k], bright(b, 0, S), bright(full, 0, S));
        assert_true(fabs(sqrt((double)bright(b, 0, S) / M_PI) -
                         sqrt((double)bright(full, 0, S) / M_PI)) < 0.5);
        vw_image_free(a);
        vw_image_free(b);
        vw_image_free(full);
    }
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* A plane that clips nothing gives the image without planes, bit for bit;
 * one that clips everything the background; 1 and 2 threads agree. */
static void test_nothing_everything_threads(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double sp[3] = { 1, 1, 1.5 };
    vw_classified *cv = make_cv(ctx, sp, shells);
    vw_view v = tu_view(80, 37, 28);
    for (int k = 0; k < 2; k++) {
        vw_clip_plane none = plane(0.3, 1, -0.2, 1000, VW_CLIP_VOLUME);
        vw_clip_plane all = plane(0, 0.5, 1, -1000, VW_CLIP_CAMERA);
        vw_image *ref = render(ctx, cv, kinds[k], &v, 0, NULL);
        vw_image *a = render(ctx, cv, kinds[k], &v, 1, &none);
        assert_memory_equal(ref->data, a->data, ref->stride * (size_t)ref->height);
        vw_image *b = render(ctx, cv, kinds[k], &v, 1, &all);
        assert_int_equal(bright(b, 0, 80), 0);
        for (int y = 0; y < 80; y++)
            for (int x = 0; x < 80; x++)
                assert_int_equal(px(b, x, y), 0);
        vw_image_free(a);
        vw_image_free(b);
        vw_image_free(ref);
        vw_renderer_opts ro;
        vw_renderer_opts_init(&ro);
        ro.render.nclip = 2;
        ro.render.clip[0] = plane(1, 0.2, 0.1, 1, VW_CLIP_VOLUME);
        ro.render.clip[1] = plane(0, 1, 1, 4, VW_CLIP_CAMERA);
        ro.render.threads = 1;
        vw_image *t1 = render_opts(ctx, cv, kinds[k], &v, &ro);
        ro.render.threads = 2;
        vw_image *t2 = render_opts(ctx, cv, kinds[k], &v, &ro);
        assert_memory_equal(t1->data, t2->data, t1->stride * (size_t)t1->height);
        vw_image_free(t1);
        vw_image_free(t2);
    }
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* Perspective: the ray caster clips (a camera plane removes the right
 * half there too); the perspective shear-warp renderer refuses planes. */
static void test_perspective(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double sp[3] = { 1, 1, 1 };
    vw_classified *cv = make_cv(ctx, sp, ball);
    vw_view v = tu_view(96, 30, 20);
    v.fov = 40;
    vw_clip_plane cam = plane(1, 0, 0, 0, VW_CLIP_CAMERA);
    vw_image *img = render(ctx, cv, VW_RENDERER_RAYCAST, &v, 1, &cam);
    assert_int_equal(bright(img, 50, 96), 0);
    assert_true(bright(img, 0, 46) > 300);
    vw_renderer_opts ro;
    vw_renderer_opts_init(&ro);
    ro.render.nclip = 1;
    ro.render.clip[0] = cam;
    vw_renderer *r = NULL;
    assert_int_equal(vw_renderer_new(ctx, &r, VW_RENDERER_SHEARWARP, &ro, cv), VW_OK);
    assert_int_equal(vw_renderer_render(r, img, &v), VW_ERR_UNSUPPORTED);
    assert_non_null(strstr(vw_ctx_error(ctx), "clip planes"));
    vw_renderer_free(r);
    vw_image_free(img);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* The disc a capped camera plane through the ball's center leaves (the
 * front half removed: the cut face toward the viewer), lit by one white
 * light of intensity 0.6 from direction `dir` (camera frame): the mean and
 * the spread (max - min) of the pixels within 0.6 of the disc's radius. */
static void cut_disc(vw_ctx *ctx, const vw_classified *cv, vw_renderer_kind kind, int cap,
                     double lx, double ly, double lz, double *mean, int *spread)
{
    const int S = 96;
    vw_view v = tu_view(S, 35, 25);
    vw_renderer_opts ro;
    vw_renderer_opts_init(&ro);
    vw_lighting *lg = &ro.render.lighting;
    lg->nlights = 1;
    lg->light[0].dir[0] = lx;
    lg->light[0].dir[1] = ly;
    lg->light[0].dir[2] = lz;
    lg->light[0].intensity = 0.6;
    ro.render.nclip = 1;
    ro.render.clip[0] = plane(0, 0, 1, 0, VW_CLIP_CAMERA);
    ro.render.clip[0].cap = cap;
    vw_image *img = render_opts(ctx, cv, kind, &v, &ro);
    double R = 0.5 * sqrt(3.0) * (N - 1), sc = S / (2 * R), rd = 0.6 * 13.3 * sc, sum = 0;
    int lo = 255, hi = 0, n = 0;
    for (int y = 0; y < S; y++)
        for (int x = 0; x < S; x++) {
            double dx = x + 0.5 - S / 2.0, dy = y + 0.5 - S / 2.0;
            if (dx * dx + dy * dy > rd * rd)
                continue;
            int p = px(img, x, y);
            sum += p;
            n++;
            lo = p < lo ? p : lo;
            hi = p > hi ? p : hi;
        }
    assert_true(n > 300);
    *mean = sum / n;
    *spread = hi - lo;
    vw_image_free(img);
}

/* Capping shades the cut face as a surface of the plane's normal: the
 * ball's interior has no gradient (no normal: ambient only), capped it is
 * a flat lit disc, its brightness uniform and following equation 2 as the
 * light turns (from the viewer, then 45 degrees aside: diffuse N.L and
 * specular (N.H)^n of the plane's normal), in both renderers; uncapped,
 * the light's direction changes nothing.  The baked mode refuses capping. */
static void test_capping(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double sp[3] = { 1, 1, 1 };
    vw_classified *cv = make_cv(ctx, sp, ball);
    for (int k = 0; k < 2; k++) {
        vw_renderer_opts ro;
        vw_renderer_opts_init(&ro);
        ro.render.nclip = 1;
        ro.render.clip[0] = plane(0, 0, 1, 0, VW_CLIP_CAMERA);
        ro.render.clip[0].cap = 1;
        vw_renderer *r = NULL;
        vw_image *img = NULL;
        vw_view v = tu_view(16, 0, 0);
        assert_int_equal(vw_image_new(ctx, &img, 16, 16, 1, 8), VW_OK);
        assert_int_equal(vw_renderer_new(ctx, &r, kinds[k], &ro, cv), VW_OK);
        assert_int_equal(vw_renderer_render(r, img, &v), VW_ERR_UNSUPPORTED);
        assert_non_null(strstr(vw_ctx_error(ctx), "capping needs camera lighting"));
        vw_renderer_free(r);
        vw_image_free(img);
    }
    assert_int_equal(vw_classified_add_normals(cv), VW_OK); /* all code 0 */
    const vw_lighting *lg = NULL;
    vw_renderer_opts ro;
    vw_renderer_opts_init(&ro);
    lg = &ro.render.lighting;
    assert_true(lg->depth_cue[1] == 0);
    /* equation 2 for N = V = z, white light of intensity 0.6 along L */
    double ka = lg->ambient[0], kd = lg->diffuse[0], ks = lg->specular[0], k1 = lg->depth_cue[0];
    double h45 = cos(M_PI / 8);
    double f0 = ka + 0.6 * (kd + ks) / k1, f45 = ka + 0.6 * (kd * sqrt(0.5) +
                                                             ks * pow(h45, lg->shininess)) / k1;
    assert_true(f0 < 1); /* not saturated */
    for (int k = 0; k < 2; k++) {
        double m0, m45, u0, u45;
        int s0, s45, t0, t45;
        cut_disc(ctx, cv, kinds[k], 1, 0, 0, 1, &m0, &s0);
        cut_disc(ctx, cv, kinds[k], 1, 1, 0, 1, &m45, &s45);
        cut_disc(ctx, cv, kinds[k], 0, 0, 0, 1, &u0, &t0);
        cut_disc(ctx, cv, kinds[k], 0, 1, 0, 1, &u45, &t45);
        print_message("%s: capped disc %.1f (spread %d) lit from the viewer, %.1f (spread %d) "
                      "at 45 degrees, ratio %.3f (equation 2: %.3f); uncapped %.1f, %.1f\n",
                      kind_name[k], m0, s0, m45, s45, m45 / m0, f45 / f0, u0, u45);
        assert_true(fabs(m0 - 255 * f0) < 4);
        assert_true(fabs(m45 / m0 - f45 / f0) < 0.02);
        assert_true(s0 <= 2 && s45 <= 2);
        assert_true(fabs(u0 - u45) < 0.5);
        assert_true(u0 < 0.5 * m45);
    }
    vw_classified_free(cv);
    /* oblique capped planes of both frames through translucent shells:
     * the renderers agree as without capping (median >= 35 dB, worst >= 30) */
    cv = make_cv(ctx, sp, shells);
    assert_int_equal(vw_classified_add_normals(cv), VW_OK);
    const double views[][2] = { { 20, 30 }, { 130, 25 }, { 250, -15 }, { 35, 70 } };
    double p[4];
    for (int c = 0; c < 4; c++) {
        vw_view v = tu_view(96, views[c][0], views[c][1]);
        ro.render.nclip = 1;
        ro.render.clip[0] = c % 2 ? plane(0.2, -0.4, 1, 3, VW_CLIP_CAMERA)
                                  : plane(1, 0.3 * c - 1, 0.5, 2.0 * c - 3, VW_CLIP_VOLUME);
        ro.render.clip[0].cap = 1;
        p[c] = renderers_psnr(ctx, cv, &v, &ro);
    }
    psnr_goals("capped planes", p, 4);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* Bad planes: VW_ERR_ARG from both renderers, naming the plane. */
static void test_bad_planes(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double sp[3] = { 1, 1, 1 };
    vw_classified *cv = make_cv(ctx, sp, ball);
    vw_view v = tu_view(16, 0, 0);
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, 16, 16, 1, 8), VW_OK);
    const char *what[5] = { "must be 0..8", "not zero", "offset finite", "unknown frame",
                            "cap 2: must be 0 or 1" };
    for (int k = 0; k < 2; k++)
        for (int b = 0; b < 5; b++) {
            vw_renderer_opts ro;
            vw_renderer_opts_init(&ro);
            ro.render.nclip = 1;
            ro.render.clip[0] = plane(1, 0, 0, 0, VW_CLIP_VOLUME);
            if (b == 0)
                ro.render.nclip = VW_CLIP_MAX + 1;
            else if (b == 1)
                ro.render.clip[0].normal[0] = 0;
            else if (b == 2)
                ro.render.clip[0].offset = NAN;
            else if (b == 3)
                ro.render.clip[0].frame = 7;
            else
                ro.render.clip[0].cap = 2;
            vw_renderer *r = NULL;
            assert_int_equal(vw_renderer_new(ctx, &r, kinds[k], &ro, cv), VW_OK);
            assert_int_equal(vw_renderer_render(r, img, &v), VW_ERR_ARG);
            if (!strstr(vw_ctx_error(ctx), what[b]))
                fail_msg("%s: '%s' lacks '%s'", kind_name[k], vw_ctx_error(ctx), what[b]);
            vw_renderer_free(r);
        }
    vw_image_free(img);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* The command line: --clip renders (render and rotate), bad values are
 * usage errors, projections refuse planes. */
static void test_cli(void **state)
{
    (void)state;
    const char *in = T("ball.nrrd"), *out = T("clip.png"), *dir = T("clipframes");
    tu_mkdir("clipframes");
    RUN_OK("phantom sphere --size 24 -o '%s'", in);
    RUN_OK("render '%s' --iso 0.5:1:1 --size 32 --clip 1,0,0 --clip 0,1,1:-0.2:camera "
           "-o '%s'", in, out);
    RUN_OK("rotate '%s' --iso 0.5:1:1 --size 32 --frames 2 --clip 0,0,1:0.1 -o '%s/f%%02d.png'", in, dir);
    RUN_OK("render '%s' --iso 0.5:1:1 --lighting camera --size 32 --clip 0,0,1:cap "
           "--clip 1,0,0:2:camera:cap -o '%s'", in, out);
    const char *bad[] = { "1,0", "0,0,0", "1,0,0:x", "1,0,0:1:cam", "1,0,0:1:camera:2",
                          "1,0,nan", "1,0,0:inf", "", "1,0,0:cap:camera", "1,0,0:cap:cap",
                          "1,0,0:1:camera:cap:x" };
    char cmd[1024];
    for (size_t b = 0; b < sizeof bad / sizeof bad[0]; b++) {
        snprintf(cmd, sizeof cmd, "render '%s' --iso 0.5:1:1 --clip '%s' -o '%s'", in, bad[b],
                 out);
        expect(2, "--clip", cmd);
    }
    snprintf(cmd, sizeof cmd, "render '%s' --iso 0.5:1:1 --clip 1,0,0 --clip 1,0,0 --clip "
             "1,0,0 --clip 1,0,0 --clip 1,0,0 --clip 1,0,0 --clip 1,0,0 --clip 1,0,0 --clip "
             "1,0,0 -o '%s'", in, out);
    expect(2, "at most 8", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --iso 0.5:1:1 --clip 1,0,0:cap -o '%s'", in, out);
    expect(1, "capping needs camera lighting", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --mode mip --clip 1,0,0 -o '%s'", in, out);
    expect(2, "--clip applies to composited renders", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --iso 0.5:1:1 --perspective 30 --clip 1,0,0 -o '%s'",
             in, out);
    expect(1, "clip planes with a perspective view", cmd);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_half_ball_raycast),
        cmocka_unit_test(test_half_ball_shearwarp),
        cmocka_unit_test(test_renderers_agree),
        cmocka_unit_test(test_camera_and_volume_frames),
        cmocka_unit_test(test_nothing_everything_threads),
        cmocka_unit_test(test_perspective),
        cmocka_unit_test(test_capping),
        cmocka_unit_test(test_bad_planes),
        cmocka_unit_test(test_cli),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
