/* test_merge.c - merging classified volumes, resampling one onto another's
 * grid, and the merged volume in both renderers. */
#include "tu_mesh.h"

static vw_classified *make_cv(vw_ctx *ctx, size_t nx, int ch, const uint8_t *vox)
{
    size_t dim[3] = { nx, 1, 1 };
    const double sp[3] = { 1, 1, 1 };
    vw_classified *cv = NULL;
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, ch), VW_OK);
    memcpy(cv->data, vox, nx * (size_t)(ch + 1));
    return cv;
}

static void test_merge_formula(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const uint8_t a[] = { 200, 0, 0, 255, 10, 20, 30, 40, 0, 0, 0, 0 };
    const uint8_t b[] = { 0, 100, 0, 128, 50, 60, 70, 80, 9, 8, 7, 6 };
    vw_classified *d = make_cv(ctx, 3, 3, a), *s = make_cv(ctx, 3, 3, b);
    assert_int_equal(vw_classified_merge(ctx, &d, s), VW_OK);
    for (int v = 0; v < 3; v++) {
        double a1 = a[4 * v + 3] / 255.0, a2 = b[4 * v + 3] / 255.0;
        assert_int_equal(d->data[4 * v + 3], lrint(255 * (1 - (1 - a1) * (1 - a2))));
        for (int c = 0; c < 3; c++)
            assert_int_equal(d->data[4 * v + c],
                             lrint((a1 * a[4 * v + c] + a2 * b[4 * v + c]) / (a1 + a2)));
    }
    /* an opaque voxel stays opaque; a transparent one takes the other's
     * color and opacity exactly */
    assert_int_equal(d->data[3], 255);
    assert_memory_equal(d->data + 8, b + 8, 4);
    vw_classified_free(d);
    vw_classified_free(s);
    tu_ctx_done(ctx);
}

static void test_merge_gray_rgb_and_dims(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const uint8_t g[] = { 100, 255, 7, 0 };
    const uint8_t c[] = { 0, 0, 0, 0, 1, 2, 3, 255 };
    vw_classified *d = make_cv(ctx, 2, 1, g), *s = make_cv(ctx, 2, 3, c);
    assert_int_equal(vw_classified_merge(ctx, &d, s), VW_OK);
    assert_int_equal(d->channels, 3);
    const uint8_t want[] = { 100, 100, 100, 255, 1, 2, 3, 255 };
    assert_memory_equal(d->data, want, sizeof want);
    vw_classified *e = make_cv(ctx, 1, 3, c);
    assert_int_equal(vw_classified_merge(ctx, &d, e), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "resample"));
    vw_ctx_clear_error(ctx);
    vw_classified_free(d);
    vw_classified_free(s);
    vw_classified_free(e);
    tu_ctx_done(ctx);
}

/* Camera-lighting volumes (with normal planes) merge with each other, the
 * normal following the more opaque contribution; a gray one turned RGB
 * keeps its normals; a baked and a camera volume do not merge; a camera
 * volume resampled keeps a normal plane (test_light.c checks its values). */
static void test_merge_normals(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const uint8_t g[] = { 100, 200, 50, 10, 0, 0 };
    const uint8_t c[] = { 1, 2, 3, 100, 4, 5, 6, 90, 7, 8, 9, 30 };
    vw_classified *d = make_cv(ctx, 3, 1, g), *s = make_cv(ctx, 3, 3, c);
    assert_int_equal(vw_classified_add_normals(d), VW_OK);
    assert_int_equal(vw_classified_merge(ctx, &d, s), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "camera lighting"));
    vw_ctx_clear_error(ctx);
    assert_int_equal(vw_classified_add_normals(s), VW_OK);
    const uint16_t nd[] = { 11, 22, 33 }, ns[] = { 44, 55, 66 };
    memcpy(d->normal, nd, sizeof nd);
    memcpy(s->normal, ns, sizeof ns);
    assert_int_equal(vw_classified_merge(ctx, &d, s), VW_OK);
    assert_int_equal(d->channels, 3);
    assert_non_null(d->normal);
    /* voxel 0: 200 > 100 keeps d's; voxel 1: 90 > 10 takes s's; voxel 2:
     * d transparent, s's */
    assert_int_equal(d->normal[0], 11);
    assert_int_equal(d->normal[1], 55);
    assert_int_equal(d->normal[2], 66);
    vw_grid grid = { .dim = { 3, 1, 1 }, .spacing = { 1, 1, 1 } };
    vw_classified *r = NULL;
    const double o[3] = { 0, 0, 0 };
    /* resampled on its own grid: the same normal codes */
    assert_int_equal(vw_classified_resample(ctx, &r, d, o, &grid), VW_OK);
    assert_non_null(r->normal);
    assert_memory_equal(r->normal, d->normal, 3 * sizeof *d->normal);
    vw_classified_free(r);
    vw_classified_free(d);
    vw_classified_free(s);
    tu_ctx_done(ctx);
}

