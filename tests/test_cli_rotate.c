/* test_cli_rotate.c - voxwarp rotate end to end, against build/voxwarp:
 * frame names and count, frame k == render at angle k, --frame-range
 * pieces == one run, raw and y4m streams, SIGINT / SIGTERM, usage errors,
 * and the man page staying in step with --help.  A 32^3 volume with an
 * off-center ball (so that turning it changes the picture), 32x32 images. */
#include "testutil.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "cli/cli.h"

/* cli_frame_angle, the expression rotate uses, compiled in */
#include "cli/util.c"
#include "cli/frames.c"

static const char *volume_path(void)
{
    static char path[512];
    if (path[0])
        return path;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_volume *vol = NULL;
    size_t dim[3] = { 32, 32, 32 };
    assert_int_equal(vw_volume_new(ctx, &vol, dim, VW_U8), VW_OK);
    uint8_t *d = vol->data;
    for (size_t k = 0; k < 32; k++)
        for (size_t j = 0; j < 32; j++)
            for (size_t i = 0; i < 32; i++) {
                double x = (double)i - 20, y = (double)j - 13, z = (double)k - 15;
                double r = x * x + y * y + z * z;
                /* a ball off the axis plus a bar, so no view repeats */
                int v = r < 49 ? 200 : (i > 6 && i < 10 && j > 4 && j < 27) ? 120 : 0;
                d[(k * 32 + j) * 32 + i] = (uint8_t)v;
            }
    snprintf(path, sizeof path, "%s", tu_tmp("ball.nrrd"));
    assert_int_equal(vw_volume_write_nrrd(ctx, vol, path, 0), VW_OK);
    vw_volume_free(vol);
    vw_ctx_free(ctx);
    return path;
}

#define OPTS "--size 32x32"

static unsigned char *slurp_file(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return NULL;
    fseek(fp, 0, SEEK_END);
    long len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    unsigned char *buf = malloc(len > 0 ? (size_t)len : 1);
    size_t got = fread(buf, 1, (size_t)len, fp);
    fclose(fp);
    assert_int_equal(got, (size_t)len);
    *n = got;
    return buf;
}

static void assert_same_file(const char *a, const char *b)
{
    size_t na, nb;
    unsigned char *da = slurp_file(a, &na), *db = slurp_file(b, &nb);
    assert_non_null(da);
    assert_non_null(db);
    assert_int_equal(na, nb);
    assert_memory_equal(da, db, na);
    free(da);
    free(db);
}

static int same_file(const char *a, const char *b)
{
    size_t na, nb;
    unsigned char *da = slurp_file(a, &na), *db = slurp_file(b, &nb);
    int same = da && db && na == nb && memcmp(da, db, na) == 0;
    free(da);
    free(db);
    return same;
}

/* Names in a folder, sorted, as one space-separated string. */
static char *list_dir(const char *dir)
{
    struct dirent **ents;
    int n = scandir(dir, &ents, NULL, alphasort);
    assert_true(n >= 0);
    char *s = calloc(1, 16 + (size_t)n * 300);
    for (int i = 0; i < n; i++) {
        if (ents[i]->d_name[0] != '.') {
            strcat(s, ents[i]->d_name);
            strcat(s, " ");
        }
        free(ents[i]);
    }
    free(ents);
    return s;
}

static void test_frame_count_and_names(void **state)
{
    (void)state;
    const char *vol = volume_path();
    char *err = NULL;
    char pattern[600];
    snprintf(pattern, sizeof pattern, "%s/names/sub/head_%%04d.png", tu_tmpdir());
    int st = tu_run(NULL, &err, "rotate '%s' " OPTS " --frames 5 -o '%s'", vol, pattern);
    assert_int_equal(st, 0);
    assert_string_equal(err, ""); /* not a terminal: no progress line */
    char *names = list_dir(tu_tmp("names/sub"));
    assert_string_equal(names, "head_0000.png head_0001.png head_0002.png head_0003.png "
                               "head_0004.png ");
    free(names);
    free(err);
}

/* the comparisons with render need a tool that has the render
 * command */
static int have_render(void)
{
    return tu_run(NULL, NULL, "render --help") == 0;
}

