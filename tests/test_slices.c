/* test_slices.c - intermediate slices for oblique shear-warp views: the
 * denser encoding holds the voxel slices byte for byte and the
 * interpolated ones as stated, in the builder's own layout; a view with
 * slices is the view of the volume they encode; they bring oblique views
 * nearer a converged ray caster; views the automatic rule leaves alone
 * are byte-identical to views without slices; the renderers of one
 * vw_rle share its denser encodings, each built once. */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#ifndef VW_NO_THREADS
#include <pthread.h>
#endif

#include "rle_slices.h"
#include "vw_test.h"

/* A noisy shell (a thin isosurface, as in a density map), straight colors
 * varying over the volume, normals (lit) pointing outward. */
static vw_classified *shell(vw_ctx *ctx, const size_t dim[3], const double sp[3], int color,
                            int lit, double thick)
{
    vw_classified *cv;
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, color), VW_OK);
    if (lit)
        assert_int_equal(vw_classified_add_normals(cv), VW_OK);
    int vb = color + 1;
    double ext[3], r0 = 1e300;
    for (int a = 0; a < 3; a++) {
        ext[a] = 0.5 * (double)(dim[a] - 1) * sp[a];
        r0 = fmin(r0, 0.8 * ext[a]);
    }
    for (size_t k = 0; k < dim[2]; k++)
        for (size_t j = 0; j < dim[1]; j++)
            for (size_t i = 0; i < dim[0]; i++) {
                double p[3] = { i * sp[0] - ext[0], j * sp[1] - ext[1], k * sp[2] - ext[2] };
                double r = sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
                double a = fmax(0, 1 - fabs(r - r0) / thick);
                size_t v = (k * dim[1] + j) * dim[0] + i;
                uint8_t *q = cv->data + v * vb;
                q[0] = (uint8_t)(60 + 190 * (p[0] + ext[0]) / (2 * ext[0]));
                if (color == 3) {
                    q[1] = (uint8_t)(60 + 190 * (p[1] + ext[1]) / (2 * ext[1]));
                    q[2] = (uint8_t)(250 - 190 * (p[2] + ext[2]) / (2 * ext[2]));
                }
                q[color] = a > 0 ? (uint8_t)(a * 200 + (i * 7 + j * 3 + k) % 5 * 10) : 0;
                if (lit)
                    cv->normal[v] = r > 0 ? vw_normal_encode(p) : 0;
            }
    return cv;
}

/* The dense classified volume the encoding `d` of axis c holds. */
static vw_classified *decode_dense(vw_ctx *ctx, const vw_rle *rle, int c,
                                   const vw__rle_axis *d, int m)
{
    vw_rle fake = *rle;
    fake.dim[c] = d->nk;
    fake.spacing[c] = rle->spacing[c] / m;
    fake.axis[c] = *d;
    vw_classified *out;
    assert_int_equal(vw_classified_new(ctx, &out, fake.dim, fake.spacing, rle->color), VW_OK);
    if (rle->lit)
        assert_int_equal(vw_classified_add_normals(out), VW_OK);
    assert_int_equal(vw_rle_decode(&fake, c, out), VW_OK);
    return out;
}

/* Every axis, m = 2 and 3, gray / RGB, baked / lit: voxel slice k is
 * dense slice m k exactly; an interpolated voxel has the interpolated
 * opacity, the opacity-weighted color and normal; and the builder encodes
 * the decoded dense volume into the same bytes (built with 1, 2 and 3
 * threads: the same bytes for any count). */
static void check_encoding(int color, int lit, double min_op)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 14, 11, 9 };
    double sp[3] = { 1, 1.2, 0.9 };
    vw_classified *cv = shell(ctx, dim, sp, color, lit, 1.5);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, min_op), VW_OK);
    vw_classified *orig;
    assert_int_equal(vw_classified_new(ctx, &orig, dim, sp, color), VW_OK);
    if (lit)
        assert_int_equal(vw_classified_add_normals(orig), VW_OK);
    assert_int_equal(vw_rle_decode(rle, 0, orig), VW_OK);
    int cb = color + 1, interpolated = 0;
    for (int c = 0; c < 3; c++)
        for (int m = 2; m <= 3; m++) {
            vw__rle_axis d;
            assert_int_equal(vw__rle_slices(ctx, rle, c, m, c + 1, &d), VW_OK);
            assert_int_equal(d.nk, m * (dim[c] - 1) + 1);
            vw_classified *dv = decode_dense(ctx, rle, c, &d, m);
            size_t st[3] = { 1, dim[0], dim[0] * dim[1] };
            size_t dst[3] = { 1, dv->dim[0], dv->dim[0] * dv->dim[1] };
            for (size_t k = 0; k < dv->dim[2]; k++)
                for (size_t j = 0; j < dv->dim[1]; j++)
                    for (size_t i = 0; i < dv->dim[0]; i++) {
                        size_t idx[3] = { i, j, k }, q = idx[c] / (size_t)m;
                        double t = (double)(idx[c] % (size_t)m) / m;
                        idx[c] = q;
                        size_t o0 = idx[0] * st[0] + idx[1] * st[1] + idx[2] * st[2];
                        size_t o1 = o0 + (t > 0 ? st[c] : 0);
                        size_t od = i * dst[0] + j * dst[1] + k * dst[2];
                        const uint8_t *p0 = orig->data + o0 * cb, *p1 = orig->data + o1 * cb;
                        const uint8_t *pd = dv->data + od * cb;
                        if (t == 0) {
                            assert_memory_equal(pd, p0, (size_t)cb);
                            if (lit)
                                assert_int_equal(dv->normal[od], orig->normal[o0]);
                            continue;
                        }
                        double w0 = (1 - t) * p0[color], w1 = t * p1[color], a = w0 + w1;
                        if (a + 0.5 < 1 + vw__opacity_threshold(min_op)) {
                            assert_int_equal(pd[color], 0);
                            continue;
                        }
                        interpolated++;
                        assert_true(fabs(pd[color] - a) <= 0.5 + 1e-3);
                        for (int ch = 0; ch < color; ch++)
                            assert_true(fabs(pd[ch] - (w0 * p0[ch] + w1 * p1[ch]) / a) <=
                                        0.5 + 1e-3);
                        if (lit) {
                            double n0[3], n1[3], n[3], nd[3], len = 0, dot = 0;
                            vw_normal_decode(orig->normal[o0], n0);
                            vw_normal_decode(orig->normal[o1], n1);
                            for (int x = 0; x < 3; x++) {
                                n[x] = w0 * n0[x] + w1 * n1[x];
                                len += n[x] * n[x];
                            }
                            vw_normal_decode(dv->normal[od], nd);
                            for (int x = 0; x < 3; x++)
                                dot += n[x] / sqrt(len) * nd[x];
                            /* the code's own quantization: about 1 degree */
                            assert_true(dot > cos(1.5 * M_PI / 180));
                        }
                    }
            /* the builder's layout: the same bytes from the dense volume */
            vw_rle *again;
            assert_int_equal(vw_rle_build(ctx, &again, dv, min_op), VW_OK);
            const vw__rle_axis *b = &again->axis[c];
            size_t lines = d.nj * d.nk;
            assert_int_equal(b->ni, d.ni);
            assert_int_equal(b->nj, d.nj);
            assert_int_equal(b->nk, d.nk);
            assert_memory_equal(b->run_off, d.run_off, (lines + 1) * sizeof(uint32_t));
            assert_memory_equal(b->vox_off, d.vox_off, (lines + 1) * sizeof(uint32_t));
            assert_int_equal(b->nruns, d.nruns);
            assert_memory_equal(b->runs, d.runs, d.nruns);
            assert_memory_equal(b->vox, d.vox, (size_t)d.vox_off[lines] * rle->vbytes);
            assert_int_equal(vw__rle_axis_bytes(&d, rle->vbytes), vw_rle_bytes(again, c));
            vw_rle_free(again);
            vw_classified_free(dv);
            vw__rle_axis_free(rle, &d);
            assert_null(d.runs);
        }
    assert_true(interpolated > 1000);
    vw_classified_free(orig);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

