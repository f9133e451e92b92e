/* voxwarp_driver.c - renders the benchmark's rotation with voxwarp
 * (build/libvoxwarp.a, include/voxwarp.h) doing the same work as
 * volpack_driver.c: same 8-bit volume, opacity = value ramp x
 * gradient-magnitude ramp, Phong shading (equation 2, one white directional
 * light, computed once for the reference view = view 0), the same
 * thresholds (vw_render_opts.early_termination / min_opacity), the same
 * image sizes and views.
 *
 * Precompute = gradient + shading + classification + vw_rle_build; per
 * frame: vw_shearwarp_render only, for each --threads count.
 *
 *   voxwarp_driver --input brain.u8 --dim 128,128,84 --ramp 0:0,24:1 \
 *       --gradient-ramp 0:0,5:0,20:1 --sizes 256,512 --threads 1,2
 * Options: voxwarp_driver --help, plus --reference PREFIX: compare the
 * saved view with PREFIX_SIZE.raw (another program's image of it) and
 * print "psnr SIZE DB".  Output format: bench_common.h.
 */
#include "bench_common.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <voxwarp.h>

#define NAME "voxwarp_driver"

static void check(vw_ctx *ctx, int status, const char *what)
{
    if (status != VW_OK) {
        fprintf(stderr, NAME ": %s: %s\n", what, vw_ctx_error(ctx));
        exit(1);
    }
}

static double clamp01(double x)
{
    return x < 0 ? 0 : x > 1 ? 1 : x;
}

/* STAND-IN until the pipeline's classification API is on main: the same
 * arithmetic as VolPack's vpVolumeNormals + classifier + shade table,
 * without its quantization.  Gradient by central differences (half the
 * difference of the two neighbours, per L0 = min spacing), zero on the
 * border; the normal faces the reference viewer (VolPack's two-sided
 * rule); equation 2 without depth cueing. */
