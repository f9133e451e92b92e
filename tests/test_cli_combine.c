/* test_cli_combine.c - --part/--part-region (figure 8 from two caches),
 * --carve, --keep, --mask and --probability on prep, render and rotate. */
#include "tu_cli.h"

#include <math.h>
#include <unistd.h>

static char phantom[512], gray[512], red[512];

static int setup(void **state)
{
    (void)state;
    snprintf(phantom, sizeof phantom, "%s", tu_tmp("shells.nrrd"));
    snprintf(gray, sizeof gray, "%s", tu_tmp("gray.vwc"));
    snprintf(red, sizeof red, "%s", tu_tmp("red.vwc"));
    return tu_run(NULL, NULL, "phantom shells --size 40 -o '%s'", phantom) == 0 &&
                   tu_run(NULL, NULL, "prep '%s' -o '%s'", phantom, gray) == 0 &&
                   tu_run(NULL, NULL, "prep '%s' --color rgb --iso 0.5:0.8:1:red -o '%s'",
                          phantom, red) == 0
               ? 0
               : -1;
}

static vw_classified *read_cache(vw_ctx *ctx, const char *path)
{
    vw_classified *cv = NULL;
    if (vw_cache_read(ctx, &cv, path, NULL, 0))
        fail_msg("%s: %s", path, vw_ctx_error(ctx));
    return cv;
}

/* A u8 or f32 NRRD of 40^3 voxels whose value is f(i, j, k). */
static void write_nrrd(const char *path, int f32, double (*f)(size_t, size_t, size_t))
{
    const size_t n = 40;
    size_t es = f32 ? 4 : 1;
    char hdr[200];
    int h = snprintf(hdr, sizeof hdr, "NRRD0004\ntype: %s\ndimension: 3\nsizes: 40 40 40\n"
                     "endian: little\nencoding: raw\n\n", f32 ? "float" : "uint8");
    unsigned char *buf = malloc((size_t)h + n * n * n * es);
    memcpy(buf, hdr, (size_t)h);
    unsigned char *d = buf + h;
    for (size_t k = 0; k < n; k++)
        for (size_t j = 0; j < n; j++)
            for (size_t i = 0; i < n; i++, d += es) {
                double v = f(i, j, k);
                if (f32) {
                    float x = (float)v;
                    memcpy(d, &x, 4); /* the test machines are little-endian */
                } else {
                    *d = (uint8_t)v;
                }
            }
    tu_write(path, buf, (size_t)h + n * n * n * es);
    free(buf);
}

/* labels: 1 where i < 20 and j odd, 2 where k >= 25, else 0 */
static double labels(size_t i, size_t j, size_t k)
{
    return k >= 25 ? 2 : i < 20 && (j & 1) ? 1 : 0;
}

/* labels of the shells phantom's two inner spheres (r 0.55 and 0.3 of
 * [-1, 1]), as a segmentation of it: 2 inside the inner one, 1 around */
static double shell_labels(size_t i, size_t j, size_t k)
{
    double x = -1 + i / 19.5, y = -1 + j / 19.5, z = -1 + k / 19.5, r = sqrt(x * x + y * y + z * z);
    return r < 0.3 ? 2 : r < 0.55 ? 1 : 0;
}

static double half_prob(size_t i, size_t j, size_t k)
{
    (void)j, (void)k;
    return i < 10 ? 0 : 0.5;
}

/* Figure 8 from two caches: the combined cache of prep holds the red
 * cache's voxels on the +x half and the gray's (in RGB) on the other,
 * exactly; rendering the two caches, the volume file with the red cache,
 * and the combined cache give one image; rotate draws it too; both
 * renderers agree; info shows the part. */
