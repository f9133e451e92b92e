/* voxwarp_driver.c - renders the benchmark's rotation with voxwarp
 * (build/libvoxwarp.a, include/voxwarp.h) doing the same work as
 * volpack_driver.c: same 8-bit volume, opacity = value ramp x
 * gradient-magnitude ramp, Phong shading (equation 2, one white directional
 * light, computed once for the reference view = view 0), the same
 * thresholds (vw_render_opts.early_termination / min_opacity), the same
 * image sizes and views.
 *
 * Precompute = vw_rle_classify, with all cores: window, gradient, shading,
 * lookup table and the three run-length encodings in one pass over slabs
 * of slices, as `voxwarp render` and `rotate` do (precompute_ms).  The
 * stage breakdown is timed on the two-step path right after it:
 * vw_classify_volume (classify_ms, the dense classified volume) and
 * vw_rle_build of that volume (rle_ms); both paths give the same bytes.
 * Per frame: vw_shearwarp_render only, for each --threads count.
 *
 *   voxwarp_driver --input brain.u8 --dim 128,128,84 --ramp 0:0,24:1 \
 *       --gradient-ramp 0:0,5:0,20:1 --sizes 256,512 --threads 1,2
 * Options: voxwarp_driver --help, plus --reference PREFIX: compare the
 * saved view with PREFIX_SIZE.raw (another program's image of it) and
 * print "psnr SIZE DB"; --no-breakdown: skip the two-step path, whose dense
 * classified volume would otherwise dominate the peak memory of a large
 * volume (the scale run measures what render and rotate hold); --lighting
 * baked|camera|both: the lighting mode, or both (the camera mode's lines
 * prefixed camera_, its frames measured in blocks interleaved with the
 * baked ones); --perspective FOV: the orthographic frames and, interleaved
 * with them in the same way, the same views in perspective (vw_view.fov,
 * lines prefixed persp_).  Output format: bench_common.h.
 */
#include "bench_common.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <voxwarp.h>

#include "render_common.h" /* vw__lit_build: the per-view table's time alone */

#define NAME "voxwarp_driver"

static void check(vw_ctx *ctx, int status, const char *what)
{
    if (status != VW_OK) {
        fprintf(stderr, NAME ": %s: %s\n", what, vw_ctx_error(ctx));
        exit(1);
    }
}

/* The volume and parameters of voxwarp's pipeline (include/voxwarp.h, "Levoy's
 * pipeline"): the 8-bit volume windowed 0..255 -> [0, 1], the product-form
 * transfer function with the value ramp in data units and the gradient
 * ramp in units of gradient_max = 1 working unit per L0 (= 255 of the
 * 8-bit values per voxel, so VolPack's gradient x maps to x / 255), eq. 2
 * shading for the reference view (view 0), two-sided as VolPack's. */
static vw_volume *setup(vw_ctx *ctx, const uint8_t *data, const bench_args *a, vw_params *out)
{
    vw_volume *vol = NULL;
    check(ctx, vw_volume_new(ctx, &vol, a->dim, VW_U8), "vw_volume_new");
    memcpy(vol->data, data, a->dim[0] * a->dim[1] * a->dim[2]);
    memcpy(vol->spacing, a->spacing, sizeof vol->spacing);

    vw_params par;
    vw_params_init(&par);
    vw_prep_opts *prep = &par.prep;
    prep->window_mode = VW_WINDOW_VALUE;
    prep->window[0] = 0;
    prep->window[1] = 255;
    vw_shading *sh = &par.shading;
    vw_shading_init(sh);
    double R[3][3];
    bench_view_rotation(R, bench_azimuth(a, 0), a->elevation, a->up_axis);
    bench_light_object(sh->light, a);
    memcpy(sh->viewer, R[2], sizeof sh->viewer);
    for (int c = 0; c < 3; c++) {
        sh->ambient[c] = a->ka;
        sh->diffuse[c] = a->kd;
        sh->specular[c] = a->ks;
    }
    sh->shininess = a->shininess;
    sh->depth_cue[0] = 1;
    sh->depth_cue[1] = 0;
    sh->two_sided = 1;
    vw_transfer *tf = &par.transfer;
    vw_transfer_init(tf);
    tf->nopacity = a->ramp.n;
    tf->opacity_unit = VW_UNIT_DATA;
    for (int i = 0; i < a->ramp.n; i++) {
        tf->opacity_x[i] = a->ramp.x[i];
        tf->opacity_a[i] = a->ramp.y[i];
    }
    tf->ngradient = a->gramp.n;
    for (int i = 0; i < a->gramp.n; i++) {
        tf->gradient_x[i] = a->gramp.x[i] / 255.0;
        tf->gradient_a[i] = a->gramp.y[i];
    }
    tf->gradient_max = 1.0;
    for (int c = 0; c < 3; c++)
        tf->ramp_color[c] = a->rgb ? a->material[c] : a->material[0];

    par.color = a->rgb ? 3 : 1;
    *out = par;
    return vol;
}