static void classify_standin(vw_classified *cv, const uint8_t *f, const bench_args *a)
{
    size_t nx = a->dim[0], ny = a->dim[1], nz = a->dim[2];
    int ch = cv->color + 1;
    double R[3][3], L[3], H[3], hl = 0, l0 = a->spacing[0];
    for (int k = 1; k < 3; k++)
        l0 = a->spacing[k] < l0 ? a->spacing[k] : l0;
    bench_view_rotation(R, bench_azimuth(a, 0), a->elevation, a->up_axis);
    const double *V = R[2];
    bench_light_object(L, a);
    for (int c = 0; c < 3; c++) {
        H[c] = L[c] + V[c];
        hl += H[c] * H[c];
    }
    for (int c = 0; c < 3; c++)
        H[c] /= sqrt(hl);
    const size_t sx = 1, sy = nx, sz = nx * ny;
    for (size_t k = 0; k < nz; k++)
        for (size_t j = 0; j < ny; j++)
            for (size_t i = 0; i < nx; i++) {
                size_t n = k * sz + j * sy + i * sx;
                double g[3] = { 0, 0, 0 };
                if (i && j && k && i + 1 < nx && j + 1 < ny && k + 1 < nz) {
                    g[0] = 0.5 * (f[n + sx] - f[n - sx]) * l0 / a->spacing[0];
                    g[1] = 0.5 * (f[n + sy] - f[n - sy]) * l0 / a->spacing[1];
                    g[2] = 0.5 * (f[n + sz] - f[n - sz]) * l0 / a->spacing[2];
                }
                double gm = sqrt(g[0] * g[0] + g[1] * g[1] + g[2] * g[2]);
                double alpha = bench_ramp_eval(&a->ramp, f[n]) * bench_ramp_eval(&a->gramp, gm);
                double diff = 0, spec = 0;
                if (gm > 0) {
                    double nv = g[0] * V[0] + g[1] * V[1] + g[2] * V[2];
                    double s = nv < 0 ? -1 / gm : 1 / gm;
                    double nl = s * (g[0] * L[0] + g[1] * L[1] + g[2] * L[2]);
                    double nh = s * (g[0] * H[0] + g[1] * H[1] + g[2] * H[2]);
                    diff = nl > 0 ? nl : 0;
                    spec = nh > 0 ? pow(nh, a->shininess) : 0;
                }
                uint8_t *out = cv->data + n * ch;
                for (int c = 0; c < cv->color; c++) {
                    double cp = a->material[cv->color == 3 ? c : 0];
                    out[c] = (uint8_t)lrint(
                        255 * clamp01(cp * (a->ka + a->kd * diff + a->ks * spec)));
                }
                out[cv->color] = (uint8_t)lrint(255 * clamp01(alpha));
            }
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

int main(int argc, char **argv)
{
    const char *reference = NULL;
    /* --reference is this driver's own; the rest are common. */
    for (int i = 1; i + 1 < argc; i++)
        if (!strcmp(argv[i], "--reference")) {
            reference = argv[i + 1];
            memmove(argv + i, argv + i + 2, (argc - i - 1) * sizeof *argv);
            argc -= 2;
            break;
        }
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

    double t0 = bench_now_ms();
    vw_classified *cv = NULL;
    check(ctx, vw_classified_new(ctx, &cv, a.dim, a.spacing, channels), "classified volume");
    classify_standin(cv, data, &a);
    double t1 = bench_now_ms();
    vw_rle *rle = NULL;
    check(ctx, vw_rle_build(ctx, &rle, cv, a.min_opacity), "vw_rle_build");
    double t2 = bench_now_ms();

    size_t count = a.dim[0] * a.dim[1] * a.dim[2];
    printf("program voxwarp\n");
    printf("voxels %zu %zu\n", vw_rle_voxels(rle), count);
    printf("precompute_ms %.3f classify_ms %.3f rle_ms %.3f standin 1\n", t2 - t0, t1 - t0,
           t2 - t1);
    printf("encoding_bytes %zu\n", vw_rle_bytes(rle, 0) + vw_rle_bytes(rle, 1) +
                                       vw_rle_bytes(rle, 2));
    vw_classified_free(cv); /* the renderer reads only the encodings */

    vw_shearwarp *sw = NULL;
    check(ctx, vw_shearwarp_new(ctx, &sw, rle), "vw_shearwarp_new");
    vw_render_opts opts;
    vw_render_opts_init(&opts);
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
                check(ctx, vw_shearwarp_render(sw, &img, &view, &opts), "vw_shearwarp_render");
            for (int v = 0; v < a.views; v++) {
                view.azimuth = bench_azimuth(&a, v);
                /* The VolPack and VTK drivers use bench_view_matrix: it
                 * must be voxwarp's camera. */
                double M[3][4], B[3][4];
                check(ctx, vw_view_matrix(ctx, M, &view, a.dim, a.spacing), "vw_view_matrix");
                bench_view_matrix(B, NULL, &a, view.azimuth, size);
                for (int r = 0; r < 3; r++)
                    for (int c = 0; c < 4; c++)
                        if (fabs(M[r][c] - B[r][c]) > 1e-9 * (1 + fabs(M[r][c]))) {
                            fprintf(stderr, NAME ": bench_view_matrix differs from "
                                            "vw_view_matrix at [%d][%d]\n", r, c);
                            return 1;
                        }
                double f0 = bench_now_ms();
                check(ctx, vw_shearwarp_render(sw, &img, &view, &opts), "vw_shearwarp_render");
                double f1 = bench_now_ms();
                printf("frame %d %d %d %.3f\n", size, opts.threads, v, f1 - f0);
                if (v == a.save_view && t == 0) {
                    bench_save(&a, size, img.data, channels, NAME);
                    if (reference)
                        compare(ctx, &img, reference, size);
                }
            }
        }
        free(img.data);
    }
    printf("maxrss_kb %ld\n", bench_maxrss_kb());
    vw_shearwarp_free(sw);
    vw_rle_free(rle);
    vw_ctx_free(ctx);
    free(data);
    return 0;
}
