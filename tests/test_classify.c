/* test_classify.c - equations 3 and 4, the ramp product, the combination
 * rule, the transition thickness on a ramp and the lookup-table path. */
#include "testutil.h"

#include "pipeline.h"

#include <math.h>
#include <string.h>

#define NEAR(a, b, tol) assert_true(fabs((a) - (b)) <= (tol))

static vw_iso make_iso(double v, double a, double r)
{
    vw_iso s = { v, VW_UNIT_WINDOW, a, r, { 1, 1, 1 } };
    return s;
}

static void test_eq3_cases(void **state)
{
    (void)state;
    vw_transfer t;
    double a, c[3];
    vw_transfer_init(&t);
    t.gradient_max = 1;
    t.iso[t.niso++] = make_iso(0.5, 0.8, 2);
    vw_transfer_eval(&t, 0.5, 0.1, &a, c);   /* at the isovalue */
    NEAR(a, 0.8, 1e-12);
    vw_transfer_eval(&t, 0.55, 0.1, &a, c);  /* inside: 0.8 (1 - 0.05 / 0.2) */
    NEAR(a, 0.6, 1e-12);
    vw_transfer_eval(&t, 0.45, 0.1, &a, c);  /* the other side */
    NEAR(a, 0.6, 1e-12);
    vw_transfer_eval(&t, 0.75, 0.1, &a, c);  /* outside: 0.25 > r |grad| */
    NEAR(a, 0.0, 0);
    vw_transfer_eval(&t, 0.5, 0.0, &a, c);   /* zero gradient at f_v */
    NEAR(a, 0.8, 1e-12);
    vw_transfer_eval(&t, 0.51, 0.0, &a, c);  /* zero gradient elsewhere */
    NEAR(a, 0.0, 0);
}

static void test_combination_rule(void **state)
{
    (void)state;
    vw_transfer t;
    double a, c[3];
    vw_transfer_init(&t);
    t.gradient_max = 1;
    t.iso[0] = make_iso(0.5, 0.8, 2);
    t.iso[1] = make_iso(0.6, 0.5, 2);
    t.iso[0].color[1] = t.iso[0].color[2] = 0;   /* red */
    t.iso[1].color[0] = t.iso[1].color[1] = 0;   /* blue */
    t.niso = 2;
    /* f = 0.55, |grad| = 0.1: a1 = 0.8 * 0.75 = 0.6, a2 = 0.5 * 0.75 = 0.375 */
    vw_transfer_eval(&t, 0.55, 0.1, &a, c);
    NEAR(a, 1 - (1 - 0.6) * (1 - 0.375), 1e-12);
    NEAR(c[0], 0.6 / 0.975, 1e-12);
    NEAR(c[2], 0.375 / 0.975, 1e-12);
    NEAR(c[1], 0, 1e-12);
}

static void test_eq4_at_and_between_tissues(void **state)
{
    (void)state;
    vw_transfer in, t;
    vw_prep_info info = { 0, 1, 0, 1 };
    double a, c[3];
    vw_transfer_init(&in);
    /* given out of order: resolve sorts them */
    vw_tissue t3 = { 1.0, VW_UNIT_WINDOW, 0.5, { 0, 0, 1 } };
    vw_tissue t1 = { 0.2, VW_UNIT_WINDOW, 0.0, { 1, 0, 0 } };
    vw_tissue t2 = { 0.6, VW_UNIT_WINDOW, 1.0, { 0, 1, 0 } };
    in.tissue[0] = t3;
    in.tissue[1] = t1;
    in.tissue[2] = t2;
    in.ntissue = 3;
    in.gradient_max = 0.4;
    assert_int_equal(vw_transfer_resolve(NULL, &t, &in, &info), VW_OK);
    assert_true(t.tissue[0].value == 0.2 && t.tissue[2].value == 1.0);
    vw_transfer_eval(&t, 0.6, 0.4, &a, c);   /* at tissue 2, G = 1 */
    NEAR(a, 1.0, 1e-12);
    NEAR(c[1], 1.0, 1e-12);
    vw_transfer_eval(&t, 0.4, 0.2, &a, c);   /* halfway 1-2, G = 0.5 */
    NEAR(a, 0.5 * (1.0 * 0.5 + 0.0 * 0.5), 1e-12);
    NEAR(c[0], 0.5, 1e-12);
    NEAR(c[1], 0.5, 1e-12);
    vw_transfer_eval(&t, 0.8, 0.8, &a, c);   /* halfway 2-3, G clamped to 1 */
    NEAR(a, 0.75, 1e-12);
    vw_transfer_eval(&t, 0.1, 0.4, &a, c);   /* below the first tissue */
    NEAR(a, 0.0, 0);
}

