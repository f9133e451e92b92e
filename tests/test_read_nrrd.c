/* test_read_nrrd.c - the NRRD reader and writer. */
#include "tu_read.h"

#include <math.h>

static void test_round_trip_every_type(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (size_t t = 0; t < TR_NTYPES; t++)
        for (int gz = 0; gz < 2; gz++) {
            vw_volume *v = tr_pattern(ctx, tr_types[t], 5, 4, 3);
            const char *path = tu_tmp(gz ? "rt-gz.nrrd" : "rt.nrrd");
            assert_int_equal(vw_volume_write_nrrd(ctx, v, path, gz), VW_OK);
            vw_volume *back = tr_read(ctx, path, NULL);
            tr_same_voxels(v, back);
            for (int a = 0; a < 3; a++)
                assert_true(v->spacing[a] == back->spacing[a]);
            assert_string_equal(back->format, "nrrd");
            vw_volume_free(back);
            vw_volume_free(v);
        }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

/* Hand-written headers in both byte orders, raw and gzip, every type. */
static void test_byte_orders_and_encodings(void **state)
{
    (void)state;
    static const char *names[] = { "uchar", "signed char", "ushort", "short", "uint", "int",
                                   "float", "double" };
    vw_ctx *ctx = vw_ctx_new(NULL);
    for (size_t t = 0; t < TR_NTYPES; t++)
        for (int big = 0; big < 2; big++)
            for (int gz = 0; gz < 2; gz++) {
                vw_volume *v = tr_pattern(ctx, tr_types[t], 3, 5, 2);
                size_t n, zn;
                unsigned char *raw = tr_bytes(v, big, &n), *z = NULL;
                if (gz)
                    z = tr_deflate(raw, n, 1, &zn);
                char hdr[512];
                snprintf(hdr, sizeof hdr,
                         "NRRD0005\n# comment\ntype: %s\ndimension: 3\nsizes: 3 5 2\n"
                         "endian: %s\nencoding: %s\nunit:=mm\nspacings: 0.5 2 3\n\n",
                         names[t], big ? "big" : "little", gz ? "gz" : "raw");
                tr_write2(tu_tmp("bo.nrrd"), hdr, gz ? z : raw, gz ? zn : n);
                vw_volume *back = tr_read(ctx, tu_tmp("bo.nrrd"), NULL);
                tr_same_voxels(v, back);
                assert_true(back->spacing[0] == 0.5 && back->spacing[1] == 2 &&
                            back->spacing[2] == 3);
                vw_volume_free(back);
                vw_volume_free(v);
                free(raw);
                free(z);
            }
    vw_ctx_free(ctx);
}

/* A detached header (.nhdr) naming its data file relative to itself, with
 * line skip and byte skip; then byte skip -1 (data at the end). */
static void test_detached_and_skips(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = tr_pattern(ctx, VW_I16, 4, 3, 2);
    size_t n;
    unsigned char *raw = tr_bytes(v, 1, &n);
    tr_write2(tu_tmp("skip.raw"), "line one\nline two\nXYZ", raw, n);
    tr_write2(tu_tmp("det.nhdr"),
              "NRRD0004\ntype: int16\ndimension: 3\nsizes: 4 3 2\nendian: big\n"
              "encoding: raw\ndata file: skip.raw\nline skip: 2\nbyte skip: 3\n", NULL, 0);
    vw_volume *back = tr_read(ctx, tu_tmp("det.nhdr"), NULL);
    tr_same_voxels(v, back);
    vw_volume_free(back);
    const char *tail = "NRRD0004\ntype: int16\ndimension: 3\nsizes: 4 3 2\nendian: big\n"
                       "encoding: raw\ndata file: ./skip.raw\nbyte skip: -1\n";
    tu_write(tu_tmp("tail.nhdr"), tail, strlen(tail));
    back = tr_read(ctx, tu_tmp("tail.nhdr"), NULL);
    tr_same_voxels(v, back);
    vw_volume_free(back);
    /* detached files can be forbidden */
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.allow_detached = 0;
    tr_fails(tu_tmp("tail.nhdr"), &o, VW_ERR_UNSUPPORTED, "detached");
    vw_volume_free(v);
    free(raw);
    vw_ctx_free(ctx);
}

/* `data file:` may not point anywhere: /etc/passwd, ../x */
static void test_data_file_confined(void **state)
{
    (void)state;
    tr_data_file_confined("NRRD0004\ntype: uchar\ndimension: 3\nsizes: 2 2 2\n"
                          "encoding: raw\ndata file: %s\n", "nhdr");
}

static void test_text_and_hex(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    tr_write2(tu_tmp("t.nrrd"),
              "NRRD0001\ntype: short\ndimension: 3\nsizes: 2 2 2\nencoding: text\n\n"
              "-3 4\n5, 6\n7 -32768 32767 0\n", NULL, 0);
    vw_volume *v = tr_read(ctx, tu_tmp("t.nrrd"), NULL);
    static const int16_t want[8] = { -3, 4, 5, 6, 7, -32768, 32767, 0 };
    assert_memory_equal(v->data, want, sizeof want);
    vw_volume_free(v);
    tr_write2(tu_tmp("h.nrrd"),
              "NRRD0004\ntype: ushort\ndimension: 2\nsizes: 2 2\nendian: big\n"
              "encoding: hex\n\n0102 ffff\n0000 8001\n", NULL, 0);
    v = tr_read(ctx, tu_tmp("h.nrrd"), NULL);
    static const uint16_t hw[4] = { 0x0102, 0xffff, 0, 0x8001 };
    assert_int_equal(v->dim[2], 1);
    assert_memory_equal(v->data, hw, sizeof hw);
    vw_volume_free(v);
    /* a value outside the type's range is an error, not a wrap-around */
    tr_write2(tu_tmp("big.nrrd"),
              "NRRD0004\ntype: uchar\ndimension: 1\nsizes: 2\nencoding: ascii\n\n1 256\n",
              NULL, 0);
    tr_fails(tu_tmp("big.nrrd"), NULL, VW_ERR_FORMAT, "256");
    tr_write2(tu_tmp("few.nrrd"),
              "NRRD0004\ntype: float\ndimension: 1\nsizes: 4\nencoding: ascii\n\n1 2 3\n",
              NULL, 0);
    tr_fails(tu_tmp("few.nrrd"), NULL, VW_ERR_FORMAT, "4 values expected, found 3");
    vw_ctx_free(ctx);
}

/* space directions give the spacing (vector lengths); a rotated frame
 * warns.  A 4-D file with a size-1 axis is squeezed to 3-D. */
static void test_space_directions_and_squeeze(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    tr_warnings w = { 0, "" };
    vw_ctx_set_warning_handler(ctx, tr_warn, &w);
    unsigned char data[24] = { 0 };
    data[23] = 9;
    tr_write2(tu_tmp("sd.nrrd"),
              "NRRD0004\ntype: uint8\ndimension: 4\nspace: left-posterior-superior\n"
              "sizes: 1 2 3 4\nspace directions: none (0,-0.5,0) (1.5, 0, 0) (0,0,2)\n"
              "kinds: list domain domain domain\nencoding: raw\n\n", data, 24);
    char hints[16]; /* too small on purpose: truncated, not overrun */
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.hints = hints;
    o.hints_size = sizeof hints;
    o.file_order = 1;
    vw_volume *v = tr_read(ctx, tu_tmp("sd.nrrd"), &o);
    assert_string_equal(hints, "space left-post");
    assert_int_equal(v->dim[0], 2);
    assert_int_equal(v->dim[1], 3);
    assert_int_equal(v->dim[2], 4);
    assert_true(v->spacing[0] == 0.5 && v->spacing[1] == 1.5 && v->spacing[2] == 2);
    assert_int_equal(vw_volume_get(v, 1, 2, 3), 9);
    assert_int_equal(w.count, 0);
    assert_string_equal(v->orient.axes, "ALS"); /* the kept axes: -y, +x, +z */
    vw_volume_free(v);
    /* in LPS: x = stored j, y = 1 - stored i, z = stored k */
    o.file_order = 0;
    v = tr_read(ctx, tu_tmp("sd.nrrd"), &o);
    assert_int_equal(v->dim[0], 3);
    assert_int_equal(v->dim[1], 2);
    assert_int_equal(v->dim[2], 4);
    assert_true(v->spacing[0] == 1.5 && v->spacing[1] == 0.5 && v->spacing[2] == 2);
    assert_int_equal(vw_volume_get(v, 2, 0, 3), 9);
    assert_int_equal(w.count, 0);
    vw_volume_free(v);
    tr_write2(tu_tmp("rot.nrrd"),
              "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 3 4\n"
              "space directions: (0.6,0.8,0) (-0.8,0.6,0) (0,0,1)\nencoding: raw\n\n", data,
              24);
    v = tr_read(ctx, tu_tmp("rot.nrrd"), NULL);
    assert_true(tr_close(v->spacing[0], 1, 1e-12) && tr_close(v->spacing[1], 1, 1e-12));
    assert_int_equal(w.count, 1);
    assert_non_null(strstr(w.last, "axis-aligned"));
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* The space origin is the LPS position of voxel 0 of the volume as
 * returned: as stored with file_order, else of the reordered volume's
 * voxel 0 (stored voxel (0, 2, 0) here: axis 1 runs toward the right). */
static void test_space_origin(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    unsigned char data[24] = { 0 };
    data[0] = 7;
    /* RAS: (10, 20, 30) is LPS (-10, -20, 30); axes P, R, S */
    tr_write2(tu_tmp("org.nrrd"),
              "NRRD0004\ntype: uint8\ndimension: 3\nspace: RAS\nsizes: 2 3 4\n"
              "space directions: (0,-0.5,0) (1.5,0,0) (0,0,2)\n"
              "space origin: (10, 20,30)\nencoding: raw\n\n", data, 24);
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.file_order = 1;
    vw_volume *v = tr_read(ctx, tu_tmp("org.nrrd"), &o);
    assert_string_equal(v->orient.axes, "PRS");
    assert_true(v->origin[0] == -10 && v->origin[1] == -20 && v->origin[2] == 30);
    /* reordering by hand moves it the same way */
    assert_int_equal(vw_volume_reorient(v), VW_OK);
    assert_true(v->origin[0] == -13 && v->origin[1] == -20 && v->origin[2] == 30);
    vw_volume_free(v);
    v = tr_read(ctx, tu_tmp("org.nrrd"), NULL);
    assert_int_equal(v->dim[0], 3);
    /* LPS x of new voxel n0 = -10 - 1.5 * (2 - n0): -13 at n0 = 0 */
    assert_true(v->origin[0] == -13 && v->origin[1] == -20 && v->origin[2] == 30);
    assert_int_equal(vw_volume_get(v, 2, 0, 0), 7); /* the stored voxel 0 */
    vw_volume_free(v);
    /* identity LPS directions: the origin as written */
    tr_write2(tu_tmp("org2.nrrd"),
              "NRRD0004\ntype: uint8\ndimension: 3\nspace: left-posterior-superior\n"
              "sizes: 2 3 4\nspace directions: (1,0,0) (0,1,0) (0,0,1)\n"
              "space origin: (-1.5,2.25,-100)\nencoding: raw\n\n", data, 24);
    v = tr_read(ctx, tu_tmp("org2.nrrd"), NULL);
    assert_true(v->origin[0] == -1.5 && v->origin[1] == 2.25 && v->origin[2] == -100);
    vw_volume_free(v);
    /* a non-patient space: taken as it is; "nan" (unknown): 0 */
    tr_write2(tu_tmp("org3.nrrd"),
              "NRRD0004\ntype: uint8\ndimension: 3\nspace: 3D-right-handed\nsizes: 2 3 4\n"
              "space directions: (1,0,0) (0,1,0) (0,0,1)\n"
              "space origin: (4,5,6)\nencoding: raw\n\n", data, 24);
    v = tr_read(ctx, tu_tmp("org3.nrrd"), NULL);
    assert_true(v->origin[0] == 4 && v->origin[1] == 5 && v->origin[2] == 6);
    vw_volume_free(v);
    tr_write2(tu_tmp("org4.nrrd"),
              "NRRD0004\ntype: uint8\ndimension: 3\nspace: LPS\nsizes: 2 3 4\n"
              "space directions: (1,0,0) (0,1,0) (0,0,1)\n"
              "space origin: (nan,nan,nan)\nencoding: raw\n\n", data, 24);
    v = tr_read(ctx, tu_tmp("org4.nrrd"), NULL);
    assert_true(v->origin[0] == 0 && v->origin[1] == 0 && v->origin[2] == 0);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* The pyradiomics CT: cross-checked with pynrrd 1.1 (nrrd.read):
 * shape (512, 512, 48) int16, space directions diag(0.5703125, 0.5703125,
 * 5), d[0,0,0] = -997, d[1,2,3] = -995, d[256,256,24] = -843,
 * d[511,511,47] = -968, min -1024, max 3071. */
static void test_lung1(void **state)
{
    (void)state;
    const char *path = tu_shared("lung1_image.nrrd");
    if (!path)
        tu_skip("lung1_image.nrrd not in samples/ (sh scripts/fetch-samples.sh)");
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = tr_read(ctx, path, NULL);
    assert_int_equal(v->type, VW_I16);
    assert_int_equal(v->dim[0], 512);
    assert_int_equal(v->dim[1], 512);
    assert_int_equal(v->dim[2], 48);
    assert_true(v->spacing[0] == 0.5703125 && v->spacing[1] == 0.5703125 &&
                v->spacing[2] == 5);
    /* not assert_int_equal: it converts the double to uintmax_t, undefined
     * for a negative value (x86 wraps it, ARM and s390x give 0) */
    assert_float_equal(vw_volume_get(v, 0, 0, 0), -997, 0);
    assert_float_equal(vw_volume_get(v, 1, 2, 3), -995, 0);
    assert_float_equal(vw_volume_get(v, 256, 256, 24), -843, 0);
    assert_float_equal(vw_volume_get(v, 511, 511, 47), -968, 0);
    vw_stats st;
    assert_int_equal(vw_volume_stats(ctx, v, &st), VW_OK);
    assert_true(st.min == -1024 && st.max == 3071);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static const char good_head[] = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\n"
                                "encoding: raw\n\n";

static void bad_header(const char *hdr, int status, const char *what)
{
    unsigned char data[64] = { 0 };
    tr_write2(tu_tmp("bad.nrrd"), hdr, data, sizeof data);
    tr_fails(tu_tmp("bad.nrrd"), NULL, status, what);
}

static void test_bad_headers(void **state)
{
    (void)state;
    bad_header("NRRX0004\ntype: uint8\n\n", VW_ERR_FORMAT, "magic");
    bad_header("NRRD0004\ntype: quaternion\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n",
               VW_ERR_FORMAT, "unknown type 'quaternion'");
    bad_header("NRRD0004\ntype: int64\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n",
               VW_ERR_UNSUPPORTED, "int64");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 0 2\nencoding: raw\n\n",
               VW_ERR_FORMAT, "size 0");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 -2 2\nencoding: raw\n\n",
               VW_ERR_FORMAT, "'-2'");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2\nencoding: raw\n\n",
               VW_ERR_FORMAT, "sizes lists 2");
    /* each size fits a 32-bit size_t, the product overflows a 64-bit one */
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 4294967295 4294967295 2\n"
               "encoding: raw\n\n", VW_ERR_LIMIT, "overflow");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\n\n", VW_ERR_FORMAT,
               "encoding: missing");
    bad_header("NRRD0004\ntype: short\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n\n",
               VW_ERR_FORMAT, "endian: missing");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: bzip2\n\n",
               VW_ERR_UNSUPPORTED, "bzip2");
    bad_header("NRRD0004\ntype: uint8\ndimension: 4\nsizes: 2 2 2 2\nencoding: raw\n\n",
               VW_ERR_UNSUPPORTED, "more than 3 axes");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
               "data file: LIST\n\n", VW_ERR_UNSUPPORTED, "multiple data files");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
               "this line has no colon\n\n", VW_ERR_FORMAT, "field: value");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
               "space origin: 1,2,3\n\n", VW_ERR_FORMAT, "space origin: '1,2,3' is not");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
               "space origin: (1,x,3)\n\n", VW_ERR_FORMAT, "space origin: bad vector");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
               "space origin: (1,2,3) (4,5,6)\n\n", VW_ERR_FORMAT, "'(4,5,6)' after the vector");
}

