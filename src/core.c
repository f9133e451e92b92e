/* core.c - contexts, errors, accounted allocation. */
#include "vw_internal.h"

#include <stddef.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

/* Every block carries its size in a header so that frees can be accounted
 * against the memory limit; 16 bytes keeps the payload aligned for any
 * type including SSE/AVX loads of 16 bytes. */
#define VW_HDR 16

/* What a hook's blocks must be aligned to: the SSE2 paths load and store
 * 16 bytes aligned; elsewhere what malloc promises. */
#if defined(__SSE2__) && !defined(VW_NO_SIMD)
#define VW_ALIGN 16
#else
#define VW_ALIGN _Alignof(max_align_t)
#endif

/* A misaligned block from the caller's hook: handed back, an error. */
static int misaligned(vw_ctx *ctx, unsigned char *p)
{
    if ((uintptr_t)p % VW_ALIGN == 0)
        return 0;
    ctx->alloc.free_fn(p, ctx->alloc.user);
    vw__err(ctx, VW_ERR_ARG, "the allocation hook returned a block not aligned to %d bytes, "
            "which the library needs (see vw_allocator)", (int)VW_ALIGN);
    return 1;
}

static void *libc_malloc(size_t n, void *u) { (void)u; return malloc(n); }
static void *libc_realloc(void *p, size_t n, void *u) { (void)u; return realloc(p, n); }
static void libc_free(void *p, void *u) { (void)u; free(p); }

static void default_warn(const char *msg, void *user)
{
    (void)user;
    fprintf(stderr, "voxwarp: warning: %s\n", msg);
}

/* A caller's malloc_fn without a realloc_fn: vw__realloc emulates it with
 * malloc_fn + copy + free_fn, so that the C library's realloc never sees a
 * block the caller allocated. */
vw_ctx *vw_ctx_new(const vw_allocator *alloc)
{
    vw_allocator a = { libc_malloc, libc_realloc, libc_free, NULL };
    if (alloc) {
        if (alloc->malloc_fn) {
            a.malloc_fn = alloc->malloc_fn;
            a.realloc_fn = alloc->realloc_fn;
        }
        if (alloc->free_fn) a.free_fn = alloc->free_fn;
        a.user = alloc->user;
    }
    vw_ctx *ctx = a.malloc_fn(sizeof *ctx, a.user);
    if (!ctx)
        return NULL;
    memset(ctx, 0, sizeof *ctx);
    ctx->alloc = a;
    ctx->warn = default_warn;
    atomic_init(&ctx->in_use, 0);
    atomic_init(&ctx->peak, 0);
    atomic_init(&ctx->nalloc, 0);
    return ctx;
}

void vw_ctx_free(vw_ctx *ctx)
{
    if (!ctx)
        return;
    vw__pool_free(ctx);
    ctx->alloc.free_fn(ctx, ctx->alloc.user);
}

const char *vw_ctx_error(const vw_ctx *ctx) { return ctx ? ctx->err : "no context"; }
int vw_ctx_status(const vw_ctx *ctx) { return ctx ? ctx->status : VW_ERR_ARG; }
void vw_ctx_clear_error(vw_ctx *ctx) { ctx->status = VW_OK; ctx->err[0] = 0; }

void vw_ctx_set_warning_handler(vw_ctx *ctx, vw_warn_fn fn, void *user)
{
    ctx->warn = fn;
    ctx->warn_user = user;
}

void vw_ctx_set_threads(vw_ctx *ctx, int threads) { ctx->threads = threads < 0 ? 0 : threads; }
int vw_ctx_threads(const vw_ctx *ctx) { return vw__threads(ctx, 0); }
void vw_ctx_set_max_memory(vw_ctx *ctx, size_t bytes) { ctx->max_memory = bytes; }
size_t vw_ctx_max_memory(const vw_ctx *ctx) { return ctx->max_memory; }

