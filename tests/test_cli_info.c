/* test_cli_info.c - voxwarp info. */
#include "testutil.h"


#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* A strict little JSON syntax checker: returns the end of one value, or
 * NULL if the text is not JSON. */
static const char *json_value(const char *p);

static const char *ws(const char *p)
{
    while (*p == ' ' || *p == '\n' || *p == '\t' || *p == '\r')
        p++;
    return p;
}

static const char *json_string(const char *p)
{
    if (*p++ != '"')
        return NULL;
    for (; *p != '"'; p++) {
        if (!*p || (unsigned char)*p < 0x20)
            return NULL;
        if (*p == '\\' && !*++p)
            return NULL;
    }
    return p + 1;
}

static const char *json_number(const char *p)
{
    char *end;
    if (*p != '-' && !isdigit((unsigned char)*p))
        return NULL;
    strtod(p, &end);
    return end == p ? NULL : end;
}

static const char *json_list(const char *p, char close, int object)
{
    p = ws(p + 1);
    if (*p == close)
        return p + 1;
    for (;;) {
        if (object) {
            if (!(p = json_string(ws(p))))
                return NULL;
            p = ws(p);
            if (*p++ != ':')
                return NULL;
        }
        if (!(p = json_value(p)))
            return NULL;
        p = ws(p);
        if (*p == close)
            return p + 1;
        if (*p++ != ',')
            return NULL;
    }
}

static const char *json_value(const char *p)
{
    p = ws(p);
    if (*p == '{')
        return json_list(p, '}', 1);
    if (*p == '[')
        return json_list(p, ']', 0);
    if (*p == '"')
        return json_string(p);
    if (strncmp(p, "null", 4) == 0 || strncmp(p, "true", 4) == 0)
        return p + 4;
    if (strncmp(p, "false", 5) == 0)
        return p + 5;
    return json_number(p);
}

static int is_json(const char *s)
{
    const char *e = json_value(s);
    return e && *ws(e) == 0 && *ws(s) == '{';
}

static void test_text_output(void **state)
{
    (void)state;
    char *out, *err;
    assert_int_equal(tu_run(&out, &err, "info %s", tu_data("brainsmall.den")), 0);
    assert_non_null(strstr(out, "format:      den"));
    assert_non_null(strstr(out, "128 x 128 x 84"));
    assert_non_null(strstr(out, "type:        u8"));
    assert_non_null(strstr(out, "min / max:   0 / 202"));
    assert_non_null(strstr(out, "percentiles: 1%:"));
    assert_string_equal(err, "");
    free(out);
    free(err);
}

/* --json: one parseable object; values as the readers give them (5i55:
 * x,y,z 6x8x10 after the MAPC/MAPR permutation, spacing 0.4375 along y). */
static void test_json(void **state)
{
    (void)state;
    char *out, *err;
    assert_int_equal(tu_run(&out, &err, "info --json %s", tu_data("5i55_tiny.ccp4")), 0);
    assert_true(is_json(out));
    assert_non_null(strstr(out, "\"format\": \"mrc\""));
    assert_non_null(strstr(out, "\"dims\": [6, 8, 10]"));
    assert_non_null(strstr(out, "\"type\": \"f32\""));
    assert_non_null(strstr(out, ", 0.4375, "));
    assert_non_null(strstr(out, "\"voxels\": 480"));
    assert_non_null(strstr(out, "\"orientation\": \"MAPC/MAPR/MAPS 2 1 3"));
    static const char *keys[] = { "input", "spacing", "extent", "origin", "min", "max", "mean", "p1",
                                  "p50", "p99" };
    for (size_t k = 0; k < sizeof keys / sizeof keys[0]; k++) {
        char q[32];
        snprintf(q, sizeof q, "\"%s\": ", keys[k]);
        assert_non_null(strstr(out, q));
    }
    assert_non_null(strstr(err, "warning: 5i55_tiny.ccp4: the cell is not orthogonal"));
    assert_false(is_json("{\"a\": [1, 2,]}")); /* the checker can fail */
    free(out);
    free(err);
}

