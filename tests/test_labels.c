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

/* The analytic ball's antialiased field (Levoy's linear edge one voxel
 * wide, as vw_phantom's), f32. */
static vw_volume *ball_field(vw_ctx *ctx, size_t n, const double c[3], double r)
{
    const size_t dim[3] = { n, n, n };
    vw_volume *v = NULL;
    assert_int_equal(vw_volume_new(ctx, &v, dim, VW_F32), VW_OK);
    float *f = v->data;
    for (size_t k = 0; k < n; k++)
        for (size_t j = 0; j < n; j++)
            for (size_t i = 0; i < n; i++) {
                double dx = (double)i - c[0], dy = (double)j - c[1], dz = (double)k - c[2];
                double x = 0.5 - (sqrt(dx * dx + dy * dy + dz * dz) - r);
                *f++ = (float)(x < 0 ? 0 : x > 1 ? 1 : x);
            }
    return v;
}

/* The analytic ball's render: its field, white. */
static vw_classified *analytic_ball(vw_ctx *ctx, size_t n, const double c[3], double r)
{
    vw_geometry g = { ball_field(ctx, n, c, r), NULL };
    g.rgb = malloc(n * n * n * 3);
    memset(g.rgb, 255, n * n * n * 3);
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

/* The mean PSNR of cv's renders against ref's over four views. */
static double psnr_against(vw_ctx *ctx, const vw_classified *ref, const vw_classified *cv)
{
    const double views[4][2] = { { 0, 0 }, { 35, 20 }, { 120, -40 }, { 250, 60 } };
    double sum = 0;
    for (int k = 0; k < 4; k++) {
        vw_image *a = tm_render(ctx, ref, views[k][0], views[k][1], VW_RENDERER_SHEARWARP);
        vw_image *b = tm_render(ctx, cv, views[k][0], views[k][1], VW_RENDERER_SHEARWARP);
        vw_image_diff d;
        assert_int_equal(vw_image_compare(ctx, &d, a, b, 0), VW_OK);
        sum += d.psnr / 4;
        vw_image_free(a);
        vw_image_free(b);
    }
    return sum;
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
    double ps = psnr_against(ctx, ref, smooth), pb = psnr_against(ctx, ref, stair);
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

/* The ball label shaded by the intensity's gradient (the analytic
 * field's), measured against the analytic render: better than the
 * indicator's gradient, smoothed by at least 0.5 dB; the binary
 * indicator's error is mostly its opacity's staircase, which the normals
 * do not touch, so there it gains little.  The same shading made
 * through the camera mode and baked here (label normals) matches the
 * direct baked classification. */
static void test_intensity_normals(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double c[3] = { 23.5, 23.3, 23.7 };
    const double r = 13.3, none[3] = { 0, 0, 0 };
    vw_volume *lab = balls(ctx, 48, c, r, none, 0), *field = ball_field(ctx, 48, c, r);
    vw_color_table *t = table(ctx, "1 ball 255 255 255 255\n");
    vw_classified *ref = analytic_ball(ctx, 48, c, r), *cv[4] = { NULL };
    double db[4];
    for (int m = 0; m < 4; m++) {
        vw_label_opts o;
        vw_label_opts_init(&o);
        o.smooth = m & 1 ? 1 : 0;
        o.normals = m & 2 ? VW_LABEL_NORMALS_INTENSITY : VW_LABEL_NORMALS_LABEL;
        o.intensity = field;
        assert_int_equal(vw_classify_labels_with(ctx, &cv[m], lab, t, &o, NULL), VW_OK);
        assert_null(cv[m]->normal);
        db[m] = psnr_against(ctx, ref, cv[m]);
    }
    print_message("ball label vs analytic ball: binary %.1f dB, smoothed %.1f dB; intensity "
                  "normals: binary %.1f dB, smoothed %.1f dB\n", db[0], db[1], db[2], db[3]);
    assert_true(db[2] > db[0]);
    assert_true(db[3] >= db[1] + 0.5);
    /* the bake of this file against the classification's own */
    vw_classified *direct = NULL, *baked = NULL;
    vw_label_opts o;
    vw_label_opts_init(&o);
    assert_int_equal(vw_classify_labels(ctx, &direct, lab, t, 1, NULL), VW_OK);
    o.interfaces = 1; /* one label: the same surface, through the camera mode */
    assert_int_equal(vw_classify_labels_with(ctx, &baked, lab, t, &o, NULL), VW_OK);
    double same = psnr_against(ctx, direct, baked);
    print_message("baked here vs baked by the classification: %.1f dB\n", same);
    assert_true(same >= 38);
    /* without the volume: an error */
    o.normals = VW_LABEL_NORMALS_INTENSITY;
    o.intensity = NULL;
    vw_classified *none_cv = NULL;
    assert_int_equal(vw_classify_labels_with(ctx, &none_cv, lab, t, &o, NULL), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "intensity volume"));
    vw_ctx_clear_error(ctx);
    for (int m = 0; m < 4; m++)
        vw_classified_free(cv[m]);
    vw_classified_free(direct);
    vw_classified_free(baked);
    vw_classified_free(ref);
    vw_color_table_free(t);
    vw_volume_free(lab);
    vw_volume_free(field);
    tu_ctx_done(ctx);
}

/* Pixels of img inside the disk (radius rad about the center) that are
 * more green than red (green seen through red counts), and red-dominant. */
static void disk_colors(const vw_image *img, double rad, size_t *green, size_t *red)
{
    *green = *red = 0;
    for (int y = 0; y < img->height; y++)
        for (int x = 0; x < img->width; x++) {
            if (hypot(x - (img->width - 1) / 2.0, y - (img->height - 1) / 2.0) > rad)
                continue;
            const uint8_t *p = (const uint8_t *)img->data + (size_t)y * img->stride + 3 * x;
            *green += p[1] > 40 && p[0] < p[1] && p[2] < p[1] / 2;
            *red += p[0] > 40 && p[1] < p[0] / 2 && p[2] < p[0] / 2;
        }
}

/* Two touching labels: a green ball (label 2) inside a red one (label 1).
 * Drawn as one surface of both, the inner ball has none: through a
 * faint red label, or with the near half of an opaque one carved away
 * (its voxels only), no green.  With interfaces each label has its own
 * surface and the green ball appears where it is (the image's middle),
 * red around it; both renderers agree. */
static void test_interfaces(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double c[3] = { 23.5, 23.5, 23.5 };
    vw_volume *lab = balls(ctx, 48, c, 9, c, 0);
    uint8_t *d = lab->data;
    for (size_t k = 0, v = 0; k < 48; k++)
        for (size_t j = 0; j < 48; j++)
            for (size_t i = 0; i < 48; i++, v++) {
                double x = i - c[0], y = j - c[1], z = k - c[2], q = sqrt(x * x + y * y + z * z);
                d[v] = q <= 9 ? 2 : q <= 19 ? 1 : 0;
            }
    const char *tables[2] = { "1 outer 255 0 0 60\n2 inner 0 255 0 255\n",
                              "1 outer 255 0 0 255\n2 inner 0 255 0 255\n" };
    for (int opaque = 0; opaque < 2; opaque++) {
        vw_color_table *t = table(ctx, tables[opaque]);
        for (int inter = 0; inter < 2; inter++) {
            vw_label_opts o;
            vw_label_opts_init(&o);
            o.interfaces = inter;
            vw_classified *cv = NULL;
            assert_int_equal(vw_classify_labels_with(ctx, &cv, lab, t, &o, NULL), VW_OK);
            if (opaque) /* the outer label's near half (the viewer is on -y) carved away */
                for (size_t v = 0; v < 48 * 48 * 48; v++)
                    if (d[v] == 1 && (v / 48) % 48 < 24)
                        memset(cv->data + 4 * v, 0, 4);
            /* the inner ball spans 9 / 19 of the outer one's 128 / sqrt(3) / 2 pixels */
            vw_image *img = tm_render(ctx, cv, 0, 0, VW_RENDERER_SHEARWARP);
            size_t gin, rin, gall, rall;
            disk_colors(img, 15, &gin, &rin);
            disk_colors(img, 64, &gall, &rall);
            print_message("%s outer label, %s: green %zu in the middle (%zu in all), red %zu "
                          "outside it\n", opaque ? "opaque, carved" : "faint",
                          inter ? "interfaces" : "one surface", gin, gall, rall - rin);
            if (inter) {
                assert_true(gin > 150); /* of about 600 pixels */
                assert_true(gall - gin < gin / 4);
                assert_true(rall - rin > 300);
                if (opaque)
                    assert_true(tm_median_psnr(ctx, cv, "label interfaces") >= 30);
            } else {
                assert_true(gall < 20);
            }
            vw_image_free(img);
            vw_classified_free(cv);
        }
        vw_color_table_free(t);
    }
    vw_volume_free(lab);
    tu_ctx_done(ctx);
}

/* A replacing label map in the camera mode: material colors and normal
 * codes, so its lit side follows the camera on a turntable (the mean
 * brightness varies < 10 %, as tests/test_light.c's sphere), while the
 * baked one's turns away; with intensity normals too. */
static void test_camera_labels(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const double c[3] = { 23.5, 23.3, 23.7 }, none[3] = { 0, 0, 0 };
    vw_volume *lab = balls(ctx, 48, c, 13.3, none, 0), *field = ball_field(ctx, 48, c, 13.3);
    vw_color_table *t = table(ctx, "1 ball 255 200 100 255\n");
    for (int normals = 0; normals < 2; normals++) {
        vw_params p;
        vw_params_init(&p);
        vw_label_opts o;
        vw_label_opts_init(&o);
        o.normals = normals ? VW_LABEL_NORMALS_INTENSITY : VW_LABEL_NORMALS_LABEL;
        o.intensity = field;
        vw_classified *cv[2] = { NULL, NULL };
        for (int m = 0; m < 2; m++) {
            p.lighting = m ? VW_LIGHTING_CAMERA : VW_LIGHTING_BAKED;
            assert_int_equal(vw_classify_labels_with(ctx, &cv[m], lab, t, &o, &p), VW_OK);
        }
        assert_null(cv[0]->normal);
        assert_non_null(cv[1]->normal);
        /* unshaded: the drawn voxels keep the table's color */
        size_t n = 48 * 48 * 48, full = 0, drawn = 0;
        for (size_t v = 0; v < n; v++)
            if (cv[1]->data[4 * v + 3] > 128) {
                drawn++;
                full += cv[1]->data[4 * v] == 255 && cv[1]->data[4 * v + 1] == 200 &&
                        cv[1]->normal[v] != 0;
            }
        assert_true(drawn > 1000 && full == drawn);
        double lo[2] = { 1e9, 1e9 }, hi[2] = { 0, 0 };
        for (int az = 0; az < 360; az += 60) {
            for (int m = 0; m < 2; m++) {
                vw_image *img = tm_render(ctx, cv[m], az, 20, VW_RENDERER_SHEARWARP);
                double s = 0;
                for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; i++)
                    s += ((const uint8_t *)img->data)[3 * i];
                lo[m] = fmin(lo[m], s);
                hi[m] = fmax(hi[m], s);
                vw_image_free(img);
            }
        }
        double vb = (hi[0] - lo[0]) / hi[0], vc = (hi[1] - lo[1]) / hi[1];
        print_message("label ball turntable (%s normals): camera %.3f, baked %.3f\n",
                      normals ? "intensity" : "label", vc, vb);
        assert_true(vc < 0.10);
        assert_true(vb > 2 * vc && vb > 0.10);
        if (normals)
            assert_true(tm_median_psnr(ctx, cv[1], "camera-mode label map") >= 35);
        vw_classified_free(cv[0]);
        vw_classified_free(cv[1]);
    }
    vw_color_table_free(t);
    vw_volume_free(lab);
    vw_volume_free(field);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_label_colors),
        cmocka_unit_test(test_smooth_boundary),
        cmocka_unit_test(test_tint),
        cmocka_unit_test(test_intensity_normals),
        cmocka_unit_test(test_interfaces),
        cmocka_unit_test(test_camera_labels),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