void vw_ctx_share_memory(vw_ctx *ctx, vw_ctx *owner)
{
    /* one level, so that a charge is two counters, never a chain */
    if (owner && owner->budget)
        owner = owner->budget;
    ctx->budget = owner == ctx ? NULL : owner;
}
size_t vw_ctx_memory_in_use(const vw_ctx *ctx) { return atomic_load(&ctx->in_use); }
size_t vw_ctx_memory_peak(const vw_ctx *ctx) { return atomic_load(&ctx->peak); }
size_t vw_ctx_alloc_count(const vw_ctx *ctx) { return atomic_load(&ctx->nalloc); }
_Static_assert(ATOMIC_INT_LOCK_FREE == 2, "vw_ctx_interrupt is called from signal handlers");

void vw_ctx_interrupt(vw_ctx *ctx)
{
    atomic_store_explicit(&ctx->interrupted, 1, memory_order_relaxed);
}
int vw_ctx_interrupted(const vw_ctx *ctx)
{
    return atomic_load_explicit(&ctx->interrupted, memory_order_relaxed) != 0;
}

const char *vw_version(void) { return VW_VERSION_STRING; }

const char *vw_status_name(int status)
{
    switch (status) {
    case VW_OK: return "ok";
    case VW_ERR_IO: return "i/o error";
    case VW_ERR_FORMAT: return "format error";
    case VW_ERR_NOMEM: return "out of memory";
    case VW_ERR_ARG: return "invalid argument";
    case VW_ERR_LIMIT: return "limit exceeded";
    case VW_ERR_UNSUPPORTED: return "unsupported";
    case VW_ERR_INTERRUPTED: return "interrupted";
    default: return "unknown error";
    }
}

/* Bytes of the printable UTF-8 character at s, 0 for a control character
 * (C0, DEL, C1: a terminal acts on those) or a byte that starts no valid
 * sequence (overlong, surrogate, beyond U+10FFFF, cut short). */
static size_t printable_len(const unsigned char *s)
{
    unsigned c = s[0];
    if (c < 0x20 || c == 0x7f)
        return 0;
    if (c < 0x80)
        return 1;
    size_t n = c >= 0xc2 && c <= 0xdf ? 2 : c >= 0xe0 && c <= 0xef ? 3
             : c >= 0xf0 && c <= 0xf4 ? 4 : 0;
    for (size_t i = 1; i < n; i++)
        if ((s[i] & 0xc0) != 0x80)
            return 0;
    if ((c == 0xc2 && s[1] < 0xa0) ||            /* U+0080..U+009F: C1 */
        (c == 0xe0 && s[1] < 0xa0) ||            /* overlong */
        (c == 0xed && s[1] >= 0xa0) ||           /* surrogates */
        (c == 0xf0 && s[1] < 0x90) || (c == 0xf4 && s[1] >= 0x90))
        return 0;
    return n;
}

size_t vw_text_escape(char *dst, size_t cap, const char *src)
{
    const unsigned char *s = (const unsigned char *)src;
    size_t o = 0;
    if (!cap)
        return 0;
    while (*s) {
        size_t n = printable_len(s), len = n ? n : 4;
        if (o + len >= cap)
            break; /* never half a character or half an escape */
        if (n)
            memcpy(dst + o, s, n);
        else
            snprintf(dst + o, 5, "\\x%02x", *s);
        o += len;
        s += n ? n : 1;
    }
    dst[o] = 0;
    return o;
}

/* Formats a message into dst (VW_ERRLEN bytes), escaped: messages quote
 * names and fields from files, which must not reach a terminal raw. */
static void format_escaped(char *dst, const char *fmt, va_list ap)
{
    char raw[VW_ERRLEN];
    vsnprintf(raw, sizeof raw, fmt, ap);
    vw_text_escape(dst, VW_ERRLEN, raw);
}

int vw__err(vw_ctx *ctx, int status, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    format_escaped(ctx->err, fmt, ap);
    va_end(ap);
    ctx->status = status;
    return status;
}

