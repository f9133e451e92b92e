/* test_output_atomic.c - no lost output: every writer of a file (PNG,
 * NRRD, .vwc cache) that fails part-way (here: a file-size limit, as on a
 * full disk) returns an error, leaves no partial or temporary file, and
 * does not destroy an existing file of the same name; a FIFO, a device
 * or a symbolic link is written through, not replaced. */
#include "testutil.h"

#include <dirent.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

enum { W_PNG, W_NRRD, W_CACHE, W_PNG_NOSYNC };

/* fsync counted (this definition takes the C library's place for the
 * library linked into this program); it only has to report success */
static int fsyncs;
int fsync(int fd)
{
    (void)fd;
    fsyncs++;
    return 0;
}

/* Pseudo-random bytes compress badly, so the output exceeds the limit. */
static void noise(uint8_t *p, size_t n)
{
    uint32_t x = 12345;
    for (size_t i = 0; i < n; i++) {
        x = x * 1664525u + 1013904223u;
        p[i] = (uint8_t)(x >> 24);
    }
}

static int write_one(int which, const char *path)
{
    vw_ctx *ctx = vw_ctx_new(NULL);
    int st = VW_ERR_ARG;
    if (which == W_PNG_NOSYNC)
        vw_ctx_set_file_sync(ctx, 0);
    if (which == W_PNG || which == W_PNG_NOSYNC) {
        vw_image *img;
        if (vw_image_new(ctx, &img, 256, 256, 3, 8) != VW_OK)
            return VW_ERR_NOMEM;
        noise(img->data, img->stride * 256);
        st = vw_png_write(ctx, path, img, 6);
        vw_image_free(img);
    } else if (which == W_NRRD) {
        vw_volume *v;
        size_t dim[3] = { 64, 64, 16 };
        if (vw_volume_new(ctx, &v, dim, VW_U16) != VW_OK)
            return VW_ERR_NOMEM;
        noise(v->data, 64 * 64 * 16 * 2);
        st = vw_volume_write_nrrd(ctx, v, path, 0);
        vw_volume_free(v);
    } else {
        vw_classified *cv;
        size_t dim[3] = { 32, 32, 32 };
        double sp[3] = { 1, 1, 1 };
        if (vw_classified_new(ctx, &cv, dim, sp, 3) != VW_OK)
            return VW_ERR_NOMEM;
        noise(cv->data, 32 * 32 * 32 * 4);
        st = vw_cache_write(ctx, path, cv, "test");
        vw_classified_free(cv);
    }
    vw_ctx_free(ctx);
    return st;
}

/* Runs the writer in a child limited to `limit` bytes per file; returns
 * the child's status from write_one (as a small positive number). */
static int write_limited(int which, const char *path, rlim_t limit)
{
    pid_t pid = fork();
    assert_true(pid >= 0);
    if (pid == 0) {
        /* With SIGXFSZ ignored, a write past the limit fails with EFBIG:
         * exactly what a full disk looks like to the writer. */
        signal(SIGXFSZ, SIG_IGN);
        struct rlimit rl = { limit, limit };
        setrlimit(RLIMIT_FSIZE, &rl);
        _exit(-write_one(which, path));
    }
    int ws;
    assert_int_equal(waitpid(pid, &ws, 0), pid);
    assert_true(WIFEXITED(ws));
    return WEXITSTATUS(ws);
}

static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    assert_non_null(d);
    int n = 0;
    struct dirent *e;
    while ((e = readdir(d)))
        if (e->d_name[0] != '.')
            n++;
    closedir(d);
    return n;
}

static void check_writer(int which, const char *name)
{
    char dir[512], path[600];
    snprintf(dir, sizeof dir, "%s", tu_tmp(name));
    assert_int_equal(mkdir(dir, 0755), 0);
    snprintf(path, sizeof path, "%s/out", dir);
    const char old[] = "the previous output, which must survive";
    tu_write(path, old, sizeof old);

    /* A full disk: an error, the old file intact, no temporary left. */
    assert_int_equal(write_limited(which, path, 4096), -VW_ERR_IO);
    FILE *fp = fopen(path, "rb");
    assert_non_null(fp);
    char buf[sizeof old] = { 0 };
    assert_int_equal(fread(buf, 1, sizeof buf, fp), sizeof old);
    fclose(fp);
    assert_memory_equal(buf, old, sizeof old);
    assert_int_equal(count_entries(dir), 1);

    /* Without the limit the same write replaces it completely. */
    assert_int_equal(write_limited(which, path, RLIM_INFINITY), 0);
    assert_int_equal(count_entries(dir), 1);
}

