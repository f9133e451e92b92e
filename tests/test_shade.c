/* test_shade.c - equation 2 against hand-computed values, one- and
 * two-sided lighting, per-channel coefficients, and the fast per-voxel
 * path against the direct formula. */
#include "testutil.h"

#include "pipeline.h"

#include <math.h>
#include <string.h>

#define NEAR(a, b, tol) assert_true(fabs((a) - (b)) <= (tol))

static void test_eq2_by_hand(void **state)
{
    (void)state;
    vw_shading s;
    vw_shading_init(&s);
    for (int c = 0; c < 3; c++) {
        s.ambient[c] = 0.1;
        s.diffuse[c] = 0.6;
        s.specular[c] = 0.4;
    }
    s.shininess = 2;
    s.depth_cue[0] = 1;
    s.depth_cue[1] = 1;
    s.light[0] = 0; s.light[1] = 0; s.light[2] = 5;  /* not unit: normalized */
    s.viewer[0] = 0; s.viewer[1] = 0; s.viewer[2] = 1;
    double n[3] = { 0, 0.6, 0.8 }, S[3];
    /* H = (0,0,1); N.L = N.H = 0.8; 0.1 + (0.6*0.8 + 0.4*0.64) / (1 + 0.5) */
    vw_shade(&s, n, 0.5, S);
    NEAR(S[0], 0.1 + (0.48 + 0.256) / 1.5, 1e-12);
    /* light at 90 degrees to the viewer: L = (0,1,0), H = (0,1,1)/sqrt2 */
    s.light[1] = 1; s.light[2] = 0;
    vw_shade(&s, n, 0.0, S);
    double nh = (0.6 + 0.8) / sqrt(2.0);
    NEAR(S[1], 0.1 + 0.6 * 0.6 + 0.4 * nh * nh, 1e-12);
}

static void test_one_and_two_sided(void **state)
{
    (void)state;
    vw_shading s;
    vw_shading_init(&s);
    s.light[0] = 0; s.light[1] = 0; s.light[2] = 1;
    s.viewer[0] = 0; s.viewer[1] = 0; s.viewer[2] = 1;
    double back[3] = { 0, 0, -1 }, S[3];
    s.two_sided = 0;
    vw_shade(&s, back, 0, S);   /* N.L < 0: ambient only */
    NEAR(S[0], 0.15, 1e-12);
    s.two_sided = 1;            /* flipped toward the viewer: fully lit */
    vw_shade(&s, back, 0, S);
    NEAR(S[0], 0.15 + 0.7 + 0.3, 1e-12);
    double zero[3] = { 0, 0, 0 };
    vw_shade(&s, zero, 0, S);   /* no gradient: ambient only */
    NEAR(S[2], 0.15, 1e-12);
}

static void test_per_channel_coefficients(void **state)
{
    (void)state;
    vw_shading s;
    vw_shading_init(&s);
    s.ambient[0] = 0.5; s.ambient[1] = 0.0; s.ambient[2] = 0.2;
    s.diffuse[0] = 0.0; s.diffuse[1] = 1.0; s.diffuse[2] = 0.5;
    s.specular[0] = s.specular[1] = s.specular[2] = 0;
    s.light[0] = 0; s.light[1] = 0; s.light[2] = 1;
    s.viewer[0] = 0; s.viewer[1] = 0; s.viewer[2] = 1;
    double n[3] = { 0, 0.6, 0.8 }, S[3];
    vw_shade(&s, n, 0, S);
    NEAR(S[0], 0.5, 1e-12);
    NEAR(S[1], 0.8, 1e-12);
    NEAR(S[2], 0.2 + 0.4, 1e-12);
}

static void test_bad_coefficients_named(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_shading s;
    vw_shading_init(&s);
    assert_int_equal(vw_shading_check(ctx, &s), VW_OK);
    s.specular[1] = -1;
    assert_int_equal(vw_shading_check(ctx, &s), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "specular"));
    vw_shading_init(&s);
    s.light[0] = s.light[1] = s.light[2] = 0;
    assert_int_equal(vw_shading_check(ctx, &s), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "light"));
    vw_ctx_free(ctx);
}

/* Per voxel through the store and an opaque white classification, the
 * gray byte is S * 255 (shading bytes and color fixed point: within 2). */
