/* camera.c - the orthographic view and the one object-to-image matrix that
 * both renderers use, and the perspective camera derived from it. */
#include "camera.h"

#include <math.h>
#include <string.h>

void vw_view_init(vw_view *view)
{
    memset(view, 0, sizeof *view);
    view->up_axis = 2;
    view->up_sign = 1;
    view->zoom = 1.0;
    view->width = view->height = 256;
}

static void matmul3(double out[3][3], const double a[3][3], const double b[3][3])
{
    double t[3][3];
    for (int r = 0; r < 3; r++)
        for (int c = 0; c < 3; c++)
            t[r][c] = a[r][0] * b[0][c] + a[r][1] * b[1][c] + a[r][2] * b[2][c];
    memcpy(out, t, sizeof t);
}

/* Radius of the bounding sphere of the voxel centers, never zero. */
static double bounding_radius(const size_t dim[3], const double spacing[3])
{
    double r2 = 0, smin = vw__spacing_min(spacing);
    for (int a = 0; a < 3; a++) {
        double e = (double)(dim[a] - 1) * spacing[a];
        r2 += e * e;
    }
    double r = 0.5 * sqrt(r2);
    return r > 0.5 * smin ? r : 0.5 * smin;
}

double vw_view_scale(const vw_view *view, const size_t dim[3], const double spacing[3])
{
    int side = view->width < view->height ? view->width : view->height;
    return view->zoom * side / (2.0 * bounding_radius(dim, spacing));
}

int vw_view_matrix(vw_ctx *ctx, double M[3][4], const vw_view *view, const size_t dim[3],
                   const double spacing[3])
{
    if (view->width < 1 || view->height < 1)
        return vw__err(ctx, VW_ERR_ARG, "image size %dx%d: must be at least 1x1", view->width,
                       view->height);
    if (!(view->zoom >= VW_ZOOM_MIN && view->zoom <= VW_ZOOM_MAX))
        return vw__err(ctx, VW_ERR_ARG, "zoom %g: must be in %g .. %g", view->zoom, VW_ZOOM_MIN,
                       VW_ZOOM_MAX);
    if (view->up_axis < 0 || view->up_axis > 2 || (view->up_sign != 1 && view->up_sign != -1))
        return vw__err(ctx, VW_ERR_ARG, "up axis: must be one of +x -x +y -y +z -z");
    if (!isfinite(view->azimuth) || !isfinite(view->elevation) || !isfinite(view->roll) ||
        !isfinite(view->pan[0]) || !isfinite(view->pan[1]))
        return vw__err(ctx, VW_ERR_ARG, "view angles and pan must be finite numbers");
    if (!isfinite(view->turn) || !isfinite(view->turn_axis[0]) ||
        !isfinite(view->turn_axis[1]) || !isfinite(view->turn_axis[2]))
        return vw__err(ctx, VW_ERR_ARG, "view turn: its angle and axis must be finite numbers");
    if (!(view->fov >= 0 && view->fov < 180))
        return vw__err(ctx, VW_ERR_ARG, "field of view %g degrees: must be 0 (orthographic) "
                       "or in (0, 180)", view->fov);
    for (int a = 0; a < 2; a++)
        if (fabs(view->pan[a]) > VW_PAN_MAX)
            return vw__err(ctx, VW_ERR_ARG, "pan %g pixels: must be within +-%g", view->pan[a],
                           VW_PAN_MAX);
    for (int a = 0; a < 3; a++)
        if (dim[a] < 1)
            return vw__err(ctx, VW_ERR_ARG, "volume axis %d: size 0", a);
    if (vw__spacing_check(ctx, VW_ERR_ARG, spacing) != VW_OK)
        return vw__err_prefix(ctx, "the volume");

    /* Base orientation: eye x = the axis after `up`, eye y = +-up, eye z =
     * their cross product (right-handed, so the determinant stays +1). */
    int u = view->up_axis, r = (u + 1) % 3, f = (u + 2) % 3;
    double s = view->up_sign;
    double B[3][3] = { { 0 } };
    B[0][r] = 1;
    B[1][u] = s;
    /* e_r x e_u = e_f for cyclic (r, u, f)?  r = u+1, f = u+2: e_{u+1} x e_u
     * = -e_{u+2}. */
    B[2][f] = -s;

    const double d2r = M_PI / 180.0;
    double az = -view->azimuth * d2r, el = view->elevation * d2r, ro = view->roll * d2r;
    double Ry[3][3] = { { cos(az), 0, sin(az) }, { 0, 1, 0 }, { -sin(az), 0, cos(az) } };
    double Rx[3][3] = { { 1, 0, 0 }, { 0, cos(el), -sin(el) }, { 0, sin(el), cos(el) } };
    double Rz[3][3] = { { cos(ro), -sin(ro), 0 }, { sin(ro), cos(ro), 0 }, { 0, 0, 1 } };
    double R[3][3];
    matmul3(R, Ry, B);
    matmul3(R, Rx, R);
    matmul3(R, Rz, R);
    double tn = sqrt(view->turn_axis[0] * view->turn_axis[0] +
                     view->turn_axis[1] * view->turn_axis[1] +
                     view->turn_axis[2] * view->turn_axis[2]);
    if (tn > 0) {
        /* Rodrigues' formula about the unit axis, in eye coordinates: the
         * turn happens after the angles, in the camera frame */
        double k[3] = { view->turn_axis[0] / tn, view->turn_axis[1] / tn,
                        view->turn_axis[2] / tn };
        double th = view->turn * d2r, c = cos(th), sn = sin(th), T[3][3];
        for (int a = 0; a < 3; a++)
            for (int b = 0; b < 3; b++)
                T[a][b] = (1 - c) * k[a] * k[b] + (a == b ? c : 0);
        T[0][1] -= sn * k[2], T[1][0] += sn * k[2];
        T[0][2] += sn * k[1], T[2][0] -= sn * k[1];
        T[1][2] -= sn * k[0], T[2][1] += sn * k[0];
        matmul3(R, T, R);
    }

    double sc = vw_view_scale(view, dim, spacing);
    const double flip[3] = { sc, -sc, sc }; /* image y runs down */
    const double origin[3] = { 0.5 * view->width + view->pan[0],
                               0.5 * view->height - view->pan[1], 0.0 };
    for (int row = 0; row < 3; row++) {
        double t = origin[row];
        for (int c = 0; c < 3; c++) {
            M[row][c] = flip[row] * R[row][c] * spacing[c];
            t -= M[row][c] * 0.5 * (double)(dim[c] - 1);
        }
        M[row][3] = t;
    }
    return VW_OK;
}


