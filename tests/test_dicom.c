/* test_dicom.c - DICOM series written byte by byte by the test (PS3.10
 * preamble + file meta group, then the data set in explicit or implicit
 * VR little endian), with shuffled file names and instance numbers, so
 * that only Image Position (Patient) gives the right order. */
#include "testutil.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "read_internal.h"

typedef struct buf {
    unsigned char *p;
    size_t n, cap;
    int explicit_vr;
} buf;

static void put(buf *b, const void *d, size_t n)
{
    if (b->n + n > b->cap) {
        b->cap = (b->n + n) * 2 + 256;
        b->p = realloc(b->p, b->cap);
        assert_non_null(b->p);
    }
    memcpy(b->p + b->n, d, n);
    b->n += n;
}

static void u16(buf *b, unsigned v)
{
    unsigned char c[2] = { v & 0xFF, (v >> 8) & 0xFF };
    put(b, c, 2);
}

static void u32(buf *b, uint32_t v)
{
    u16(b, v & 0xFFFF);
    u16(b, v >> 16);
}

/* One element; values of odd length are padded as the standard says. */
static void el(buf *b, unsigned g, unsigned e, const char *vr, const void *val, size_t len)
{
    size_t pad = len & 1;
    u16(b, g);
    u16(b, e);
    if (b->explicit_vr || g == 2) {
        put(b, vr, 2);
        if (!strcmp(vr, "OB") || !strcmp(vr, "OW") || !strcmp(vr, "SQ") || !strcmp(vr, "UN")) {
            u16(b, 0);
            u32(b, (uint32_t)(len + pad));
        } else {
            u16(b, (unsigned)(len + pad));
        }
    } else {
        u32(b, (uint32_t)(len + pad));
    }
    put(b, val, len);
    if (pad)
        put(b, strcmp(vr, "UI") ? " " : "", 1);
}

static void str(buf *b, unsigned g, unsigned e, const char *vr, const char *s)
{
    el(b, g, e, vr, s, strlen(s));
}

static void us(buf *b, unsigned g, unsigned e, unsigned v)
{
    unsigned char c[2] = { v & 0xFF, (v >> 8) & 0xFF };
    el(b, g, e, "US", c, 2);
}

typedef struct slice_spec {
    const char *uid;
    double pos[3];
    double orient[6];
    int instance;
    int rows, cols, bits_stored, is_signed;
    double slope, intercept;
    const char *syntax;
    int k;               /* true slice index, for the pixel values */
    int truncate;        /* drop this many bytes of pixel data */
    int with_sequence;   /* an undefined-length sequence before the pixels */
} slice_spec;

/* The stored value of pixel (x, y) of slice k. */
static int stored(int x, int y, int k, int is_signed)
{
    int v = x * 17 + y * 5 + k * 100;
    return is_signed ? v - 300 : v;
}