static void test_bad_spacing(void **state)
{
    (void)state;
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nspacings: 1 0 1\n"
               "encoding: raw\n\n", VW_ERR_FORMAT, "spacing of axis 2 is 0");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nspacings: 1 1 -2\n"
               "encoding: raw\n\n", VW_ERR_FORMAT, "axis 3 is -2");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nspacings: nan 1 1\n"
               "encoding: raw\n\n", VW_ERR_FORMAT, "axis 1 is nan");
    bad_header("NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\n"
               "space directions: (1,0,0) (0,0,0) (0,0,1)\nencoding: raw\n\n",
               VW_ERR_FORMAT, "space directions");
    /* --spacing overrides a file's bad spacing */
    unsigned char data[8] = { 0 };
    tr_write2(tu_tmp("sp.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\n"
              "spacings: 0 0 0\nencoding: raw\n\n", data, 8);
    vw_read_opts o;
    vw_read_opts_init(&o);
    o.spacing_set = 1;
    o.spacing[0] = 2, o.spacing[1] = 3, o.spacing[2] = 4;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = tr_read(ctx, tu_tmp("sp.nrrd"), &o);
    assert_true(v->spacing[0] == 2 && v->spacing[1] == 3 && v->spacing[2] == 4);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void test_truncated(void **state)
{
    (void)state;
    unsigned char data[8] = { 0 };
    tr_write2(tu_tmp("short.nrrd"), good_head, data, 7);
    tr_fails(tu_tmp("short.nrrd"), NULL, VW_ERR_FORMAT, "need 8 bytes, found 7");
    /* the header cut in the middle of a line */
    tr_write2(tu_tmp("cut.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsiz", NULL, 0);
    tr_fails(tu_tmp("cut.nrrd"), NULL, VW_ERR_FORMAT, "cut.nrrd");
    tr_write2(tu_tmp("empty.nrrd"), "", NULL, 0);
    tr_fails(tu_tmp("empty.nrrd"), NULL, VW_ERR_FORMAT, "empty.nrrd");
    /* byte skip past the end */
    tr_write2(tu_tmp("skip.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\n"
              "encoding: raw\nbyte skip: 100\n\n", data, 8);
    tr_fails(tu_tmp("skip.nrrd"), NULL, VW_ERR_FORMAT, "byte skip");
}

static void test_missing_data_file(void **state)
{
    (void)state;
    const char *h = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\nencoding: raw\n"
                    "data file: no-such.raw\n";
    tu_write(tu_tmp("miss.nhdr"), h, strlen(h));
    tr_fails(tu_tmp("miss.nhdr"), NULL, VW_ERR_IO, "no-such.raw");
    /* from memory there is no folder to find it in */
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    assert_int_equal(vw_volume_read_mem(ctx, &v, h, strlen(h), "m.nhdr", NULL),
                     VW_ERR_UNSUPPORTED);
    assert_null(v);
    vw_ctx_free(ctx);
}

static void test_corrupt_gzip(void **state)
{
    (void)state;
    unsigned char data[4096];
    for (size_t i = 0; i < sizeof data; i++)
        data[i] = (unsigned char)(i * 7 + i / 13);
    size_t zn;
    unsigned char *z = tr_deflate(data, sizeof data, 1, &zn);
    const char *h = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 16 16 16\nencoding: gzip\n\n";
    z[zn / 2] ^= 0x55;
    tr_write2(tu_tmp("corrupt.nrrd"), h, z, zn);
    tr_fails(tu_tmp("corrupt.nrrd"), NULL, VW_ERR_FORMAT, "corrupt.nrrd");
    z[zn / 2] ^= 0x55;
    tr_write2(tu_tmp("trunc.nrrd"), h, z, zn / 2);
    tr_fails(tu_tmp("trunc.nrrd"), NULL, VW_ERR_FORMAT, "ends early");
    tr_write2(tu_tmp("notgz.nrrd"), h, data, 100);
    tr_fails(tu_tmp("notgz.nrrd"), NULL, VW_ERR_FORMAT, "notgz.nrrd");
    free(z);
}

/* A gzip bomb: a header promising far more than the stream can hold fails
 * before anything is allocated for it; a stream that inflates to more than
 * the header says is never inflated past the promised size. */
static void test_gzip_bomb(void **state)
{
    (void)state;
    size_t n = 1 << 22, zn;
    unsigned char *zeros = calloc(1, n);
    unsigned char *z = tr_deflate(zeros, n, 1, &zn);
    tr_write2(tu_tmp("bomb.nrrd"),
              "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 10000 10000 40\n" /* 32-bit too */
              "encoding: gzip\n\n", z, zn);
    tr_fails(tu_tmp("bomb.nrrd"), NULL, VW_ERR_FORMAT, "cannot hold");
    /* 4 MiB of zeros, header says 8x8x8: only 512 bytes (and one more)
     * come out, and the stream that goes on is refused */
    tr_write2(tu_tmp("more.nrrd"),
              "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8 8 8\nencoding: gzip\n\n", z, zn);
    tr_fails(tu_tmp("more.nrrd"), NULL, VW_ERR_FORMAT,
             "gzip data inflates to more than the 512 bytes the header declares");
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v;
    assert_int_equal(vw_volume_read(ctx, &v, tu_tmp("more.nrrd"), NULL), VW_ERR_FORMAT);
    assert_true(vw_ctx_memory_peak(ctx) < n);
    /* with a byte skip, the declared size is both */
    tr_write2(tu_tmp("more2.nrrd"), "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8 8 8\n"
              "encoding: gzip\nbyte skip: 100\n\n", z, zn);
    tr_fails(tu_tmp("more2.nrrd"), NULL, VW_ERR_FORMAT, "more than the 612 bytes");
    /* exactly the declared size is fine */
    size_t en;
    unsigned char *exact = tr_deflate(zeros, 512, 1, &en);
    tr_write2(tu_tmp("exact.nrrd"),
              "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 8 8 8\nencoding: gzip\n\n", exact,
              en);
    v = tr_read(ctx, tu_tmp("exact.nrrd"), NULL);
    assert_int_equal(vw_volume_count(v), 512);
    vw_volume_free(v);
    free(exact);
    /* and the memory limit holds for a plausible but large promise */
    vw_ctx_set_max_memory(ctx, 1 << 20);
    tr_write2(tu_tmp("lim.nrrd"),
              "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 256 256 64\nencoding: gzip\n\n", z,
              zn);
    assert_int_equal(vw_volume_read(ctx, &v, tu_tmp("lim.nrrd"), NULL), VW_ERR_LIMIT);
    assert_null(v);
    vw_ctx_free(ctx);
    free(z);
    free(zeros);
}

/* The same parser runs on memory buffers (the fuzzing entry point). */
static void test_read_mem(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    char buf[256];
    size_t hl = strlen(good_head);
    memcpy(buf, good_head, hl);
    for (int i = 0; i < 8; i++)
        buf[hl + i] = (char)(i * 3);
    vw_volume *v;
    assert_int_equal(vw_volume_read_mem(ctx, &v, buf, hl + 8, "m.nrrd", NULL), VW_OK);
    assert_int_equal(vw_volume_get(v, 1, 1, 1), 21);
    vw_volume_free(v);
    /* every prefix of it fails cleanly or reads */
    for (size_t n = 0; n < hl + 8; n++) {
        assert_int_not_equal(vw_volume_read_mem(ctx, &v, buf, n, "m.nrrd", NULL), VW_OK);
        assert_null(v);
    }
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

static void test_write_errors(void **state)
{
    (void)state;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *v = tr_pattern(ctx, VW_U8, 2, 2, 2);
    assert_int_equal(vw_volume_write_nrrd(ctx, v, tu_tmp("nodir/x.nrrd"), 0), VW_ERR_IO);
    assert_non_null(strstr(vw_ctx_error(ctx), "nodir/x.nrrd"));
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

/* A raw payload larger than the slab the reader copies out of the file's
 * map at a time (4 MiB, each slab's pages dropped after copying), both
 * byte orders: every voxel arrives, including across slab edges. */
static void test_large_raw_payload(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    size_t n = 181 * 173 * 37; /* u16: 2.3 M voxels, 4.6 MB */
    uint8_t *raw = malloc(2 * n);
    assert_non_null(raw);
    for (int big = 0; big < 2; big++) {
        for (size_t v = 0; v < n; v++) {
            uint16_t x = (uint16_t)(v * 2654435761u >> 7);
            raw[2 * v + big] = (uint8_t)(x & 255);
            raw[2 * v + !big] = (uint8_t)(x >> 8);
        }
        char hdr[256];
        snprintf(hdr, sizeof hdr, "NRRD0004\ntype: uint16\ndimension: 3\nsizes: 181 173 37\n"
                 "endian: %s\nencoding: raw\n\n", big ? "big" : "little");
        tr_write2(tu_tmp("large.nrrd"), hdr, raw, 2 * n);
        vw_volume *v = tr_read(ctx, tu_tmp("large.nrrd"), NULL);
        const uint16_t *d = v->data;
        for (size_t k = 0; k < n; k++)
            if (d[k] != (uint16_t)(k * 2654435761u >> 7))
                fail_msg("voxel %zu: %u", k, d[k]);
        vw_volume_free(v);
    }
    free(raw);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_round_trip_every_type),
        cmocka_unit_test(test_byte_orders_and_encodings),
        cmocka_unit_test(test_detached_and_skips),
        cmocka_unit_test(test_data_file_confined),
        cmocka_unit_test(test_text_and_hex),
        cmocka_unit_test(test_space_directions_and_squeeze),
        cmocka_unit_test(test_space_origin),
        cmocka_unit_test(test_lung1),
        cmocka_unit_test(test_bad_headers),
        cmocka_unit_test(test_bad_spacing),
        cmocka_unit_test(test_truncated),
        cmocka_unit_test(test_missing_data_file),
        cmocka_unit_test(test_corrupt_gzip),
        cmocka_unit_test(test_gzip_bomb),
        cmocka_unit_test(test_read_mem),
        cmocka_unit_test(test_write_errors),
        cmocka_unit_test(test_large_raw_payload),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
