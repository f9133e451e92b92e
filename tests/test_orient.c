/* test_orient.c - the patient frame: every volume whose header gives it is
 * shown in LPS, so one head stored in any frame gives the same voxels and
 * the same images, and the named views mean the same side of the patient
 * for every file. */
#include "tu_read.h"

#include <math.h>

/* ---- frames ---- */

/* The LPS axis (0..2) and sign of a letter. */
static int letter(char c, int *sign)
{
    const char *pos = "LPS", *neg = "RAI";
    for (int b = 0; b < 3; b++) {
        if (c == pos[b] || c == neg[b]) {
            *sign = c == pos[b] ? 1 : -1;
            return b;
        }
    }
    fail_msg("bad letter %c", c);
    return 0;
}

/* The copy of an LPS volume `lps` stored in `frame`: stored voxel i (index
 * i_a along stored axis a, whose letter names LPS axis b) is the LPS voxel
 * at n_b = i_a, or dim - 1 - i_a when the letter is R, A or I.  Spacing
 * goes with the axes; the origin is where the stored voxel 0 lies in LPS:
 * lps's origin moved dim - 1 voxels along each R, A or I axis. */
static vw_volume *store_in(vw_ctx *ctx, const vw_volume *lps, const char *frame)
{
    int b[3], s[3];
    size_t dim[3];
    for (int a = 0; a < 3; a++) {
        b[a] = letter(frame[a], &s[a]);
        dim[a] = lps->dim[b[a]];
    }
    vw_volume *v;
    assert_int_equal(vw_volume_new(ctx, &v, dim, lps->type), VW_OK);
    size_t es = vw_type_size(lps->type), i[3];
    for (i[2] = 0; i[2] < dim[2]; i[2]++)
        for (i[1] = 0; i[1] < dim[1]; i[1]++)
            for (i[0] = 0; i[0] < dim[0]; i[0]++) {
                size_t n[3];
                for (int a = 0; a < 3; a++)
                    n[b[a]] = s[a] > 0 ? i[a] : dim[a] - 1 - i[a];
                size_t src = (n[2] * lps->dim[1] + n[1]) * lps->dim[0] + n[0];
                size_t dst = (i[2] * dim[1] + i[1]) * dim[0] + i[0];
                memcpy((char *)v->data + dst * es, (const char *)lps->data + src * es, es);
            }
    for (int a = 0; a < 3; a++) {
        v->spacing[a] = lps->spacing[b[a]];
        v->origin[b[a]] = lps->origin[b[a]] +
                          (s[a] > 0 ? 0 : (double)(dim[a] - 1) * lps->spacing[b[a]]);
    }
    return v;
}

/* Direction of stored axis a in LPS coordinates, times its spacing. */
static void axis_dir(const char *frame, int a, double len, double d[3])
{
    int s, b = letter(frame[a], &s);
    d[0] = d[1] = d[2] = 0;
    d[b] = s * len;
}

static void put32(unsigned char *p, uint32_t v)
{
    memcpy(p, &v, 4);
}

static void putf(unsigned char *p, float f)
{
    memcpy(p, &f, 4);
}

/* A NIfTI-1 file of u8 `v` stored in `frame` (v is already stored so):
 * the frame as the sform (qform = 0), or as the qform `quat` (b, c, d) with
 * qfac when quat is not NULL (sform = 0). */