int vw__err_prefix(vw_ctx *ctx, const char *fmt, ...)
{
    char prefix[VW_ERRLEN];
    va_list ap;
    va_start(ap, fmt);
    format_escaped(prefix, fmt, ap);
    va_end(ap);
    size_t pl = strlen(prefix), ol = strlen(ctx->err);
    if (pl > VW_ERRLEN - 3)
        pl = VW_ERRLEN - 3;
    if (pl + 2 + ol > VW_ERRLEN - 1)
        ol = VW_ERRLEN - 1 - pl - 2;
    memmove(ctx->err + pl + 2, ctx->err, ol);
    memcpy(ctx->err, prefix, pl);
    ctx->err[pl] = ':';
    ctx->err[pl + 1] = ' ';
    ctx->err[pl + 2 + ol] = 0;
    return ctx->status;
}

void vw__warn(vw_ctx *ctx, const char *fmt, ...)
{
    char msg[VW_ERRLEN];
    va_list ap;
    if (!ctx->warn)
        return;
    va_start(ap, fmt);
    format_escaped(msg, fmt, ap);
    va_end(ap);
    ctx->warn(msg, ctx->warn_user);
}

int vw__mul(size_t a, size_t b, size_t *out) { return !__builtin_mul_overflow(a, b, out); }
int vw__add(size_t a, size_t b, size_t *out) { return !__builtin_add_overflow(a, b, out); }
int vw__mul3(size_t a, size_t b, size_t c, size_t *out)
{
    size_t t;
    return vw__mul(a, b, &t) && vw__mul(t, c, out);
}

/* The limit a context's allocations meet: its own and, when it shares
 * another's (vw_ctx_share_memory), that one's, which its siblings charge
 * too.  Reserving is one compare-and-swap per counter, so that contexts
 * on several threads cannot together pass a limit each checks alone. */
static int over(vw_ctx *c, size_t size, size_t *used)
{
    size_t total;
    *used = atomic_load(&c->in_use);
    return c->max_memory && (!vw__add(*used, size, &total) || total > c->max_memory);
}

static int limit_error(vw_ctx *ctx, const vw_ctx *c, size_t size, size_t used, const char *what)
{
    if (c != ctx)
        return vw__err(ctx, VW_ERR_LIMIT,
                       "%s needs %zu bytes, which exceeds the memory limit of %zu bytes "
                       "shared with other contexts (%zu already in use)", what, size,
                       c->max_memory, used);
    return vw__err(ctx, VW_ERR_LIMIT,
                   "%s needs %zu bytes, which exceeds the memory limit of %zu bytes "
                   "(%zu already in use)", what, size, c->max_memory, used);
}

int vw__check_budget(vw_ctx *ctx, size_t size, const char *what)
{
    size_t used;
    if (over(ctx, size, &used))
        return limit_error(ctx, ctx, size, used, what);
    if (ctx->budget && over(ctx->budget, size, &used))
        return limit_error(ctx, ctx->budget, size, used, what);
    return VW_OK;
}

static void raise_peak(vw_ctx *c, size_t now)
{
    size_t peak = atomic_load(&c->peak);
    while (now > peak && !atomic_compare_exchange_weak(&c->peak, &peak, now))
        ;
}

/* Adds size to c's in-use total unless that passes its limit. */
static int take(vw_ctx *c, size_t size, size_t *used)
{
    size_t cur = atomic_load(&c->in_use), total;
    do {
        *used = cur;
        if (!vw__add(cur, size, &total) || (c->max_memory && total > c->max_memory))
            return 0;
    } while (!atomic_compare_exchange_weak(&c->in_use, &cur, total));
    raise_peak(c, total);
    return 1;
}

static int reserve(vw_ctx *ctx, size_t size, const char *what)
{
    size_t used;
    if (!take(ctx, size, &used))
        return limit_error(ctx, ctx, size, used, what);
    if (ctx->budget && !take(ctx->budget, size, &used)) {
        atomic_fetch_sub(&ctx->in_use, size);
        return limit_error(ctx, ctx->budget, size, used, what);
    }
    return VW_OK;
}

static void release(vw_ctx *ctx, size_t size)
{
    atomic_fetch_sub(&ctx->in_use, size);
    if (ctx->budget)
        atomic_fetch_sub(&ctx->budget->in_use, size);
}

int vw__charge(vw_ctx *ctx, size_t size, const char *what)
{
    return reserve(ctx, size, what);
}