/* A classified volume whose voxels all differ, opacity > 0. */
static vw_classified *pattern(vw_ctx *ctx, const size_t dim[3], const double sp[3])
{
    vw_classified *cv = NULL;
    assert_int_equal(vw_classified_new(ctx, &cv, dim, sp, 3), VW_OK);
    size_t n = dim[0] * dim[1] * dim[2];
    for (size_t i = 0; i < n; i++) {
        cv->data[4 * i] = (uint8_t)(i * 7);
        cv->data[4 * i + 1] = (uint8_t)(i * 13 + 5);
        cv->data[4 * i + 2] = (uint8_t)(255 - i);
        cv->data[4 * i + 3] = (uint8_t)(1 + i % 250);
    }
    return cv;
}

static void test_resample(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const size_t dim[3] = { 5, 4, 3 };
    const double sp[3] = { 2, 1, 0.5 }, org[3] = { 10, -3, 7 };
    vw_classified *src = pattern(ctx, dim, sp), *out = NULL;
    /* the same grid: the same bytes */
    vw_grid g = { { 5, 4, 3 }, { 10, -3, 7 }, { 2, 1, 0.5 } };
    assert_int_equal(vw_classified_resample(ctx, &out, src, org, &g), VW_OK);
    assert_memory_equal(out->data, src->data, 5 * 4 * 3 * 4);
    vw_classified_free(out);
    /* one voxel further along x: voxel i is the source's i + 1; the last
     * column lies outside the source: transparent */
    g.origin[0] = 12;
    assert_int_equal(vw_classified_resample(ctx, &out, src, org, &g), VW_OK);
    for (size_t k = 0; k < 3; k++)
        for (size_t j = 0; j < 4; j++)
            for (size_t i = 0; i < 5; i++) {
                const uint8_t *o = out->data + 4 * ((k * 4 + j) * 5 + i);
                if (i == 4)
                    assert_int_equal(o[3], 0);
                else
                    assert_memory_equal(o, src->data + 4 * ((k * 4 + j) * 5 + i + 1), 4);
            }
    vw_classified_free(out);
    /* half-way between two voxels along y: premultiplied mean, and the
     * opacity corrected to the finer reference length (0.25 vs 0.5) */
    vw_grid h = { { 1, 1, 1 }, { 10, -2.5, 7 }, { 0.25, 0.25, 0.25 } };
    assert_int_equal(vw_classified_resample(ctx, &out, src, org, &h), VW_OK);
    const uint8_t *p = src->data, *q = src->data + 4 * 5;
    double ap = p[3] / 255.0, aq = q[3] / 255.0, am = (ap + aq) / 2;
    for (int c = 0; c < 3; c++)
        assert_int_equal(out->data[c], lrint((ap * p[c] + aq * q[c]) / 2 / am));
    assert_int_equal(out->data[3], lrint(255 * (1 - pow(1 - am, 0.5))));
    vw_classified_free(out);
    vw_classified_free(src);
    tu_ctx_done(ctx);
}