static void test_png_full_disk(void **s) { (void)s; check_writer(W_PNG, "png"); }
static void test_nrrd_full_disk(void **s) { (void)s; check_writer(W_NRRD, "nrrd"); }
static void test_cache_full_disk(void **s) { (void)s; check_writer(W_CACHE, "cache"); }

/* Without the fsync per file the write is as atomic: temporary name, and
 * the rename only after the complete write. */
static void test_png_full_disk_nosync(void **s) { (void)s; check_writer(W_PNG_NOSYNC, "png-ns"); }

/* A file is fsynced before its rename unless the context says not to;
 * vw_sync_dir then syncs the folder (of a file, or the folder itself). */
static void test_file_sync(void **s)
{
    (void)s;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img;
    char path[600];
    snprintf(path, sizeof path, "%s", tu_tmp("sync.png"));
    assert_int_equal(vw_image_new(ctx, &img, 8, 8, 1, 8), VW_OK);
    fsyncs = 0;
    assert_int_equal(vw_png_write(ctx, path, img, 1), VW_OK);
    assert_int_equal(fsyncs, 1);
    vw_ctx_set_file_sync(ctx, 0);
    assert_int_equal(vw_png_write(ctx, path, img, 1), VW_OK);
    assert_int_equal(fsyncs, 1);
    vw_image *back = NULL;
    assert_int_equal(vw_png_read(ctx, &back, path), VW_OK);
    assert_int_equal(back->width, 8);
    vw_image_free(back);
    assert_int_equal(vw_sync_dir(ctx, path), VW_OK);
    assert_int_equal(fsyncs, 2);
    assert_int_equal(vw_sync_dir(ctx, tu_tmpdir()), VW_OK);
    assert_int_equal(vw_sync_dir(ctx, "relative-name.png"), VW_OK); /* "." */
    vw_ctx_set_file_sync(ctx, 1);
    assert_int_equal(vw_png_write(ctx, path, img, 1), VW_OK);
    assert_int_equal(fsyncs, 5);
    assert_int_equal(vw_sync_dir(ctx, "/nonexistent-folder/x.png"), VW_ERR_IO);
    assert_non_null(strstr(vw_ctx_error(ctx), "/nonexistent-folder/x.png"));
    vw_image_free(img);
    vw_ctx_free(ctx);
}

static void test_unwritable_folder(void **s)
{
    (void)s;
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img;
    assert_int_equal(vw_image_new(ctx, &img, 4, 4, 1, 8), VW_OK);
    assert_int_equal(vw_png_write(ctx, "/nonexistent-folder/x.png", img, 1), VW_ERR_IO);
    assert_non_null(strstr(vw_ctx_error(ctx), "/nonexistent-folder/x.png"));
    vw_image_free(img);
    vw_ctx_free(ctx);
}

/* Writing to a FIFO: the bytes go to its reader (a child copying them to
 * a file), the FIFO stays a FIFO, no temporary file is left. */
static void check_fifo(int which, const char *name)
{
    const char *dir = tu_mkdir(name);
    char fifo[600], got[600];
    snprintf(fifo, sizeof fifo, "%s/out", dir);
    snprintf(got, sizeof got, "%s.got", dir);
    assert_int_equal(mkfifo(fifo, 0600), 0);
    int pid = tu_fifo_drain(fifo, got);
    assert_int_equal(write_one(which, fifo), VW_OK);
    tu_fifo_done(pid);
    struct stat st;
    assert_int_equal(lstat(fifo, &st), 0);
    assert_true(S_ISFIFO(st.st_mode));
    assert_int_equal(count_entries(dir), 1);
    /* the reader got the whole file: the same bytes as a regular write */
    char plain[600];
    snprintf(plain, sizeof plain, "%s.plain", dir);
    assert_int_equal(write_one(which, plain), VW_OK);
    struct stat a, b;
    assert_int_equal(stat(got, &a), 0);
    assert_int_equal(stat(plain, &b), 0);
    assert_true(a.st_size > 1000);
    assert_int_equal(a.st_size, b.st_size);
}

static void test_png_fifo(void **s) { (void)s; check_fifo(W_PNG, "png-fifo"); }
static void test_nrrd_fifo(void **s) { (void)s; check_fifo(W_NRRD, "nrrd-fifo"); }
static void test_cache_fifo(void **s) { (void)s; check_fifo(W_CACHE, "cache-fifo"); }

