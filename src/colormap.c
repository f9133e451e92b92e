/* colormap.c - colormaps for the projection modes: the named maps, a text
 * table of control points and ParaView's JSON colormap format, and the
 * mapping of a projected value image to an 8-bit image.
 *
 * Every map is a list of control points (x in 0..1 increasing, r g b a)
 * evaluated piecewise linearly, so the named tables, a user's table and a
 * ParaView map are one thing to the renderer.  Parsers are strict: a file
 * is either entirely understood or refused with its line (text) or byte
 * offset (JSON), never half used; sizes and nesting are bounded so that a
 * hostile file costs at most a bounded amount of memory and stack. */
#include "render_common.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>

#include "colormap_tables.h"

/* A colormap file is a few kilobytes; a limit keeps a mistaken path (a
 * volume) from being read whole. */
#define CM_FILE_MAX ((size_t)16 << 20)
#define CM_POINTS_MAX 65536
/* JSON nesting deeper than this is not a colormap (and would cost stack). */
#define CM_JSON_DEPTH 32

struct vw_colormap {
    vw_ctx *ctx;
    int channels; /* 1 gray, 3 color */
    int n;        /* control points, >= 2 */
    double *x;    /* n, increasing, x[0] = 0, x[n-1] = 1 */
    float (*c)[4];
};

static const char *const NAMES[] = { "gray", "hot", "viridis", "magma", "inferno", "plasma",
                                     "cividis", NULL };

const char *vw_colormap_name(int i)
{
    return i >= 0 && i < (int)(sizeof NAMES / sizeof NAMES[0]) - 1 ? NAMES[i] : NULL;
}

int vw_colormap_channels(const vw_colormap *cm) { return cm->channels; }

void vw_colormap_free(vw_colormap *cm)
{
    if (!cm)
        return;
    vw__free(cm->ctx, cm->x);
    vw__free(cm->ctx, cm->c);
    vw__free(cm->ctx, cm);
}

static vw_colormap *cm_alloc(vw_ctx *ctx, int n, int channels)
{
    vw_colormap *cm = vw__calloc(ctx, 1, sizeof *cm);
    if (!cm)
        return NULL;
    cm->ctx = ctx;
    cm->n = n;
    cm->channels = channels;
    cm->x = vw__calloc(ctx, (size_t)n, sizeof *cm->x);
    cm->c = vw__calloc(ctx, (size_t)n, sizeof *cm->c);
    if (!cm->x || !cm->c) {
        vw_colormap_free(cm);
        return NULL;
    }
    return cm;
}

/* matplotlib's "hot" is defined by its segment data (black, red at
 * 0.365079, yellow at 0.746032, white), not by a table: these are its
 * breakpoints, so the map is the same piecewise-linear function. */
static const float HOT[4][4] = {
    { 0.0416f, 0, 0, 1 }, { 1, 0, 0, 1 }, { 1, 1, 0, 1 }, { 1, 1, 1, 1 } };
static const double HOT_X[4] = { 0, 0.365079, 0.746032, 1 };

static vw_colormap *named(vw_ctx *ctx, int i)
{
    static const float (*const tables[5])[3] = { cmap_viridis, cmap_magma, cmap_inferno,
                                                 cmap_plasma, cmap_cividis };
    vw_colormap *cm;
    if (i == 0) {
        if (!(cm = cm_alloc(ctx, 2, 1)))
            return NULL;
        cm->x[1] = 1;
        for (int ch = 0; ch < 4; ch++) {
            cm->c[0][ch] = ch == 3 ? 1.0f : 0.0f;
            cm->c[1][ch] = 1.0f;
        }
        return cm;
    }
    if (i == 1) {
        if (!(cm = cm_alloc(ctx, 4, 3)))
            return NULL;
        /* hot's red starts at 0.0416, not 0: the segment data's value */
        memcpy(cm->c, HOT, sizeof HOT);
        memcpy(cm->x, HOT_X, sizeof HOT_X);
        return cm;
    }
    if (!(cm = cm_alloc(ctx, 256, 3)))
        return NULL;
    for (int k = 0; k < 256; k++) {
        cm->x[k] = k / 255.0;
        for (int ch = 0; ch < 3; ch++)
            cm->c[k][ch] = tables[i - 2][k][ch];
        cm->c[k][3] = 1;
    }
    return cm;
}

