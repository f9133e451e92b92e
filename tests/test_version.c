/* test_version.c - the version macros, the runtime version, and the line
 * of the header the install rule reads the version from. */
#include "testutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void test_runtime_matches_macros(void **state)
{
    (void)state;
    char made[64];
    snprintf(made, sizeof made, "%d.%d.%d", VW_VERSION_MAJOR, VW_VERSION_MINOR,
             VW_VERSION_PATCH);
    assert_string_equal(made, VW_VERSION_STRING);
    assert_string_equal(vw_version(), VW_VERSION_STRING);
}

/* `make install` takes the pkg-config version from the one header line
 * matching .*VW_VERSION_STRING "\(.*\)": a second such line (a comment
 * quoting it) would put two versions into voxwarp.pc. */
static void test_header_line_for_install(void **state)
{
    (void)state;
    FILE *f = fopen(tu_data("../../include/voxwarp.h"), "r");
    if (!f)
        tu_skip("include/voxwarp.h not found from the test data folder");
    char line[512], value[64] = "";
    int matches = 0;
    while (fgets(line, sizeof line, f)) {
        const char *p = strstr(line, "VW_VERSION_STRING \"");
        if (!p)
            continue;
        matches++;
        p += strlen("VW_VERSION_STRING \"");
        const char *q = strrchr(p, '"');
        assert_non_null(q);
        assert_true((size_t)(q - p) < sizeof value);
        memcpy(value, p, (size_t)(q - p));
        value[q - p] = 0;
    }
    fclose(f);
    assert_int_equal(matches, 1);
    assert_string_equal(value, vw_version());
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_runtime_matches_macros),
        cmocka_unit_test(test_header_line_for_install),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}
