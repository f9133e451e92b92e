/* test_cli_prep.c - voxwarp prep and the shared pipeline options. */
#include "testutil.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

static char phantom[512], cache[512];

static int setup(void **state)
{
    (void)state;
    snprintf(phantom, sizeof phantom, "%s", tu_tmp("shells.nrrd"));
    snprintf(cache, sizeof cache, "%s", tu_tmp("shells.vwc"));
    return tu_run(NULL, NULL, "phantom shells --size 24 -o '%s'", phantom) == 0 ? 0 : -1;
}

static void test_prep_writes_a_cache(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(tu_run(&out, NULL, "prep '%s' --iso 0.5w:1:1:red --iso 0.2w:0.3:1 "
                            "--color rgb -o '%s'", phantom, cache), 0);
    assert_non_null(strstr(out, "24x24x24 rgb"));
    free(out);
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv;
    char params[1024];
    assert_int_equal(vw_cache_read(ctx, &cv, cache, params, sizeof params), VW_OK);
    assert_int_equal(cv->color, 3);
    assert_non_null(strstr(params, "iso=0.5w:1:1:1,0.2,0.15"));
    size_t visible = 0;
    for (size_t n = 0; n < 24 * 24 * 24; n++)
        visible += cv->data[4 * n + 3] != 0;
    assert_true(visible > 100);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

/* The same volume as the library call with the same parameters. */
static void test_prep_matches_library(void **state)
{
    (void)state;
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' --preset density-iso --blur 0.8 -o '%s'",
                            phantom, cache), 0);
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *a, *b;
    vw_volume *v;
    vw_params p;
    assert_int_equal(vw_cache_read(ctx, &a, cache, NULL, 0), VW_OK);
    assert_int_equal(vw_volume_read(ctx, &v, phantom, NULL), VW_OK);
    vw_params_init(&p);
    assert_int_equal(vw_preset_apply(ctx, &p, "density-iso"), VW_OK);
    p.prep.blur = 0.8;
    assert_int_equal(vw_classify_volume(ctx, &b, v, &p), VW_OK);
    assert_memory_equal(a->data, b->data, 24 * 24 * 24 * 2);
    vw_classified_free(a);
    vw_classified_free(b);
    vw_volume_free(v);
    vw_ctx_free(ctx);
}

static void expect_usage(const char *args, const char *needle)
{
    char *err;
    int rc = tu_run(NULL, &err, "prep '%s' %s -o '%s'", phantom, args, tu_tmp("bad.vwc"));
    if (rc != 2 || !strstr(err, needle))
        fail_msg("'%s': status %d, stderr '%s' (wanted 2 and '%s')", args, rc, err, needle);
    free(err);
}

static void test_bad_options_are_usage_errors(void **state)
{
    (void)state;
    expect_usage("--window 5", "--window");
    expect_usage("--window 9,2", "--window");
    expect_usage("--sigma-window 1%,2%", "--sigma-window");
    expect_usage("--blur -1", "--blur");
    expect_usage("--supersample 1,1", "--supersample");
    expect_usage("--crop 5:2,:,:", "--crop");
    expect_usage("--crop 0:99,:,:", "--crop");
    expect_usage("--iso 0.5:2:1", "--iso");
    expect_usage("--iso 0.5w:1:1:purple", "purple");
    expect_usage("--tissue x:1", "--tissue");
    expect_usage("--opacity-ramp 0.5:0,0.2:1", "--opacity-ramp");
    expect_usage("--gradient-ramp 0:0:1", "--gradient-ramp");
    expect_usage("--color cmyk", "--color");
    expect_usage("--light 0,0,0", "--light");
    expect_usage("--ambient 11", "--ambient");
    expect_usage("--shininess 0", "--shininess");
    expect_usage("--depth-cue 0,1", "--depth-cue");
    expect_usage("--preset ct-lung", "ct-skin-bone");
    expect_usage("--bogus", "--bogus");
}

static void test_preset_then_override(void **state)
{
    (void)state;
    /* density-shells is RGB; --color gray overrides that part only */
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' --color gray --preset density-shells "
                            "-o '%s'", phantom, cache), 0);
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv;
    char params[2048];
    assert_int_equal(vw_cache_read(ctx, &cv, cache, params, sizeof params), VW_OK);
    assert_int_equal(cv->color, 1);
    assert_non_null(strstr(params, "iso=2.5s"));
    vw_classified_free(cv);
    /* an --iso replaces the preset's classification */
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' --preset density-shells --iso 0.5w:1:1 "
                            "-o '%s'", phantom, cache), 0);
    assert_int_equal(vw_cache_read(ctx, &cv, cache, params, sizeof params), VW_OK);
    assert_null(strstr(params, "iso=2.5s"));
    assert_non_null(strstr(params, "iso=0.5w"));
    vw_classified_free(cv);
    vw_ctx_free(ctx);
}

