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
#include <unistd.h>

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
    size_t cut;          /* drop this many bytes from the end of the file */
    const char *sop;     /* SOP Class UID (default CT Image Storage) */
    int no_image;        /* no image attributes and no Pixel Data (RTSTRUCT, SR) */
    const char *desc;    /* Series Description (default "test series") */
    int bare;            /* no preamble nor file meta (older files) */
} slice_spec;

/* Pixel Data as written below: the element's explicit VR header (12
 * bytes) and 2 bytes a pixel. */
static size_t pixel_element_size(const slice_spec *s)
{
    return 12 + 2 * (size_t)s->rows * (size_t)s->cols;
}

/* Compressed transfer syntaxes keep the data set in explicit VR little
 * endian; only Pixel Data is encapsulated (PS3.5 A.4): an undefined
 * length, an empty offset table item, one fragment, the delimiter. */
static int is_compressed_syntax(const char *syntax)
{
    return strncmp(syntax, "1.2.840.10008.1.2.4.", 20) == 0 ||
           strcmp(syntax, "1.2.840.10008.1.2.5") == 0;
}

/* The stored value of pixel (x, y) of slice k. */
static int stored(int x, int y, int k, int is_signed)
{
    int v = x * 17 + y * 5 + k * 100;
    return is_signed ? v - 300 : v;
}

/* The image attributes and Pixel Data of slice s. */
static void image_part(buf *b, const slice_spec *s, const char *syntax)
{
    char t[128];
    snprintf(t, sizeof t, "%d", s->instance);
    str(b, 0x20, 0x13, "IS", t);
    snprintf(t, sizeof t, "%g\\%g\\%g", s->pos[0], s->pos[1], s->pos[2]);
    str(b, 0x20, 0x32, "DS", t);
    snprintf(t, sizeof t, "%g\\%g\\%g\\%g\\%g\\%g", s->orient[0], s->orient[1], s->orient[2],
             s->orient[3], s->orient[4], s->orient[5]);
    str(b, 0x20, 0x37, "DS", t);
    us(b, 0x28, 2, 1);
    str(b, 0x28, 4, "CS", "MONOCHROME2");
    us(b, 0x28, 0x10, (unsigned)s->rows);
    us(b, 0x28, 0x11, (unsigned)s->cols);
    str(b, 0x28, 0x30, "DS", "0.7\\0.8");
    us(b, 0x28, 0x100, 16);
    us(b, 0x28, 0x101, (unsigned)s->bits_stored);
    us(b, 0x28, 0x102, (unsigned)s->bits_stored - 1);
    us(b, 0x28, 0x103, (unsigned)s->is_signed);
    snprintf(t, sizeof t, "%g", s->intercept);
    str(b, 0x28, 0x1052, "DS", t);
    snprintf(t, sizeof t, "%g", s->slope);
    str(b, 0x28, 0x1053, "DS", t);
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
    if (is_compressed_syntax(syntax)) {
        u16(b, 0x7FE0);
        u16(b, 0x10);
        put(b, "OB", 2);
        u16(b, 0);
        u32(b, 0xFFFFFFFFu);
        u16(b, 0xFFFE);
        u16(b, 0xE000);
        u32(b, 0);
        u16(b, 0xFFFE);
        u16(b, 0xE000);
        u32(b, 8);
        put(b, px, 8);
        u16(b, 0xFFFE);
        u16(b, 0xE0DD);
        u32(b, 0);
    } else {
        el(b, 0x7FE0, 0x10, "OW", px, 2 * np - (size_t)s->truncate);
    }
    free(px);
}