/* Frame 2 of 5 of a rotation with `opts` is the render of its angle. */
static void rotate_frame_equals_render(const char *vol, const char *opts, const char *tag)
{
    char pattern[600], frame[600], single[600];
    snprintf(pattern, sizeof pattern, "%s/eq/%s_%%d.png", tu_tmpdir(), tag);
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' " OPTS " %s --frames 5 --frame-range 2 "
                            "-o '%s'", vol, opts, pattern), 0);
    snprintf(frame, sizeof frame, "%s/eq/%s_2.png", tu_tmpdir(), tag);
    snprintf(single, sizeof single, "%s/eq/render_%s.png", tu_tmpdir(), tag);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' " OPTS " %s --azimuth %.17g -o '%s'", vol,
                            opts, cli_frame_angle(0, 360, 5, 2), single), 0);
    assert_same_file(frame, single);
}

static void test_frame_equals_render(void **state)
{
    (void)state;
    if (!have_render())
        tu_skip("'voxwarp render --help' fails: no render command to compare with");
    const char *vol = volume_path();
    char pattern[600], frame[600], single[600];
    snprintf(pattern, sizeof pattern, "%s/eq/f_%%02d.png", tu_tmpdir());
    /* an irregular step, so the angles are not integers */
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' " OPTS " --elevation 20 --frames 7 "
                            "--from 10 --to 100 -o '%s'", vol, pattern), 0);
    const long ks[] = { 0, 3, 6 };
    for (int i = 0; i < 3; i++) {
        long k = ks[i];
        snprintf(frame, sizeof frame, "%s/eq/f_%02ld.png", tu_tmpdir(), k);
        snprintf(single, sizeof single, "%s/eq/render_%ld.png", tu_tmpdir(), k);
        assert_int_equal(tu_run(NULL, NULL, "render '%s' " OPTS " --elevation 20 "
                                "--azimuth %.17g -o '%s'", vol,
                                cli_frame_angle(10, 100, 7, k), single), 0);
        assert_same_file(frame, single);
    }
    /* renderer options too: the warp filter (magnified, where it matters)
     * and the supersampling (forced: the test volume has cubic voxels),
     * which changes the picture */
    rotate_frame_equals_render(vol, "--zoom 2.5 --warp-filter bicubic", "bicubic");
    rotate_frame_equals_render(vol, "--zoom 2 --slice-supersample 3", "ss");
    /* the camera lighting mode: the same lights in both (and not the baked picture) */
    rotate_frame_equals_render(vol, "--lighting camera --lights three-point --light "
                               "0,1,1:color=red --depth-cue 1,1", "camera");
    rotate_frame_equals_render(vol, "--depth-cue 1,1", "baked");
    snprintf(frame, sizeof frame, "%s/eq/camera_2.png", tu_tmpdir());
    snprintf(single, sizeof single, "%s/eq/baked_2.png", tu_tmpdir());
    assert_false(same_file(frame, single));
    snprintf(frame, sizeof frame, "%s/eq/ss_2.png", tu_tmpdir());
    snprintf(single, sizeof single, "%s/eq/render_ss1.png", tu_tmpdir());
    assert_int_equal(tu_run(NULL, NULL, "render '%s' " OPTS " --zoom 2 --slice-supersample auto "
                            "--azimuth %.17g -o '%s'", vol, cli_frame_angle(0, 360, 5, 2),
                            single), 0);
    assert_false(same_file(frame, single));
    /* and the sequence really turns: frames differ */
    snprintf(frame, sizeof frame, "%s/eq/f_00.png", tu_tmpdir());
    snprintf(single, sizeof single, "%s/eq/f_03.png", tu_tmpdir());
    assert_false(same_file(frame, single));
}

static void test_frame_equals_render_raycast(void **state)
{
    (void)state;
    if (!have_render())
        tu_skip("'voxwarp render --help' fails: no render command to compare with");
    const char *vol = volume_path();
    char pattern[600], frame[600], single[600];
    snprintf(pattern, sizeof pattern, "%s/rc/f_%%d.png", tu_tmpdir());
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' " OPTS " --renderer raycast --frames 4 "
                            "--axis x --frame-range 1:2 -o '%s'", vol, pattern), 0);
    snprintf(frame, sizeof frame, "%s/rc/f_1.png", tu_tmpdir());
    snprintf(single, sizeof single, "%s/rc/render.png", tu_tmpdir());
    assert_int_equal(tu_run(NULL, NULL, "render '%s' " OPTS " --renderer raycast --up +x "
                            "--azimuth %.17g -o '%s'", vol, cli_frame_angle(0, 360, 4, 1),
                            single), 0);
    assert_same_file(frame, single);
    /* and in the camera lighting mode */
    snprintf(pattern, sizeof pattern, "%s/rc/c_%%d.png", tu_tmpdir());
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' " OPTS " --renderer raycast --frames 4 "
                            "--lighting camera --lights three-point --frame-range 1 -o '%s'",
                            vol, pattern), 0);
    snprintf(frame, sizeof frame, "%s/rc/c_1.png", tu_tmpdir());
    snprintf(single, sizeof single, "%s/rc/render_c.png", tu_tmpdir());
    assert_int_equal(tu_run(NULL, NULL, "render '%s' " OPTS " --renderer raycast --lighting "
                            "camera --lights three-point --azimuth %.17g -o '%s'", vol,
                            cli_frame_angle(0, 360, 4, 1), single), 0);
    assert_same_file(frame, single);
}

