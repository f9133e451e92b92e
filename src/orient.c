/* orient.c - the patient frame: the one place where a volume whose file
 * says how the patient lies is brought into the frame voxwarp shows every
 * volume in, LPS (see vw_orient in voxwarp.h).
 *
 * The readers only report what their header says (vw__orient_set_dirs,
 * vw__orient_set_letters); vw__orient_finish, called once after every
 * read, warns about an oblique frame and reorders.  Reordering moves whole
 * samples (flips and axis permutations): no value changes, so a volume
 * without orientation, or already LPS, keeps its bytes.
 *
 * The origin (vw_volume.origin) the readers give is the LPS position of
 * the stored voxel 0, exact also for an oblique frame; reordering moves it
 * to the new voxel 0 along the nearest anatomical axes.  For an oblique
 * frame the rotation is dropped about the stored voxel 0: that voxel is
 * where the file says, the others are off by about the angle times their
 * distance to it (the warning names the angle). */
#include "orient.h"

#include <math.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>

static const char pos_letter[3] = { 'L', 'P', 'S' }, neg_letter[3] = { 'R', 'A', 'I' };

/* The LPS axis (0..2) and sign a letter names, or -1. */
static int letter_axis(char c, int *sign)
{
    for (int b = 0; b < 3; b++) {
        if (c == pos_letter[b] || c == pos_letter[b] + 32) {
            *sign = 1;
            return b;
        }
        if (c == neg_letter[b] || c == neg_letter[b] + 32) {
            *sign = -1;
            return b;
        }
    }
    return -1;
}

/* The LPS axis and sign of each index axis; -1 if the letters are not a
 * frame (three letters, one per anatomical axis). */
static int parse_frame(const char *letters, int axis[3], int sign[3])
{
    int seen = 0;
    if (strlen(letters) != 3)
        return -1;
    for (int a = 0; a < 3; a++) {
        axis[a] = letter_axis(letters[a], &sign[a]);
        if (axis[a] < 0 || (seen & (1 << axis[a])))
            return -1;
        seen |= 1 << axis[a];
    }
    return 0;
}

static void set_frame(vw_volume *vol, const int axis[3], const int sign[3], double oblique,
                      const char *source)
{
    vw_orient *o = &vol->orient;
    for (int a = 0; a < 3; a++)
        o->axes[a] = sign[a] > 0 ? pos_letter[axis[a]] : neg_letter[axis[a]];
    o->axes[3] = 0;
    memcpy(o->stored, o->axes, sizeof o->stored);
    o->oblique = oblique;
    snprintf(o->source, sizeof o->source, "%s", source);
}

int vw__orient_set_dirs(vw_volume *vol, const double dir[3][3], const char *source)
{
    int axis[3], sign[3], seen = 0;
    double worst = 0;
    for (int a = 0; a < 3; a++) {
        double len = 0, big = 0;
        axis[a] = 0;
        sign[a] = 1;
        for (int b = 0; b < 3; b++) {
            len += dir[a][b] * dir[a][b];
            if (fabs(dir[a][b]) > big) {
                big = fabs(dir[a][b]);
                axis[a] = b;
                sign[a] = dir[a][b] > 0 ? 1 : -1;
            }
        }
        len = sqrt(len);
        if (!(len > 0) || !isfinite(len) || (seen & (1 << axis[a])))
            return 0; /* no frame: the voxels stay as stored */
        seen |= 1 << axis[a];
        /* the angle to the nearest axis; float headers round an aligned
         * axis by ~1e-7, which is not a rotation */
        double c = big / len, ang = c >= 1 ? 0 : acos(c) * 180.0 / M_PI;
        if (ang > 1e-3 && ang > worst)
            worst = ang;
    }
    set_frame(vol, axis, sign, worst, source);
    return 1;
}

int vw__orient_set_letters(vw_volume *vol, const char *letters, const char *source)
{
    int axis[3], sign[3];
    if (parse_frame(letters, axis, sign))
        return 0;
    set_frame(vol, axis, sign, 0, source);
    return 1;
}

/* dst[n] = src[base + sum n_b step_b] over the new index n (dims nd). */
#define REORDER_COPY(T)                                                                     \
    do {                                                                                    \
        const T *s = src;                                                                   \
        T *d = dst;                                                                         \
        size_t n = 0;                                                                       \
        for (size_t k = 0; k < nd[2]; k++)                                                  \
            for (size_t j = 0; j < nd[1]; j++) {                                            \
                const T *row = s + base + (ptrdiff_t)k * step[2] + (ptrdiff_t)j * step[1];  \
                for (size_t i = 0; i < nd[0]; i++)                                          \
                    d[n++] = row[(ptrdiff_t)i * step[0]];                                   \
            }                                                                               \
    } while (0)

/* Flips only: the map is its own inverse, so swapping each pair once
 * (where the source lies after the destination) reorders in place. */
