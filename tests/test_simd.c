/* test_simd.c - the compositor's instruction-set paths (the SSE2 baseline
 * and, where the build and the CPU have it, AVX2; VOXWARP_SIMD chooses)
 * give the same bits for every thread count: gray and RGB, baked and
 * camera lighting, the intermediate image and the final one, and the
 * perspective compositor's final image; with 2 x 2 and 3 x 3
 * intermediate-image supersampling too (with and without a clip plane),
 * and each path's supersampled span kernel the bits of the scalar loop. */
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

/* ss: as vw_shearwarp_set_supersample (0: automatic) */
static picture render(vw_ctx *ctx, const vw_rle *rle, int channels, const vw_view *v,
                      const vw_render_opts *o, int ss)
{
    vw_image *img = NULL;
    vw_shearwarp *sw = NULL;
    assert_int_equal(vw_image_new(ctx, &img, v->width, v->height, channels, 8), VW_OK);
    assert_int_equal(vw_shearwarp_new(ctx, &sw, rle), VW_OK);
    assert_int_equal(vw_shearwarp_set_supersample(sw, ss), VW_OK);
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
    if (ss > 1) { /* the supersampled spans ran */
        assert_int_equal(f.ss, ss);
        assert_int_equal(f.ssi, ss);
    }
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

/* The baseline's name: SSE2 on x86, plain C elsewhere (and in a
 * VW_NO_SIMD build). */
#if defined(__SSE2__) && !defined(VW_NO_SIMD)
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

/* ss: as render(); nclip: 1 with an oblique clip plane */
static void same_bits(int channels, int lighting, int cue, double fov, int ss, int nclip)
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
            o.nclip = nclip;
            o.clip[0] = (vw_clip_plane){ { 0.6, -0.3, 0.74 }, 0.1, VW_CLIP_VOLUME, 0 };
            picture ref = { 0 };
            for (int p = 0; p < np; p++) {
                assert_int_equal(setenv("VOXWARP_SIMD", p ? names[p] : "sse2", 1), 0);
                /* the path asked for is the one that runs */
                assert_string_equal(vw__span_kernels_pick()->name, names[p]);
                for (int t = 1; t <= 3; t++) {
                    o.threads = t;
                    picture pic = render(ctx, rle, channels, &v, &o, ss);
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
    same_bits(1, VW_LIGHTING_BAKED, 0, 0, 0, 0);
}

static void test_rgb_baked(void **state)
{
    (void)state;
    same_bits(3, VW_LIGHTING_BAKED, 0, 0, 0, 0);
}

static void test_gray_camera(void **state)
{
    (void)state;
    same_bits(1, VW_LIGHTING_CAMERA, 0, 0, 0, 0);
    same_bits(1, VW_LIGHTING_CAMERA, 1, 0, 0, 0);
}

static void test_rgb_camera(void **state)
{
    (void)state;
    same_bits(3, VW_LIGHTING_CAMERA, 0, 0, 0, 0);
    same_bits(3, VW_LIGHTING_CAMERA, 1, 0, 0, 0);
}

/* The perspective compositor (its AVX2 build and AVX spans against the
 * baseline), at 40 degrees: gray and RGB, baked and camera lighting. */
static void test_perspective(void **state)
{
    (void)state;
    same_bits(1, VW_LIGHTING_BAKED, 0, 40, 0, 0);
    same_bits(3, VW_LIGHTING_BAKED, 0, 40, 0, 0);
    same_bits(1, VW_LIGHTING_CAMERA, 1, 40, 0, 0);
    same_bits(3, VW_LIGHTING_CAMERA, 0, 40, 0, 0);
}

/* Intermediate-image supersampling (the supersampled spans): 2 x 2 (pixel
 * pairs of a voxel pair in a group) and 3 x 3 (the general phases), gray
 * and RGB, with and without a clip plane (spans cut at any pixel). */
static void test_supersampled(void **state)
{
    (void)state;
    for (int ss = 2; ss <= 3; ss++)
        for (int nclip = 0; nclip < 2; nclip++) {
            same_bits(1, VW_LIGHTING_BAKED, 0, 0, ss, nclip);
            same_bits(3, VW_LIGHTING_CAMERA, ss == 3, 0, ss, nclip);
        }
}

/* The scalar loop the supersampled span kernels must match bit for bit
 * (vw__span_ss_fn): for each live pixel its phase's bilinear sample of
 * lines A and B, composited under the opacity so far; a pixel reaching
 * `early` is live no more. */
static void ref_span_ss(float *px, uint64_t *live, const float *A, const float *B, int32_t p,
                        int32_t q, int32_t iu, int32_t ssi, const float (*wt)[4], int nc,
                        float early)
{
    for (int32_t u = p; u < q; u++) {
        if (!vw__live_bit(live, u)) {
            u = vw__next_live(live, u);
            if (u >= q)
                break;
        }
        int32_t m = u - iu, mq = m / ssi, ph = m - mq * ssi;
        size_t bi = (size_t)(ph == 0 ? mq : mq + 1) * nc;
        const float *w = wt[ph];
        float *d = px + (size_t)u * nc, t = 1.0f - d[nc - 1];
        for (int c = 0; c < nc; c++)
            d[c] += t * (w[0] * A[bi + c] + w[1] * A[bi + nc + c] + w[2] * B[bi + c] +
                         w[3] * B[bi + nc + c]);
        vw__live_clear(live, u, d[nc - 1] >= early);
    }
}

static uint32_t lcg(uint32_t *s)
{
    *s = *s * 1664525u + 1013904223u;
    return *s >> 8;
}

static float frand(uint32_t *s)
{
    return (float)lcg(s) / (float)(1u << 24);
}

/* The paths' kernels (VOXWARP_SIMD=sse2, then AVX2 where it runs): ks[1]
 * NULL without AVX2 */
static void kernel_paths(const vw__span_kernels *ks[2])
{
    ks[1] = NULL;
    assert_int_equal(setenv("VOXWARP_SIMD", "sse2", 1), 0);
    ks[0] = vw__span_kernels_pick();
    unsetenv("VOXWARP_SIMD");
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
    if (vw__span_avx2() && __builtin_cpu_supports("avx2"))
        ks[1] = vw__span_avx2();
#endif
}

/* A random row for the kernel tests: lines A and B (n samples of nc
 * floats) of premultiplied samples, B a fifth zeros; w pixels px0 partly
 * done already, a share of them (`dense`) near opacity 1, so that some
 * cross `early` on the way; live bits lv0 with a share of the pixels
 * done whatever their opacity (a kernel that composited one would change
 * it). */
static void random_row(uint32_t *seed, int nc, int n, float *A, float *B, int32_t w, float *px0,
                       uint64_t *lv0)
{
    for (int i = 0; i < n * nc; i++) {
        float x = frand(seed);
        A[i] = (i % nc == nc - 1) ? x : x * frand(seed);
        B[i] = frand(seed) < 0.2f ? 0.0f : frand(seed);
    }
    const float opaque = frand(seed) * 0.3f, dense = frand(seed) * 0.6f;
    for (int32_t u = 0; u < w; u++) {
        for (int c = 0; c < nc; c++)
            px0[u * nc + c] = frand(seed) * 0.5f;
        px0[u * nc + nc - 1] = frand(seed) < dense ? 0.85f + 0.15f * frand(seed) : frand(seed);
    }
    vw__live_init(lv0, w);
    for (int32_t u = 0; u < w; u++)
        vw__live_clear(lv0, u, frand(seed) < opaque);
}

/* One kernel trial: pixels [p, q) of a row of w pixels (px0, live bits
 * lv0) from lines A and B; ssi = 1 runs the 1 x 1 kernels (gray or RGB by
 * nc), more the supersampled ones. */
typedef struct ktrial {
    const float *A, *B, *px0;
    const uint64_t *lv0;
    int32_t w, p, q, iu, ssi;
    const float (*wt)[4];
    int nc;
    float early;
} ktrial;

/* Each path's kernel against ref_span_ss on trial t: the same pixels and
 * live bits (rows of up to 256 pixels). */
static void check_paths(const vw__span_kernels *ks[2], const ktrial *t)
{
    static float px[256 * 4] __attribute__((aligned(16))), pr[256 * 4];
    uint64_t lv[256 / 64 + 1], lr[256 / 64 + 1];
    const size_t npx = (size_t)t->w * 4 * sizeof(float),
                 nlv = vw__live_words((size_t)t->w) * sizeof(uint64_t);
    assert_true(t->w <= 256);
    memcpy(pr, t->px0, npx);
    memcpy(lr, t->lv0, nlv);
    ref_span_ss(pr, lr, t->A, t->B, t->p, t->q, t->iu, t->ssi, t->wt, t->nc, t->early);
    for (int k = 0; k < 2; k++) {
        if (!ks[k])
            continue;
        memcpy(px, t->px0, npx);
        memcpy(lv, t->lv0, nlv);
        if (t->ssi > 1)
            ks[k]->ss(px, lv, t->A, t->B, t->p, t->q, t->iu, t->ssi, t->wt, t->nc, t->early);
        else
            (t->nc == 4 ? ks[k]->rgb : ks[k]->gray)(px, lv, t->A, t->B, t->p, t->q, t->iu,
                                                    t->wt[0], t->early);
        assert_memory_equal(px, pr, npx);
        assert_memory_equal(lv, lr, nlv);
    }
}

/* Each path's kernel against ref_span_ss on random rows (random_row),
 * spans starting and ending at every phase; the pixels and the live bits
 * must be the same bits. */
static void test_ss_kernel(void **state)
{
    (void)state;
    enum { NV = 40, W = 200 };
    const vw__span_kernels *ks[2];
    kernel_paths(ks);
    /* 16-byte aligned, as the compositor's lines and image rows */
    static float A[(NV + 2) * 4] __attribute__((aligned(16))),
        B[(NV + 2) * 4] __attribute__((aligned(16))), px0[W * 4] __attribute__((aligned(16)));
    uint64_t lv0[W / 64 + 1];
    uint32_t seed = 12345;
    long live = 0;
    for (int trial = 0; trial < 3000; trial++) {
        const int nc = trial % 2 ? 4 : 2, ssi = trial % 5 < 3 ? 2 : trial % 5 == 3 ? 3 : 5;
        random_row(&seed, nc, NV + 2, A, B, W, px0, lv0);
        float wt[VW_SUPERSAMPLE_MAX][4];
        float fv = frand(&seed), fou = frand(&seed);
        for (int h = 0; h < ssi; h++) {
            float fw = h == 0 ? fou / ssi : (ssi - h + fou) / ssi;
            wt[h][0] = fv * fw;
            wt[h][1] = fv * (1 - fw);
            wt[h][2] = (1 - fv) * fw;
            wt[h][3] = (1 - fv) * (1 - fw);
        }
        const int32_t iu = (int32_t)(lcg(&seed) % 7);
        /* pixels reaching voxels [0, NV - 1] (the lines' last slot spare) */
        const int32_t umax = iu + (NV - 1) * ssi + 1 < W ? iu + (NV - 1) * ssi + 1 : W;
        const int32_t p = iu + (int32_t)(lcg(&seed) % 9), q = umax - (int32_t)(lcg(&seed) % 9);
        const float early = trial % 3 == 0 ? 1.0f : 0.9f;
        for (int32_t u = p; u < q; u++)
            live += vw__live_bit(lv0, u);
        const ktrial t = { A, B, px0, lv0, W, p, q, iu, ssi, (const float (*)[4])wt, nc, early };
        check_paths(ks, &t);
    }
    assert_true(live > 3000 * 40); /* mostly live stretches: the groups ran */
}

/* The one-pixel-per-voxel kernels (gray and RGB) against the scalar loop
 * (ref_span_ss with one phase: pixel u samples voxels u - iu - 1 and
 * u - iu, stored at u - iu and u - iu + 1) on random rows three words of
 * live bits wide: spans from any pixel to any, across the words' ends,
 * with done pixels inside the groups; the same pixels and live bits. */
static void test_span_kernel(void **state)
{
    (void)state;
    enum { W = 190 };
    const vw__span_kernels *ks[2];
    kernel_paths(ks);
    static float A[(W + 2) * 4] __attribute__((aligned(16))),
        B[(W + 2) * 4] __attribute__((aligned(16))), px0[W * 4] __attribute__((aligned(16)));
    uint64_t lv0[W / 64 + 1];
    uint32_t seed = 777;
    long live = 0, done = 0;
    for (int trial = 0; trial < 4000; trial++) {
        const int nc = trial % 2 ? 4 : 2;
        random_row(&seed, nc, W + 2, A, B, W, px0, lv0);
        float fv = frand(&seed), fu = frand(&seed);
        const float wt[1][4] = { { fv * fu, fv * (1 - fu), (1 - fv) * fu, (1 - fv) * (1 - fu) } };
        const int32_t iu = (int32_t)(lcg(&seed) % 5);
        int32_t p = iu + (int32_t)(lcg(&seed) % (W - iu)), q = iu + (int32_t)(lcg(&seed) % (W - iu));
        if (p > q) {
            int32_t t = p;
            p = q;
            q = t;
        }
        const float early = trial % 3 == 0 ? 1.0f : 0.9f;
        for (int32_t u = p; u < q; u++) {
            live += vw__live_bit(lv0, u);
            done += !vw__live_bit(lv0, u);
        }
        const ktrial t = { A, B, px0, lv0, W, p, q, iu, 1, wt, nc, early };
        check_paths(ks, &t);
    }
    /* long live stretches with done pixels among them */
    assert_true(live > 4000 * 40 && done > 4000 * 5);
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
        cmocka_unit_test(test_perspective), cmocka_unit_test(test_supersampled),
        cmocka_unit_test(test_span_kernel),
        cmocka_unit_test(test_ss_kernel),   cmocka_unit_test(test_choice),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
