/* memory_opts.c - the memory limit of the tool's contexts (--max-memory,
 * in the Input option group).  Process-wide state is fine here: it is the
 * tool's, not the library's (the library keeps none). */
#include <math.h>
#include <stdlib.h>
#include <unistd.h>

#include "cli.h"

static int limit_set;
static size_t limit;

int cli_parse_bytes(const char *s, size_t *out)
{
    char *end;
    double v = strtod(s, &end);
    double unit = 1;
    if (end == s || !(v >= 0) || !isfinite(v))
        return -1;
    switch (*end) {
    case 'k': case 'K': unit = 1024.0; end++; break;
    case 'm': case 'M': unit = 1024.0 * 1024; end++; break;
    case 'g': case 'G': unit = 1024.0 * 1024 * 1024; end++; break;
    case 't': case 'T': unit = 1024.0 * 1024 * 1024 * 1024; end++; break;
    default: break;
    }
    if (*end == 'i' && unit > 1)
        end++; /* "512Mi" */
    if (*end == 'B' || *end == 'b')
        end++;
    if (*end || v * unit >= 18446744073709551616.0 || v * unit > (double)SIZE_MAX)
        return -1;
    *out = (size_t)(v * unit);
    return 0;
}

void cli_set_max_memory(size_t bytes)
{
    limit = bytes;
    limit_set = 1;
}

size_t cli_max_memory(void)
{
    if (limit_set)
        return limit;
    /* Default: 3/4 of physical memory, so that a header promising more
     * fails with a clear message instead of the machine swapping or the
     * process being killed. */
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages <= 0 || page <= 0)
        return 0;
    double bytes = (double)pages * (double)page * 0.75;
    return bytes >= (double)SIZE_MAX ? 0 : (size_t)bytes;
}