static void write_dicom(const char *path, const slice_spec *s)
{
    const char *syntax = s->syntax ? s->syntax : "1.2.840.10008.1.2.1";
    buf meta = { 0 }, ds = { 0 };
    meta.explicit_vr = 1;
    ds.explicit_vr = strcmp(syntax, "1.2.840.10008.1.2") != 0;
    unsigned char ver[2] = { 0, 1 };
    el(&meta, 2, 1, "OB", ver, 2);
    const char *sop = s->sop ? s->sop : "1.2.840.10008.5.1.4.1.1.2";
    str(&meta, 2, 2, "UI", sop);
    str(&meta, 2, 3, "UI", "1.2.3.4.5.6");
    str(&meta, 2, 0x10, "UI", syntax);
    str(&ds, 8, 0x16, "UI", sop);
    str(&ds, 8, 0x60, "CS", s->no_image ? "RTSTRUCT" : "CT");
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
    str(&ds, 8, 0x103E, "LO", s->desc ? s->desc : "test series");
    str(&ds, 0x20, 0x0E, "UI", s->uid);
    if (!s->no_image)
        image_part(&ds, s, syntax);
    buf f = { 0 };
    if (!s->bare) {
        unsigned char pre[128] = { 0 };
        put(&f, pre, 128);
        put(&f, "DICM", 4);
        f.explicit_vr = 1;
        unsigned char len[4] = { meta.n & 0xFF, (meta.n >> 8) & 0xFF, 0, 0 };
        el(&f, 2, 0, "UL", len, 4);
        put(&f, meta.p, meta.n);
    }
    put(&f, ds.p, ds.n);
    assert_true(s->cut < f.n);
    tu_write(path, f.p, f.n - s->cut);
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
    /* voxel 0: the first slice's Image Position (Patient) */
    assert_true(v->origin[0] == -10.5 && v->origin[1] == 20 && v->origin[2] == 7);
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

/* Image Orientation (Patient) gives the patient frame: the coronal
 * series above (rows along +x = L, columns along -z = I, slices along
 * +y = P, "LIP") is reordered by vw_volume_read into LPS exactly, as every
 * oriented format is, so a DICOM series and a NIfTI or NRRD copy of the
 * same head give the same voxels. */
static void test_orientation_to_lps(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("cor_lps");
    slice_spec base = ct_base();
    base.orient[4] = 0;
    base.orient[5] = -1;
    double y[3] = { 0, 1, 0 };
    write_series(dir, "1.2.3.9", 6, &base, y, 1.25, "s");
    vw_volume *file, *lps;
    assert_int_equal(vw_dicom_read(ctx, &file, dir, NULL), VW_OK);
    assert_string_equal(file->orient.stored, "LIP");
    assert_int_equal(vw_volume_read(ctx, &lps, dir, NULL), VW_OK);
    assert_string_equal(lps->orient.stored, "LIP");
    assert_string_equal(lps->orient.axes, "LPS");
    assert_string_equal(lps->orient.source, "DICOM Image Orientation (Patient)");
    assert_int_equal(lps->dim[0], 6);
    assert_int_equal(lps->dim[1], 6);
    assert_int_equal(lps->dim[2], 5);
    assert_true(fabs(lps->spacing[1] - 1.25) < 1e-9);
    assert_true(fabs(lps->spacing[2] - file->spacing[1]) < 1e-12);
    for (int k = 0; k < 5; k++)
        for (int j = 0; j < 6; j++)
            for (int i = 0; i < 6; i++)
                assert_true(vw_volume_get(lps, i, j, k) == vw_volume_get(file, i, 4 - k, j));
    /* the stored voxel 0 is the first slice's position; the new one is its
     * last row, 4 rows down the columns (-z) */
    assert_true(file->origin[0] == -10.5 && file->origin[1] == 20 && file->origin[2] == 7);
    assert_true(lps->origin[0] == -10.5 && lps->origin[1] == 20 &&
                fabs(lps->origin[2] - (7 - 4 * file->spacing[1])) < 1e-12);
    vw_volume_free(file);
    vw_volume_free(lps);
    tu_ctx_done(ctx);
}

/* Files without preamble nor file meta (implicit VR from byte 0), named
 * without .dcm: one by its name, several by a glob. */
static void test_bare_data_sets(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("bare");
    slice_spec base = ct_base();
    base.bare = 1;
    base.syntax = "1.2.840.10008.1.2";
    double z[3] = { 0, 0, 1 };
    write_series(dir, "1.2.3.8", 3, &base, z, 1.5, "IM");
    char p[4096];
    snprintf(p, sizeof p, "%s/IMq", dir);
    vw_volume *v;
    assert_int_equal(vw_dicom_read(ctx, &v, p, NULL), VW_OK);
    assert_int_equal(v->dim[2], 1);
    vw_volume_free(v);
    snprintf(p, sizeof p, "%s/IM*", dir);
    assert_int_equal(vw_dicom_read(ctx, &v, p, NULL), VW_OK);
    assert_int_equal(v->dim[2], 3);
    assert_true(fabs(v->spacing[2] - 1.5) < 1e-9);
    assert_int_equal((int)vw_volume_get(v, 2, 1, 2), stored(2, 1, 2, 0) - 1024);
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
    /* so voxel 0 lies in the last file's slice, at z = 7 - 2 * 0.625 */
    assert_true(v->origin[0] == -10.5 && v->origin[1] == 20 && v->origin[2] == 5.75);
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* Warnings of one context, counted; the last one kept. */
typedef struct warnings {
    int n;
    char last[2048];
} warnings;

static void on_warning(const char *msg, void *user)
{
    warnings *w = user;
    w->n++;
    snprintf(w->last, sizeof w->last, "%s", msg);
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
    warnings w = { 0 };
    vw_ctx_set_warning_handler(ctx, on_warning, &w);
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
    /* the other series is skipped, and the warning says so */
    assert_int_equal(w.n, 1);
    assert_non_null(strstr(w.last, "skipped 3 of 7 files: series 1.2.840.99.1 (3 slices of "
                           "6 x 5, \"test series\")"));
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

static const char *const rtstruct_sop = "1.2.840.10008.5.1.4.1.1.481.3";
static const char *const sr_sop = "1.2.840.10008.5.1.4.1.1.88.22";

/* One file that is not an image (no image attributes, no Pixel Data). */
static void write_object(const char *dir, const char *name, const char *uid, const char *sop)
{
    slice_spec s = ct_base();
    s.uid = uid;
    s.sop = sop;
    s.no_image = 1;
    char p[4096];
    snprintf(p, sizeof p, "%s/%s", dir, name);
    write_dicom(p, &s);
}

/* What a PACS export holds: the CT series, a structure set, a report, an
 * RLE scout, a JPEG 2000 series, a deflated file.  The CT series is the
 * only one that can be read: it is, with ONE warning that sums up the
 * rest; --series names it just as well; the scout chosen by --series is
 * refused naming its transfer syntax; a second readable series makes the
 * choice ambiguous again (listed with slice counts and sizes). */
static void test_mixed_export(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    warnings w = { 0 };
    vw_ctx_set_warning_handler(ctx, on_warning, &w);
    const char *dir = tu_mkdir("mixed");
    slice_spec base = ct_base();
    double z[3] = { 0, 0, 1 };
    write_series(dir, "1.2.840.55.1", 7, &base, z, 2.5, "ct");
    write_object(dir, "rtstruct.dcm", "1.2.840.55.9", rtstruct_sop);
    write_object(dir, "report.dcm", "1.2.840.55.8", sr_sop);
    slice_spec scout = ct_base();
    scout.syntax = "1.2.840.10008.1.2.5";
    scout.desc = "scout";
    scout.uid = "1.2.840.55.2";
    char p[4096];
    snprintf(p, sizeof p, "%s/scout.dcm", dir);
    write_dicom(p, &scout);
    slice_spec j2k = ct_base();
    j2k.syntax = "1.2.840.10008.1.2.4.90";
    write_series(dir, "1.2.840.55.3", 3, &j2k, z, 1.0, "j2k");
    /* deflate compresses the whole data set: its series is unknown */
    slice_spec deflated = ct_base();
    deflated.syntax = "1.2.840.10008.1.2.1.99";
    deflated.uid = "1.2.840.55.1";
    snprintf(p, sizeof p, "%s/deflated.dcm", dir);
    write_dicom(p, &deflated);
    snprintf(p, sizeof p, "%s/preview.png", dir);
    tu_write(p, "\x89PNG\r\n\x1a\n", 8);

    /* the DICOM reader lists DICOM files only; the stack reader hands
     * every image over, the preview too */
    vw_volume *v = NULL;
    assert_int_equal(vw_stack_read(ctx, &v, dir, NULL), VW_OK);
    assert_int_equal(v->dim[2], 7);
    vw_volume_free(v);
    assert_int_equal(w.n, 1);
    assert_non_null(strstr(w.last, "skipped 8 of 15 files: "));
    assert_non_null(strstr(w.last, ", 1 file that is not DICOM, "));
    w.n = 0;
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_OK);
    assert_int_equal(v->dim[2], 7);
    assert_true(fabs(v->spacing[2] - 2.5) < 1e-9);
    assert_int_equal((int)vw_volume_get(v, 1, 2, 3), stored(1, 2, 3, 0) - 1024);
    vw_volume_free(v);
    assert_int_equal(w.n, 1);
    assert_non_null(strstr(w.last, dir));
    assert_non_null(strstr(w.last, "skipped 7 of 14 files"));
    assert_non_null(strstr(w.last, "1 file: transfer syntax 1.2.840.10008.1.2.1.99 (deflated "
                           "explicit VR little endian) not supported"));
    assert_non_null(strstr(w.last, "1 RT Structure Set"));
    assert_non_null(strstr(w.last, "1 Structured Report"));
    assert_non_null(strstr(w.last, "1.2.840.55.2 (1 slice, \"scout\")"));
    assert_non_null(strstr(w.last, "1.2.840.10008.1.2.5 (RLE lossless) not supported"));
    assert_non_null(strstr(w.last, "1.2.840.55.3 (3 slices"));
    assert_non_null(strstr(w.last, "1.2.840.10008.1.2.4.90 (JPEG 2000 lossless)"));

    vw_stack_opts o;
    vw_stack_opts_init(&o);
    o.series = "1.2.840.55.1";
    assert_int_equal(vw_dicom_read(ctx, &v, dir, &o), VW_OK);
    assert_int_equal(v->dim[2], 7);
    vw_volume_free(v);
    assert_int_equal(w.n, 2);

    o.series = "1.2.840.55.2";
    assert_int_equal(vw_dicom_read(ctx, &v, dir, &o), VW_ERR_UNSUPPORTED);
    assert_null(v);
    const char *m = vw_ctx_error(ctx);
    assert_non_null(strstr(m, "scout.dcm"));
    assert_non_null(strstr(m, "transfer syntax 1.2.840.10008.1.2.5 (RLE lossless) not supported"));
    o.series = "1.2.840.55.3";
    assert_int_equal(vw_dicom_read(ctx, &v, dir, &o), VW_ERR_UNSUPPORTED);
    assert_non_null(strstr(vw_ctx_error(ctx), "1.2.840.10008.1.2.4.90"));
    assert_int_equal(w.n, 2);

    /* a second readable series (of another size) */
    slice_spec small = ct_base();
    small.rows = 4;
    small.cols = 3;
    write_series(dir, "1.2.840.55.4", 2, &small, z, 1.0, "small");
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_ARG);
    m = vw_ctx_error(ctx);
    assert_non_null(strstr(m, "2 series found, choose one with --series UID"));
    assert_non_null(strstr(m, "1.2.840.55.1 (7 slices of 6 x 5, \"test series\")"));
    assert_non_null(strstr(m, "1.2.840.55.4 (2 slices of 3 x 4, \"test series\")"));
    assert_non_null(strstr(m, "1 RT Structure Set"));
    o.series = "1.2.840.55.4";
    assert_int_equal(vw_dicom_read(ctx, &v, dir, &o), VW_OK);
    assert_int_equal(v->dim[0], 3);
    assert_int_equal(v->dim[2], 2);
    vw_volume_free(v);
    o.series = "1.2.840.55.77";
    assert_int_equal(vw_dicom_read(ctx, &v, dir, &o), VW_ERR_ARG);
    m = vw_ctx_error(ctx);
    assert_non_null(strstr(m, "no series 1.2.840.55.77"));
    assert_non_null(strstr(m, "1.2.840.55.4 (2 slices"));
    tu_ctx_done(ctx);
}

/* A folder with no image says so, naming the folder and what it holds;
 * with a compressed series besides, that series' refusal is the message. */
static void test_no_readable_image(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    const char *dir = tu_mkdir("rtonly");
    write_object(dir, "rs.dcm", "1.2.840.56.1", rtstruct_sop);
    vw_volume *v = NULL;
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_null(v);
    const char *m = vw_ctx_error(ctx);
    assert_non_null(strstr(m, dir));
    assert_non_null(strstr(m, "1 RT Structure Set, no image"));
    write_object(dir, "rs2.dcm", "1.2.840.56.2", rtstruct_sop);
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "2 RT Structure Sets, no image"));
    slice_spec s = ct_base();
    s.syntax = "1.2.840.10008.1.2.4.50";
    double z[3] = { 0, 0, 1 };
    write_series(dir, "1.2.840.56.3", 3, &s, z, 1.0, "jpeg");
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_UNSUPPORTED);
    m = vw_ctx_error(ctx);
    assert_non_null(strstr(m, "1.2.840.10008.1.2.4.50 (JPEG baseline) not supported"));
    assert_non_null(strstr(m, "jpeg"));
    tu_ctx_done(ctx);
}

