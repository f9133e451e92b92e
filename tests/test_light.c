/* test_light.c - the camera ("per-view") lighting mode: the normal code,
 * the precompute's normal plane and encodings, both renderers shading per
 * view and agreeing, lights fixed to the camera and to the volume, colored
 * lights, the depth cue along each view, and the cache of the mode. */
#include "testutil.h"

#include "render_common.h"
#include "rle_build.h"
#include "shearwarp.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static double angle_deg(const double a[3], const double b[3])
{
    double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
    d = d > 1 ? 1 : d < -1 ? -1 : d;
    return acos(d) * 180.0 / M_PI;
}

static int cmp_double(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

/* The octahedral code's angular error over random directions (the figures
 * voxwarp.h quotes), every code's direction unit, code 0 for no gradient. */
static void test_normal_code_error(void **state)
{
    (void)state;
    enum { N = 200000 };
    double *err = malloc(N * sizeof *err);
    assert_non_null(err);
    srand(17);
    for (int t = 0; t < N; t++) {
        double n[3], m[3], r = 0;
        do {
            r = 0;
            for (int a = 0; a < 3; a++) {
                n[a] = 2.0 * rand() / RAND_MAX - 1.0;
                r += n[a] * n[a];
            }
        } while (r > 1 || r < 1e-6);
        for (int a = 0; a < 3; a++)
            n[a] /= sqrt(r);
        uint16_t q = vw_normal_encode(n);
        assert_true(q != 0);
        vw_normal_decode(q, m);
        err[t] = angle_deg(n, m);
    }
    qsort(err, N, sizeof *err, cmp_double);
    double median = err[N / 2], worst = err[N - 1];
    print_message("normal code: median %.3f, worst %.3f degrees\n", median, worst);
    assert_true(median < 0.35);
    assert_true(worst < 1.0);
    free(err);
    double zero[3] = { 0, 0, 0 }, d[3];
    assert_int_equal(vw_normal_encode(zero), 0);
    vw_normal_decode(0, d);
    assert_true(d[0] == 0 && d[1] == 0 && d[2] == 0);
    double down[3] = { 0, 0, -1 };
    assert_true(vw_normal_encode(down) != 0); /* -z keeps a code of its own */
    vw_normal_decode(vw_normal_encode(down), d);
    assert_true(angle_deg(down, d) < 0.01);
}

/* A sphere (phantom, radius 0.6) classified as one opaque isosurface. */
static void sphere_params(vw_params *p, int channels, int lighting)
{
    vw_params_init(p);
    p->prep.window_mode = VW_WINDOW_VALUE;
    p->prep.window[0] = 0;
    p->prep.window[1] = 1;
    p->transfer.nopacity = p->transfer.ngradient = 0;
    p->transfer.niso = 1;
    /* r = 2.5: the one-voxel edge of the phantom gives an opaque shell */
    p->transfer.iso[0] = (vw_iso){ 0.5, VW_UNIT_WINDOW, 1.0, 2.5, { 1, 1, 1 } };
    p->channels = channels;
    p->lighting = lighting;
}

/* k_a + k_d + k_s = 1: the baked colors never clip (S <= 1) */
static void unclipped(vw_shading *s)
{
    for (int c = 0; c < 3; c++) {
        s->ambient[c] = 0.1;
        s->diffuse[c] = 0.6;
        s->specular[c] = 0.3;
    }
}

static vw_classified *sphere_cv(vw_ctx *ctx, size_t n, int channels, int lighting,
                                vw_volume **volp)
{
    vw_volume *vol = NULL;
    vw_classified *cv = NULL;
    vw_params p;
    assert_int_equal(vw_phantom(ctx, &vol, "sphere", n), VW_OK);
    sphere_params(&p, channels, lighting);
    unclipped(&p.shading);
    assert_int_equal(vw_classify_volume(ctx, &cv, vol, &p), VW_OK);
    if (volp)
        *volp = vol;
    else
        vw_volume_free(vol);
    return cv;
}

static vw_image *sw_render(vw_ctx *ctx, const vw_rle *rle, int channels, const vw_view *view,
                           const vw_render_opts *o)
{
    vw_image *img = NULL;
    vw_shearwarp *sw = NULL;
    assert_int_equal(vw_image_new(ctx, &img, view->width, view->height, channels, 8), VW_OK);
    assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
    int st = vw_shearwarp_render(sw, img, view, o);
    if (st)
        fail_msg("shear-warp: %s", vw_ctx_error(ctx));
    vw_shearwarp_free(sw);
    return img;
}

static vw_image *rc_render(vw_ctx *ctx, const vw_classified *cv, const vw_view *view,
                           const vw_render_opts *o)
{
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, view->width, view->height, cv->channels, 8),
                     VW_OK);
    int st = vw_raycast(ctx, img, cv, view, o);
    if (st)
        fail_msg("ray caster: %s", vw_ctx_error(ctx));
    return img;
}

static double mean_of(const vw_image *img, int ch)
{
    double s = 0;
    for (int v = 0; v < img->height; v++)
        for (int u = 0; u < img->width; u++)
            s += ((const uint8_t *)img->data)[(size_t)v * img->stride +
                                              (size_t)u * img->channels + ch];
    return s / ((double)img->width * img->height);
}

static double psnr(vw_ctx *ctx, const vw_image *a, const vw_image *b)
{
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_OK);
    return d.psnr;
}

/* The camera mode's precompute: unshaded colors and a normal per voxel
 * that points out of the sphere; the streaming encoder gives the bytes of
 * vw_classify_volume + vw_rle_build, for any thread count. */
