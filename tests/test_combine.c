/* test_combine.c - regions selecting between classified volumes (the
 * paper's figure 8), carving with regions and masks, probability volumes
 * scaling the opacity, and a combined volume in both renderers. */
#include "tu_mesh.h"

/* A classified volume whose voxels all differ (seeded), opacity > 0. */
static vw_classified *pattern(vw_ctx *ctx, const size_t dim[3], int ch, unsigned seed)
{
    const double sp[3] = { 1, 1.5, 2 };
    vw_classified *cv = NULL;
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, ch), VW_OK);
    size_t n = dim[0] * dim[1] * dim[2] * (size_t)(ch + 1);
    for (size_t i = 0; i < n; i++)
        cv->data[i] = (uint8_t)(1 + (i * 37 + seed * 101) % 254);
    return cv;
}

static vw_volume *u8_volume(vw_ctx *ctx, const size_t dim[3])
{
    vw_volume *v = NULL;
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_U8), VW_OK);
    return v;
}

/* Camera-lighting volumes: the selection carries the chosen voxel's
 * normal code; a baked and a camera volume are refused. */
static void test_select_normals(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t dim[3] = { 4, 1, 1 };
    vw_classified *a = pattern(ctx, dim, 3, 1), *b = pattern(ctx, dim, 3, 2);
    vw_region box = { .kind = VW_REGION_BOX, .lo = { 2, 0, 0 }, .hi = { 3, 0, 0 } };
    assert_int_equal(vw_classified_add_normals(b), VW_OK);
    assert_int_equal(vw_classified_select(ctx, &a, b, &box), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "camera lighting"));
    vw_ctx_clear_error(ctx);
    assert_int_equal(vw_classified_add_normals(a), VW_OK);
    for (int v = 0; v < 4; v++) {
        a->normal[v] = (uint16_t)(10 + v);
        b->normal[v] = (uint16_t)(20 + v);
    }
    assert_int_equal(vw_classified_select(ctx, &a, b, &box), VW_OK);
    const uint16_t want[4] = { 10, 11, 22, 23 };
    assert_memory_equal(a->normal, want, sizeof want);
    vw_classified_free(a);
    vw_classified_free(b);
    tu_ctx_done(ctx);
}

/* Figure 8: a half-space through the center along an oblique normal; the
 * combination holds src's voxel exactly where the plane test (done here
 * independently) says inside, dst's elsewhere, and both parts are
 * non-empty. */
static void test_select_half(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t dim[3] = { 9, 7, 5 };
    vw_classified *a = pattern(ctx, dim, 3, 1), *b = pattern(ctx, dim, 3, 2);
    vw_classified *keep = pattern(ctx, dim, 3, 1);
    vw_region r = { .kind = VW_REGION_HALF, .normal = { 2, -1, 0.5 }, .offset = 0.7 };
    assert_int_equal(vw_classified_select(ctx, &a, b, &r), VW_OK);
    double len = sqrt(4 + 1 + 0.25);
    size_t nin = 0, nout = 0, v = 0;
    for (size_t k = 0; k < dim[2]; k++)
        for (size_t j = 0; j < dim[1]; j++)
            for (size_t i = 0; i < dim[0]; i++, v++) {
                double d = (2 * (i - 4.0) * 1 - 1 * (j - 3.0) * 1.5 + 0.5 * (k - 2.0) * 2) / len;
                const uint8_t *want = (d >= 0.7 ? b : keep)->data + 4 * v;
                assert_memory_equal(a->data + 4 * v, want, 4);
                assert_int_equal(vw_region_contains(&r, dim, a->spacing, i, j, k), d >= 0.7);
                if (d >= 0.7)
                    nin++;
                else
                    nout++;
            }
    assert_true(nin > 20 && nout > 20);
    vw_classified_free(a);
    vw_classified_free(b);
    vw_classified_free(keep);
    tu_ctx_done(ctx);
}

/* A gray dst with an RGB src becomes RGB, its own voxels gray in every
 * channel; other dims and a zero normal are errors with messages. */
static void test_select_gray_rgb_errors(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t dim[3] = { 4, 1, 1 }, other[3] = { 4, 2, 1 };
    vw_classified *g = pattern(ctx, dim, 1, 3), *c = pattern(ctx, dim, 3, 4);
    vw_classified *g0 = pattern(ctx, dim, 1, 3), *o = pattern(ctx, other, 3, 4);
    vw_region box = { .kind = VW_REGION_BOX, .lo = { 2, 0, 0 }, .hi = { 3, 0, 0 } };
    assert_int_equal(vw_classified_select(ctx, &g, c, &box), VW_OK);
    assert_int_equal(g->channels, 3);
    for (int v = 0; v < 2; v++) {
        const uint8_t want[4] = { g0->data[2 * v], g0->data[2 * v], g0->data[2 * v],
                                  g0->data[2 * v + 1] };
        assert_memory_equal(g->data + 4 * v, want, 4);
    }
    assert_memory_equal(g->data + 8, c->data + 8, 8);
    assert_int_equal(vw_classified_select(ctx, &g, o, &box), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "same data"));
    vw_ctx_clear_error(ctx);
    vw_region zero = { .kind = VW_REGION_HALF };
    assert_int_equal(vw_classified_select(ctx, &g, c, &zero), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "normal"));
    vw_ctx_clear_error(ctx);
    vw_region none = { .kind = VW_REGION_MASK };
    assert_int_equal(vw_classified_cut(ctx, g, &none, 1), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "no mask"));
    vw_ctx_clear_error(ctx);
    vw_classified_free(g);
    vw_classified_free(c);
    vw_classified_free(g0);
    vw_classified_free(o);
    tu_ctx_done(ctx);
}