static void write_nifti(const char *path, const vw_volume *v, const char *frame,
                        const double *quat, double qfac)
{
    unsigned char h[352];
    memset(h, 0, sizeof h);
    put32(h, 348);
    int16_t dim[8] = { 3, (int16_t)v->dim[0], (int16_t)v->dim[1], (int16_t)v->dim[2], 1, 1, 1,
                       1 };
    memcpy(h + 40, dim, sizeof dim);
    int16_t dt = 2, bitpix = 8;
    memcpy(h + 70, &dt, 2);
    memcpy(h + 72, &bitpix, 2);
    putf(h + 76, (float)qfac);
    for (int a = 0; a < 3; a++)
        putf(h + 80 + 4 * a, (float)v->spacing[a]);
    putf(h + 108, 352);
    putf(h + 112, 1);
    int16_t qcode = quat ? 1 : 0, scode = quat ? 0 : 2;
    memcpy(h + 252, &qcode, 2);
    memcpy(h + 254, &scode, 2);
    /* NIfTI's world is RAS: the origin as qoffset_x/y/z or srow_*[3] */
    const double ras[3] = { -v->origin[0], -v->origin[1], v->origin[2] };
    for (int a = 0; a < 3; a++)
        putf(h + (quat ? 268 + 4 * a : 292 + 16 * a), (float)ras[a]);
    if (quat)
        for (int a = 0; a < 3; a++)
            putf(h + 256 + 4 * a, (float)quat[a]);
    for (int a = 0; a < 3 && !quat; a++) {
        double d[3];
        axis_dir(frame, a, v->spacing[a], d);
        /* NIfTI's world is RAS */
        putf(h + 280 + 4 * a, (float)-d[0]);
        putf(h + 296 + 4 * a, (float)-d[1]);
        putf(h + 312 + 4 * a, (float)d[2]);
    }
    memcpy(h + 344, "n+1", 4);
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(h, 1, sizeof h, fp), sizeof h);
    assert_int_equal(fwrite(v->data, 1, vw_volume_count(v), fp), vw_volume_count(v));
    assert_int_equal(fclose(fp), 0);
}

/* A NRRD file of u8 `v` with space directions for `frame` and its origin,
 * written in the patient space right-anterior-superior (ras) or
 * left-posterior-superior. */
static void write_nrrd(const char *path, const vw_volume *v, const char *frame, int ras)
{
    char hdr[1024], dirs[512] = "";
    double org[3] = { v->origin[0], v->origin[1], v->origin[2] };
    if (ras)
        org[0] = -org[0], org[1] = -org[1];
    for (int a = 0; a < 3; a++) {
        double d[3];
        axis_dir(frame, a, v->spacing[a], d);
        if (ras)
            d[0] = -d[0], d[1] = -d[1];
        snprintf(dirs + strlen(dirs), sizeof dirs - strlen(dirs), " (%.17g,%.17g,%.17g)", d[0],
                 d[1], d[2]);
    }
    snprintf(hdr, sizeof hdr,
             "NRRD0004\ntype: uchar\ndimension: 3\nspace: %s\nsizes: %zu %zu %zu\n"
             "space directions:%s\nspace origin: (%.17g,%.17g,%.17g)\nencoding: raw\n\n",
             ras ? "right-anterior-superior" : "left-posterior-superior", v->dim[0], v->dim[1],
             v->dim[2], dirs, org[0], org[1], org[2]);
    tr_write2(path, hdr, v->data, vw_volume_count(v));
}

/* A MetaImage file of u8 `v` with TransformMatrix for `frame` and its
 * origin as Offset (ITK: LPS). */
static void write_meta(const char *path, const vw_volume *v, const char *frame)
{
    char hdr[1024], m[256] = "";
    for (int a = 0; a < 3; a++) {
        double d[3];
        axis_dir(frame, a, 1, d);
        snprintf(m + strlen(m), sizeof m - strlen(m), " %g %g %g", d[0], d[1], d[2]);
    }
    snprintf(hdr, sizeof hdr,
             "ObjectType = Image\nNDims = 3\nDimSize = %zu %zu %zu\nElementSpacing = %.17g "
             "%.17g %.17g\nTransformMatrix =%s\nOffset = %.17g %.17g %.17g\n"
             "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n", v->dim[0], v->dim[1],
             v->dim[2], v->spacing[0], v->spacing[1], v->spacing[2], m, v->origin[0],
             v->origin[1], v->origin[2]);
    tr_write2(path, hdr, v->data, vw_volume_count(v));
}

/* ch2 as voxwarp shows it (LPS), with unequal spacing so that a lost or
 * unpermuted spacing shows, and an origin off 0 on every axis (exact in
 * the float fields of NIfTI-1, as are the offsets a flip adds). */
static vw_volume *ch2_lps(vw_ctx *ctx)
{
    vw_volume *v = tr_read(ctx, tu_data("ch2.nii.gz"), NULL);
    assert_string_equal(v->orient.stored, "RAS");
    assert_string_equal(v->orient.axes, "LPS");
    v->spacing[0] = 1;
    v->spacing[1] = 1.25;
    v->spacing[2] = 1.5;
    v->origin[0] = -90.5;
    v->origin[1] = 12.25;
    v->origin[2] = -71;
    return v;
}