static void test_ramp_product(void **state)
{
    (void)state;
    vw_transfer t;
    double a, c[3];
    vw_transfer_init(&t);
    t.nopacity = 2;
    t.opacity_x[0] = 0.2; t.opacity_a[0] = 0;
    t.opacity_x[1] = 0.6; t.opacity_a[1] = 0.8;
    t.ngradient = 2;
    t.gradient_x[0] = 0; t.gradient_a[0] = 0;
    t.gradient_x[1] = 0.5; t.gradient_a[1] = 1;
    t.gradient_max = 0.2;
    /* f = 0.5 -> 0.6; |grad| 0.03 -> G 0.15 -> 0.3: product 0.18 */
    vw_transfer_eval(&t, 0.5, 0.03, &a, c);
    NEAR(a, 0.18, 1e-12);
    vw_transfer_eval(&t, 0.9, 1.0, &a, c);   /* beyond both ends */
    NEAR(a, 0.8, 1e-12);
    NEAR(c[0], 1.0, 1e-12);
}

static void test_units_resolve(void **state)
{
    (void)state;
    vw_transfer in, t;
    vw_prep_info info = { -1000, 2000, 10, 100 };
    vw_transfer_init(&in);
    in.iso[0] = make_iso(500, 1, 1);
    in.iso[0].unit = VW_UNIT_DATA;
    in.iso[1] = make_iso(2, 1, 1);
    in.iso[1].unit = VW_UNIT_SIGMA;
    in.niso = 2;
    assert_int_equal(vw_transfer_resolve(NULL, &t, &in, &info), VW_OK);
    NEAR(t.iso[0].value, 0.5, 1e-12);
    NEAR(t.iso[1].value, (10 + 200 + 1000) / 3000.0, 1e-12);
    vw_ctx *ctx = vw_ctx_new(NULL);
    in.iso[0].alpha = 1.5;
    assert_int_equal(vw_transfer_resolve(ctx, &t, &in, &info), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "isovalue 1"));
    vw_ctx_free(ctx);
}

/* The classified opacities along x of a ramp phantom (f = i / 64) with one
 * isovalue at f = 0.5 (voxel 32), alpha_v = 1: a triangle of half-width r
 * voxels.  Returns the sum of the samples (= r for an integer r) and in
 * *next the opacity one voxel from the center, 1 - 1/r. */
static double measured_thickness(double r, int use_lut, double *next, size_t n)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *ramp, *f1;
    vw_prep_info info;
    vw_prep_opts po;
    assert_int_equal(vw_phantom(ctx, &ramp, "ramp", n), VW_OK);
    vw_prep_opts_init(&po);
    po.window_mode = VW_WINDOW_VALUE;
    po.window[0] = 0;
    po.window[1] = 1;
    assert_int_equal(vw_prep(ctx, &f1, &info, ramp, &po), VW_OK);
    vw_transfer t;
    vw_transfer_init(&t);
    t.iso[t.niso++] = make_iso(0.5, 1.0, r);
    t.gradient_max = 1;
    double sum = 0;
    if (use_lut) {
        vw_shading sh;
        vw_shaded *s;
        vw_classified *cv = NULL;
        vw_shading_init(&sh);
        assert_int_equal(vw_shaded_new(ctx, &s, f1, &info, &sh, 1), VW_OK);
        assert_int_equal(vw_shaded_classify(ctx, &cv, s, &t, 0), VW_OK);
        for (size_t i = 0; i < n; i++) /* row j = 5, k = 7 */
        {
            double a = cv->data[2 * ((7 * n + 5) * n + i) + 1] / 255.0;
            sum += a;
            if (i == n / 2 + 1)
                *next = a;
        }
        vw_classified_free(cv);
        vw_shaded_free(s);
    } else {
        for (size_t i = 0; i < n; i++) {
            double g[3], a, c[3], f = ((float *)f1->data)[(7 * n + 5) * n + i];
            vw_gradient_at(f1, i, 5, 7, g);
            vw_transfer_eval(&t, f, sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]), &a, c);
            sum += a;
            if (i == n / 2 + 1)
                *next = a;
        }
    }
    vw_volume_free(f1);
    vw_volume_free(ramp);
    vw_ctx_free(ctx);
    return sum;
}