/* The saved view against another program's image of it. */
static void compare(vw_ctx *ctx, const vw_image *img, const char *prefix, int size)
{
    char path[1024];
    snprintf(path, sizeof path, "%s_%d.raw", prefix, size);
    size_t n = (size_t)size * size * img->channels;
    uint8_t *buf = malloc(n);
    FILE *f = fopen(path, "rb");
    if (!buf || !f || fread(buf, 1, n, f) != n) {
        fprintf(stderr, NAME ": reading %s: expected %zu bytes\n", path, n);
        exit(1);
    }
    fclose(f);
    vw_image ref = *img;
    ref.data = buf;
    vw_image_diff d;
    check(ctx, vw_image_compare(ctx, &d, img, &ref, 8), "comparing images");
    printf("psnr %d %.2f rmse %.3f max %.0f differing %zu\n", size, d.psnr, d.rmse, d.max_abs,
           d.differing);
    free(buf);
}

/* --lighting camera: milliseconds of one shading-table build (median of
 * 31) for `threads`, the view of azimuth 30 at this size. */
static double table_ms(vw_ctx *ctx, const bench_args *a, const vw_lighting *lg, int threads)
{
    vw_view view;
    vw_view_init(&view);
    view.elevation = a->elevation;
    view.up_axis = a->up_axis;
    view.azimuth = 30;
    view.width = view.height = 512;
    double M[3][4], t[31];
    check(ctx, vw_view_matrix(ctx, M, &view, a->dim, a->spacing), "vw_view_matrix");
    float *tab = malloc(VW__NCODES * 4 * sizeof *tab);
    static vw__lit_cache spec; /* kept from frame to frame, as the renderer does */
    vw__lit L;
    for (int r = 0; r < 31; r++) {
        double t0 = bench_now_ms();
        check(ctx, vw__lit_build(ctx, &L, tab, &spec, lg, M, a->dim, a->spacing,
                                 a->rgb ? 3 : 1, threads), "vw__lit_build");
        t[r] = bench_now_ms() - t0;
    }
    free(tab);
    for (int i = 1; i < 31; i++) /* insertion sort: the median */
        for (int j = i; j > 0 && t[j] < t[j - 1]; j--) {
            double x = t[j];
            t[j] = t[j - 1];
            t[j - 1] = x;
        }
    return t[15];
}