void vw_colormap_eval(const vw_colormap *cm, double v, double rgba[4])
{
    if (!(v > 0)) /* and NaN */
        v = 0;
    if (v > 1)
        v = 1;
    int lo = 0, hi = cm->n - 1;
    while (hi - lo > 1) {
        int mid = (lo + hi) / 2;
        if (cm->x[mid] <= v)
            lo = mid;
        else
            hi = mid;
    }
    double d = cm->x[hi] - cm->x[lo], t = d > 0 ? (v - cm->x[lo]) / d : 0;
    if (t < 0)
        t = 0;
    if (t > 1)
        t = 1;
    for (int ch = 0; ch < 4; ch++)
        rgba[ch] = cm->c[lo][ch] + t * (cm->c[hi][ch] - cm->c[lo][ch]);
}

/* ---- building from parsed points ---- */

/* Takes n points (x strictly increasing, components in 0..1 already
 * checked) and rescales x to 0..1. */
static vw_colormap *from_points(vw_ctx *ctx, const double *x, const float (*c)[4], int n)
{
    vw_colormap *cm = cm_alloc(ctx, n, 3);
    if (!cm)
        return NULL;
    double x0 = x[0], w = x[n - 1] - x[0];
    for (int k = 0; k < n; k++) {
        cm->x[k] = k == n - 1 ? 1.0 : (x[k] - x0) / w;
        memcpy(cm->c[k], c[k], sizeof c[k]);
    }
    return cm;
}

/* ---- sRGB <-> CIELAB (D65), for ParaView's "Lab" color space ---- */

static double lin(double c) { return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4); }
static double unlin(double c)
{
    c = c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1 / 2.4) - 0.055;
    return c < 0 ? 0 : c > 1 ? 1 : c;
}
static const double WHITE[3] = { 0.95047, 1.0, 1.08883 };
static double lab_f(double t) { return t > 216.0 / 24389 ? cbrt(t) : (24389.0 / 27 * t + 16) / 116; }
static double lab_finv(double t) { return t * t * t > 216.0 / 24389 ? t * t * t : (116 * t - 16) * 27 / 24389; }

static void rgb2lab(const float rgb[3], double lab[3])
{
    double r = lin(rgb[0]), g = lin(rgb[1]), b = lin(rgb[2]);
    double X = 0.4124564 * r + 0.3575761 * g + 0.1804375 * b;
    double Y = 0.2126729 * r + 0.7151522 * g + 0.0721750 * b;
    double Z = 0.0193339 * r + 0.1191920 * g + 0.9503041 * b;
    double fx = lab_f(X / WHITE[0]), fy = lab_f(Y / WHITE[1]), fz = lab_f(Z / WHITE[2]);
    lab[0] = 116 * fy - 16;
    lab[1] = 500 * (fx - fy);
    lab[2] = 200 * (fy - fz);
}

static void lab2rgb(const double lab[3], float rgb[3])
{
    double fy = (lab[0] + 16) / 116, fx = fy + lab[1] / 500, fz = fy - lab[2] / 200;
    double X = WHITE[0] * lab_finv(fx), Y = WHITE[1] * lab_finv(fy), Z = WHITE[2] * lab_finv(fz);
    double r = 3.2404542 * X - 1.5371385 * Y - 0.4985314 * Z;
    double g = -0.9692660 * X + 1.8760108 * Y + 0.0415560 * Z;
    double b = 0.0556434 * X - 0.2040259 * Y + 1.0572252 * Z;
    rgb[0] = (float)unlin(r);
    rgb[1] = (float)unlin(g);
    rgb[2] = (float)unlin(b);
}

/* A map interpolated in CIELAB, resampled into 1024 RGB points (linear
 * between them is then within a fraction of a level of the Lab curve). */