#define REORDER_SWAP(T)                                                                     \
    do {                                                                                    \
        T *d = dst;                                                                         \
        size_t n = 0;                                                                       \
        for (size_t k = 0; k < nd[2]; k++)                                                  \
            for (size_t j = 0; j < nd[1]; j++) {                                            \
                ptrdiff_t row = base + (ptrdiff_t)k * step[2] + (ptrdiff_t)j * step[1];     \
                for (size_t i = 0; i < nd[0]; i++, n++) {                                   \
                    ptrdiff_t m = row + (ptrdiff_t)i * step[0];                             \
                    if ((size_t)m > n) {                                                    \
                        T t = d[n];                                                         \
                        d[n] = d[m];                                                        \
                        d[m] = t;                                                           \
                    }                                                                       \
                }                                                                           \
            }                                                                               \
    } while (0)

static void reorder(void *dst, const void *src, size_t es, const size_t nd[3], ptrdiff_t base,
                    const ptrdiff_t step[3])
{
    int inplace = dst == src;
    switch (es) {
    case 1:
        if (inplace) REORDER_SWAP(uint8_t); else REORDER_COPY(uint8_t);
        break;
    case 2:
        if (inplace) REORDER_SWAP(uint16_t); else REORDER_COPY(uint16_t);
        break;
    case 4:
        if (inplace) REORDER_SWAP(uint32_t); else REORDER_COPY(uint32_t);
        break;
    default:
        if (inplace) REORDER_SWAP(uint64_t); else REORDER_COPY(uint64_t);
        break;
    }
}

int vw_volume_reorient(vw_volume *vol)
{
    vw_ctx *ctx = vol->ctx;
    vw_orient *o = &vol->orient;
    int axis[3], sign[3];
    if (!o->axes[0] || strcmp(o->axes, "LPS") == 0)
        return VW_OK;
    if (parse_frame(o->axes, axis, sign))
        return vw__err(ctx, VW_ERR_ARG, "reorienting a volume: '%.3s' is not a patient frame "
                       "(one of L/R, P/A, S/I per axis)", o->axes);
    size_t es = vw_type_size(vol->type), nd[3];
    double sp[3], org[3];
    ptrdiff_t stride[3] = { 1, (ptrdiff_t)vol->dim[0],
                            (ptrdiff_t)(vol->dim[0] * vol->dim[1]) };
    ptrdiff_t base = 0, step[3];
    int permuted = 0;
    for (int a = 0; a < 3; a++) {
        int b = axis[a];
        permuted |= b != a;
        nd[b] = vol->dim[a];
        sp[b] = vol->spacing[a];
        step[b] = sign[a] * stride[a];
        /* the new voxel 0 is the old voxel dim - 1 along a flipped axis:
         * dim - 1 voxels the other way along the same anatomical axis */
        org[b] = vol->origin[b];
        if (sign[a] < 0) {
            base += (ptrdiff_t)(vol->dim[a] - 1) * stride[a];
            org[b] -= (double)(vol->dim[a] - 1) * vol->spacing[a];
        }
    }
    void *dst = vol->data;
    if (permuted) {
        dst = vw__malloc(ctx, vw_volume_count(vol) * es);
        if (!dst)
            return vw__err_prefix(ctx, "reordering a %zux%zux%zu %s volume from %s to LPS",
                                  vol->dim[0], vol->dim[1], vol->dim[2],
                                  vw_type_name(vol->type), o->axes);
    } else if (!vol->owned) {
        /* the caller's buffer is only read: flip into a copy */
        dst = vw__malloc(ctx, vw_volume_count(vol) * es);
        if (!dst)
            return vw__err_prefix(ctx, "reordering a volume from %s to LPS", o->axes);
        memcpy(dst, vol->data, vw_volume_count(vol) * es);
    }
    reorder(dst, permuted ? vol->data : dst, es, nd, base, step);
    if (dst != vol->data) {
        if (vol->owned)
            vw__free(ctx, vol->data);
        vol->data = dst;
        vol->owned = 1;
    }
    memcpy(vol->dim, nd, sizeof nd);
    memcpy(vol->spacing, sp, sizeof sp);
    memcpy(vol->origin, org, sizeof org);
    memcpy(o->axes, "LPS", 4);
    return VW_OK;
}

int vw__orient_finish(vw_ctx *ctx, const char *name, vw_volume *vol, const vw_read_opts *opts)
{
    const vw_orient *o = &vol->orient;
    if (!o->axes[0])
        return VW_OK;
    if (o->oblique > 0)
        vw__warn(ctx, "%s: the %s is oblique (an axis %.3g degrees off the anatomical axes); "
                 "the volume is read unrotated, in the nearest anatomical frame (%s), with the "
                 "length of each direction as spacing", name, o->source, o->oblique, o->stored);
    if (opts->file_order)
        return VW_OK;
    int st = vw_volume_reorient(vol);
    return st ? vw__err_prefix(ctx, "reading %s", name) : VW_OK;
}