static void test_encoding_gray(void **state)
{
    (void)state;
    check_encoding(1, 0, 0.0);
}

static void test_encoding_rgb_threshold(void **state)
{
    (void)state;
    check_encoding(3, 0, 0.2);
}

static void test_encoding_lit(void **state)
{
    (void)state;
    check_encoding(1, 1, 0.0);
    check_encoding(3, 1, 0.05);
}

/* A view with m slices is the view (without slices) of the volume they
 * encode, with spacing h / m along the principal axis: the same
 * intermediate image and the same picture.  Spacing (1/3, 1/3, 1) so that
 * the smallest spacing (the opacity correction's unit) is the same in
 * both; views whose principal axis is z; camera lighting with a depth cue
 * (the depth steps per intermediate slice). */
static void check_is_dense_volume(int color, int lit)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 30, 28, 10 };
    double sp[3] = { 1.0 / 3, 1.0 / 3, 1 };
    vw_classified *cv = shell(ctx, dim, sp, color, lit, 1.2);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    vw_render_opts o;
    vw_render_opts_init(&o);
    if (lit) {
        /* an input with normals renders in the camera mode */
        o.lighting.depth_cue[0] = 1;
        o.lighting.depth_cue[1] = 0.7;
    }
    for (int m = 2; m <= 3; m++) {
        vw__rle_axis d;
        assert_int_equal(vw__rle_slices(ctx, rle, 2, m, 0, &d), VW_OK);
        vw_classified *dv = decode_dense(ctx, rle, 2, &d, m);
        vw__rle_axis_free(rle, &d);
        vw_rle *drle;
        assert_int_equal(vw_rle_build(ctx, &drle, dv, 0.0), VW_OK);
        vw_shearwarp *a, *b;
        assert_int_equal(vw_shearwarp_new(ctx, &a, rle), VW_OK);
        assert_int_equal(vw_shearwarp_new(ctx, &b, drle), VW_OK);
        assert_int_equal(vw_shearwarp_set_slices(a, m), VW_OK);
        assert_int_equal(vw_shearwarp_set_slices(b, 1), VW_OK);
        assert_int_equal(vw_shearwarp_set_supersample(a, 1), VW_OK);
        assert_int_equal(vw_shearwarp_set_supersample(b, 1), VW_OK);
        vw_view v;
        vw_view_init(&v);
        v.width = v.height = 48;
        vw_image *ia, *ib;
        assert_int_equal(vw_image_new(ctx, &ia, 48, 48, color, 8), VW_OK);
        assert_int_equal(vw_image_new(ctx, &ib, 48, 48, color, 8), VW_OK);
        const double el[] = { 90, 80, 79, -81, 85 }, az[] = { 0, 20, 45, 130, 250 };
        for (int n = 0; n < 5; n++) {
            v.elevation = el[n];
            v.azimuth = az[n];
            assert_int_equal(vw_shearwarp_render(a, ia, &v, &o), VW_OK);
            assert_int_equal(vw_shearwarp_render(b, ib, &v, &o), VW_OK);
            size_t sa, sb;
            int nca, ncb;
            vw_factor fa, fb;
            const float *pa = vw__shearwarp_intermediate(a, &sa, &nca, &fa);
            const float *pb = vw__shearwarp_intermediate(b, &sb, &ncb, &fb);
            assert_int_equal(fa.axis, 2);
            assert_int_equal(fb.axis, 2);
            assert_int_equal(fa.nk, fb.nk);
            assert_true(fabs(fa.sample_length - fb.sample_length) < 1e-9);
            assert_int_equal(fa.width, fb.width);
            assert_int_equal(fa.height, fb.height);
            double worst = 0;
            for (int y = 0; y < fa.height; y++)
                for (int x = 0; x < fa.width * nca; x++)
                    worst = fmax(worst, fabs(pa[y * sa + x] - pb[y * sb + x]));
            assert_true(worst < 1e-5);
            vw_image_diff df;
            assert_int_equal(vw_image_compare(ctx, &df, ia, ib, 0), VW_OK);
            assert_true(df.max_abs <= 1);
        }
        vw_image_free(ia);
        vw_image_free(ib);
        vw_shearwarp_free(a);
        vw_shearwarp_free(b);
        vw_rle_free(drle);
        vw_classified_free(dv);
    }
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

