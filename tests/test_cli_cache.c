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

static unsigned char *slurp(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    fseek(fp, 0, SEEK_END);
    long len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    unsigned char *buf = malloc((size_t)len + 1);
    assert_int_equal(fread(buf, 1, (size_t)len, fp), (size_t)len);
    fclose(fp);
    *n = (size_t)len;
    return buf;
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
            char out[512], dir[512], want[64], name[32];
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
    unsigned char *d = slurp(cache(), &n);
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
    unsigned char *d = slurp(cache(), &n);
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

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_cache_options_refused),
        cmocka_unit_test(test_cache_truncated),
        cmocka_unit_test(test_cache_flipped_byte),
        cmocka_unit_test(test_cache_memory_limit),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