static void test_precompute_camera(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *vol;
    for (int ch = 1; ch <= 3; ch += 2) {
        vw_classified *cv = sphere_cv(ctx, 40, ch, VW_LIGHTING_CAMERA, &vol);
        assert_non_null(cv->normal);
        size_t n = 0, far = 0;
        for (size_t k = 0; k < 40; k++)
            for (size_t j = 0; j < 40; j++)
                for (size_t i = 0; i < 40; i++) {
                    size_t v = (k * 40 + j) * 40 + i;
                    if (cv->data[v * (size_t)(ch + 1) + (size_t)ch] < 128)
                        continue;
                    /* unshaded white material: every channel 255 */
                    assert_int_equal(cv->data[v * (size_t)(ch + 1)], 255);
                    double r[3] = { i - 19.5, j - 19.5, k - 19.5 }, m[3], rn;
                    rn = sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
                    for (int a = 0; a < 3; a++)
                        r[a] /= rn;
                    assert_true(cv->normal[v] != 0);
                    vw_normal_decode(cv->normal[v], m);
                    n++;
                    far += angle_deg(r, m) > 20;
                }
        assert_true(n > 1000);
        assert_true(far * 50 < n); /* central differences of a sampled edge */
        vw_params p;
        sphere_params(&p, ch, VW_LIGHTING_CAMERA);
        vw_rle *a = NULL, *b = NULL;
        assert_int_equal(vw_rle_build(ctx, &a, cv, 0.0), VW_OK);
        for (int t = 1; t <= 3; t += 2) {
            vw_ctx_set_threads(ctx, t);
            assert_int_equal(vw_rle_classify(ctx, &b, vol, &p, 0.0), VW_OK);
            assert_true(a->lit && b->lit);
            assert_int_equal(a->vbytes, ch + 3);
            assert_int_equal(a->nvox, b->nvox);
            for (int ax = 0; ax < 3; ax++) {
                assert_int_equal(a->axis[ax].nruns, b->axis[ax].nruns);
                assert_memory_equal(a->axis[ax].runs, b->axis[ax].runs, a->axis[ax].nruns);
                assert_memory_equal(a->axis[ax].vox, b->axis[ax].vox,
                                    a->nvox * (size_t)a->vbytes);
            }
            vw_rle_free(b);
        }
        /* and the encodings decode back to the classified volume and its normals */
        vw_classified *back = NULL;
        assert_int_equal(vw_classified_new(ctx, &back, cv->dim, cv->spacing, ch), VW_OK);
        assert_int_equal(vw_classified_add_normals(back), VW_OK);
        for (int ax = 0; ax < 3; ax++) {
            assert_int_equal(vw_rle_decode(a, ax, back), VW_OK);
            assert_memory_equal(back->data, cv->data, 40 * 40 * 40 * (size_t)(ch + 1));
            for (size_t v = 0; v < 40 * 40 * 40; v++)
                if (cv->data[v * (size_t)(ch + 1) + (size_t)ch])
                    assert_int_equal(back->normal[v], cv->normal[v]);
        }
        vw_classified_free(back);
        vw_rle_free(a);
        vw_classified_free(cv);
        vw_volume_free(vol);
    }
    vw_ctx_set_threads(ctx, 0);
    tu_ctx_done(ctx);
}

/* The same with an opacity blur, which holds the whole classified volume
 * (and its normals) before encoding. */
static void test_precompute_camera_blur(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *vol = NULL;
    vw_classified *cv = NULL;
    vw_rle *a = NULL, *b = NULL;
    vw_params p;
    assert_int_equal(vw_phantom(ctx, &vol, "sphere", 32), VW_OK);
    sphere_params(&p, 3, VW_LIGHTING_CAMERA);
    p.blur_opacity = 1.0;
    assert_int_equal(vw_classify_volume(ctx, &cv, vol, &p), VW_OK);
    assert_non_null(cv->normal);
    assert_int_equal(vw_rle_build(ctx, &a, cv, 0.02), VW_OK);
    assert_int_equal(vw_rle_classify(ctx, &b, vol, &p, 0.02), VW_OK);
    assert_int_equal(a->nvox, b->nvox);
    for (int ax = 0; ax < 3; ax++)
        assert_memory_equal(a->axis[ax].vox, b->axis[ax].vox, a->nvox * (size_t)a->vbytes);
    vw_rle_free(a);
    vw_rle_free(b);
    vw_classified_free(cv);
    vw_volume_free(vol);
    tu_ctx_done(ctx);
}

/* The two-stage path makes baked volumes: given a camera-mode volume to
 * overwrite, it drops the normals (else the renderers would shade the
 * baked colors again). */
