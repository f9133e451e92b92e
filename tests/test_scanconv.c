/* test_scanconv.c - geometry scan-converted into the sampled array: atoms
 * land where their density is, a mesh sphere renders like the analytic
 * sphere phantom.  By coordinates and by measured image differences. */
#include "tu_mesh.h"

#include <stdint.h>

static float fat(const vw_volume *v, long i, long j, long k)
{
    return ((const float *)v->data)[((size_t)k * v->dim[1] + (size_t)j) * v->dim[0] +
                                    (size_t)i];
}

static vw_volume *read_map(vw_ctx *ctx, const char *path)
{
    vw_volume *v = NULL;
    if (vw_volume_read(ctx, &v, path, NULL) != VW_OK)
        fail_msg("%s: %s", path, vw_ctx_error(ctx));
    return v;
}

/* From voxel (i, j, k), climbs to the local maximum of the density (the
 * largest of the 26 neighbours, until none is larger), then places the
 * maximum within its voxel by a parabola through the logarithms of the
 * values on each axis (exact for a Gaussian peak).  -1 when the climb
 * reaches the border. */
static int local_max(const vw_volume *v, long i, long j, long k, double peak[3])
{
    long n[3] = { (long)v->dim[0], (long)v->dim[1], (long)v->dim[2] };
    for (;;) {
        if (i < 1 || j < 1 || k < 1 || i > n[0] - 2 || j > n[1] - 2 || k > n[2] - 2)
            return -1;
        long bi = i, bj = j, bk = k;
        float best = fat(v, i, j, k);
        for (int dk = -1; dk <= 1; dk++)
            for (int dj = -1; dj <= 1; dj++)
                for (int di = -1; di <= 1; di++)
                    if (fat(v, i + di, j + dj, k + dk) > best) {
                        best = fat(v, i + di, j + dj, k + dk);
                        bi = i + di, bj = j + dj, bk = k + dk;
                    }
        if (bi == i && bj == j && bk == k)
            break;
        i = bi, j = bj, k = bk;
    }
    long c[3] = { i, j, k };
    for (int a = 0; a < 3; a++) {
        long lo[3] = { i, j, k }, hi[3] = { i, j, k };
        lo[a]--, hi[a]++;
        double f0 = log(fmax(fat(v, lo[0], lo[1], lo[2]), 1e-9));
        double f1 = log(fmax(fat(v, i, j, k), 1e-9));
        double f2 = log(fmax(fat(v, hi[0], hi[1], hi[2]), 1e-9));
        double den = f0 - 2 * f1 + f2;
        peak[a] = (double)c[a] + (den < 0 ? 0.5 * (f0 - f2) / den : 0);
    }
    return 0;
}

