/* test_project.c - the projection modes (MIP, MinIP, average) in both
 * renderers: analytic cases, the shear-warp projector against the ray
 * caster at many oblique views, a CT-like phantom and a real density map,
 * and antialiasing by rendering larger and reducing. */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

static const vw_project_mode MODES[3] = { VW_PROJECT_MIP, VW_PROJECT_MINIP,
                                          VW_PROJECT_AVERAGE };

typedef struct planes {
    float *value, *cov;
    int n;
} planes;

static planes planes_new(int n)
{
    planes p = { calloc((size_t)n * n, sizeof(float)), calloc((size_t)n * n, sizeof(float)), n };
    assert_non_null(p.value);
    assert_non_null(p.cov);
    return p;
}

static void planes_free(planes *p)
{
    free(p->value);
    free(p->cov);
}

static planes shear(vw_ctx *ctx, const vw_volume *f1, vw_project_mode mode, const vw_view *v)
{
    vw_projector *pr = NULL;
    planes p = planes_new(v->width);
    if (vw_projector_new(ctx, &pr, f1, mode) != VW_OK)
        fail_msg("vw_projector_new: %s", vw_ctx_error(ctx));
    if (vw_projector_render(pr, p.value, p.cov, v, 0) != VW_OK)
        fail_msg("vw_projector_render: %s", vw_ctx_error(ctx));
    vw_projector_free(pr);
    return p;
}

static planes ray(vw_ctx *ctx, const vw_volume *f1, vw_project_mode mode, const vw_view *v)
{
    planes p = planes_new(v->width);
    if (vw_project_raycast(ctx, p.value, p.cov, f1, mode, v, 1.0, 1, 0) != VW_OK)
        fail_msg("vw_project_raycast: %s", vw_ctx_error(ctx));
    return p;
}

/* PSNR (peak 1) of two value planes over the pixels both cover fully:
 * at the box's silhouette the shear-warp coverage is the warp's bilinear
 * one and the ray caster's 0 or 1 per ray, an edge difference of the
 * box, not of the projection. */
static double psnr(const planes *a, const planes *b)
{
    double s = 0;
    size_t n = 0;
    for (int i = 0; i < a->n * a->n; i++)
        if (a->cov[i] == 1.0f && b->cov[i] == 1.0f) {
            double d = (double)a->value[i] - b->value[i];
            s += d * d;
            n++;
        }
    assert_true(n > (size_t)a->n);
    return s > 0 ? 20 * log10(1 / sqrt(s / (double)n)) : INFINITY;
}

static vw_volume *phantom(vw_ctx *ctx, const char *kind, size_t n)
{
    vw_volume *v = NULL;
    assert_int_equal(vw_phantom(ctx, &v, kind, n), VW_OK);
    return v;
}

/* The MIP of a sphere of constant value is a disc of that value, 0 around
 * it, in both renderers and from any direction. */
static void test_mip_sphere_disc(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t n = 41;
    vw_volume *f = phantom(ctx, "sphere", n);
    const double dirs[3][2] = { { 0, 0 }, { 37, 21 }, { 200, -65 } };
    for (int d = 0; d < 3; d++) {
        vw_view v = tu_view(96, dirs[d][0], dirs[d][1]);
        double R = 0.6 * (n - 1) / 2.0 * vw_view_scale(&v, f->dim, f->spacing);
        for (int r = 0; r < 2; r++) {
            planes p = r ? ray(ctx, f, VW_PROJECT_MIP, &v) : shear(ctx, f, VW_PROJECT_MIP, &v);
            int inside = 0, outside = 0;
            for (int y = 0; y < 96; y++)
                for (int x = 0; x < 96; x++) {
                    double dist = hypot(x + 0.5 - 48, y + 0.5 - 48);
                    float val = p.value[y * 96 + x];
                    if (dist < R - 3.5) {
                        inside++;
                        if (fabsf(val - 1.0f) > 1e-3f)
                            fail_msg("%s, view %d: MIP %g at %d,%d inside the disc",
                                     r ? "ray" : "shear", d, val, x, y);
                    } else if (dist > R + 3.5 && p.cov[y * 96 + x] > 0) {
                        outside++;
                        if (val > 1e-3f)
                            fail_msg("%s, view %d: MIP %g at %d,%d outside the disc",
                                     r ? "ray" : "shear", d, val, x, y);
                    }
                }
            assert_true(inside > 300);
            assert_true(outside > 100);
            planes_free(&p);
        }
    }
    vw_volume_free(f);
    tu_ctx_done(ctx);
}