static void test_is_dense_volume(void **state)
{
    (void)state;
    check_is_dense_volume(1, 0);
    check_is_dense_volume(3, 0);
    check_is_dense_volume(3, 1);
}

static double psnr(vw_ctx *ctx, const vw_image *a, const vw_image *b)
{
    vw_image_diff d;
    assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_OK);
    return d.psnr;
}

/* A thin shell, its encoding and two renderers of it: `on` with the
 * automatic intermediate slices, `off` without (the default); 64 x 64
 * gray images for each and for a ray caster (ir). */
typedef struct on_off {
    vw_classified *cv;
    vw_rle *rle;
    vw_shearwarp *on, *off;
    vw_image *ia, *ib, *ir;
} on_off;

static on_off on_off_new(vw_ctx *ctx, const size_t dim[3], const double sp[3])
{
    on_off r;
    r.cv = shell(ctx, dim, sp, 1, 0, 1.0);
    assert_int_equal(vw_rle_build(ctx, &r.rle, r.cv, 0.0), VW_OK);
    assert_int_equal(vw_shearwarp_new(ctx, &r.on, r.rle), VW_OK);
    assert_int_equal(vw_shearwarp_new(ctx, &r.off, r.rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_slices(r.on, 0), VW_OK);
    assert_int_equal(vw_image_new(ctx, &r.ia, 64, 64, 1, 8), VW_OK);
    assert_int_equal(vw_image_new(ctx, &r.ib, 64, 64, 1, 8), VW_OK);
    assert_int_equal(vw_image_new(ctx, &r.ir, 64, 64, 1, 8), VW_OK);
    return r;
}

static void on_off_free(on_off *r)
{
    vw_image_free(r->ia);
    vw_image_free(r->ib);
    vw_image_free(r->ir);
    vw_shearwarp_free(r->on);
    vw_shearwarp_free(r->off);
    vw_rle_free(r->rle);
    vw_classified_free(r->cv);
}

/* The factorization of view v of a volume dim x sp. */
static vw_factor factor_of(vw_ctx *ctx, const vw_view *v, const size_t dim[3],
                           const double sp[3])
{
    double M[3][4];
    vw_factor f;
    assert_int_equal(vw_view_matrix(ctx, M, v, dim, sp), VW_OK);
    assert_int_equal(vw_factor_view(ctx, &f, M, dim, sp), VW_OK);
    return f;
}

/* A thin shell (a density map's isosurface) against a converged ray
 * caster (step 0.25, 4 x 4 rays per pixel): at oblique views the
 * automatic slices bring shear-warp nearer by a margin; at views the rule
 * leaves alone the image is byte for byte the one without slices. */
static void test_oblique_nearer_the_reference(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 32, 32, 32 };
    double sp[3] = { 1, 1, 1 };
    on_off r = on_off_new(ctx, dim, sp);
    vw_shearwarp *on = r.on, *off = r.off;
    vw_image *ia = r.ia, *ib = r.ib, *ir = r.ir;
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = 64;
    vw_render_opts o, ro;
    vw_render_opts_init(&o);
    ro = o;
    ro.step = 0.25;
    ro.rays_per_pixel = 4;
    /* oblique: sample distances 1.27 .. 1.73 voxels */
    const double oaz[] = { 45, 135, 30, 300 }, oel[] = { 35, -35, 40, 25 };
    double gain_min = 1e9, gain_sum = 0;
    for (int n = 0; n < 4; n++) {
        v.azimuth = oaz[n];
        v.elevation = oel[n];
        assert_int_equal(vw_shearwarp_render(on, ia, &v, &o), VW_OK);
        assert_int_equal(vw_shearwarp_render(off, ib, &v, &o), VW_OK);
        assert_int_equal(vw_raycast(ctx, ir, r.cv, &v, &ro), VW_OK);
        double g = psnr(ctx, ia, ir) - psnr(ctx, ib, ir);
        print_message("az %g el %g: %.2f dB without slices, %.2f with\n", v.azimuth,
                      v.elevation, psnr(ctx, ib, ir), psnr(ctx, ia, ir));
        gain_min = fmin(gain_min, g);
        gain_sum += g;
    }
    assert_true(gain_min > 1.0);
    assert_true(gain_sum / 4 > 2.0);
    /* near an axis (sample distance <= 1.2 voxels): nothing added */
    const double naz[] = { 0, 10, 95, 200 }, nel[] = { 0, 20, -30, 5 };
    for (int n = 0; n < 4; n++) {
        v.azimuth = naz[n];
        v.elevation = nel[n];
        assert_int_equal(vw_shearwarp_render(on, ia, &v, &o), VW_OK);
        assert_int_equal(vw_shearwarp_render(off, ib, &v, &o), VW_OK);
        assert_memory_equal(ia->data, ib->data, (size_t)64 * 64);
    }
    assert_int_equal(vw_shearwarp_slice_bytes(off), 0);
    on_off_free(&r);
    vw_ctx_free(ctx);
}

/* vw__slices_pick for a view of shear (si, sj) along axis 2 over nk
 * slices of spacing sp (factor axes = volume axes). */
