/* testutil.h - helpers shared by the cmocka tests. */
#ifndef VW_TESTUTIL_H
#define VW_TESTUTIL_H

#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <cmocka.h>

#include "voxwarp.h"

/* Path of a file in tests/data (static buffer, valid until the next call). */
const char *tu_data(const char *name);
/* Path of a sample fetched by scripts/fetch-samples.sh into samples/ (or
 * $VW_SAMPLES), or NULL if it is not there; tests that need it call skip()
 * then. */
const char *tu_shared(const char *name);
/* A fresh temporary folder for this test process (created once, removed at
 * exit), and a path inside it (static buffer). */
const char *tu_tmpdir(void);
/* A view of size x size pixels at azimuth az, elevation el (degrees),
 * the other fields vw_view_init's. */
vw_view tu_view(int size, double az, double el);
const char *tu_tmp(const char *name);
/* A fresh temporary folder tu_tmp(name) (path in a static buffer). */
const char *tu_mkdir(const char *name);
/* A new context (fails the test if NULL), and its release after checking
 * that everything allocated through it was freed. */
vw_ctx *tu_ctx_new(void);
void tu_ctx_done(vw_ctx *ctx);
/* Writes n bytes to path; fails the test on error. */
void tu_write(const char *path, const void *data, size_t n);
/* The bytes of the file at path (malloc'd, with a NUL after the n bytes
 * put in *n); fails the test if it cannot be read. */
unsigned char *tu_slurp(const char *path, size_t *n);
/* Runs "$VW_BIN args..." through sh with stdout and stderr captured into
 * *out and *err (malloc'd, may be NULL to discard); returns the exit status
 * (or 128 + signal). */
int tu_run(char **out, char **err, const char *fmt, ...) __attribute__((format(printf, 3, 4)));
/* Skips the current test, printing why just before cmocka's "[  SKIPPED ]"
 * line (tests/run.sh lists every skipped test with its reason). */
#define tu_skip(why)                                                           \
    do {                                                                       \
        print_message("[  REASON  ] %s\n", (why));                             \
        skip();                                                                \
    } while (0)
/* A child process that copies what it reads from the FIFO `fifo` into the
 * file `to` (giving up after 30 s, so a writer that never opens the FIFO
 * fails a test instead of hanging it); tu_fifo_done waits for it and
 * fails the test unless it copied cleanly. */
int tu_fifo_drain(const char *fifo, const char *to);
void tu_fifo_done(int pid);
/* Path of the voxwarp tool under test. */
const char *tu_bin(void);
/* The tool's ELF file, for tests that inspect the binary rather than run
 * it: $VW_BIN_ELF when VW_BIN is a wrapper (scripts/cross-test.sh's qemu
 * script), else tu_bin(). */
const char *tu_bin_elf(void);

#endif
