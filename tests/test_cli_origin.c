/* test_cli_origin.c - a volume's physical origin places what is merged
 * over it: a mesh exported in scanner coordinates and an overlay with its
 * own origin land on the same voxels as over the same volume at origin 0. */
#include "tu_mesh.h"
#include "tu_read.h"

static char shells[512], sphere[512], ras[512], over[512], ball0[512], ball_scanner[512];

/* Where the RAS copy's voxel 0 lies once reordered to LPS: off 0 on every
 * axis, and such that every sum below is exact in float and double. */
static const double org[3] = { -100.5, 37.25, -250 };

/* The LPS volume v (u8 or f32 voxels, as a phantom is) written as a NRRD
 * stored RAS: x and y reversed, directions along RAS +x, +y, +z, and the
 * space origin of the stored voxel 0, which is LPS voxel (nx-1, ny-1, 0),
 * at org + (nx-1, ny-1, 0) * spacing, in RAS (x and y negated). */
static void write_ras(const char *path, const vw_volume *v)
{
    size_t es = vw_type_size(v->type), nx = v->dim[0], ny = v->dim[1], nz = v->dim[2];
    unsigned char *d = malloc(nx * ny * nz * es);
    for (size_t k = 0; k < nz; k++)
        for (size_t j = 0; j < ny; j++)
            for (size_t i = 0; i < nx; i++)
                memcpy(d + ((k * ny + j) * nx + i) * es,
                       (const unsigned char *)v->data +
                           ((k * ny + (ny - 1 - j)) * nx + (nx - 1 - i)) * es,
                       es);
    double o[3] = { -(org[0] + (double)(nx - 1) * v->spacing[0]),
                    -(org[1] + (double)(ny - 1) * v->spacing[1]), org[2] };
    char hdr[1024];
    snprintf(hdr, sizeof hdr,
             "NRRD0004\ntype: %s\ndimension: 3\nspace: right-anterior-superior\n"
             "sizes: %zu %zu %zu\nspace directions: (%.17g,0,0) (0,%.17g,0) (0,0,%.17g)\n"
             "space origin: (%.17g,%.17g,%.17g)\nendian: %s\nencoding: raw\n\n",
             v->type == VW_F32 ? "float" : "uchar", nx, ny, nz, v->spacing[0], v->spacing[1],
             v->spacing[2], o[0], o[1], o[2], tr_host_big() ? "big" : "little");
    tr_write2(path, hdr, d, nx * ny * nz * es);
    free(d);
}

/* The overlay in LPS with its own space origin: its voxel 0 at org, where
 * the RAS copy's voxel 0 lies, as both lie at 0 without origins. */
static void write_lps(const char *path, const vw_volume *v)
{
    char hdr[1024];
    snprintf(hdr, sizeof hdr,
             "NRRD0004\ntype: %s\ndimension: 3\nspace: LPS\nsizes: %zu %zu %zu\n"
             "space directions: (%.17g,0,0) (0,%.17g,0) (0,0,%.17g)\n"
             "space origin: (%.17g,%.17g,%.17g)\nendian: %s\nencoding: raw\n\n",
             v->type == VW_F32 ? "float" : "uchar", v->dim[0], v->dim[1], v->dim[2],
             v->spacing[0], v->spacing[1], v->spacing[2], org[0], org[1], org[2],
             tr_host_big() ? "big" : "little");
    tr_write2(path, hdr, v->data, vw_volume_count(v) * vw_type_size(v->type));
}

static int setup(void **state)
{
    (void)state;
    snprintf(shells, sizeof shells, "%s", tu_tmp("shells.nrrd"));
    snprintf(sphere, sizeof sphere, "%s", tu_tmp("sphere.nrrd"));
    snprintf(ras, sizeof ras, "%s", tu_tmp("shells-ras.nrrd"));
    snprintf(over, sizeof over, "%s", tu_tmp("sphere-lps.nrrd"));
    snprintf(ball0, sizeof ball0, "%s", tu_tmp("ball0.stl"));
    snprintf(ball_scanner, sizeof ball_scanner, "%s", tu_tmp("ball-scanner.stl"));
    if (tu_run(NULL, NULL, "phantom shells --size 48 -o '%s'", shells) ||
        tu_run(NULL, NULL, "phantom sphere --size 32 -o '%s'", sphere))
        return -1;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *v = tr_read(ctx, shells, NULL), *s = tr_read(ctx, sphere, NULL);
    write_ras(ras, v);
    write_lps(over, s);
    vw_volume_free(v);
    vw_volume_free(s);
    tu_ctx_done(ctx);
    /* a ball poking out of the shells toward +x, at the same place in the
     * volume's frame and in scanner coordinates (org added) */
    const double c0[3] = { 36, 24, 24 }, c1[3] = { 36 + org[0], 24 + org[1], 24 + org[2] };
    size_t n;
    float *tri = tm_icosphere(3, c0, 8, &n);
    tm_write_stl_binary(ball0, tri, n);
    free(tri);
    tri = tm_icosphere(3, c1, 8, &n);
    tm_write_stl_binary(ball_scanner, tri, n);
    free(tri);
    return 0;
}