static void same_volume(const vw_volume *a, const vw_volume *b)
{
    tr_same_voxels(a, b);
    for (int k = 0; k < 3; k++) {
        assert_true(tr_close(a->spacing[k], b->spacing[k], 1e-6));
        if (!tr_close(a->origin[k], b->origin[k], 1e-9))
            fail_msg("origin[%d]: %.17g, expected %.17g", k, a->origin[k], b->origin[k]);
    }
}

/* ---- the library ---- */

/* vw_volume_reorient against an independent forward map, for every kind of
 * frame: flips only (in place), permutations (a copy), a wrapped buffer
 * (left as it was); the origin goes to the new voxel 0. */
static void test_reorient(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    static const char *frames[] = { "LPS", "RAS", "LAS", "RPI", "PIR", "SAL", "ILA", "ASR" };
    for (size_t f = 0; f < sizeof frames / sizeof frames[0]; f++) {
        vw_volume *lps = tr_pattern(ctx, VW_U16, 3, 4, 5);
        lps->origin[0] = 3.5;
        lps->origin[1] = -2;
        lps->origin[2] = 7.25;
        vw_volume *v = store_in(ctx, lps, frames[f]);
        memcpy(v->orient.axes, frames[f], 4);
        assert_int_equal(vw_volume_reorient(v), VW_OK);
        assert_string_equal(v->orient.axes, "LPS");
        same_volume(v, lps);
        assert_int_equal(vw_volume_reorient(v), VW_OK); /* LPS: nothing to do */
        same_volume(v, lps);
        vw_volume_free(v);

        /* over a borrowed buffer: the result is a copy, the buffer unchanged */
        vw_volume *st = store_in(ctx, lps, frames[f]);
        size_t bytes = vw_volume_count(st) * 2;
        uint16_t *buf = malloc(bytes), *keep = malloc(bytes);
        memcpy(buf, st->data, bytes);
        memcpy(keep, st->data, bytes);
        vw_volume *w;
        assert_int_equal(vw_volume_wrap(ctx, &w, st->dim, VW_U16, buf, bytes), VW_OK);
        memcpy(w->spacing, st->spacing, sizeof w->spacing);
        memcpy(w->origin, st->origin, sizeof w->origin);
        memcpy(w->orient.axes, frames[f], 4);
        assert_int_equal(vw_volume_reorient(w), VW_OK);
        same_volume(w, lps);
        assert_memory_equal(buf, keep, bytes);
        assert_int_equal(w->owned, strcmp(frames[f], "LPS") != 0);
        vw_volume_free(w);
        free(buf);
        free(keep);
        vw_volume_free(st);
        vw_volume_free(lps);
    }
    vw_volume *v = tr_pattern(ctx, VW_U8, 2, 2, 2);
    memcpy(v->orient.axes, "RLS", 4);
    assert_int_equal(vw_volume_reorient(v), VW_ERR_ARG);
    assert_non_null(strstr(vw_ctx_error(ctx), "RLS"));
    vw_volume_free(v);
    tu_ctx_done(ctx);
}

/* The same head stored RAS, LAS, LPS and with permuted axes, as NIfTI
 * (sform, qform), NRRD (RAS and LPS spaces) and MetaImage: every copy
 * reads as the same LPS voxels and spacing; with file_order the voxels
 * stay as stored and the frame is reported. */
