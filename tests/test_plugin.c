/* test_plugin.c - OpenImageIO as the lazily loaded plugin voxwarp-oiio.so
 * (oiio_load.c): the tool does not link OpenImageIO, finds the plugin next
 * to itself, and says clearly where it looked when the plugin is absent. */
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#define VOL "tests/data/brainsmall.den --preset mri-head --size 24x24"

/* The NEEDED entries of an ELF file, one per line, into buf; skips the
 * test where readelf is missing. */
static void needed(const char *file, char *buf, size_t size)
{
    char cmd[1200], line[1024];
    snprintf(cmd, sizeof cmd, "readelf -d '%s' 2>&1", file);
    FILE *fp = popen(cmd, "r");
    assert_non_null(fp);
    size_t n = 0;
    buf[0] = '\0';
    while (fgets(line, sizeof line, fp))
        if (strstr(line, "(NEEDED)") && n + strlen(line) < size) {
            memcpy(buf + n, line, strlen(line) + 1);
            n += strlen(line);
        }
    int rc = pclose(fp);
    if (WEXITSTATUS(rc) == 127)
        tu_skip("no readelf on this machine");
    assert_int_equal(rc, 0);
}

static void test_tool_does_not_link_oiio(void **state)
{
    (void)state;
    char libs[8192];
    /* the ELF file even under cross-test.sh (VW_BIN is then a qemu script):
     * the host's readelf reads any architecture's */
    needed(tu_bin_elf(), libs, sizeof libs);
    assert_non_null(strstr(libs, "libc.so"));
    const char *never[] = { "OpenImageIO", "stdc++", "OpenEXR", "tiff", "jpeg", "Imath" };
    for (size_t i = 0; i < sizeof never / sizeof never[0]; i++)
        if (strstr(libs, never[i])) {
            print_error("%s needs %s:\n%s", tu_bin_elf(), never[i], libs);
            fail();
        }
}

/* The folder of the tool, with the plugin built there (OIIO=1 only). */
static const char *plugin_path(void)
{
    static char path[1024];
    const char *bin = tu_bin(), *slash = strrchr(bin, '/');
    snprintf(path, sizeof path, "%.*s%s", slash ? (int)(slash - bin + 1) : 0, bin,
             "voxwarp-oiio.so");
    return path;
}

static void test_plugin_links_oiio(void **state)
{
    (void)state;
#ifndef VW_HAVE_OIIO
    assert_int_not_equal(access(plugin_path(), F_OK), 0); /* OIIO=0 builds no plugin */
    tu_skip("built with OIIO=0: no plugin to inspect");
#else
    char libs[8192];
    needed(plugin_path(), libs, sizeof libs);
    assert_non_null(strstr(libs, "OpenImageIO"));
    assert_int_equal(vw_have_oiio(), 1); /* make test sets VOXWARP_PLUGIN_DIR */
    assert_string_equal(vw_oiio_why(), "");
#endif
}

/* Without VOXWARP_PLUGIN_DIR the tool finds the plugin in its own folder. */
static void test_tool_finds_plugin_beside_itself(void **state)
{
    (void)state;
#ifndef VW_HAVE_OIIO
    tu_skip("built with OIIO=0: no plugin to find");
#else
    char *saved = getenv("VOXWARP_PLUGIN_DIR") ? strdup(getenv("VOXWARP_PLUGIN_DIR")) : NULL;
    unsetenv("VOXWARP_PLUGIN_DIR");
    char out[600], *err = NULL;
    snprintf(out, sizeof out, "%s", tu_tmp("beside.tif"));
    int st = tu_run(NULL, &err, "render " VOL " -o '%s'", out);
    if (saved)
        setenv("VOXWARP_PLUGIN_DIR", saved, 1);
    free(saved);
    if (st != 0)
        print_error("%s", err ? err : "");
    assert_int_equal(st, 0);
    assert_int_equal(access(out, F_OK), 0);
    free(err);
#endif
}

/* A copy of the tool in a folder without the plugin, VOXWARP_PLUGIN_DIR
 * an empty folder: an OpenImageIO format fails, naming every place tried. */
static void test_missing_plugin_is_explained(void **state)
{
    (void)state;
#ifdef VW_HAVE_OIIO
    if (access(VW_PLUGIN_DIR "/voxwarp-oiio.so", F_OK) == 0)
        tu_skip("the plugin is installed in " VW_PLUGIN_DIR ", the last place searched");
#endif
    char empty[600], bindir[600], bin[700], out[600], cmd[2000];
    snprintf(empty, sizeof empty, "%s", tu_mkdir("empty"));
    snprintf(bindir, sizeof bindir, "%s", tu_mkdir("bin"));
    snprintf(bin, sizeof bin, "%s/voxwarp", bindir);
    snprintf(out, sizeof out, "%s", tu_tmp("missing.tif"));
    snprintf(cmd, sizeof cmd, "cp '%s' '%s'", tu_bin(), bin);
    assert_int_equal(system(cmd), 0);

    char *saved_dir = getenv("VOXWARP_PLUGIN_DIR") ? strdup(getenv("VOXWARP_PLUGIN_DIR")) : NULL;
    char *saved_bin = strdup(tu_bin());
    setenv("VOXWARP_PLUGIN_DIR", empty, 1);
    setenv("VW_BIN", bin, 1);
    char *err = NULL;
    int st = tu_run(NULL, &err, "render " VOL " -o '%s'", out);
    setenv("VW_BIN", saved_bin, 1);
    if (saved_dir)
        setenv("VOXWARP_PLUGIN_DIR", saved_dir, 1);
    else
        unsetenv("VOXWARP_PLUGIN_DIR");
    free(saved_dir);
    free(saved_bin);

    assert_int_equal(st, 1);
    assert_non_null(err);
    assert_non_null(strstr(err, "voxwarp render: writing"));
#ifdef VW_HAVE_OIIO
    char where[700];
    assert_non_null(strstr(err, "could not be loaded"));
    assert_non_null(strstr(err, "VOXWARP_PLUGIN_DIR"));
    snprintf(where, sizeof where, "%s/voxwarp-oiio.so: ", empty);
    assert_non_null(strstr(err, where));
    snprintf(where, sizeof where, "%s/voxwarp-oiio.so: ", bindir);
    assert_non_null(strstr(err, where));
    assert_non_null(strstr(err, VW_PLUGIN_DIR "/voxwarp-oiio.so"));
    assert_non_null(strstr(err, "No such file"));
#else
    assert_non_null(strstr(err, "built without OpenImageIO"));
#endif
    assert_int_not_equal(access(out, F_OK), 0);
    free(err);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_tool_does_not_link_oiio),
        cmocka_unit_test(test_plugin_links_oiio),
        cmocka_unit_test(test_tool_finds_plugin_beside_itself),
        cmocka_unit_test(test_missing_plugin_is_explained),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