/* Slice k of an 8-slice series at z = 2 k, named t<k>.dcm. */
static void write_eight(const char *dir, int cut_k, size_t cut)
{
    slice_spec s = ct_base();
    s.uid = "1.2.840.57.1";
    for (int k = 0; k < 8; k++) {
        s.k = k;
        s.pos[2] = 2.0 * k;
        s.cut = k == cut_k ? cut : 0;
        char p[4096];
        snprintf(p, sizeof p, "%s/t%d.dcm", dir, k);
        write_dicom(p, &s);
    }
}

/* A slice cut short is refused naming it, wherever the cut falls: inside
 * Pixel Data, right before it (the file then looks like a complete data
 * set without pixels), inside an element header; at the end of the series
 * (where the spacing stays even) as in the middle.  In a series not
 * chosen, it is skipped with the others, named in the warning. */
static void test_truncated_slice(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    warnings w = { 0 };
    vw_ctx_set_warning_handler(ctx, on_warning, &w);
    slice_spec s = ct_base();
    size_t px = pixel_element_size(&s);
    /* inside Pixel Data, right before it, inside its element header, inside
     * the value before it (Rescale Slope "1 ") */
    size_t cuts[] = { 10, px, px - 4, px + 1, 0 };
    const char *where[] = { "(7FE0,0010) of 60 bytes runs past the end", "no Pixel Data",
                            "ends inside an element header", "(0028,1053) of 2 bytes runs",
                            "no DICOM preamble" };
    /* and inside the preamble: 100 bytes left */
    write_eight(tu_mkdir("whole"), -1, 0);
    struct stat fs;
    assert_int_equal(stat(tu_tmp("whole/t0.dcm"), &fs), 0);
    assert_true(fs.st_size > 100);
    cuts[4] = (size_t)fs.st_size - 100;
    for (int c = 0; c < 5; c++)
        for (int k = 3; k <= 7; k += 4) {
            char name[64];
            snprintf(name, sizeof name, "cut%d_%d", c, k);
            const char *dir = tu_mkdir(name);
            write_eight(dir, k, cuts[c]);
            vw_volume *v = NULL;
            assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
            assert_null(v);
            const char *m = vw_ctx_error(ctx);
            char file[64];
            snprintf(file, sizeof file, "t%d.dcm", k);
            assert_non_null(strstr(m, file));
            assert_non_null(strstr(m, where[c]));
            assert_non_null(strstr(m, "cut short"));
        }
    assert_int_equal(w.n, 0);
    /* the damaged file in another series: the chosen one reads */
    const char *dir = tu_tmp("cut1_7");
    slice_spec b = ct_base();
    double z[3] = { 0, 0, 1 };
    write_series(dir, "1.2.840.57.2", 3, &b, z, 1.5, "other");
    vw_stack_opts o;
    vw_stack_opts_init(&o);
    o.series = "1.2.840.57.2";
    vw_volume *v = NULL;
    assert_int_equal(vw_dicom_read(ctx, &v, dir, &o), VW_OK);
    assert_int_equal(v->dim[2], 3);
    vw_volume_free(v);
    assert_int_equal(w.n, 1);
    assert_non_null(strstr(w.last, "1.2.840.57.1 (8 slices"));
    assert_non_null(strstr(w.last, "t7.dcm"));
    /* cut before its Series Instance UID: it may belong to any series */
    write_series(dir, "1.2.840.57.3", 1, &b, z, 1.5, "early");
    char p[4096];
    snprintf(p, sizeof p, "%s/earlyq", dir);
    FILE *fp = fopen(p, "r+b");
    assert_non_null(fp);
    assert_int_equal(ftruncate(fileno(fp), 200), 0);
    fclose(fp);
    assert_int_equal(vw_dicom_read(ctx, &v, dir, &o), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "earlyq"));
    assert_non_null(strstr(vw_ctx_error(ctx), "series"));
    tu_ctx_done(ctx);
}

