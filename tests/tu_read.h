/* tu_read.h - helpers shared by the reader tests (test_read_*.c). */
#ifndef VW_TU_READ_H
#define VW_TU_READ_H

#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <zlib.h>

static const vw_type tr_types[] = { VW_U8, VW_I8, VW_U16, VW_I16, VW_U32, VW_I32, VW_F32, VW_F64 };
#define TR_NTYPES (sizeof tr_types / sizeof tr_types[0])

static inline int tr_host_big(void)
{
    const uint16_t one = 1;
    return *(const unsigned char *)&one == 0;
}

/* A volume whose voxels all differ (every byte varies, floats are exact
 * non-trivial values), spacing 0.5, 1/3, 2.5: a swapped or shifted byte
 * or a lost spacing shows. */
static inline vw_volume *tr_pattern(vw_ctx *ctx, vw_type t, size_t x, size_t y, size_t z)
{
    vw_volume *v;
    size_t dim[3] = { x, y, z };
    assert_int_equal(vw_volume_new(ctx, &v, dim, t), VW_OK);
    size_t n = vw_volume_count(v), es = vw_type_size(t);
    unsigned char *p = v->data;
    for (size_t i = 0; i < n * es; i++)
        p[i] = (unsigned char)(i * 151 + 17);
    for (size_t i = 0; i < n; i++) {
        if (t == VW_F32)
            ((float *)v->data)[i] = (float)i * 0.375f - 3.0f;
        if (t == VW_F64)
            ((double *)v->data)[i] = (double)i / 7.0 - 1e10;
    }
    v->spacing[0] = 0.5;
    v->spacing[1] = 1.0 / 3.0;
    v->spacing[2] = 2.5;
    return v;
}

static inline void tr_same_voxels(const vw_volume *a, const vw_volume *b)
{
    assert_int_equal(a->type, b->type);
    for (int k = 0; k < 3; k++)
        assert_int_equal(a->dim[k], b->dim[k]);
    assert_memory_equal(a->data, b->data, vw_volume_count(a) * vw_type_size(a->type));
}

/* The volume's bytes in the given byte order (malloc'd). */
static inline unsigned char *tr_bytes(const vw_volume *v, int big, size_t *n)
{
    size_t es = vw_type_size(v->type), c = vw_volume_count(v);
    unsigned char *b = malloc(c * es);
    memcpy(b, v->data, c * es);
    if (big != tr_host_big())
        for (size_t e = 0; e < c; e++)
            for (size_t i = 0; i < es / 2; i++) {
                unsigned char t = b[e * es + i];
                b[e * es + i] = b[e * es + es - 1 - i];
                b[e * es + es - 1 - i] = t;
            }
    *n = c * es;
    return b;
}

/* Compresses in[0..n) as gzip (gzip = 1) or zlib (0); malloc'd result. */
static inline unsigned char *tr_deflate(const void *in, size_t n, int gzip, size_t *outn)
{
    z_stream zs;
    memset(&zs, 0, sizeof zs);
    assert_int_equal(deflateInit2(&zs, 6, Z_DEFLATED, gzip ? 31 : 15, 8, Z_DEFAULT_STRATEGY),
                     Z_OK);
    size_t cap = deflateBound(&zs, (uLong)n) + 64;
    unsigned char *out = malloc(cap);
    zs.next_in = (Bytef *)in;
    zs.avail_in = (uInt)n;
    zs.next_out = out;
    zs.avail_out = (uInt)cap;
    assert_int_equal(deflate(&zs, Z_FINISH), Z_STREAM_END);
    *outn = cap - zs.avail_out;
    deflateEnd(&zs);
    return out;
}

/* Writes a text header followed by n bytes of data. */
static inline void tr_write2(const char *path, const char *hdr, const void *data, size_t n)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(hdr, 1, strlen(hdr), fp), strlen(hdr));
    if (n)
        assert_int_equal(fwrite(data, 1, n, fp), n);
    assert_int_equal(fclose(fp), 0);
}