/* A mask removes exactly its voxels (remove), or all but them (keep); a
 * label selects one value of a label volume; a mask of other dims is an
 * error naming both sizes. */
static void test_cut_mask_and_label(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t dim[3] = { 6, 5, 4 }, other[3] = { 6, 5, 3 };
    vw_volume *m = u8_volume(ctx, dim), *bad = u8_volume(ctx, other);
    uint8_t *mv = m->data;
    size_t n = dim[0] * dim[1] * dim[2];
    for (size_t v = 0; v < n; v++)
        mv[v] = (uint8_t)(v % 7 == 0 ? 0 : v % 3 + 1); /* labels 0..3 */
    for (int mode = 0; mode < 3; mode++) {
        vw_classified *cv = pattern(ctx, dim, 3, 5), *orig = pattern(ctx, dim, 3, 5);
        vw_region r = { .kind = VW_REGION_MASK, .mask = m, .label = mode == 2 ? 2 : -1 };
        assert_int_equal(vw_classified_cut(ctx, cv, &r, mode != 0), VW_OK);
        size_t gone = 0;
        for (size_t v = 0; v < n; v++) {
            int in = mode == 2 ? mv[v] == 2 : mv[v] != 0;
            int kept = mode == 0 ? !in : in;
            const uint8_t zero[4] = { 0, 0, 0, 0 };
            assert_memory_equal(cv->data + 4 * v, kept ? orig->data + 4 * v : zero, 4);
            gone += !kept;
        }
        assert_true(gone > 0 && gone < n);
        vw_classified_free(cv);
        vw_classified_free(orig);
    }
    vw_classified *cv = pattern(ctx, dim, 1, 6);
    vw_region r = { .kind = VW_REGION_MASK, .mask = bad, .label = -1 };
    assert_int_equal(vw_classified_cut(ctx, cv, &r, 1), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "6x5x3"));
    assert_non_null(strstr(vw_ctx_error(ctx), "6x5x4"));
    vw_ctx_clear_error(ctx);
    vw_classified_free(cv);
    vw_volume_free(m);
    vw_volume_free(bad);
    tu_ctx_done(ctx);
}

/* Probability 0.5 halves the opacity (f32 0..1), 128 of 255 nearly so
 * (u8, scale found from the values), 0 leaves an all-zero voxel; values
 * outside the scale, NaN and other dims are errors. */
static void test_probability(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t dim[3] = { 4, 3, 2 };
    size_t n = 24;
    vw_volume *pf = NULL, *pu = u8_volume(ctx, dim);
    assert_int_equal(vw_volume_new(ctx, &pf, dim, VW_F32), VW_OK);
    float *f = pf->data;
    uint8_t *u = pu->data;
    for (size_t v = 0; v < n; v++) {
        f[v] = v == 5 ? 0.0f : 0.5f;
        u[v] = v == 5 ? 0 : 255;
    }
    u[0] = 128;
    vw_classified *cv = pattern(ctx, dim, 3, 7), *orig = pattern(ctx, dim, 3, 7);
    assert_int_equal(vw_classified_probability(ctx, cv, pf, 0), VW_OK);
    for (size_t v = 0; v < n; v++) {
        if (v == 5) {
            const uint8_t zero[4] = { 0, 0, 0, 0 };
            assert_memory_equal(cv->data + 4 * v, zero, 4);
            continue;
        }
        assert_int_equal(cv->data[4 * v + 3], lrint(orig->data[4 * v + 3] * 0.5));
        if (cv->data[4 * v + 3])
            assert_memory_equal(cv->data + 4 * v, orig->data + 4 * v, 3);
    }
    vw_classified_free(cv);
    cv = pattern(ctx, dim, 3, 7);
    assert_int_equal(vw_classified_probability(ctx, cv, pu, 0), VW_OK);
    assert_int_equal(cv->data[3], lrint(orig->data[3] * 128 / 255.0));
    assert_int_equal(cv->data[7], orig->data[7]);
    /* 255 read as 0..1 is out of range */
    assert_int_equal(vw_classified_probability(ctx, cv, pu, 1), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "above its full scale 1"));
    vw_ctx_clear_error(ctx);
    f[3] = NAN;
    assert_int_equal(vw_classified_probability(ctx, cv, pf, 0), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "voxel 3"));
    vw_ctx_clear_error(ctx);
    f[3] = -0.25f;
    assert_int_equal(vw_classified_probability(ctx, cv, pf, 0), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "-0.25"));
    vw_ctx_clear_error(ctx);
    const size_t other[3] = { 4, 3, 3 };
    vw_volume *po = u8_volume(ctx, other);
    assert_int_equal(vw_classified_probability(ctx, cv, po, 0), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "same grid"));
    vw_ctx_clear_error(ctx);
    assert_int_equal(vw_classified_probability(ctx, cv, pu, 100), VW_ERR_ARG);
    vw_ctx_clear_error(ctx);
    vw_volume_free(po);
    vw_volume_free(pf);
    vw_volume_free(pu);
    vw_classified_free(cv);
    vw_classified_free(orig);
    tu_ctx_done(ctx);
}

