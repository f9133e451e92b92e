/* test_cli_help.c - the help texts of every command: "voxwarp help CMD"
 * is "voxwarp CMD --help", every line fits 80 columns, and an unknown
 * option names the nearest valid one. */
#include "testutil.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>

/* The commands 'voxwarp --help' lists, as a NULL-terminated array (the
 * names point into one malloc'd block, freed with the array's text). */
static char **commands(char **text)
{
    assert_int_equal(tu_run(text, NULL, "--help"), 0);
    static char *list[32];
    int n = 0;
    char *p = strstr(*text, "Commands:\n");
    assert_non_null(p);
    for (p = strchr(p, '\n') + 1; p[0] == ' ' && p[1] == ' ' && p[2] != ' ' && n < 31;) {
        char *name = p + 2, *end = strchr(name, ' ');
        p = strchr(p, '\n') + 1;
        *end = 0;
        list[n++] = name;
    }
    list[n] = NULL;
    assert_true(n >= 7);
    return list;
}

static void test_help_command(void **state)
{
    (void)state;
    char *text, **cmds = commands(&text);
    for (int c = 0; cmds[c]; c++) {
        char *a = NULL, *b = NULL;
        assert_int_equal(tu_run(&a, NULL, "help %s", cmds[c]), 0);
        assert_int_equal(tu_run(&b, NULL, "%s --help", cmds[c]), 0);
        if (strcmp(a, b) != 0 || strlen(a) < 100)
            fail_msg("voxwarp help %s differs from voxwarp %s --help", cmds[c], cmds[c]);
        free(a);
        free(b);
    }
    free(text);
    char *err = NULL;
    assert_int_equal(tu_run(NULL, &err, "help no-such-command"), 2);
    assert_non_null(strstr(err, "unknown command 'no-such-command'"));
    free(err);
}

/* Lines longer than 80 columns in text (NULL: none), as a message. */
static int long_line(const char *text, char *why, size_t n)
{
    for (const char *p = text; *p;) {
        const char *e = strchr(p, '\n');
        size_t len = e ? (size_t)(e - p) : strlen(p);
        if (len > 80) {
            snprintf(why, n, "%zu columns: %.*s", len, (int)len, p);
            return 1;
        }
        p += len + (e != NULL);
    }
    return 0;
}

static void test_help_fits_80_columns(void **state)
{
    (void)state;
    char *text, **cmds = commands(&text), why[600];
    if (long_line(text, why, sizeof why))
        fail_msg("voxwarp --help: %s", why);
    for (int c = 0; cmds[c]; c++) {
        char *out = NULL;
        assert_int_equal(tu_run(&out, NULL, "%s --help", cmds[c]), 0);
        if (long_line(out, why, sizeof why))
            fail_msg("voxwarp %s --help: %s", cmds[c], why);
        free(out);
    }
    free(text);
    assert_false(long_line("short\n", why, sizeof why)); /* the check can pass */
    assert_true(long_line("x\n" "0123456789012345678901234567890123456789"
                          "01234567890123456789012345678901234567890\n", why, sizeof why));
}

/* An unknown option: one line naming the nearest option and --help, not
 * the whole list. */
static void test_unknown_option_suggests(void **state)
{
    (void)state;
    static const char *const cases[][3] = {
        { "render x --azimth 3", "unknown option '--azimth'; did you mean --azimuth?", "" },
        { "rotate x --frame-rnage 1/2", "did you mean --frame-range?", "" },
        { "render x --rendrer raycast", "did you mean --renderer?", "" },
        { "render x --azi 3", "did you mean --azimuth?", "" }, /* the one it begins */
        { "render x -azimuth 3", "unknown option '-azimuth'; did you mean --azimuth?", "" },
        { "prep x --hlep", "did you mean --help?", "" },
        { "version --jsn", "did you mean --json?", "" },
        { "info x --qwertyuiop", "unknown option '--qwertyuiop' (voxwarp info --help", "mean" },
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char *err = NULL;
        int st = tu_run(NULL, &err, "%s", cases[i][0]);
        if (st != 2 || !strstr(err, cases[i][1]) || !strstr(err, "--help lists the options") ||
            (cases[i][2][0] && strstr(err, cases[i][2])) || strchr(err, '\n') != strrchr(err, '\n') ||
            strlen(err) > 160)
            fail_msg("voxwarp %s: status %d, stderr %s", cases[i][0], st, err);
        free(err);
    }
}

/* A reader that closes the stream early ends the tool by SIGPIPE: the
 * shell's status 141, which the help texts document. */
static void test_closed_pipe_is_141(void **state)
{
    (void)state;
    char vol[512], cmd[1200];
    snprintf(vol, sizeof vol, "%s", tu_tmp("pipe.nrrd"));
    assert_int_equal(tu_run(NULL, NULL, "phantom sphere --size 16 -o '%s'", vol), 0);
    snprintf(cmd, sizeof cmd, "exec %s rotate '%s' --size 64 --frames 400 -o - --raw 2>/dev/null",
             tu_bin(), vol);
    signal(SIGPIPE, SIG_DFL); /* what a shell gives its pipelines */
    FILE *fp = popen(cmd, "r");
    assert_non_null(fp);
    char buf[100];
    assert_int_equal(fread(buf, 1, sizeof buf, fp), sizeof buf);
    int st = pclose(fp);
    int status = WIFSIGNALED(st) ? 128 + WTERMSIG(st) : WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    assert_int_equal(status, 141);
    char *out = NULL;
    assert_int_equal(tu_run(&out, NULL, "--help"), 0);
    assert_non_null(strstr(out, "141 stdout was a pipe"));
    free(out);
    assert_int_equal(tu_run(&out, NULL, "rotate --help"), 0);
    assert_non_null(strstr(out, "141 with -o -"));
    free(out);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_help_command),
        cmocka_unit_test(test_help_fits_80_columns),
        cmocka_unit_test(test_unknown_option_suggests),
        cmocka_unit_test(test_closed_pipe_is_141),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
