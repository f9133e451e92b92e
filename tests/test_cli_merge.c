/* test_cli_merge.c - --overlay, --atoms and --mesh on prep, render and
 * rotate. */
#include "tu_cli.h"
#include "tu_mesh.h"

#include <unistd.h>

static char phantom[512], other[512], stl[512];

static int setup(void **state)
{
    (void)state;
    snprintf(phantom, sizeof phantom, "%s", tu_tmp("shells.nrrd"));
    snprintf(other, sizeof other, "%s", tu_tmp("sphere.nrrd"));
    snprintf(stl, sizeof stl, "%s", tu_tmp("ball.stl"));
    /* a sphere mesh poking out of the shells toward +x */
    const double c[3] = { 36, 24, 24 };
    size_t n;
    float *tri = tm_icosphere(3, c, 8, &n);
    tm_write_stl_binary(stl, tri, n);
    free(tri);
    return tu_run(NULL, NULL, "phantom shells --size 48 -o '%s'", phantom) == 0 &&
                   tu_run(NULL, NULL, "phantom sphere --size 32 -o '%s'", other) == 0
               ? 0
               : -1;
}

/* The red pixels' count and mean column. */
static size_t red_centroid(const char *png, double *mean_u)
{
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img = NULL;
    assert_int_equal(vw_png_read(ctx, &img, png), VW_OK);
    size_t red = 0;
    double su = 0;
    const uint8_t *p = img->data;
    for (size_t i = 0; i < (size_t)img->width * (size_t)img->height; i++)
        if (p[3 * i] > p[3 * i + 1] + 40) {
            red++;
            su += (double)(i % (size_t)img->width);
        }
    *mean_u = red ? su / (double)red : 0;
    vw_image_free(img);
    tu_ctx_done(ctx);
    return red;
}

static size_t red_pixels(const char *png)
{
    return tm_red_pixels(png);
}

/* A mesh merged: the cache of prep renders as the volume file does (the
 * merge happens before the encodings, whichever path makes them), the
 * two renderers agree, the red mesh shows. */