/* The temporary folders `one` and `pieces` hold the same files, frames
 * 0..n-1 named by `name` (a printf format), with the same bytes. */
static void assert_same_frames(const char *one, const char *pieces, const char *name, int n)
{
    char *nf = list_dir(tu_tmp(one)), *np = list_dir(tu_tmp(pieces));
    assert_string_equal(nf, np);
    free(nf);
    free(np);
    for (int k = 0; k < n; k++) {
        char file[64], a[600], b[600];
        snprintf(file, sizeof file, name, k);
        snprintf(a, sizeof a, "%s/%s/%s", tu_tmpdir(), one, file);
        snprintf(b, sizeof b, "%s/%s/%s", tu_tmpdir(), pieces, file);
        assert_same_file(a, b);
    }
}

static void test_frame_range_pieces_equal_full_run(void **state)
{
    (void)state;
    const char *vol = volume_path();
    char full[600], part[600];
    snprintf(full, sizeof full, "%s/full/f_%%03d.png", tu_tmpdir());
    snprintf(part, sizeof part, "%s/part/f_%%03d.png", tu_tmpdir());
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' " OPTS " --frames 9 -o '%s'", vol, full), 0);
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' " OPTS " --frames 9 --frame-range 0:4 "
                            "-o '%s'", vol, part), 0);
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' " OPTS " --frames 9 --frame-range 4:6 "
                            "--jobs 1 -o '%s'", vol, part), 0);
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' " OPTS " --frames 9 --frame-range 2/3 "
                            "-o '%s'", vol, part), 0);
    assert_same_frames("full", "part", "f_%03d.png", 9);
}

/* A job array larger than the sequence: 8 pieces of 3 frames.  The empty
 * pieces succeed and write nothing (not even the folder); the others
 * together are the whole run. */
static void test_frame_range_more_pieces_than_frames(void **state)
{
    (void)state;
    const char *vol = volume_path();
    char full[600], part[600];
    snprintf(full, sizeof full, "%s/full3/f_%%d.png", tu_tmpdir());
    snprintf(part, sizeof part, "%s/part8/f_%%d.png", tu_tmpdir());
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' " OPTS " --frames 3 -o '%s'", vol, full), 0);
    long first, end;
    int empty = 0;
    for (int p = 0; p < 8; p++) {
        char *out = NULL, *err = NULL, spec[16];
        snprintf(spec, sizeof spec, "%d/8", p);
        assert_int_equal(cli_parse_frame_range(spec, 3, &first, &end), 0);
        int st = tu_run(&out, &err, "rotate '%s' " OPTS " --frames 3 --frame-range %d/8 --json "
                        "-o '%s'", vol, p, part);
        if (st != 0)
            fail_msg("piece %d/8 of 3 frames: exit %d: %s", p, st, err);
        if (first == end) {
            empty++;
            assert_non_null(strstr(err, "nothing to do"));
            assert_non_null(strstr(out, "\"written\": 0"));
            struct stat sb;
            if (p == 0) /* the first piece is empty: no folder yet */
                assert_true(stat(tu_tmp("part8"), &sb) != 0);
        }
        free(out);
        free(err);
    }
    assert_int_equal(empty, 5);
    assert_same_frames("full3", "part8", "f_%d.png", 3);
    /* a range written out past the end is still a mistake */
    assert_int_equal(cli_parse_frame_range("3:5", 3, &first, &end), -1);
    assert_int_equal(cli_parse_frame_range("8/8", 3, &first, &end), -1);
}

/* Runs the tool with stdout to a file (streams are binary). */
static int run_to_file(const char *out, const char *args)
{
    char cmd[4096];
    snprintf(cmd, sizeof cmd, "%s %s >'%s' 2>/dev/null </dev/null", tu_bin(), args, out);
    int st = system(cmd);
    return WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
}