static int pick(int setting, double si, double sj, size_t nk, const double sp[3])
{
    vw_factor f;
    memset(&f, 0, sizeof f);
    f.axis = 2;
    f.perm[0] = 0;
    f.perm[1] = 1;
    f.perm[2] = 2;
    f.si = si;
    f.sj = sj;
    f.nk = nk;
    return vw__slices_pick(setting, &f, sp);
}

/* The rule, the settings, and what a renderer keeps: one denser encoding
 * per principal axis, built on its first oblique view, after which no
 * view allocates. */
static void test_rule_and_memory(void **state)
{
    (void)state;
    const double cube[3] = { 2, 2, 2 };
    assert_int_equal(pick(0, 0, 0, 10, cube), 1);
    assert_int_equal(pick(0, 0.6, 0.2, 10, cube), 1);  /* 1.18 */
    assert_int_equal(pick(0, -0.7, 0, 10, cube), 2);   /* 1.22 */
    assert_int_equal(pick(0, 1, -1, 10, cube), 2);     /* sqrt(3) */
    assert_int_equal(pick(1, 1, 1, 10, cube), 1);
    assert_int_equal(pick(3, 0, 0, 10, cube), 3);
    assert_int_equal(pick(0, 1, 1, 1, cube), 1);       /* one slice */
    /* physical spacing, over the finest: slices 1.3 (or 8.8) times the
     * finest spacing get slices without any shear; a shear along a
     * coarse axis counts for more than along a fine one */
    const double thick[3] = { 1, 1, 1.3 }, lung[3] = { 0.57, 0.57, 5 }, rows[3] = { 1, 2, 1 };
    assert_int_equal(pick(0, 0, 0, 10, thick), 2);
    assert_int_equal(pick(0, 0, 0, 10, lung), 2);      /* at most 2 */
    assert_int_equal(pick(0, 0, 0, 10, rows), 1);
    assert_int_equal(pick(0, 0.6, 0, 10, rows), 1);    /* sqrt(1.36) */
    assert_int_equal(pick(0, 0, 0.6, 10, rows), 2);    /* sqrt(2.44) */
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_threads(ctx, 2);
    size_t dim[3] = { 20, 16, 12 };
    double sp[3] = { 1, 1, 1 };
    vw_classified *cv = shell(ctx, dim, sp, 3, 0, 1.5);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    vw_shearwarp *sw;
    assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_slices(sw, -1), VW_ERR_ARG);
    assert_int_equal(vw_shearwarp_set_slices(sw, 0), VW_OK);
    assert_non_null(strstr(vw_ctx_error(ctx), "intermediate slices"));
    assert_int_equal(vw_shearwarp_set_slices(sw, VW_SLICES_MAX + 1), VW_ERR_ARG);
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = 40;
    vw_image *img;
    assert_int_equal(vw_image_new(ctx, &img, 40, 40, 3, 8), VW_OK);
    assert_int_equal(vw_shearwarp_render(sw, img, &v, NULL), VW_OK);
    assert_int_equal(vw_shearwarp_slice_bytes(sw), 0);
    /* one oblique view per principal axis (x: up z, azimuth 90 + 40; y:
     * azimuth 40; z: elevation 55) */
    const double waz[] = { 130, 40, 10 }, wel[] = { 30, 30, 55 };
    size_t total = 0;
    for (int n = 0; n < 3; n++) {
        v.azimuth = waz[n];
        v.elevation = wel[n];
        assert_int_equal(vw_shearwarp_render(sw, img, &v, NULL), VW_OK);
        size_t now = vw_shearwarp_slice_bytes(sw);
        assert_true(now > total);
        total = now;
    }
    /* each about twice its axis's encoding, at most 1 + 2 (m - 1) times */
    size_t enc = vw_rle_bytes(rle, 0) + vw_rle_bytes(rle, 1) + vw_rle_bytes(rle, 2);
    assert_true(total > enc && total < 3 * enc);
    size_t count = vw_ctx_alloc_count(ctx);
    for (int n = 0; n < 12; n++) {
        v.azimuth = 31 * n;
        v.elevation = 17 * n - 80;
        assert_int_equal(vw_shearwarp_render(sw, img, &v, NULL), VW_OK);
    }
    assert_int_equal(vw_ctx_alloc_count(ctx), count);
    assert_int_equal(vw_shearwarp_slice_bytes(sw), total);
    vw_image_free(img);
    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* The memory tests' volume, a 40^3 RGB shell, and its encoding. */
static vw_rle *memory_case(vw_ctx *ctx, vw_classified **cv)
{
    size_t dim[3] = { 40, 40, 40 };
    double sp[3] = { 1, 1, 1 };
    *cv = shell(ctx, dim, sp, 3, 0, 2.0);
    vw_rle *rle;
    assert_int_equal(vw_rle_build(ctx, &rle, *cv, 0.0), VW_OK);
    return rle;
}

/* Where the denser encoding would exceed the memory limit, the automatic
 * setting renders the view without slices (the context keeps no error),
 * while a forced setting fails with a message. */
