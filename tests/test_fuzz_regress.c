/* test_fuzz_regress.c - every input the fuzzers ever broke a reader with
 * (every file in tests/data/bad/FORMAT/) is read again, with the format forced and
 * with detection, under the same 256 MiB limit as the fuzzers.  The test
 * passes when each read returns (OK or an error with a message): a crash,
 * leak or sanitizer report fails the run.  The inputs that broke the render
 * paths (tests/data/bad/render/) go through the render fuzzer's own
 * harness, compiled in here: read, classify, both renderers. */
#include "testutil.h"

#include "fuzz/fuzz_render.c"

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static const char *formats[] = { "nrrd", "nifti", "meta", "mrc", "den", "raw" };

static int read_one(const char *path, const char *format)
{
    size_t n;
    unsigned char *buf = tu_slurp(path, &n);
    int results = 0;
    for (int pass = 0; pass < 2; pass++) {
        vw_ctx *ctx = vw_ctx_new(NULL);
        vw_ctx_set_max_memory(ctx, (size_t)256 << 20);
        vw_ctx_set_warning_handler(ctx, NULL, NULL);
        vw_read_opts o;
        vw_read_opts_init(&o);
        o.allow_detached = 0;
        o.format = pass == 0 ? format : NULL;
        if (strcmp(format, "raw") == 0 && pass == 0) {
            o.raw_dim[0] = 7, o.raw_dim[1] = 5, o.raw_dim[2] = 3;
            o.raw_type = VW_I16;
            o.raw_big_endian = 1;
            o.raw_offset = 4;
        }
        vw_volume *v = NULL;
        int st = vw_volume_read_mem(ctx, &v, buf, n, path, &o);
        if (st != VW_OK) {
            assert_null(v);
            assert_true(strlen(vw_ctx_error(ctx)) > 0);
        } else {
            vw_stats s;
            assert_int_equal(vw_volume_stats(ctx, v, &s), VW_OK);
        }
        vw_volume_free(v);
        assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
        vw_ctx_free(ctx);
        results++;
    }
    free(buf);
    return results;
}

static void test_bad_render_inputs(void **state)
{
    (void)state;
    char dir[512];
    snprintf(dir, sizeof dir, "%s/render", tu_data("bad"));
    DIR *d = opendir(dir);
    assert_non_null(d);
    int total = 0;
    struct dirent *e;
    while ((e = readdir(d))) {
        if (e->d_name[0] == '.')
            continue;
        char path[1024];
        snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
        size_t n;
        unsigned char *buf = tu_slurp(path, &n);
        assert_int_equal(LLVMFuzzerTestOneInput(buf, n), 0);
        free(buf);
        total++;
    }
    closedir(d);
    assert_true(total >= 1);
}

static void test_bad_inputs(void **state)
{
    (void)state;
    int total = 0;
    for (size_t f = 0; f < sizeof formats / sizeof formats[0]; f++) {
        char dir[512];
        snprintf(dir, sizeof dir, "%s", tu_data("bad"));
        size_t len = strlen(dir);
        snprintf(dir + len, sizeof dir - len, "/%s", formats[f]);
        DIR *d = opendir(dir);
        if (!d)
            continue;
        struct dirent *e;
        while ((e = readdir(d))) {
            if (e->d_name[0] == '.')
                continue;
            char path[1024];
            snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
            total += read_one(path, formats[f]);
        }
        closedir(d);
    }
    /* the folder holds at least the MRC header that overflowed an int */
    assert_true(total >= 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_bad_render_inputs),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
