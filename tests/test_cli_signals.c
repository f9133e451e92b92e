/* test_cli_signals.c - every signal a terminal, a pipe, a scheduler or a
 * resource limit sends to end a process stops a rotation cleanly: the
 * documented status 128 + the signal, every frame file complete, no
 * temporary file (hidden or not) left in the folder; and jobs that all
 * fail at once report it once. */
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

static char volume[512];

static int setup(void **state)
{
    (void)state;
    snprintf(volume, sizeof volume, "%s", tu_tmp("ball.nrrd"));
    return tu_run(NULL, NULL, "phantom sphere --size 24 -o '%s'", volume) == 0 ? 0 : -1;
}

static void interrupt_rotate(int sig, const char *sub)
{
#if defined(__SANITIZE_THREAD__)
    /* ThreadSanitizer delivers an asynchronous signal at its own safe
     * points, not when it arrives: on a loaded machine a signal that
     * reaches a thread about to end was seen lost (the rotation ran to
     * its end) or the process crashed inside the runtime, in a build
     * whose other runs never do either.  The other builds, ASan's
     * included, run these tests. */
    (void)sig;
    (void)sub;
    tu_skip("ThreadSanitizer defers asynchronous signals to its own safe points");
#endif
    char dir[600], pattern[700], first[800];
    snprintf(dir, sizeof dir, "%s", tu_mkdir(sub));
    snprintf(pattern, sizeof pattern, "%s/f_%%05d.png", dir);
    snprintf(first, sizeof first, "%s/f_00000.png", dir);
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        int fd = open("/dev/null", O_WRONLY);
        dup2(fd, 1);
        dup2(fd, 2);
        /* the test runner's own dispositions must not leak in */
        signal(sig, SIG_DFL);
        execl(tu_bin(), tu_bin(), "rotate", volume, "--size", "48x48", "--frames", "20000",
              "--png-level", "9", "-o", pattern, (char *)NULL);
        _exit(127);
    }
    for (int i = 0; i < 3000 && access(first, F_OK) != 0; i++) {
        struct timespec ts = { 0, 10000000L };
        nanosleep(&ts, NULL);
    }
    assert_int_equal(access(first, F_OK), 0);
    kill(pid, sig);
    int st;
    assert_int_equal(waitpid(pid, &st, 0), pid);
    if (!WIFEXITED(st))
        fail_msg("signal %d: rotate was killed by signal %d", sig,
                 WIFSIGNALED(st) ? WTERMSIG(st) : -1);
    assert_int_equal(WEXITSTATUS(st), 128 + sig);

    vw_ctx *ctx = vw_ctx_new(NULL);
    DIR *d = opendir(dir);
    assert_non_null(d);
    struct dirent *e;
    int files = 0;
    while ((e = readdir(d))) {
        const char *name = e->d_name;
        if (!strcmp(name, ".") || !strcmp(name, ".."))
            continue;
        /* only frame names: a temporary file has another */
        if (strlen(name) != strlen("f_00000.png") || strncmp(name, "f_", 2) ||
            strcmp(name + 7, ".png"))
            fail_msg("signal %d left %s", sig, name);
        char path[1400];
        snprintf(path, sizeof path, "%s/%s", dir, name);
        vw_image *img = NULL;
        assert_int_equal(vw_png_read(ctx, &img, path), VW_OK);
        vw_image_free(img);
        files++;
    }
    closedir(d);
    assert_true(files >= 1 && files < 20000);
    vw_ctx_free(ctx);
}

static void test_hup(void **s) { (void)s; interrupt_rotate(SIGHUP, "hup"); }
static void test_int(void **s) { (void)s; interrupt_rotate(SIGINT, "int"); }
static void test_pipe(void **s) { (void)s; interrupt_rotate(SIGPIPE, "pipe"); }
static void test_alrm(void **s) { (void)s; interrupt_rotate(SIGALRM, "alrm"); }
static void test_term(void **s) { (void)s; interrupt_rotate(SIGTERM, "term"); }
static void test_usr1(void **s) { (void)s; interrupt_rotate(SIGUSR1, "usr1"); }
static void test_usr2(void **s) { (void)s; interrupt_rotate(SIGUSR2, "usr2"); }
static void test_xcpu(void **s) { (void)s; interrupt_rotate(SIGXCPU, "xcpu"); }
static void test_xfsz(void **s) { (void)s; interrupt_rotate(SIGXFSZ, "xfsz"); }

/* Every frame failing at once (its folder, one per frame, does not
 * exist): the jobs in flight all fail for the same reason, and one
 * message says it, with the reason. */
static void test_failing_jobs_one_message(void **state)
{
    (void)state;
    char *err;
    int st = tu_run(NULL, &err, "rotate '%s' --size 512 --jobs 4 --frames 40 -o '%s/no%%d/f.png'",
                    volume, tu_tmpdir());
    assert_int_equal(st, 1);
    int lines = 0;
    for (const char *p = err; *p; p++)
        lines += *p == '\n';
    if (lines != 1 || !strstr(err, "No such file or directory"))
        fail_msg("stderr: %s", err);
    free(err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_hup),  cmocka_unit_test(test_int),  cmocka_unit_test(test_pipe),
        cmocka_unit_test(test_alrm), cmocka_unit_test(test_term), cmocka_unit_test(test_usr1),
        cmocka_unit_test(test_usr2), cmocka_unit_test(test_xcpu), cmocka_unit_test(test_xfsz),
        cmocka_unit_test(test_failing_jobs_one_message),
    };
    return cmocka_run_group_tests(tests, setup, NULL);
}