static void test_transition_thickness_equals_r(void **state)
{
    (void)state;
    double a1;
    NEAR(measured_thickness(3, 0, &a1, 65), 3, 1e-5);
    NEAR(measured_thickness(2, 0, &a1, 65), 2, 1e-5);
    measured_thickness(1.5, 0, &a1, 65);
    NEAR(1 / (1 - a1), 1.5, 1e-5);
    /* Through the table, on a ramp of 1/16 per voxel.  Each sample's error
     * is at most (|df| + |df_v|) / (r g) + (relative error of q_g) +
     * 0.5/255, with |df| <= 1/510 (voxwarp.h), over 2r + 1 samples. */
    double g = 1.0 / 16, qg = round(255 * sqrt(g)) / 255;
    for (double r = 2; r <= 3; r++) {
        double per = (2.0 / 510) / (r * g) + fabs(qg * qg - g) / g + 0.5 / 255;
        NEAR(measured_thickness(r, 1, &a1, 17), r, (2 * r + 1) * per);
    }
}

static double ramp_slope(int n, const double *x, const double *a)
{
    double s = 0;
    for (int i = 1; i < n; i++)
        s = fmax(s, fabs(a[i] - a[i - 1]) / (x[i] - x[i - 1]));
    return s;
}

/* Every voxel of a Marschner-Lobb volume: table opacity vs the direct
 * formula at the exact value and gradient, within the error the
 * quantization allows: 0.5/255 (8-bit opacity) + slope_f |df| +
 * slope_g |dg|, with df, dg the documented quantization of each voxel. */
static void test_lut_agrees_with_direct_formula(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *ml, *f1;
    vw_prep_info info;
    vw_prep_opts po;
    vw_prep_opts_init(&po);
    po.window_mode = VW_WINDOW_VALUE;
    po.window[1] = 1;
    assert_int_equal(vw_phantom(ctx, &ml, "ml", 32), VW_OK);
    assert_int_equal(vw_prep(ctx, &f1, &info, ml, &po), VW_OK);
    vw_transfer t;
    vw_transfer_init(&t);
    t.nopacity = 3;
    t.opacity_x[0] = 0.3; t.opacity_a[0] = 0;
    t.opacity_x[1] = 0.5; t.opacity_a[1] = 0.9;
    t.opacity_x[2] = 0.8; t.opacity_a[2] = 0.4;
    t.ngradient = 2;
    t.gradient_x[0] = 0.0; t.gradient_a[0] = 0.1;
    t.gradient_x[1] = 0.6; t.gradient_a[1] = 1.0;
    t.gradient_max = 0.2;
    vw_shading sh;
    vw_shaded *s;
    vw_classified *cv = NULL;
    vw_shading_init(&sh);
    assert_int_equal(vw_shaded_new(ctx, &s, f1, &info, &sh, 1), VW_OK);
    assert_int_equal(vw_shaded_classify(ctx, &cv, s, &t, 0), VW_OK);
    double sf = ramp_slope(3, t.opacity_x, t.opacity_a);
    double sg = ramp_slope(2, t.gradient_x, t.gradient_a) / t.gradient_max;
    double worst = 0;
    for (size_t k = 0; k < 32; k++)
        for (size_t j = 0; j < 32; j++)
            for (size_t i = 0; i < 32; i++) {
                size_t n = (k * 32 + j) * 32 + i;
                double f = ((float *)f1->data)[n], g3[3], a, c[3];
                vw_gradient_at(f1, i, j, k, g3);
                double g = sqrt(g3[0] * g3[0] + g3[1] * g3[1] + g3[2] * g3[2]);
                vw_transfer_eval(&t, f, g, &a, c);
                double qf = round(255 * f) / 255, qg = round(255 * sqrt(fmin(g, 1))) / 255;
                double bound = 0.5 / 255 + sf * fabs(f - qf) + sg * fabs(g - qg * qg) + 1e-4;
                double err = fabs(cv->data[2 * n + 1] / 255.0 - a);
                worst = fmax(worst, err);
                if (err > bound)
                    fail_msg("voxel %zu,%zu,%zu: table %g direct %g bound %g", i, j, k,
                             cv->data[2 * n + 1] / 255.0, a, bound);
            }
    assert_true(worst > 0);  /* the comparison saw quantization */
    vw_classified_free(cv);
    vw_shaded_free(s);
    vw_volume_free(f1);
    vw_volume_free(ml);
    vw_ctx_free(ctx);
}

