/* tu_cli.h - running the tool in the CLI tests: temporary names, a run
 * that must succeed, a run that must fail with a given message. */
#ifndef VW_TU_CLI_H
#define VW_TU_CLI_H

#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* tu_tmp(name) in one of 8 buffers of its own: several in one command */
static inline const char *T(const char *name)
{
    static char buf[8][512];
    static int next;
    char *b = buf[next++ % 8];
    snprintf(b, sizeof buf[0], "%s", tu_tmp(name));
    return b;
}

/* Runs the tool; fails with its messages unless it exits 0. */
#define RUN_OK(...)                                                                      \
    do {                                                                                 \
        char *err_ = NULL;                                                               \
        if (tu_run(NULL, &err_, __VA_ARGS__) != 0)                                       \
            fail_msg("voxwarp failed: %s", err_);                                        \
        free(err_);                                                                      \
    } while (0)

/* Runs the tool with args; fails unless it exits with status and its
 * stderr contains what. */
static inline void expect(int status, const char *what, const char *args)
{
    char *err = NULL;
    int rc = tu_run(NULL, &err, "%s", args);
    if (rc != status || !strstr(err, what))
        fail_msg("'%s': status %d (expected %d), stderr '%s' lacks '%s'", args, rc, status, err,
                 what);
    free(err);
}

#endif
