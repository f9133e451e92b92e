/* volpack_driver.c - renders the benchmark's rotation with VolPack
 * (Lacroute's shear-warp library, Debian libvolpack1-dev) doing the same
 * work as voxwarp_driver.c: same 8-bit volume, opacity = value ramp x
 * gradient-magnitude ramp, Phong shading with one white directional light
 * computed once for the reference view (view 0), same thresholds, same
 * image size and the same views (voxwarp's camera convention, mapped onto
 * VolPack's matrices below).
 *
 * Precompute = vpVolumeNormals (central-difference gradient -> 13-bit
 * normal index + 8-bit magnitude) + vpClassifyVolume (three run-length
 * encodings) + vpShadeTable.  Per frame: vpRenderClassifiedVolume only;
 * with --shade-per-frame also vpShadeTable before it, timed with the
 * frame: what VolPack does for lights that move with the camera (the peer
 * of voxwarp's --lighting camera, which builds its table every frame).
 *
 *   cc -O2 -o volpack_driver volpack_driver.c bench_common.c -lvolpack -lpng -lm
 *   volpack_driver --input brain.u8 --dim 128,128,84 --ramp 0:0,24:1 \
 *       --gradient-ramp 0:0,5:0,20:1 --sizes 256,512 --color rgb
 * Options: volpack_driver --help.  Output format: bench_common.h.
 */
#include "bench_common.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <volpack.h>

#define NAME "volpack_driver"

typedef struct voxel {  /* the raw voxel vpVolumeNormals fills */
    short normal;       /* field 0: encoded normal (the only shading field) */
    unsigned char value;    /* field 1 */
    unsigned char gradient; /* field 2: |grad f|, 0..VP_GRAD_MAX */
} voxel;

enum { NORMAL_FIELD, VALUE_FIELD, GRADIENT_FIELD };

static void check(vpContext *vpc, vpResult r, const char *what)
{
    if (r != VP_OK) {
        fprintf(stderr, NAME ": %s: VolPack error: %s\n", what,
                vpGetErrorString(vpGetError(vpc)));
        exit(1);
    }
}

static void mul4(double out[4][4], const double a[4][4], const double b[4][4])
{
    double t[4][4];
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++)
            t[r][c] = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c] +
                      a[r][3] * b[3][c];
    memcpy(out, t, sizeof t);
}

/* A rotation M0 whose third row is the reference view direction v (toward
 * the viewer, object axes): VolPack's vpShadeTable takes the viewer at +z
 * of world space, so the model matrix M0 puts the reference viewer there. */
static void reference_rotation(double M0[4][4], const double v[3])
{
    double a[3] = { 1, 0, 0 };
    if (fabs(v[0]) > 0.9)
        a[0] = 0, a[1] = 1;
    double x[3] = { a[1] * v[2] - a[2] * v[1], a[2] * v[0] - a[0] * v[2],
                    a[0] * v[1] - a[1] * v[0] };
    double len = sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    for (int i = 0; i < 3; i++)
        x[i] /= len;
    double y[3] = { v[1] * x[2] - v[2] * x[1], v[2] * x[0] - v[0] * x[2],
                    v[0] * x[1] - v[1] * x[0] };
    memset(M0, 0, 16 * sizeof(double));
    for (int i = 0; i < 3; i++) {
        M0[0][i] = x[i];
        M0[1][i] = y[i];
        M0[2][i] = v[i];
    }
    M0[3][3] = 1;
}

/* VolPack's overall transform is viewport * project * view * model *
 * prematrix (vp_view.c), with prematrix taking voxel coordinates into a
 * cube centered at the origin and viewport taking clip coordinates to
 * pixels.  Their constants differ between VolPack versions, so they are
 * measured: with model = project = identity, the product for view = I and
 * for view = 2I gives, per axis, viewport scale * prematrix scale, and the
 * two offsets.  Only the product of the two scales is determined, and only
 * it matters (the model matrix is a rotation about the origin). */
typedef struct vp_frame {
    double port[4][4], pre[4][4];
} vp_frame;

