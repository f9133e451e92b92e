/* test_cli_output.c - outputs the tool cannot write are reported before
 * any work: a folder under a plain file, a missing folder for render and
 * prep (rotate makes its folders), a read-only folder.  Where the output
 * goes: "-o -" (stdout) for every command that writes one file; FIFOs,
 * devices and symbolic links written through (not replaced); the longest
 * file names; write errors on stdout and a reader of stdout that goes
 * away.  Messages that quote a file's or an argument's bytes are escaped. */
#include "testutil.h"

#include <dirent.h>
#include <fcntl.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char phantom[512];

static int setup(void **state)
{
    (void)state;
    snprintf(phantom, sizeof phantom, "%s", tu_tmp("sphere.nrrd"));
    return tu_run(NULL, NULL, "phantom sphere --size 20 -o '%s'", phantom) == 0 ? 0 : -1;
}

/* The same bytes with -o - as with -o FILE. */
static void same_as_file(const char *cmd, const char *ext)
{
    char file[600], piped[700];
    snprintf(file, sizeof file, "%s", tu_tmp(ext));
    snprintf(piped, sizeof piped, "%s.stdout", file);
    assert_int_equal(tu_run(NULL, NULL, "%s -o '%s'", cmd, file), 0);
    /* tu_run appends its own redirections: they go to the (exit) */
    assert_int_equal(tu_run(NULL, NULL, "%s -o - > '%s'; (exit $?)", cmd, piped), 0);
    size_t a, b;
    unsigned char *x = tu_slurp(file, &a), *y = tu_slurp(piped, &b);
    assert_true(a > 100);
    assert_int_equal(a, b);
    assert_memory_equal(x, y, a);
    free(x);
    free(y);
}

static void test_stdout(void **state)
{
    (void)state;
    char cmd[700];
    same_as_file("phantom shells --size 16", "p.nrrd");
    snprintf(cmd, sizeof cmd, "render '%s' --size 32", phantom);
    same_as_file(cmd, "r.png");
    snprintf(cmd, sizeof cmd, "prep '%s'", phantom);
    same_as_file(cmd, "c.vwc");
    /* prep's summary goes to stderr then, render --json is refused */
    char errfile[600], *err;
    snprintf(errfile, sizeof errfile, "%s", tu_tmp("prep.err"));
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' -o - >/dev/null 2>'%s'; (exit $?)", phantom,
                            errfile), 0);
    size_t n;
    char *msg = (char *)tu_slurp(errfile, &n);
    msg[n] = 0;
    assert_non_null(strstr(msg, "20x20x20 gray"));
    free(msg);
    const char *json[3] = { "render '%s' --json -o -", "prep '%s' --json -o -",
                            "phantom sphere --json -o -%.0s" };
    for (int i = 0; i < 3; i++) {
        char args[700];
        snprintf(args, sizeof args, json[i], phantom);
        assert_int_equal(tu_run(NULL, &err, "%s", args), 2);
        assert_non_null(strstr(err, "--json cannot share stdout"));
        free(err);
    }
}

/* A FIFO gets the image through it (a reader in the background), and
 * stays a FIFO; /dev/null stays a character device. */