static void test_fast_path_matches_eq2(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v, *f1;
    vw_prep_info info;
    vw_prep_opts po;
    vw_prep_opts_init(&po);
    po.window_mode = VW_WINDOW_VALUE;
    po.window[1] = 1;
    assert_int_equal(vw_phantom(ctx, &v, "ml", 24), VW_OK);
    assert_int_equal(vw_prep(ctx, &f1, &info, v, &po), VW_OK);
    vw_shading sh;
    vw_shading_init(&sh);
    sh.ambient[0] = sh.ambient[1] = sh.ambient[2] = 0.1;
    sh.diffuse[0] = sh.diffuse[1] = sh.diffuse[2] = 0.5;
    sh.specular[0] = sh.specular[1] = sh.specular[2] = 0.3;
    sh.depth_cue[1] = 0.5;
    sh.two_sided = 0;
    vw_shaded *s;
    assert_int_equal(vw_shaded_new(ctx, &s, f1, &info, &sh, 1), VW_OK);
    vw_transfer t;
    vw_transfer_init(&t);
    t.nopacity = 1;
    t.opacity_x[0] = 0;
    t.opacity_a[0] = 1;
    vw_classified *cv = NULL;
    assert_int_equal(vw_shaded_classify(ctx, &cv, s, &t, 0), VW_OK);
    /* depth: the viewer is at -y, so d = j / 23 */
    for (size_t k = 0; k < 24; k++)
        for (size_t j = 0; j < 24; j++)
            for (size_t i = 0; i < 24; i++) {
                double g[3], n[3] = { 0, 0, 0 }, S[3];
                vw_gradient_at(f1, i, j, k, g);
                double m = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
                for (int a = 0; a < 3 && m > 1e-9; a++)
                    n[a] = -g[a] / m;
                vw_shade(&sh, n, j / 23.0, S);
                double want = fmin(255, S[0] * 255);
                int got = cv->data[2 * ((k * 24 + j) * 24 + i)];
                if (fabs(got - want) > 2.0)
                    fail_msg("voxel %zu,%zu,%zu: %d, eq. 2 gives %g", i, j, k, got, want);
            }
    vw_classified_free(cv);
    vw_shaded_free(s);
    vw_volume_free(f1);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* The row kernel (SIMD where the target has it) gives the bytes of the
 * one-voxel-at-a-time reference for gradients of every kind: zero, tiny,
 * large (clamped q_g), facing toward and away from the viewer; with and
 * without depth cue, one- and two-sided, one and three shading bytes, and
 * a row length that leaves a tail. */
static void test_row_kernel_matches_reference(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    enum { NX = 103 };
    float gx[NX], gy[NX], gz[NX], row[NX];
    uint16_t vg[NX], vg_ref[NX];
    uint8_t out[3 * NX], out_ref[3 * NX];
    size_t hist[256], hist_ref[256], hist_only[4 * 256];
    unsigned seed = 12345;
    for (int i = 0; i < NX; i++) {
        float g[3];
        for (int a = 0; a < 3; a++) {
            seed = seed * 1103515245u + 12345u;
            g[a] = ((float)((seed >> 8) & 0xffff) / 65535.0f - 0.5f) * (i % 7 == 0 ? 4.0f : 1.0f);
        }
        if (i % 11 == 0)
            g[0] = g[1] = g[2] = 0.0f;         /* zero gradient */
        if (i % 13 == 0)
            g[0] = 1e-12f, g[1] = g[2] = 0.0f; /* below the zero threshold */
        gx[i] = g[0], gy[i] = g[1], gz[i] = g[2];
        row[i] = (float)i / (NX - 1);
    }
    size_t dim[3] = { NX, 9, 7 };
    double sp[3] = { 1, 2, 0.5 };
    for (int variant = 0; variant < 4; variant++) {
        vw_shading s;
        vw_shading_init(&s);
        s.depth_cue[1] = variant & 1 ? 2.0 : 0.0;
        s.two_sided = !(variant & 2);
        s.ambient[2] = 0.4; /* per-channel for RGB */
        for (int color = 1; color <= 3; color += 2) {
            vw__shader sd;
            assert_int_equal(vw__shader_init(ctx, &sd, &s, color, dim, sp), VW_OK);
            assert_int_equal(sd.nch, color);
            memset(hist, 0, sizeof hist);
            memset(hist_ref, 0, sizeof hist_ref);
            memset(hist_only, 0, sizeof hist_only);
            float drow = vw__shader_depth(&sd, 3, 2);
            vw__shade_row(&sd, gx, gy, gz, row, NX, drow, vg, out, hist, NULL);
            vw__shade_row_ref(&sd, gx, gy, gz, row, NX, drow, vg_ref, out_ref, hist_ref);
            vw__gradient_hist_row(gx, gy, gz, NX, hist_only);
            for (int q = 256; q < 4 * 256; q++)
                hist_only[q % 256] += hist_only[q];
            assert_memory_equal(vg, vg_ref, sizeof vg);
            assert_memory_equal(out, out_ref, (size_t)color * NX);
            assert_memory_equal(hist, hist_ref, sizeof hist);
            assert_memory_equal(hist_only, hist_ref, sizeof hist);
            assert_true(hist_ref[0] >= NX / 11 && hist_ref[255] > 0); /* the cases occur */
        }
    }
    vw_ctx_free(ctx);
}

/* With the table given, voxels whose cell is 0 by its row's zero_g (q_g
 * small, or a value whose whole row is 0) are not shaded and get q_g = 0
 * when their squared gradient is below zero_m2: the classified bytes are
 * those of the fully shaded row all the same, for gradients on both sides
 * of each row's threshold (one float step away included), in groups of
 * four all below it (the SIMD shortcut) and mixed, gray and RGB. */
static void test_zero_cells_classify_the_same(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    enum { NX = 4 * 300 + 3 };
    static float gx[NX], gy[NX], gz[NX], row[NX];
    static uint16_t vg[NX], vg_ref[NX];
    static uint8_t S[3 * NX], S_ref[3 * NX], o[4 * NX], o_ref[4 * NX];
    vw_transfer tin, t;
    vw_transfer_init(&tin);
    tin.nopacity = 2;
    tin.opacity_unit = VW_UNIT_WINDOW;
    tin.opacity_x[0] = 0.2, tin.opacity_a[0] = 0;
    tin.opacity_x[1] = 0.5, tin.opacity_a[1] = 1;
    tin.ngradient = 3;
    tin.gradient_x[0] = 0, tin.gradient_a[0] = 0;
    tin.gradient_x[1] = 0.02, tin.gradient_a[1] = 0;
    tin.gradient_x[2] = 0.1, tin.gradient_a[2] = 1;
    tin.gradient_max = 1;
    tin.ramp_color[0] = 1, tin.ramp_color[1] = 0.85, tin.ramp_color[2] = 0.7;
    assert_int_equal(vw__transfer_prepare(ctx, &t, &tin, NULL, 0), VW_OK);
    size_t dim[3] = { NX, 5, 5 };
    double sp[3] = { 1, 1, 1 };
    for (int color = 1; color <= 3; color += 2) {
        vw_shading s;
        vw_shading_init(&s);
        s.depth_cue[1] = color == 3 ? 1.5 : 0.0;
        s.ambient[2] = color == 3 ? 0.3 : s.ambient[0]; /* 3 shading bytes */
        vw__shader sd;
        assert_int_equal(vw__shader_init(ctx, &sd, &s, color, dim, sp), VW_OK);
        vw__ctable tab;
        assert_int_equal(vw__ctable_new(ctx, &tab, &t, sd.shade_max, color, sd.nch), VW_OK);
        unsigned seed = 4242;
        for (int i = 0; i < NX; i++) {
            seed = seed * 1103515245u + 12345u;
            int qf = (int)(seed >> 8) & 255;
            row[i] = (float)qf / 255.0f;
            float m2, lim = tab.zero_m2[qf];
            if (!(lim > 0) || isinf(lim))
                lim = 1e-3f;
            switch ((i / 4) % 4) {
            case 0: m2 = lim * 0.5f; break;                         /* all four below */
            case 1: m2 = nextafterf(lim, (i & 1) ? 0.0f : 1.0f); break; /* one step away */
            case 2: m2 = lim * (i & 1 ? 0.999f : 1.001f); break;
            default: m2 = (float)((seed >> 4) & 0xfff) / 40000.0f;  /* anything */
            }
            float g = sqrtf(m2);
            /* along a mixed direction, scaled to squared magnitude m2 */
            float d[3] = { 0.48f, -0.6f, 0.64f };
            gx[i] = g * d[(i + 0) % 3], gy[i] = g * d[(i + 1) % 3], gz[i] = g * d[(i + 2) % 3];
        }
        float drow = vw__shader_depth(&sd, 1, 2);
        vw__shade_row(&sd, gx, gy, gz, row, NX, drow, vg, S, NULL, &tab);
        vw__shade_row_ref(&sd, gx, gy, gz, row, NX, drow, vg_ref, S_ref, NULL);
        vw__classify_span(&tab, vg, S, NX, o);
        vw__classify_span(&tab, vg_ref, S_ref, NX, o_ref);
        assert_memory_equal(o, o_ref, (size_t)(color + 1) * NX);
        size_t skipped = 0, kept = 0;
        for (int i = 0; i < NX; i++) {
            skipped += vg[i] != vg_ref[i];
            kept += o_ref[(color + 1) * i + color] != 0;
        }
        assert_true(skipped > NX / 8 && kept > NX / 8); /* both cases occur */
        vw__ctable_free(ctx, &tab);
    }
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_eq2_by_hand),
        cmocka_unit_test(test_one_and_two_sided),
        cmocka_unit_test(test_per_channel_coefficients),
        cmocka_unit_test(test_bad_coefficients_named),
        cmocka_unit_test(test_fast_path_matches_eq2),
        cmocka_unit_test(test_row_kernel_matches_reference),
        cmocka_unit_test(test_zero_cells_classify_the_same),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
