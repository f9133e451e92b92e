/* oiio_load.c - the OpenImageIO adaptor (oiio.cpp) as a plugin loaded on
 * first use.  Linking OpenImageIO into a program makes every start of it
 * load ~260 shared libraries (0.7 s, 130 MB), whether or not it ever reads
 * a TIFF; so oiio.cpp is built alone into voxwarp-oiio.so, and the first
 * vw__oiio_* call dlopen()s it and takes its table of functions
 * (vw_oiio_plugin_v1, see vw_oiio.h).  The library itself stays C only.
 *
 * Where the plugin is looked for, in this order: $VOXWARP_PLUGIN_DIR if
 * set; the folder of the running executable (/proc/self/exe: build/voxwarp
 * finds build/voxwarp-oiio.so); VW_PLUGIN_DIR, the install folder
 * $(PREFIX)/lib/voxwarp compiled in by the Makefile.
 *
 * Without OpenImageIO (make OIIO=0) nothing is loaded and every call says
 * "built without OpenImageIO". */
#include "vw_oiio.h"
#include "vw_internal.h"

#include <string.h>

#ifdef VW_HAVE_OIIO
#include <dlfcn.h>
#include <stdlib.h>
#include <unistd.h>
#ifndef VW_NO_THREADS
#include <pthread.h>
#endif

#ifndef VW_PLUGIN_DIR
#define VW_PLUGIN_DIR "/usr/local/lib/voxwarp"
#endif

/* The one piece of process-wide state in the library: the loaded plugin's
 * table (NULL if it could not be loaded) and the reason.  Written exactly
 * once, inside load_once(), which pthread_once runs on the first call from
 * any thread (in a THREADS=0 build there is one thread, and a plain flag
 * does it); read-only afterwards, so no lock is needed to read it.  The
 * plugin stays loaded until the process exits (never dlclose'd: a
 * vw_gif may still point into it, and OpenImageIO keeps its own global
 * plugin registry). */
static struct {
    const vw__oiio_plugin *table;
    char why[2048];
} loader;

static const vw__oiio_host host = {
    VW_OIIO_PLUGIN_VERSION, vw__err,       vw__malloc, vw__free, vw_volume_new,
    vw_volume_free,         vw_ctx_status, vw__mul3,   vw_type_size,
};

/* Appends "; PATH: PROBLEM" (or "; PROBLEM" when it names the path
 * already, as dlerror's messages do) to loader.why, truncating. */
static void why_add(const char *path, const char *problem)
{
    size_t n = strlen(loader.why);
    if (n + 1 >= sizeof loader.why)
        return;
    int named = strncmp(problem, path, strlen(path)) == 0;
    snprintf(loader.why + n, sizeof loader.why - n, "%s%s%s%s", n ? "; " : "",
             named ? "" : path, named ? "" : ": ", problem);
}

/* 1 if dir/voxwarp-oiio.so loaded and gave a table; else notes why in
 * loader.why. */
static int try_dir(const char *dir)
{
    char path[4096];
    if ((size_t)snprintf(path, sizeof path, "%s/%s", dir, VW_OIIO_PLUGIN_FILE) >= sizeof path) {
        why_add(dir, "folder name too long");
        return 0;
    }
    void *h = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!h) {
        const char *e = dlerror();
        why_add(path, e ? e : "dlopen failed");
        return 0;
    }
    vw__oiio_plugin_fn entry;
    /* POSIX's sanctioned way to turn dlsym's void * into a function pointer */
    *(void **)&entry = dlsym(h, VW_OIIO_PLUGIN_ENTRY);
    const vw__oiio_plugin *t = entry ? entry(&host) : NULL;
    if (!t || t->version != VW_OIIO_PLUGIN_VERSION) {
        why_add(path, entry ? "a plugin of another version" : "no " VW_OIIO_PLUGIN_ENTRY " in it");
        dlclose(h);
        return 0;
    }
    loader.table = t;
    return 1;
}