/* A label volume placed on a grid of its frame: a crop (shifted origin)
 * takes its voxels exactly, a finer grid the nearest one, outside is 0. */
static void test_place_nearest(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t dim[3] = { 6, 5, 4 };
    vw_volume *m = NULL;
    assert_int_equal(vw_volume_new(ctx, &m, dim, VW_U16), VW_OK);
    uint16_t *mv = m->data;
    for (size_t v = 0; v < 120; v++)
        mv[v] = (uint16_t)(v + 1);
    for (int a = 0; a < 3; a++)
        m->spacing[a] = 2;
    m->origin[2] = 10;
    /* the crop 2:5, 1:, 0:3 */
    vw_grid crop = { .dim = { 3, 4, 3 }, .spacing = { 2, 2, 2 }, .origin = { 4, 2, 10 } };
    vw_volume *c = NULL;
    assert_int_equal(vw_volume_place_nearest(ctx, &c, m, &crop), VW_OK);
    assert_int_equal(c->type, VW_U16);
    const uint16_t *cv = c->data;
    for (size_t k = 0; k < 3; k++)
        for (size_t j = 0; j < 4; j++)
            for (size_t i = 0; i < 3; i++)
                assert_int_equal(cv[(k * 4 + j) * 3 + i],
                                 mv[(k * 5 + (j + 1)) * 6 + (i + 2)]);
    vw_volume_free(c);
    /* twice as fine, starting one source voxel before the first: at
     * source positions -1 (outside: 0), -0.5, 0, 0.5 (half way rounds up) */
    vw_grid fine = { .dim = { 4, 1, 1 }, .spacing = { 1, 1, 1 }, .origin = { -2, 0, 10 } };
    assert_int_equal(vw_volume_place_nearest(ctx, &c, m, &fine), VW_OK);
    cv = c->data;
    const uint16_t want[4] = { 0, 1, 1, 2 };
    assert_memory_equal(cv, want, sizeof want);
    vw_volume_free(c);
    vw_volume_free(m);
    tu_ctx_done(ctx);
}

/* Figure 8 on the shells phantom: a gray classification on the -x half,
 * a red one (another transfer function) on the +x half; the shear-warp
 * image matches the ray caster's (median PSNR >= 35 dB over the views),
 * and seen from the front the red half is on one side only. */
static void test_combined_in_both_renderers(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *a = NULL;
    assert_int_equal(vw_phantom(ctx, &a, "shells", 48), VW_OK);
    vw_params pa, pb;
    vw_params_init(&pa);
    vw_params_init(&pb);
    pb.channels = 3;
    vw_transfer_init(&pb.transfer);
    pb.transfer.niso = 1;
    pb.transfer.iso[0] = (vw_iso){ 0.5, VW_UNIT_WINDOW, 0.8, 1.0, { 1, 0.1, 0.1 } };
    vw_classified *ca = NULL, *cb = NULL;
    assert_int_equal(vw_classify_volume(ctx, &ca, a, &pa), VW_OK);
    assert_int_equal(vw_classify_volume(ctx, &cb, a, &pb), VW_OK);
    vw_region r = { .kind = VW_REGION_HALF, .normal = { 1, 0, 0 } };
    assert_int_equal(vw_classified_select(ctx, &ca, cb, &r), VW_OK);
    assert_true(tm_median_psnr(ctx, ca, "combined volume") >= 35);
    vw_image *m = tm_render(ctx, ca, 0, 0, VW_RENDERER_SHEARWARP);
    size_t red_left = 0, red_right = 0, gray = 0;
    const uint8_t *pm = m->data;
    for (int y = 0; y < 128; y++)
        for (int x = 0; x < 128; x++) {
            const uint8_t *px = pm + 3 * (y * 128 + x);
            int red = px[0] > px[1] + 40;
            if (red)
                *(x < 64 ? &red_left : &red_right) += 1;
            gray += px[0] > 20 && px[0] == px[1] && px[1] == px[2];
        }
    print_message("red pixels left %zu right %zu, gray %zu\n", red_left, red_right, gray);
    assert_true(red_right > 500 && red_left < red_right / 50 && gray > 500);
    vw_image_free(m);
    vw_classified_free(ca);
    vw_classified_free(cb);
    vw_volume_free(a);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_select_half),
        cmocka_unit_test(test_select_normals),
        cmocka_unit_test(test_select_gray_rgb_errors),
        cmocka_unit_test(test_cut_mask_and_label),
        cmocka_unit_test(test_probability),
        cmocka_unit_test(test_place_nearest),
        cmocka_unit_test(test_combined_in_both_renderers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