static vw_colormap *lab_resample(vw_ctx *ctx, const vw_colormap *src)
{
    enum { NS = 1024 };
    vw_colormap *cm = cm_alloc(ctx, NS, 3);
    if (!cm)
        return NULL;
    int seg = 0;
    for (int k = 0; k < NS; k++) {
        double v = k / (double)(NS - 1);
        while (seg < src->n - 2 && src->x[seg + 1] <= v)
            seg++;
        double d = src->x[seg + 1] - src->x[seg], t = d > 0 ? (v - src->x[seg]) / d : 0;
        t = t < 0 ? 0 : t > 1 ? 1 : t;
        double a[3], b[3], m[3];
        rgb2lab(src->c[seg], a);
        rgb2lab(src->c[seg + 1], b);
        for (int ch = 0; ch < 3; ch++)
            m[ch] = a[ch] + t * (b[ch] - a[ch]);
        cm->x[k] = v;
        lab2rgb(m, cm->c[k]);
        cm->c[k][3] = (float)(src->c[seg][3] + t * (src->c[seg + 1][3] - src->c[seg][3]));
    }
    return cm;
}

/* ---- the text table ---- */

/* A finite number at *p (strtod syntax, no hex, no inf/nan); advances *p. */
static int number(const char **p, const char *end, double *v)
{
    char buf[64];
    size_t n = 0;
    const char *s = *p;
    while (s < end && n < sizeof buf - 1 && (isdigit((unsigned char)*s) || strchr("+-.eE", *s)))
        buf[n++] = *s++;
    if (n == 0 || n == sizeof buf - 1)
        return -1;
    buf[n] = 0;
    char *e;
    errno = 0;
    double d = strtod(buf, &e);
    if (*e || errno == ERANGE || !isfinite(d))
        return -1;
    *v = d;
    *p = s;
    return 0;
}

static int parse_text(vw_ctx *ctx, vw_colormap **out, const char *text, size_t len,
                      const char *what)
{
    double *x = NULL;
    float (*c)[4] = NULL;
    int n = 0, cap = 0, line = 0, st = VW_OK;
    const char *p = text, *end = text + len;
    while (p < end) {
        const char *eol = memchr(p, '\n', (size_t)(end - p));
        if (!eol)
            eol = end;
        line++;
        const char *q = p;
        double v[5];
        int nv = 0;
        for (;;) {
            while (q < eol && (*q == ' ' || *q == '\t' || *q == '\r' || *q == ','))
                q++;
            if (q >= eol || *q == '#')
                break;
            if (nv == 5) {
                st = vw__err(ctx, VW_ERR_FORMAT, "colormap %s line %d: more than 5 numbers "
                             "(VALUE R G B [A])", what, line);
                goto fail;
            }
            if (number(&q, eol, &v[nv]) || (q < eol && !strchr(" \t\r,#", *q))) {
                st = vw__err(ctx, VW_ERR_FORMAT, "colormap %s line %d: not a number: '%.*s'",
                             what, line, (int)(eol - q < 20 ? eol - q : 20), q);
                goto fail;
            }
            nv++;
        }
        p = eol < end ? eol + 1 : end;
        if (nv == 0)
            continue;
        if (nv < 4) {
            st = vw__err(ctx, VW_ERR_FORMAT, "colormap %s line %d: %d number(s): give VALUE R G "
                         "B [A]", what, line, nv);
            goto fail;
        }
        for (int k = 1; k < nv; k++)
            if (v[k] < 0 || v[k] > 1) {
                st = vw__err(ctx, VW_ERR_FORMAT, "colormap %s line %d: component %g is outside "
                             "0..1 (R G B A are fractions, not bytes)", what, line, v[k]);
                goto fail;
            }
        if (n && !(v[0] > x[n - 1])) {
            st = vw__err(ctx, VW_ERR_FORMAT, "colormap %s line %d: value %g after %g: values "
                         "must increase", what, line, v[0], x[n - 1]);
            goto fail;
        }
        if (n == CM_POINTS_MAX) {
            st = vw__err(ctx, VW_ERR_LIMIT, "colormap %s: more than %d points", what,
                         CM_POINTS_MAX);
            goto fail;
        }
        if (n == cap) {
            cap = cap ? 2 * cap : 64;
            double *nx = vw__realloc(ctx, x, (size_t)cap * sizeof *x);
            if (!nx)
                goto nomem;
            x = nx;
            float (*ncol)[4] = vw__realloc(ctx, c, (size_t)cap * sizeof *c);
            if (!ncol)
                goto nomem;
            c = ncol;
        }
        x[n] = v[0];
        for (int k = 0; k < 3; k++)
            c[n][k] = (float)v[k + 1];
        c[n][3] = nv == 5 ? (float)v[4] : 1.0f;
        n++;
    }
    if (n < 2) {
        st = vw__err(ctx, VW_ERR_FORMAT, "colormap %s: %d point(s): a map needs at least 2 "
                     "lines VALUE R G B [A]", what, n);
        goto fail;
    }
    if (!(*out = from_points(ctx, x, (const float(*)[4])c, n)))
        goto nomem;
    vw__free(ctx, x);
    vw__free(ctx, c);
    return VW_OK;
nomem:
    st = vw__err_prefix(ctx, "colormap %s", what);
fail:
    vw__free(ctx, x);
    vw__free(ctx, c);
    return st;
}