static void load_once(void)
{
    const char *env = getenv("VOXWARP_PLUGIN_DIR");
    if (env && *env && try_dir(env))
        return;
    char exe[4096];
    ssize_t len = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (len > 0) {
        exe[len] = '\0';
        char *slash = strrchr(exe, '/');
        if (slash) {
            *slash = '\0';
            if (try_dir(slash == exe ? "/" : exe))
                return;
        }
    }
    if (try_dir(VW_PLUGIN_DIR))
        return;
    static const char head[] = "the OpenImageIO plugin " VW_OIIO_PLUGIN_FILE
                               " could not be loaded (set VOXWARP_PLUGIN_DIR to its "
                               "folder); tried ";
    size_t n = strlen(loader.why), h = sizeof head - 1;
    if (n + h >= sizeof loader.why)
        n = sizeof loader.why - h - 1;
    memmove(loader.why + h, loader.why, n);
    memcpy(loader.why, head, h);
    loader.why[h + n] = '\0';
}

static const vw__oiio_plugin *plugin(void)
{
#ifdef VW_NO_THREADS
    static int done; /* one thread only in this build */
    if (!done) {
        done = 1;
        load_once();
    }
#else
    static pthread_once_t once = PTHREAD_ONCE_INIT;
    pthread_once(&once, load_once);
#endif
    return loader.table;
}

const char *vw__oiio_why(void) { return plugin() ? NULL : loader.why; }
#else
static const vw__oiio_plugin *plugin(void) { return NULL; }
const char *vw__oiio_why(void) { return "built without OpenImageIO"; }
#endif

int vw_have_oiio(void) { return vw__oiio_why() == NULL; }

const char *vw_oiio_why(void)
{
    const char *why = vw__oiio_why();
    return why ? why : "";
}

int vw__oiio_pages(vw_ctx *ctx, const char *path, int *npages)
{
    *npages = 0;
    if (!plugin())
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "reading %s: %s", path, vw__oiio_why());
    return plugin()->pages(ctx, path, npages);
}

int vw__oiio_read(vw_ctx *ctx, const char *path, int page, vw__slice *out)
{
    memset(out, 0, sizeof *out);
    if (!plugin())
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "reading %s: %s", path, vw__oiio_why());
    return plugin()->read(ctx, path, page, out);
}

int vw__oiio_read_volume(vw_ctx *ctx, const char *path, vw_volume **out)
{
    *out = NULL;
    if (!plugin())
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "reading %s: %s", path, vw__oiio_why());
    return plugin()->read_volume(ctx, path, out);
}

int vw__oiio_write(vw_ctx *ctx, const char *path, const char *ext, const vw_image *img,
                   int quality)
{
    if (!plugin())
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "writing %s: %s", path, vw__oiio_why());
    return plugin()->write(ctx, path, ext, img, quality);
}

int vw__oiio_gif_open(vw_ctx *ctx, vw__oiio_gif **out, const char *path, int width,
                      int height, double fps)
{
    *out = NULL;
    if (!plugin())
        return vw__err(ctx, VW_ERR_UNSUPPORTED, "writing %s: animated GIF needs OpenImageIO: %s",
                       path, vw__oiio_why());
    return plugin()->gif_open(ctx, out, path, width, height, fps);
}

/* A vw__oiio_gif exists only if gif_open succeeded, so the plugin is there. */
int vw__oiio_gif_add(vw_ctx *ctx, vw__oiio_gif *g, const uint8_t *rgb)
{
    if (!g || !plugin())
        return vw__err(ctx, VW_ERR_ARG, "writing a GIF frame: no GIF open");
    return plugin()->gif_add(ctx, g, rgb);
}

int vw__oiio_gif_close(vw_ctx *ctx, vw__oiio_gif *g)
{
    if (!g || !plugin())
        return VW_OK;
    return plugin()->gif_close(ctx, g);
}