/* A symbolic link (relative, in another folder) is followed: the target is
 * replaced, the link stays a link, no temporary is left in either folder. */
static void test_symlink_followed(void **s)
{
    (void)s;
    char dir[512], sub[600], target[700], link[700];
    snprintf(dir, sizeof dir, "%s", tu_mkdir("symlink"));
    snprintf(sub, sizeof sub, "%s/sub", dir);
    assert_int_equal(mkdir(sub, 0755), 0);
    snprintf(target, sizeof target, "%s/target", dir);
    snprintf(link, sizeof link, "%s/link", sub);
    tu_write(target, "old", 3);
    assert_int_equal(symlink("../target", link), 0);
    assert_int_equal(write_one(W_PNG, link), VW_OK);
    struct stat st;
    assert_int_equal(lstat(link, &st), 0);
    assert_true(S_ISLNK(st.st_mode));
    assert_int_equal(lstat(target, &st), 0);
    assert_true(S_ISREG(st.st_mode) && st.st_size > 1000);
    assert_int_equal(count_entries(dir), 2); /* target and sub */
    assert_int_equal(count_entries(sub), 1);
    /* a dangling link creates its target */
    assert_int_equal(unlink(target), 0);
    assert_int_equal(write_one(W_NRRD, link), VW_OK);
    assert_int_equal(lstat(target, &st), 0);
    assert_true(S_ISREG(st.st_mode) && st.st_size > 1000);
}

/* A character device is written, not replaced by a regular file. */
static void test_dev_null(void **s)
{
    (void)s;
    assert_int_equal(write_one(W_PNG, "/dev/null"), VW_OK);
    assert_int_equal(write_one(W_CACHE, "/dev/null"), VW_OK);
    struct stat st;
    assert_int_equal(stat("/dev/null", &st), 0);
    assert_true(S_ISCHR(st.st_mode));
}

/* A name of NAME_MAX (255) characters: the temporary name is short. */
static void test_longest_name(void **s)
{
    (void)s;
    const char *dir = tu_mkdir("long");
    char name[256], path[1024];
    memset(name, 'n', 255);
    name[255] = 0;
    snprintf(path, sizeof path, "%s/%s", dir, name);
    assert_int_equal(write_one(W_PNG, path), VW_OK);
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    assert_int_equal(count_entries(dir), 1);
}

/* A new file gets the permissions the umask allows, a replaced one keeps
 * its own (the temporary file is made with them, not with 0600). */
static void test_permissions(void **s)
{
    (void)s;
    const char *dir = tu_mkdir("perm");
    char path[600];
    snprintf(path, sizeof path, "%s/out", dir);
    mode_t old = umask(027);
    assert_int_equal(write_one(W_PNG, path), VW_OK);
    umask(old);
    struct stat st;
    assert_int_equal(stat(path, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0640);
    assert_int_equal(chmod(path, 0604), 0);
    assert_int_equal(write_one(W_NRRD, path), VW_OK);
    assert_int_equal(stat(path, &st), 0);
    assert_int_equal(st.st_mode & 0777, 0604);
}

/* A directory is an error naming the file, not a rename over it. */
static void test_directory(void **s)
{
    (void)s;
    const char *dir = tu_mkdir("isdir");
    vw_ctx *ctx = vw_ctx_new(NULL);
    vw_image *img;
    assert_int_equal(vw_image_new(ctx, &img, 4, 4, 1, 8), VW_OK);
    assert_int_equal(vw_png_write(ctx, dir, img, 1), VW_ERR_IO);
    assert_non_null(strstr(vw_ctx_error(ctx), "Is a directory"));
    vw_image_free(img);
    vw_ctx_free(ctx);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_png_full_disk),
        cmocka_unit_test(test_nrrd_full_disk),
        cmocka_unit_test(test_cache_full_disk),
        cmocka_unit_test(test_unwritable_folder),
        cmocka_unit_test(test_png_full_disk_nosync),
        cmocka_unit_test(test_file_sync),
        cmocka_unit_test(test_png_fifo),
        cmocka_unit_test(test_nrrd_fifo),
        cmocka_unit_test(test_cache_fifo),
        cmocka_unit_test(test_symlink_followed),
        cmocka_unit_test(test_dev_null),
        cmocka_unit_test(test_longest_name),
        cmocka_unit_test(test_directory),
        cmocka_unit_test(test_permissions),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