static void test_raw_stream_length_and_first_frame(void **state)
{
    (void)state;
    const char *vol = volume_path();
    char args[2048], png[600], raw[600];
    snprintf(png, sizeof png, "%s/rawref/f_%%d.png", tu_tmpdir());
    snprintf(args, sizeof args, "rotate '%s' " OPTS " --frames 3 -o '%s'", vol, png);
    assert_int_equal(tu_run(NULL, NULL, "%s", args), 0);
    snprintf(raw, sizeof raw, "%s", tu_tmp("frames.raw"));
    snprintf(args, sizeof args, "rotate '%s' " OPTS " --frames 3 -o - --raw", vol);
    assert_int_equal(run_to_file(raw, args), 0);

    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img = NULL;
    snprintf(png, sizeof png, "%s/rawref/f_0.png", tu_tmpdir());
    assert_int_equal(vw_png_read(ctx, &img, png), VW_OK);
    size_t n, frame = (size_t)img->width * (size_t)img->height * (size_t)img->channels;
    unsigned char *data = slurp_file(raw, &n);
    assert_int_equal(img->width, 32);
    assert_int_equal(n, 3 * frame);
    for (int y = 0; y < img->height; y++)
        assert_memory_equal(data + (size_t)y * (size_t)img->width * (size_t)img->channels,
                            (uint8_t *)img->data + (size_t)y * img->stride,
                            (size_t)img->width * (size_t)img->channels);
    free(data);

    /* rgba: one more byte per pixel */
    snprintf(args, sizeof args, "rotate '%s' " OPTS " --frames 2 -o - --raw --pix-fmt rgba", vol);
    assert_int_equal(run_to_file(raw, args), 0);
    data = slurp_file(raw, &n);
    assert_int_equal(n, 2 * 32 * 32 * 4);
    free(data);
    vw_image_free(img);
    vw_ctx_free(ctx);
}

static void test_y4m_header_and_frames(void **state)
{
    (void)state;
    const char *vol = volume_path();
    char args[2048], out[600];
    snprintf(out, sizeof out, "%s", tu_tmp("spin.y4m"));
    snprintf(args, sizeof args, "rotate '%s' --size 34x30 --frames 4 -o - --y4m --fps 25", vol);
    assert_int_equal(run_to_file(out, args), 0);
    size_t n;
    unsigned char *d = slurp_file(out, &n);
    const char *hdr = "YUV4MPEG2 W34 H30 F25:1 Ip A1:1 C420jpeg XYSCSS=420JPEG\n";
    size_t hl = strlen(hdr), fl = 6 + 34 * 30 + 2 * 17 * 15;
    assert_true(n > hl);
    assert_memory_equal(d, hdr, hl);
    assert_int_equal(n, hl + 4 * fl);
    for (int f = 0; f < 4; f++)
        assert_memory_equal(d + hl + (size_t)f * fl, "FRAME\n", 6);
    free(d);
}

static void expect_usage(const char *args, const char *needle)
{
    char *err = NULL;
    int st = tu_run(NULL, &err, "rotate %s", args);
    if (st != 2 || (needle && !strstr(err, needle)))
        fail_msg("rotate %s: status %d, stderr: %s", args, st, err);
    free(err);
}

static void test_invalid_arguments_exit_2(void **state)
{
    (void)state;
    char in[700];
    snprintf(in, sizeof in, "'%s'", volume_path());
    char args[1400];
#define BAD(rest, needle) \
    (snprintf(args, sizeof args, "%s %s", in, rest), expect_usage(args, needle))
    BAD("--frames 4", "needs -o");
    BAD("--frames 0 -o 'f_%d.png'", "--frames");
    BAD("--frames 4 -o f.png", "frame-number field");
    BAD("--frames 4 -o 'f_%d_%d.png'", "more than one");
    BAD("--frames 4 -o 'f_%d.png' --frame-range 3:1", "--frame-range");
    BAD("--frames 4 -o 'f_%d.png' --frame-range 4:9", "--frame-range");
    BAD("--frames 4 -o -", "--raw or --y4m");
    BAD("--frames 4 -o - --raw --y4m", "exclude");
    BAD("--frames 4 -o 'f_%d.png' --raw", "stdout");
    BAD("--frames 4 -o - --y4m --json", "--json");
    BAD("--frames 4 -o 'f_%d.png' --axis w", "up, x, y, z");
    BAD("--frames 4 -o 'f_%d.png' --png-level 10", "0..9");
    /* in the temporary folder: if the tool disagrees with this process
     * about OpenImageIO, it writes these frames instead of refusing */
    char bad_out[600]; /* + in fits args: no -Wformat-truncation */
    snprintf(bad_out, sizeof bad_out, "--frames 4 -o '%s/spin%%d.%s'", tu_tmpdir(),
             vw_have_oiio() ? "gif" : "tif");
    BAD(bad_out, vw_have_oiio() ? "one animation" : "needs OpenImageIO");
    BAD("--frames 4 -o 'f_%d.png' --from 5 --to 5", "same angle");
    BAD("--frames 4 -o 'f_%d.png' --no-such-option", "voxwarp rotate --help lists the options");
    expect_usage("", "needs one input");
#undef BAD
}

