/* test_cli_memory.c - --max-memory is the process's budget: rotate's jobs
 * (a context each) and their stream buffers all charge it. */
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static char vol[512];

static int setup(void **state)
{
    (void)state;
    snprintf(vol, sizeof vol, "%s", tu_tmp("sphere.nrrd"));
    return tu_run(NULL, NULL, "phantom sphere --size 32 -o '%s'", vol) == 0 ? 0 : -1;
}

/* 64 jobs of 1024x1024 frames, each with its image and stream record,
 * cannot fit in 20 MB together (each alone could): a clean error naming
 * the limit, before any frame is written. */
static void test_many_jobs_share_the_limit(void **state)
{
    (void)state;
    char *out, *err;
    int rc = tu_run(&out, &err, "rotate '%s' --max-memory 20M --jobs 64 --size 1024 --raw "
                    "--frames 64 -o -", vol);
    if (rc != 1 || !strstr(err, "memory limit of 20971520 bytes shared"))
        fail_msg("status %d, stderr '%s'", rc, err);
    assert_int_equal(strlen(out), 0);
    free(out);
    free(err);
}

/* What fits runs, and the reported peak (the whole process's, the jobs
 * included) stays within the limit. */
static void test_jobs_within_the_limit(void **state)
{
    (void)state;
    char *out, *err;
    int rc = tu_run(&out, &err, "rotate '%s' --max-memory 20M --jobs 4 --size 256 --frames 8 "
                    "--json -o '%s/f_%%02d.png'", vol, tu_mkdir("frames"));
    if (rc != 0)
        fail_msg("status %d, stderr '%s'", rc, err);
    const char *p = strstr(out, "\"memory_peak_bytes\": ");
    assert_non_null(p);
    unsigned long long peak = strtoull(p + strlen("\"memory_peak_bytes\": "), NULL, 10);
    assert_true(peak > 4 * 256 * 256); /* the four jobs' (gray) images are in it */
    assert_true(peak <= 20u << 20);
    free(out);
    free(err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_many_jobs_share_the_limit),
        cmocka_unit_test(test_jobs_within_the_limit),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