static double dist3(const double a[3], const double b[3])
{
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

/* The atoms of 1orc.pdb against the density gemmi computed from them
 * (tests/data/model/1orc_map.ccp4, its box starting at NCSTART 13 43 -1
 * of the cell's grid): an atom's position in the map's index frame is
 * (pos - origin) / spacing; there the density has a local maximum within
 * half a voxel.  At 0.5 A per voxel a few atoms have no maximum of their
 * own (a carbonyl carbon 1.2 A from its heavier oxygen: the two peaks
 * merge into one); for those, the maximum the climb reaches must be
 * within half a voxel of the bonded neighbour it belongs to, and they
 * must stay few.  Reading the map without its origin (or with the start
 * indices in the wrong axis order) puts every atom voxels away. */
static void check_atoms_on_density(const vw_molecule *m, const vw_volume *map)
{
    size_t own = 0, merged = 0;
    double worst = 0;
    for (size_t n = 0; n < m->natoms; n++) {
        double u[3], peak[3];
        for (int a = 0; a < 3; a++)
            u[a] = (m->atoms[n].pos[a] - map->origin[a]) / map->spacing[a];
        if (local_max(map, lrint(u[0]), lrint(u[1]), lrint(u[2]), peak))
            fail_msg("atom %zu: the climb left the map", n);
        double d = dist3(u, peak);
        if (d < 0.5) {
            own++;
            worst = fmax(worst, d);
            continue;
        }
        /* a merged peak: it must be another atom's, within half a voxel */
        int found = 0;
        for (size_t q = 0; q < m->natoms && !found; q++) {
            double w[3];
            for (int a = 0; a < 3; a++)
                w[a] = (m->atoms[q].pos[a] - map->origin[a]) / map->spacing[a];
            found = q != n && dist3(w, peak) < 0.5 && dist3(w, u) < 1.6 / map->spacing[0];
        }
        if (!found)
            fail_msg("atom %zu (%s %s): no density maximum within half a voxel (nearest "
                     "%.2f voxels away, no bonded atom there)", n, m->atoms[n].element,
                     m->atoms[n].name, d);
        merged++;
    }
    print_message("atoms on their own density maximum: %zu of %zu (worst %.3f voxel), "
                  "%zu on a bonded neighbour's merged peak\n", own, m->natoms, worst, merged);
    assert_true(merged <= m->natoms / 50);
}

static void test_atoms_land_on_density(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_molecule *m = NULL;
    assert_int_equal(vw_molecule_read(ctx, &m, tu_data("model/1orc.pdb")), VW_OK);
    vw_volume *map = read_map(ctx, tu_data("model/1orc_map.ccp4"));
    assert_true(fabs(map->origin[0] - 13 * 0.5) < 1e-9);
    assert_true(fabs(map->origin[1] - 43 * 0.5) < 1e-9);
    assert_true(fabs(map->origin[2] - -1 * 0.5) < 1e-9);
    check_atoms_on_density(m, map);
    vw_volume_free(map);
    vw_molecule_free(m);
    tu_ctx_done(ctx);
}

/* The same map stored with MAPC MAPR MAPS 3 1 2 (columns along z, rows
 * along x, sections along y), its start indices in that file order:
 * read back, the same voxels at the same origin, so the atoms land. */
static void test_atoms_land_on_permuted_map(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    size_t len;
    unsigned char *d = tu_slurp(tu_data("model/1orc_map.ccp4"), &len);
    int32_t w[256];
    memcpy(w, d, 1024);
    int32_t nx = w[0], ny = w[1], nz = w[2], sx = w[4], sy = w[5], sz = w[6];
    assert_true(w[16] == 1 && w[17] == 2 && w[18] == 3);
    size_t ext = (size_t)w[23]; /* gemmi's symmetry records */
    int32_t nw[256];
    memcpy(nw, w, 1024);
    nw[0] = nz, nw[1] = nx, nw[2] = ny;
    nw[4] = sz, nw[5] = sx, nw[6] = sy;
    nw[16] = 3, nw[17] = 1, nw[18] = 2;
    size_t count = (size_t)nx * (size_t)ny * (size_t)nz;
    assert_int_equal(len, 1024 + ext + 4 * count);
    unsigned char *p = malloc(len);
    memcpy(p, nw, 1024);
    memcpy(p + 1024, d + 1024, ext);
    const float *in = (const float *)(d + 1024 + ext);
    float *out = (float *)(p + 1024 + ext);
    /* file element (c, r, s) = voxel (x, y, z) = (r, s, c) */
    for (size_t s = 0; s < (size_t)ny; s++)
        for (size_t r = 0; r < (size_t)nx; r++)
            for (size_t c = 0; c < (size_t)nz; c++)
                out[(s * (size_t)nx + r) * (size_t)nz + c] =
                    in[(c * (size_t)ny + s) * (size_t)nx + r];
    tu_write(tu_tmp("perm.ccp4"), p, len);
    vw_volume *a = read_map(ctx, tu_data("model/1orc_map.ccp4"));
    vw_volume *b = read_map(ctx, tu_tmp("perm.ccp4"));
    assert_memory_equal(a->dim, b->dim, sizeof a->dim);
    assert_memory_equal(a->origin, b->origin, sizeof a->origin);
    assert_memory_equal(a->data, b->data, 4 * count);
    vw_molecule *m = NULL;
    assert_int_equal(vw_molecule_read(ctx, &m, tu_data("model/1orc.pdb")), VW_OK);
    check_atoms_on_density(m, b);
    vw_molecule_free(m);
    vw_volume_free(a);
    vw_volume_free(b);
    free(p);
    free(d);
    tu_ctx_done(ctx);
}

/* The ball and stick on the map's grid: every atom's sphere is centered
 * on the atom (the centroid of its field, for the isolated waters), the
 * field is 1 at the center and 0 beyond the sphere plus half a voxel. */
static void test_ball_and_stick_on_map_grid(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_molecule *m = NULL;
    assert_int_equal(vw_molecule_read(ctx, &m, tu_data("model/1orc.pdb")), VW_OK);
    vw_volume *map = read_map(ctx, tu_data("model/1orc_map.ccp4"));
    vw_grid g;
    for (int a = 0; a < 3; a++) {
        g.dim[a] = map->dim[a];
        g.origin[a] = map->origin[a];
        g.spacing[a] = map->spacing[a];
    }
    vw_ballstick o;
    vw_ballstick_init(&o);
    o.atom_radius = 0.6;
    vw_geometry geo;
    assert_int_equal(vw_scan_molecule(ctx, &geo, &g, m, &o), VW_OK);
    size_t waters = 0;
    double worst = 0;
    for (size_t n = 0; n < m->natoms; n++) {
        double u[3];
        for (int a = 0; a < 3; a++)
            u[a] = (m->atoms[n].pos[a] - g.origin[a]) / g.spacing[a];
        long c[3] = { lrint(u[0]), lrint(u[1]), lrint(u[2]) };
        assert_true(fat(geo.field, c[0], c[1], c[2]) > 0.8f);
        /* a water: no bond; the centroid of its values is the atom */
        int bonded = 0;
        for (size_t b = 0; b < m->nbonds; b++)
            bonded |= m->bonds[b][0] == n || m->bonds[b][1] == n;
        if (bonded)
            continue;
        double sum = 0, mom[3] = { 0, 0, 0 };
        for (long k = c[2] - 3; k <= c[2] + 3; k++)
            for (long j = c[1] - 3; j <= c[1] + 3; j++)
                for (long i = c[0] - 3; i <= c[0] + 3; i++) {
                    /* a ball window about the atom, 1 A: symmetric about
                     * it, so a centered sphere gives its center */
                    double w[3] = { (double)i, (double)j, (double)k };
                    if (dist3(w, u) > 2.0)
                        continue;
                    double f = fat(geo.field, i, j, k);
                    sum += f;
                    mom[0] += f * (double)i, mom[1] += f * (double)j, mom[2] += f * (double)k;
                }
        double cen[3] = { mom[0] / sum, mom[1] / sum, mom[2] / sum };
        /* another atom's sphere within the window would pull the
         * centroid: none nearer than 1 + 0.6 + 0.25 A */
        int alone = 1;
        for (size_t q = 0; q < m->natoms; q++)
            alone &= q == n || dist3(m->atoms[q].pos, m->atoms[n].pos) > 2.4;
        if (!alone)
            continue;
        waters++;
        worst = fmax(worst, dist3(cen, u));
        /* the oxygen's color, red */
        size_t at = ((size_t)c[2] * g.dim[1] + (size_t)c[1]) * g.dim[0] + (size_t)c[0];
        assert_int_equal(geo.rgb[3 * at], 255);
        assert_true(geo.rgb[3 * at + 1] < 20);
        /* 0 beyond radius + h / 2 */
        assert_true(fat(geo.field, c[0] + 3, c[1], c[2]) == 0.0f);
    }
    print_message("%zu isolated waters: sphere centroids within %.3f voxel of the atoms\n", waters, worst);
    assert_true(waters > 5);
    assert_true(worst < 0.1);
    vw_geometry_free(ctx, &geo);
    vw_volume_free(map);
    vw_molecule_free(m);
    tu_ctx_done(ctx);
}

/* ---- a mesh sphere against the sphere phantom ---- */

#define N 64

/* The silhouette's edges along the middle row and column: where the
 * largest channel first and last crosses `t`, linearly interpolated. */
static void silhouette(const vw_image *img, double t, double e[4])
{
    const uint8_t *p = img->data;
    int w = img->width, h = img->height, ch = img->channels;
    for (int dir = 0; dir < 2; dir++) {
        int n = dir ? h : w;
        double v[256];
        for (int s = 0; s < n; s++) {
            int u = dir ? w / 2 : s, y = dir ? s : h / 2;
            int m = 0;
            for (int c = 0; c < ch; c++)
                m = p[(size_t)y * img->stride + (size_t)u * (size_t)ch + (size_t)c] > m
                        ? p[(size_t)y * img->stride + (size_t)u * (size_t)ch + (size_t)c]
                        : m;
            v[s] = m;
        }
        int s0 = 0, s1 = n - 1;
        while (s0 < n - 1 && v[s0 + 1] < t)
            s0++;
        while (s1 > 0 && v[s1 - 1] < t)
            s1--;
        e[2 * dir] = s0 + (t - v[s0]) / (v[s0 + 1] - v[s0]);
        e[2 * dir + 1] = s1 - (t - v[s1]) / (v[s1 - 1] - v[s1]);
    }
}

static void test_mesh_sphere_renders_like_phantom(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    /* the phantom: radius 0.6 of the half-width (N - 1) / 2, centered */
    double c[3] = { (N - 1) / 2.0, (N - 1) / 2.0, (N - 1) / 2.0 }, r = 0.6 * (N - 1) / 2.0;
    size_t nt;
    float *tri = tm_icosphere(4, c, r, &nt);
    tm_write_stl_binary(tu_tmp("sphere.stl"), tri, nt);
    tm_write_stl_ascii(tu_tmp("sphere_a.stl"), tri, nt);
    free(tri);
    vw_mesh *mb = NULL, *ma = NULL;
    assert_int_equal(vw_mesh_read(ctx, &mb, tu_tmp("sphere.stl")), VW_OK);
    assert_int_equal(vw_mesh_read(ctx, &ma, tu_tmp("sphere_a.stl")), VW_OK);
    vw_volume *ph = NULL;
    assert_int_equal(vw_phantom(ctx, &ph, "sphere", N), VW_OK);
    vw_grid g = { { N, N, N }, { 0, 0, 0 }, { 1, 1, 1 } };
    vw_geometry gb, ga;
    const double white[3] = { 1, 1, 1 };
    assert_int_equal(vw_scan_mesh(ctx, &gb, &g, mb, white), VW_OK);
    assert_int_equal(vw_scan_mesh(ctx, &ga, &g, ma, white), VW_OK);
    size_t n = vw_volume_count(ph);
    assert_memory_equal(gb.field->data, ga.field->data, n * sizeof(float));
    /* the field: the phantom's within the facets' sagitta (r (1 - cos)
     * of half an edge's angle: < 0.02 voxel at 5120 triangles) */
    double maxd = 0;
    for (size_t i = 0; i < n; i++)
        maxd = fmax(maxd, fabs(((float *)gb.field->data)[i] - ((float *)ph->data)[i]));
    print_message("mesh sphere vs phantom: largest field difference %.4f\n", maxd);
    assert_true(maxd < 0.03);
    /* both classified alike: the phantom as any volume, the mesh as a
     * geometry (the same isosurface at 0.5 in window units 0..1) */
    vw_classified *cm = NULL, *cp = NULL;
    assert_int_equal(vw_geometry_classify(ctx, &cm, &gb, NULL), VW_OK);
    vw_params p;
    vw_params_init(&p);
    vw_transfer_init(&p.transfer);
    p.transfer.niso = 1;
    p.transfer.iso[0] = (vw_iso){ 0.5, VW_UNIT_WINDOW, 1.0, 1.0, { 1, 1, 1 } };
    p.prep.window_mode = VW_WINDOW_VALUE;
    p.prep.window[0] = 0;
    p.prep.window[1] = 1;
    p.channels = 3;
    assert_int_equal(vw_classify_volume(ctx, &cp, ph, &p), VW_OK);
    const double views[4][2] = { { 0, 0 }, { 30, 20 }, { 135, -40 }, { 250, 70 } };
    for (int k = 0; k < 4; k++) {
        vw_image *a = tm_render(ctx, cm, views[k][0], views[k][1], VW_RENDERER_SHEARWARP);
        vw_image *b = tm_render(ctx, cp, views[k][0], views[k][1], VW_RENDERER_SHEARWARP);
        vw_image_diff diff;
        assert_int_equal(vw_image_compare(ctx, &diff, a, b, 0), VW_OK);
        double ea[4], eb[4], worst = 0;
        silhouette(a, 20, ea);
        silhouette(b, 20, eb);
        for (int e = 0; e < 4; e++)
            worst = fmax(worst, fabs(ea[e] - eb[e]));
        print_message("view %g,%g: PSNR %.1f dB, silhouette within %.3f px\n", views[k][0],
                      views[k][1], diff.psnr, worst);
        assert_true(diff.psnr >= 35);
        assert_true(worst < 0.5);
        vw_image_free(a);
        vw_image_free(b);
    }
    vw_classified_free(cm);
    vw_classified_free(cp);
    vw_geometry_free(ctx, &ga);
    vw_geometry_free(ctx, &gb);
    vw_volume_free(ph);
    vw_mesh_free(ma);
    vw_mesh_free(mb);
    tu_ctx_done(ctx);
}

/* A mesh moved by (dx, dy, dz) in physical units gives the field moved
 * by that many voxels (spacing 2: half as many): the mesh is in the
 * grid's physical frame, origin and spacing included. */
static void test_mesh_frame(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    double c[3] = { 10 + 16, -4 + 16, 100 + 16 };
    size_t nt;
    float *tri = tm_icosphere(3, c, 9, &nt);
    vw_mesh m = { ctx, nt, (float (*)[9])tri };
    vw_grid g = { { 20, 20, 20 }, { 10, -4, 100 }, { 2, 2, 2 } };
    vw_geometry geo;
    assert_int_equal(vw_scan_mesh(ctx, &geo, &g, &m, NULL), VW_OK);
    /* the center voxel (8, 8, 8) inside, the sphere's +x edge at index
     * 8 + 4.5: value 0.5 there */
    assert_true(fat(geo.field, 8, 8, 8) == 1.0f);
    assert_true(fat(geo.field, 0, 0, 0) == 0.0f);
    float e0 = fat(geo.field, 12, 8, 8), e1 = fat(geo.field, 13, 8, 8);
    assert_true(e0 > 0.5f && e1 < 0.5f && fabsf((e0 + e1) / 2 - 0.5f) < 0.05f);
    vw_geometry_free(ctx, &geo);
    free(tri);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_atoms_land_on_density),
        cmocka_unit_test(test_atoms_land_on_permuted_map),
        cmocka_unit_test(test_ball_and_stick_on_map_grid),
        cmocka_unit_test(test_mesh_sphere_renders_like_phantom),
        cmocka_unit_test(test_mesh_frame),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