static void run_ok(const char *fmt, ...)
{
    char cmd[4096];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(cmd, sizeof cmd, fmt, ap);
    va_end(ap);
    char *err = NULL;
    if (tu_run(NULL, &err, "%s", cmd) != 0)
        fail_msg("voxwarp %s failed: %s", cmd, err);
    free(err);
}

/* The RAS copy reads as the same LPS voxels with voxel 0 at org. */
static void test_copy_has_the_origin(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(tu_run(&out, NULL, "info '%s'", ras), 0);
    assert_non_null(strstr(out, "\norigin:      -100.5, 37.25, -250\n"));
    assert_non_null(strstr(out, "reordered to LPS"));
    free(out);
}

/* The mesh in scanner coordinates over the RAS copy renders as the mesh
 * in the volume's frame over the volume at 0 (within float rounding of
 * the shifted STL vertices: PSNR), in both renderers; the same mesh taken
 * as if the origin were 0 lies outside the grid and does not show. */
static void test_mesh_in_scanner_coordinates(void **state)
{
    (void)state;
    static const char *renderers[] = { "shearwarp", "raycast" };
    for (int r = 0; r < 2; r++) {
        const char *opts = "--mesh-color red --elevation 10 --azimuth 30 --size 128";
        char ref[512], got[512];
        snprintf(ref, sizeof ref, "%s", tu_tmp("ref.png"));
        snprintf(got, sizeof got, "%s", tu_tmp("got.png"));
        run_ok("render '%s' --mesh '%s' %s --renderer %s -o '%s'", shells, ball0, opts,
               renderers[r], ref);
        run_ok("render '%s' --mesh '%s' %s --renderer %s -o '%s'", ras, ball_scanner, opts,
               renderers[r], got);
        size_t nref = tm_red_pixels(ref), ngot = tm_red_pixels(got);
        print_message("%s: %zu red pixels over the volume at 0, %zu in scanner coordinates\n",
                      renderers[r], nref, ngot);
        assert_true(nref > 200);
        assert_true(ngot + 10 > nref && ngot < nref + 10);
        run_ok("compare '%s' '%s' --min-psnr 40", ref, got);
        run_ok("render '%s' --mesh '%s' %s --renderer %s -o '%s'", ras, ball0, opts,
               renderers[r], got);
        assert_int_equal(tm_red_pixels(got), 0);
    }
}

/* An overlay whose file gives its origin: over the RAS copy (both voxel
 * 0s at org) the image is the one of the two volumes at 0, to the byte. */
static void test_overlay_by_origins(void **state)
{
    (void)state;
    const char *opts = "--overlay-window 0,1 --overlay-iso 0.5w:1:1:red --size 128";
    char ref[512], got[512];
    snprintf(ref, sizeof ref, "%s", tu_tmp("oref.png"));
    snprintf(got, sizeof got, "%s", tu_tmp("ogot.png"));
    run_ok("render '%s' --overlay '%s' %s -o '%s'", shells, sphere, opts, ref);
    run_ok("render '%s' --overlay '%s' %s -o '%s'", ras, over, opts, got);
    assert_true(tm_red_pixels(ref) > 200);
    run_ok("compare '%s' '%s' --max-rmse 0", ref, got);
    /* --overlay-origin still overrides the file's */
    run_ok("render '%s' --overlay '%s' %s --overlay-origin 0,0,0 -o '%s'", ras, over, opts,
           got);
    assert_int_equal(tm_red_pixels(got), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_copy_has_the_origin),
        cmocka_unit_test(test_mesh_in_scanner_coordinates),
        cmocka_unit_test(test_overlay_by_origins),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