/* The origin, text and JSON: where voxel 0 lies after reordering to LPS
 * (a RAS file's space origin (10, 20, 30) is LPS (-10, -20, 30); its
 * axis 1 runs toward the right, so voxel 0 is 2 voxels of 1.5 further
 * right); 0 for a format without one. */
static void test_origin(void **state)
{
    (void)state;
    static const char hdr[] = "NRRD0004\ntype: uint8\ndimension: 3\nspace: RAS\n"
                              "sizes: 2 3 4\nspace directions: (0,-0.5,0) (1.5,0,0) (0,0,2)\n"
                              "space origin: (10,20,30)\nencoding: raw\n\n";
    unsigned char file[sizeof hdr - 1 + 24] = { 0 };
    memcpy(file, hdr, sizeof hdr - 1);
    tu_write(tu_tmp("origin.nrrd"), file, sizeof file);
    char *out;
    assert_int_equal(tu_run(&out, NULL, "info %s", tu_tmp("origin.nrrd")), 0);
    assert_non_null(strstr(out, "\norigin:      -13, -20, 30\n"));
    free(out);
    assert_int_equal(tu_run(&out, NULL, "info --json %s", tu_tmp("origin.nrrd")), 0);
    assert_true(is_json(out));
    assert_non_null(strstr(out, "\"extent\": [4.5, 1, 8], \"origin\": [-13, -20, 30], "));
    free(out);
    assert_int_equal(tu_run(&out, NULL, "info %s", tu_data("brainsmall.den")), 0);
    assert_non_null(strstr(out, "\norigin:      0, 0, 0\n"));
    free(out);
}

/* Input options: --raw with --spacing, --format forcing a reader. */
static void test_input_options(void **state)
{
    (void)state;
    unsigned char d[4 + 24];
    for (int i = 0; i < 28; i++)
        d[i] = (unsigned char)i;
    tu_write(tu_tmp("v.bin"), d, sizeof d);
    char *out;
    assert_int_equal(tu_run(&out, NULL, "info --json --raw 2,3,2:u16:big:4 --spacing 1,2,3 %s",
                            tu_tmp("v.bin")), 0);
    assert_true(is_json(out));
    assert_non_null(strstr(out, "\"dims\": [2, 3, 2]"));
    assert_non_null(strstr(out, "\"type\": \"u16\""));
    assert_non_null(strstr(out, "\"spacing\": [1, 2, 3]"));
    assert_non_null(strstr(out, "\"extent\": [2, 6, 6]"));
    /* big-endian u16 from bytes 4,5 .. 26,27: min 0x0405, max 0x1a1b */
    assert_non_null(strstr(out, "\"min\": 1029,"));
    assert_non_null(strstr(out, "\"max\": 6683,"));
    free(out);
    char *err;
    assert_int_equal(tu_run(NULL, &err, "info --format nrrd %s", tu_data("brainsmall.den")), 1);
    assert_non_null(strstr(err, "voxwarp info: reading brainsmall.den: not a NRRD file"));
    free(err);
}

static void test_exit_codes(void **state)
{
    (void)state;
    char *err, *out;
    assert_int_equal(tu_run(NULL, &err, "info %s", tu_tmp("missing.nrrd")), 1);
    assert_non_null(strstr(err, "voxwarp info: reading"));
    assert_non_null(strstr(err, "missing.nrrd"));
    free(err);
    tu_write(tu_tmp("junk.nrrd"), "NRRD0004\ntype: bogus\n\n", 22);
    assert_int_equal(tu_run(NULL, &err, "info %s", tu_tmp("junk.nrrd")), 1);
    assert_non_null(strstr(err, "unknown type 'bogus'"));
    free(err);
    assert_int_equal(tu_run(NULL, &err, "info"), 2);
    assert_non_null(strstr(err, "expected one FILE"));
    free(err);
    assert_int_equal(tu_run(NULL, NULL, "info a b"), 2);
    assert_int_equal(tu_run(NULL, &err, "info --bogus x"), 2);
    assert_non_null(strstr(err, "--bogus"));
    free(err);
    assert_int_equal(tu_run(NULL, &err, "info --raw 2,2:u8 x"), 2);
    assert_non_null(strstr(err, "voxwarp info: --raw"));
    free(err);
    assert_int_equal(tu_run(NULL, NULL, "info --spacing 1,0,1 x"), 2);
    assert_int_equal(tu_run(NULL, NULL, "info --spacing 1,1 x"), 2);
    assert_int_equal(tu_run(&out, NULL, "info --help"), 0);
    assert_non_null(strstr(out, "Examples"));
    assert_non_null(strstr(out, "--raw"));
    free(out);
}