static void write_dicom(const char *path, const slice_spec *s)
{
    const char *syntax = s->syntax ? s->syntax : "1.2.840.10008.1.2.1";
    buf meta = { 0 }, ds = { 0 };
    meta.explicit_vr = 1;
    ds.explicit_vr = strcmp(syntax, "1.2.840.10008.1.2") != 0;
    unsigned char ver[2] = { 0, 1 };
    el(&meta, 2, 1, "OB", ver, 2);
    str(&meta, 2, 2, "UI", "1.2.840.10008.5.1.4.1.1.2");
    str(&meta, 2, 3, "UI", "1.2.3.4.5.6");
    str(&meta, 2, 0x10, "UI", syntax);
    char t[128];
    str(&ds, 8, 0x60, "CS", "CT");
    if (s->with_sequence) {
        /* (0008,1140) Referenced Image Sequence, undefined length, one
         * item of undefined length holding one element */
        u16(&ds, 8);
        u16(&ds, 0x1140);
        if (ds.explicit_vr) {
            put(&ds, "SQ", 2);
            u16(&ds, 0);
        }
        u32(&ds, 0xFFFFFFFFu);
        u16(&ds, 0xFFFE);
        u16(&ds, 0xE000);
        u32(&ds, 0xFFFFFFFFu);
        str(&ds, 8, 0x1155, "UI", "1.2.9");
        u16(&ds, 0xFFFE);
        u16(&ds, 0xE00D);
        u32(&ds, 0);
        u16(&ds, 0xFFFE);
        u16(&ds, 0xE0DD);
        u32(&ds, 0);
    }
    str(&ds, 8, 0x103E, "LO", "test series");
    str(&ds, 0x20, 0x0E, "UI", s->uid);
    snprintf(t, sizeof t, "%d", s->instance);
    str(&ds, 0x20, 0x13, "IS", t);
    snprintf(t, sizeof t, "%g\\%g\\%g", s->pos[0], s->pos[1], s->pos[2]);
    str(&ds, 0x20, 0x32, "DS", t);
    snprintf(t, sizeof t, "%g\\%g\\%g\\%g\\%g\\%g", s->orient[0], s->orient[1], s->orient[2],
             s->orient[3], s->orient[4], s->orient[5]);
    str(&ds, 0x20, 0x37, "DS", t);
    us(&ds, 0x28, 2, 1);
    str(&ds, 0x28, 4, "CS", "MONOCHROME2");
    us(&ds, 0x28, 0x10, (unsigned)s->rows);
    us(&ds, 0x28, 0x11, (unsigned)s->cols);
    str(&ds, 0x28, 0x30, "DS", "0.7\\0.8");
    us(&ds, 0x28, 0x100, 16);
    us(&ds, 0x28, 0x101, (unsigned)s->bits_stored);
    us(&ds, 0x28, 0x102, (unsigned)s->bits_stored - 1);
    us(&ds, 0x28, 0x103, (unsigned)s->is_signed);
    snprintf(t, sizeof t, "%g", s->intercept);
    str(&ds, 0x28, 0x1052, "DS", t);
    snprintf(t, sizeof t, "%g", s->slope);
    str(&ds, 0x28, 0x1053, "DS", t);
    size_t np = (size_t)s->rows * s->cols;
    unsigned char *px = malloc(2 * np);
    for (size_t n = 0; n < np; n++) {
        unsigned v = (unsigned)stored((int)(n % s->cols), (int)(n / s->cols), s->k, s->is_signed);
        /* bits above Bits Stored hold garbage (an overlay): must be masked */
        if (s->bits_stored < 16)
            v = (v & ((1u << s->bits_stored) - 1)) | (1u << 15);
        px[2 * n] = v & 0xFF;
        px[2 * n + 1] = (v >> 8) & 0xFF;
    }
    el(&ds, 0x7FE0, 0x10, "OW", px, 2 * np - (size_t)s->truncate);
    free(px);
    buf f = { 0 };
    unsigned char pre[128] = { 0 };
    put(&f, pre, 128);
    put(&f, "DICM", 4);
    f.explicit_vr = 1;
    unsigned char len[4] = { meta.n & 0xFF, (meta.n >> 8) & 0xFF, 0, 0 };
    el(&f, 2, 0, "UL", len, 4);
    put(&f, meta.p, meta.n);
    put(&f, ds.p, ds.n);
    tu_write(path, f.p, f.n);
    free(meta.p);
    free(ds.p);
    free(f.p);
}

/* A series of n slices with true index k at position origin + k * step *
 * normal, written to files named in an order unrelated to k, with
 * instance numbers that run backwards. */
static void write_series(const char *dir, const char *uid, int n, const slice_spec *base,
                         const double normal[3], double step, const char *prefix)
{
    static const char *names[] = { "q", "b", "zz", "a", "m", "c", "x", "k" };
    for (int i = 0; i < n; i++) {
        int k = (i * 5 + 3) % n; /* a permutation for n coprime to 5 */
        slice_spec s = *base;
        s.uid = uid;
        s.k = k;
        s.instance = 100 - k;
        for (int a = 0; a < 3; a++)
            s.pos[a] = base->pos[a] + k * step * normal[a];
        char path[4096];
        snprintf(path, sizeof path, "%s/%s%s", dir, prefix, names[i % 8]);
        if (i >= 8)
            snprintf(path, sizeof path, "%s/%s%s%d", dir, prefix, names[i % 8], i);
        write_dicom(path, &s);
    }
}

static slice_spec ct_base(void)
{
    slice_spec s;
    memset(&s, 0, sizeof s);
    s.pos[0] = -10.5;
    s.pos[1] = 20;
    s.pos[2] = 7;
    s.orient[0] = 1;
    s.orient[4] = 1;
    s.rows = 5;
    s.cols = 6;
    s.bits_stored = 12;
    s.slope = 1;
    s.intercept = -1024;
    return s;
}

