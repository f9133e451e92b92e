/* tu_mesh.h - a mesh sphere, STL writers and a 128x128 render, shared by
 * the mesh, scan-conversion and merge tests. */
#ifndef VW_TU_MESH_H
#define VW_TU_MESH_H

#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* An icosphere: the icosahedron subdivided `level` times, its vertices
 * pushed onto the sphere of center c and radius r (20 * 4^level
 * triangles, counter-clockwise seen from outside).  malloc'd, 9 floats a
 * triangle; *n the count. */
static inline float *tm_icosphere(int level, const double c[3], double r, size_t *n)
{
    const double t = (1 + sqrt(5)) / 2;
    static const int faces[20][3] = {
        { 0, 11, 5 }, { 0, 5, 1 }, { 0, 1, 7 }, { 0, 7, 10 }, { 0, 10, 11 },
        { 1, 5, 9 }, { 5, 11, 4 }, { 11, 10, 2 }, { 10, 7, 6 }, { 7, 1, 8 },
        { 3, 9, 4 }, { 3, 4, 2 }, { 3, 2, 6 }, { 3, 6, 8 }, { 3, 8, 9 },
        { 4, 9, 5 }, { 2, 4, 11 }, { 6, 2, 10 }, { 8, 6, 7 }, { 9, 8, 1 },
    };
    double v[12][3] = { { -1, t, 0 }, { 1, t, 0 }, { -1, -t, 0 }, { 1, -t, 0 },
                        { 0, -1, t }, { 0, 1, t }, { 0, -1, -t }, { 0, 1, -t },
                        { t, 0, -1 }, { t, 0, 1 }, { -t, 0, -1 }, { -t, 0, 1 } };
    size_t count = 20;
    for (int l = 0; l < level; l++)
        count *= 4;
    /* unit-sphere triangles, subdivided in place level by level */
    double *tri = malloc(count * 9 * sizeof *tri), *tmp = malloc(count * 9 * sizeof *tmp);
    for (int f = 0; f < 20; f++)
        for (int k = 0; k < 3; k++)
            for (int a = 0; a < 3; a++) {
                double *p = v[faces[f][k]];
                tri[f * 9 + k * 3 + a] = p[a] / sqrt(p[0] * p[0] + p[1] * p[1] + p[2] * p[2]);
            }
    size_t have = 20;
    for (int l = 0; l < level; l++) {
        for (size_t f = 0; f < have; f++) {
            double *A = tri + f * 9, *B = A + 3, *C = A + 6, m[3][3];
            for (int e = 0; e < 3; e++) {
                double *p = e == 0 ? A : e == 1 ? B : C, *q = e == 0 ? B : e == 1 ? C : A, s = 0;
                for (int a = 0; a < 3; a++) {
                    m[e][a] = (p[a] + q[a]) / 2;
                    s += m[e][a] * m[e][a];
                }
                for (int a = 0; a < 3; a++)
                    m[e][a] /= sqrt(s);
            }
            double *out = tmp + f * 36;
            const double *sub[4][3] = { { A, m[0], m[2] }, { m[0], B, m[1] },
                                        { m[2], m[1], C }, { m[0], m[1], m[2] } };
            for (int s4 = 0; s4 < 4; s4++)
                for (int k = 0; k < 3; k++)
                    memcpy(out + s4 * 9 + k * 3, sub[s4][k], 3 * sizeof(double));
        }
        have *= 4;
        double *sw = tri;
        tri = tmp;
        tmp = sw;
    }
    float *res = malloc(count * 9 * sizeof *res);
    for (size_t i = 0; i < count * 9; i++)
        res[i] = (float)(c[i % 3] + r * tri[i]);
    free(tri);
    free(tmp);
    *n = count;
    return res;
}

static inline void tm_write_stl_binary(const char *path, const float *tri, size_t n)
{
    FILE *f = fopen(path, "wb");
    assert_non_null(f);
    char header[80] = "binary STL written by the voxwarp tests";
    uint32_t count = (uint32_t)n;
    fwrite(header, 1, 80, f);
    fwrite(&count, 4, 1, f); /* little-endian hosts only, as the tests run */
    for (size_t t = 0; t < n; t++) {
        float normal[3] = { 0, 0, 0 };
        uint16_t attr = 0;
        fwrite(normal, 4, 3, f);
        fwrite(tri + 9 * t, 4, 9, f);
        fwrite(&attr, 2, 1, f);
    }
    assert_int_equal(fclose(f), 0);
}

static inline void tm_write_stl_ascii(const char *path, const float *tri, size_t n)
{
    FILE *f = fopen(path, "w");
    assert_non_null(f);
    fprintf(f, "solid sphere\n");
    for (size_t t = 0; t < n; t++) {
        fprintf(f, "  facet normal 0 0 0\n    outer loop\n");
        for (int k = 0; k < 3; k++)
            fprintf(f, "      vertex %.9g %.9g %.9g\n", tri[9 * t + 3 * k],
                    tri[9 * t + 3 * k + 1], tri[9 * t + 3 * k + 2]);
        fprintf(f, "    endloop\n  endfacet\n");
    }
    fprintf(f, "endsolid sphere\n");
    assert_int_equal(fclose(f), 0);
}

/* A 128 x 128 image of cv at (azimuth, elevation) by renderer `kind`. */
static inline vw_image *tm_render(vw_ctx *ctx, const vw_classified *cv, double az, double el,
                                  vw_renderer_kind kind)
{
    vw_renderer_opts ro;
    vw_renderer_opts_init(&ro);
    vw_renderer *r = NULL;
    if (vw_renderer_new(ctx, &r, kind, &ro, cv) != VW_OK)
        fail_msg("renderer: %s", vw_ctx_error(ctx));
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = 128;
    v.azimuth = az;
    v.elevation = el;
    vw_image *img = NULL;
    assert_int_equal(vw_image_new(ctx, &img, v.width, v.height, cv->channels, 8), VW_OK);
    if (vw_renderer_render(r, img, &v) != VW_OK)
        fail_msg("render: %s", vw_ctx_error(ctx));
    vw_renderer_free(r);
    return img;
}

#endif
