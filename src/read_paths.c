/* read_paths.c - file lists from one name: a folder, a glob or a printf
 * pattern, in natural order.  Shared by the slice stack (read_stack.c) and
 * the DICOM series reader (read_dicom.c), and by format detection (read.c:
 * a pattern names a stack). */
#include "read_internal.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <glob.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

int vw__natcmp(const char *a, const char *b)
{
    while (*a && *b) {
        if (isdigit((unsigned char)*a) && isdigit((unsigned char)*b)) {
            const char *za = a, *zb = b;
            while (*za == '0')
                za++;
            while (*zb == '0')
                zb++;
            size_t la = 0, lb = 0;
            while (isdigit((unsigned char)za[la]))
                la++;
            while (isdigit((unsigned char)zb[lb]))
                lb++;
            if (la != lb)
                return la < lb ? -1 : 1;
            int c = memcmp(za, zb, la);
            if (c)
                return c;
            /* equal values: fewer leading zeros first, then go on */
            if (za - a != zb - b)
                return (za - a) < (zb - b) ? -1 : 1;
            a = za + la;
            b = zb + lb;
            continue;
        }
        if (*a != *b)
            return (unsigned char)*a < (unsigned char)*b ? -1 : 1;
        a++;
        b++;
    }
    return (unsigned char)*a - (unsigned char)*b;
}

static int natcmp_ptr(const void *a, const void *b)
{
    return vw__natcmp(*(char *const *)a, *(char *const *)b);
}

void vw__paths_free(vw_ctx *ctx, char **paths, size_t n)
{
    if (!paths)
        return;
    for (size_t i = 0; i < n; i++)
        vw__free(ctx, paths[i]);
    vw__free(ctx, paths);
}

typedef struct pathlist {
    char **v;
    size_t n, cap;
} pathlist;

static int pathlist_add(vw_ctx *ctx, pathlist *l, const char *dir, const char *name)
{
    if (l->n == l->cap) {
        size_t cap = l->cap ? 2 * l->cap : 64;
        char **v = vw__realloc(ctx, l->v, cap * sizeof *v);
        if (!v)
            return ctx->status;
        l->v = v;
        l->cap = cap;
    }
    size_t len = (dir ? strlen(dir) + 1 : 0) + strlen(name) + 1;
    char *p = vw__malloc(ctx, len);
    if (!p)
        return ctx->status;
    if (dir)
        snprintf(p, len, "%s/%s", dir, name);
    else
        snprintf(p, len, "%s", name);
    l->v[l->n++] = p;
    return VW_OK;
}

static int is_regular(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static int list_folder(vw_ctx *ctx, const char *dir, int (*accept)(const char *),
                       pathlist *l)
{
    DIR *d = opendir(dir);
    if (!d)
        return vw__err(ctx, VW_ERR_IO, "reading %s: %s", dir, strerror(errno));
    struct dirent *e;
    int st = VW_OK;
    while (!st && (e = readdir(d)) != NULL) {
        if (e->d_name[0] == '.')
            continue;
        st = pathlist_add(ctx, l, dir, e->d_name);
        if (!st && (!is_regular(l->v[l->n - 1]) || (accept && !accept(l->v[l->n - 1]))))
            vw__free(ctx, l->v[--l->n]);
    }
    closedir(d);
    return st;
}

static int list_glob(vw_ctx *ctx, const char *pattern, pathlist *l)
{
    glob_t g;
    int r = glob(pattern, GLOB_NOSORT, NULL, &g);
    if (r == GLOB_NOMATCH)
        return vw__err(ctx, VW_ERR_IO, "reading %s: no file matches", pattern);
    if (r != 0)
        return vw__err(ctx, VW_ERR_IO, "reading %s: cannot expand the pattern", pattern);
    int st = VW_OK;
    for (size_t i = 0; !st && i < g.gl_pathc; i++)
        if (is_regular(g.gl_pathv[i]))
            st = pathlist_add(ctx, l, NULL, g.gl_pathv[i]);
    globfree(&g);
    return st;
}

/* A printf pattern holds exactly one %d / %i / %u conversion (flags '0',
 * '-', ' ', '+' and a width allowed) and otherwise only "%%". */
static int printf_conversions(const char *s)
{
    int n = 0;
    for (; *s; s++) {
        if (*s != '%')
            continue;
        if (s[1] == '%') {
            s++;
            continue;
        }
        s++;
        while (*s && strchr("0- +", *s))
            s++;
        while (isdigit((unsigned char)*s))
            s++;
        if (*s != 'd' && *s != 'i' && *s != 'u')
            return -1;
        n++;
    }
    return n;
}

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wformat-nonliteral"
static int list_pattern(vw_ctx *ctx, const char *pattern, pathlist *l)
{
    size_t len = strlen(pattern) + 32;
    char *buf = vw__malloc(ctx, len);
    if (!buf)
        return ctx->status;
    int st = VW_OK;
    /* validated above: one integer conversion, so this is safe */
    int first = 0;
    snprintf(buf, len, pattern, 0);
    if (!is_regular(buf))
        first = 1;
    for (int i = first; !st && i < 1000000000; i++) {
        snprintf(buf, len, pattern, i);
        if (!is_regular(buf))
            break;
        st = pathlist_add(ctx, l, NULL, buf);
    }
    if (!st && l->n == 0) {
        snprintf(buf, len, pattern, 1);
        st = vw__err(ctx, VW_ERR_IO, "reading %s: no file (tried numbers 0 and 1: %s)",
                     pattern, buf);
    }
    vw__free(ctx, buf);
    return st;
}
#pragma GCC diagnostic pop

int vw__paths_list(vw_ctx *ctx, const char *spec, int (*accept)(const char *), char ***paths,
                   size_t *n)
{
    pathlist l = { NULL, 0, 0 };
    struct stat st;
    int status, conv = printf_conversions(spec);
    *paths = NULL;
    *n = 0;
    if (stat(spec, &st) == 0 && S_ISDIR(st.st_mode))
        status = list_folder(ctx, spec, accept, &l);
    else if (strpbrk(spec, "*?["))
        status = list_glob(ctx, spec, &l);
    else if (conv == 1)
        status = list_pattern(ctx, spec, &l);
    else if (conv > 1 || conv < 0)
        return vw__err(ctx, VW_ERR_ARG, "reading %s: a slice pattern needs exactly one "
                       "integer conversion such as %%03d", spec);
    else if (stat(spec, &st) == 0 && S_ISREG(st.st_mode))
        status = pathlist_add(ctx, &l, NULL, spec);
    else
        return vw__err(ctx, VW_ERR_IO, "reading %s: no such file or folder", spec);
    if (!status && l.n == 0)
        status = vw__err(ctx, VW_ERR_IO, "reading %s: no image files there", spec);
    if (status) {
        vw__paths_free(ctx, l.v, l.n);
        return status;
    }
    qsort(l.v, l.n, sizeof *l.v, natcmp_ptr);
    *paths = l.v;
    *n = l.n;
    return VW_OK;
}

int vw__path_is_pattern(const char *s)
{
    return printf_conversions(s) > 0;
}