/* The slab (1 where |x| < 0.5 of the half-width, perpendicular to x):
 * seen along y, the MinIP is 1 inside the slab's columns and 0 outside;
 * seen along x, the average is the slab's thickness over the number of
 * samples on the ray, (n - 1) / 2 voxels (the edge voxels at 1/2 count
 * half) over n, and the MIP 1. */
static void test_slab_closed_forms(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t n = 41;
    vw_volume *f = phantom(ctx, "slab", n);
    vw_view front = tu_view(80, 0, 0), side = tu_view(80, 90, 0);
    double sc = vw_view_scale(&front, f->dim, f->spacing), half = 0.5 * (n - 1) / 2.0 * sc;
    double box = (n - 1) / 2.0 * sc;
    const float avg = (float)((n - 1) / 2.0 / n);
    for (int r = 0; r < 2; r++) {
        planes mn = r ? ray(ctx, f, VW_PROJECT_MINIP, &front)
                      : shear(ctx, f, VW_PROJECT_MINIP, &front);
        planes av = r ? ray(ctx, f, VW_PROJECT_AVERAGE, &side)
                      : shear(ctx, f, VW_PROJECT_AVERAGE, &side);
        planes mx = r ? ray(ctx, f, VW_PROJECT_MIP, &side) : shear(ctx, f, VW_PROJECT_MIP, &side);
        int checked = 0;
        for (int y = 0; y < 80; y++)
            for (int x = 0; x < 80; x++) {
                double dx = fabs(x + 0.5 - 40), dy = fabs(y + 0.5 - 40);
                if (dx > box - 2 || dy > box - 2)
                    continue; /* the box's silhouette */
                int i = y * 80 + x;
                float want = dx < half - 2 ? 1.0f : dx > half + 2 ? 0.0f : -1.0f;
                if (want >= 0 && fabsf(mn.value[i] - want) > 1e-3f)
                    fail_msg("%s: MinIP %g at %d,%d, expected %g", r ? "ray" : "shear",
                             mn.value[i], x, y, want);
                if (fabsf(av.value[i] - avg) > 2e-3f)
                    fail_msg("%s: average %g at %d,%d, expected %g", r ? "ray" : "shear",
                             av.value[i], x, y, avg);
                if (fabsf(mx.value[i] - 1.0f) > 1e-3f)
                    fail_msg("%s: MIP %g at %d,%d, expected 1", r ? "ray" : "shear",
                             mx.value[i], x, y);
                assert_true(mn.cov[i] == 1.0f && av.cov[i] == 1.0f);
                checked++;
            }
        assert_true(checked > 1000);
        planes_free(&mn);
        planes_free(&av);
        planes_free(&mx);
    }
    vw_volume_free(f);
    tu_ctx_done(ctx);
}

/* For each mode, the worst PSNR of shear-warp against the ray caster over
 * the n views `dirs` (azimuth, elevation) must reach want[mode]. */