/* ---- ParaView's JSON ---- */

typedef struct js {
    vw_ctx *ctx;
    const char *s, *p, *end;
    const char *what;
    int st;
    /* what the colormap object gave */
    double *pts;
    int npts, cap;
    int space; /* 0 none, 1 RGB, 2 Lab */
    int have_points;
} js;

static int js_fail(js *j, const char *msg)
{
    if (j->st == VW_OK)
        j->st = vw__err(j->ctx, VW_ERR_FORMAT, "colormap %s (JSON) at byte %ld: %s", j->what,
                        (long)(j->p - j->s), msg);
    return -1;
}

static void ws(js *j)
{
    while (j->p < j->end && strchr(" \t\r\n", *j->p))
        j->p++;
}

/* A string into buf (truncated, escapes other than \" \\ kept raw: the
 * keys and values that matter are plain ASCII). */
static int js_string(js *j, char *buf, size_t n)
{
    ws(j);
    if (j->p >= j->end || *j->p != '"')
        return js_fail(j, "expected a string");
    j->p++;
    size_t k = 0;
    while (j->p < j->end && *j->p != '"') {
        char ch = *j->p++;
        if ((unsigned char)ch < 0x20)
            return js_fail(j, "control character in a string");
        if (ch == '\\') {
            if (j->p >= j->end)
                break;
            ch = *j->p++;
        }
        if (k + 1 < n)
            buf[k++] = ch;
    }
    if (j->p >= j->end)
        return js_fail(j, "unterminated string");
    j->p++;
    if (n)
        buf[k] = 0;
    return 0;
}

static int js_number(js *j, double *v)
{
    ws(j);
    if (j->p < j->end && *j->p != '-' && !isdigit((unsigned char)*j->p))
        return js_fail(j, "expected a number");
    if (number(&j->p, j->end, v))
        return js_fail(j, "bad number");
    return 0;
}

static int js_value(js *j, int depth);

static int js_lit(js *j, const char *lit)
{
    size_t n = strlen(lit);
    if ((size_t)(j->end - j->p) < n || memcmp(j->p, lit, n))
        return js_fail(j, "unexpected character");
    j->p += n;
    return 0;
}

/* Calls item(j, depth) for each element of an array or (with keys) object;
 * for an object the key is in key[]. */
static int js_array(js *j, int depth, int (*item)(js *, int))
{
    j->p++; /* [ */
    ws(j);
    if (j->p < j->end && *j->p == ']') {
        j->p++;
        return 0;
    }
    for (;;) {
        if (item(j, depth))
            return -1;
        ws(j);
        if (j->p < j->end && *j->p == ',') {
            j->p++;
            continue;
        }
        if (j->p < j->end && *j->p == ']') {
            j->p++;
            return 0;
        }
        return js_fail(j, "expected ',' or ']'");
    }
}

static int skip_item(js *j, int depth) { return js_value(j, depth + 1); }

static int js_object(js *j, int depth, int top);

static int js_value(js *j, int depth)
{
    if (depth > CM_JSON_DEPTH)
        return js_fail(j, "nested too deeply");
    ws(j);
    if (j->p >= j->end)
        return js_fail(j, "unexpected end");
    char ch = *j->p;
    if (ch == '{')
        return js_object(j, depth, 0);
    if (ch == '[')
        return js_array(j, depth, skip_item);
    if (ch == '"')
        return js_string(j, NULL, 0);
    if (ch == 't')
        return js_lit(j, "true");
    if (ch == 'f')
        return js_lit(j, "false");
    if (ch == 'n')
        return js_lit(j, "null");
    double v;
    return js_number(j, &v);
}