/* --format with a name no reader has is a usage error (exit 2) before the
 * file is opened, listing every name and alias --format accepts. */
static void test_format_bogus(void **state)
{
    (void)state;
    char *err;
    assert_int_equal(tu_run(NULL, &err, "info --format bogus %s", tu_tmp("missing.nrrd")), 2);
    assert_non_null(strstr(err, "voxwarp info: --format 'bogus': unknown format (known: "));
    /* the library's list (test_read_formats checks that it holds every
     * name and alias) */
    char list[512], want[600];
    vw_format_list(list, sizeof list);
    snprintf(want, sizeof want, "(known: %s)\n", list);
    assert_non_null(strstr(err, want));
    static const char *names[] = { "stack", "dicom", "tiff", "vdb", "multipage", "raw" };
    for (size_t k = 0; k < sizeof names / sizeof names[0]; k++)
        assert_non_null(strstr(err, names[k]));
    free(err);
    char den[512];
    snprintf(den, sizeof den, "%s", tu_data("brainsmall.den"));
    assert_int_equal(tu_run(NULL, &err, "render %s --format multipag -o %s", den,
                            tu_tmp("x.png")), 2);
    assert_non_null(strstr(err, "voxwarp render: --format 'multipag': unknown format"));
    free(err);
}

/* The format `info` prints is a name --format takes, and forcing it reads
 * the same volume: for every format this build reads from the test data
 * (OpenVDB only with OpenImageIO) and a PNG slice folder. */
static void test_info_format_accepted(void **state)
{
    (void)state;
    /* tu_data, tu_tmp and tu_mkdir share one buffer: copy each path */
    char dir[512], path[600], files[6][512];
    snprintf(dir, sizeof dir, "%s", tu_mkdir("slices"));
    for (int k = 1; k <= 2; k++) {
        snprintf(path, sizeof path, "%s/s%d.png", dir, k);
        char den[512];
        snprintf(den, sizeof den, "%s", tu_data("brainsmall.den"));
        assert_int_equal(tu_run(NULL, NULL, "render %s --size 8 -o %s", den, path), 0);
    }
    snprintf(files[0], sizeof files[0], "%s", tu_tmp("p.nrrd"));
    assert_int_equal(tu_run(NULL, NULL, "phantom sphere --size 8 -o %s", files[0]), 0);
    static const char *data[] = { "brainsmall.den", "ch2.nii.gz", "1C3W_10.mrc", "tiny.vdb" };
    for (size_t f = 0; f < 4; f++)
        snprintf(files[f + 1], sizeof files[f + 1], "%s", tu_data(data[f]));
    snprintf(files[5], sizeof files[5], "%s", dir);
    int read = 0;
    for (size_t f = 0; f < 6; f++) {
        char *out, *out2;
        if (tu_run(&out, NULL, "info --json %s", files[f]) != 0) {
            /* only OpenVDB may be missing (a build without OpenImageIO) */
            assert_non_null(strstr(files[f], ".vdb"));
            free(out);
            continue;
        }
        read++;
        const char *p = strstr(out, "\"format\": \"");
        assert_non_null(p);
        char fmt[32];
        size_t n = strcspn(p + 11, "\"");
        assert_true(n < sizeof fmt);
        memcpy(fmt, p + 11, n);
        fmt[n] = 0;
        assert_int_equal(tu_run(&out2, NULL, "info --json --format %s %s", fmt, files[f]), 0);
        assert_string_equal(out, out2);
        free(out);
        free(out2);
    }
    assert_true(read >= 5);
}

