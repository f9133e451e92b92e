/* test_cli_help.c - the help texts of every command: "voxwarp help CMD"
 * is "voxwarp CMD --help", every line fits 80 columns, and an unknown
 * option names the nearest valid one. */
#include "testutil.h"

#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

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

/* Whether `prog` is a program on PATH. */
static int have_program(const char *prog)
{
    char cmd[256];
    snprintf(cmd, sizeof cmd, "command -v '%s' >/dev/null 2>&1", prog);
    return system(cmd) == 0;
}

/* Why example `line` cannot run here (NULL: it can): a sample not
 * fetched, or a pipe into a program that is missing or slow (ffmpeg). */
static const char *cannot_run(const char *line)
{
    const char *s = strstr(line, "samples/");
    if (s) {
        char path[256];
        size_t n = strcspn(s, " '\"");
        snprintf(path, sizeof path, "%.*s", (int)n, s);
        if (access(path, R_OK) != 0)
            return "needs samples/ (sh scripts/fetch-samples.sh)";
    }
    if (strstr(line, "ffmpeg"))
        return "pipes into ffmpeg";
    for (const char *p = strchr(line, '|'); p; p = strchr(p + 1, '|')) {
        char prog[64];
        if (sscanf(p + 1, " %63[^ ]", prog) == 1 && !have_program(prog))
            return "pipes into a program that is not installed";
    }
    return NULL;
}

/* Every example of every --help that starts with "voxwarp " runs from
 * the source tree and exits 0: in a fresh folder per command holding
 * links to tests/ and samples/, with the tool under test first on PATH
 * as "voxwarp" (so examples that call it twice, or through xargs, run it
 * too), in the order given, since a later example may use an earlier
 * one's output.  Lines ending in a backslash continue. */
static void test_help_examples_run(void **state)
{
    (void)state;
    char root[2048], bin[4096], *text, **cmds = commands(&text);
    assert_non_null(getcwd(root, sizeof root));
    if (tu_bin()[0] == '/')
        snprintf(bin, sizeof bin, "%s", tu_bin());
    else
        snprintf(bin, sizeof bin, "%s/%s", root, tu_bin());
    int ran = 0, skipped = 0;
    for (int c = 0; cmds[c]; c++) {
        char *help = NULL, dir[512], cmd[16384];
        assert_int_equal(tu_run(&help, NULL, "%s --help", cmds[c]), 0);
        snprintf(dir, sizeof dir, "%s", tu_mkdir(cmds[c]));
        snprintf(cmd, sizeof cmd, "cd '%s' && mkdir bin && ln -s '%s' bin/voxwarp && "
                 "ln -s '%s/tests' tests && { [ ! -d '%s/samples' ] || ln -s '%s/samples' "
                 "samples; }", dir, bin, root, root, root);
        assert_int_equal(system(cmd), 0);
        char *ex = strstr(help, "\nExamples:\n");
        assert_non_null(ex);
        char line[4096] = "";
        for (char *p = strchr(ex + 1, '\n') + 1; *p && *p != '\n';) {
            char *e = strchr(p, '\n');
            size_t n = e ? (size_t)(e - p) : strlen(p);
            while (n && p[0] == ' ')
                p++, n--;
            strncat(line, p, n < sizeof line - strlen(line) - 1 ? n : sizeof line - strlen(line) - 1);
            p = e ? e + 1 : p + n;
            size_t len = strlen(line);
            if (len && line[len - 1] == '\\') { /* continued */
                line[len - 1] = ' ';
                continue;
            }
            if (strncmp(line, "voxwarp ", 8) == 0) {
                const char *why = cannot_run(line);
                if (why) {
                    print_message("[  SKIP EX ] %s: %s\n", why, line);
                    skipped++;
                } else {
                    snprintf(cmd, sizeof cmd, "cd '%s' && PATH=\"$PWD/bin:$PATH\" && "
                             "{ %s ; } >/dev/null 2>out.err </dev/null", dir, line);
                    int st = system(cmd);
                    if (!WIFEXITED(st) || WEXITSTATUS(st) != 0) {
                        snprintf(cmd, sizeof cmd, "cat '%s/out.err' >&2", dir);
                        if (system(cmd)) { /* the message is only a help */
                        }
                        fail_msg("voxwarp %s --help example fails (%d): %s", cmds[c], st, line);
                    }
                    ran++;
                }
            }
            line[0] = 0;
        }
        free(help);
    }
    free(text);
    assert_true(ran >= 20);
    (void)skipped;
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_help_command),
        cmocka_unit_test(test_help_fits_80_columns),
        cmocka_unit_test(test_unknown_option_suggests),
        cmocka_unit_test(test_closed_pipe_is_141),
        cmocka_unit_test(test_help_examples_run),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