static int point_item(js *j, int depth)
{
    (void)depth;
    double v;
    if (js_number(j, &v))
        return -1;
    if (j->npts == 4 * CM_POINTS_MAX)
        return js_fail(j, "more RGBPoints than a colormap can have");
    if (j->npts == j->cap) {
        j->cap = j->cap ? 2 * j->cap : 256;
        double *np = vw__realloc(j->ctx, j->pts, (size_t)j->cap * sizeof *np);
        if (!np) {
            j->st = vw__err_prefix(j->ctx, "colormap %s", j->what);
            return -1;
        }
        j->pts = np;
    }
    j->pts[j->npts++] = v;
    return 0;
}

/* An object; `top` = the colormap itself, whose keys are read. */
static int js_object(js *j, int depth, int top)
{
    j->p++; /* { */
    ws(j);
    if (j->p < j->end && *j->p == '}') {
        j->p++;
        return 0;
    }
    for (;;) {
        char key[64];
        if (js_string(j, key, sizeof key))
            return -1;
        ws(j);
        if (j->p >= j->end || *j->p != ':')
            return js_fail(j, "expected ':'");
        j->p++;
        ws(j);
        if (top && strcmp(key, "RGBPoints") == 0) {
            if (j->have_points)
                return js_fail(j, "RGBPoints given twice");
            if (j->p >= j->end || *j->p != '[')
                return js_fail(j, "RGBPoints must be an array of numbers");
            j->have_points = 1;
            if (js_array(j, depth + 1, point_item))
                return -1;
        } else if (top && strcmp(key, "ColorSpace") == 0) {
            char val[32];
            if (js_string(j, val, sizeof val))
                return -1;
            if (strcmp(val, "RGB") == 0)
                j->space = 1;
            else if (strcmp(val, "Lab") == 0 || strcmp(val, "CIELAB") == 0)
                j->space = 2;
            else {
                char msg[96];
                snprintf(msg, sizeof msg, "ColorSpace '%s' is not supported (RGB or Lab)", val);
                return js_fail(j, msg);
            }
        } else if (js_value(j, depth + 1))
            return -1;
        ws(j);
        if (j->p < j->end && *j->p == ',') {
            j->p++;
            ws(j);
            continue;
        }
        if (j->p < j->end && *j->p == '}') {
            j->p++;
            return 0;
        }
        return js_fail(j, "expected ',' or '}'");
    }
}

static int parse_json(vw_ctx *ctx, vw_colormap **out, const char *text, size_t len,
                      const char *what)
{
    js j = { ctx, text, text, text + len, what, VW_OK, NULL, 0, 0, 0, 0 };
    ws(&j);
    int rc = 0;
    if (j.p < j.end && *j.p == '[') {
        /* ParaView exports a list of maps: the first is used */
        j.p++;
        ws(&j);
        if (j.p >= j.end || *j.p != '{')
            rc = js_fail(&j, "expected a colormap object in the list");
        else if (!(rc = js_object(&j, 1, 1))) {
            ws(&j);
            while (!rc && j.p < j.end && *j.p == ',') {
                j.p++;
                rc = js_value(&j, 1);
                ws(&j);
            }
            if (!rc && (j.p >= j.end || *j.p != ']'))
                rc = js_fail(&j, "expected ',' or ']'");
            else
                j.p++;
        }
    } else if (j.p < j.end && *j.p == '{')
        rc = js_object(&j, 0, 1);
    else
        rc = js_fail(&j, "expected a colormap object or a list of them");
    if (!rc) {
        ws(&j);
        if (j.p != j.end)
            rc = js_fail(&j, "text after the colormap");
    }
    if (!rc && !j.have_points)
        rc = js_fail(&j, "no \"RGBPoints\" array: not a ParaView colormap");
    if (!rc && (j.npts % 4 || j.npts < 8))
        rc = js_fail(&j, "RGBPoints must hold at least 2 points of 4 numbers (x, r, g, b)");
    int n = j.npts / 4;
    float (*c)[4] = NULL;
    double *x = NULL;
    if (!rc) {
        c = vw__calloc(ctx, (size_t)n, sizeof *c);
        x = vw__calloc(ctx, (size_t)n, sizeof *x);
        if (!c || !x) {
            j.st = vw__err_prefix(ctx, "colormap %s", what);
            rc = -1;
        }
    }
    for (int k = 0; !rc && k < n; k++) {
        x[k] = j.pts[4 * k];
        if (k && !(x[k] > x[k - 1])) {
            j.st = vw__err(ctx, VW_ERR_FORMAT, "colormap %s: RGBPoints point %d: x %g after "
                           "%g: x must increase", what, k + 1, x[k], x[k - 1]);
            rc = -1;
        }
        for (int ch = 0; !rc && ch < 3; ch++) {
            double v = j.pts[4 * k + 1 + ch];
            if (v < 0 || v > 1) {
                j.st = vw__err(ctx, VW_ERR_FORMAT, "colormap %s: RGBPoints point %d: "
                               "component %g is outside 0..1", what, k + 1, v);
                rc = -1;
            }
            c[k][ch] = (float)v;
        }
        c[k][3] = 1;
    }
    vw_colormap *cm = NULL;
    if (!rc) {
        cm = from_points(ctx, x, (const float(*)[4])c, n);
        if (cm && j.space == 2) {
            vw_colormap *lab = lab_resample(ctx, cm);
            vw_colormap_free(cm);
            cm = lab;
        }
        if (!cm) {
            j.st = vw__err_prefix(ctx, "colormap %s", what);
            rc = -1;
        }
    }
    vw__free(ctx, c);
    vw__free(ctx, x);
    vw__free(ctx, j.pts);
    if (rc)
        return j.st != VW_OK ? j.st : vw__err(ctx, VW_ERR_FORMAT, "colormap %s: bad", what);
    *out = cm;
    return VW_OK;
}