static void test_other_formats_need_oiio(void **state)
{
    (void)state;
    char path[600], *err = NULL;
    snprintf(path, sizeof path, "%s/gif/spin.gif", tu_tmpdir());
    int st = tu_run(NULL, &err, "rotate '%s' " OPTS " --frames 3 --fps 10 -o '%s'",
                    volume_path(), path);
    if (!vw_have_oiio()) {
        assert_int_equal(st, 2);
        assert_non_null(strstr(err, "needs OpenImageIO"));
        assert_int_not_equal(access(path, F_OK), 0);
    } else {
        assert_int_equal(st, 0);
        size_t n;
        unsigned char *d = slurp_file(path, &n);
        assert_non_null(d);
        assert_true(n > 6);
        assert_memory_equal(d, "GIF8", 4); /* one animated GIF, not frames */
        free(d);
        char *names = list_dir(tu_tmp("gif"));
        assert_string_equal(names, "spin.gif ");
        free(names);
    }
    free(err);
}

static void test_help_has_examples(void **state)
{
    (void)state;
    char *out = NULL;
    assert_int_equal(tu_run(&out, NULL, "rotate --help"), 0);
    assert_non_null(strstr(out, "Examples:"));
    assert_non_null(strstr(out, "--frame-range"));
    assert_non_null(strstr(out, "--azimuth")); /* the render options are there */
    free(out);
}

static void test_list_prints_angles(void **state)
{
    (void)state;
    char *out = NULL;
    assert_int_equal(tu_run(&out, NULL, "rotate in.nrrd --frames 8 --from 90 --frame-range 6: "
                            "--list -o 'x/f_%%02d.png'"), 0);
    assert_string_equal(out, "6 360 x/f_06.png\n7 405 x/f_07.png\n");
    free(out);
}

static void test_json_summary(void **state)
{
    (void)state;
    char *out = NULL;
    char pattern[600];
    snprintf(pattern, sizeof pattern, "%s/json/f_%%d.png", tu_tmpdir());
    assert_int_equal(tu_run(&out, NULL, "rotate '%s' " OPTS " --frames 3 --json -o '%s'",
                            volume_path(), pattern), 0);
    const char *keys[] = { "\"written\": 3,", "\"width\": 32,", "\"height\": 32,",
                           "\"load\":", "\"prep\":", "\"classify\":", "\"encode\":",
                           "\"render\":", "\"write\":", "\"fps\":", "\"memory_peak_bytes\":",
                           "\"max_rss_bytes\":", "\"encoding_bytes\":" };
    for (size_t i = 0; i < sizeof keys / sizeof keys[0]; i++)
        if (!strstr(out, keys[i]))
            fail_msg("no %s in %s", keys[i], out);
    assert_int_equal(out[0], '{');
    /* the three run-length encodings rotate holds (none for the ray caster) */
    assert_true(strtoul(strstr(out, "\"encoding_bytes\":") + 17, NULL, 10) > 0);
    free(out);
    out = NULL;
    assert_int_equal(tu_run(&out, NULL, "rotate '%s' " OPTS " --frames 1 --json --renderer "
                            "raycast -o '%s'", volume_path(), pattern), 0);
    assert_non_null(strstr(out, "\"encoding_bytes\": 0,"));
    free(out);
}

/* Every subcommand listed by 'voxwarp --help' has --help
 * with examples, and an unknown option is a usage error (status 2) that
 * says where the valid options are listed. */