static void test_mesh(void **state)
{
    (void)state;
    const char *opts = "--mesh-color red --elevation 10 --azimuth 30 --size 160";
    RUN_OK("render '%s' --mesh '%s' %s -o '%s'", phantom, stl,
                            opts, T("m_sw.png"));
    RUN_OK("render '%s' --mesh '%s' %s --renderer raycast -o '%s'",
                            phantom, stl, opts, T("m_rc.png"));
    RUN_OK("prep '%s' --mesh '%s' --mesh-color red -o '%s'",
                            phantom, stl, T("m.vwc"));
    RUN_OK("render '%s' --elevation 10 --azimuth 30 --size 160 "
                            "-o '%s'", T("m.vwc"), T("m_cache.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("m_sw.png"),
                            T("m_cache.png"));
    char *out;
    assert_int_equal(tu_run(&out, NULL, "compare '%s' '%s' --min-psnr 35", T("m_sw.png"),
                            T("m_rc.png")), 0);
    free(out);
    assert_true(red_pixels(T("m_sw.png")) > 200);
    /* a translucent mesh: the shells show through, fewer pixels stay red */
    RUN_OK("render '%s' --mesh '%s' %s --geometry-opacity 0.2 -o '%s'", phantom, stl, opts,
           T("m_t.png"));
    assert_true(red_pixels(T("m_t.png")) < red_pixels(T("m_sw.png")) / 2);
    assert_int_equal(tu_run(&out, NULL, "info '%s'", T("m.vwc")), 0);
    assert_non_null(strstr(out, "mesh="));
    free(out);
    /* rotate draws the same merged volume: its frame 0 is the render */
    RUN_OK("rotate '%s' --mesh '%s' %s --frames 4 -o '%s'",
                            phantom, stl, opts, T("rot_%d.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("m_sw.png"),
                            T("rot_0.png"));
}

/* A second volume with its own classification, placed on the first. */
static void test_overlay(void **state)
{
    (void)state;
    RUN_OK("render '%s' --overlay '%s' --overlay-window 0,1 "
                            "--overlay-iso 0.5w:1:1:red --size 160 -o '%s'", phantom, other,
                            T("o.png"));
    assert_true(red_pixels(T("o.png")) > 200);
    RUN_OK("render '%s' --overlay '%s' --overlay-window 0,1 --overlay-iso 0.5w:1:1:red "
           "--size 160 --renderer raycast -o '%s'", phantom, other, T("o_rc.png"));
    RUN_OK("compare '%s' '%s' --min-psnr 35", T("o.png"), T("o_rc.png"));
    /* --overlay-origin moves it (+x: to the right in the default view,
     * 160 pixels for the 47 mm of the grid, about 3.4 per mm), and
     * --overlay-spacing scales it (twice the size: four times the area) */
    RUN_OK("render '%s' --overlay '%s' --overlay-window 0,1 --overlay-iso 0.5w:1:1:red "
           "--overlay-origin 10,0,0 --size 160 -o '%s'", phantom, other, T("o10.png"));
    RUN_OK("render '%s' --overlay '%s' --overlay-window 0,1 --overlay-iso 0.5w:1:1:red "
           "--overlay-spacing 0.5,0.5,0.5 --size 160 -o '%s'", phantom, other, T("oh.png"));
    double u0, u10, uh;
    size_t n0 = red_centroid(T("o.png"), &u0), n10 = red_centroid(T("o10.png"), &u10);
    size_t nh = red_centroid(T("oh.png"), &uh);
    print_message("overlay: %zu red pixels at column %.1f; moved 10 mm: %zu at %.1f; half "
                  "the spacing: %zu\n", n0, u0, n10, u10, nh);
    assert_true(u10 - u0 > 20);
    assert_true(nh < n0 / 2);
}

/* Atoms on their map, with a crop: the ball and stick lands on the same
 * voxels of the density, the crop only moves the grid's origin.  The
 * cached volumes agree away from the crop's faces (where the density's
 * gradients are one-sided). */
static void test_atoms_with_crop(void **state)
{
    (void)state;
    char map[512], pdb[512];
    snprintf(map, sizeof map, "%s", tu_data("model/1orc_map.ccp4"));
    snprintf(pdb, sizeof pdb, "%s", tu_data("model/1orc.pdb"));
    RUN_OK("prep '%s' --preset density-iso --atoms '%s' "
                            "--atom-radius 0.7 --bond-radius 0.3 -o '%s'", map, pdb,
                            T("a.vwc"));
    RUN_OK("prep '%s' --preset density-iso --atoms '%s' "
                            "--atom-radius 0.7 --bond-radius 0.3 --crop 10:60,5:50,20: --crop-reframe "
                            "-o '%s'",
                            map, pdb, T("b.vwc"));
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *a = NULL, *b = NULL;
    assert_int_equal(vw_cache_read(ctx, &a, T("a.vwc"), NULL, 0), VW_OK);
    assert_int_equal(vw_cache_read(ctx, &b, T("b.vwc"), NULL, 0), VW_OK);
    assert_int_equal(a->channels, 3);
    assert_int_equal(b->dim[0], 50);
    size_t lo[3] = { 10, 5, 20 }, same = 0, visible = 0;
    for (size_t k = 2; k + 2 < b->dim[2]; k++)
        for (size_t j = 2; j + 2 < b->dim[1]; j++)
            for (size_t i = 2; i + 2 < b->dim[0]; i++) {
                const uint8_t *p = b->data + 4 * ((k * b->dim[1] + j) * b->dim[0] + i);
                const uint8_t *q =
                    a->data + 4 * (((k + lo[2]) * a->dim[1] + j + lo[1]) * a->dim[0] + i + lo[0]);
                same += memcmp(p, q, 4) == 0;
                visible += p[3] != 0;
            }
    size_t inner = (b->dim[0] - 4) * (b->dim[1] - 4) * (b->dim[2] - 4);
    assert_true(visible > 1000);
    assert_int_equal(same, inner);
    vw_classified_free(a);
    vw_classified_free(b);
    tu_ctx_done(ctx);
}

/* README's third example: lung1's tumour label over its CT (the same
 * grid), red inside the chest. */
static void test_label_over_ct(void **state)
{
    (void)state;
    char img[512], label[512];
    const char *p = tu_shared("lung1_image.nrrd");
    if (!p)
        tu_skip("lung1_image.nrrd not in samples/ (sh scripts/fetch-samples.sh)");
    snprintf(img, sizeof img, "%s", p);
    if (!(p = tu_shared("lung1_label.nrrd")))
        tu_skip("lung1_label.nrrd not in samples/ (sh scripts/fetch-samples.sh)");
    snprintf(label, sizeof label, "%s", p);
    RUN_OK("render '%s' --preset ct-bone --crop 120:320,200:480,18:48 --overlay '%s' "
           "--overlay-window 0,1 --overlay-iso 0.5w:1:1:red --elevation 30 --azimuth 20 "
           "-o '%s'", img, label, T("tumour.png"));
    size_t red = red_pixels(T("tumour.png"));
    print_message("lung1 tumour label: %zu red pixels\n", red);
    assert_true(red > 20);
}

static void test_errors(void **state)
{
    (void)state;
    char cmd[2048];
    snprintf(cmd, sizeof cmd, "render '%s' --atoms '%s' -o '%s'", phantom, T("none.pdb"),
             T("x.png"));
    expect(1, "none.pdb", cmd);
    /* a truncated STL: the reader's message, no image */
    size_t n;
    unsigned char *d = tu_slurp(stl, &n);
    tu_write(T("cut.stl"), d, n - 30);
    free(d);
    snprintf(cmd, sizeof cmd, "render '%s' --mesh '%s' -o '%s'", phantom, T("cut.stl"),
             T("x.png"));
    expect(1, "cut.stl: binary STL", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --atoms a.pdb --atom-radius -1 -o x.png", phantom);
    expect(2, "--atom-radius '-1'", cmd);
    /* an overlay's own errors say which overlay */
    snprintf(cmd, sizeof cmd, "render '%s' --overlay '%s' --overlay-iso bad -o x.png", phantom,
             other);
    expect(2, "voxwarp render: --overlay 1: --iso 'bad'", cmd);
    snprintf(cmd, sizeof cmd, "rotate '%s' --overlay '%s' --overlay '%s' --frames 2 -o 'x%%d.png'",
             phantom, other, T("none.nrrd"));
    expect(1, "voxwarp rotate: --overlay 2: reading", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --overlay-iso 0.5:1:1 -o x.png", phantom);
    expect(2, "give --overlay FILE first", cmd);
    snprintf(cmd, sizeof cmd, "render '%s' --mesh '%s' --mesh-color nocolor -o x.png", phantom,
             stl);
    expect(2, "--mesh-color 'nocolor'", cmd);
    RUN_OK("prep '%s' -o '%s'", phantom, T("p.vwc"));
    snprintf(cmd, sizeof cmd, "render '%s' --mesh '%s' -o x.png", T("p.vwc"), stl);
    expect(2, "need a volume file, not a cache", cmd);
    assert_false(access(T("x.png"), F_OK) == 0);
}

/* The whole image's mean level (any channel count). */
static double mean_level(const char *png)
{
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img = NULL;
    assert_int_equal(vw_png_read(ctx, &img, png), VW_OK);
    double s = 0;
    const uint8_t *p = img->data;
    size_t n = (size_t)img->width * (size_t)img->height * (size_t)img->channels;
    for (size_t i = 0; i < n; i++)
        s += p[i];
    vw_image_free(img);
    tu_ctx_done(ctx);
    return s / (double)n;
}

/* Brightness variation over the frames rot_<tag>_0.. 7 of a turn. */
static double turn_variation(const char *tag)
{
    double lo = 1e30, hi = 0;
    for (int k = 0; k < 8; k++) {
        char name[64];
        snprintf(name, sizeof name, "rot_%s_%d.png", tag, k);
        double m = mean_level(T(name));
        lo = m < lo ? m : lo;
        hi = m > hi ? m : hi;
    }
    return (hi - lo) / hi;
}

/* --lighting camera with merged volumes: an atom (a ball on an empty
 * volume) and an overlay keep their normals, so a turn keeps their lit
 * side toward the viewer (baked: it turns away); a mesh in camera mode
 * renders as its prep cache does, and rotate's frame 0 is the render. */
static void test_camera_lighting(void **state)
{
    (void)state;
    static uint8_t zero[32 * 32 * 32];
    char hdr[] = "NRRD0004\ntype: uchar\ndimension: 3\nsizes: 32 32 32\nencoding: raw\n\n";
    unsigned char buf[sizeof hdr - 1 + sizeof zero];
    memcpy(buf, hdr, sizeof hdr - 1);
    memcpy(buf + sizeof hdr - 1, zero, sizeof zero);
    tu_write(T("empty.nrrd"), buf, sizeof buf);
    static const char pdb[] =
        "ATOM      1  O   HOH A   1      15.500  15.500  15.500  1.00  0.00           O\n";
    tu_write(T("one.pdb"), pdb, sizeof pdb - 1);
    double v[2];
    for (int m = 0; m < 2; m++) {
        RUN_OK("rotate '%s' --atoms '%s' --atom-radius 9 --elevation 20 --size 64 --frames 8 "
               "--lighting %s -o '%s'", T("empty.nrrd"), T("one.pdb"), m ? "camera" : "baked",
               T(m ? "rot_ac_%d.png" : "rot_ab_%d.png"));
        v[m] = turn_variation(m ? "ac" : "ab");
    }
    print_message("atom turn: brightness varies %.3f baked, %.3f camera\n", v[0], v[1]);
    assert_true(v[1] < 0.10);
    assert_true(v[0] > 2 * v[1] && v[0] > 0.10);
    /* an overlay, resampled (half the spacing, off the grid's voxels) */
    const char *ov = "--overlay-window 0,1 --overlay-iso 0.5w:1:1:red --overlay-spacing "
                     "0.8,0.8,0.8 --overlay-origin 3.1,3.1,3.1 --elevation 20 --size 64";
    RUN_OK("rotate '%s' --overlay '%s' %s --frames 8 --lighting camera -o '%s'",
           T("empty.nrrd"), other, ov, T("rot_oc_%d.png"));
    double vo = turn_variation("oc");
    print_message("overlay turn (camera): brightness varies %.3f\n", vo);
    assert_true(vo < 0.10);
    assert_true(red_pixels(T("rot_oc_0.png")) > 200);
    RUN_OK("render '%s' --overlay '%s' %s --lighting camera -o '%s'", T("empty.nrrd"), other,
           ov, T("oc.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("oc.png"), T("rot_oc_0.png"));
    /* a mesh: prep's camera cache (with the normals) renders as the volume */
    const char *opts = "--mesh-color red --elevation 10 --azimuth 30 --size 96";
    RUN_OK("render '%s' --mesh '%s' %s --lighting camera -o '%s'", phantom, stl, opts,
           T("mc.png"));
    RUN_OK("prep '%s' --mesh '%s' --mesh-color red --lighting camera -o '%s'", phantom, stl,
           T("mc.vwc"));
    RUN_OK("render '%s' --elevation 10 --azimuth 30 --size 96 -o '%s'", T("mc.vwc"),
           T("mc_cache.png"));
    RUN_OK("compare '%s' '%s' --max-rmse 0", T("mc.png"), T("mc_cache.png"));
    assert_true(red_pixels(T("mc.png")) > 100);
    char *out;
    assert_int_equal(tu_run(&out, NULL, "info '%s'", T("mc.vwc")), 0);
    assert_non_null(strstr(out, "lighting=camera"));
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_mesh),
        cmocka_unit_test(test_overlay),
        cmocka_unit_test(test_atoms_with_crop),
        cmocka_unit_test(test_label_over_ct),
        cmocka_unit_test(test_errors),
        cmocka_unit_test(test_camera_lighting),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
