/* test_factor.c - the shear-warp factorization against the camera matrix. */
#include "testutil.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "vw_internal.h"
#include "vw_test.h" /* vw_factor, vw_factor_view */

static double urand(double lo, double hi) { return lo + (hi - lo) * (rand() / (double)RAND_MAX); }

/* A random view of a random volume, factored; fills M, dim, spacing, f. */
static void random_view(vw_ctx *ctx, double M[3][4], size_t dim[3], double spacing[3],
                        vw_view *view, vw_factor *f)
{
    vw_view_init(view);
    view->azimuth = urand(-360, 360);
    view->elevation = urand(-90, 90);
    view->roll = urand(-180, 180);
    view->up_axis = rand() % 3;
    view->up_sign = rand() % 2 ? 1 : -1;
    view->zoom = urand(0.3, 4);
    view->pan[0] = urand(-50, 50);
    view->pan[1] = urand(-50, 50);
    view->width = 16 + rand() % 600;
    view->height = 16 + rand() % 600;
    for (int a = 0; a < 3; a++) {
        dim[a] = 1 + (size_t)(rand() % 300);
        spacing[a] = rand() % 3 ? 1.0 : urand(0.3, 5);
    }
    assert_int_equal(vw_view_matrix(ctx, M, view, dim, spacing), VW_OK);
    /* a third of the views with forced supersampling, the rest automatic */
    int ss = rand() % 3 ? 0 : 1 + rand() % VW_SUPERSAMPLE_MAX;
    assert_int_equal(vw__factor(ctx, f, M, dim, spacing, ss), VW_OK);
    assert_int_equal(f->ssi, ss ? ss : vw__supersample_auto(spacing, f->axis, 0));
    assert_int_equal(f->ss, ss ? ss : vw__supersample_auto(spacing, f->axis, 1));
}

typedef void (*view_check)(double M[3][4], const size_t dim[3], const double sp[3],
                           const vw_view *view, const vw_factor *f);

/* Runs `check` on 2000 random views. */
static void each_random_view(unsigned seed, view_check check)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    srand(seed);
    for (int n = 0; n < 2000; n++) {
        double M[3][4], sp[3];
        size_t dim[3];
        vw_view view;
        vw_factor f;
        random_view(ctx, M, dim, sp, &view, &f);
        check(M, dim, sp, &view, &f);
    }
    vw_ctx_free(ctx);
}

/* Permutation, shear and warp composed give back M's x, y and z. */
static void check_reproduces(double M[3][4], const size_t dim[3], const double sp[3],
                             const vw_view *view, const vw_factor *fp)
{
    (void)dim; (void)sp; (void)view;
    const vw_factor f = *fp;
    for (int t = 0; t < 8; t++) {
        double p[3] = { urand(-5, 300), urand(-5, 300), urand(-5, 300) };
        double ip = p[f.perm[0]], jp = p[f.perm[1]], kp = p[f.perm[2]];
        double u = f.ssi * (ip + f.si * kp + f.ti), v = f.ss * (jp + f.sj * kp + f.tj);
        double got[3] = { f.warp[0][0] * u + f.warp[0][1] * v + f.warp[0][2],
                          f.warp[1][0] * u + f.warp[1][1] * v + f.warp[1][2],
                          f.depth[0] * u + f.depth[1] * v + f.depth[2] * kp + f.depth[3] };
        for (int r = 0; r < 3; r++) {
            double want = M[r][0] * p[0] + M[r][1] * p[1] + M[r][2] * p[2] + M[r][3];
            assert_true(fabs(got[r] - want) < 1e-9);
        }
    }
}

static void test_factor_reproduces_matrix(void **state)
{
    (void)state;
    each_random_view(1, check_reproduces);
}

/* The principal axis is the one most parallel to the viewing direction in
 * index space (found here by inverting M's linear part), the shear stays
 * within [-1, 1], every slice lands inside the intermediate image, slice
 * kfirst is nearest the viewer, and sample_length is the physical distance
 * between slices along a ray. */