/* Hostile headers: every length is checked against the file before it
 * is used or anything is allocated for it, under a memory limit far below
 * what the headers claim. */
static void test_hostile_headers(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_ctx_set_max_memory(ctx, (size_t)1 << 20);
    const char *dir = tu_mkdir("hostile");
    char p[4096];
    snprintf(p, sizeof p, "%s/h.dcm", dir);
    vw_volume *v = NULL;
    /* Rows = Columns = 65535 with 60 bytes of pixels */
    slice_spec s = ct_base();
    s.uid = "1.2.840.58.1";
    write_dicom(p, &s);
    unsigned char *b;
    size_t n;
    assert_int_equal(vw__read_file(ctx, p, &b, &n, 0), VW_OK);
    unsigned char rows_tag[4] = { 0x28, 0, 0x10, 0 };
    unsigned char *r = NULL;
    for (size_t i = 0; i + 10 <= n && !r; i++)
        if (!memcmp(b + i, rows_tag, 4))
            r = b + i;
    assert_non_null(r);
    r[8] = r[9] = 0xFF;          /* Rows */
    r[18] = r[19] = 0xFF;        /* Columns, the next element */
    tu_write(p, b, n);
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "h.dcm"));
    assert_non_null(strstr(vw_ctx_error(ctx), "Pixel Data has 60 bytes"));
    /* 46341 x 46341 x 2 bytes wraps to 9266 in a 32-bit size_t: with that
     * many bytes of pixels, the slice must still be refused */
    unsigned char *grown = malloc(n + 9266 - 60);
    assert_non_null(grown);
    memcpy(grown, b, n - 60);
    memset(grown + n - 60, 0, 9266);
    size_t m = n + 9266 - 60;
    unsigned char *pl = grown + n - 64;
    pl[0] = 9266 & 0xFF;
    pl[1] = 9266 >> 8;
    pl[2] = pl[3] = 0;
    r = grown + (r - b);
    r[8] = r[18] = 46341 & 0xFF;
    r[9] = r[19] = 46341 >> 8;
    tu_write(p, grown, m);
    free(grown);
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "Pixel Data has 9266 bytes, 46341x46341 of 16 "
                           "bits need 4294976562"));
    /* Pixel Data claiming 4 GiB */
    unsigned char *px = b + n - pixel_element_size(&s);
    assert_int_equal(px[0], 0xE0);
    memcpy(px + 8, "\xF0\xFF\xFF\xFF", 4);
    tu_write(p, b, n);
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "(7FE0,0010) of 4294967280 bytes runs past "
                           "the end of the file"));
    /* a short-VR element claiming 64 KiB, before the series UID */
    unsigned char desc_tag[6] = { 0x08, 0, 0x3E, 0x10, 'L', 'O' };
    unsigned char *e = NULL;
    for (size_t i = 0; i + 8 <= n && !e; i++)
        if (!memcmp(b + i, desc_tag, 6))
            e = b + i;
    assert_non_null(e);
    e[6] = e[7] = 0xFF;
    tu_write(p, b, n);
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "(0008,103E) of 65535 bytes runs past"));
    /* a file meta element claiming 4 GiB: (0002,0001) follows the group
     * length at byte 132 */
    assert_int_equal(b[144], 0x02);
    assert_int_equal(b[146], 0x01);
    memcpy(b + 152, "\xF0\xFF\xFF\xFF", 4);
    tu_write(p, b, n);
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "file meta header"));
    vw__free(ctx, b);
    /* sequences nested 40 deep, never closed */
    buf d = { 0 };
    unsigned char pre[128] = { 0 };
    put(&d, pre, 128);
    put(&d, "DICM", 4);
    d.explicit_vr = 1;
    str(&d, 2, 0x10, "UI", "1.2.840.10008.1.2");
    d.explicit_vr = 0;
    for (int i = 0; i < 40; i++) {
        u16(&d, 8);
        u16(&d, 0x1140);
        u32(&d, 0xFFFFFFFFu);
        u16(&d, 0xFFFE);
        u16(&d, 0xE000);
        u32(&d, 0xFFFFFFFFu);
    }
    tu_write(p, d.p, d.n);
    free(d.p);
    assert_int_equal(vw_dicom_read(ctx, &v, dir, NULL), VW_ERR_FORMAT);
    assert_non_null(strstr(vw_ctx_error(ctx), "unterminated sequence"));
    assert_null(v);
    tu_ctx_done(ctx);
}

