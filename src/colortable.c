/* colortable.c - color tables for label maps: 3D Slicer's color table
 * (.ctbl / .txt: "LABEL NAME R G B A", 0..255 integers) and ITK-SNAP's
 * label description file ("IDX R G B A VIS MSH "NAME"", A in 0..1).
 *
 * Strict, as every reader here: the files come from anywhere.  No count in
 * the file is trusted (the table grows with the labels actually read, each
 * bounded), every field is range-checked, a line longer than 4096 bytes,
 * a NUL byte, a label given twice or two formats mixed in one file are
 * errors naming the file and line. */
#include "vw_internal.h"

#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>

#define CT_MAX_LINE 4096
#define CT_MAX_FILE ((size_t)16 << 20)
#define CT_MAX_TOKENS 12

/* Splits line (modified) into at most CT_MAX_TOKENS tokens: runs of
 * non-blanks, or "..." (the quotes dropped).  The count, or -1 for an
 * unterminated quote, -2 for too many tokens. */
static int tokenize(char *line, char **tok, int *quoted)
{
    int n = 0;
    char *s = line;
    for (;;) {
        while (*s == ' ' || *s == '\t' || *s == '\r')
            s++;
        if (!*s || *s == '#')
            return n;
        if (n == CT_MAX_TOKENS)
            return -2;
        quoted[n] = *s == '"';
        if (quoted[n]) {
            char *e = strchr(s + 1, '"');
            if (!e)
                return -1;
            *e = 0;
            tok[n++] = s + 1;
            s = e + 1;
            continue;
        }
        tok[n++] = s;
        while (*s && *s != ' ' && *s != '\t' && *s != '\r')
            s++;
        if (*s)
            *s++ = 0;
    }
}

