/* test_cli_cache.c - .vwc caches through the tool: a cache that cannot be
 * loaded (options that would change it, damage, too little memory) is an
 * error with a message for render and rotate alike, for both renderers;
 * never a crash and never an output file. */
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

/* tu_tmp shares one static buffer: keep copies. */
static char *keep(char *buf, const char *path)
{
    snprintf(buf, 512, "%s", path);
    return buf;
}

static int exists(const char *path)
{
    struct stat sb;
    return stat(path, &sb) == 0;
}

/* A small cache of the shells phantom (made once per test program). */
static const char *cache(void)
{
    static char path[512];
    if (!path[0]) {
        char vol[512];
        keep(vol, tu_tmp("shells.nrrd"));
        keep(path, tu_tmp("shells.vwc"));
        assert_int_equal(tu_run(NULL, NULL, "phantom shells --size 24 -o '%s'", vol), 0);
        assert_int_equal(tu_run(NULL, NULL, "prep '%s' --iso 0.5:0.8:1 --window 0,1 -o '%s'",
                                vol, path), 0);
    }
    return path;
}

/* `voxwarp CMD FILE OPTS -o OUT` for render and rotate, with the default
 * renderer and the ray caster: exit status `status` (a plain error, not a
 * signal), stderr naming the command and containing `msg`, no output. */
static void expect_failure(const char *file, const char *opts, int status, const char *msg)
{
    static const char *const cmds[] = { "render", "rotate" };
    static const char *const renderers[] = { "", "--renderer raycast" };
    for (int c = 0; c < 2; c++)
        for (int r = 0; r < 2; r++) {
            static int runs;
            char out[600], dir[512], want[64], name[32];
            int rotate = c == 1;
            snprintf(name, sizeof name, "out%d", runs++);
            keep(dir, tu_mkdir(name));
            snprintf(out, sizeof out, "%s/%s", dir, rotate ? "f_%02d.png" : "x.png");
            char *err = NULL;
            int rc = tu_run(NULL, &err, "%s '%s' %s %s --size 16 %s -o '%s'", cmds[c], file,
                            opts, renderers[r], rotate ? "--frames 2" : "", out);
            if (rc != status)
                fail_msg("%s %s %s %s: exit %d, want %d; stderr: %s", cmds[c], file, opts,
                         renderers[r], rc, status, err);
            snprintf(want, sizeof want, "voxwarp %s: ", cmds[c]);
            if (!strstr(err, want) || !strstr(err, msg))
                fail_msg("%s %s %s: stderr lacks '%s%s': %s", cmds[c], file, opts, want, msg,
                         err);
            free(err);
            char f0[600];
            snprintf(f0, sizeof f0, "%s/%s", dir, rotate ? "f_00.png" : "x.png");
            if (exists(f0))
                fail_msg("%s %s %s: wrote %s", cmds[c], file, opts, f0);
        }
}

/* Options that would change the cache are refused, naming the option. */
static void test_cache_options_refused(void **state)
{
    (void)state;
    static const char *const opts[][2] = {
        { "--preset mri-head", "(--preset) cannot change it; run voxwarp prep again" },
        { "--window 0,1", "(--window) cannot change it" },
        { "--crop :,:,2:", "(--crop) cannot change it" },
        { "--light 1,1,1", "(--light) cannot change it" },
    };
    for (size_t i = 0; i < sizeof opts / sizeof opts[0]; i++)
        expect_failure(cache(), opts[i][0], 2, opts[i][1]);
}

static void test_cache_truncated(void **state)
{
    (void)state;
    size_t n;
    unsigned char *d = tu_slurp(cache(), &n);
    char path[512];
    keep(path, tu_tmp("truncated.vwc"));
    tu_write(path, d, n / 2);
    free(d);
    expect_failure(path, "", 1, "truncated or damaged");
}

static void test_cache_flipped_byte(void **state)
{
    (void)state;
    size_t n;
    unsigned char *d = tu_slurp(cache(), &n);
    d[n - 100] ^= 0x10; /* in the payload */
    char path[512];
    keep(path, tu_tmp("flipped.vwc"));
    tu_write(path, d, n);
    free(d);
    expect_failure(path, "", 1, "checksum mismatch");
}

static void test_cache_memory_limit(void **state)
{
    (void)state;
    expect_failure(cache(), "--max-memory 10K", 1, "exceeds the memory limit");
}

/* Two files hold the same bytes. */
static void assert_same_file(const char *a, const char *b)
{
    size_t na, nb;
    unsigned char *da = tu_slurp(a, &na), *db = tu_slurp(b, &nb);
    if (na != nb || memcmp(da, db, na) != 0)
        fail_msg("%s and %s differ", a, b);
    free(da);
    free(db);
}

/* A cache carries everything the render of its volume uses: a .den head
 * stands on -y, and the render (both renderers) and rotate frames of its
 * cache are those of the file itself, to the byte. */