static void check_modes(vw_ctx *ctx, const vw_volume *f, const double (*dirs)[2], int n,
                        const double want[3], const char *what)
{
    for (int m = 0; m < 3; m++) {
        double worst = INFINITY;
        for (int d = 0; d < n; d++) {
            vw_view v = tu_view(96, dirs[d][0], dirs[d][1]);
            planes a = shear(ctx, f, MODES[m], &v), b = ray(ctx, f, MODES[m], &v);
            double q = psnr(&a, &b);
            worst = q < worst ? q : worst;
            planes_free(&a);
            planes_free(&b);
        }
        print_message("%s%s: shear-warp vs ray caster, worst of %d views %.1f dB\n",
                      vw_project_mode_name(MODES[m]), what, n, worst);
        if (!(worst >= want[m]))
            fail_msg("%s%s: %.1f dB < %.0f dB", vw_project_mode_name(MODES[m]), what, worst,
                     want[m]);
    }
}

/* Shear-warp against the ray caster, each mode, many oblique views of the
 * Marschner-Lobb signal (smooth but full of detail). */
static void test_shear_vs_ray(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *f = phantom(ctx, "ml", 40);
    const double dirs[6][2] = { { 10, 5 },   { 33, 28 }, { 71, -40 },
                                { 135, 12 }, { 222, 60 }, { 300, -17 } };
    const double want[3] = { 27, 27, 38 }; /* dB, measured 28.6, 28.6, 39.6 */
    check_modes(ctx, f, dirs, 6, want, "");
    vw_volume_free(f);
    tu_ctx_done(ctx);
}

/* A CT-like phantom: a body of soft tissue (0.3), a bone (1.0) and a
 * contrast-filled vessel (0.8), both along z.  Seen from the front, the
 * MIP is the bone where the bone is, the vessel where only the vessel
 * is, soft tissue elsewhere in the body. */
static void test_mip_ct_phantom(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    size_t dim[3] = { 48, 48, 40 };
    vw_volume *f = NULL;
    assert_int_equal(vw_volume_new(ctx, &f, dim, VW_F32), VW_OK);
    float *d = f->data;
    for (size_t k = 0; k < dim[2]; k++)
        for (size_t j = 0; j < dim[1]; j++)
            for (size_t i = 0; i < dim[0]; i++) {
                double x = (double)i - 23.5, y = (double)j - 23.5, v = 0;
                if (x * x / 400 + y * y / 256 <= 1)
                    v = 0.3;
                if (hypot(x + 8, y) <= 3)
                    v = 1.0;
                if (hypot(x - 10, y - 4) <= 1.2)
                    v = 0.8;
                d[(k * dim[1] + j) * dim[0] + i] = (float)v;
            }
    vw_view v = tu_view(128, 0, 0);
    double M[3][4];
    assert_int_equal(vw_view_matrix(ctx, M, &v, f->dim, f->spacing), VW_OK);
    for (int r = 0; r < 2; r++) {
        planes p = r ? ray(ctx, f, VW_PROJECT_MIP, &v) : shear(ctx, f, VW_PROJECT_MIP, &v);
        const double cols[3][2] = { { 23.5 - 8, 1.0 }, { 23.5 + 10, 0.8 }, { 23.5 + 3, 0.3 } };
        for (int c = 0; c < 3; c++) {
            /* image column of voxel x at the middle row */
            double px = M[0][0] * cols[c][0] + M[0][1] * 23.5 + M[0][2] * 19.5 + M[0][3];
            int x = (int)floor(px), y = 64;
            float val = p.value[y * 128 + x];
            if (fabsf(val - (float)cols[c][1]) > 0.02f)
                fail_msg("%s: MIP %g at column %d, expected %g", r ? "ray" : "shear", val, x,
                         cols[c][1]);
        }
        planes_free(&p);
    }
    vw_volume_free(f);
    tu_ctx_done(ctx);
}

/* A real density map through the default percentile window: the two
 * renderers agree, and the brightest pixel is the window's top. */
