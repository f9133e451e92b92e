/* test_cli_output.c - outputs the tool cannot write are reported before
 * any work: a folder under a plain file, a missing folder for render and
 * prep (rotate makes its folders), a read-only folder. */
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* `args` fails with status 1 and a message naming `what`; the input is a
 * file that does not exist, so a message about the output proves that
 * the output was checked before the input was read. */
static void expect_output_error(const char *args, const char *what)
{
    char *out = NULL, *err = NULL;
    int st = tu_run(&out, &err, "%s", args);
    if (st != 1 || !strstr(err, what) || strstr(err, "missing.nrrd:") || out[0])
        fail_msg("voxwarp %s: status %d, stdout '%s', stderr '%s' (want '%s')", args, st, out,
                 err, what);
    free(out);
    free(err);
}

static void test_unwritable_output_folder(void **state)
{
    (void)state;
    char file[512], in[512], args[2048];
    snprintf(file, sizeof file, "%s", tu_tmp("plain"));
    tu_write(file, "x", 1);
    snprintf(in, sizeof in, "%s", tu_tmp("missing.nrrd"));
    static const char *const cmds[][2] = {
        { "render '%s' --json -o '%s/d/x.png'", "cannot write in folder" },
        { "prep '%s' --json -o '%s/d/x.vwc'", "cannot write in folder" },
        { "rotate '%s' --json --frames 2 -o '%s/d/f_%%04d.png'", "cannot write in folder" },
    };
    for (size_t c = 0; c < sizeof cmds / sizeof cmds[0]; c++) {
        snprintf(args, sizeof args, cmds[c][0], in, file);
        expect_output_error(args, cmds[c][1]);
    }
    /* render and prep do not make folders; rotate does */
    snprintf(args, sizeof args, "render '%s' -o '%s/x.png'", in, tu_tmp("nodir"));
    expect_output_error(args, "does not exist (render does not create folders)");
    snprintf(args, sizeof args, "prep '%s' -o '%s/x.vwc'", in, tu_tmp("nodir"));
    expect_output_error(args, "does not exist (prep does not create folders)");
    char vol[512];
    snprintf(vol, sizeof vol, "%s", tu_tmp("s.nrrd"));
    assert_int_equal(tu_run(NULL, NULL, "phantom sphere --size 8 -o '%s'", vol), 0);
    assert_int_equal(tu_run(NULL, NULL, "rotate '%s' --size 8 --frames 1 -o '%s/a/b/f_%%d.png'",
                            vol, tu_tmp("made")), 0);
    struct stat sb;
    assert_int_equal(stat(tu_tmp("made/a/b/f_0.png"), &sb), 0);
}

/* A read-only folder: made so by its permissions, or for root, whom
 * permissions do not stop, /proc (no regular files can be made there). */
static void test_read_only_folder(void **state)
{
    (void)state;
    char dir[512], in[512], args[2048];
    int root = geteuid() == 0;
    if (root) {
        snprintf(dir, sizeof dir, "/proc");
    } else {
        snprintf(dir, sizeof dir, "%s", tu_mkdir("ro"));
        assert_int_equal(chmod(dir, 0555), 0);
    }
    snprintf(in, sizeof in, "%s", tu_tmp("missing.nrrd"));
    snprintf(args, sizeof args, "render '%s' -o '%s/x.png'", in, dir);
    expect_output_error(args, "cannot write in folder");
    snprintf(args, sizeof args, "rotate '%s' --frames 2 -o '%s/sub/f_%%d.png'", in, dir);
    expect_output_error(args, "cannot write in folder");
    if (!root)
        chmod(dir, 0755);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_unwritable_output_folder),
        cmocka_unit_test(test_read_only_folder),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
