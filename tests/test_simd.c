/* test_simd.c - the compositor's instruction-set paths (the SSE2 baseline
 * and, where the build and the CPU have it, AVX2; VOXWARP_SIMD chooses)
 * give the same bits for every thread count: gray and RGB, baked and
 * camera lighting, the intermediate image and the final one, and the
 * perspective compositor's final image. */
#include "testutil.h"

#include <stdlib.h>
#include <string.h>

#include "composite_span.h"
#include "shearwarp.h"
#include "vw_test.h" /* vw_factor */

/* The Marschner-Lobb phantom as a translucent isosurface: long and
 * short stretches of live pixels, pixels turning opaque mid-span. */
static vw_rle *ml_rle(vw_ctx *ctx, int channels, int lighting)
{
    vw_volume *vol = NULL;
    vw_classified *cv = NULL;
    vw_rle *rle = NULL;
    vw_params p;
    assert_int_equal(vw_phantom(ctx, &vol, "ml", 41), VW_OK);
    vw_params_init(&p);
    p.prep.window_mode = VW_WINDOW_VALUE;
    p.prep.window[0] = 0;
    p.prep.window[1] = 1;
    p.transfer.nopacity = p.transfer.ngradient = 0;
    p.transfer.niso = 1;
    p.transfer.iso[0] = (vw_iso){ 0.5, VW_UNIT_WINDOW, 0.7, 1.5, { 1, 0.8, 0.6 } };
    p.channels = channels;
    p.lighting = lighting;
    assert_int_equal(vw_classify_volume(ctx, &cv, vol, &p), VW_OK);
    assert_int_equal(vw_rle_build(ctx, &rle, cv, 0.02), VW_OK);
    vw_classified_free(cv);
    vw_volume_free(vol);
    return rle;
}

typedef struct picture {
    float *mid;   /* the intermediate image */
    size_t nmid;
    uint8_t *out; /* the final image */
    size_t nout;
} picture;

static picture render(vw_ctx *ctx, const vw_rle *rle, int channels, const vw_view *v,
                      const vw_render_opts *o)
{
    vw_image *img = NULL;
    vw_shearwarp *sw = NULL;
    assert_int_equal(vw_image_new(ctx, &img, v->width, v->height, channels, 8), VW_OK);
    assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
    if (vw_shearwarp_render(sw, img, v, o) != VW_OK)
        fail_msg("shear-warp: %s", vw_ctx_error(ctx));
    picture pic = { 0 };
    pic.nout = (size_t)v->width * v->height * channels;
    pic.out = malloc(pic.nout);
    assert_non_null(pic.out);
    memcpy(pic.out, img->data, pic.nout);
    if (v->fov > 0) { /* the final image only */
        vw_shearwarp_free(sw);
        vw_image_free(img);
        return pic;
    }
    size_t stride;
    int nc;
    vw_factor f;
    const float *mid = vw__shearwarp_intermediate(sw, &stride, &nc, &f);
    assert_non_null(mid);
    assert_int_equal(nc, channels == 1 ? 2 : 4);
    pic.nmid = stride * (size_t)f.height;
    pic.mid = malloc(pic.nmid * sizeof(float));
    assert_non_null(pic.mid);
    memcpy(pic.mid, mid, pic.nmid * sizeof(float));
    vw_shearwarp_free(sw);
    vw_image_free(img);
    return pic;
}

static void picture_free(picture *p)
{
    free(p->mid);
    free(p->out);
}

/* The baseline's name: SSE2 on x86, plain C elsewhere. */
#if defined(__SSE2__)
#define BASE "sse2"
#else
#define BASE "c"
#endif

/* The paths this machine can run (VOXWARP_SIMD values), in the order
 * compared; the baseline is asked for as "sse2" on any machine. */
static int paths(const char *names[2])
{
    int n = 0;
    names[n++] = BASE;
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    if (vw__span_avx2() && __builtin_cpu_supports("avx2"))
        names[n++] = "avx2";
#endif
    return n;
}