/* Axial CT, 12 bits stored, intercept -1024: i16 Hounsfield units, in
 * position order, Pixel Spacing row\column -> (j, i), slice spacing from
 * the positions (2.5), not from file names or instance numbers. */
static void test_ct_series_order_spacing_rescale(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("ct");
    slice_spec base = ct_base();
    double z[3] = { 0, 0, 1 };
    write_series(dir, "1.2.3.1", 7, &base, z, 2.5, "");
    vw_volume *v;
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_OK);
    assert_int_equal(v->dim[0], 6);
    assert_int_equal(v->dim[1], 5);
    assert_int_equal(v->dim[2], 7);
    assert_int_equal(v->type, VW_I16);
    assert_string_equal(v->format, "dicom");
    assert_true(fabs(v->spacing[0] - 0.8) < 1e-12);
    assert_true(fabs(v->spacing[1] - 0.7) < 1e-12);
    assert_true(fabs(v->spacing[2] - 2.5) < 1e-9);
    for (int k = 0; k < 7; k++)
        for (int y = 0; y < 5; y++)
            for (int x = 0; x < 6; x++)
                assert_int_equal((int)vw_volume_get(v, x, y, k), stored(x, y, k, 0) - 1024);
    vw_volume_free(v);
    /* vw_stack_read recognizes the folder as DICOM */
    assert_int_equal(vw_stack_read(ctx, &v, dir, NULL), VW_OK);
    assert_string_equal(v->format, "dicom");
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* Coronal slices (normal along y, decreasing positions in the files),
 * implicit VR, signed pixels, fractional slope: f32 values. */
static void test_oblique_normal_implicit_vr_float(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("cor");
    slice_spec base = ct_base();
    base.orient[4] = 0;
    base.orient[5] = -1; /* rows along x, columns along -z: normal = +y */
    base.syntax = "1.2.840.10008.1.2";
    base.bits_stored = 16;
    base.is_signed = 1;
    base.slope = 0.5;
    base.intercept = 3;
    base.with_sequence = 1;
    double y[3] = { 0, 1, 0 };
    write_series(dir, "1.2.3.2", 6, &base, y, 1.25, "s");
    vw_volume *v;
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_OK);
    assert_int_equal(v->type, VW_F32);
    assert_int_equal(v->dim[2], 6);
    assert_true(fabs(v->spacing[2] - 1.25) < 1e-9);
    for (int k = 0; k < 6; k++)
        for (int j = 0; j < 5; j++)
            for (int i = 0; i < 6; i++)
                assert_true(vw_volume_get(v, i, j, k) == 0.5 * stored(i, j, k, 1) + 3);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* Signed 16-bit storage with intercept -1024 could overflow int16 in
 * theory; the values present decide, so the result stays i16. */
static void test_signed_storage_stays_i16(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("s16");
    slice_spec base = ct_base();
    base.bits_stored = 16;
    base.is_signed = 1;
    double z[3] = { 0, 0, -1 };
    write_series(dir, "1.2.3.9", 3, &base, z, 0.625, "");
    vw_volume *v;
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_OK);
    assert_int_equal(v->type, VW_I16);
    assert_true(fabs(v->spacing[2] - 0.625) < 1e-9);
    /* positions decrease with k: increasing position = reverse order */
    for (int k = 0; k < 3; k++)
        assert_int_equal((int)vw_volume_get(v, 4, 3, k), stored(4, 3, 2 - k, 1) - 1024);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

static void test_several_series(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("two");
    slice_spec base = ct_base();
    double z[3] = { 0, 0, 1 };
    write_series(dir, "1.2.840.99.1", 3, &base, z, 2.0, "a");
    write_series(dir, "1.2.840.99.2", 4, &base, z, 3.0, "b");
    vw_volume *v = NULL;
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_ARG);
    assert_null(v);
    const char *m = vw_ctx_error(ctx);
    assert_non_null(strstr(m, "2 series"));
    assert_non_null(strstr(m, "1.2.840.99.1 (3 slices"));
    assert_non_null(strstr(m, "1.2.840.99.2 (4 slices"));
    vw_stack_opts o;
    vw_stack_opts_init(&o);
    o.series = "1.2.840.99.2";
    assert_int_equal(vw_dicom_read(ctx, &v, dir, &o), VW_OK);
    assert_int_equal(v->dim[2], 4);
    assert_true(fabs(v->spacing[2] - 3.0) < 1e-9);
    vw_volume_free(v);
    o.series = "9.9";
    assert_int_equal(vw_dicom_read(ctx, &v, dir, &o), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "no series 9.9"));
    tu_ctx_done(ctx);
}