static void test_cache_render_equals_direct(void **state)
{
    (void)state;
    char den[512], vwc[512], a[512], b[512];
    keep(den, tu_data("brainsmall.den"));
    keep(vwc, tu_tmp("brain.vwc"));
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' -o '%s'", den, vwc), 0);
    static const char *const renderers[] = { "", "--renderer raycast" };
    for (int r = 0; r < 2; r++) {
        keep(a, tu_tmp("direct.png"));
        keep(b, tu_tmp("cached.png"));
        assert_int_equal(tu_run(NULL, NULL, "render '%s' --azimuth 30 --size 64 %s -o '%s'",
                                den, renderers[r], a), 0);
        assert_int_equal(tu_run(NULL, NULL, "render '%s' --azimuth 30 --size 64 %s -o '%s'",
                                vwc, renderers[r], b), 0);
        assert_same_file(a, b);
    }
    keep(a, tu_tmp("direct_%d.png"));
    keep(b, tu_tmp("cached_%d.png"));
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' --frames 4 --size 48 -o '%s'", den, a), 0);
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' --frames 4 --size 48 -o '%s'", vwc, b), 0);
    for (int k = 0; k < 4; k++) {
        char fa[512], fb[512];
        snprintf(fa, sizeof fa, "%s", tu_tmp("direct_0.png"));
        fa[strlen(fa) - 5] = (char)('0' + k);
        snprintf(fb, sizeof fb, "%s", tu_tmp("cached_0.png"));
        fb[strlen(fb) - 5] = (char)('0' + k);
        assert_same_file(fa, fb);
    }
}

/* A cache of an older voxwarp (no up axis in its text) is shaded for and
 * shown with +z, as it was; --up still overrides a cache's up axis. */
static void test_cache_without_up(void **state)
{
    (void)state;
    char old[512], a[512], b[512];
    vw_ctx *ctx = tu_ctx_new();
    vw_classified *cv = NULL;
    assert_int_equal(vw_cache_read(ctx, &cv, cache(), NULL, 0), VW_OK);
    keep(old, tu_tmp("old.vwc"));
    assert_int_equal(vw_cache_write(ctx, old, cv, "window=value:0,1 color=gray"), VW_OK);
    vw_classified_free(cv);
    tu_ctx_done(ctx);
    keep(a, tu_tmp("old.png"));
    keep(b, tu_tmp("oldz.png"));
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --size 32 --azimuth 20 -o '%s'", old, a), 0);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --size 32 --azimuth 20 --up +z -o '%s'", old,
                            b), 0);
    assert_same_file(a, b);
    char *out = NULL;
    assert_int_equal(tu_run(&out, NULL, "info '%s'", old), 0);
    assert_non_null(strstr(out, "up:          +z (not recorded"));
    free(out);
}

/* info reads caches: dimensions, color, parameters, sizes; --json too. */
static void test_cache_info(void **state)
{
    (void)state;
    char den[512], vwc[512];
    keep(den, tu_data("brainsmall.den"));
    keep(vwc, tu_tmp("brain_rgb.vwc"));
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' --color rgb --window 10,200 -o '%s'", den,
                            vwc), 0);
    size_t n;
    free(tu_slurp(vwc, &n));
    char *out = NULL, want[128];
    assert_int_equal(tu_run(&out, NULL, "info '%s'", vwc), 0);
    snprintf(want, sizeof want, "%zu bytes of file", n);
    const char *text[] = { "format:      vwc", "dimensions:  128 x 128 x 84 (1376256 voxels)",
                           "color:       rgb (3 channels + opacity", "up:          -y",
                           "parameters:  window=value:10,200 ", "5505024 bytes of voxels",
                           want };
    for (size_t k = 0; k < sizeof text / sizeof text[0]; k++)
        if (!strstr(out, text[k]))
            fail_msg("no '%s' in %s", text[k], out);
    free(out);
    assert_int_equal(tu_run(&out, NULL, "info '%s' --json", vwc), 0);
    snprintf(want, sizeof want, "\"file_bytes\": %zu}", n);
    const char *json[] = { "\"format\": \"vwc\"", "\"dims\": [128, 128, 84]",
                           "\"channels\": 3", "\"color\": \"rgb\"", "\"up\": \"-y\"",
                           "\"parameters\": \"window=value:10,200 ",
                           "\"payload_bytes\": 5505024", want };
    for (size_t k = 0; k < sizeof json / sizeof json[0]; k++)
        if (!strstr(out, json[k]))
            fail_msg("no '%s' in %s", json[k], out);
    assert_int_equal(out[0], '{');
    assert_true(strchr(out, '\n') == out + strlen(out) - 1); /* one line */
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cache_options_refused),
        cmocka_unit_test(test_cache_truncated),
        cmocka_unit_test(test_cache_flipped_byte),
        cmocka_unit_test(test_cache_memory_limit),
        cmocka_unit_test(test_cache_render_equals_direct),
        cmocka_unit_test(test_cache_without_up),
        cmocka_unit_test(test_cache_info),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