static void test_every_command_scriptable(void **state)
{
    (void)state;
    char *list = NULL;
    assert_int_equal(tu_run(&list, NULL, "--help"), 0);
    char *p = strstr(list, "Commands:\n");
    assert_non_null(p);
    int checked = 0;
    for (p = strchr(p, '\n') + 1; p[0] == ' ' && p[1] == ' ' && p[2] != ' ';) {
        char cmd[32];
        assert_int_equal(sscanf(p, " %31s", cmd), 1);
        p = strchr(p, '\n') + 1;
        char *out = NULL, *err = NULL;
        assert_int_equal(tu_run(&out, NULL, "%s --help", cmd), 0);
        if (!strstr(out, "Examples:") && !strstr(out, "Example:"))
            fail_msg("voxwarp %s --help has no examples", cmd);
        int st = tu_run(NULL, &err, "%s --no-such-option x", cmd);
        if (st != 2 || !strstr(err, "unknown option") || !strstr(err, "--help lists the options"))
            fail_msg("voxwarp %s --no-such-option: status %d, stderr %s", cmd, st, err);
        free(out);
        free(err);
        checked++;
    }
    assert_true(checked >= 5);
    free(list);
}

/* README's statements about output depth and memory, checked: rendered
 * PNGs are 8-bit, and the --max-memory figures it gives for ch2 hold
 * (and the one below them fails, naming the limit). */
static void test_readme_claims_hold(void **state)
{
    (void)state;
    size_t n;
    unsigned char *readme = slurp_file("README.md", &n);
    assert_non_null(readme);
    readme[n - 1] = 0;
    const char *text = (const char *)readme;
    assert_null(strstr(text, "`.png` (8/16-bit"));
    assert_non_null(strstr(text, "fits in `--max-memory 30M` with the default\n"
                                 "  classification, 32M with `--preset mri-head`, 49M with "
                                 "`--color rgb`,\n  22M with `--preset mri-head --renderer "
                                 "raycast`"));
    free(readme);
    char pattern[600];
    snprintf(pattern, sizeof pattern, "%s/mem/f_%%d.png", tu_tmpdir());
    static const struct { const char *opts; int status; } runs[] = {
        { "--max-memory 30M", 0 },
        { "--preset mri-head --max-memory 32M", 0 },
        { "--preset mri-head --max-memory 30M", 1 },
        { "--color rgb --max-memory 49M", 0 },
        { "--preset mri-head --renderer raycast --max-memory 22M", 0 },
    };
    for (size_t r = 0; r < sizeof runs / sizeof runs[0]; r++) {
        char *err = NULL;
        int st = tu_run(NULL, &err, "rotate '%s' --size 256 --frames 2 --quiet %s -o '%s'",
                        tu_data("ch2.nii.gz"), runs[r].opts, pattern);
        if (st != runs[r].status || (st && !strstr(err, "exceeds the memory limit")))
            fail_msg("rotate ch2 %s: exit %d (want %d): %s", runs[r].opts, st, runs[r].status,
                     err);
        free(err);
    }
    /* bit depth, byte 24 of a PNG (in IHDR) */
    unsigned char *png = slurp_file(tu_tmp("mem/f_0.png"), &n);
    assert_non_null(png);
    assert_true(n > 25);
    assert_int_equal(png[24], 8);
    free(png);
}

static void test_man_page_in_step_with_help(void **state)
{
    (void)state;
    /* doc/voxwarp.1 is generated from the --help texts; after changing one,
     * run: sh scripts/gen-man.sh */
    char cmd[1024];
    snprintf(cmd, sizeof cmd, "sh scripts/gen-man.sh --check '%s'", tu_bin());
    assert_int_equal(system(cmd), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_frame_count_and_names),
        cmocka_unit_test(test_frame_equals_render),
        cmocka_unit_test(test_frame_equals_render_raycast),
        cmocka_unit_test(test_frame_range_pieces_equal_full_run),
        cmocka_unit_test(test_raw_stream_length_and_first_frame),
        cmocka_unit_test(test_y4m_header_and_frames),
        cmocka_unit_test(test_invalid_arguments_exit_2),
        cmocka_unit_test(test_other_formats_need_oiio),
        cmocka_unit_test(test_help_has_examples),
        cmocka_unit_test(test_list_prints_angles),
        cmocka_unit_test(test_json_summary),
        cmocka_unit_test(test_frame_range_more_pieces_than_frames),
        cmocka_unit_test(test_readme_claims_hold),
        cmocka_unit_test(test_every_command_scriptable),
        cmocka_unit_test(test_man_page_in_step_with_help),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
