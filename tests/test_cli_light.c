/* test_cli_light.c - --light is in the eye coordinates of the first view,
 * whatever the volume's default up axis: a light from the picture's right
 * lights the right half of a sphere, also for a VolPack .den file, which
 * stands on -y instead of +z. */
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

enum { N = 24 };

/* A sphere of value 200 in a .den file (62-byte header: map_version 1,
 * then min / max / length per axis for the original, extracted and map
 * volumes, map_warps, map_length), or as NRRD. */
static void write_sphere(const char *path, int den)
{
    static uint8_t vox[N * N * N];
    for (int k = 0; k < N; k++)
        for (int j = 0; j < N; j++)
            for (int i = 0; i < N; i++) {
                double x = i - 11.5, y = j - 11.5, z = k - 11.5;
                vox[(k * N + j) * N + i] = x * x + y * y + z * z < 8.0 * 8.0 ? 200 : 0;
            }
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    if (den) {
        int16_t h[28] = { 1 };
        for (int part = 0; part < 3; part++)
            for (int a = 0; a < 3; a++) {
                h[1 + part * 9 + 3 + a] = N - 1;
                h[1 + part * 9 + 6 + a] = N;
            }
        int32_t len = N * N * N;
        assert_int_equal(fwrite(h, 2, 28, fp), 28); /* host order: map_version says */
        int16_t warps = 0;
        assert_int_equal(fwrite(&warps, 2, 1, fp), 1);
        assert_int_equal(fwrite(&len, 4, 1, fp), 1);
    } else {
        fprintf(fp, "NRRD0004\ntype: uchar\ndimension: 3\nsizes: %d %d %d\nencoding: raw\n\n",
                N, N, N);
    }
    assert_int_equal(fwrite(vox, 1, sizeof vox, fp), sizeof vox);
    fclose(fp);
}

/* Mean brightness of the left and the right half of a gray PNG. */
static void halves(const char *png, double *left, double *right)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img;
    assert_int_equal(vw_png_read(ctx, &img, png), VW_OK);
    assert_int_equal(img->channels, 1);
    double l = 0, r = 0;
    for (int y = 0; y < img->height; y++) {
        const uint8_t *row = (const uint8_t *)img->data + (size_t)y * img->stride;
        for (int x = 0; x < img->width; x++)
            *(x < img->width / 2 ? &l : &r) += row[x];
    }
    *left = l;
    *right = r;
    vw_image_free(img);
    vw_ctx_free(ctx);
}

static void check(int den)
{
    char vol[512], png[512];
    snprintf(vol, sizeof vol, "%s", tu_tmp(den ? "sphere.den" : "sphere.nrrd"));
    write_sphere(vol, den);
    snprintf(png, sizeof png, "%s", tu_tmp("light.png"));
    for (int side = -1; side <= 1; side += 2) {
        char *err = NULL;
        int rc = tu_run(NULL, &err, "render '%s' --size 64 --one-sided --ambient 0 --specular 0 "
                        "--light %d,0,0.3 -o '%s'", vol, side, png);
        if (rc != 0)
            fail_msg("render failed: %s", err ? err : "");
        free(err);
        double l, r;
        halves(png, &l, &r);
        /* the lit half is clearly the brighter one */
        if (side > 0)
            assert_true(r > 2 * l);
        else
            assert_true(l > 2 * r);
    }
}

static void test_light_nrrd(void **s) { (void)s; check(0); }
static void test_light_den(void **s) { (void)s; check(1); }

/* The baked mode has one light: a second --light is a usage error, not a silent
 * replacement of the first (prep, render and rotate alike). */
static void test_light_twice_refused(void **state)
{
    (void)state;
    char vol[512], out[600];
    snprintf(vol, sizeof vol, "%s", tu_tmp("twice.nrrd"));
    write_sphere(vol, 0);
    static const char *const cmds[][3] = { { "render", "--size 16", "x.png" },
                                           { "rotate", "--size 16", "f_%d.png" },
                                           { "prep", "", "x.vwc" } };
    for (int c = 0; c < 3; c++) {
        char *err = NULL;
        snprintf(out, sizeof out, "%s/%s", tu_tmpdir(), cmds[c][2]);
        int st = tu_run(NULL, &err, "%s '%s' --light 1,0,0 %s --light=0,1,0 -o '%s'",
                        cmds[c][0], vol, cmds[c][1], out);
        if (st != 2 || !strstr(err, "--light '0,1,0': --light was given already"))
            fail_msg("%s with two --light: status %d, stderr %s", cmds[c][0], st, err);
        free(err);
    }
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --light 1,0,0 --size 16 -o '%s/one.png'", vol,
                            tu_tmpdir()), 0);
}