static void test_no_memory_for_slices(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv;
    vw_rle *rle = memory_case(ctx, &cv);
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = 48;
    v.azimuth = 45;
    v.elevation = 35;
    vw_image *ia, *ib;
    assert_int_equal(vw_image_new(ctx, &ia, 48, 48, 3, 8), VW_OK);
    assert_int_equal(vw_image_new(ctx, &ib, 48, 48, 3, 8), VW_OK);
    vw_shearwarp *off, *on;
    assert_int_equal(vw_shearwarp_new(ctx, &off, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_slices(off, 1), VW_OK);
    assert_int_equal(vw_shearwarp_render(off, ia, &v, NULL), VW_OK);
    assert_int_equal(vw_shearwarp_new(ctx, &on, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_slices(on, 0), VW_OK);
    /* a first frame (near an axis) sizes the renderer's buffers; then no
     * room for a denser encoding */
    v.azimuth = v.elevation = 0;
    assert_int_equal(vw_shearwarp_render(on, ib, &v, NULL), VW_OK);
    v.azimuth = 45;
    v.elevation = 35;
    vw_ctx_set_max_memory(ctx, vw_ctx_memory_in_use(ctx) + 20000);
    assert_int_equal(vw_shearwarp_render(on, ib, &v, NULL), VW_OK);
    assert_int_equal(vw_ctx_status(ctx), VW_OK);
    assert_int_equal(vw_shearwarp_slice_bytes(on), 0);
    assert_memory_equal(ia->data, ib->data, (size_t)48 * 48 * 3);
    assert_int_equal(vw_shearwarp_set_slices(on, 2), VW_OK);
    assert_int_not_equal(vw_shearwarp_render(on, ib, &v, NULL), VW_OK);
    assert_non_null(strstr(vw_ctx_error(ctx), "intermediate slices"));
    vw_ctx_set_max_memory(ctx, 0);
    vw_ctx_clear_error(ctx);
    assert_int_equal(vw_shearwarp_set_slices(on, 0), VW_OK);
    assert_int_equal(vw_shearwarp_render(on, ib, &v, NULL), VW_OK);
    assert_true(vw_shearwarp_slice_bytes(on) > 0);
    assert_memory_not_equal(ia->data, ib->data, (size_t)48 * 48 * 3);
    vw_image_free(ia);
    vw_image_free(ib);
    vw_shearwarp_free(off);
    vw_shearwarp_free(on);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* Views over every principal axis, oblique ones (slices) and near-axis
 * ones (none) mixed, for the sharing tests. */
#define SHARE_VIEWS 10
static const double share_az[SHARE_VIEWS] = { 0, 45, 130, 40, 10, 225, 95, 300, 170, 60 };
static const double share_el[SHARE_VIEWS] = { 0, 35, 30, 30, 55, -40, 5, 25, -60, 10 };
#define SHARE_SIZE 40

/* A renderer of rle on its own context (sharing ctx's memory budget, as
 * rotate's jobs do), automatic slices, `threads` threads. */
typedef struct share_job {
    vw_ctx *owner, *ctx;
    const vw_rle *rle;
    int threads, color, status;
    unsigned char *pixels; /* SHARE_VIEWS images */
} share_job;

static void *share_run(void *arg)
{
    share_job *J = arg;
    J->ctx = vw_ctx_new(NULL);
    vw_ctx_share_memory(J->ctx, J->owner);
    vw_ctx_set_threads(J->ctx, J->threads);
    vw_shearwarp *sw = NULL;
    vw_image *img = NULL;
    size_t bytes = (size_t)SHARE_SIZE * SHARE_SIZE * J->color;
    J->status = vw_shearwarp_new(J->ctx, &sw, J->rle);
    if (J->status == VW_OK)
        J->status = vw_shearwarp_set_slices(sw, 0);
    if (J->status == VW_OK)
        J->status = vw_image_new(J->ctx, &img, SHARE_SIZE, SHARE_SIZE, J->color, 8);
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = SHARE_SIZE;
    for (int n = 0; n < SHARE_VIEWS && J->status == VW_OK; n++) {
        v.azimuth = share_az[n];
        v.elevation = share_el[n];
        J->status = vw_shearwarp_render(sw, img, &v, NULL);
        if (J->status == VW_OK)
            memcpy(J->pixels + n * bytes, img->data, bytes);
    }
    vw_image_free(img);
    vw_shearwarp_free(sw);
    return NULL;
}

/* Two renderers of one vw_rle, one after the other, on contexts of 1 and
 * 2 threads: the first builds each axis's denser encoding, the second
 * builds none; their images are byte for byte those of a renderer that
 * builds its own (3 threads, its own vw_rle); a forced count is an
 * encoding of its own, also shared; the encodings are charged to the
 * vw_rle's context and go with it. */
static void check_shared(int color, int lit)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 24, 20, 16 };
    double sp[3] = { 1, 1, 1 };
    vw_classified *cv = shell(ctx, dim, sp, color, lit, 1.5);
    size_t before = vw_ctx_memory_in_use(ctx);
    vw_rle *rle, *own;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    size_t with_rle = vw_ctx_memory_in_use(ctx);
    assert_int_equal(vw_rle_build(ctx, &own, cv, 0.0), VW_OK);
    size_t bytes = (size_t)SHARE_SIZE * SHARE_SIZE * color;
    share_job J[3];
    for (int n = 0; n < 3; n++) {
        J[n] = (share_job){ .owner = ctx, .rle = n < 2 ? rle : own, .threads = n + 1,
                            .color = color, .pixels = malloc(SHARE_VIEWS * bytes) };
        assert_non_null(J[n].pixels);
    }
    share_run(&J[0]);
    assert_int_equal(J[0].status, VW_OK);
    /* x, y and z each meet an oblique view */
    assert_int_equal(vw_rle_slice_builds(rle), 3);
    size_t shared = vw_ctx_memory_in_use(ctx);
    assert_true(shared > with_rle);
    share_run(&J[1]);
    assert_int_equal(J[1].status, VW_OK);
    assert_int_equal(vw_rle_slice_builds(rle), 3);
    assert_int_equal(vw_ctx_memory_in_use(ctx), shared);
    share_run(&J[2]);
    assert_int_equal(J[2].status, VW_OK);
    assert_int_equal(vw_rle_slice_builds(own), 3);
    assert_memory_equal(J[0].pixels, J[1].pixels, SHARE_VIEWS * bytes);
    assert_memory_equal(J[0].pixels, J[2].pixels, SHARE_VIEWS * bytes);
    /* the near-axis views are those without slices */
    vw_shearwarp *off, *three;
    assert_int_equal(vw_shearwarp_new(ctx, &off, rle), VW_OK);
    assert_int_equal(vw_shearwarp_new(ctx, &three, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_slices(three, 3), VW_OK);
    vw_image *img;
    assert_int_equal(vw_image_new(ctx, &img, SHARE_SIZE, SHARE_SIZE, color, 8), VW_OK);
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = SHARE_SIZE;
    v.azimuth = share_az[0];
    v.elevation = share_el[0];
    assert_int_equal(vw_shearwarp_render(off, img, &v, NULL), VW_OK);
    assert_memory_equal(img->data, J[0].pixels, bytes);
    v.azimuth = share_az[1];
    v.elevation = share_el[1];
    assert_int_equal(vw_shearwarp_render(off, img, &v, NULL), VW_OK);
    assert_memory_not_equal(img->data, J[0].pixels + bytes, bytes);
    /* three slices per voxel slice: one more encoding, built once */
    assert_int_equal(vw_shearwarp_render(three, img, &v, NULL), VW_OK);
    assert_int_equal(vw_rle_slice_builds(rle), 4);
    vw_shearwarp_free(three);
    assert_int_equal(vw_shearwarp_new(ctx, &three, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_slices(three, 3), VW_OK);
    assert_int_equal(vw_shearwarp_render(three, img, &v, NULL), VW_OK);
    assert_int_equal(vw_rle_slice_builds(rle), 4);
    vw_image_free(img);
    vw_shearwarp_free(off);
    vw_shearwarp_free(three);
    for (int n = 0; n < 3; n++) {
        free(J[n].pixels);
        vw_ctx_free(J[n].ctx);
    }
    vw_rle_free(own);
    vw_rle_free(rle);
    assert_int_equal(vw_ctx_memory_in_use(ctx), before);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

static void test_shared_between_renderers(void **state)
{
    (void)state;
    check_shared(1, 0);
    check_shared(3, 0);
    check_shared(3, 1);
}

/* Renderers of one vw_rle on threads of their own at once (rotate's
 * jobs): each encoding is built once, whoever gets there first, and
 * every renderer's images are byte for byte those of a renderer alone.
 * (THREADS=0: the same renderers one after the other.) */
static void test_shared_at_once(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 36, 30, 26 };
    double sp[3] = { 1, 1, 1.2 };
    vw_classified *cv = shell(ctx, dim, sp, 3, 0, 1.5);
    vw_rle *rle, *alone;
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
    assert_int_equal(vw_rle_build(ctx, &alone, cv, 0.0), VW_OK);
    size_t bytes = (size_t)SHARE_SIZE * SHARE_SIZE * 3;
    share_job ref = { .owner = ctx, .rle = alone, .threads = 1, .color = 3,
                      .pixels = malloc(SHARE_VIEWS * bytes) };
    assert_non_null(ref.pixels);
    share_run(&ref);
    assert_int_equal(ref.status, VW_OK);
    for (int round = 0; round < 3; round++) {
        enum { NJ = 4 };
        share_job J[NJ];
        for (int n = 0; n < NJ; n++) {
            J[n] = (share_job){ .owner = ctx, .rle = rle, .threads = 1 + n % 2, .color = 3,
                                .pixels = malloc(SHARE_VIEWS * bytes) };
            assert_non_null(J[n].pixels);
        }
#ifndef VW_NO_THREADS
        pthread_t t[NJ];
        for (int n = 0; n < NJ; n++)
            assert_int_equal(pthread_create(&t[n], NULL, share_run, &J[n]), 0);
        for (int n = 0; n < NJ; n++)
            pthread_join(t[n], NULL);
#else
        for (int n = 0; n < NJ; n++)
            share_run(&J[n]);
#endif
        for (int n = 0; n < NJ; n++) {
            assert_int_equal(J[n].status, VW_OK);
            assert_memory_equal(J[n].pixels, ref.pixels, SHARE_VIEWS * bytes);
            free(J[n].pixels);
            vw_ctx_free(J[n].ctx);
        }
        assert_int_equal(vw_rle_slice_builds(rle), 3);
        /* a fresh vw_rle for the next round: the race for the builds again */
        vw_rle_free(rle);
        assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.0), VW_OK);
        assert_int_equal(vw_rle_slice_builds(rle), 0);
    }
    free(ref.pixels);
    vw_ctx_free(ref.ctx);
    vw_rle_free(rle);
    vw_rle_free(alone);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* With renderers on contexts of their own: the building renderer's limit
 * and the vw_rle's context's both bound a build (the automatic setting
 * then renders without slices, and neither context keeps an error), while
 * an encoding another renderer has built costs nothing more to use. */
static void test_limit_of_each_context(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL), *tight = vw_ctx_new(NULL);
    vw_classified *cv;
    vw_rle *rle = memory_case(ctx, &cv);
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = 48;
    vw_image *ia, *ib;
    assert_int_equal(vw_image_new(ctx, &ia, 48, 48, 3, 8), VW_OK);
    assert_int_equal(vw_image_new(ctx, &ib, 48, 48, 3, 8), VW_OK);
    vw_shearwarp *off, *t, *free_sw;
    assert_int_equal(vw_shearwarp_new(ctx, &off, rle), VW_OK);
    assert_int_equal(vw_shearwarp_new(tight, &t, rle), VW_OK);
    assert_int_equal(vw_shearwarp_new(tight, &free_sw, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_slices(t, 0), VW_OK);
    assert_int_equal(vw_shearwarp_set_slices(free_sw, 0), VW_OK);
    /* first frames near an axis size the renderers' buffers */
    assert_int_equal(vw_shearwarp_render(t, ib, &v, NULL), VW_OK);
    assert_int_equal(vw_shearwarp_render(free_sw, ib, &v, NULL), VW_OK);
    v.azimuth = 45;
    v.elevation = 35;
    assert_int_equal(vw_shearwarp_render(off, ia, &v, NULL), VW_OK);
    /* the renderer's own limit */
    vw_ctx_set_max_memory(tight, vw_ctx_memory_in_use(tight) + 20000);
    assert_int_equal(vw_shearwarp_render(t, ib, &v, NULL), VW_OK);
    assert_int_equal(vw_ctx_status(tight), VW_OK);
    assert_int_equal(vw_rle_slice_builds(rle), 0);
    assert_memory_equal(ia->data, ib->data, (size_t)48 * 48 * 3);
    /* the vw_rle's context's limit, the renderer's unlimited */
    vw_ctx_set_max_memory(tight, 0);
    vw_ctx_set_max_memory(ctx, vw_ctx_memory_in_use(ctx) + 20000);
    assert_int_equal(vw_shearwarp_render(free_sw, ib, &v, NULL), VW_OK);
    assert_int_equal(vw_ctx_status(tight), VW_OK);
    assert_int_equal(vw_ctx_status(ctx), VW_OK);
    assert_int_equal(vw_rle_slice_builds(rle), 0);
    assert_int_equal(vw_shearwarp_slice_bytes(free_sw), 0);
    assert_memory_equal(ia->data, ib->data, (size_t)48 * 48 * 3);
    /* built by a renderer on the vw_rle's context, unlimited now */
    vw_ctx_set_max_memory(ctx, 0);
    vw_shearwarp *own;
    assert_int_equal(vw_shearwarp_new(ctx, &own, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_slices(own, 0), VW_OK);
    assert_int_equal(vw_shearwarp_render(own, ia, &v, NULL), VW_OK);
    assert_int_equal(vw_rle_slice_builds(rle), 1);
    /* and used by the one with the tight limit (a new setting tries
     * again), which allocates nothing for it */
    vw_ctx_set_max_memory(tight, vw_ctx_memory_in_use(tight) + 20000);
    assert_int_equal(vw_shearwarp_set_slices(t, 0), VW_OK);
    size_t count = vw_ctx_alloc_count(tight);
    assert_int_equal(vw_shearwarp_render(t, ib, &v, NULL), VW_OK);
    assert_int_equal(vw_ctx_alloc_count(tight), count);
    assert_int_equal(vw_rle_slice_builds(rle), 1);
    assert_int_equal(vw_shearwarp_slice_bytes(t), vw_shearwarp_slice_bytes(own));
    assert_true(vw_shearwarp_slice_bytes(t) > 0);
    assert_memory_equal(ia->data, ib->data, (size_t)48 * 48 * 3);
    vw_image_free(ia);
    vw_image_free(ib);
    vw_shearwarp_free(off);
    vw_shearwarp_free(t);
    vw_shearwarp_free(free_sw);
    vw_shearwarp_free(own);
    vw_rle_free(rle);
    vw_classified_free(cv);
    vw_ctx_free(tight);
    vw_ctx_free(ctx);
}

/* The renderer object and the tool pass the setting on. */
static void test_renderer_and_cli(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 20, 20, 20 };
    double sp[3] = { 1, 1, 1 };
    vw_classified *cv = shell(ctx, dim, sp, 1, 0, 1.5);
    vw_renderer_opts ro;
    vw_renderer_opts_init(&ro);
    assert_int_equal(ro.slices, 1); /* off by default */
    vw_renderer *r;
    ro.slices = VW_SLICES_MAX + 1;
    assert_int_not_equal(vw_renderer_new(ctx, &r, VW_RENDERER_SHEARWARP, &ro, cv), VW_OK);
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = 32;
    v.azimuth = 45;
    v.elevation = 35;
    vw_image *ia, *ib;
    assert_int_equal(vw_image_new(ctx, &ia, 32, 32, 1, 8), VW_OK);
    assert_int_equal(vw_image_new(ctx, &ib, 32, 32, 1, 8), VW_OK);
    ro.slices = 1;
    assert_int_equal(vw_renderer_new(ctx, &r, VW_RENDERER_SHEARWARP, &ro, cv), VW_OK);
    assert_int_equal(vw_renderer_render(r, ia, &v), VW_OK);
    vw_renderer_free(r);
    ro.slices = 0;
    assert_int_equal(vw_renderer_new(ctx, &r, VW_RENDERER_SHEARWARP, &ro, cv), VW_OK);
    assert_int_equal(vw_renderer_render(r, ib, &v), VW_OK);
    vw_renderer_free(r);
    assert_memory_not_equal(ia->data, ib->data, (size_t)32 * 32);
    vw_image_free(ia);
    vw_image_free(ib);
    vw_classified_free(cv);
    vw_ctx_free(ctx);

    char *err = NULL;
    assert_int_equal(tu_run(NULL, &err, "render '%s' --slices 9 -o '%s'", tu_data("1C3W_10.mrc"),
                            tu_tmp("s.png")), 2);
    assert_non_null(strstr(err, "--slices '9'"));
    free(err);
    const char *views[] = { "--azimuth 10", "--azimuth 45 --elevation 35" };
    for (int n = 0; n < 2; n++) {
        char a[600], b[600];
        snprintf(a, sizeof a, "%s", tu_tmp("auto.png"));
        snprintf(b, sizeof b, "%s", tu_tmp("off.png"));
        assert_int_equal(tu_run(NULL, NULL, "render '%s' --size 64 %s --slices auto -o '%s'",
                                tu_data("1C3W_10.mrc"), views[n], a), 0);
        assert_int_equal(tu_run(NULL, NULL, "render '%s' --size 64 %s --slices off -o '%s'",
                                tu_data("1C3W_10.mrc"), views[n], b), 0);
        /* the near-axis view's files are identical, the oblique one's not */
        size_t na, nb;
        unsigned char *da = tu_slurp(a, &na), *db = tu_slurp(b, &nb);
        assert_int_equal(na == nb && memcmp(da, db, na) == 0, n == 0);
        free(da);
        free(db);
    }
}

/* rotate with the automatic slices: the same stream for one job of one
 * thread and for two jobs of one or two threads each (the jobs share the
 * denser encodings), and not the stream without slices. */
static void test_rotate_jobs(void **state)
{
    (void)state;
    const char *runs[] = { "--jobs 1 --threads 1 --slices auto",
                           "--jobs 2 --threads 2 --slices auto",
                           "--jobs 2 --threads 4 --slices auto",
                           "--jobs 2 --threads 2 --slices off" };
    unsigned char *first = NULL;
    size_t nfirst = 0;
    for (int n = 0; n < 4; n++) {
        char path[600];
        snprintf(path, sizeof path, "%s", tu_tmp("turn.raw"));
        assert_int_equal(tu_run(NULL, NULL, "rotate '%s' --size 48 --elevation 30 --frames 12 "
                                "%s --raw -o - > '%s'; (exit $?)", tu_data("1C3W_10.mrc"),
                                runs[n], path), 0);
        size_t nb;
        unsigned char *b = tu_slurp(path, &nb);
        assert_int_equal(nb, (size_t)12 * 48 * 48);
        if (!first) {
            first = b;
            nfirst = nb;
            continue;
        }
        assert_int_equal(nb, nfirst);
        assert_int_equal(memcmp(first, b, nb) == 0, n < 3);
        free(b);
    }
    free(first);
}

/* The automatic rule measures the sample spacing along the rays in
 * physical units, over the smallest voxel spacing (the ray caster's
 * step): for cubic voxels (any size) it picks what the rule in voxel index
 * units, sqrt(1 + si^2 + sj^2) > 1.2, picks, at every view; the ratio is
 * the factorization's sample length over that spacing for any voxels. */
static void test_rule_cubic_as_index_units(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 30, 22, 17 };
    const double sizes[] = { 1, 0.39, 2.5 };
    const double aniso[][3] = { { 1, 1, 1.3 }, { 0.45, 0.39, 0.46 }, { 0.57, 0.57, 5 } };
    srand(7);
    int obliques = 0;
    for (int n = 0; n < 2000; n++) {
        vw_view v;
        vw_view_init(&v);
        v.width = v.height = 64;
        v.azimuth = 360.0 * rand() / RAND_MAX;
        v.elevation = 180.0 * rand() / RAND_MAX - 90;
        v.roll = 30.0 * rand() / RAND_MAX;
        double sp[3];
        for (int a = 0; a < 3; a++)
            sp[a] = sizes[n % 3];
        vw_factor f = factor_of(ctx, &v, dim, sp);
        double q = sqrt(1.0 + f.si * f.si + f.sj * f.sj);
        int m = q > VW__SLICES_BOUND ? 2 : 1; /* ceil(sqrt(3) / 1.2) = 2 */
        assert_int_equal(vw__slices_pick(0, &f, sp), m);
        assert_true(vw__slices_ratio(&f, sp) == q);
        obliques += m > 1;
        const double *as = aniso[n % 3];
        f = factor_of(ctx, &v, dim, as);
        assert_true(fabs(vw__slices_ratio(&f, as) - f.sample_length / vw__spacing_min(as)) <
                    1e-12);
    }
    assert_true(obliques > 300 && obliques < 1700);
    vw_ctx_free(ctx);
}

/* An anisotropic volume (slices 1.3 times its pixels' spacing, as
 * brainsmall's) seen 20 degrees off its slice axis: in voxel index units
 * the rays step 1.11 voxels, below the bound, but 1.38 finest spacings
 * physically, so the automatic setting renders it with slices (an image
 * other than without them, nearer the converged ray caster); seen along
 * the axis it still gets them (1.3), and the cubic volume of the same
 * voxels does not. */
static void test_rule_anisotropic(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_threads(ctx, 1);
    size_t dim[3] = { 28, 28, 22 };
    double sp[3] = { 1, 1, 1.3 };
    on_off r = on_off_new(ctx, dim, sp);
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = 64;
    v.elevation = 70; /* 20 degrees off z */
    vw_factor f = factor_of(ctx, &v, dim, sp);
    assert_int_equal(f.axis, 2);
    assert_true(sqrt(1 + f.si * f.si + f.sj * f.sj) < VW__SLICES_BOUND);
    assert_true(vw__slices_ratio(&f, sp) > VW__SLICES_BOUND);
    vw_render_opts o;
    vw_render_opts_init(&o);
    assert_int_equal(vw_shearwarp_render(r.on, r.ia, &v, &o), VW_OK);
    assert_int_equal(vw_shearwarp_render(r.off, r.ib, &v, &o), VW_OK);
    assert_true(vw_shearwarp_slice_bytes(r.on) > 0);
    assert_memory_not_equal(r.ia->data, r.ib->data, (size_t)64 * 64);
    o.step = 0.125;
    assert_int_equal(vw_raycast(ctx, r.ir, r.cv, &v, &o), VW_OK);
    assert_true(psnr(ctx, r.ia, r.ir) > psnr(ctx, r.ib, r.ir));
    v.elevation = 90;
    f = factor_of(ctx, &v, dim, sp);
    assert_int_equal(vw__slices_pick(0, &f, sp), 2);
    double cube[3] = { 1, 1, 1 };
    f = factor_of(ctx, &v, dim, cube);
    assert_int_equal(vw__slices_pick(0, &f, cube), 1);
    on_off_free(&r);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_encoding_gray),
        cmocka_unit_test(test_encoding_rgb_threshold),
        cmocka_unit_test(test_encoding_lit),
        cmocka_unit_test(test_is_dense_volume),
        cmocka_unit_test(test_oblique_nearer_the_reference),
        cmocka_unit_test(test_rule_and_memory),
        cmocka_unit_test(test_rule_cubic_as_index_units),
        cmocka_unit_test(test_rule_anisotropic),
        cmocka_unit_test(test_no_memory_for_slices),
        cmocka_unit_test(test_renderer_and_cli),
        cmocka_unit_test(test_shared_between_renderers),
        cmocka_unit_test(test_shared_at_once),
        cmocka_unit_test(test_limit_of_each_context),
        cmocka_unit_test(test_rotate_jobs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
