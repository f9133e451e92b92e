/* test_labels.c - label maps classified by a color table (colors where
 * the labels are, boundaries without staircase, measured), and labels
 * coloring an intensity classification. */
#include "tu_mesh.h"

static vw_color_table *table(vw_ctx *ctx, const char *text)
{
    vw_color_table *t = NULL;
    if (vw_color_table_parse(ctx, &t, "test.ctbl", text, strlen(text)))
        fail_msg("%s", vw_ctx_error(ctx));
    return t;
}

/* A u8 label volume of n^3 voxels: label 1 inside the ball (c1, r1),
 * label 2 inside (c2, r2) (r2 0: none). */
static vw_volume *balls(vw_ctx *ctx, size_t n, const double c1[3], double r1,
                        const double c2[3], double r2)
{
    const size_t dim[3] = { n, n, n };
    vw_volume *v = NULL;
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_U8), VW_OK);
    uint8_t *d = v->data;
    for (size_t k = 0; k < n; k++)
        for (size_t j = 0; j < n; j++)
            for (size_t i = 0; i < n; i++, d++) {
                double p[3] = { (double)i, (double)j, (double)k }, s1 = 0, s2 = 0;
                for (int a = 0; a < 3; a++) {
                    s1 += (p[a] - c1[a]) * (p[a] - c1[a]);
                    s2 += (p[a] - c2[a]) * (p[a] - c2[a]);
                }
                *d = s1 <= r1 * r1 ? 1 : s2 <= r2 * r2 ? 2 : 0;
            }
    return v;
}

/* Two labels side by side along x, red and green: seen from the front
 * the red is on the left half and the green on the right, nothing else
 * colored; label 3 (in the table, alpha 0) and label 9 (not in it) are
 * not drawn; both renderers agree. */
static void test_two_label_colors(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double c1[3] = { 12, 20, 20 }, c2[3] = { 28, 20, 20 };
    vw_volume *lab = balls(ctx, 40, c1, 7, c2, 7);
    uint8_t *d = lab->data;
    d[0] = 3, d[1] = 9; /* corner voxels */
    vw_color_table *t = table(ctx, "0 bg 0 0 0 0\n1 a 255 0 0 255\n2 b 0 255 0 255\n"
                                   "3 c 0 0 255 0\n");
    vw_classified *cv = NULL;
    assert_int_equal(vw_classify_labels(ctx, &cv, lab, t, 1, NULL), VW_OK);
    assert_int_equal(cv->channels, 3);
    assert_int_equal(cv->data[3], 0);
    assert_int_equal(cv->data[7], 0);
    vw_image *img = tm_render(ctx, cv, 0, 0, VW_RENDERER_SHEARWARP);
    size_t red[2] = { 0, 0 }, green[2] = { 0, 0 }, other = 0;
    const uint8_t *p = img->data;
    for (int y = 0; y < 128; y++)
        for (int x = 0; x < 128; x++, p += 3) {
            int side = x >= 64;
            if (p[0] > 30 && p[1] < p[0] / 8 && p[2] < p[0] / 8)
                red[side]++;
            else if (p[1] > 30 && p[0] < p[1] / 8 && p[2] < p[1] / 8)
                green[side]++;
            else if (p[2] > p[0] + 10 && p[2] > p[1] + 10)
                other++;
        }
    print_message("red %zu | %zu, green %zu | %zu, blue %zu\n", red[0], red[1], green[0],
                  green[1], other);
    assert_true(red[0] > 500 && green[1] > 500);
    assert_true(red[1] == 0 && green[0] == 0 && other == 0);
    vw_image_free(img);
    assert_true(tm_median_psnr(ctx, cv, "two-label map") >= 35);
    vw_classified_free(cv);
    vw_color_table_free(t);
    vw_volume_free(lab);
    tu_ctx_done(ctx);
}

/* The analytic ball's render: its antialiased field (Levoy's linear edge
 * one voxel wide, as vw_phantom's), white. */
static vw_classified *analytic_ball(vw_ctx *ctx, size_t n, const double c[3], double r)
{
    const size_t dim[3] = { n, n, n };
    vw_geometry g = { NULL, NULL };
    assert_int_equal(vw_volume_new(ctx, &g.field, dim, VW_F32), VW_OK);
    g.rgb = malloc(n * n * n * 3);
    memset(g.rgb, 255, n * n * n * 3);
    float *f = g.field->data;
    for (size_t k = 0; k < n; k++)
        for (size_t j = 0; j < n; j++)
            for (size_t i = 0; i < n; i++) {
                double dx = (double)i - c[0], dy = (double)j - c[1], dz = (double)k - c[2];
                double v = 0.5 - (sqrt(dx * dx + dy * dy + dz * dz) - r);
                *f++ = (float)(v < 0 ? 0 : v > 1 ? 1 : v);
            }
    vw_classified *cv = NULL;
    vw_params p;
    vw_params_init(&p);
    vw_transfer_init(&p.transfer);
    p.transfer.niso = 1;
    p.transfer.iso[0] = (vw_iso){ 0.5, VW_UNIT_WINDOW, 1.0, 1.0, { 1, 1, 1 } };
    assert_int_equal(vw_geometry_classify(ctx, &cv, &g, &p), VW_OK);
    vw_volume_free(g.field);
    free(g.rgb);
    return cv;
}

