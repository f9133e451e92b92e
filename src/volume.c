/* volume.c - the scalar volume model. */
#include "vw_internal.h"

#include <stdint.h>
#include <string.h>
#include <strings.h>

static const struct { vw_type type; size_t size; const char *name; } types[] = {
    { VW_U8, 1, "u8" },   { VW_I8, 1, "i8" },   { VW_U16, 2, "u16" },
    { VW_I16, 2, "i16" }, { VW_U32, 4, "u32" }, { VW_I32, 4, "i32" },
    { VW_F32, 4, "f32" }, { VW_F64, 8, "f64" },
};

size_t vw_type_size(vw_type type)
{
    for (size_t n = 0; n < sizeof types / sizeof types[0]; n++)
        if (types[n].type == type)
            return types[n].size;
    return 0;
}

const char *vw_type_name(vw_type type)
{
    for (size_t n = 0; n < sizeof types / sizeof types[0]; n++)
        if (types[n].type == type)
            return types[n].name;
    return "unknown";
}

int vw_type_parse(const char *name, vw_type *out)
{
    static const struct { const char *alias; vw_type type; } aliases[] = {
        { "u8", VW_U8 }, { "uint8", VW_U8 }, { "uchar", VW_U8 }, { "uint8_t", VW_U8 },
        { "i8", VW_I8 }, { "int8", VW_I8 }, { "char", VW_I8 }, { "int8_t", VW_I8 },
        { "u16", VW_U16 }, { "uint16", VW_U16 }, { "ushort", VW_U16 }, { "uint16_t", VW_U16 },
        { "i16", VW_I16 }, { "int16", VW_I16 }, { "short", VW_I16 }, { "int16_t", VW_I16 },
        { "u32", VW_U32 }, { "uint32", VW_U32 }, { "uint", VW_U32 }, { "uint32_t", VW_U32 },
        { "i32", VW_I32 }, { "int32", VW_I32 }, { "int", VW_I32 }, { "int32_t", VW_I32 },
        { "f32", VW_F32 }, { "float32", VW_F32 }, { "float", VW_F32 },
        { "f64", VW_F64 }, { "float64", VW_F64 }, { "double", VW_F64 },
    };
    for (size_t n = 0; n < sizeof aliases / sizeof aliases[0]; n++)
        if (strcasecmp(name, aliases[n].alias) == 0) {
            *out = aliases[n].type;
            return VW_OK;
        }
    return VW_ERR_ARG;
}

/* The checks vw_volume_new and vw_volume_wrap share: a known type, each
 * dimension >= 1, and a byte count that fits in size_t (into *bytes). */
static int check_shape(vw_ctx *ctx, const size_t dim[3], vw_type type, size_t *bytes)
{
    size_t esize = vw_type_size(type), count;
    if (!esize)
        return vw__err(ctx, VW_ERR_ARG, "unknown voxel type %d", (int)type);
    if (dim[0] < 1 || dim[1] < 1 || dim[2] < 1)
        return vw__err(ctx, VW_ERR_ARG, "volume dimensions %zux%zux%zu: each must be >= 1",
                       dim[0], dim[1], dim[2]);
    if (!vw__mul3(dim[0], dim[1], dim[2], &count) || !vw__mul(count, esize, bytes))
        return vw__err(ctx, VW_ERR_LIMIT, "volume dimensions %zux%zux%zu of %s overflow the "
                       "address space", dim[0], dim[1], dim[2], vw_type_name(type));
    return VW_OK;
}

/* The volume object around `data`, which it owns or borrows. */
static vw_volume *make_volume(vw_ctx *ctx, const size_t dim[3], vw_type type)
{
    vw_volume *v = vw__calloc(ctx, 1, sizeof *v);
    if (!v)
        return NULL;
    v->ctx = ctx;
    memcpy(v->dim, dim, sizeof v->dim);
    v->spacing[0] = v->spacing[1] = v->spacing[2] = 1.0;
    v->type = type;
    return v;
}

int vw_volume_new(vw_ctx *ctx, vw_volume **out, const size_t dim[3], vw_type type)
{
    size_t bytes;
    *out = NULL;
    int st = check_shape(ctx, dim, type, &bytes);
    if (st)
        return st;
    vw_volume *v = make_volume(ctx, dim, type);
    if (!v)
        return ctx->status;
    v->data = vw__calloc(ctx, bytes / vw_type_size(type), vw_type_size(type));
    if (!v->data) {
        vw__free(ctx, v);
        return vw__err_prefix(ctx, "allocating a %zux%zux%zu %s volume", dim[0], dim[1],
                              dim[2], vw_type_name(type));
    }
    v->owned = 1;
    *out = v;
    return VW_OK;
}

int vw_volume_wrap(vw_ctx *ctx, vw_volume **out, const size_t dim[3], vw_type type,
                   void *data, size_t size)
{
    size_t bytes;
    *out = NULL;
    int st = check_shape(ctx, dim, type, &bytes);
    if (st)
        return st;
    if (!data)
        return vw__err(ctx, VW_ERR_ARG, "wrapping a volume: no buffer");
    /* the readers of a volume load whole samples: a misaligned buffer
     * would make every access undefined behaviour, not merely slow */
    if ((uintptr_t)data % vw_type_size(type))
        return vw__err(ctx, VW_ERR_ARG, "wrapping a volume: buffer not aligned for %s samples",
                       vw_type_name(type));
    if (size < bytes)
        return vw__err(ctx, VW_ERR_ARG, "wrapping a %zux%zux%zu %s volume: buffer of %zu bytes, "
                       "%zu needed", dim[0], dim[1], dim[2], vw_type_name(type), size, bytes);
    vw_volume *v = make_volume(ctx, dim, type);
    if (!v)
        return ctx->status;
    v->data = data;
    *out = v;
    return VW_OK;
}

void vw_volume_free(vw_volume *vol)
{
    if (!vol)
        return;
    if (vol->owned)
        vw__free(vol->ctx, vol->data);
    vw__free(vol->ctx, vol);
}

size_t vw_volume_count(const vw_volume *vol)
{
    return vol->dim[0] * vol->dim[1] * vol->dim[2];
}

double vw__sample_get(const void *d, vw_type type, size_t n)
{
    switch (type) {
    case VW_U8: return ((const uint8_t *)d)[n];
    case VW_I8: return ((const int8_t *)d)[n];
    case VW_U16: return ((const uint16_t *)d)[n];
    case VW_I16: return ((const int16_t *)d)[n];
    case VW_U32: return ((const uint32_t *)d)[n];
    case VW_I32: return ((const int32_t *)d)[n];
    case VW_F32: return ((const float *)d)[n];
    case VW_F64: return ((const double *)d)[n];
    }
    return 0.0;
}

double vw_volume_get_index(const vw_volume *vol, size_t n)
{
    return vw__sample_get(vol->data, vol->type, n);
}

double vw_volume_get(const vw_volume *vol, size_t i, size_t j, size_t k)
{
    return vw_volume_get_index(vol, (k * vol->dim[1] + j) * vol->dim[0] + i);
}