/* Every command's --json: one object on one line that starts with its
 * command's name, and the same key for the same thing ("input", "output",
 * "dims", "width", "height", "channels", "timings", "total_seconds"). */
static void test_every_command_json(void **state)
{
    (void)state;
    char vol[512], vwc[512], png[512], frames[512];
    snprintf(vol, sizeof vol, "%s", tu_tmp("j.nrrd"));
    snprintf(vwc, sizeof vwc, "%s", tu_tmp("j.vwc"));
    snprintf(png, sizeof png, "%s", tu_tmp("j.png"));
    snprintf(frames, sizeof frames, "%s", tu_tmp("j_%d.png"));
    struct {
        const char *cmd;
        char args[2048];
        const char *keys[8];
    } runs[] = {
        { "phantom", "", { "\"output\": ", "\"dims\": [8, 8, 8]" } },
        { "version", "--json", { "\"version\": \"" VW_VERSION_STRING "\"" } },
        { "info", "", { "\"input\": ", "\"dims\": [8, 8, 8]" } },
        { "prep", "", { "\"input\": ", "\"output\": ", "\"dims\": [8, 8, 8]",
                        "\"channels\": 1", "\"timings\": {\"load\": ", "\"total_seconds\": " } },
        { "info", "", { "\"input\": ", "\"dims\": [8, 8, 8]", "\"channels\": 1" } },
        { "render", "", { "\"input\": ", "\"output\": ", "\"width\": 16", "\"height\": 16",
                          "\"channels\": 1", "\"timings\": {\"load\": ", "\"total_seconds\": " } },
        { "rotate", "", { "\"input\": ", "\"output\": ", "\"width\": 16", "\"height\": 16",
                          "\"channels\": 1", "\"timings\": {\"load\": ", "\"total_seconds\": " } },
        { "compare", "", { "\"inputs\": [", "\"psnr\": null" } },
    };
    snprintf(runs[0].args, sizeof runs[0].args, "ml --size 8 -o '%s' --json", vol);
    snprintf(runs[2].args, sizeof runs[2].args, "'%s' --json", vol);
    snprintf(runs[3].args, sizeof runs[3].args, "'%s' -o '%s' --json", vol, vwc);
    snprintf(runs[4].args, sizeof runs[4].args, "'%s' --json", vwc);
    snprintf(runs[5].args, sizeof runs[5].args, "'%s' --size 16 -o '%s' --json", vwc, png);
    snprintf(runs[6].args, sizeof runs[6].args, "'%s' --size 16 --frames 2 -o '%s' --json", vol,
             frames);
    snprintf(runs[7].args, sizeof runs[7].args, "'%s' '%s' --json", png, png);
    for (size_t r = 0; r < sizeof runs / sizeof runs[0]; r++) {
        char *out = NULL, head[64];
        if (tu_run(&out, NULL, "%s %s", runs[r].cmd, runs[r].args) != 0)
            fail_msg("%s %s failed", runs[r].cmd, runs[r].args);
        snprintf(head, sizeof head, "{\"command\": \"%s\", ", runs[r].cmd);
        if (!is_json(out) || strncmp(out, head, strlen(head)) != 0 ||
            strchr(out, '\n') != out + strlen(out) - 1)
            fail_msg("%s --json: not one JSON object on one line starting %s: %s", runs[r].cmd,
                     head, out);
        for (int k = 0; k < 8 && runs[r].keys[k]; k++)
            if (!strstr(out, runs[r].keys[k]))
                fail_msg("%s --json: no %s in %s", runs[r].cmd, runs[r].keys[k], out);
        free(out);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_text_output), cmocka_unit_test(test_json),
        cmocka_unit_test(test_origin),
        cmocka_unit_test(test_input_options), cmocka_unit_test(test_exit_codes),
        cmocka_unit_test(test_format_bogus),  cmocka_unit_test(test_info_format_accepted),
        cmocka_unit_test(test_every_command_json),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