static void test_fifo_and_device(void **state)
{
    (void)state;
    const char *dir = tu_mkdir("fifo");
    char fifo[600], got[600];
    snprintf(fifo, sizeof fifo, "%s/view", dir);
    snprintf(got, sizeof got, "%s/got.png", tu_tmpdir());
    assert_int_equal(mkfifo(fifo, 0600), 0);
    /* the reader gives up after 30 s, so a tool that never opens the FIFO
     * fails the test instead of hanging it */
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --size 24 -o '%s' & "
                            "timeout 30 cat '%s' > '%s'; wait $!",
                            phantom, fifo, fifo, got), 0);
    struct stat st;
    assert_int_equal(lstat(fifo, &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img;
    assert_int_equal(vw_png_read(ctx, &img, got), VW_OK);
    assert_int_equal(img->width, 24);
    vw_image_free(img);
    vw_ctx_free(ctx);

    assert_int_equal(tu_run(NULL, NULL, "render '%s' --size 8 -o /dev/null", phantom), 0);
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' -o /dev/null", phantom), 0);
    assert_int_equal(stat("/dev/null", &st), 0);
    assert_true(S_ISCHR(st.st_mode));
}

static int entries(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        n += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
    closedir(d);
    return n;
}

/* -o LINK writes the link's target; the link stays. */
static void test_symlink(void **state)
{
    (void)state;
    const char *d = tu_mkdir("link");
    char dir[512], target[600], link[600];
    snprintf(dir, sizeof dir, "%s", d);
    snprintf(target, sizeof target, "%s/real.vwc", dir);
    snprintf(link, sizeof link, "%s/link.vwc", dir);
    tu_write(target, "old", 3);
    assert_int_equal(symlink("real.vwc", link), 0);
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' -o '%s'", phantom, link), 0);
    struct stat st;
    assert_int_equal(lstat(link, &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_classified *cv;
    assert_int_equal(vw_cache_read(ctx, &cv, target, NULL, 0), VW_OK);
    vw_classified_free(cv);
    vw_ctx_free(ctx);
    assert_int_equal(entries(dir), 2);
}

/* A 255-character name (NAME_MAX) for each writer. */
static void test_longest_name(void **state)
{
    (void)state;
    const char *d = tu_mkdir("long");
    char dir[512], base[256], path[1024];
    snprintf(dir, sizeof dir, "%s", d);
    memset(base, 'x', 251);
    base[251] = 0;
    snprintf(path, sizeof path, "%s/%s.png", dir, base);
    assert_int_equal(tu_run(NULL, NULL, "render '%s' --size 8 -o '%s'", phantom, path), 0);
    snprintf(path, sizeof path, "%s/%s.vwc", dir, base);
    assert_int_equal(tu_run(NULL, NULL, "prep '%s' -o '%s'", phantom, path), 0);
    base[250] = 0;
    snprintf(path, sizeof path, "%s/%s.nrrd", dir, base);
    assert_int_equal(tu_run(NULL, NULL, "phantom ramp --size 8 -o '%s'", path), 0);
    assert_int_equal(entries(dir), 3);
}

/* Runs the tool with stdout going to `to`; *err gets its stderr. */
static int run_to(const char *to, char **err, const char *args)
{
    char errfile[600];
    static int serial;
    snprintf(errfile, sizeof errfile, "%s/to%d.err", tu_tmpdir(), serial++);
    /* tu_run appends its own redirections: they go to the (exit) */
    int st = tu_run(NULL, NULL, "%s >'%s' 2>'%s'; (exit $?)", args, to, errfile);
    size_t n;
    *err = (char *)tu_slurp(errfile, &n);
    (*err)[n] = 0;
    return st;
}

/* A full disk under stdout is an error with a message, for every command
 * (results are flushed at exit, after the command has returned). */
static void test_stdout_full(void **state)
{
    (void)state;
    if (access("/dev/full", W_OK) != 0)
        tu_skip("no /dev/full");
    char args[4][700];
    snprintf(args[0], sizeof args[0], "info '%s'", phantom);
    snprintf(args[1], sizeof args[1], "info --json '%s'", phantom);
    snprintf(args[2], sizeof args[2], "render --json '%s' --size 8 -o '%s'", phantom,
             tu_tmp("full.png"));
    snprintf(args[3], sizeof args[3], "version");
    const char *cmd[4] = { "info", "info", "render", "version" };
    for (int i = 0; i < 4; i++) {
        char *err, want[128];
        int st = run_to("/dev/full", &err, args[i]);
        snprintf(want, sizeof want, "voxwarp %s: writing standard output: No space left on "
                 "device\n", cmd[i]);
        if (st != 1 || strcmp(err, want) != 0)
            fail_msg("%s > /dev/full: status %d, stderr '%s'", args[i], st, err);
        free(err);
    }
    char *err;
    assert_int_equal(run_to("/dev/full", &err, "--help"), 1);
    assert_string_equal(err, "voxwarp: writing standard output: No space left on device\n");
    free(err);
}

/* A reader that goes away (head -c 100) stops a stream with the documented
 * status 141 (128 + SIGPIPE), having stopped cleanly rather than been
 * killed by the signal (which a shell's $? would not tell apart). */
static void test_stream_reader_gone(void **state)
{
    (void)state;
    const char *kind[2] = { "--y4m", "--raw" };
    for (int i = 0; i < 2; i++) {
        int fds[2];
        assert_int_equal(pipe(fds), 0);
        pid_t pid = fork();
        assert_true(pid >= 0);
        if (pid == 0) {
            int null = open("/dev/null", O_WRONLY);
            dup2(fds[1], 1);
            dup2(null, 2);
            close(fds[0]);
            signal(SIGPIPE, SIG_DFL);
            execl(tu_bin(), tu_bin(), "rotate", phantom, "--frames", "200", "--size", "64",
                  kind[i], "-o", "-", (char *)NULL);
            _exit(127);
        }
        close(fds[1]);
        char buf[100];
        size_t got = 0;
        ssize_t n;
        while (got < sizeof buf && (n = read(fds[0], buf + got, sizeof buf - got)) > 0)
            got += (size_t)n;
        assert_int_equal(got, sizeof buf);
        close(fds[0]);
        int ws;
        assert_int_equal(waitpid(pid, &ws, 0), pid);
        if (!WIFEXITED(ws))
            fail_msg("rotate %s: killed by signal %d", kind[i], WTERMSIG(ws));
        assert_int_equal(WEXITSTATUS(ws), 141);
    }
}

/* Control characters, C1 controls and bytes that are not UTF-8 become
 * \xNN; printable UTF-8 stays; a piece that does not fit is left out
 * whole. */
static void test_text_escape(void **state)
{
    (void)state;
    char out[64];
    assert_int_equal(vw_text_escape(out, sizeof out, "a\x1b[31mb\tc"), 15);
    assert_string_equal(out, "a\\x1b[31mb\\x09c");
    vw_text_escape(out, sizeof out, "\xc2\x9b" "2J \xff \xc3\xa9 \xe2\x82\xac \xed\xa0\x80 \x7f");
    assert_string_equal(out, "\\xc2\\x9b2J \\xff \xc3\xa9 \xe2\x82\xac \\xed\\xa0\\x80 \\x7f");
    vw_text_escape(out, sizeof out, "\xe2\x82"); /* cut short */
    assert_string_equal(out, "\\xe2\\x82");
    assert_int_equal(vw_text_escape(out, 6, "ab\x1b"), 2); /* "\x1b" does not fit */
    assert_string_equal(out, "ab");
    assert_int_equal(vw_text_escape(out, 3, "\xc3\xa9\xc3\xa9"), 2);
    assert_string_equal(out, "\xc3\xa9");
}

static int has_raw_controls(const char *s)
{
    for (; *s; s++)
        if ((unsigned char)*s < 0x20 && *s != '\n')
            return 1;
    return 0;
}

/* A hostile header's escape sequence reaches the message escaped, both in
 * the library's message and in the tool's own (an argument). */
static void test_messages_escaped(void **state)
{
    (void)state;
    char path[600];
    snprintf(path, sizeof path, "%s", tu_tmp("esc.nrrd"));
    static const char hdr[] = "NRRD0004\ntype: uint8\ndimension: 3\nsizes: 2 2 2\n"
                              "encoding: raw\nbo\x1b]0;owned\x07gus\xff\n\n12345678";
    tu_write(path, hdr, sizeof hdr - 1);
    char *err;
    assert_int_equal(tu_run(NULL, &err, "info '%s'", path), 1);
    assert_non_null(strstr(err, "bo\\x1b]0;owned\\x07gus\\xff"));
    assert_false(has_raw_controls(err));
    free(err);
    assert_int_equal(tu_run(NULL, &err, "render '%s' --size $(printf '1\\033[2J') -o x.png",
                            path), 2);
    assert_non_null(strstr(err, "\\x1b[2J"));
    assert_false(has_raw_controls(err));
    free(err);
}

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
        cmocka_unit_test(test_stdout),
        cmocka_unit_test(test_fifo_and_device),
        cmocka_unit_test(test_symlink),
        cmocka_unit_test(test_longest_name),
        cmocka_unit_test(test_stdout_full),
        cmocka_unit_test(test_stream_reader_gone),
        cmocka_unit_test(test_text_escape),
        cmocka_unit_test(test_messages_escaped),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