static void check_axis_and_bounds(double M[3][4], const size_t dim[3], const double sp[3],
                                  const vw_view *viewp, const vw_factor *fp)
{
    const vw_factor f = *fp;
    const vw_view view = *viewp;
    /* d = M3^-1 (0, 0, 1): column 2 of the inverse by cofactors */
    double (*m)[4] = M;
    double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                 m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                 m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
    double d[3] = { (m[0][1] * m[1][2] - m[0][2] * m[1][1]) / det,
                    (m[0][2] * m[1][0] - m[0][0] * m[1][2]) / det,
                    (m[0][0] * m[1][1] - m[0][1] * m[1][0]) / det };
    for (int a = 0; a < 3; a++)
        assert_true(fabs(d[f.axis]) >= fabs(d[a]) * (1 - 1e-12));
    assert_int_equal(f.perm[2], f.axis);
    /* j' is the coarser slice axis (the one the compositor supersamples);
     * equal spacings keep the cyclic order */
    assert_true(sp[f.perm[0]] <= sp[f.perm[1]]);
    if (sp[f.perm[0]] == sp[f.perm[1]])
        assert_int_equal(f.perm[0], (f.axis + 1) % 3);
    assert_true(f.perm[0] != f.perm[1] && f.perm[0] != f.axis && f.perm[1] != f.axis);
    assert_true(fabs(f.si) <= 1 + 1e-12 && fabs(f.sj) <= 1 + 1e-12);
    assert_true(f.ni == dim[f.perm[0]] && f.nj == dim[f.perm[1]] && f.nk == dim[f.perm[2]]);
    for (int e = 0; e < 2; e++) {
        double k = e ? (double)f.nk - 1 : 0;
        double ou = f.si * k + f.ti, ov = f.sj * k + f.tj;
        assert_true(ou > -1e-9 && ov > -1e-9);
        /* the last voxel column, and the ssi - 1 columns after it */
        assert_true(f.ssi * (ou + (double)f.ni - 1) + f.ssi - 1 <= f.width - 1 + 1e-9);
        /* the last voxel row, and the ss - 1 rows below it that read it */
        assert_true(f.ss * (ov + (double)f.nj - 1) + f.ss - 1 <= f.height - 1 + 1e-9);
    }
    assert_true(f.kstep == 1 || f.kstep == -1);
    double zfirst = f.depth[2] * (double)f.kfirst, znext = f.depth[2] * (f.kfirst + f.kstep);
    assert_true(zfirst >= znext);
    double step[3];
    step[f.perm[0]] = -f.si;
    step[f.perm[1]] = -f.sj;
    step[f.perm[2]] = 1;
    double len2 = 0, phys2 = 0;
    for (int r = 0; r < 3; r++) {
        double x = M[r][0] * step[0] + M[r][1] * step[1] + M[r][2] * step[2];
        len2 += x * x;
        phys2 += step[r] * sp[r] * step[r] * sp[r];
    }
    double scale = vw_view_scale(&view, dim, sp);
    assert_true(fabs(sqrt(len2) / scale - f.sample_length) < 1e-9 * f.sample_length);
    assert_true(fabs(sqrt(phys2) - f.sample_length) < 1e-9 * f.sample_length);
    /* along a ray image x, y stay fixed: the step only changes z */
    assert_true(fabs(M[0][0] * step[0] + M[0][1] * step[1] + M[0][2] * step[2]) < 1e-9);
    assert_true(fabs(M[1][0] * step[0] + M[1][1] * step[1] + M[1][2] * step[2]) < 1e-9);
}

static void test_factor_axis_and_bounds(void **state)
{
    (void)state;
    each_random_view(2, check_axis_and_bounds);
}

/* Axis-aligned views: no shear, principal axis the viewed one. */
/* The automatic supersampling: h_j' (rows) or h_i' (columns) over the
 * smallest spacing, rounded, when >= 1.5 (at most VW_SUPERSAMPLE_MAX),
 * else 1; forced values apply to both axes; others are refused. */