int vw_colormap_parse(vw_ctx *ctx, vw_colormap **out, const char *text, size_t n, int json,
                      const char *what)
{
    *out = NULL;
    if (!text && n)
        return vw__err(ctx, VW_ERR_ARG, "colormap: no text");
    if (memchr(text, 0, n))
        return vw__err(ctx, VW_ERR_FORMAT, "colormap %s: a NUL byte: not a text file", what);
    return json ? parse_json(ctx, out, text, n, what) : parse_text(ctx, out, text, n, what);
}

int vw_colormap_new(vw_ctx *ctx, vw_colormap **out, const char *name)
{
    *out = NULL;
    if (!name || !*name)
        return vw__err(ctx, VW_ERR_ARG, "colormap: no name");
    for (int i = 0; NAMES[i]; i++)
        if (strcmp(name, NAMES[i]) == 0) {
            if (!(*out = named(ctx, i)))
                return vw__err_prefix(ctx, "colormap %s", name);
            return VW_OK;
        }
    if (!strchr(name, '/') && !strchr(name, '.')) {
        char list[128] = "";
        for (int i = 0; NAMES[i]; i++) {
            strncat(list, i ? ", " : "", sizeof list - strlen(list) - 1);
            strncat(list, NAMES[i], sizeof list - strlen(list) - 1);
        }
        return vw__err(ctx, VW_ERR_ARG, "colormap '%s': not a named map (%s) nor a file name "
                       "(a path or a name with an extension)", name, list);
    }
    unsigned char *data;
    size_t len;
    int st = vw__read_file(ctx, name, &data, &len, CM_FILE_MAX);
    if (st != VW_OK)
        return vw__err_prefix(ctx, "colormap");
    size_t nl = strlen(name);
    int json = nl >= 5 && strcasecmp(name + nl - 5, ".json") == 0;
    st = vw_colormap_parse(ctx, out, (const char *)data, len, json, name);
    vw__free(ctx, data);
    return st;
}

static uint8_t to8(double v)
{
    v = v * 255.0 + 0.5;
    return v <= 0 ? 0 : v >= 255 ? 255 : (uint8_t)v;
}