static void test_mip_density_map(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *raw = NULL, *f = NULL;
    assert_int_equal(vw_volume_read(ctx, &raw, tu_data("1C3W_10.mrc"), NULL), VW_OK);
    vw_prep_opts po;
    vw_prep_opts_init(&po);
    assert_int_equal(vw_prep(ctx, &f, NULL, raw, &po), VW_OK);
    vw_volume_free(raw);
    const double dirs[3][2] = { { 0, 0 }, { 45, 30 }, { 120, -50 } };
    for (int d = 0; d < 3; d++) {
        vw_view v = tu_view(128, dirs[d][0], dirs[d][1]);
        planes a = shear(ctx, f, VW_PROJECT_MIP, &v), b = ray(ctx, f, VW_PROJECT_MIP, &v);
        double q = psnr(&a, &b);
        float top = 0;
        for (int i = 0; i < 128 * 128; i++)
            top = a.value[i] > top ? a.value[i] : top;
        print_message("1C3W_10 MIP view %d: %.1f dB, brightest %g\n", d, q, top);
        assert_true(q > 42);
        assert_true(top > 0.99f);
        planes_free(&a);
        planes_free(&b);
    }
    vw_volume_free(f);
    tu_ctx_done(ctx);
}

/* The MIP of f1 seen by `v` through the gray map, rendered s times larger
 * and reduced by s (s = 1: as is); `ray` the ray caster. */
static vw_image *aa_render(vw_ctx *ctx, const vw_volume *f, const vw_view *v, int s, int ray)
{
    vw_view big = *v;
    big.width *= s;
    big.height *= s;
    vw_colormap *gray = NULL;
    assert_int_equal(vw_colormap_new(ctx, &gray, "gray"), VW_OK);
    vw_image *hi = NULL, *out = NULL;
    assert_int_equal(vw_image_new(ctx, &hi, big.width, big.height, 1, 8), VW_OK);
    assert_int_equal(vw_image_new(ctx, &out, v->width, v->height, 1, 8), VW_OK);
    planes p = ray ? planes_new(big.width) : shear(ctx, f, VW_PROJECT_MIP, &big);
    if (ray)
        assert_int_equal(vw_project_raycast(ctx, p.value, p.cov, f, VW_PROJECT_MIP, &big, 1, 1,
                                            0), VW_OK);
    assert_int_equal(vw_colormap_apply(ctx, hi, gray, p.value, p.cov, NULL), VW_OK);
    assert_int_equal(vw_image_reduce(ctx, out, hi, s), VW_OK);
    planes_free(&p);
    vw_image_free(hi);
    vw_colormap_free(gray);
    return out;
}

static double img_psnr(vw_ctx *ctx, const vw_image *a, const vw_image *b)
{
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_OK);
    return d.psnr;
}

/* Anisotropic voxels (thick slices) make the factorization supersample
 * the intermediate image (several pixels per voxel): the projector's
 * generic path, checked against the ray caster for each mode. */
static void test_anisotropic_supersampled(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *f = phantom(ctx, "ml", 40);
    f->spacing[1] = 0.6;
    f->spacing[2] = 2.5; /* 0.6 x 1 x 2.5: 4 rows per slice for side views */
    const double dirs[4][2] = { { 0, 0 }, { 70, 10 }, { 20, 75 }, { 140, -35 } };
    const double want[3] = { 30, 31, 39 }; /* dB, measured 32.2, 32.5, 41.1 */
    check_modes(ctx, f, dirs, 4, want, ", spacing 1 x 0.6 x 2.5");
    vw_volume_free(f);
    tu_ctx_done(ctx);
}

/* A real CT (samples/lung1_image.nrrd, 0.57 x 0.57 x 5 mm) through a
 * -1000..2000 HU window: the MIP shows bone (above 1000 HU somewhere),
 * and the renderers agree. */