static void test_classified_grid(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *v = NULL;
    assert_int_equal(vw_phantom(ctx, &v, "sphere", 16), VW_OK);
    v->spacing[0] = 2, v->spacing[1] = 3, v->spacing[2] = 4;
    v->origin[0] = 1, v->origin[1] = 2, v->origin[2] = 3;
    vw_params p;
    vw_params_init(&p);
    p.prep.crop = 1;
    for (int a = 0; a < 3; a++) {
        p.prep.crop_lo[a] = 2 + (size_t)a;
        p.prep.crop_hi[a] = 14;
    }
    vw_classified *cv = NULL;
    assert_int_equal(vw_classify_volume(ctx, &cv, v, &p), VW_OK);
    vw_grid g;
    vw_classified_grid(cv, v, &p, &g);
    assert_int_equal(g.dim[0], 12);
    assert_int_equal(g.dim[2], 10);
    assert_true(g.origin[0] == 1 + 2 * 2 && g.origin[1] == 2 + 3 * 3 &&
                g.origin[2] == 3 + 4 * 4);
    assert_true(g.spacing[1] == 3);
    vw_classified_free(cv);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* Shells (gray, the default classification) merged with a red sphere of
 * another grid (coarser, shifted: resampled), and a sphere mesh: the
 * shear-warp image matches the ray caster's as for one volume (median
 * PSNR >= 35 dB over the views); the merge is visible in the image (the
 * red sphere changes it). */
static void test_merged_in_both_renderers(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *a = NULL, *b = NULL;
    assert_int_equal(vw_phantom(ctx, &a, "shells", 48), VW_OK);
    assert_int_equal(vw_phantom(ctx, &b, "sphere", 24), VW_OK);
    for (int k = 0; k < 3; k++) {
        b->spacing[k] = 1.25;
        /* centered at 42.4, 24.4, 26.4: poking out of the outer shell
         * (radius 18.8 about 23.5) toward +x */
        b->origin[k] = k == 0 ? 28 : 8 + 2 * k;
    }
    vw_params pa, pb;
    vw_params_init(&pa);
    vw_params_init(&pb);
    assert_int_equal(vw_preset_apply(ctx, &pb, "density-iso"), VW_OK);
    pb.channels = 3;
    vw_transfer_init(&pb.transfer);
    pb.transfer.niso = 1;
    pb.transfer.iso[0] = (vw_iso){ 0.5, VW_UNIT_WINDOW, 0.8, 1.0, { 1, 0.1, 0.1 } };
    pb.prep.window_mode = VW_WINDOW_VALUE;
    pb.prep.window[0] = 0, pb.prep.window[1] = 1;
    vw_classified *ca = NULL, *cb = NULL, *rb = NULL, *alone = NULL;
    assert_int_equal(vw_classify_volume(ctx, &ca, a, &pa), VW_OK);
    assert_int_equal(vw_classify_volume(ctx, &alone, a, &pa), VW_OK);
    assert_int_equal(vw_classify_volume(ctx, &cb, b, &pb), VW_OK);
    vw_grid g;
    vw_classified_grid(ca, a, &pa, &g);
    assert_int_equal(vw_classified_resample(ctx, &rb, cb, b->origin, &g), VW_OK);
    assert_int_equal(vw_classified_merge(ctx, &ca, rb), VW_OK);
    assert_int_equal(ca->channels, 3);
    assert_true(tm_median_psnr(ctx, ca, "merged volume") >= 35);
    /* the red sphere shows: the merged image is not the shells' alone */
    vw_image *m = tm_render(ctx, ca, 0, 0, VW_RENDERER_SHEARWARP);
    vw_image *s = tm_render(ctx, alone, 0, 0, VW_RENDERER_SHEARWARP);
    size_t red = 0, gray = 0;
    const uint8_t *pm = m->data, *ps = s->data;
    for (size_t i = 0; i < (size_t)m->width * (size_t)m->height; i++) {
        red += pm[3 * i] > pm[3 * i + 1] + 40;
        gray += ps[i] > 0 && abs(pm[3 * i] - ps[i]) <= 2 && pm[3 * i] == pm[3 * i + 2];
    }
    print_message("red pixels %zu, unchanged gray pixels %zu\n", red, gray);
    assert_true(red > 100 && gray > 1000);
    vw_image_free(m);
    vw_image_free(s);
    vw_classified_free(ca);
    vw_classified_free(cb);
    vw_classified_free(rb);
    vw_classified_free(alone);
    vw_volume_free(a);
    vw_volume_free(b);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_merge_formula),
        cmocka_unit_test(test_merge_gray_rgb_and_dims),
        cmocka_unit_test(test_merge_normals),
        cmocka_unit_test(test_resample),
        cmocka_unit_test(test_classified_grid),
        cmocka_unit_test(test_merged_in_both_renderers),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