void vw__uncharge(vw_ctx *ctx, size_t size)
{
    if (size)
        release(ctx, size);
}

void *vw__malloc(vw_ctx *ctx, size_t size)
{
    size_t total;
    if (!vw__add(size, VW_HDR, &total)) {
        vw__err(ctx, VW_ERR_NOMEM, "out of memory: %zu bytes requested", size);
        return NULL;
    }
    if (reserve(ctx, size, "an allocation") != VW_OK)
        return NULL;
    unsigned char *p = ctx->alloc.malloc_fn(total, ctx->alloc.user);
    if (!p) {
        release(ctx, size);
        vw__err(ctx, VW_ERR_NOMEM, "out of memory allocating %zu bytes", size);
        return NULL;
    }
    if (misaligned(ctx, p)) {
        release(ctx, size);
        return NULL;
    }
    memcpy(p, &size, sizeof size);
    atomic_fetch_add(&ctx->nalloc, 1);
    return p + VW_HDR;
}

void *vw__malloc_optional(vw_ctx *ctx, size_t size)
{
    int status = ctx->status;
    char saved[VW_ERRLEN];
    memcpy(saved, ctx->err, sizeof saved);
    void *p = vw__malloc(ctx, size);
    if (!p) {
        ctx->status = status;
        memcpy(ctx->err, saved, sizeof saved);
    }
    return p;
}

void *vw__calloc(vw_ctx *ctx, size_t n, size_t size)
{
    size_t total;
    if (!vw__mul(n, size, &total)) {
        vw__err(ctx, VW_ERR_NOMEM, "out of memory: %zu x %zu bytes overflows", n, size);
        return NULL;
    }
    void *p = vw__malloc(ctx, total);
    if (p)
        memset(p, 0, total);
    return p;
}

void *vw__realloc(vw_ctx *ctx, void *ptr, size_t size)
{
    if (!ptr)
        return vw__malloc(ctx, size);
    unsigned char *base = (unsigned char *)ptr - VW_HDR;
    size_t old, total;
    memcpy(&old, base, sizeof old);
    if (!vw__add(size, VW_HDR, &total)) {
        vw__err(ctx, VW_ERR_NOMEM, "out of memory: %zu bytes requested", size);
        return NULL;
    }
    if (size > old && reserve(ctx, size - old, "an allocation") != VW_OK)
        return NULL;
    unsigned char *p;
    if (ctx->alloc.realloc_fn) {
        /* not checked for alignment: a moved block cannot be given back
         * without losing the caller's bytes, and every block began as an
         * aligned (checked) malloc of the same hooks */
        p = ctx->alloc.realloc_fn(base, total, ctx->alloc.user);
    } else {
        p = ctx->alloc.malloc_fn(total, ctx->alloc.user);
        if (p && misaligned(ctx, p)) {
            if (size > old)
                release(ctx, size - old);
            return NULL; /* like any failed realloc: the old block stays */
        }
        if (p) {
            memcpy(p + VW_HDR, ptr, old < size ? old : size);
            ctx->alloc.free_fn(base, ctx->alloc.user);
        }
    }
    if (!p) {
        if (size > old)
            release(ctx, size - old);
        vw__err(ctx, VW_ERR_NOMEM, "out of memory allocating %zu bytes", size);
        return NULL;
    }
    memcpy(p, &size, sizeof size);
    atomic_fetch_add(&ctx->nalloc, 1);
    if (size < old)
        release(ctx, old - size);
    return p + VW_HDR;
}

void vw__free(vw_ctx *ctx, void *ptr)
{
    if (!ptr)
        return;
    unsigned char *base = (unsigned char *)ptr - VW_HDR;
    size_t size;
    memcpy(&size, base, sizeof size);
    release(ctx, size);
    ctx->alloc.free_fn(base, ctx->alloc.user);
}

char *vw__strdup(vw_ctx *ctx, const char *s)
{
    size_t n = strlen(s) + 1;
    char *d = vw__malloc(ctx, n);
    if (d)
        memcpy(d, s, n);
    return d;
}