static void probe_frame(vpContext *vpc, vp_frame *f, const size_t dim[3])
{
    double I[4][4] = { { 1, 0, 0, 0 }, { 0, 1, 0, 0 }, { 0, 0, 1, 0 }, { 0, 0, 0, 1 } };
    double I2[4][4] = { { 2, 0, 0, 0 }, { 0, 2, 0, 0 }, { 0, 0, 2, 0 }, { 0, 0, 0, 1 } };
    double s1[4][4], s2[4][4];
    check(vpc, vpCurrentMatrix(vpc, VP_MODEL), "vpCurrentMatrix");
    check(vpc, vpSetMatrix(vpc, I), "vpSetMatrix");
    check(vpc, vpCurrentMatrix(vpc, VP_PROJECT), "vpCurrentMatrix");
    check(vpc, vpSetMatrix(vpc, I), "vpSetMatrix");
    check(vpc, vpCurrentMatrix(vpc, VP_VIEW), "vpCurrentMatrix");
    check(vpc, vpSetMatrix(vpc, I), "vpSetMatrix");
    check(vpc, vpGetMatrix(vpc, VP_SCREEN, s1), "vpGetMatrix");
    check(vpc, vpSetMatrix(vpc, I2), "vpSetMatrix");
    check(vpc, vpGetMatrix(vpc, VP_SCREEN, s2), "vpGetMatrix");
    size_t maxdim = dim[0] > dim[1] ? dim[0] : dim[1];
    maxdim = maxdim > dim[2] ? maxdim : dim[2];
    double p = 1.0 / (double)maxdim;
    memset(f, 0, sizeof *f);
    for (int i = 0; i < 3; i++) {
        double a = s1[i][i] / p;
        f->port[i][i] = a;
        f->port[i][3] = 2 * s1[i][3] - s2[i][3];
        f->pre[i][i] = p;
        f->pre[i][3] = (s2[i][3] - s1[i][3]) / a;
    }
    f->port[3][3] = f->pre[3][3] = 1;
}

/* Inverse of a diagonal-plus-translation matrix. */
static void inv_diag(double out[4][4], const double m[4][4])
{
    memset(out, 0, 16 * sizeof(double));
    for (int i = 0; i < 3; i++) {
        out[i][i] = 1 / m[i][i];
        out[i][3] = -m[i][3] / m[i][i];
    }
    out[3][3] = 1;
}

/* Sets VolPack's view matrix so that its overall transform equals
 * voxwarp's object-to-image matrix M for this view: same pixel x, same
 * pixel row (row 0 = top, which is what voxwarp stores first) and the
 * same depth axis (z toward the viewer, scaled into [0, 1]; VolPack uses
 * it for the slice order, and for depth cueing, which is off).  VolPack
 * samples pixel (u, v) at coordinate (u, v), voxwarp at (u + .5, v + .5). */
static void set_view(vpContext *vpc, const bench_args *a, const vp_frame *f,
                     const double M0[4][4], double azimuth, int size)
{
    double M[3][4], sc;
    bench_view_matrix(M, &sc, a, azimuth, size);
    double radius = 0;
    for (int k = 0; k < 3; k++)
        radius += pow((double)(a->dim[k] - 1) * a->spacing[k], 2);
    radius = 0.5 * sqrt(radius) * sc * 1.01; /* in pixels */
    double want[4][4] = { { 0 } };
    for (int c = 0; c < 4; c++) {
        want[0][c] = M[0][c];
        want[1][c] = M[1][c];
        want[2][c] = M[2][c] / (2 * radius);
    }
    want[0][3] -= 0.5;
    want[1][3] -= 0.5;
    want[2][3] += 0.5;
    want[3][3] = 1;

    double port_inv[4][4], pre_inv[4][4], M0t[4][4] = { { 0 } }, V[4][4];
    inv_diag(port_inv, f->port);
    inv_diag(pre_inv, f->pre);
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            M0t[r][c] = M0[c][r];
    M0t[3][3] = 1;
    mul4(V, port_inv, want);
    mul4(V, V, pre_inv);
    mul4(V, V, M0t);
    check(vpc, vpCurrentMatrix(vpc, VP_VIEW), "vpCurrentMatrix");
    check(vpc, vpSetMatrix(vpc, V), "vpSetMatrix");
    /* Guard the derivation: VolPack's own product must give `want`. */
    double got[4][4];
    check(vpc, vpGetMatrix(vpc, VP_SCREEN, got), "vpGetMatrix");
    for (int r = 0; r < 4; r++)
        for (int c = 0; c < 4; c++)
            if (fabs(got[r][c] - want[r][c]) > 1e-6 * (1 + fabs(want[r][c]))) {
                fprintf(stderr, NAME ": view matrix mismatch at [%d][%d]: %g vs %g\n", r, c,
                        got[r][c], want[r][c]);
                exit(1);
            }
}

