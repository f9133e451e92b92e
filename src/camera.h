/* camera.h - the perspective rays the two ray casters (raycast.c and
 * project_ray.c) trace, from the camera of vw_view_perspective, so that
 * both sample a perspective view the same way. */
#ifndef VW_CAMERA_H
#define VW_CAMERA_H

#include "render_common.h"

typedef struct vw__persp {
    double P[3][4];    /* vw_view_perspective's matrix */
    double eye[3];     /* the eye, voxel index space */
    double inv[3][3];  /* image (x, y, 1) -> index-space ray direction */
    double sp[3];      /* voxel spacing: physical length of a direction */
} vw__persp;

/* out = A^-1 by cofactors; returns det A (out is not finite if it is 0). */
double vw__invert3x3(double out[3][3], const double A[3][3]);

/* The camera of `view` (fov > 0) over a volume of dim and spacing. */
int vw__persp_init(vw_ctx *ctx, vw__persp *c, const vw_view *view, const size_t dim[3],
                   const double spacing[3]);

/* The ray through image point (x, y): p(m) = eye + (m L) dir, dir of unit
 * physical length, so that samples m (integers) lie L apart along the ray
 * on spheres about the eye, the same spheres for every ray.  [*mlo, *mhi]
 * are the samples inside the box [-eps, lim + eps] per axis and in front
 * of the eye, front to back by increasing m; returns 0 if there are
 * none. */
int vw__persp_ray(const vw__persp *c, double x, double y, const double lim[3], double eps,
                  double L, double dir[3], double *mlo, double *mhi);

#endif