/* Reclassifying in place: a second transfer function on the same store
 * gives the same volume as classifying from scratch, with no allocation of
 * a new classified volume. */
static void test_reclassify_in_place(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v, *f1;
    vw_prep_info info;
    vw_prep_opts po;
    vw_prep_opts_init(&po);
    assert_int_equal(vw_phantom(ctx, &v, "shells", 24), VW_OK);
    assert_int_equal(vw_prep(ctx, &f1, &info, v, &po), VW_OK);
    vw_shading sh;
    vw_shaded *s;
    vw_shading_init(&sh);
    assert_int_equal(vw_shaded_new(ctx, &s, f1, &info, &sh, 3), VW_OK);
    vw_transfer t1, t2;
    vw_transfer_init(&t1);
    t1.iso[t1.niso++] = make_iso(0.5, 1, 1);
    vw_transfer_init(&t2);
    t2.iso[t2.niso++] = make_iso(0.2, 0.5, 2);
    t2.iso[0].color[0] = 0;
    vw_classified *a = NULL, *b = NULL;
    assert_int_equal(vw_shaded_classify(ctx, &a, s, &t1, 0), VW_OK);
    vw_classified *keep = a;
    assert_int_equal(vw_shaded_classify(ctx, &a, s, &t2, 0), VW_OK);
    assert_ptr_equal(a, keep);
    assert_int_equal(vw_shaded_classify(ctx, &b, s, &t2, 0), VW_OK);
    assert_memory_equal(a->data, b->data, 24 * 24 * 24 * 4);
    vw_classified_free(a);
    vw_classified_free(b);
    vw_shaded_free(s);
    vw_volume_free(f1);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* vw_classify_volume refuses what it cannot read, with VW_ERR_ARG and the
 * message in the context, and leaves *out NULL (a missing pointer used to
 * be dereferenced, a volume without data read). */
static void test_classify_volume_checks_arguments(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    vw_params p;
    vw_params_init(&p);
    assert_int_equal(vw_phantom(ctx, &v, "sphere", 8), VW_OK);
    vw_classified *cv = (vw_classified *)&p;
    assert_int_equal(vw_classify_volume(ctx, &cv, NULL, &p), VW_ERR_ARG);
    assert_null(cv);
    assert_non_null(strstr(vw_ctx_error(ctx), "classifying: no volume"));
    cv = (vw_classified *)&p;
    assert_int_equal(vw_classify_volume(ctx, &cv, v, NULL), VW_ERR_ARG);
    assert_null(cv);
    assert_non_null(strstr(vw_ctx_error(ctx), "no parameters"));
    assert_int_equal(vw_classify_volume(ctx, NULL, v, &p), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "classifying: no place for the result"));
    assert_int_equal(vw_classify_volume(NULL, &cv, v, &p), VW_ERR_ARG);
    vw_volume bad = *v;
    bad.data = NULL;
    assert_int_equal(vw_classify_volume(ctx, &cv, &bad, &p), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "no data"));
    bad = *v;
    bad.type = (vw_type)0;
    assert_int_equal(vw_classify_volume(ctx, &cv, &bad, &p), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "unknown type"));
    bad = *v;
    bad.dim[1] = 0;
    assert_int_equal(vw_classify_volume(ctx, &cv, &bad, &p), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "empty axis"));
    assert_null(cv);
    /* a bad parameter is reported by the check of its own part */
    p.color = 2;
    assert_int_equal(vw_classify_volume(ctx, &cv, v, &p), VW_ERR_ARG);
    assert_null(cv);
    assert_non_null(strstr(vw_ctx_error(ctx), "color must be 1"));
    vw_params_init(&p);
    p.blur_opacity = -1;
    assert_int_equal(vw_classify_volume(ctx, &cv, v, &p), VW_ERR_ARG);
    assert_null(cv);
    assert_non_null(strstr(vw_ctx_error(ctx), "opacity blur"));
    /* and the same arguments are fine once they are right */
    vw_params_init(&p);
    assert_int_equal(vw_classify_volume(ctx, &cv, v, &p), VW_OK);
    assert_non_null(cv);
    vw_classified_free(cv);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_opacity_blur_keeps_colors(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    vw_params p;
    vw_params_init(&p);
    assert_int_equal(vw_phantom(ctx, &v, "sphere", 24), VW_OK);
    vw_classified *a, *b;
    assert_int_equal(vw_classify_volume(ctx, &a, v, &p), VW_OK);
    p.blur_opacity = 1.5;
    assert_int_equal(vw_classify_volume(ctx, &b, v, &p), VW_OK);
    size_t n = 24 * 24 * 24, diff = 0;
    for (size_t i = 0; i < n; i++) {
        assert_int_equal(a->data[2 * i], b->data[2 * i]);
        diff += a->data[2 * i + 1] != b->data[2 * i + 1];
    }
    assert_true(diff > n / 10);
    vw_classified_free(a);
    vw_classified_free(b);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_default_classification_shows_sphere(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    vw_params p;
    vw_params_init(&p);
    assert_int_equal(vw_phantom(ctx, &v, "sphere", 32), VW_OK);
    vw_classified *cv;
    assert_int_equal(vw_classify_volume(ctx, &cv, v, &p), VW_OK);
    /* the edge along +x at radius 0.6 (i about 25) is opaque-ish, the
     * homogeneous center and the empty corner are transparent */
    uint8_t amax = 0;
    for (size_t i = 16; i < 32; i++)
        amax = cv->data[2 * ((16 * 32 + 16) * 32 + i) + 1] > amax
                   ? cv->data[2 * ((16 * 32 + 16) * 32 + i) + 1] : amax;
    assert_true(amax > 128);
    assert_int_equal(cv->data[2 * ((16 * 32 + 16) * 32 + 16) + 1], 0);
    assert_int_equal(cv->data[1], 0);
    vw_classified_free(cv);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* Every allocation of the precompute failing in turn: a clean error, no
 * leak (memory in use back to zero), then success with enough memory. */
static void test_memory_limit_failures_are_clean(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    vw_params p;
    vw_params_init(&p);
    p.prep.blur = 1;
    p.blur_opacity = 1;
    p.color = 3;
    assert_int_equal(vw_phantom(ctx, &v, "sphere", 16), VW_OK);
    size_t base = vw_ctx_memory_in_use(ctx);
    int ok = 0;
    for (size_t limit = base + 1024; limit < base + (4u << 20) && !ok; limit += 4096) {
        vw_classified *cv = NULL;
        vw_ctx_set_max_memory(ctx, limit);
        int st = vw_classify_volume(ctx, &cv, v, &p);
        if (st == VW_OK) {
            ok = 1;
            vw_classified_free(cv);
        } else {
            assert_int_equal(st, VW_ERR_LIMIT);
            assert_null(cv);
        }
        assert_int_equal(vw_ctx_memory_in_use(ctx), base);
    }
    assert_true(ok);
    vw_ctx_set_max_memory(ctx, 0);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_presets(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_params p;
    int n = 0;
    for (; vw_preset_name(n); n++) {
        vw_params_init(&p);
        assert_int_equal(vw_preset_apply(ctx, &p, vw_preset_name(n)), VW_OK);
        assert_non_null(vw_preset_summary(n));
        assert_true(p.transfer.niso + p.transfer.ntissue + p.transfer.nopacity > 0);
    }
    assert_int_equal(n, 6);
    assert_int_equal(vw_preset_apply(ctx, &p, "ct-lung"), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "ct-skin-bone"));
    vw_ctx_free(ctx);
}

/* The table reference of section 5.1 (SIMD where the target has it):
 * color byte = min(255, (K S + 128) >> 8), alpha byte = the cell's, for
 * every K up to 65535 (the fixed-point range) and every S, gray and RGB,
 * with a span length that leaves a tail. */
static void test_table_map_formula(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    enum { N = 1027 };
    uint32_t *lut1 = test_malloc(65536 * sizeof *lut1);
    uint64_t *lut3 = test_malloc(65536 * sizeof *lut3);
    uint16_t vg[N];
    uint8_t S[3 * N], o[4 * N];
    unsigned seed = 99;
    for (size_t c = 0; c < 65536; c++) {
        seed = seed * 1103515245u + 12345u;
        uint32_t K = c < 256 ? 65535 - (uint32_t)c : (seed >> 4) & 0xffff;
        lut1[c] = K << 8 | (uint32_t)(c & 0xff);
        lut3[c] = (uint64_t)(K ^ 0x5555) << 40 | (uint64_t)(K >> 1) << 24 | (uint64_t)K << 8 |
                  (c * 7 & 0xff);
    }
    for (int i = 0; i < N; i++) {
        seed = seed * 1103515245u + 12345u;
        vg[i] = (uint16_t)(i < 256 ? i : (int)(seed >> 8));
        for (int c = 0; c < 3; c++)
            S[3 * i + c] = (uint8_t)(i < 256 ? 255 - c : (int)(seed >> (c + 3)));
    }
    for (int mode = 0; mode < 3; mode++) {
        vw__ctable t = { .lut1 = mode == 0 ? lut1 : NULL, .lut3 = mode ? lut3 : NULL,
                         .nshade = mode == 2 ? 3 : 1 };
        vw__classify_span(&t, vg, S, N, o);
        int vb = mode ? 4 : 2, nc = mode ? 3 : 1;
        for (int i = 0; i < N; i++) {
            uint64_t x = mode ? lut3[vg[i]] : lut1[vg[i]];
            for (int c = 0; c < nc; c++) {
                uint32_t K = (uint32_t)(x >> (8 + 16 * c)) & 0xffff;
                uint32_t s = S[mode == 2 ? 3 * i + c : mode ? i : i];
                uint32_t want = (K * s + 128) >> 8;
                assert_int_equal(o[vb * i + c], want > 255 ? 255 : want);
            }
            assert_int_equal(o[vb * i + nc], x & 0xff);
        }
    }
    test_free(lut1);
    test_free(lut3);
    vw_ctx_free(ctx);
}

/* A table whose rows are 0 below zero_g (as vw__ctable_new makes them)
 * maps through the zero_g shortcut to exactly the formula's bytes: runs of
 * voxels all in zero cells (the SIMD groups of 4, 2 and 1 voxels), zero
 * cells next to nonzero ones, and cells just at the boundary. */
static void test_table_map_zero_rows(void **state)
{
    (void)state;
    enum { N = 1031 };
    uint32_t *lut1 = test_malloc(65536 * sizeof *lut1);
    uint64_t *lut3 = test_malloc(65536 * sizeof *lut3);
    uint16_t vg[N];
    uint8_t S[3 * N], o[4 * N];
    vw__ctable t;
    memset(&t, 0, sizeof t);
    unsigned seed = 7;
    for (int qf = 0; qf < 256; qf++)
        t.zero_g[qf] = (uint16_t)(qf % 5 == 0 ? 256 : qf % 5 == 1 ? 0 : qf);
    for (size_t c = 0; c < 65536; c++) {
        seed = seed * 1103515245u + 12345u;
        int zero = (c & 255) < t.zero_g[c >> 8];
        uint32_t K = (seed >> 4) & 0xffff;
        lut1[c] = zero ? 0 : K << 8 | (uint32_t)((c * 3 + 1) & 0xff);
        lut3[c] = zero ? 0 : (uint64_t)(K ^ 0x5555) << 40 | (uint64_t)(K >> 1) << 24 |
                             (uint64_t)K << 8 | ((c * 7 + 1) & 0xff);
    }
    for (int i = 0; i < N; i++) {
        seed = seed * 1103515245u + 12345u;
        int qf = (int)(seed >> 8) & 255;
        if ((i / 9) % 3 == 0)
            qf = 5 * ((int)(seed >> 16) % 51); /* runs of zero rows */
        int g = t.zero_g[qf] > 255 ? 255 : t.zero_g[qf];
        /* around the boundary: g - 1 (zero), g (nonzero unless the row is) */
        int qg = (i / 9) % 3 == 1 ? (int)(seed >> 20) & 255 : g - (int)((seed >> 12) & 1);
        vg[i] = (uint16_t)(qf << 8 | (qg < 0 ? 0 : qg));
        for (int c = 0; c < 3; c++)
            S[3 * i + c] = (uint8_t)(seed >> (c + 3));
    }
    size_t zeros = 0;
    for (int mode = 0; mode < 3; mode++) {
        t.lut1 = mode == 0 ? lut1 : NULL;
        t.lut3 = mode ? lut3 : NULL;
        t.nshade = mode == 2 ? 3 : 1;
        memset(o, 0xee, sizeof o);
        vw__classify_span(&t, vg, S, N, o);
        int vb = mode ? 4 : 2, nc = mode ? 3 : 1;
        for (int i = 0; i < N; i++) {
            uint64_t x = mode ? lut3[vg[i]] : lut1[vg[i]];
            zeros += x == 0;
            for (int c = 0; c < nc; c++) {
                uint32_t K = (uint32_t)(x >> (8 + 16 * c)) & 0xffff;
                uint32_t s = S[mode == 2 ? 3 * i + c : i];
                uint32_t want = (K * s + 128) >> 8;
                assert_int_equal(o[vb * i + c], want > 255 ? 255 : want);
            }
            assert_int_equal(o[vb * i + nc], x & 0xff);
        }
    }
    assert_true(zeros > N && zeros < 2 * N); /* both kinds of cells occur */
    test_free(lut1);
    test_free(lut3);
}

/* vw__ctable_new's row summaries: zero_g is each row's first nonzero
 * cell; a row of values all in rows that are 0 throughout is recognized,
 * one voxel elsewhere is enough to not be; `dark` is set only by a color
 * 0 cell above zero_g (a black material), not by the 0 cells of zero_g. */
static void test_table_row_summaries(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_transfer tin, t;
    vw_transfer_init(&tin);
    tin.nopacity = 3;
    tin.opacity_unit = VW_UNIT_WINDOW;
    tin.opacity_x[0] = 0.2, tin.opacity_a[0] = 0;
    tin.opacity_x[1] = 0.5, tin.opacity_a[1] = 1;
    tin.opacity_x[2] = 0.8, tin.opacity_a[2] = 0;
    tin.ngradient = 2;
    tin.gradient_x[0] = 0.01, tin.gradient_a[0] = 0;
    tin.gradient_x[1] = 0.1, tin.gradient_a[1] = 1;
    tin.gradient_max = 1;
    for (int black = 0; black < 2; black++)
        for (int color = 1; color <= 3; color += 2) {
            for (int c = 0; c < 3; c++)
                tin.ramp_color[c] = black ? 0.0 : 0.5 + 0.2 * c;
            assert_int_equal(vw__transfer_prepare(ctx, &t, &tin, NULL, 0), VW_OK);
            vw__ctable tab;
            assert_int_equal(vw__ctable_new(ctx, &tab, &t, 1.5, color, 1), VW_OK);
            int empty_rows = 0;
            for (int qf = 0; qf < 256; qf++) {
                int first = 256;
                for (int qg = 255; qg >= 0; qg--) {
                    unsigned cell = (unsigned)(qf << 8 | qg);
                    if (color == 1 ? tab.lut1[cell] != 0 : tab.lut3[cell] != 0)
                        first = qg;
                }
                assert_int_equal(tab.zero_g[qf], first);
                empty_rows += first == 256;
            }
            assert_true(empty_rows > 80 && empty_rows < 200);
            assert_int_equal(tab.dark, black);
            float row[37];
            for (int i = 0; i < 37; i++)
                row[i] = (i % 2 ? 0.1f : 0.9f) + (float)i * 1e-3f; /* rows 0 throughout */
            assert_true(vw__ctable_row_zero(&tab, row, 37));
            row[36] = 0.4f; /* in the tail */
            assert_false(vw__ctable_row_zero(&tab, row, 37));
            assert_true(vw__ctable_row_zero(&tab, row, 36));
            for (int i = 0; i < 36; i++) { /* in each lane of a group of four */
                float keep = row[i];
                row[i] = 0.4f;
                assert_false(vw__ctable_row_zero(&tab, row, 36));
                row[i] = keep;
            }
            vw__ctable_free(ctx, &tab);
        }
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_eq3_cases),
        cmocka_unit_test(test_combination_rule),
        cmocka_unit_test(test_eq4_at_and_between_tissues),
        cmocka_unit_test(test_ramp_product),
        cmocka_unit_test(test_units_resolve),
        cmocka_unit_test(test_transition_thickness_equals_r),
        cmocka_unit_test(test_lut_agrees_with_direct_formula),
        cmocka_unit_test(test_reclassify_in_place),
        cmocka_unit_test(test_opacity_blur_keeps_colors),
        cmocka_unit_test(test_default_classification_shows_sphere),
        cmocka_unit_test(test_memory_limit_failures_are_clean),
        cmocka_unit_test(test_table_map_formula),
        cmocka_unit_test(test_table_map_zero_rows),
        cmocka_unit_test(test_table_row_summaries),
        cmocka_unit_test(test_presets),
        cmocka_unit_test(test_classify_volume_checks_arguments),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