int main(int argc, char **argv)
{
    bench_args a;
    /* this driver's own flag, taken out before the common options */
    int shade_per_frame = 0, n = 0;
    for (int i = 0; i < argc; i++) {
        if (i > 0 && !strcmp(argv[i], "--shade-per-frame"))
            shade_per_frame = 1;
        else
            argv[n++] = argv[i];
    }
    argc = n;
    bench_parse(&a, argc, argv, NAME);
    uint8_t *data = bench_load(&a, NAME);
    int nx = (int)a.dim[0], ny = (int)a.dim[1], nz = (int)a.dim[2];
    size_t count = (size_t)nx * ny * nz;
    int channels = a.rgb ? 3 : 1;

    vpContext *vpc = vpCreateContext();
    voxel *vox = malloc(count * sizeof *vox);
    float vtable[VP_SCALAR_MAX + 1], gtable[VP_GRAD_MAX + 1];
    float *shade = malloc((VP_NORM_MAX + 1) * channels * sizeof *shade);
    if (!vpc || !vox || !shade) {
        fprintf(stderr, NAME ": out of memory\n");
        return 1;
    }
    /* The same tables vpRamp would fill for these breakpoints. */
    for (int i = 0; i <= VP_SCALAR_MAX; i++)
        vtable[i] = (float)bench_ramp_eval(&a.ramp, i);
    for (int i = 0; i <= VP_GRAD_MAX; i++)
        gtable[i] = (float)bench_ramp_eval(&a.gramp, i);

    check(vpc, vpSetVolumeSize(vpc, nx, ny, nz), "vpSetVolumeSize");
    check(vpc, vpSetVoxelSize(vpc, sizeof(voxel), 3, 1, 2), "vpSetVoxelSize");
    check(vpc, vpSetVoxelField(vpc, NORMAL_FIELD, sizeof(short), offsetof(voxel, normal),
                               VP_NORM_MAX), "vpSetVoxelField");
    check(vpc, vpSetVoxelField(vpc, VALUE_FIELD, 1, offsetof(voxel, value), VP_SCALAR_MAX),
          "vpSetVoxelField");
    check(vpc, vpSetVoxelField(vpc, GRADIENT_FIELD, 1, offsetof(voxel, gradient), VP_GRAD_MAX),
          "vpSetVoxelField");
    check(vpc, vpSetRawVoxels(vpc, vox, (int)(count * sizeof *vox), sizeof *vox,
                              nx * (int)sizeof *vox, nx * ny * (int)sizeof *vox),
          "vpSetRawVoxels");
    check(vpc, vpSetClassifierTable(vpc, 0, VALUE_FIELD, vtable, sizeof vtable),
          "vpSetClassifierTable");
    check(vpc, vpSetClassifierTable(vpc, 1, GRADIENT_FIELD, gtable, sizeof gtable),
          "vpSetClassifierTable");
    check(vpc, vpSetd(vpc, VP_MIN_VOXEL_OPACITY, a.min_opacity), "VP_MIN_VOXEL_OPACITY");
    check(vpc, vpSetd(vpc, VP_MAX_RAY_OPACITY, a.early_termination), "VP_MAX_RAY_OPACITY");

    /* Shading: one material, one white light, no depth cueing. */
    check(vpc, vpSetLookupShader(vpc, channels, 1, NORMAL_FIELD, shade,
                                 (VP_NORM_MAX + 1) * channels * sizeof *shade, 0, NULL, 0),
          "vpSetLookupShader");
    /* Equation 2's c_p k per channel (gray uses the first component). */
    double m[3];
    for (int i = 0; i < 3; i++)
        m[i] = a.material[a.rgb ? i : 0];
    check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_AMBIENT, VP_BOTH_SIDES, a.ka * m[0],
                             a.ka * m[1], a.ka * m[2]), "vpSetMaterial");
    check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_DIFFUSE, VP_BOTH_SIDES, a.kd * m[0],
                             a.kd * m[1], a.kd * m[2]), "vpSetMaterial");
    check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_SPECULAR, VP_BOTH_SIDES, a.ks * m[0],
                             a.ks * m[1], a.ks * m[2]), "vpSetMaterial");
    check(vpc, vpSetMaterial(vpc, VP_MATERIAL0, VP_SHINYNESS, VP_BOTH_SIDES, a.shininess, 0,
                             0), "vpSetMaterial");
    double R[3][3], M0[4][4], L[3];
    bench_view_rotation(R, bench_azimuth(&a, 0), a.elevation, a.up_axis);
    reference_rotation(M0, R[2]);
    check(vpc, vpCurrentMatrix(vpc, VP_MODEL), "vpCurrentMatrix");
    check(vpc, vpSetMatrix(vpc, M0), "vpSetMatrix");
    /* vpSetLight multiplies by the model matrix: give it object axes. */
    bench_light_object(L, &a);
    check(vpc, vpSetLight(vpc, VP_LIGHT0, VP_DIRECTION, L[0], L[1], L[2]), "vpSetLight");
    check(vpc, vpSetLight(vpc, VP_LIGHT0, VP_COLOR, 1, 1, 1), "vpSetLight");
    check(vpc, vpEnable(vpc, VP_LIGHT0, 1), "vpEnable");
    check(vpc, vpEnable(vpc, VP_DEPTH_CUE, 0), "vpEnable");
    check(vpc, vpSeti(vpc, VP_INT_WIDTH_HINT, nx + ny + nz), "VP_INT_WIDTH_HINT");
    check(vpc, vpSeti(vpc, VP_INT_HEIGHT_HINT, nx + ny + nz), "VP_INT_HEIGHT_HINT");

    double t0 = bench_now_ms();
    check(vpc, vpVolumeNormals(vpc, data, (int)count, VALUE_FIELD, GRADIENT_FIELD,
                               NORMAL_FIELD), "vpVolumeNormals");
    double t1 = bench_now_ms();
    check(vpc, vpClassifyVolume(vpc), "vpClassifyVolume");
    double t2 = bench_now_ms();
    check(vpc, vpShadeTable(vpc), "vpShadeTable");
    double t3 = bench_now_ms();

    size_t kept = 0;
    for (size_t i = 0; i < count; i++)
        kept += vtable[vox[i].value] * gtable[vox[i].gradient] > a.min_opacity;
    int xs, ys, zs;
    vpGeti(vpc, VP_VIEW_X_SIZE, &xs);
    vpGeti(vpc, VP_VIEW_Y_SIZE, &ys);
    vpGeti(vpc, VP_VIEW_Z_SIZE, &zs);
    printf("program volpack%s\n", shade_per_frame ? " shade-per-frame" : "");
    printf("voxels %zu %zu\n", kept, count);
    printf("precompute_ms %.3f normals_ms %.3f classify_ms %.3f shade_ms %.3f\n", t3 - t0,
           t1 - t0, t2 - t1, t3 - t2);
    printf("encoding_bytes %ld\n", (long)xs + ys + zs);

    for (int s = 0; s < a.nsizes; s++) {
        int size = a.sizes[s];
        uint8_t *img = calloc((size_t)size * size, channels);
        if (!img) {
            fprintf(stderr, NAME ": out of memory\n");
            return 1;
        }
        check(vpc, vpSetImage(vpc, img, size, size, size * channels,
                              a.rgb ? VP_RGB : VP_LUMINANCE), "vpSetImage");
        vp_frame frame;
        probe_frame(vpc, &frame, a.dim);
        check(vpc, vpCurrentMatrix(vpc, VP_MODEL), "vpCurrentMatrix");
        check(vpc, vpSetMatrix(vpc, M0), "vpSetMatrix");
        for (int w = 0; w < a.warmup; w++) {
            set_view(vpc, &a, &frame, M0, bench_azimuth(&a, 0), size);
            check(vpc, vpRenderClassifiedVolume(vpc), "vpRenderClassifiedVolume");
        }
        for (int v = 0; v < a.views; v++) {
            set_view(vpc, &a, &frame, M0, bench_azimuth(&a, v), size);
            double c0 = bench_cpu_ms(), f0 = bench_now_ms();
            if (shade_per_frame)
                check(vpc, vpShadeTable(vpc), "vpShadeTable");
            check(vpc, vpRenderClassifiedVolume(vpc), "vpRenderClassifiedVolume");
            double f1 = bench_now_ms(), c1 = bench_cpu_ms();
            printf("frame %d 1 %d %.3f %.3f\n", size, v, f1 - f0, c1 - c0);
            if (v == a.save_view)
                bench_save(&a, size, img, channels, NAME);
        }
        free(img);
    }
    printf("maxrss_kb %ld\n", bench_maxrss_kb());
    vpDestroyContext(vpc);
    free(vox);
    free(shade);
    free(data);
    return 0;
}