static void test_cache_input_and_damage(void **state)
{
    (void)state;
    char *err;
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' -o '%s'", phantom, cache), 0);
    /* a cache is already classified: options that would change it are refused */
    assert_int_equal(tu_run(NULL, &err, "prep '%s' --iso 0.5w:1:1 -o '%s'", cache,
                            tu_tmp("c2.vwc")), 2);
    assert_non_null(strstr(err, "--iso"));
    free(err);
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' -o '%s'", cache, tu_tmp("c2.vwc")), 0);
    FILE *fp = fopen(cache, "r+b");
    assert_non_null(fp);
    fseek(fp, 200, SEEK_SET);
    fputc(0x5a, fp);
    fclose(fp);
    assert_int_equal(tu_run(NULL, &err, "prep '%s' -o '%s'", cache, tu_tmp("c3.vwc")), 1);
    assert_non_null(strstr(err, "checksum"));
    free(err);
}

static void test_help_lists_every_option(void **state)
{
    (void)state;
    char *out;
    assert_int_equal(tu_run(&out, NULL, "prep --help"), 0);
    const char *opts[] = { "--preset", "--window", "--sigma-window", "--blur", "--blur-opacity",
                           "--supersample", "--isotropic", "--crop", "--iso", "--tissue",
                           "--opacity-ramp", "--gradient-ramp", "--light", "--ambient",
                           "--diffuse", "--specular", "--shininess", "--depth-cue", "--color",
                           "--two-sided", "--one-sided", "--format", "Examples" };
    for (size_t i = 0; i < sizeof opts / sizeof opts[0]; i++)
        if (!strstr(out, opts[i]))
            fail_msg("help lacks %s", opts[i]);
    free(out);
}

/* Does process pid catch SIGINT yet?  (Linux /proc: the tool installs
 * its handler before it reads the input.) */
static int catches_sigint(pid_t pid)
{
    char path[64], line[256];
    snprintf(path, sizeof path, "/proc/%d/status", (int)pid);
    FILE *fp = fopen(path, "r");
    if (!fp)
        return 0;
    unsigned long long mask = 0;
    while (fgets(line, sizeof line, fp))
        if (sscanf(line, "SigCgt: %llx", &mask) == 1)
            break;
    fclose(fp);
    return (mask >> (SIGINT - 1)) & 1;
}

/* SIGINT while prep reads or classifies a large volume: the precompute
 * stops, no cache (and no temporary file) is written, exit 130. */
static void test_sigint_stops_the_precompute(void **state)
{
    (void)state;
    const size_t n = 400, count = n * n * n;
    unsigned char *v = malloc(count);
    assert_non_null(v);
    for (size_t k = 0; k < n; k++)
        for (size_t j = 0; j < n; j++)
            for (size_t i = 0; i < n; i++)
                v[(k * n + j) * n + i] = (unsigned char)(i * 3 + j * 5 + k * 7);
    char raw[600], dir[600], out[700];
    snprintf(raw, sizeof raw, "%s", tu_tmp("big400.u8"));
    tu_write(raw, v, count);
    free(v);
    snprintf(dir, sizeof dir, "%s", tu_mkdir("prep-int"));
    snprintf(out, sizeof out, "%s/big.vwc", dir);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        int fd = open("/dev/null", O_WRONLY);
        dup2(fd, 1);
        dup2(fd, 2);
        execl(tu_bin(), tu_bin(), "prep", raw, "--raw", "400,400,400:u8", "--threads", "2",
              "-o", out, (char *)NULL);
        _exit(127);
    }
    /* signal once the handler is there (reading and classifying take a
     * second from then); without /proc, after 0.3 s */
    for (int i = 0; i < 5000 && !catches_sigint(pid); i++) {
        struct timespec ts = { 0, 100000L };
        nanosleep(&ts, NULL);
        if (i == 3000 && access("/proc/self/status", F_OK) != 0)
            break;
    }
    kill(pid, SIGINT);
    int st;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    assert_true(WIFEXITED(st));
    assert_int_equal(WEXITSTATUS(st), 130);
    assert_int_equal(access(out, F_OK), -1);
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *e;
    while ((e = readdir(d)) != NULL)
        if (e->d_name[0] != '.')
            fail_msg("prep left %s behind", e->d_name);
    closedir(d);
    unlink(raw);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_prep_writes_a_cache),
        cmocka_unit_test(test_prep_matches_library),
        cmocka_unit_test(test_bad_options_are_usage_errors),
        cmocka_unit_test(test_preset_then_override),
        cmocka_unit_test(test_cache_input_and_damage),
        cmocka_unit_test(test_help_lists_every_option),
        cmocka_unit_test(test_sigint_stops_the_precompute),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