/* A ball label's boundary, smoothed, is close to the analytic ball's
 * render; drawn from the binary indicator (smooth 0) it is a staircase:
 * measured as the mean PSNR against the analytic render over views, the
 * smoothed one is at least 4 dB better and above 25 dB. */
static void test_smooth_boundary(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double c[3] = { 23.5, 23.3, 23.7 };
    const double r = 13.3, none[3] = { 0, 0, 0 };
    vw_volume *lab = balls(ctx, 48, c, r, none, 0);
    vw_color_table *t = table(ctx, "1 ball 255 255 255 255\n");
    vw_classified *ref = analytic_ball(ctx, 48, c, r), *smooth = NULL, *stair = NULL;
    assert_int_equal(vw_classify_labels(ctx, &smooth, lab, t, 1, NULL), VW_OK);
    assert_int_equal(vw_classify_labels(ctx, &stair, lab, t, 0, NULL), VW_OK);
    const double views[4][2] = { { 0, 0 }, { 35, 20 }, { 120, -40 }, { 250, 60 } };
    double ps = 0, pb = 0;
    for (int k = 0; k < 4; k++) {
        vw_image *a = tm_render(ctx, ref, views[k][0], views[k][1], VW_RENDERER_SHEARWARP);
        vw_image *b = tm_render(ctx, smooth, views[k][0], views[k][1], VW_RENDERER_SHEARWARP);
        vw_image *s = tm_render(ctx, stair, views[k][0], views[k][1], VW_RENDERER_SHEARWARP);
        vw_image_diff d1, d2;
        assert_int_equal(vw_image_compare(ctx, &d1, a, b, 0), VW_OK);
        assert_int_equal(vw_image_compare(ctx, &d2, a, s, 0), VW_OK);
        ps += d1.psnr / 4;
        pb += d2.psnr / 4;
        vw_image_free(a);
        vw_image_free(b);
        vw_image_free(s);
    }
    print_message("ball label vs analytic ball: smoothed %.1f dB, binary %.1f dB\n", ps, pb);
    assert_true(ps >= 25 && ps >= pb + 4);
    vw_classified_free(ref);
    vw_classified_free(smooth);
    vw_classified_free(stair);
    vw_color_table_free(t);
    vw_volume_free(lab);
    tu_ctx_done(ctx);
}

/* Tinting: each voxel's color times its label's, label 0 and labels the
 * table lacks unchanged, a gray volume made RGB; a non-integer label and
 * other dims are errors with messages. */
static void test_tint(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t dim[3] = { 4, 1, 1 };
    const double sp[3] = { 1, 1, 1 };
    vw_classified *cv = NULL;
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, 1), VW_OK);
    const uint8_t gray[8] = { 200, 255, 100, 50, 80, 10, 60, 90 };
    memcpy(cv->data, gray, sizeof gray);
    vw_volume *lab = NULL;
    assert_int_equal(vw_volume_new(ctx, &lab, dim, VW_F32), VW_OK);
    float *l = lab->data;
    l[0] = 1, l[1] = 0, l[2] = 2, l[3] = 5;
    vw_color_table *t = table(ctx, "1 bone 255 128 0 255\n2 x 0 0 255 10\n");
    assert_int_equal(vw_classified_tint(ctx, &cv, lab, t), VW_OK);
    assert_int_equal(cv->channels, 3);
    const uint8_t want[16] = { 200, (uint8_t)lrint(200 * 128 / 255.0), 0, 255,
                               100, 100, 100, 50,
                               0, 0, 80, 10,
                               60, 60, 60, 90 };
    assert_memory_equal(cv->data, want, sizeof want);
    l[2] = 1.5f;
    assert_int_equal(vw_classified_tint(ctx, &cv, lab, t), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "voxel 2 is 1.5, not a label"));
    vw_ctx_clear_error(ctx);
    vw_classified *out = NULL;
    assert_int_equal(vw_classify_labels(ctx, &out, lab, t, 1, NULL), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "voxel 2 is 1.5"));
    vw_ctx_clear_error(ctx);
    assert_null(out);
    assert_int_equal(vw_classify_labels(ctx, &out, lab, t, -1, NULL), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "smoothing"));
    vw_ctx_clear_error(ctx);
    const size_t other[3] = { 3, 1, 1 };
    vw_volume *o = NULL;
    assert_int_equal(vw_volume_new(ctx, &o, other, VW_U8), VW_OK);
    assert_int_equal(vw_classified_tint(ctx, &cv, o, t), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "same grid"));
    vw_ctx_clear_error(ctx);
    vw_volume_free(o);
    vw_volume_free(lab);
    vw_color_table_free(t);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_label_colors),
        cmocka_unit_test(test_smooth_boundary),
        cmocka_unit_test(test_tint),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