static void test_ch2_frames(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_ctx_set_warning_handler(ctx, NULL, NULL);
    vw_volume *lps = ch2_lps(ctx);
    static const char *frames[] = { "RAS", "LAS", "LPS", "PIR", "SRA" };
    for (size_t f = 0; f < sizeof frames / sizeof frames[0]; f++) {
        vw_volume *st = store_in(ctx, lps, frames[f]);
        for (int k = 0; k < 4; k++) {
            char name[64];
            snprintf(name, sizeof name, "ch2-%s.%s", frames[f], k == 0 ? "nii" : k == 3 ? "mha"
                                                                                        : "nrrd");
            const char *path = tu_tmp(name);
            if (k == 0)
                write_nifti(path, st, frames[f], NULL, 1);
            else if (k == 3)
                write_meta(path, st, frames[f]);
            else
                write_nrrd(path, st, frames[f], k == 1);
            vw_volume *v = tr_read(ctx, path, NULL);
            assert_string_equal(v->orient.stored, frames[f]);
            assert_string_equal(v->orient.axes, "LPS");
            assert_true(v->orient.oblique == 0);
            same_volume(v, lps);
            vw_volume_free(v);

            vw_read_opts o;
            vw_read_opts_init(&o);
            o.file_order = 1;
            v = tr_read(ctx, path, &o);
            assert_string_equal(v->orient.axes, frames[f]);
            same_volume(v, st);
            vw_volume_free(v);
        }
        vw_volume_free(st);
    }
    /* the qform: identity = RAS; 180 degrees about z (b, c, d = 0, 0, 1) =
     * LPS; qfac -1 turns the third axis: LPI */
    static const struct { double q[3], qfac; const char *frame; } qforms[] = {
        { { 0, 0, 0 }, 1, "RAS" }, { { 0, 0, 1 }, 1, "LPS" }, { { 0, 0, 1 }, -1, "LPI" },
        { { 0, 0, 0 }, 0, "RAS" },
    };
    for (size_t q = 0; q < sizeof qforms / sizeof qforms[0]; q++) {
        vw_volume *st = store_in(ctx, lps, qforms[q].frame);
        const char *path = tu_tmp("ch2-qform.nii");
        write_nifti(path, st, qforms[q].frame, qforms[q].q, qforms[q].qfac);
        vw_volume *v = tr_read(ctx, path, NULL);
        assert_string_equal(v->orient.stored, qforms[q].frame);
        assert_string_equal(v->orient.source, "NIfTI qform");
        same_volume(v, lps);
        vw_volume_free(v);
        vw_volume_free(st);
    }
    vw_volume_free(lps);
    tu_ctx_done(ctx);
}

/* Files that give no frame keep their index order, byte for byte: a NIfTI
 * with both codes 0, a NRRD in scanner-xyz space, MetaImage without a
 * matrix; MetaImage's AnatomicalOrientation alone is read in ITK's sense. */
static void test_no_frame(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *st = tr_pattern(ctx, VW_U8, 3, 4, 5);
    const char *path = tu_tmp("noframe.nii");
    write_nifti(path, st, "RAS", (const double[3]){ 0, 0, 1 }, 1);
    /* qform_code 0: the quaternion is not a frame */
    FILE *fp = fopen(path, "r+b");
    int16_t zero = 0;
    fseek(fp, 252, SEEK_SET);
    fwrite(&zero, 2, 1, fp);
    fclose(fp);
    /* the stored frame each file gives ("" none) and whether its voxels
     * stay as stored (3 x 4 x 5 bytes follow each header) */
    static const struct { const char *name, *hdr, *stored; } files[] = {
        { "noframe.nii", NULL, "" },
        { "noframe.nrrd", "NRRD0004\ntype: uchar\ndimension: 3\nspace: scanner-xyz\n"
          "sizes: 3 4 5\nspace directions: (-1,0,0) (0,-1,0) (0,0,1)\nencoding: raw\n\n", "" },
        { "noframe.mha", "NDims = 3\nDimSize = 3 4 5\nElementType = MET_UCHAR\n"
          "ElementDataFile = LOCAL\n", "" },
        /* ITK's "RAI" (from right, from anterior, from inferior) is LPS */
        { "rai.mha", "NDims = 3\nDimSize = 3 4 5\nAnatomicalOrientation = RAI\n"
          "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n", "LPS" },
        { "ras.mha", "NDims = 3\nDimSize = 3 4 5\nAnatomicalOrientation = RAS\n"
          "ElementType = MET_UCHAR\nElementDataFile = LOCAL\n", "LPI" },
    };
    for (size_t f = 0; f < sizeof files / sizeof files[0]; f++) {
        if (files[f].hdr)
            tr_write2(path = tu_tmp(files[f].name), files[f].hdr, st->data, 60);
        vw_volume *v = tr_read(ctx, path, NULL);
        assert_string_equal(v->orient.stored, files[f].stored);
        if (strcmp(files[f].stored, "LPI"))
            tr_same_voxels(v, st);
        vw_volume_free(v);
    }
    vw_volume_free(st);
    tu_ctx_done(ctx);
}