static void test_figure8(void **state)
{
    (void)state;
    RUN_OK("prep '%s' --part '%s' --part-region half:1,0,0 -o '%s'", gray, red, T("f8.vwc"));
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *f8 = read_cache(ctx, T("f8.vwc")), *g = read_cache(ctx, gray),
                  *r = read_cache(ctx, red);
    assert_int_equal(f8->channels, 3);
    size_t v = 0, nin = 0;
    for (size_t k = 0; k < 40; k++)
        for (size_t j = 0; j < 40; j++)
            for (size_t i = 0; i < 40; i++, v++) {
                const uint8_t *o = f8->data + 4 * v;
                if (i >= 20) { /* x - 19.5 >= 0 */
                    assert_memory_equal(o, r->data + 4 * v, 4);
                    nin += r->data[4 * v + 3] != 0;
                } else {
                    const uint8_t *s = g->data + 2 * v;
                    const uint8_t want[4] = { s[0], s[0], s[0], s[1] };
                    assert_memory_equal(o, want, 4);
                }
            }
    assert_true(nin > 100);
    vw_classified_free(f8);
    vw_classified_free(g);
    vw_classified_free(r);
    tu_ctx_done(ctx);
    const char *view = "--azimuth 30 --elevation 15 --size 128";
    RUN_OK("render '%s' --part '%s' --part-region half:1,0,0 %s -o '%s'", gray, red, view,
           T("a.png"));
    RUN_OK("render '%s' --part '%s' --part-region half:1,0,0 %s -o '%s'", phantom, red, view,
           T("b.png"));
    RUN_OK("render '%s' %s -o '%s'", T("f8.vwc"), view, T("c.png"));
    RUN_OK("rotate '%s' --part '%s' --part-region half:1,0,0 %s --frames 3 -o '%s'", gray,
           red, view, T("r_%d.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("a.png"), T("b.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("a.png"), T("c.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("a.png"), T("r_0.png"));
    RUN_OK("render '%s' %s --renderer raycast -o '%s'", T("f8.vwc"), view, T("rc.png"));
    RUN_OK("compare '%s' '%s' --min-psnr 35", T("c.png"), T("rc.png"));
    char *out = NULL;
    assert_int_equal(tu_run(&out, NULL, "info '%s'", T("f8.vwc")), 0);
    assert_non_null(strstr(out, "part="));
    assert_non_null(strstr(out, "region=half:1,0,0"));
    free(out);
}

/* A label volume as a mask: remove takes exactly its nonzero voxels
 * away, keep all others, --carve mask:FILE:2 label 2 only; a box carve
 * and a keep box do the same with indices; the mask on a volume cut by
 * a reframing crop is placed by the crop (nearest voxel). */
static void test_mask_and_carve(void **state)
{
    (void)state;
    write_nrrd(T("lab.nrrd"), 0, labels);
    RUN_OK("prep '%s' --mask '%s:remove' -o '%s'", phantom, T("lab.nrrd"), T("rm.vwc"));
    RUN_OK("prep '%s' --mask '%s' -o '%s'", phantom, T("lab.nrrd"), T("kp.vwc"));
    RUN_OK("prep '%s' --carve 'mask:%s:2' -o '%s'", phantom, T("lab.nrrd"), T("c2.vwc"));
    RUN_OK("prep '%s' --carve box:0,0,0,19,39,39 --keep box:0,0,10,39,39,39 -o '%s'", phantom,
           T("box.vwc"));
    RUN_OK("prep '%s' --crop 5:35,:,20: --crop-reframe --mask '%s' -o '%s'", phantom,
           T("lab.nrrd"), T("crop.vwc"));
    RUN_OK("prep '%s' --crop 5:35,:,20: --crop-reframe -o '%s'", phantom, T("crop0.vwc"));
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *g = read_cache(ctx, gray), *rm = read_cache(ctx, T("rm.vwc")),
                  *kp = read_cache(ctx, T("kp.vwc")), *c2 = read_cache(ctx, T("c2.vwc")),
                  *bx = read_cache(ctx, T("box.vwc")), *cr = read_cache(ctx, T("crop.vwc")),
                  *c0 = read_cache(ctx, T("crop0.vwc"));
    const uint8_t zero[2] = { 0, 0 };
    size_t v = 0, removed = 0;
    for (size_t k = 0; k < 40; k++)
        for (size_t j = 0; j < 40; j++)
            for (size_t i = 0; i < 40; i++, v++) {
                double l = labels(i, j, k);
                const uint8_t *orig = g->data + 2 * v;
                assert_memory_equal(rm->data + 2 * v, l ? zero : orig, 2);
                assert_memory_equal(kp->data + 2 * v, l ? orig : zero, 2);
                assert_memory_equal(c2->data + 2 * v, l == 2 ? zero : orig, 2);
                assert_memory_equal(bx->data + 2 * v, i >= 20 && k >= 10 ? orig : zero, 2);
                removed += l && orig[1];
            }
    assert_true(removed > 100);
    assert_int_equal(cr->dim[0], 30);
    assert_int_equal(cr->dim[2], 20);
    v = 0;
    for (size_t k = 0; k < 20; k++)
        for (size_t j = 0; j < 40; j++)
            for (size_t i = 0; i < 30; i++, v++)
                assert_memory_equal(cr->data + 2 * v,
                                    labels(i + 5, j, k + 20) ? c0->data + 2 * v : zero, 2);
    vw_classified *all[] = { g, rm, kp, c2, bx, cr, c0 };
    for (size_t a = 0; a < sizeof all / sizeof all[0]; a++)
        vw_classified_free(all[a]);
    tu_ctx_done(ctx);
    /* the volume file path and the cache path carve alike */
    RUN_OK("render '%s' --mask '%s:remove' -o '%s'", phantom, T("lab.nrrd"), T("m1.png"));
    RUN_OK("render '%s' -o '%s'", T("rm.vwc"), T("m2.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("m1.png"), T("m2.png"));
}

/* labels() as an MRC map (mode 0, 1 A voxels) whose ORIGIN words put
 * voxel 0 at (100, 200, 300) */
static void write_mrc(const char *path)
{
    unsigned char *b = calloc(1, 1024 + 64000);
    int32_t w[24] = { 40, 40, 40, 0, 0, 0, 0, 40, 40, 40 };
    float cell[6] = { 40, 40, 40, 90, 90, 90 }, origin[3] = { 100, 200, 300 };
    memcpy(b, w, 40);
    memcpy(b + 40, cell, sizeof cell);
    int32_t axes[3] = { 1, 2, 3 };
    memcpy(b + 64, axes, sizeof axes);
    memcpy(b + 196, origin, sizeof origin);
    memcpy(b + 208, "MAP ", 4);
    b[212] = 0x44, b[213] = 0x44;
    unsigned char *d = b + 1024;
    for (size_t k = 0; k < 40; k++)
        for (size_t j = 0; j < 40; j++)
            for (size_t i = 0; i < 40; i++)
                *d++ = (unsigned char)labels(i, j, k);
    tu_write(path, b, 1024 + 64000);
    free(b);
}

/* A cache keeps no origin: a mask with one is taken to start where the
 * cache does (the same voxels as the mask without an origin); on a volume
 * file at origin 0 the same mask lies elsewhere (nothing removed). */
static void test_mask_on_cache_with_origin(void **state)
{
    (void)state;
    write_nrrd(T("lab0.nrrd"), 0, labels);
    write_mrc(T("lab.mrc"));
    RUN_OK("prep '%s' --mask '%s:remove' -o '%s'", gray, T("lab.mrc"), T("c_mrc.vwc"));
    RUN_OK("prep '%s' --mask '%s:remove' -o '%s'", gray, T("lab0.nrrd"), T("c_nrrd.vwc"));
    RUN_OK("prep '%s' --mask '%s:remove' -o '%s'", phantom, T("lab.mrc"), T("v_mrc.vwc"));
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *a = read_cache(ctx, T("c_mrc.vwc")), *b = read_cache(ctx, T("c_nrrd.vwc")),
                  *c = read_cache(ctx, T("v_mrc.vwc")), *g = read_cache(ctx, gray);
    assert_memory_equal(a->data, b->data, 2 * 64000);
    assert_memory_equal(c->data, g->data, 2 * 64000);
    assert_memory_not_equal(a->data, g->data, 2 * 64000);
    vw_classified_free(a);
    vw_classified_free(b);
    vw_classified_free(c);
    vw_classified_free(g);
    tu_ctx_done(ctx);
}

/* Probability 0.5 halves the opacity, 0 removes the voxel; a 0..255
 * volume (255 = 1) leaves it as it was. */
static void test_probability(void **state)
{
    (void)state;
    write_nrrd(T("p.nrrd"), 1, half_prob);
    RUN_OK("prep '%s' --probability '%s' -o '%s'", phantom, T("p.nrrd"), T("p.vwc"));
    write_nrrd(T("full.nrrd"), 0, labels); /* labels 0..2: read as 0..255 with :255 */
    RUN_OK("prep '%s' --probability '%s:255' -o '%s'", phantom, T("full.nrrd"),
           T("p255.vwc"));
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *g = read_cache(ctx, gray), *p = read_cache(ctx, T("p.vwc")),
                  *q = read_cache(ctx, T("p255.vwc"));
    size_t v = 0, halved = 0;
    for (size_t k = 0; k < 40; k++)
        for (size_t j = 0; j < 40; j++)
            for (size_t i = 0; i < 40; i++, v++) {
                unsigned a = g->data[2 * v + 1];
                unsigned want = i < 10 ? 0 : (unsigned)lrint(a * 0.5);
                assert_int_equal(p->data[2 * v + 1], want);
                halved += want && want < a;
                assert_int_equal(q->data[2 * v + 1],
                                 (unsigned)lrint(a * (labels(i, j, k) / 255.0)));
            }
    assert_true(halved > 100);
    vw_classified_free(g);
    vw_classified_free(p);
    vw_classified_free(q);
    tu_ctx_done(ctx);
}

/* Count of pixels where channel c dominates (> 30, the others below
 * frac of it). */
static size_t dominant_by(const char *png, int c, double frac)
{
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img = NULL;
    assert_int_equal(vw_png_read(ctx, &img, png), VW_OK);
    assert_int_equal(img->channels, 3);
    size_t n = 0;
    const uint8_t *p = img->data;
    for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; i++, p += 3)
        n += p[c] > 30 && p[(c + 1) % 3] < p[c] * frac && p[(c + 2) % 3] < p[c] * frac;
    vw_image_free(img);
    tu_ctx_done(ctx);
    return n;
}

static size_t dominant(const char *png, int c) { return dominant_by(png, c, 0.125); }

/* A label map with a color table: its labels' colors appear (label 1
 * red, 2 green), in both formats of table; tinting colors the shells by
 * the labels; the cache of prep holds the same. */
static void test_label_map(void **state)
{
    (void)state;
    write_nrrd(T("lm.nrrd"), 0, labels);
    const char *ct = "1 one 255 0 0 255\n2 two 0 255 0 255\n";
    tu_write(T("lm.ctbl"), ct, strlen(ct));
    RUN_OK("render '%s' --label-map '%s' --color-table '%s' --elevation 20 -o '%s'", phantom,
           T("lm.nrrd"), T("lm.ctbl"), T("lm.png"));
    size_t r = dominant(T("lm.png"), 0), g = dominant(T("lm.png"), 1);
    print_message("label map: red %zu, green %zu pixels\n", r, g);
    assert_true(r > 300 && g > 300);
    RUN_OK("prep '%s' --label-map '%s' --color-table '%s' -o '%s'", phantom, T("lm.nrrd"),
           T("lm.ctbl"), T("lm.vwc"));
    RUN_OK("render '%s' --elevation 20 -o '%s'", T("lm.vwc"), T("lm2.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("lm.png"), T("lm2.png"));
    /* ITK-SNAP's format: label 1 red, 2 green at opacity 0.5 */
    char itk[512]; /* tu_data's buffer is tu_tmp's */
    snprintf(itk, sizeof itk, "%s", tu_data("itksnap-labels.txt"));
    RUN_OK("render '%s' --label-map '%s' --color-table '%s' --elevation 20 -o '%s'", phantom,
           T("lm.nrrd"), itk, T("lm3.png"));
    assert_true(dominant(T("lm3.png"), 0) > 300);
    /* the translucent green shows the red through it: not the opaque one */
    assert_int_not_equal(tu_run(NULL, NULL, "compare '%s' '%s' --max-rmse 1", T("lm.png"),
                                T("lm3.png")), 0);
    /* tint: the gray shells become red and green where the labels are
     * (label 1 on every other row: mixed with gray along the rays) */
    RUN_OK("render '%s' --label-map '%s' --color-table '%s' --label-mode tint -o '%s'",
           phantom, T("lm.nrrd"), T("lm.ctbl"), T("tint.png"));
    assert_true(dominant_by(T("tint.png"), 0, 0.75) > 100 && dominant(T("tint.png"), 1) > 100);
    /* camera lighting: tinting keeps the normals; a replacing label map
     * is drawn in the camera mode too (its cache has the normals), and
     * lit by the camera's light it shows its colors from behind as well */
    RUN_OK("render '%s' --lighting camera --label-map '%s' --color-table '%s' --label-mode tint "
           "-o '%s'", phantom, T("lm.nrrd"), T("lm.ctbl"), T("tintc.png"));
    assert_true(dominant_by(T("tintc.png"), 0, 0.75) > 100);
    RUN_OK("prep '%s' --lighting camera --label-map '%s' --color-table '%s' -o '%s'", phantom,
           T("lm.nrrd"), T("lm.ctbl"), T("lmc.vwc"));
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *lc = read_cache(ctx, T("lmc.vwc"));
    assert_non_null(lc->normal);
    vw_classified_free(lc);
    tu_ctx_done(ctx);
    for (int az = 0; az <= 180; az += 180) {
        RUN_OK("render '%s' --elevation 20 --azimuth %d -o '%s'", T("lmc.vwc"), az, T("c.png"));
        RUN_OK("render '%s' --lighting camera --label-map '%s' --color-table '%s' --elevation 20 "
               "--azimuth %d -o '%s'", phantom, T("lm.nrrd"), T("lm.ctbl"), az, T("c2.png"));
        RUN_OK("compare '%s' '%s' --max-rmse 0", T("c.png"), T("c2.png"));
        assert_true(dominant(T("c.png"), 0) > 300 && dominant(T("c.png"), 1) > 300);
    }
}

/* A segmentation of the shells: --label-normals intensity shades its
 * staircase with the volume's gradient (another image than the labels'
 * own normals; the cache records it; a cache has no data for it);
 * --label-interfaces draws each label's surface, so the inner label
 * appears green through the faint red one, which alone hides it; neither
 * goes with tinting. */
static void test_label_surfaces(void **state)
{
    (void)state;
    write_nrrd(T("lm.nrrd"), 0, shell_labels);
    const char *ct = "1 one 255 0 0 100\n2 two 0 255 0 255\n";
    tu_write(T("lm.ctbl"), ct, strlen(ct));
    const char *lm = "--elevation 20 --label-smooth 0";
    RUN_OK("render '%s' --label-map '%s' --color-table '%s' %s -o '%s'", phantom, T("lm.nrrd"),
           T("lm.ctbl"), lm, T("a.png"));
    RUN_OK("render '%s' --label-map '%s' --color-table '%s' %s --label-normals intensity "
           "-o '%s'", phantom, T("lm.nrrd"), T("lm.ctbl"), lm, T("b.png"));
    RUN_OK("render '%s' --label-map '%s' --color-table '%s' %s --label-interfaces -o '%s'",
           phantom, T("lm.nrrd"), T("lm.ctbl"), lm, T("c.png"));
    size_t ga = dominant_by(T("a.png"), 1, 0.9), gc = dominant_by(T("c.png"), 1, 0.9);
    print_message("segmented shells: green %zu pixels as one surface, %zu with interfaces\n",
                  ga, gc);
    assert_true(ga < 10 && gc > 100);
    assert_true(dominant(T("b.png"), 0) > 300);
    char cmd[2048];
    /* the shells' edges are a voxel wide: a few voxels of each surface change */
    snprintf(cmd, sizeof cmd, "compare '%s' '%s' --max-rmse 0.3", T("a.png"), T("b.png"));
    expect(1, "", cmd);
    snprintf(cmd, sizeof cmd, "compare '%s' '%s' --max-rmse 1", T("a.png"), T("c.png"));
    expect(1, "", cmd);
    RUN_OK("prep '%s' --label-map '%s' --color-table '%s' --label-smooth 0 --label-normals "
           "intensity -o '%s'", phantom, T("lm.nrrd"), T("lm.ctbl"), T("b.vwc"));
    RUN_OK("render '%s' --elevation 20 -o '%s'", T("b.vwc"), T("b2.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("b.png"), T("b2.png"));
    char *out = NULL;
    assert_int_equal(tu_run(&out, NULL, "info '%s'", T("b.vwc")), 0);
    assert_non_null(strstr(out, "label-normals=intensity"));
    free(out);
    snprintf(cmd, sizeof cmd, "render '%s' --label-map '%s' --color-table '%s' --label-normals "
             "intensity -o '%s'", gray, T("lm.nrrd"), T("lm.ctbl"), T("x.png"));
    expect(2, "needs the volume file's data", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --label-map '%s' --color-table '%s' --label-mode tint "
             "--label-interfaces -o '%s'", phantom, T("lm.nrrd"), T("lm.ctbl"), T("x.png"));
    expect(2, "go with --label-mode replace", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --label-normals gradient -o '%s'", phantom,
             T("x.png"));
    expect(2, "expected label or intensity", cmd);
}

/* lung1's tumour label (when fetched): drawn red, and tinting the bone
 * classification. */
static void test_label_map_lung1(void **state)
{
    (void)state;
    const char *ct = "1 tumour 255 0 0 255\n";
    tu_write(T("lung.ctbl"), ct, strlen(ct));
    char img[512], label[512];
    const char *p = tu_shared("lung1_image.nrrd");
    if (!p)
        tu_skip("lung1_image.nrrd not in samples/ (sh scripts/fetch-samples.sh)");
    snprintf(img, sizeof img, "%s", p);
    if (!(p = tu_shared("lung1_label.nrrd")))
        tu_skip("lung1_label.nrrd not in samples/ (sh scripts/fetch-samples.sh)");
    snprintf(label, sizeof label, "%s", p);
    RUN_OK("render '%s' --preset ct-bone --label-map '%s' --color-table '%s' --label-mode tint "
           "--elevation 30 -o '%s'", img, label, T("lung.ctbl"), T("lung.png"));
    RUN_OK("render '%s' --preset ct-bone --label-map '%s' --color-table '%s' --elevation 30 "
           "-o '%s'", img, label, T("lung.ctbl"), T("tumour.png"));
    /* (tinting ct-bone shows no red: the tumour is soft tissue, which
     * that preset leaves transparent; the run checks the label map and
     * the CT share a grid) */
    size_t drawn = dominant(T("tumour.png"), 0);
    print_message("lung1 tumour label: %zu red pixels\n", drawn);
    assert_true(drawn > 20);
}

static void test_errors(void **state)
{
    (void)state;
    char cmd[4096], xo[512];
    snprintf(xo, sizeof xo, "%s", tu_tmp("x.png"));
    snprintf(cmd, sizeof cmd, "render '%s' --part '%s' -o '%s'", gray, red, xo);
    expect(2, "--part", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --part-region half:1,0,0 -o '%s'", gray, xo);
    expect(2, "give --part CACHE first", cmd);
    const char *bad[] = { "half:0,0,0", "half:1,0", "half:1,0,0,nan", "box:1,2,3",
                          "box:5,0,0,4,1,1", "box:0.5,0,0,1,1,1", "ball:1", "mask:" };
    for (size_t b = 0; b < sizeof bad / sizeof bad[0]; b++) {
        snprintf(cmd, sizeof cmd, "render '%s' --carve '%s' -o '%s'", gray, bad[b], xo);
        char want[100];
        snprintf(want, sizeof want, "--carve '%s': expected half:", bad[b]);
        expect(2, want, cmd);
    }
    snprintf(cmd, sizeof cmd, "render '%s' --part '%s' --part-region half:1,0,0 "
             "--part-region half:0,1,0 -o '%s'", gray, red, xo);
    expect(2, "has its region already", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --part '%s' --part-region half:1,0,0 -o '%s'", gray,
             phantom, xo);
    expect(2, "not a classified-volume cache", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --mask '%s' -o '%s'", gray, T("none.nrrd"), xo);
    expect(1, "none.nrrd", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --probability '%s' --probability '%s' -o '%s'",
             gray, phantom, phantom, xo);
    expect(2, "given already", cmd);
    /* labels up to 2 are no probabilities of full scale 1 */
    write_nrrd(T("lab2.nrrd"), 0, labels);
    snprintf(cmd, sizeof cmd, "render '%s' --probability '%s:1' -o '%s'", phantom,
             T("lab2.nrrd"), xo);
    expect(1, "above its full scale 1", cmd);
    /* a part of another size */
    RUN_OK("phantom shells --size 24 -o '%s'", T("small.nrrd"));
    RUN_OK("prep '%s' -o '%s'", T("small.nrrd"), T("small.vwc"));
    snprintf(cmd, sizeof cmd, "render '%s' --part '%s' --part-region half:1,0,0 -o '%s'",
             gray, T("small.vwc"), xo);
    expect(1, "both must classify the same data", cmd);
    /* rotate knows no command name while parsing: the message is the same */
    snprintf(cmd, sizeof cmd, "rotate '%s' --carve bad --frames 2 -o '%s/x%%d.png'", gray, tu_tmpdir());
    expect(2, "voxwarp rotate: --carve 'bad': expected", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --label-map '%s' -o '%s'", gray, phantom, xo);
    expect(2, "--label-map and --color-table go together", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --label-mode paint -o '%s'", gray, xo);
    expect(2, "--label-mode 'paint': expected replace or tint", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --label-smooth -1 -o '%s'", gray, xo);
    expect(2, "--label-smooth '-1'", cmd);
    tu_write(T("bad.ctbl"), "1 a 0 0 0 255\n2 b 0 0 0\n", 24);
    snprintf(cmd, sizeof cmd, "render '%s' --label-map '%s' --color-table '%s' -o '%s'", gray,
             phantom, T("bad.ctbl"), xo);
    expect(1, "bad.ctbl:2: expected LABEL NAME R G B A", cmd);
    /* the phantom's values are no labels */
    char slicer[512];
    snprintf(slicer, sizeof slicer, "%s", tu_data("slicer-colors.ctbl"));
    snprintf(cmd, sizeof cmd, "render '%s' --label-map '%s' --color-table '%s' -o '%s'",
             phantom, phantom, slicer, xo);
    expect(1, "not a label", cmd);
    assert_false(access(xo, F_OK) == 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_figure8),
        cmocka_unit_test(test_mask_and_carve),
        cmocka_unit_test(test_mask_on_cache_with_origin),
        cmocka_unit_test(test_probability),
        cmocka_unit_test(test_label_map),
        cmocka_unit_test(test_label_surfaces),
        cmocka_unit_test(test_label_map_lung1),
        cmocka_unit_test(test_errors),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