int vw_colormap_apply(vw_ctx *ctx, vw_image *out, const vw_colormap *cm, const float *value,
                      const float *coverage, const double background[3])
{
    if (!out || !cm || !value || !out->data || out->depth != 8 ||
        (out->channels != cm->channels && out->channels != cm->channels + 1) ||
        out->width < 1 || out->height < 1 ||
        out->stride < (size_t)out->width * (size_t)out->channels)
        return vw__err(ctx, VW_ERR_ARG, "colormap: the image must have %d channel(s) of 8 bits "
                       "(%d with alpha)", cm ? cm->channels : 0, cm ? cm->channels + 1 : 0);
    double bg[3] = { 0, 0, 0 };
    if (background)
        for (int c = 0; c < 3; c++)
            bg[c] = background[c];
    if (cm->channels == 1)
        bg[0] = (bg[0] + bg[1] + bg[2]) / 3.0;
    int nc = cm->channels, alpha = out->channels > nc, och = out->channels;
    for (int y = 0; y < out->height; y++) {
        uint8_t *row = (uint8_t *)out->data + (size_t)y * out->stride;
        for (int x = 0; x < out->width; x++) {
            size_t i = (size_t)y * (size_t)out->width + (size_t)x;
            double rgba[4];
            vw_colormap_eval(cm, value[i], rgba);
            double cov = coverage ? coverage[i] : 1.0;
            cov = cov < 0 ? 0 : cov > 1 ? 1 : cov;
            double k = cov * rgba[3];
            uint8_t *o = row + (size_t)x * och;
            if (alpha) {
                /* straight alpha: the map's color, the coverage times
                 * the map's opacity (0 where nothing covers the pixel) */
                o[nc] = to8(k);
                for (int c = 0; c < nc; c++)
                    o[c] = k > 0 ? to8(rgba[c]) : 0;
                continue;
            }
            for (int c = 0; c < nc; c++)
                o[c] = to8(k * rgba[c] + (1 - k) * bg[c]);
        }
    }
    return VW_OK;
}

/* vw_image_reduce of a straight-alpha image: alpha the rounded mean,
 * color the sum of color * alpha over the sum of alpha, rounded. */
static int reduce_alpha(vw_image *out, const vw_image *in, int n)
{
    const int nc = in->channels, L = nc - 1;
    const unsigned div = (unsigned)(n * n);
    for (int y = 0; y < out->height; y++) {
        uint8_t *o = (uint8_t *)out->data + (size_t)y * out->stride;
        for (int x = 0; x < out->width; x++, o += nc) {
            unsigned long sum[4] = { 0, 0, 0, 0 }, asum = 0;
            for (int sy = 0; sy < n; sy++) {
                const uint8_t *r = (const uint8_t *)in->data + (size_t)(y * n + sy) * in->stride +
                                   (size_t)x * (size_t)n * (size_t)nc;
                for (int sx = 0; sx < n; sx++, r += nc) {
                    asum += r[L];
                    for (int c = 0; c < L; c++)
                        sum[c] += (unsigned long)r[c] * r[L];
                }
            }
            o[L] = (uint8_t)((asum + div / 2) / div);
            for (int c = 0; c < L; c++)
                o[c] = o[L] ? (uint8_t)((sum[c] + asum / 2) / asum) : 0; /* alpha 0: color 0 */
        }
    }
    return VW_OK;
}

int vw_image_reduce(vw_ctx *ctx, vw_image *out, const vw_image *in, int n)
{
    if (!in || !out || n < 1 || in->depth != 8 || out->depth != 8 ||
        out->channels != in->channels || out->width != in->width / n ||
        out->height != in->height / n || out->width < 1 || out->height < 1)
        return vw__err(ctx, VW_ERR_ARG, "reducing an image by %d: the output must be %dx%d "
                       "with %d channel(s) of 8 bits", n, in ? in->width / (n > 0 ? n : 1) : 0,
                       in ? in->height / (n > 0 ? n : 1) : 0, in ? in->channels : 0);
    int nc = in->channels;
    unsigned half = (unsigned)(n * n) / 2, div = (unsigned)(n * n);
    if (nc == 2 || nc == 4)
        return reduce_alpha(out, in, n);
    for (int y = 0; y < out->height; y++) {
        uint8_t *o = (uint8_t *)out->data + (size_t)y * out->stride;
        for (int x = 0; x < out->width; x++)
            for (int c = 0; c < nc; c++) {
                unsigned sum = 0;
                for (int sy = 0; sy < n; sy++) {
                    const uint8_t *r = (const uint8_t *)in->data +
                                       (size_t)(y * n + sy) * in->stride;
                    for (int sx = 0; sx < n; sx++)
                        sum += r[(size_t)(x * n + sx) * nc + c];
                }
                o[(size_t)x * nc + c] = (uint8_t)((sum + half) / div);
            }
    }
    return VW_OK;
}