/* Reading `path` fails with `status` and a message naming the file and
 * containing `what`; nothing is returned and nothing leaks. */
static inline void tr_fails(const char *path, const vw_read_opts *o, int status, const char *what)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_ctx_set_warning_handler(ctx, NULL, NULL);
    vw_volume *v = (vw_volume *)1;
    int st = vw_volume_read(ctx, &v, path, o);
    if (st != status || !strstr(vw_ctx_error(ctx), what))
        print_error("%s: status %d (want %d), message '%s' (want '%s')\n", path, st, status,
                    vw_ctx_error(ctx), what);
    assert_int_equal(st, status);
    assert_null(v);
    const char *base = strrchr(path, '/');
    assert_non_null(strstr(vw_ctx_error(ctx), base ? base + 1 : path));
    assert_non_null(strstr(vw_ctx_error(ctx), what));
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* Reads `path` (must succeed) with warnings silenced. */
static inline vw_volume *tr_read(vw_ctx *ctx, const char *path, const vw_read_opts *o)
{
    vw_volume *v = NULL;
    int st = vw_volume_read(ctx, &v, path, o);
    if (st)
        print_error("%s: %s\n", path, vw_ctx_error(ctx));
    assert_int_equal(st, VW_OK);
    assert_non_null(v);
    return v;
}

/* A header (printf format `fmt` with one %s: the data file's name, and
 * an extension) naming data files inside and outside its folder: inside
 * ones are read, absolute paths and ".." above the folder refused unless
 * allow_outside. */
static inline void tr_data_file_confined(const char *fmt, const char *ext)
{
    char dir[600], hdr[700], text[2048], name[700];
    snprintf(dir, sizeof dir, "%s", tu_mkdir(ext));
    snprintf(name, sizeof name, "%s/sub", dir);
    assert_int_equal(mkdir(name, 0700), 0);
    snprintf(name, sizeof name, "%s/sub/deeper", dir);
    assert_int_equal(mkdir(name, 0700), 0);
    const unsigned char d[8] = { 1, 2, 3, 4, 5, 6, 7, 8 };
    snprintf(name, sizeof name, "%s/out.raw", dir);
    tu_write(name, d, sizeof d);
    snprintf(name, sizeof name, "%s/sub/in.raw", dir);
    tu_write(name, d, sizeof d);
    char abs_in[700];
    assert_non_null(realpath(name, abs_in));
    struct { const char *file; int inside; } cases[] = {
        { "in.raw", 1 }, { "./in.raw", 1 }, { "deeper/../in.raw", 1 }, { "../out.raw", 0 },
        { "deeper/../../out.raw", 0 }, { "../sub/in.raw", 0 }, { abs_in, 0 },
    };
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_read_opts o;
    for (size_t k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        snprintf(hdr, sizeof hdr, "%s/sub/h%zu.%s", dir, k, ext);
        snprintf(text, sizeof text, fmt, cases[k].file);
        tr_write2(hdr, text, NULL, 0);
        vw_read_opts_init(&o);
        if (cases[k].inside) {
            vw_volume *v = tr_read(ctx, hdr, &o);
            assert_memory_equal(v->data, d, sizeof d);
            vw_volume_free(v);
        } else {
            tr_fails(hdr, &o, VW_ERR_UNSUPPORTED, "outside the header's folder");
            o.allow_outside = 1;
            vw_volume *v = tr_read(ctx, hdr, &o);
            assert_memory_equal(v->data, d, sizeof d);
            vw_volume_free(v);
        }
    }
    vw_ctx_free(ctx);
}

/* Collects warnings for tests that expect one. */
typedef struct tr_warnings { int count; char last[512]; } tr_warnings;
static inline void tr_warn(const char *msg, void *user)
{
    tr_warnings *w = user;
    w->count++;
    snprintf(w->last, sizeof w->last, "%s", msg);
}

static inline int tr_close(double a, double b, double tol)
{
    return a == b || (a - b < tol && b - a < tol);
}

#endif
