/* testutil.c - helpers shared by the cmocka tests. */
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

static char path_buf[4096];
static char tmpdir[256];

const char *tu_data(const char *name)
{
    const char *dir = getenv("VW_TEST_DATA");
    snprintf(path_buf, sizeof path_buf, "%s/%s", dir ? dir : "tests/data", name);
    return path_buf;
}

const char *tu_shared(const char *name)
{
    const char *dir = getenv("VW_SAMPLES");
    snprintf(path_buf, sizeof path_buf, "%s/%s", dir ? dir : "samples", name);
    return access(path_buf, R_OK) == 0 ? path_buf : NULL;
}

static void remove_tmpdir(void)
{
    char cmd[512];
    if (tmpdir[0]) {
        snprintf(cmd, sizeof cmd, "rm -rf '%s'", tmpdir);
        if (system(cmd) != 0)
            fprintf(stderr, "could not remove %s\n", tmpdir);
    }
}

vw_view tu_view(int size, double az, double el)
{
    vw_view v;
    vw_view_init(&v);
    v.width = v.height = size;
    v.azimuth = az;
    v.elevation = el;
    return v;
}

const char *tu_tmpdir(void)
{
    if (!tmpdir[0]) {
        const char *base = getenv("TMPDIR");
        snprintf(tmpdir, sizeof tmpdir, "%s/vwtest.XXXXXX", base ? base : "/tmp");
        if (!mkdtemp(tmpdir)) {
            perror("mkdtemp");
            abort();
        }
        atexit(remove_tmpdir);
    }
    return tmpdir;
}

const char *tu_tmp(const char *name)
{
    snprintf(path_buf, sizeof path_buf, "%s/%s", tu_tmpdir(), name);
    return path_buf;
}

const char *tu_mkdir(const char *name)
{
    const char *d = tu_tmp(name);
    assert_int_equal(mkdir(d, 0755), 0);
    return d;
}

vw_ctx *tu_ctx_new(void)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    assert_non_null(ctx);
    return ctx;
}

void tu_ctx_done(vw_ctx *ctx)
{
    assert_int_equal(vw_ctx_memory_in_use(ctx), 0);
    vw_ctx_free(ctx);
}

void tu_write(const char *path, const void *data, size_t n)
{
    FILE *fp = fopen(path, "wb");
    assert_non_null(fp);
    assert_int_equal(fwrite(data, 1, n, fp), n);
    assert_int_equal(fclose(fp), 0);
}

unsigned char *tu_slurp(const char *path, size_t *n)
{
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    fseek(fp, 0, SEEK_END);
    long len = ftell(fp);
    assert_true(len >= 0);
    rewind(fp);
    unsigned char *buf = malloc((size_t)len + 1);
    assert_non_null(buf);
    assert_int_equal(fread(buf, 1, (size_t)len, fp), (size_t)len);
    fclose(fp);
    buf[len] = 0;
    *n = (size_t)len;
    return buf;
}

const char *tu_bin(void)
{
    const char *b = getenv("VW_BIN");
    return b ? b : "build/voxwarp";
}

const char *tu_bin_elf(void)
{
    const char *e = getenv("VW_BIN_ELF");
    return e ? e : tu_bin();
}

static char *slurp(const char *path)
{
    FILE *fp = fopen(path, "rb");
    if (!fp)
        return NULL;
    size_t cap = 4096, n = 0;
    char *buf = malloc(cap);
    size_t got;
    while ((got = fread(buf + n, 1, cap - n - 1, fp)) > 0) {
        n += got;
        if (cap - n < 2) {
            cap *= 2;
            buf = realloc(buf, cap);
        }
    }
    fclose(fp);
    buf[n] = 0;
    return buf;
}

int tu_run(char **out, char **err, const char *fmt, ...)
{
    char args[8192], cmd[16384], outp[512], errp[512];
    static int serial;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(args, sizeof args, fmt, ap);
    va_end(ap);
    snprintf(outp, sizeof outp, "%s/run%d.out", tu_tmpdir(), serial);
    snprintf(errp, sizeof errp, "%s/run%d.err", tu_tmpdir(), serial++);
    snprintf(cmd, sizeof cmd, "%s %s >'%s' 2>'%s' </dev/null", tu_bin(), args, outp, errp);
    int st = system(cmd);
    if (out)
        *out = slurp(outp);
    if (err)
        *err = slurp(errp);
    unlink(outp);
    unlink(errp);
    if (st == -1)
        return -1;
    if (WIFEXITED(st))
        return WEXITSTATUS(st);
    return 128 + WTERMSIG(st);
}

int tu_fifo_drain(const char *fifo, const char *to)
{
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        alarm(30);
        FILE *in = fopen(fifo, "rb"), *out = fopen(to, "wb");
        char buf[4096];
        size_t n;
        while (in && out && (n = fread(buf, 1, sizeof buf, in)) > 0)
            fwrite(buf, 1, n, out);
        _exit(!in || !out || fclose(out) != 0);
    }
    return (int)pid;
}

void tu_fifo_done(int pid)
{
    int ws;
    assert_int_equal(waitpid((pid_t)pid, &ws, 0), (pid_t)pid);
    assert_true(WIFEXITED(ws) && WEXITSTATUS(ws) == 0);
}