static void test_mip_real_ct(void **state)
{
    (void)state;
    const char *path = tu_shared("lung1_image.nrrd");
    if (!path)
        tu_skip("lung1_image.nrrd not in samples/ (sh scripts/fetch-samples.sh)");
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *raw = NULL, *f = NULL;
    assert_int_equal(vw_volume_read(ctx, &raw, path, NULL), VW_OK);
    vw_prep_opts po;
    vw_prep_opts_init(&po);
    po.window_mode = VW_WINDOW_VALUE;
    po.window[0] = -1000;
    po.window[1] = 2000;
    assert_int_equal(vw_prep(ctx, &f, NULL, raw, &po), VW_OK);
    vw_volume_free(raw);
    const double dirs[2][2] = { { 0, 0 }, { 35, 20 } };
    for (int d = 0; d < 2; d++) {
        vw_view v = tu_view(160, dirs[d][0], dirs[d][1]);
        planes a = shear(ctx, f, VW_PROJECT_MIP, &v), b = ray(ctx, f, VW_PROJECT_MIP, &v);
        double q = psnr(&a, &b);
        float top = 0;
        for (int i = 0; i < 160 * 160; i++)
            top = b.value[i] > top ? b.value[i] : top;
        print_message("lung1 MIP view %d: %.1f dB, brightest %.0f HU\n", d, q,
                      -1000 + 3000.0 * top);
        assert_true(q > 35);
        assert_true(-1000 + 3000.0 * top > 1000);
        planes_free(&a);
        planes_free(&b);
    }
    vw_volume_free(f);
    tu_ctx_done(ctx);
}

/* Antialiasing: a thin-feature phantom (smooth lines about a voxel wide
 * in three directions), minified (0.6 pixel per voxel), rendered at 1x
 * and at 3x reduced by 3, against a converged reference (the same
 * renderer at 12x reduced by 12): the supersampled image is much closer,
 * in both renderers. */
static void test_antialias_reduces_aliasing(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    size_t dim[3] = { 48, 48, 48 };
    vw_volume *f = NULL;
    assert_int_equal(vw_volume_new(ctx, &f, dim, VW_F32), VW_OK);
    float *d = f->data;
    for (size_t k = 0; k < 48; k++)
        for (size_t j = 0; j < 48; j++)
            for (size_t i = 0; i < 48; i++) {
                double a = fmod((double)i, 5.0) - 2, b = fmod((double)j, 7.0) - 3,
                       c = fmod((double)k, 6.0) - 3;
                double v = exp(-(a * a + b * b) / 0.8) + exp(-(c * c + a * a) / 0.8);
                d[(k * 48 + j) * 48 + i] = (float)(v > 1 ? 1 : v);
            }
    vw_view v = tu_view(50, 23, 17);
    for (int ray = 0; ray < 2; ray++) {
        vw_image *one = aa_render(ctx, f, &v, 1, ray), *aa = aa_render(ctx, f, &v, 3, ray);
        vw_image *ref = aa_render(ctx, f, &v, 12, ray);
        double p1 = img_psnr(ctx, one, ref), p3 = img_psnr(ctx, aa, ref);
        print_message("%s, thin features against the converged reference: 1x %.1f dB, 3x3 "
                      "%.1f dB\n", ray ? "ray caster" : "shear-warp", p1, p3);
        assert_true(p3 > p1 + 3);
        vw_image_free(one);
        vw_image_free(aa);
        vw_image_free(ref);
    }
    vw_volume_free(f);
    tu_ctx_done(ctx);
}

/* Reducing: the mean of each n x n block, rounded to nearest; a bad
 * output size is refused. */
static void test_reduce(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_image *in = NULL, *out = NULL;
    assert_int_equal(vw_image_new(ctx, &in, 4, 2, 3, 8), VW_OK);
    assert_int_equal(vw_image_new(ctx, &out, 2, 1, 3, 8), VW_OK);
    uint8_t *s = in->data;
    for (int i = 0; i < 24; i++)
        s[i] = (uint8_t)(i * 10);
    assert_int_equal(vw_image_reduce(ctx, out, in, 2), VW_OK);
    const uint8_t *o = out->data;
    /* first block, channel 0: samples 0, 30, 120, 150 -> 75 */
    assert_int_equal(o[0], 75);
    assert_int_equal(o[3], (60 + 90 + 180 + 210 + 2) / 4);
    assert_int_equal(vw_image_reduce(ctx, out, in, 3), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "reducing an image by 3"));
    vw_image_free(in);
    vw_image_free(out);
    tu_ctx_done(ctx);
}