/* An oblique frame (axes turned 20 degrees about z) goes to the nearest
 * anatomical frame, unrotated, with a warning that names the file and
 * the angle; a degenerate one (two axes along x) is no frame. */
static void test_oblique(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    tr_warnings w = { 0 };
    vw_ctx_set_warning_handler(ctx, tr_warn, &w);
    vw_volume *lps = tr_pattern(ctx, VW_U8, 3, 4, 5);
    vw_volume *st = store_in(ctx, lps, "RAS");
    double c = cos(20 * M_PI / 180), s = sin(20 * M_PI / 180);
    char hdr[512];
    /* in RAS space: axis 0 toward -x (right in LPS... written RAS: +x = right) */
    snprintf(hdr, sizeof hdr, "NRRD0004\ntype: uchar\ndimension: 3\n"
             "space: right-anterior-superior\nsizes: 3 4 5\nspace directions: (%.17g,%.17g,0) "
             "(%.17g,%.17g,0) (0,0,1)\nspace origin: (1,2,3)\nencoding: raw\n\n", c, s, -s,
             c);
    const char *path = tu_tmp("oblique.nrrd");
    tr_write2(path, hdr, st->data, 60);
    vw_volume *v = tr_read(ctx, path, NULL);
    assert_int_equal(w.count, 1);
    assert_non_null(strstr(w.last, "oblique.nrrd"));
    assert_non_null(strstr(w.last, "oblique"));
    assert_non_null(strstr(w.last, "20 degrees"));
    assert_string_equal(v->orient.stored, "RAS");
    assert_true(fabs(v->orient.oblique - 20) < 1e-6);
    tr_same_voxels(v, lps);
    /* the rotation is dropped about the stored voxel 0, at LPS (-1, -2, 3):
     * the new voxel 0 (stored (2, 3, 0)) is 2 and 3 unit voxels along -x
     * and -y from it */
    assert_true(tr_close(v->origin[0], -3, 1e-12) && tr_close(v->origin[1], -5, 1e-12) &&
                v->origin[2] == 3);
    vw_volume_free(v);

    snprintf(hdr, sizeof hdr, "NRRD0004\ntype: uchar\ndimension: 3\nspace: RAS\nsizes: 3 4 5\n"
             "space directions: (1,0,0) (1,0.1,0) (0,0,1)\nencoding: raw\n\n");
    path = tu_tmp("degenerate.nrrd");
    tr_write2(path, hdr, st->data, 60);
    v = tr_read(ctx, path, NULL);
    assert_string_equal(v->orient.axes, "");
    tr_same_voxels(v, st);
    assert_int_equal(w.count, 2);
    assert_non_null(strstr(w.last, "degenerate.nrrd: space directions are not axis-aligned"));
    vw_volume_free(v);
    vw_volume_free(st);
    vw_volume_free(lps);
    tu_ctx_done(ctx);
}

/* ---- the tool ---- */

static void same_file(const char *a, const char *b)
{
    size_t na, nb;
    unsigned char *pa = tu_slurp(a, &na), *pb = tu_slurp(b, &nb);
    if (na != nb || memcmp(pa, pb, na))
        fail_msg("%s and %s differ", a, b);
    free(pa);
    free(pb);
}

/* The same head stored RAS (ch2 itself), LPS and permuted renders to the
 * same bytes, by default and in every named view; info reports each
 * frame in text and JSON. */