int vw_view_perspective(vw_ctx *ctx, double P[3][4], double eye[3], const vw_view *view,
                        const size_t dim[3], const double spacing[3])
{
    double M[3][4];
    int st = vw_view_matrix(ctx, M, view, dim, spacing);
    if (st != VW_OK)
        return st;
    if (!(view->fov > 0))
        return vw__err(ctx, VW_ERR_ARG, "perspective: field of view %g degrees: must be in "
                       "(0, 180)", view->fov);
    /* M = [sc F R S | t]: row r of M applied to p is sc times the eye
     * frame coordinate e_r of p (y flipped) plus the image position o_r of
     * the volume center (o_z = 0).  The eye sits at e = (0, 0, D); a point
     * is w = D - e_z in front of it and lands at o + f (e_x, -e_y) / w. */
    double sc = vw_view_scale(view, dim, spacing);
    int side = view->width < view->height ? view->width : view->height;
    double f = 0.5 * view->height / tan(0.5 * view->fov * M_PI / 180.0);
    double R = bounding_radius(dim, spacing);
    /* the outline of a sphere of radius R seen from D has radius
     * f R / sqrt(D^2 - R^2) pixels: zoom side / 2 at this D */
    double D = R * hypot(1.0, 2.0 * f / (view->zoom * side));
    double o[2];
    for (int r = 0; r < 2; r++) {
        o[r] = M[r][3];
        for (int c = 0; c < 3; c++)
            o[r] += M[r][c] * 0.5 * (double)(dim[c] - 1);
    }
    for (int c = 0; c < 4; c++) {
        P[2][c] = -M[2][c] / sc;
        for (int r = 0; r < 2; r++)
            P[r][c] = o[r] * P[2][c] + f / sc * M[r][c];
    }
    P[2][3] += D;
    for (int r = 0; r < 2; r++)
        P[r][3] = o[r] * P[2][3] + f / sc * (M[r][3] - o[r]);
    /* the eye: M p = (o_x, o_y, sc D); M's linear part is sc F R S with F
     * a diagonal of +-1, so its inverse is its transpose over (sc S)^2 */
    double v[3] = { o[0] - M[0][3], o[1] - M[1][3], sc * D - M[2][3] };
    for (int c = 0; c < 3; c++) {
        double q = sc * spacing[c];
        eye[c] = (M[0][c] * v[0] + M[1][c] * v[1] + M[2][c] * v[2]) / (q * q);
    }
    return VW_OK;
}

double vw__invert3x3(double out[3][3], const double A[3][3])
{
    double det = 0;
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++) {
            int r1 = (k + 1) % 3, r2 = (k + 2) % 3, c1 = (r + 1) % 3, c2 = (r + 2) % 3;
            out[r][k] = A[r1][c1] * A[r2][c2] - A[r1][c2] * A[r2][c1];
        }
    for (int k = 0; k < 3; k++)
        det += A[0][k] * out[k][0];
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++)
            out[r][k] /= det;
    return det;
}

int vw__persp_init(vw_ctx *ctx, vw__persp *c, const vw_view *view, const size_t dim[3],
                   const double spacing[3])
{
    int st = vw_view_perspective(ctx, c->P, c->eye, view, dim, spacing);
    if (st != VW_OK)
        return st;
    /* P (eye + d) = P3 d (the eye maps to 0): the direction through image
     * point (x, y) is P3^-1 (x, y, 1) */
    double P3[3][3];
    for (int r = 0; r < 3; r++)
        for (int k = 0; k < 3; k++)
            P3[r][k] = c->P[r][k];
    vw__invert3x3(c->inv, P3);
    memcpy(c->sp, spacing, sizeof c->sp);
    return VW_OK;
}

int vw__persp_ray(const vw__persp *c, double x, double y, const double lim[3], double eps,
                  double L, double dir[3], double *mlo, double *mhi)
{
    double len = 0;
    for (int a = 0; a < 3; a++) {
        dir[a] = c->inv[a][0] * x + c->inv[a][1] * y + c->inv[a][2];
        len += dir[a] * c->sp[a] * dir[a] * c->sp[a];
    }
    len = sqrt(len);
    if (!(len > 0))
        return 0;
    double tlo = 0, thi = INFINITY;
    for (int a = 0; a < 3; a++) {
        dir[a] /= len;
        double lo = -eps - c->eye[a], hi = lim[a] + eps - c->eye[a];
        if (fabs(dir[a]) < 1e-300) {
            if (lo > 0 || hi < 0)
                return 0;
            continue;
        }
        double t1 = lo / dir[a], t2 = hi / dir[a];
        tlo = fmax(tlo, fmin(t1, t2));
        thi = fmin(thi, fmax(t1, t2));
    }
    *mlo = ceil(tlo / L);
    *mhi = floor(thi / L);
    return *mlo <= *mhi;
}