/* `info` on a PACS export and on a folder without an image. */
static void test_cli_mixed(void **state)
{
    (void)state;
    const char *dir = tu_mkdir("climix");
    slice_spec base = ct_base();
    double z[3] = { 0, 0, 1 };
    write_series(dir, "1.2.840.59.1", 4, &base, z, 2.0, "ct");
    write_object(dir, "rs.dcm", "1.2.840.59.2", rtstruct_sop);
    slice_spec rle = ct_base();
    rle.syntax = "1.2.840.10008.1.2.5";
    write_series(dir, "1.2.840.59.3", 2, &rle, z, 1.0, "rle");
    char *out = NULL, *err = NULL;
    assert_int_equal(tu_run(&out, &err, "info --json '%s'", dir), 0);
    assert_non_null(strstr(out, "\"dims\": [6, 5, 4]"));
    assert_non_null(strstr(err, "warning: reading"));
    assert_non_null(strstr(err, "skipped 3 of 7 files"));
    assert_null(strchr(strchr(err, '\n') + 1, '\n')); /* one line */
    free(out);
    free(err);
    assert_int_equal(tu_run(&out, &err, "info --series 1.2.840.59.3 '%s'", dir), 1);
    assert_non_null(strstr(err, "1.2.840.10008.1.2.5"));
    free(out);
    free(err);
    const char *rt = tu_mkdir("clirt");
    write_object(rt, "rs.dcm", "1.2.840.59.2", rtstruct_sop);
    assert_int_equal(tu_run(&out, &err, "info '%s'", rt), 1);
    assert_non_null(strstr(err, "1 RT Structure Set, no image"));
    free(out);
    free(err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_ct_series_order_spacing_rescale),
        cmocka_unit_test(test_oblique_normal_implicit_vr_float),
        cmocka_unit_test(test_orientation_to_lps),
        cmocka_unit_test(test_signed_storage_stays_i16),
        cmocka_unit_test(test_bare_data_sets),
        cmocka_unit_test(test_several_series),
        cmocka_unit_test(test_cli_series),
        cmocka_unit_test(test_tilted_stack_refused),
        cmocka_unit_test(test_uneven_and_bad_files),
        cmocka_unit_test(test_mixed_sizes_rejected),
        cmocka_unit_test(test_mixed_export),
        cmocka_unit_test(test_no_readable_image),
        cmocka_unit_test(test_truncated_slice),
        cmocka_unit_test(test_hostile_headers),
        cmocka_unit_test(test_cli_mixed),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