/* A whole decimal integer in [lo, hi]. */
static int int_field(const char *s, long lo, long hi, long *out)
{
    char *end;
    errno = 0;
    long v = strtol(s, &end, 10);
    if (end == s || *end || errno || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

static int real_field(const char *s, double lo, double hi, double *out)
{
    char *end;
    errno = 0;
    double v = strtod(s, &end);
    if (end == s || *end || errno || !isfinite(v) || v < lo || v > hi)
        return -1;
    *out = v;
    return 0;
}

/* Room for label in t (entries up to it, undefined ones zero). */
static int grow(vw_ctx *ctx, vw_color_table *t, long label, size_t *cap)
{
    if ((size_t)label < *cap)
        return VW_OK;
    size_t n = *cap ? *cap : 16;
    while (n <= (size_t)label)
        n *= 2;
    vw_label_color *e = vw__calloc(ctx, n, sizeof *e);
    if (!e)
        return ctx->status;
    if (t->entry)
        memcpy(e, t->entry, *cap * sizeof *e);
    vw__free(ctx, t->entry);
    t->entry = e;
    *cap = n;
    return VW_OK;
}

enum { FMT_NONE, FMT_SLICER, FMT_ITKSNAP };

int vw_color_table_parse(vw_ctx *ctx, vw_color_table **out, const char *name, const void *data,
                         size_t len)
{
    *out = NULL;
    if (!name)
        name = "color table";
    if (len > CT_MAX_FILE)
        return vw__err(ctx, VW_ERR_FORMAT, "%s: %zu bytes, more than a color table's 16 MiB",
                       name, len);
    if (memchr(data, 0, len))
        return vw__err(ctx, VW_ERR_FORMAT, "%s: a NUL byte: not a text color table", name);
    vw_color_table *t = vw__calloc(ctx, 1, sizeof *t);
    if (!t)
        return ctx->status;
    t->ctx = ctx;
    t->max_label = -1;
    size_t cap = 0;
    int fmt = FMT_NONE, st = VW_OK;
    const char *p = data, *end = p + len;
    char line[CT_MAX_LINE + 1];
    for (long no = 1; p < end && !st; no++) {
        const char *nl = memchr(p, '\n', (size_t)(end - p));
        size_t n = (size_t)((nl ? nl : end) - p);
        if (n > CT_MAX_LINE) {
            st = vw__err(ctx, VW_ERR_FORMAT, "%s:%ld: a line longer than %d bytes", name, no,
                         CT_MAX_LINE);
            break;
        }
        memcpy(line, p, n);
        line[n] = 0;
        p = nl ? nl + 1 : end;
        char *tok[CT_MAX_TOKENS];
        int q[CT_MAX_TOKENS];
        int nt = tokenize(line, tok, q);
        if (nt == 0)
            continue;
        if (nt < 0) {
            st = vw__err(ctx, VW_ERR_FORMAT, "%s:%ld: %s", name, no,
                         nt == -1 ? "a quote not closed" : "too many fields");
            break;
        }
        /* ITK-SNAP: 7 numbers then the quoted name; Slicer: label, name,
         * four numbers (a name never starts with a digit there) */
        int f = nt == 8 && q[7] ? FMT_ITKSNAP : nt == 6 && !q[1] ? FMT_SLICER : FMT_NONE;
        if (f == FMT_NONE) {
            st = vw__err(ctx, VW_ERR_FORMAT, "%s:%ld: expected LABEL NAME R G B A (3D Slicer) "
                         "or IDX R G B A VIS MSH \"NAME\" (ITK-SNAP), found %d fields", name,
                         no, nt);
            break;
        }
        if (fmt != FMT_NONE && f != fmt) {
            st = vw__err(ctx, VW_ERR_FORMAT, "%s:%ld: a %s line after %s lines (one format a file)", name,
                         no, f == FMT_SLICER ? "3D Slicer" : "ITK-SNAP",
                         fmt == FMT_SLICER ? "3D Slicer" : "ITK-SNAP");
            break;
        }
        fmt = f;
        long label, c[3], vis = 1, msh;
        double alpha;
        const char *bad = NULL;
        int o = f == FMT_SLICER ? 2 : 1; /* the first color field */
        if (int_field(tok[0], 0, VW_MAX_LABEL, &label))
            bad = "a label in 0..65535";
        for (int k = 0; k < 3 && !bad; k++)
            if (int_field(tok[o + k], 0, 255, &c[k]))
                bad = "colors R G B in 0..255";
        if (!bad && f == FMT_SLICER) {
            long a;
            if (int_field(tok[5], 0, 255, &a))
                bad = "an opacity A in 0..255";
            alpha = a / 255.0;
        } else if (!bad) {
            if (real_field(tok[4], 0, 1, &alpha))
                bad = "an opacity A in 0..1";
            else if (int_field(tok[5], 0, 1, &vis) || int_field(tok[6], 0, 1, &msh))
                bad = "VIS and MSH 0 or 1";
        }
        if (bad) {
            st = vw__err(ctx, VW_ERR_FORMAT, "%s:%ld: expected %s", name, no, bad);
            break;
        }
        if ((st = grow(ctx, t, label, &cap))) {
            vw__err_prefix(ctx, "%s:%ld", name, no);
            break;
        }
        vw_label_color *e = &t->entry[label];
        if (e->defined) {
            st = vw__err(ctx, VW_ERR_FORMAT, "%s:%ld: label %ld given twice", name, no, label);
            break;
        }
        e->defined = 1;
        for (int k = 0; k < 3; k++)
            e->rgb[k] = c[k] / 255.0;
        /* a hidden ITK-SNAP label is not drawn */
        e->alpha = vis ? alpha : 0;
        const char *nm = tok[f == FMT_SLICER ? 1 : 7];
        size_t nl2 = strlen(nm);
        if (nl2 >= sizeof e->name)
            nl2 = sizeof e->name - 1;
        memcpy(e->name, nm, nl2);
        e->name[nl2] = 0;
        if (label > t->max_label)
            t->max_label = (int)label;
    }
    if (!st && t->max_label < 0)
        st = vw__err(ctx, VW_ERR_FORMAT, "%s: no labels in this color table", name);
    if (st) {
        vw_color_table_free(t);
        return st;
    }
    *out = t;
    return VW_OK;
}

int vw_color_table_read(vw_ctx *ctx, vw_color_table **out, const char *path)
{
    unsigned char *data = NULL;
    size_t len = 0;
    *out = NULL;
    if (vw__read_file(ctx, path, &data, &len, CT_MAX_FILE + 1))
        return ctx->status;
    int st = vw_color_table_parse(ctx, out, path, data, len);
    vw__free(ctx, data);
    return st;
}

void vw_color_table_free(vw_color_table *t)
{
    if (!t)
        return;
    vw__free(t->ctx, t->entry);
    vw__free(t->ctx, t);
}