static void test_factor_supersample_rule(void **state)
{
    (void)state;
    const struct {
        double sp[3];
        int c, want;
    } cases[] = {
        { { 1, 1, 1 }, 0, 1 },      { { 1, 1, 1.3 }, 0, 1 },    { { 1, 1, 1.49 }, 1, 1 },
        { { 1, 1, 1.5 }, 0, 2 },    { { 1, 1, 1.5 }, 2, 1 },    { { 0.57, 0.57, 5 }, 0, 9 },
        { { 0.57, 0.57, 5 }, 1, 9 }, { { 0.57, 0.57, 5 }, 2, 1 }, { { 4, 1, 1 }, 1, 4 },
        { { 1, 3.4, 1 }, 2, 3 },    { { 0.1, 1, 9 }, 0, 16 },   { { 0.1, 1, 9 }, 1, 16 },
        { { 0.1, 1, 9 }, 2, 10 },   { { 1, 3, 3 }, 0, 3 },      { { 3, 1, 3 }, 2, 3 },
    };
    for (size_t n = 0; n < sizeof cases / sizeof *cases; n++)
        assert_int_equal(vw__supersample_auto(cases[n].sp, cases[n].c, 1), cases[n].want);
    /* columns (i'): the finer slice axis, so coarse only when both are */
    double iso[3] = { 1, 1, 1 }, ct[3] = { 0.57, 0.57, 5 }, two[3] = { 1, 3, 3 };
    for (int c = 0; c < 3; c++) {
        assert_int_equal(vw__supersample_auto(iso, c, 0), 1);
        assert_int_equal(vw__supersample_auto(ct, c, 0), 1);
        assert_int_equal(vw__supersample_auto(two, c, 0), c == 0 ? 3 : 1);
    }
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 10, 20, 30 };
    double sp[3] = { 1, 1, 4 }, M[3][4];
    vw_view view;
    vw_view_init(&view); /* along y: i' = x, j' = z (the coarse one) */
    assert_int_equal(vw_view_matrix(ctx, M, &view, dim, sp), VW_OK);
    vw_factor f;
    assert_int_equal(vw_factor_view(ctx, &f, M, dim, sp), VW_OK);
    assert_true(f.perm[0] == 0 && f.perm[1] == 2 && f.ss == 4 && f.ssi == 1);
    assert_int_equal(vw__factor(ctx, &f, M, dim, sp, 1), VW_OK);
    assert_true(f.ss == 1 && f.ssi == 1);
    assert_int_equal(vw__factor(ctx, &f, M, dim, sp, 3), VW_OK);
    assert_true(f.ss == 3 && f.ssi == 3);
    assert_int_equal(vw__factor(ctx, &f, M, dim, sp, VW_SUPERSAMPLE_MAX + 1), VW_ERR_ARG);
    assert_int_equal(vw__factor(ctx, &f, M, dim, sp, -(VW_SUPERSAMPLE_MAX + 1)), VW_ERR_ARG);
    /* automatic, capped: the rule's 4 rows at most 2; a cap above it is no cap */
    assert_int_equal(vw__factor(ctx, &f, M, dim, sp, -2), VW_OK);
    assert_true(f.ss == 2 && f.ssi == 1);
    assert_int_equal(vw__factor(ctx, &f, M, dim, sp, -9), VW_OK);
    assert_true(f.ss == 4 && f.ssi == 1);
    assert_int_equal(vw__factor(ctx, &f, M, dim, sp, -1), VW_OK);
    assert_true(f.ss == 1 && f.ssi == 1);
    vw_ctx_free(ctx);
}

static void test_factor_axis_aligned(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    size_t dim[3] = { 10, 20, 30 };
    double sp[3] = { 1, 1, 2 };
    vw_view view;
    vw_view_init(&view);
    double M[3][4];
    vw_factor f;
    /* default: up z, screen right x, the viewer looks along y */
    assert_int_equal(vw_view_matrix(ctx, M, &view, dim, sp), VW_OK);
    assert_int_equal(vw_factor_view(ctx, &f, M, dim, sp), VW_OK);
    assert_int_equal(f.axis, 1);
    assert_true(fabs(f.si) < 1e-12 && fabs(f.sj) < 1e-12);
    assert_true(fabs(f.sample_length - 1) < 1e-12);
    view.elevation = 90; /* from above: along z, 2 units between slices */
    assert_int_equal(vw_view_matrix(ctx, M, &view, dim, sp), VW_OK);
    assert_int_equal(vw_factor_view(ctx, &f, M, dim, sp), VW_OK);
    assert_int_equal(f.axis, 2);
    assert_true(fabs(f.sample_length - 2) < 1e-12);
    assert_int_equal(f.kfirst, 29);
    double bad[3][4] = { { 0 } };
    assert_int_equal(vw_factor_view(ctx, &f, bad, dim, sp), VW_ERR_ARG);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_factor_reproduces_matrix),
        cmocka_unit_test(test_factor_axis_and_bounds),
        cmocka_unit_test(test_factor_supersample_rule),
        cmocka_unit_test(test_factor_axis_aligned),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