int main(int argc, char **argv)
{
    const char *reference = NULL;
    int breakdown = 1, camera = 0, both = 0;
    double fov = 0;
    /* --reference and --no-breakdown are this driver's own; the rest are
     * common. */
    for (int i = 1; i < argc; i++)
        if (!strcmp(argv[i], "--no-breakdown")) {
            breakdown = 0;
            memmove(argv + i, argv + i + 1, (argc - i) * sizeof *argv);
            argc--;
            i--;
        } else if (i + 1 < argc && !strcmp(argv[i], "--lighting")) {
            camera = !strcmp(argv[i + 1], "camera");
            both = !strcmp(argv[i + 1], "both");
            memmove(argv + i, argv + i + 2, (argc - i - 1) * sizeof *argv);
            argc -= 2;
            i--;
        } else if (i + 1 < argc && !strcmp(argv[i], "--perspective")) {
            fov = atof(argv[i + 1]);
            if (!(fov > 0 && fov < 180)) {
                fprintf(stderr, NAME ": --perspective %s: expected degrees in (0, 180)\n",
                        argv[i + 1]);
                return 2;
            }
            memmove(argv + i, argv + i + 2, (argc - i - 1) * sizeof *argv);
            argc -= 2;
            i--;
        } else if (i + 1 < argc && !strcmp(argv[i], "--reference")) {
            reference = argv[i + 1];
            memmove(argv + i, argv + i + 2, (argc - i - 1) * sizeof *argv);
            argc -= 2;
            i--;
        }
    if (fov > 0 && both) {
        fprintf(stderr, NAME ": --perspective and --lighting both: one second mode at a time\n");
        return 2;
    }
    /* a second mode measured beside the first: camera lighting or perspective */
    const int two = both || fov > 0;
    const char *second = both ? "camera_" : "persp_";
    bench_args a;
    bench_parse(&a, argc, argv, NAME);
    uint8_t *data = bench_load(&a, NAME);
    int channels = a.rgb ? 3 : 1;

    vw_ctx *ctx = vw_ctx_new(NULL);
    if (!ctx) {
        fprintf(stderr, NAME ": out of memory\n");
        return 1;
    }
    vw_ctx_set_threads(ctx, 0);

    vw_params par;
    vw_volume *vol = setup(ctx, data, &a, &par);
    /* the camera mode with the baked mode's light fixed to the volume: the
     * same picture at view 0, and the work of any lights */
    if (camera)
        par.lighting = VW_LIGHTING_CAMERA;
    vw_rle *rle = NULL, *rle2 = NULL;
    vw_classified *cv = NULL;
    double t0 = bench_now_ms();
    check(ctx, vw_rle_classify(ctx, &rle, vol, &par, a.min_opacity), "vw_rle_classify");
    double t1 = bench_now_ms(), t2 = t1, t3 = t1;
    if (breakdown) {
        check(ctx, vw_classify_volume(ctx, &cv, vol, &par), "vw_classify_volume");
        t2 = bench_now_ms();
        check(ctx, vw_rle_build(ctx, &rle2, cv, a.min_opacity), "vw_rle_build");
        t3 = bench_now_ms();
        for (int ax = 0; ax < 3; ax++)
            if (vw_rle_bytes(rle, ax) != vw_rle_bytes(rle2, ax)) {
                fprintf(stderr, NAME ": vw_rle_classify and vw_rle_build differ\n");
                return 1;
            }
        vw_rle_free(rle2);
        vw_classified_free(cv); /* the renderer reads only the encodings */
    }
    /* --lighting both: the camera mode's encodings too (its figures
     * prefixed camera_), rendered view block by view block with the baked
     * ones below */
    vw_rle *crle = NULL;
    double tc0 = bench_now_ms();
    if (both) {
        par.lighting = VW_LIGHTING_CAMERA;
        check(ctx, vw_rle_classify(ctx, &crle, vol, &par, a.min_opacity), "vw_rle_classify");
    }
    double tc1 = bench_now_ms();
    vw_volume_free(vol);

    size_t count = a.dim[0] * a.dim[1] * a.dim[2];
    printf("program voxwarp\n");
    printf("voxels %zu %zu\n", vw_rle_voxels(rle), count);
    if (breakdown)
        printf("precompute_ms %.3f classify_ms %.3f rle_ms %.3f\n", t1 - t0, t2 - t1, t3 - t2);
    else
        printf("precompute_ms %.3f\n", t1 - t0);
    printf("encoding_bytes %zu\n", vw_rle_bytes(rle, 0) + vw_rle_bytes(rle, 1) +
                                       vw_rle_bytes(rle, 2));
    if (both) {
        printf("camera_voxels %zu %zu\n", vw_rle_voxels(crle), count);
        printf("camera_precompute_ms %.3f\n", tc1 - tc0);
        printf("camera_encoding_bytes %zu\n", vw_rle_bytes(crle, 0) + vw_rle_bytes(crle, 1) +
                                                  vw_rle_bytes(crle, 2));
    }

    /* sw[0] the mode asked for (baked with --lighting both), sw[1] the
     * second mode's: the camera mode's encodings with --lighting both, the
     * same ones in perspective with --perspective */
    vw_shearwarp *sw[2] = { NULL, NULL };
    for (int k = 0; k < 1 + two; k++) {
        check(ctx, vw_shearwarp_new(ctx, &sw[k], k && both ? crle : rle), "vw_shearwarp_new");
        /* The same work as VolPack: one intermediate pixel per voxel.
         * (voxwarp's automatic supersampling of thick slices, 9 rows per
         * 5 mm slice of lung1 in side views, would make those frames about
         * 5x the work.) */
        check(ctx, vw_shearwarp_set_supersample(sw[k], 1), "vw_shearwarp_set_supersample");
    }
    vw_render_opts opts;
    vw_render_opts_init(&opts);
    vw_lighting_coefficients(&opts.lighting, &par.shading);
    opts.lighting.nlights = 1;
    opts.lighting.light[0] = (vw_light){ { par.shading.light[0], par.shading.light[1],
                                           par.shading.light[2] }, { 1, 1, 1 }, 1.0, 1 };
    if (camera || both)
        printf("%stable_ms %.4f %.4f\n", both ? "camera_" : "",
               table_ms(ctx, &a, &opts.lighting, 1), table_ms(ctx, &a, &opts.lighting, 2));
    opts.early_termination = a.early_termination;
    opts.min_opacity = a.min_opacity;
    for (int s = 0; s < a.nsizes; s++) {
        int size = a.sizes[s];
        vw_image img = { ctx, size, size, channels, 8, (size_t)size * channels, NULL, 0 };
        img.data = calloc((size_t)size * size, channels);
        if (!img.data) {
            fprintf(stderr, NAME ": out of memory\n");
            return 1;
        }
        for (int t = 0; t < a.nthreads; t++) {
            opts.threads = a.threads[t];
            vw_view view;
            vw_view_init(&view);
            view.elevation = a.elevation;
            view.up_axis = a.up_axis;
            view.zoom = a.zoom;
            view.width = view.height = size;
            for (int w = 0; w < a.warmup; w++)
                for (int k = 0; k < 1 + two; k++) {
                    view.fov = k ? fov : 0;
                    check(ctx, vw_shearwarp_render(sw[k], &img, &view, &opts),
                          "vw_shearwarp_render");
                }
            /* With a second mode, blocks of BLOCK views in one mode then
             * the same views in the other, the first mode alternating: the
             * two modes' frames of a view are measured within a few frames
             * of each other, so a machine whose speed drifts over seconds
             * (a shared one) shifts both alike; within a block each mode
             * runs as a rotation does, frame after frame. */
            enum { BLOCK = 4 };
            for (int v0 = 0; v0 < a.views; v0 += BLOCK)
                for (int pass = 0; pass < 1 + two; pass++) {
                    int k = two ? (pass + v0 / BLOCK) % 2 : 0;
                    for (int v = v0; v < a.views && v < v0 + BLOCK; v++) {
                        view.azimuth = bench_azimuth(&a, v);
                        view.fov = 0; /* the matrix check is orthographic */
                        /* The VolPack and VTK drivers use bench_view_matrix:
                         * it must be voxwarp's camera. */
                        double M[3][4], B[3][4];
                        check(ctx, vw_view_matrix(ctx, M, &view, a.dim, a.spacing),
                              "vw_view_matrix");
                        bench_view_matrix(B, NULL, &a, view.azimuth, size);
                        for (int r = 0; r < 3; r++)
                            for (int c = 0; c < 4; c++)
                                if (fabs(M[r][c] - B[r][c]) > 1e-9 * (1 + fabs(M[r][c]))) {
                                    fprintf(stderr, NAME ": bench_view_matrix differs from "
                                                    "vw_view_matrix at [%d][%d]\n", r, c);
                                    return 1;
                                }
                        view.fov = k ? fov : 0;
                        double c0 = bench_cpu_ms(), f0 = bench_now_ms();
                        check(ctx, vw_shearwarp_render(sw[k], &img, &view, &opts),
                              "vw_shearwarp_render");
                        double f1 = bench_now_ms(), c1 = bench_cpu_ms();
                        printf("%sframe %d %d %d %.3f %.3f\n", k ? second : "", size,
                               opts.threads, v, f1 - f0, c1 - c0);
                        if (v == a.save_view && t == 0 && k == 0) {
                            bench_save(&a, size, img.data, channels, NAME);
                            if (reference)
                                compare(ctx, &img, reference, size);
                        }
                    }
                }
        }
        free(img.data);
    }
    printf("maxrss_kb %ld\n", bench_maxrss_kb());
    vw_shearwarp_free(sw[0]);
    vw_shearwarp_free(sw[1]);
    vw_rle_free(rle);
    vw_rle_free(crle);
    vw_ctx_free(ctx);
    free(data);
    return 0;
}