static void test_bad_arguments(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *f = NULL, *u8 = NULL;
    size_t dim[3] = { 4, 4, 4 };
    assert_int_equal(vw_volume_new(ctx, &u8, dim, VW_U8), VW_OK);
    vw_projector *p = NULL;
    assert_int_equal(vw_projector_new(ctx, &p, u8, VW_PROJECT_MIP), VW_ERR_ARG);
    assert_null(p);
    f = phantom(ctx, "sphere", 8);
    assert_int_equal(vw_projector_new(ctx, &p, f, (vw_project_mode)7), VW_ERR_ARG);
    float val[16];
    vw_view v = tu_view(4, 0, 0);
    assert_int_equal(vw_project_raycast(ctx, val, NULL, f, VW_PROJECT_MIP, &v, 0, 1, 0),
                     VW_ERR_ARG);
    assert_int_equal(vw_project_raycast(ctx, val, NULL, f, VW_PROJECT_MIP, &v, 1, 17, 0),
                     VW_ERR_ARG);
    v.zoom = 0;
    assert_int_equal(vw_projector_new(ctx, &p, f, VW_PROJECT_AVERAGE), VW_OK);
    assert_int_equal(vw_projector_render(p, val, NULL, &v, 0), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "zoom"));
    v.zoom = 1;
    v.turn_axis[1] = 1;
    v.turn = NAN;
    assert_int_equal(vw_projector_render(p, val, NULL, &v, 0), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "view turn: its angle and axis must be finite"));
    assert_null(vw_project_mode_name((vw_project_mode)0));
    assert_string_equal(vw_project_mode_name(VW_PROJECT_MINIP), "minip");
    vw_projector_free(p);
    vw_volume_free(f);
    vw_volume_free(u8);
    tu_ctx_done(ctx);
}

/* A projector sharing another's encodings (one per thread) renders the
 * same planes, and threads do not change them. */
static void test_shared_projector(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new(), *c2 = tu_ctx_new();
    vw_volume *f = phantom(ctx, "shells", 33);
    vw_projector *p = NULL, *q = NULL;
    assert_int_equal(vw_projector_new(ctx, &p, f, VW_PROJECT_AVERAGE), VW_OK);
    assert_int_equal(vw_projector_new_shared(c2, &q, p), VW_OK);
    vw_volume_free(f); /* the encodings do not need it */
    assert_int_equal(vw_projector_mode(q), VW_PROJECT_AVERAGE);
    vw_view v = tu_view(70, 41, -23);
    planes a = planes_new(70), b = planes_new(70);
    assert_int_equal(vw_projector_render(p, a.value, a.cov, &v, 1), VW_OK);
    assert_int_equal(vw_projector_render(q, b.value, b.cov, &v, 2), VW_OK);
    assert_memory_equal(a.value, b.value, 70 * 70 * sizeof(float));
    assert_memory_equal(a.cov, b.cov, 70 * 70 * sizeof(float));
    planes_free(&a);
    planes_free(&b);
    vw_projector_free(q);
    vw_projector_free(p);
    tu_ctx_done(c2);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mip_sphere_disc),
        cmocka_unit_test(test_slab_closed_forms),
        cmocka_unit_test(test_shear_vs_ray),
        cmocka_unit_test(test_mip_ct_phantom),
        cmocka_unit_test(test_mip_density_map),
        cmocka_unit_test(test_anisotropic_supersampled),
        cmocka_unit_test(test_mip_real_ct),
        cmocka_unit_test(test_antialias_reduces_aliasing),
        cmocka_unit_test(test_reduce),
        cmocka_unit_test(test_bad_arguments),
        cmocka_unit_test(test_shared_projector),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