/* Mean brightness of a gray PNG. */
static double mean_png(const char *png)
{
    double l, r;
    halves(png, &l, &r);
    return l + r;
}

/* --lighting camera: a turntable keeps the lit side toward the viewer (the
 * frames' brightness varies by < 10 %, baked by more); several --light and
 * the presets; a cache of the mode renders as the volume does and takes
 * the lights, a baked cache refuses them; the errors name the option. */
static void test_camera_mode(void **state)
{
    (void)state;
    char vol[512], pat[600], f[600], cache[600], a[600], b[600];
    snprintf(vol, sizeof vol, "%s", tu_tmp("cam.nrrd"));
    write_sphere(vol, 0);
    double lo[2] = { 1e30, 1e30 }, hi[2] = { 0, 0 };
    for (int m = 0; m < 2; m++) {
        snprintf(pat, sizeof pat, "%s/turn%d_%%d.png", tu_tmpdir(), m);
        assert_int_equal(tu_run(NULL, NULL, "rotate '%s' --size 48 --elevation 20 --frames 8 "
                                "--lighting %s -o '%s'", vol, m ? "camera" : "baked", pat), 0);
        for (int k = 0; k < 8; k++) {
            snprintf(f, sizeof f, "%s/turn%d_%d.png", tu_tmpdir(), m, k);
            double v = mean_png(f);
            lo[m] = v < lo[m] ? v : lo[m];
            hi[m] = v > hi[m] ? v : hi[m];
        }
    }
    assert_true((hi[1] - lo[1]) / hi[1] < 0.10);
    assert_true((hi[0] - lo[0]) / hi[0] > 0.10);
    /* a cache of the camera mode: the lights are the render's */
    snprintf(cache, sizeof cache, "%s", tu_tmp("cam.vwc"));
    snprintf(a, sizeof a, "%s", tu_tmp("cam_vol.png"));
    snprintf(b, sizeof b, "%s", tu_tmp("cam_cache.png"));
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' --lighting camera -o '%s'", vol, cache), 0);
    const char *lights = "--lights three-point --light -1,0,0:intensity=0.5 --azimuth 120";
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --size 48 --lighting camera %s -o '%s'",
                            vol, lights, a), 0);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --size 48 %s -o '%s'", cache, lights, b),
                     0);
    size_t na, nb;
    unsigned char *da = tu_slurp(a, &na), *db = tu_slurp(b, &nb);
    assert_int_equal(na, nb);
    assert_memory_equal(da, db, na);
    free(da);
    free(db);
    static const struct { const char *args, *needle; } bad[] = {
        { "'%s' --lighting baked", "holds the camera lighting mode" },
        { "'%s' --iso 100:1:1", "cannot change it" },
        { "'%s' --lights studio", "headlight or three-point" },
        { "'%s' --light 1,0,0:colour=red", "not color=C" },
    };
    for (size_t t = 0; t < sizeof bad / sizeof bad[0]; t++) {
        char *err = NULL, args[700];
        snprintf(args, sizeof args, bad[t].args, cache);
        int st = tu_run(NULL, &err, "render %s --size 16 -o '%s'", args, b);
        if (st != 2 || !strstr(err, bad[t].needle))
            fail_msg("render %s: status %d, stderr %s", args, st, err);
        free(err);
    }
    char *err = NULL;
    assert_int_equal(tu_run(NULL, &err, "render '%s' --light 1,0,0:volume --size 16 -o '%s'",
                            vol, b), 2);
    assert_non_null(strstr(err, "need --lighting camera"));
    free(err);
    assert_int_equal(tu_run(NULL, &err, "render '%s' --lights headlight --size 16 -o '%s'", vol,
                            b), 2);
    assert_non_null(strstr(err, "need --lighting camera"));
    free(err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_light_nrrd),
        cmocka_unit_test(test_light_den),
        cmocka_unit_test(test_light_twice_refused),
        cmocka_unit_test(test_camera_mode),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