static void test_cli_same_image(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    vw_volume *lps = tr_read(ctx, tu_data("ch2.nii.gz"), NULL);
    static const char *frames[] = { "LPS", "LAS", "PIR" };
    char paths[3][512];
    for (int f = 0; f < 3; f++) {
        vw_volume *st = store_in(ctx, lps, frames[f]);
        char name[64];
        snprintf(name, sizeof name, "head-%s.%s", frames[f], f == 0 ? "nrrd" : "nii");
        snprintf(paths[f], sizeof paths[f], "%s", tu_tmp(name));
        if (f == 0)
            write_nrrd(paths[f], st, frames[f], 0);
        else
            write_nifti(paths[f], st, frames[f], NULL, 1);
        vw_volume_free(st);
    }
    vw_volume_free(lps);
    char ref[512], out[512];
    static const char *views[] = { "", "--view anterior", "--view left --elevation 20",
                                   "--view superior --azimuth 10" };
    for (int k = 0; k < 4; k++) {
        snprintf(ref, sizeof ref, "%s", tu_tmp("ref.png"));
        assert_int_equal(tu_run(NULL, NULL, "render '%s' --preset mri-head --size 48 %s -o '%s'",
                                tu_data("ch2.nii.gz"), views[k], ref), 0);
        for (int f = 0; f < 3; f++) {
            snprintf(out, sizeof out, "%s", tu_tmp("copy.png"));
            assert_int_equal(tu_run(NULL, NULL, "render '%s' --preset mri-head --size 48 %s "
                                    "-o '%s'", paths[f], views[k], out), 0);
            same_file(ref, out);
        }
    }
    /* the default view is the anterior one, and the posterior one differs */
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --preset mri-head --size 48 -o '%s'",
                            tu_data("ch2.nii.gz"), ref), 0);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --preset mri-head --size 48 --view "
                            "anterior -o '%s'", paths[1], out), 0);
    same_file(ref, out);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --preset mri-head --size 48 --view "
                            "posterior -o '%s'", paths[1], out), 0);
    size_t na, nb;
    unsigned char *pa = tu_slurp(ref, &na), *pb = tu_slurp(out, &nb);
    assert_true(na != nb || memcmp(pa, pb, na) != 0);
    free(pa);
    free(pb);

    char *text = NULL;
    assert_int_equal(tu_run(&text, NULL, "info '%s'", tu_data("ch2.nii.gz")), 0);
    assert_non_null(strstr(text, "orientation: RAS (NIfTI sform), reordered to LPS"));
    free(text);
    assert_int_equal(tu_run(&text, NULL, "info '%s'", paths[2]), 0);
    assert_non_null(strstr(text, "orientation: PIR (NIfTI sform), reordered to LPS"));
    assert_non_null(strstr(text, "dimensions:  181 x 217 x 181"));
    free(text);
    assert_int_equal(tu_run(&text, NULL, "info '%s'", paths[0]), 0);
    assert_non_null(strstr(text, "orientation: LPS (NRRD space directions), shown as LPS"));
    free(text);
    assert_int_equal(tu_run(&text, NULL, "info '%s' --json", paths[2]), 0);
    assert_non_null(strstr(text, "\"patient_frame\": {\"stored\": \"PIR\", \"shown\": \"LPS\", "
                                 "\"source\": \"NIfTI sform\", \"oblique_degrees\": 0}"));
    free(text);
    assert_int_equal(tu_run(&text, NULL, "info '%s' --json", tu_data("brainsmall.den")), 0);
    assert_non_null(strstr(text, "\"patient_frame\": null"));
    free(text);
    assert_int_equal(tu_run(&text, NULL, "info '%s'", tu_data("brainsmall.den")), 0);
    assert_non_null(strstr(text, "orientation: none"));
    free(text);
    tu_ctx_done(ctx);
}

/* Where the bright pixels of a PNG are, relative to the image center, in
 * pixels (x right, y up). */
static void centroid(const char *png, double *x, double *y)
{
    vw_ctx *ctx = tu_ctx_new();
    vw_image *img;
    assert_int_equal(vw_png_read(ctx, &img, png), VW_OK);
    double sx = 0, sy = 0, n = 0;
    for (int v = 0; v < img->height; v++)
        for (int u = 0; u < img->width; u++) {
            const uint8_t *p = (const uint8_t *)img->data + v * img->stride + u * img->channels;
            if (p[0] > 20) {
                sx += u + 0.5;
                sy += v + 0.5;
                n++;
            }
        }
    assert_true(n > 10);
    *x = sx / n - 0.5 * img->width;
    *y = 0.5 * img->height - sy / n;
    vw_image_free(img);
    tu_ctx_done(ctx);
}

/* A "nose": a bright block at the left, anterior, superior side of a dim
 * head, stored LPS (NRRD) and RAS (NIfTI).  Each named view must show it
 * where that side of the patient is: e.g. anterior = facing the patient,
 * so the patient's left is on the right; superior = from above with the
 * face up, the patient's right on the right. */