static void same_bits(int channels, int lighting, int cue, double fov)
{
    vw_ctx *ctx = tu_ctx_new();
    vw_rle *rle = ml_rle(ctx, channels, lighting);
    const char *names[2];
    int np = paths(names);
    static const double az[] = { 0, 37, 133, 250 }, el[] = { 20, -30, 65, 10 };
    for (int view = 0; view < 4; view++)
        for (int et = 0; et < 2; et++) {
            vw_view v;
            vw_view_init(&v);
            v.width = v.height = 64;
            v.azimuth = az[view];
            v.elevation = el[view];
            v.fov = fov;
            vw_render_opts o;
            vw_render_opts_init(&o);
            o.early_termination = et ? 1.0 : 0.9;
            o.lighting.depth_cue[1] = cue;
            picture ref = { 0 };
            for (int p = 0; p < np; p++) {
                assert_int_equal(setenv("VOXWARP_SIMD", p ? names[p] : "sse2", 1), 0);
                /* the path asked for is the one that runs */
                assert_string_equal(vw__span_kernels_pick()->name, names[p]);
                for (int t = 1; t <= 3; t++) {
                    o.threads = t;
                    picture pic = render(ctx, rle, channels, &v, &o);
                    if (!ref.out) {
                        ref = pic;
                        continue;
                    }
                    assert_int_equal(pic.nmid, ref.nmid);
                    if (ref.nmid)
                        assert_memory_equal(pic.mid, ref.mid, ref.nmid * sizeof(float));
                    assert_memory_equal(pic.out, ref.out, ref.nout);
                    picture_free(&pic);
                }
            }
            picture_free(&ref);
        }
    unsetenv("VOXWARP_SIMD");
    vw_rle_free(rle);
    tu_ctx_done(ctx);
}

static void test_gray_baked(void **state)
{
    (void)state;
    same_bits(1, VW_LIGHTING_BAKED, 0, 0);
}

static void test_rgb_baked(void **state)
{
    (void)state;
    same_bits(3, VW_LIGHTING_BAKED, 0, 0);
}

static void test_gray_camera(void **state)
{
    (void)state;
    same_bits(1, VW_LIGHTING_CAMERA, 0, 0);
    same_bits(1, VW_LIGHTING_CAMERA, 1, 0);
}

static void test_rgb_camera(void **state)
{
    (void)state;
    same_bits(3, VW_LIGHTING_CAMERA, 0, 0);
    same_bits(3, VW_LIGHTING_CAMERA, 1, 0);
}

/* The perspective compositor (its AVX2 build and AVX spans against the
 * baseline), at 40 degrees: gray and RGB, baked and camera lighting. */
static void test_perspective(void **state)
{
    (void)state;
    same_bits(1, VW_LIGHTING_BAKED, 0, 40);
    same_bits(3, VW_LIGHTING_BAKED, 0, 40);
    same_bits(1, VW_LIGHTING_CAMERA, 1, 40);
    same_bits(3, VW_LIGHTING_CAMERA, 0, 40);
}

/* Unset or "avx2", VOXWARP_SIMD leaves the choice to the CPU (the widest
 * path it runs); "sse2" (or any other value) gives the baseline. */
static void test_choice(void **state)
{
    (void)state;
    const char *names[2];
    int np = paths(names);
    unsetenv("VOXWARP_SIMD");
    assert_string_equal(vw__span_kernels_pick()->name, names[np - 1]);
    assert_int_equal(setenv("VOXWARP_SIMD", "avx2", 1), 0);
    assert_string_equal(vw__span_kernels_pick()->name, names[np - 1]);
    assert_int_equal(setenv("VOXWARP_SIMD", "sse2", 1), 0);
    assert_string_equal(vw__span_kernels_pick()->name, BASE);
    unsetenv("VOXWARP_SIMD");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_gray_baked),  cmocka_unit_test(test_rgb_baked),
        cmocka_unit_test(test_gray_camera), cmocka_unit_test(test_rgb_camera),
        cmocka_unit_test(test_perspective), cmocka_unit_test(test_choice),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