/* The CLI: a folder of two series fails (exit 1) listing both; --series
 * picks one; info reports the DICOM spacing. */
static void test_cli_series(void **state)
{
    (void)state;
    const char *dir = tu_mkdir("cli2");
    slice_spec base = ct_base();
    double z[3] = { 0, 0, 1 };
    write_series(dir, "1.2.840.77.1", 3, &base, z, 2.0, "a");
    write_series(dir, "1.2.840.77.2", 4, &base, z, 3.0, "b");
    char *out = NULL, *err = NULL;
    assert_int_equal(tu_run(&out, &err, "info '%s'", dir), 1);
    assert_non_null(strstr(err, "1.2.840.77.1 (3 slices"));
    assert_non_null(strstr(err, "--series"));
    free(out);
    free(err);
    assert_int_equal(tu_run(&out, &err, "info --json --series 1.2.840.77.2 '%s'", dir), 0);
    assert_non_null(strstr(out, "\"dicom\""));
    assert_non_null(strstr(out, "\"dims\": [6, 5, 4]"));
    assert_non_null(strstr(out, ", 3]")); /* slice spacing of series 2 */
    free(out);
    free(err);
}

static void test_tilted_stack_refused(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("tilt");
    slice_spec base = ct_base();
    double tilted[3] = { 0, 0.3, 0.95 }; /* positions drift across the normal */
    write_series(dir, "1.2.3.3", 4, &base, tilted, 2.0, "");
    vw_volume *v;
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_UNSUPPORTED);
    assert_non_null(strstr(vw_ctx_error(ctx), "gantry tilt"));
    tu_ctx_done(ctx);
}

static void test_uneven_and_bad_files(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("gap");
    slice_spec s = ct_base();
    s.uid = "1.2.3.4";
    char p[4096];
    double zs[4] = { 0, 2, 4, 8 }; /* the slice at 6 is missing */
    for (int i = 0; i < 4; i++) {
        s.pos[2] = zs[i];
        s.k = i;
        snprintf(p, sizeof p, "%s/f%d.dcm", dir, i);
        write_dicom(p, &s);
    }
    vw_volume *v;
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "uneven slice spacing"));
    /* truncated pixel data names the file */
    s.pos[2] = 6;
    s.truncate = 10;
    snprintf(p, sizeof p, "%s/f9.dcm", dir);
    write_dicom(p, &s);
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "f9.dcm"));
    /* a compressed transfer syntax is refused by name */
    s.truncate = 0;
    s.syntax = "1.2.840.10008.1.2.4.70";
    write_dicom(p, &s);
    assert_int_equal(vw_dicom_read(ctx, &v, p, NULL), VW_ERR_UNSUPPORTED);
    assert_non_null(strstr(vw_ctx_error(ctx), "1.2.840.10008.1.2.4.70"));
    /* a file cut inside its header */
    unsigned char head[200] = { 0 };
    memcpy(head + 128, "DICM", 4);
    head[132] = 2; head[134] = 0x10; head[136] = 'U'; head[137] = 'I'; head[138] = 200;
    tu_write(p, head, sizeof head);
    assert_int_equal(vw_dicom_read(ctx, &v, p, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "f9.dcm"));
    tu_ctx_done(ctx);
}

static void test_mixed_sizes_rejected(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("dsize");
    slice_spec s = ct_base();
    s.uid = "1.2.3.5";
    char p[4096];
    for (int i = 0; i < 3; i++) {
        s.pos[2] = i;
        s.rows = i == 2 ? 4 : 5;
        snprintf(p, sizeof p, "%s/g%d.dcm", dir, i);
        write_dicom(p, &s);
    }
    vw_volume *v;
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "g2.dcm"));
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ct_series_order_spacing_rescale),
        cmocka_unit_test(test_oblique_normal_implicit_vr_float),
        cmocka_unit_test(test_signed_storage_stays_i16),
        cmocka_unit_test(test_several_series),
        cmocka_unit_test(test_cli_series),
        cmocka_unit_test(test_tilted_stack_refused),
        cmocka_unit_test(test_uneven_and_bad_files),
        cmocka_unit_test(test_mixed_sizes_rejected),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