static void test_cli_named_views(void **state)
{
    (void)state;
    vw_ctx *ctx = tu_ctx_new();
    size_t dim[3] = { 32, 32, 32 };
    vw_volume *lps;
    assert_int_equal(vw_volume_new(ctx, &lps, dim, VW_U8), VW_OK);
    uint8_t *d = lps->data;
    for (size_t k = 0; k < 32; k++)
        for (size_t j = 0; j < 32; j++)
            for (size_t i = 0; i < 32; i++) {
                double r = sqrt((i - 15.5) * (i - 15.5) + (j - 15.5) * (j - 15.5) +
                                (k - 15.5) * (k - 15.5));
                uint8_t val = r < 12 ? 60 : 0;
                /* left: +x; anterior: -y; superior: +z */
                if (i >= 20 && i < 24 && j >= 2 && j < 6 && k >= 20 && k < 26)
                    val = 200;
                d[(k * 32 + j) * 32 + i] = val;
            }
    char lpsfile[512], rasfile[512];
    snprintf(lpsfile, sizeof lpsfile, "%s", tu_tmp("nose-lps.nrrd"));
    write_nrrd(lpsfile, lps, "LPS", 1);
    vw_volume *ras = store_in(ctx, lps, "RAS");
    snprintf(rasfile, sizeof rasfile, "%s", tu_tmp("nose-ras.nii"));
    write_nifti(rasfile, ras, "RAS", NULL, 1);
    vw_volume_free(ras);
    vw_volume_free(lps);

    /* block center minus volume center, voxels: x (left) +6.5, y
     * (anterior) 11.5 toward -y, z (superior) +7.5 */
    static const struct { const char *view; double x, y; } want[] = {
        { "anterior", 6.5, 7.5 },   { "posterior", -6.5, 7.5 }, { "left", -11.5, 7.5 },
        { "right", 11.5, 7.5 },     { "superior", -6.5, 11.5 }, { "inferior", 6.5, 11.5 },
    };
    double scale = 64 / (2 * 0.5 * sqrt(3.0) * 31); /* pixels per voxel at zoom 1 */
    char png[512], png2[512];
    snprintf(png, sizeof png, "%s", tu_tmp("nose.png"));
    snprintf(png2, sizeof png2, "%s", tu_tmp("nose2.png"));
    for (size_t n = 0; n < sizeof want / sizeof want[0]; n++) {
        assert_int_equal(tu_run(NULL, NULL, "render '%s' --window 0,255 --iso 150:1:1 --size 64 "
                                "--view %s -o '%s'", rasfile, want[n].view, png), 0);
        assert_int_equal(tu_run(NULL, NULL, "render '%s' --window 0,255 --iso 150:1:1 --size 64 "
                                "--view %s -o '%s'", lpsfile, want[n].view, png2), 0);
        same_file(png, png2);
        double x, y;
        centroid(png, &x, &y);
        if (fabs(x - want[n].x * scale) > 2 || fabs(y - want[n].y * scale) > 2)
            fail_msg("--view %s: the nose is at %.1f, %.1f pixels, expected %.1f, %.1f",
                     want[n].view, x, y, want[n].x * scale, want[n].y * scale);
    }
    /* --azimuth turns from the named view: left = anterior + 90 */
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --window 0,255 --iso 150:1:1 --size 64 "
                            "--azimuth 90 -o '%s'", rasfile, png), 0);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --window 0,255 --iso 150:1:1 --size 64 "
                            "--azimuth 45 --view posterior --azimuth -90 -o '%s'", rasfile,
                            png2), 0);
    same_file(png, png2);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --window 0,255 --iso 150:1:1 --size 64 "
                            "--view right --azimuth 180 -o '%s'", rasfile, png2), 0);
    same_file(png, png2);

    char *err = NULL;
    assert_int_equal(tu_run(NULL, &err, "render '%s' --view front -o '%s'", rasfile, png), 2);
    assert_non_null(strstr(err, "--view 'front'"));
    free(err);
    assert_int_equal(tu_run(NULL, &err, "render '%s' --view left --up +z -o '%s'", rasfile, png),
                     2);
    assert_non_null(strstr(err, "--view and --up"));
    free(err);
    tu_ctx_done(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_reorient),        cmocka_unit_test(test_ch2_frames),
        cmocka_unit_test(test_no_frame),        cmocka_unit_test(test_oblique),
        cmocka_unit_test(test_cli_same_image),  cmocka_unit_test(test_cli_named_views),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
