/* gradient.c - the paper's central-difference gradient operator (section
 * 3), using the voxel spacing.  Border rule: one-sided differences at the
 * first and last voxel of an axis, so a linear function's gradient is exact
 * everywhere; an axis of one voxel has derivative 0. */
#include "pipeline.h"

/* One axis of a row: the difference between the neighbours at offsets
 * -stride and +stride of each voxel, where `pos` (the voxel's coordinate
 * along that axis) decides whether a neighbour exists. */
static inline float diff1(const float *p, size_t pos, size_t n, size_t stride, float s)
{
    if (n == 1)
        return 0.0f;
    if (pos == 0)
        return (p[stride] - p[0]) * 2.0f * s;
    if (pos == n - 1)
        return (p[0] - p[-(ptrdiff_t)stride]) * 2.0f * s;
    return (p[stride] - p[-(ptrdiff_t)stride]) * s;
}

#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#include <emmintrin.h>
#endif

/* out[i] = (b[i] - a[i]) * c for i < n: the differences along y, z and
 * (with a, b = row -+ 1) the interior of x.  SSE2 gives the same floats
 * (one subtraction, one multiplication, each correctly rounded). */
static void diff_rows(const float *a, const float *b, float c, size_t n, float *out)
{
    size_t i = 0;
#if defined(__SSE2__) && !defined(VW_NO_SIMD)
    const __m128 cc = _mm_set1_ps(c);
    for (; i + 4 <= n; i += 4)
        _mm_storeu_ps(out + i, _mm_mul_ps(_mm_sub_ps(_mm_loadu_ps(b + i), _mm_loadu_ps(a + i)), cc));
#endif
    for (; i < n; i++)
        out[i] = (b[i] - a[i]) * c;
}

void vw__gradient_row(const float *zm, const float *z0, const float *zp, float cz, size_t nx,
                      size_t ny, size_t j, const float s[3], float *gx, float *gy, float *gz)
{
    const float *row = z0 + j * nx;
    /* y and z: whole rows at once, in memory order.  An axis of one voxel:
     * both neighbours are the voxel itself, so the difference is exactly 0. */
    const float *a = j == 0 ? row : row - nx, *b = j == ny - 1 ? row : row + nx;
    diff_rows(a, b, (j == 0 || j == ny - 1) ? 2.0f * s[1] : s[1], nx, gy);
    diff_rows(zm + j * nx, zp + j * nx, cz, nx, gz);
    if (nx == 1) {
        gx[0] = 0.0f;
        return;
    }
    gx[0] = (row[1] - row[0]) * 2.0f * s[0];
    diff_rows(row, row + 2, s[0], nx - 2, gx + 1);
    gx[nx - 1] = (row[nx - 1] - row[nx - 2]) * 2.0f * s[0];
}

void vw_gradient_at(const vw_volume *f, size_t i, size_t j, size_t k, double g[3])
{
    const float *d = f->data;
    size_t pos[3] = { i, j, k };
    size_t stride[3] = { 1, f->dim[0], f->dim[0] * f->dim[1] };
    const float *p = d + (k * f->dim[1] + j) * f->dim[0] + i;
    for (int a = 0; a < 3; a++)
        g[a] = diff1(p, pos[a], f->dim[a], stride[a], (float)(0.5 / f->spacing[a]));
}