static void test_reclassify_drops_normals(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *vol = NULL, *f1 = NULL;
    vw_classified *cv = sphere_cv(ctx, 24, 1, VW_LIGHTING_CAMERA, &vol);
    vw_params p;
    sphere_params(&p, 1, VW_LIGHTING_BAKED);
    unclipped(&p.shading); /* as sphere_cv */
    vw_prep_info info;
    vw_shaded *sh = NULL;
    assert_int_equal(vw_prep(ctx, &f1, &info, vol, &p.prep), VW_OK);
    assert_int_equal(vw_shaded_new(ctx, &sh, f1, &info, &p.shading, 1), VW_OK);
    assert_non_null(cv->normal);
    assert_int_equal(vw_shaded_classify(ctx, &cv, sh, &p.transfer, 0), VW_OK);
    assert_null(cv->normal);
    vw_classified *baked = sphere_cv(ctx, 24, 1, VW_LIGHTING_BAKED, NULL);
    assert_memory_equal(cv->data, baked->data, 24 * 24 * 24 * 2);
    vw_classified_free(baked);
    vw_shaded_free(sh);
    vw_volume_free(f1);
    vw_volume_free(vol);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* A turntable under lights fixed to the camera keeps the lit side toward
 * the viewer: the sphere's mean brightness varies by < 10 % over a turn;
 * baked, the lit side turns away (far more). */
static void test_turntable_brightness(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *cam = sphere_cv(ctx, 48, 1, VW_LIGHTING_CAMERA, NULL);
    vw_classified *bak = sphere_cv(ctx, 48, 1, VW_LIGHTING_BAKED, NULL);
    vw_rle *rc = NULL, *rb = NULL;
    assert_int_equal(vw_rle_build(ctx, &rc, cam, 0.0), VW_OK);
    assert_int_equal(vw_rle_build(ctx, &rb, bak, 0.0), VW_OK);
    vw_render_opts o;
    vw_render_opts_init(&o);
    double lo[2] = { 1e9, 1e9 }, hi[2] = { 0, 0 };
    for (int az = 0; az < 360; az += 30) {
        vw_view v = tu_view(96, az, 20);
        vw_image *a = sw_render(ctx, rc, 1, &v, &o), *b = sw_render(ctx, rb, 1, &v, &o);
        double m[2] = { mean_of(a, 0), mean_of(b, 0) };
        for (int t = 0; t < 2; t++) {
            lo[t] = fmin(lo[t], m[t]);
            hi[t] = fmax(hi[t], m[t]);
        }
        vw_image_free(a);
        vw_image_free(b);
    }
    double vc = (hi[0] - lo[0]) / hi[0], vb = (hi[1] - lo[1]) / hi[1];
    print_message("turntable brightness variation: camera %.3f, baked %.3f\n", vc, vb);
    assert_true(vc < 0.10);
    assert_true(vb > 2 * vc && vb > 0.10);
    vw_rle_free(rc);
    vw_rle_free(rb);
    vw_classified_free(cam);
    vw_classified_free(bak);
    tu_ctx_done(ctx);
}

/* The camera-mode lighting equivalent of the baked mode's defaults: the
 * one light of vw_shading fixed to the volume. */
static void baked_equivalent(vw_render_opts *o, const vw_shading *s)
{
    vw_render_opts_init(o);
    vw_lighting_coefficients(&o->lighting, s);
    o->lighting.nlights = 1;
    o->lighting.light[0] = (vw_light){ { s->light[0], s->light[1], s->light[2] },
                                       { 1, 1, 1 }, 1.0, 1 };
}

/* Two images of the sphere (128^2, radius 0.6 / sqrt(3) * 64 = 22 pixels)
 * differ by more than 2 levels only on its rim, where N.V changes sign:
 * there the two-sided rule flips the exact normal and its code apart. */
static void rim_only(const vw_image *a, const vw_image *b)
{
    for (int y = 0; y < a->height; y++)
        for (int x = 0; x < a->width * a->channels; x++) {
            int pa = ((const uint8_t *)a->data)[(size_t)y * a->stride + (size_t)x];
            int pb = ((const uint8_t *)b->data)[(size_t)y * b->stride + (size_t)x];
            if (abs(pa - pb) > 2)
                assert_true(hypot(x / a->channels - 63.5, y - 63.5) > 19);
        }
}

/* A light fixed to the volume reproduces the baked image within the
 * rounding of the shading byte and of the normal code at the reference
 * view (where the baked viewer is the view's), with both renderers, gray
 * and RGB, but on the silhouette (rim_only).  With coefficients whose sum stays <= 1: a baked color byte
 * clips c S at 1 per voxel, the camera mode only the pixel, so its
 * highlights are brighter where S > 1. */
static void test_volume_light_is_baked(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    for (int ch = 1; ch <= 3; ch += 2) {
        vw_classified *cam = sphere_cv(ctx, 48, ch, VW_LIGHTING_CAMERA, NULL);
        vw_classified *bak = sphere_cv(ctx, 48, ch, VW_LIGHTING_BAKED, NULL);
        vw_params p;
        sphere_params(&p, ch, VW_LIGHTING_BAKED);
        unclipped(&p.shading);
        vw_render_opts o, ob;
        baked_equivalent(&o, &p.shading);
        vw_render_opts_init(&ob);
        vw_view v = tu_view(128, 0, 0);
        vw_rle *rc = NULL, *rb = NULL;
        assert_int_equal(vw_rle_build(ctx, &rc, cam, 0.0), VW_OK);
        assert_int_equal(vw_rle_build(ctx, &rb, bak, 0.0), VW_OK);
        vw_image *a = sw_render(ctx, rc, ch, &v, &o), *b = sw_render(ctx, rb, ch, &v, &ob);
        vw_image_diff d;
        assert_int_equal(vw_image_compare(ctx, &d, a, b, 2), VW_OK);
        print_message("volume light vs baked (%d ch, shear-warp): %.1f dB, max %g, %zu pixels "
                      "> 2\n", ch, d.psnr, d.max_abs, d.differing);
        assert_true(d.psnr > 40);
        rim_only(a, b);
        vw_image_free(a);
        vw_image_free(b);
        a = rc_render(ctx, cam, &v, &o);
        b = rc_render(ctx, bak, &v, &ob);
        assert_int_equal(vw_image_compare(ctx, &d, a, b, 2), VW_OK);
        assert_true(d.psnr > 40);
        rim_only(a, b);
        vw_image_free(a);
        vw_image_free(b);
        vw_rle_free(rc);
        vw_rle_free(rb);
        vw_classified_free(cam);
        vw_classified_free(bak);
    }
    tu_ctx_done(ctx);
}

/* Two colored lights: red from the viewer's left, blue from the right,
 * on a white sphere; the left half comes out red, the right half blue,
 * in every view (they are fixed to the camera). */
static void test_colored_lights(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *cv = sphere_cv(ctx, 48, 3, VW_LIGHTING_CAMERA, NULL);
    vw_rle *rle = NULL;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.lighting.nlights = 2;
    o.lighting.ambient[0] = o.lighting.ambient[1] = o.lighting.ambient[2] = 0.1;
    o.lighting.light[0] = (vw_light){ { -1, 0, 0.3 }, { 1, 0, 0 }, 1.0, 0 };
    o.lighting.light[1] = (vw_light){ { 1, 0, 0.3 }, { 0, 0, 1 }, 1.0, 0 };
    for (int az = 0; az < 360; az += 90) {
        vw_view v = tu_view(64, az, 30);
        vw_image *img = sw_render(ctx, rle, 3, &v, &o);
        double s[2][3] = { { 0 } };
        for (int y = 0; y < 64; y++)
            for (int x = 0; x < 64; x++)
                for (int c = 0; c < 3; c++)
                    s[x >= 32][c] += ((uint8_t *)img->data)[(size_t)y * img->stride + 3 * x + c];
        assert_true(s[0][0] > 1.6 * s[0][2]); /* left: red */
        assert_true(s[1][2] > 1.6 * s[1][0]); /* right: blue */
        assert_true(fabs(s[0][0] - s[1][2]) < 0.03 * s[0][0]); /* mirror images */
        assert_true(s[0][1] < 0.5 * s[0][0] && s[1][1] < 0.5 * s[1][2]); /* no green light */
        vw_image_free(img);
    }
    vw_rle_free(rle);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* Equation 2's factor for direction n (unit), by the closed form in
 * double: two-sided toward v, lights l[k] (unit), half vectors h[k]. */
static double eq2_factor(const vw_lighting *lg, const double n0[3], const double v[3],
                         double l[][3], double h[][3], int c)
{
    double n[3] = { n0[0], n0[1], n0[2] }, T = 0;
    if (lg->two_sided && n[0] * v[0] + n[1] * v[1] + n[2] * v[2] < 0)
        for (int a = 0; a < 3; a++)
            n[a] = -n[a];
    for (int k = 0; k < lg->nlights; k++) {
        double nl = n[0] * l[k][0] + n[1] * l[k][1] + n[2] * l[k][2];
        double nh = n[0] * h[k][0] + n[1] * h[k][1] + n[2] * h[k][2];
        if (nl <= 0)
            continue;
        const vw_light *li = &lg->light[k];
        T += li->color[c] * li->intensity *
             (lg->diffuse[c] * nl + (nh > 0 ? lg->specular[c] * pow(nh, lg->shininess) : 0));
    }
    return lg->ambient[c] + T / lg->depth_cue[0];
}

/* The per-view table against the closed form for every code: RGB under
 * white lights keeps one factor per code (a quarter of the table), under a
 * colored light one per channel; the vector kernels (AVX2 where the CPU
 * has it, and the SSE2 baseline) build the same bits. */
static void test_table_entries(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw__lit_cache *cache = calloc(1, sizeof *cache);
    float *tab[2] = { malloc(4 * VW__NCODES * sizeof(float)),
                      malloc(4 * VW__NCODES * sizeof(float)) };
    assert_non_null(cache);
    assert_non_null(tab[0]);
    assert_non_null(tab[1]);
    const double M[3][4] = { { 1, 0, 0, 0 }, { 0, 1, 0, 0 }, { 0, 0, 1, 0 } };
    const size_t dim[3] = { 8, 8, 8 };
    const double sp[3] = { 1, 1, 1 };
    for (int colored = 0; colored < 2; colored++) {
        vw_lighting lg;
        vw_lighting_init(&lg);
        lg.nlights = 2;
        lg.light[0] = (vw_light){ { -1, 1, 2 }, { 1, 1, 1 }, 0.8, 0 };
        lg.light[1] = (vw_light){ { 2, -0.5, 1 }, { 1, colored ? 0.5 : 1, 1 }, 0.5, 0 };
        vw__lit L[2];
        const char *simd[2] = { "sse2", "avx2" };
        for (int s = 0; s < 2; s++) {
            setenv("VOXWARP_SIMD", simd[s], 1);
            assert_int_equal(vw__lit_build(ctx, &L[s], tab[s], cache, &lg, M, dim, sp, 3, 1),
                             VW_OK);
        }
        unsetenv("VOXWARP_SIMD");
        assert_int_equal(L[0].stride, colored ? 4 : 1);
        assert_int_equal(L[0].chstep, colored ? 1 : 0);
        assert_memory_equal(tab[0], tab[1], (size_t)L[0].stride * VW__NCODES * sizeof(float));
        /* the directions in the eye frame of M (image y down) */
        double v[3] = { 0, 0, 1 }, l[2][3], h[2][3];
        for (int k = 0; k < 2; k++) {
            const double *d = lg.light[k].dir;
            double n = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), m = 0;
            for (int a = 0; a < 3; a++)
                l[k][a] = (a == 1 ? -d[a] : d[a]) / n;
            for (int a = 0; a < 3; a++)
                m += (l[k][a] + v[a]) * (l[k][a] + v[a]);
            for (int a = 0; a < 3; a++)
                h[k][a] = (l[k][a] + v[a]) / sqrt(m);
        }
        double worst = 0;
        for (unsigned q = 1; q < VW__NCODES; q++) {
            double n[3];
            vw_normal_decode((uint16_t)q, n);
            for (int c = 0; c < 3; c++) {
                double want = eq2_factor(&lg, n, v, l, h, c);
                double got = tab[0][(size_t)q * (size_t)L[0].stride + (size_t)(c * L[0].chstep)];
                worst = fmax(worst, fabs(got - want));
            }
        }
        /* the (N.H)^n table's step, 1 / 8192 in N.H, at n = shininess */
        assert_true(worst < 2e-3);
    }
    free(tab[0]);
    free(tab[1]);
    free(cache);
    tu_ctx_done(ctx);
}

/* Depth cueing along each view: under a headlight, the cued / uncued
 * brightness of the sphere falls from its center (nearest) to its rim on
 * both sides, whichever way it has turned (baked, the depth would be the
 * reference view's). */
static void test_depth_cue_per_view(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *cv = sphere_cv(ctx, 48, 1, VW_LIGHTING_CAMERA, NULL);
    vw_rle *rle = NULL;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    vw_render_opts o0, o1;
    vw_render_opts_init(&o0);
    assert_int_equal(vw_lighting_preset(ctx, &o0.lighting, "headlight"), VW_OK);
    o0.lighting.ambient[0] = o0.lighting.ambient[1] = o0.lighting.ambient[2] = 0;
    o1 = o0;
    o1.lighting.depth_cue[1] = 6;
    for (int az = 0; az < 360; az += 45) {
        vw_view v = tu_view(128, az, 10);
        for (int r = 0; r < 2; r++) {
            vw_image *a = r ? rc_render(ctx, cv, &v, &o0) : sw_render(ctx, rle, 1, &v, &o0);
            vw_image *b = r ? rc_render(ctx, cv, &v, &o1) : sw_render(ctx, rle, 1, &v, &o1);
            const uint8_t *pa = a->data, *pb = b->data;
            /* row 64: the center, and 16 pixels to either side (the sphere's
             * radius is 0.6 / sqrt(3) * 64 = 22 pixels) */
            double rat[3];
            int xs[3] = { 64 - 16, 64, 64 + 16 };
            for (int t = 0; t < 3; t++) {
                size_t at = 64 * a->stride + (size_t)xs[t];
                assert_true(pa[at] > 20);
                rat[t] = (double)pb[at] / pa[at];
            }
            assert_true(rat[1] > rat[0] + 0.01 && rat[1] > rat[2] + 0.01);
            vw_image_free(a);
            vw_image_free(b);
        }
    }
    vw_rle_free(rle);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* Both renderers agree in the camera mode as they do baked: median >= 35
 * dB, worst >= 30 dB over many oblique views, gray and RGB, with the
 * three-point lights and with a depth cue. */
static void test_renderers_agree(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    for (int ch = 1; ch <= 3; ch += 2) {
        vw_classified *cv = sphere_cv(ctx, 40, ch, VW_LIGHTING_CAMERA, NULL);
        vw_rle *rle = NULL;
        assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
        vw_render_opts o;
        vw_render_opts_init(&o);
        assert_int_equal(vw_lighting_preset(ctx, &o.lighting, "three-point"), VW_OK);
        o.lighting.light[1].color[0] = 0.5; /* a tinted fill */
        double p[24];
        int np = 0;
        for (int t = 0; t < 12; t++) {
            vw_view v = tu_view(80, 17 + 31 * t, -50 + 9 * t);
            v.roll = 7 * t;
            o.lighting.depth_cue[1] = t % 2 ? 1.5 : 0;
            vw_image *a = sw_render(ctx, rle, ch, &v, &o), *b = rc_render(ctx, cv, &v, &o);
            p[np++] = psnr(ctx, a, b);
            vw_image_free(a);
            vw_image_free(b);
        }
        qsort(p, (size_t)np, sizeof *p, cmp_double);
        print_message("camera mode, shear-warp vs ray caster (%d ch): median %.1f, worst %.1f "
                      "dB\n", ch, p[np / 2], p[0]);
        assert_true(p[np / 2] >= 35 && p[0] >= 30);
        vw_rle_free(rle);
        vw_classified_free(cv);
    }
    tu_ctx_done(ctx);
}

/* The same image for any thread count, both renderers. */
static void test_threads_identical(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *cv = sphere_cv(ctx, 40, 3, VW_LIGHTING_CAMERA, NULL);
    vw_rle *rle = NULL;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    vw_render_opts o;
    vw_render_opts_init(&o);
    o.lighting.depth_cue[1] = 1;
    vw_view v = tu_view(72, 33, 21);
    vw_image *ref[2] = { NULL, NULL };
    for (int t = 1; t <= 4; t++) {
        o.threads = t;
        vw_image *img[2] = { sw_render(ctx, rle, 3, &v, &o), rc_render(ctx, cv, &v, &o) };
        for (int r = 0; r < 2; r++) {
            if (!ref[r]) {
                ref[r] = img[r];
                continue;
            }
            assert_memory_equal(ref[r]->data, img[r]->data, 72 * 72 * 3);
            vw_image_free(img[r]);
        }
    }
    vw_image_free(ref[0]);
    vw_image_free(ref[1]);
    vw_rle_free(rle);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

/* Quantized normals against exact ones: each pixel of a sphere filling a
 * 512^2 image shaded by equation 2 (the default light and coefficients)
 * with its exact surface normal and with the direction of that normal's
 * code; >= 40 dB over the object (the figure in README).  The shading per
 * pixel isolates the code's error from the sampling of the volume. */
static void test_quantized_normals_psnr(void **state)
{
    (void)state;
    enum { S = 512 };
    vw_shading s;
    vw_shading_init(&s);
    double l[3] = { -1, 1, 2 }, ln = sqrt(6.0);
    for (int a = 0; a < 3; a++)
        s.light[a] = l[a] / ln;
    s.viewer[0] = s.viewer[1] = 0;
    s.viewer[2] = 1;
    double se = 0;
    size_t n = 0;
    for (int y = 0; y < S; y++)
        for (int x = 0; x < S; x++) {
            double u = (x + 0.5) / S * 2 - 1, v = 1 - (y + 0.5) / S * 2, r2 = u * u + v * v;
            if (r2 >= 1)
                continue;
            double nrm[3] = { u, v, sqrt(1 - r2) }, q[3], S1[3], S2[3];
            vw_normal_decode(vw_normal_encode(nrm), q);
            vw_shade(&s, nrm, 0, S1);
            vw_shade(&s, q, 0, S2);
            double e = 255 * (S1[0] - S2[0]) / (0.15 + 0.7 + 0.3);
            se += e * e;
            n++;
        }
    double p = 10 * log10(255.0 * 255.0 / (se / (S * S)));
    double pobj = 10 * log10(255.0 * 255.0 / (se / (double)n));
    print_message("quantized vs exact normals, sphere at 512^2: %.1f dB (%.1f dB over the "
                  "object)\n", p, pobj);
    assert_true(pobj >= 40);
}

/* The camera mode's cache: version 2 with the normal plane, read back
 * equal; a baked cache stays version 1. */
static void test_cache_round_trip(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *cv = sphere_cv(ctx, 24, 3, VW_LIGHTING_CAMERA, NULL), *back = NULL;
    const char *path = tu_tmp("camera.vwc");
    assert_int_equal(vw_cache_write(ctx, path, cv, "lighting=camera"), VW_OK);
    size_t len;
    unsigned char *raw = tu_slurp(path, &len);
    assert_int_equal(raw[8], 2);
    free(raw);
    char text[64];
    assert_int_equal(vw_cache_read(ctx, &back, path, text, sizeof text), VW_OK);
    assert_string_equal(text, "lighting=camera");
    assert_non_null(back->normal);
    assert_memory_equal(back->data, cv->data, 24 * 24 * 24 * 4);
    assert_memory_equal(back->normal, cv->normal, 24 * 24 * 24 * 2);
    vw_classified_free(back);
    /* a damaged normal plane is a checksum error, a short one a size error */
    raw = tu_slurp(path, &len);
    raw[len - 10] ^= 1;
    tu_write(path, raw, len);
    assert_int_equal(vw_cache_read(ctx, &back, path, NULL, 0), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "checksum"));
    tu_write(path, raw, len - 2);
    assert_int_equal(vw_cache_read(ctx, &back, path, NULL, 0), VW_ERR_FORMAT);
    free(raw);
    vw_classified *baked = NULL;
    assert_int_equal(vw_classified_new(ctx, &baked, cv->dim, cv->spacing, 3), VW_OK);
    assert_int_equal(vw_cache_write(ctx, path, baked, NULL), VW_OK);
    raw = tu_slurp(path, &len);
    assert_int_equal(raw[8], 1);
    free(raw);
    vw_classified_free(baked);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

static void test_lighting_checks(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_lighting l;
    vw_lighting_init(&l);
    assert_int_equal(vw_lighting_check(ctx, &l), VW_OK);
    assert_int_equal(vw_lighting_preset(ctx, &l, "three-point"), VW_OK);
    assert_int_equal(l.nlights, 3);
    assert_int_equal(vw_lighting_preset(ctx, &l, "studio"), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "three-point"));
    l.nlights = 5;
    assert_int_equal(vw_lighting_check(ctx, &l), VW_ERR_ARG);
    l.nlights = 1;
    l.light[0].dir[0] = l.light[0].dir[1] = l.light[0].dir[2] = 0;
    assert_int_equal(vw_lighting_check(ctx, &l), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "light 1"));
    vw_params p;
    vw_params_init(&p);
    p.lighting = 7;
    vw_volume *vol = NULL;
    vw_classified *cv = NULL;
    assert_int_equal(vw_phantom(ctx, &vol, "sphere", 8), VW_OK);
    assert_int_equal(vw_classify_volume(ctx, &cv, vol, &p), VW_ERR_ARG);
    vw_volume_free(vol);
    tu_ctx_done(ctx);
}

/* ---- merged volumes in the camera mode ---- */

/* unclipped, or without its specular term: a merged volume interpolates
 * the camera mode's normals, the baked mode's shaded colors, which
 * flattens the highlight's peak (Phong against Gouraud shading); the
 * diffuse term of a smooth surface interpolates alike either way. */
static void merged_shading(vw_shading *s, int specular)
{
    unclipped(s);
    if (!specular)
        for (int c = 0; c < 3; c++) {
            s->diffuse[c] += s->specular[c];
            s->specular[c] = 0;
        }
}

/* The sphere of sphere_cv (48^3, spacing 1) placed on a grid half a voxel
 * off its own, so that every voxel is interpolated from eight: what an
 * --overlay goes through. */
static vw_classified *resampled_sphere(vw_ctx *ctx, int lighting, int specular)
{
    vw_volume *vol = NULL;
    vw_classified *src = NULL, *out = NULL;
    vw_params p;
    assert_int_equal(vw_phantom(ctx, &vol, "sphere", 48), VW_OK);
    sphere_params(&p, 1, lighting);
    merged_shading(&p.shading, specular);
    assert_int_equal(vw_classify_volume(ctx, &src, vol, &p), VW_OK);
    vw_volume_free(vol);
    const double org[3] = { 0, 0, 0 };
    vw_grid g = { { 47, 47, 47 }, { 0.5, 0.5, 0.5 }, { 1, 1, 1 } };
    assert_int_equal(vw_classified_resample(ctx, &out, src, org, &g), VW_OK);
    assert_true(!out->normal == !src->normal);
    vw_classified_free(src);
    return out;
}

/* A white atom of radius 0.6 x 23.5 at the center of a 47^3 grid
 * (sphere_cv's sphere, scan converted), classified as merge_opts.c does,
 * merged into an empty volume of the same mode. */
static vw_classified *atom_sphere(vw_ctx *ctx, int lighting, int specular)
{
    static const char pdb[] =
        "ATOM      1  H   HOH A   1      23.000  23.000  23.000  1.00  0.00           H\n";
    vw_molecule *mol = NULL;
    assert_int_equal(vw_molecule_parse(ctx, &mol, "atom.pdb", pdb, sizeof pdb - 1), VW_OK);
    vw_grid g = { { 47, 47, 47 }, { 0, 0, 0 }, { 1, 1, 1 } };
    vw_ballstick bs = { 0.6 * 23.5, 0 };
    vw_geometry geo;
    assert_int_equal(vw_scan_molecule(ctx, &geo, &g, mol, &bs), VW_OK);
    vw_molecule_free(mol);
    vw_params q;
    sphere_params(&q, 3, lighting);
    merged_shading(&q.shading, specular);
    q.transfer.iso[0].r = 1.0;
    vw_classified *gc = NULL, *cv = NULL;
    assert_int_equal(vw_geometry_classify(ctx, &gc, &geo, &q), VW_OK);
    vw_geometry_free(ctx, &geo);
    assert_true(!gc->normal == (lighting == VW_LIGHTING_BAKED));
    assert_int_equal(vw_classified_new(ctx, &cv, g.dim, g.spacing, 1), VW_OK);
    if (lighting == VW_LIGHTING_CAMERA)
        assert_int_equal(vw_classified_add_normals(cv), VW_OK);
    assert_int_equal(vw_classified_merge(ctx, &cv, gc), VW_OK);
    vw_classified_free(gc);
    return cv;
}

/* Resampled normals: the same grid keeps every code, normals averaged
 * between two voxels point between them, a transparent corner adds
 * nothing. */
static void test_resample_normals(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *src = sphere_cv(ctx, 24, 1, VW_LIGHTING_CAMERA, NULL), *out = NULL;
    const double org[3] = { 0, 0, 0 };
    vw_grid same = { { 24, 24, 24 }, { 0, 0, 0 }, { 1, 1, 1 } };
    assert_int_equal(vw_classified_resample(ctx, &out, src, org, &same), VW_OK);
    assert_memory_equal(out->data, src->data, 24 * 24 * 24 * 2);
    assert_memory_equal(out->normal, src->normal, 24 * 24 * 24 * sizeof *src->normal);
    vw_classified_free(out);
    vw_classified_free(src);
    const size_t dim[3] = { 4, 1, 1 };
    const double sp[3] = { 1, 1, 1 };
    assert_int_equal(vw_classified_new(ctx, &src, dim, sp, 1), VW_OK);
    assert_int_equal(vw_classified_add_normals(src), VW_OK);
    const double x[3] = { 1, 0, 0 }, y[3] = { 0, 1, 0 }, mx[3] = { -1, 0, 0 };
    const uint8_t vox[] = { 200, 255, 200, 255, 200, 0, 200, 255 };
    memcpy(src->data, vox, sizeof vox);
    src->normal[0] = vw_normal_encode(x);
    src->normal[1] = vw_normal_encode(y);
    src->normal[2] = vw_normal_encode(y); /* transparent: not used */
    src->normal[3] = vw_normal_encode(mx);
    /* at 0.5, 1.5 and 2.5 (x axis, spacing 1) */
    vw_grid mid = { { 3, 1, 1 }, { 0.5, 0, 0 }, { 1, 1, 1 } };
    assert_int_equal(vw_classified_resample(ctx, &out, src, org, &mid), VW_OK);
    double n[3], xy[3] = { M_SQRT1_2, M_SQRT1_2, 0 };
    vw_normal_decode(out->normal[0], n);
    assert_true(angle_deg(n, xy) < 1);
    vw_normal_decode(out->normal[1], n); /* only voxel 1 is opaque */
    assert_true(angle_deg(n, y) < 1);
    assert_int_equal(out->normal[2], vw_normal_encode(mx));
    vw_classified_free(out);
    vw_classified_free(src);
    tu_ctx_done(ctx);
}

/* As rim_only, with a tolerance: interpolating unit normals (and shading
 * them) and interpolating shaded bytes differ by a few levels on a curved
 * surface, even without a highlight. */
static void inside_rim_within(const vw_image *a, const vw_image *b, int tol)
{
    int worst = 0;
    for (int y = 0; y < a->height; y++)
        for (int x = 0; x < a->width * a->channels; x++) {
            int pa = ((const uint8_t *)a->data)[(size_t)y * a->stride + (size_t)x];
            int pb = ((const uint8_t *)b->data)[(size_t)y * b->stride + (size_t)x];
            if (hypot(x / a->channels - 63.5, y - 63.5) <= 19 && abs(pa - pb) > worst)
                worst = abs(pa - pb);
        }
    print_message("  inside the rim: at most %d levels apart\n", worst);
    assert_true(worst <= tol);
}

/* Brightness variation over a turn (12 views, elevation 20) of cv. */
static double turn_variation(vw_ctx *ctx, const vw_classified *cv)
{
    vw_rle *rle = NULL;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    vw_render_opts o;
    vw_render_opts_init(&o);
    double lo = 1e9, hi = 0;
    for (int az = 0; az < 360; az += 30) {
        vw_view v = tu_view(96, az, 20);
        vw_image *a = sw_render(ctx, rle, cv->channels, &v, &o);
        double m = mean_of(a, 0);
        lo = fmin(lo, m);
        hi = fmax(hi, m);
        vw_image_free(a);
    }
    vw_rle_free(rle);
    return (hi - lo) / hi;
}

/* Merged volumes (a resampled overlay, a scan-converted atom) in the
 * camera mode keep their normals: the lit side follows the camera over a
 * turn (as test_turntable_brightness), and a light fixed to the volume
 * reproduces the baked merge (as test_volume_light_is_baked: 40 dB; inside
 * the rim within a few levels, without the specular term, see
 * merged_shading and inside_rim_within). */
static void test_merged_camera(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    for (int t = 0; t < 4; t++) {
        int atom = t & 1, spec = !(t & 2);
        const char *what = atom ? "atom" : "resampled";
        vw_classified *cam = atom ? atom_sphere(ctx, VW_LIGHTING_CAMERA, spec)
                                  : resampled_sphere(ctx, VW_LIGHTING_CAMERA, spec);
        vw_classified *bak = atom ? atom_sphere(ctx, VW_LIGHTING_BAKED, spec)
                                  : resampled_sphere(ctx, VW_LIGHTING_BAKED, spec);
        assert_non_null(cam->normal);
        assert_null(bak->normal);
        if (spec) {
            double vc = turn_variation(ctx, cam), vb = turn_variation(ctx, bak);
            print_message("%s: turntable variation camera %.3f, baked %.3f\n", what, vc, vb);
            assert_true(vc < 0.10);
            assert_true(vb > 2 * vc && vb > 0.10);
        }
        vw_params p;
        sphere_params(&p, cam->channels, VW_LIGHTING_BAKED);
        merged_shading(&p.shading, spec);
        vw_render_opts o, ob;
        baked_equivalent(&o, &p.shading);
        vw_render_opts_init(&ob);
        vw_view v = tu_view(128, 0, 0);
        vw_rle *rc = NULL, *rb = NULL;
        assert_int_equal(vw_rle_build(ctx, &rc, cam, 0.0), VW_OK);
        assert_int_equal(vw_rle_build(ctx, &rb, bak, 0.0), VW_OK);
        vw_image *a = sw_render(ctx, rc, cam->channels, &v, &o);
        vw_image *b = sw_render(ctx, rb, bak->channels, &v, &ob);
        vw_image_diff d;
        assert_int_equal(vw_image_compare(ctx, &d, a, b, 2), VW_OK);
        print_message("%s%s: volume light vs baked: %.1f dB, max %g, %zu pixels > 2\n", what,
                      spec ? "" : " (diffuse)", d.psnr, d.max_abs, d.differing);
        assert_true(d.psnr > 40);
        if (!spec)
            inside_rim_within(a, b, 6);
        vw_image_free(a);
        vw_image_free(b);
        vw_rle_free(rc);
        vw_rle_free(rb);
        vw_classified_free(cam);
        vw_classified_free(bak);
    }
    tu_ctx_done(ctx);
}

/* The two-stage path in the camera mode: vw_prep + vw_shaded_new_lighting
 * + vw_shaded_classify give the bytes and normal codes of the one-stage
 * vw_classify_volume, gray and RGB, with an opacity blur too; a baked
 * volume given to be overwritten gets the normal plane, and a second
 * transfer function reclassifies in place as the one-stage path does. */
static void test_two_stage_camera(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *vol = NULL, *f1 = NULL;
    assert_int_equal(vw_phantom(ctx, &vol, "shells", 32), VW_OK);
    for (int t = 0; t < 4; t++) {
        int ch = t & 1 ? 3 : 1;
        vw_params p;
        sphere_params(&p, ch, VW_LIGHTING_CAMERA);
        unclipped(&p.shading);
        p.transfer.iso[0].color[1] = 0.5; /* a material color to keep */
        p.blur_opacity = t & 2 ? 0.8 : 0;
        vw_classified *one = NULL, *two = NULL;
        assert_int_equal(vw_classify_volume(ctx, &one, vol, &p), VW_OK);
        vw_prep_info info;
        vw_shaded *sh = NULL;
        assert_int_equal(vw_prep(ctx, &f1, &info, vol, &p.prep), VW_OK);
        assert_int_equal(vw_shaded_new_lighting(ctx, &sh, f1, &info, &p.shading, ch,
                                                VW_LIGHTING_CAMERA), VW_OK);
        if (t == 1) { /* overwrite a baked volume of the same shape */
            vw_params b = p;
            b.lighting = VW_LIGHTING_BAKED;
            assert_int_equal(vw_classify_volume(ctx, &two, vol, &b), VW_OK);
            assert_null(two->normal);
        }
        assert_int_equal(vw_shaded_classify(ctx, &two, sh, &p.transfer, p.blur_opacity),
                         VW_OK);
        size_t n = 32 * 32 * 32;
        assert_non_null(one->normal);
        assert_non_null(two->normal);
        assert_memory_equal(two->data, one->data, n * (size_t)(ch + 1));
        assert_memory_equal(two->normal, one->normal, n * sizeof *one->normal);
        size_t visible = 0;
        for (size_t i = 0; i < n; i++)
            visible += one->data[i * (size_t)(ch + 1) + (size_t)ch] != 0;
        assert_true(visible > 1000);
        /* another transfer function, in place */
        p.transfer.iso[0].value = 0.3;
        vw_classified *one2 = NULL;
        assert_int_equal(vw_classify_volume(ctx, &one2, vol, &p), VW_OK);
        uint8_t *data = two->data;
        assert_int_equal(vw_shaded_classify(ctx, &two, sh, &p.transfer, p.blur_opacity),
                         VW_OK);
        assert_ptr_equal(two->data, data);
        assert_memory_equal(two->data, one2->data, n * (size_t)(ch + 1));
        assert_memory_equal(two->normal, one2->normal, n * sizeof *one->normal);
        vw_classified_free(one);
        vw_classified_free(one2);
        vw_classified_free(two);
        vw_shaded_free(sh);
        vw_volume_free(f1);
        f1 = NULL;
    }
    vw_shaded *sh = NULL;
    vw_params p;
    sphere_params(&p, 1, VW_LIGHTING_CAMERA);
    vw_prep_info info;
    assert_int_equal(vw_prep(ctx, &f1, &info, vol, &p.prep), VW_OK);
    assert_int_equal(vw_shaded_new_lighting(ctx, &sh, f1, &info, &p.shading, 1, 7), VW_ERR_ARG);
    assert_null(sh);
    vw_volume_free(f1);
    vw_volume_free(vol);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_normal_code_error),
        cmocka_unit_test(test_precompute_camera),
        cmocka_unit_test(test_precompute_camera_blur),
        cmocka_unit_test(test_reclassify_drops_normals),
        cmocka_unit_test(test_turntable_brightness),
        cmocka_unit_test(test_volume_light_is_baked),
        cmocka_unit_test(test_colored_lights),
        cmocka_unit_test(test_table_entries),
        cmocka_unit_test(test_depth_cue_per_view),
        cmocka_unit_test(test_renderers_agree),
        cmocka_unit_test(test_threads_identical),
        cmocka_unit_test(test_quantized_normals_psnr),
        cmocka_unit_test(test_cache_round_trip),
        cmocka_unit_test(test_lighting_checks),
        cmocka_unit_test(test_resample_normals),
        cmocka_unit_test(test_merged_camera),
        cmocka_unit_test(test_two_stage_camera),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
