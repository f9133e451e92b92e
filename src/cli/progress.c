/* progress.c - one self-overwriting progress line on stderr.
 *
 * Only for people: callers turn it on when stderr is a terminal and
 * --quiet was not given, so logs and pipes never see carriage returns. */
#include "cli.h"

void cli_progress_start(cli_progress *p, const char *cmd, long total, int on)
{
    p->on = on && total > 0;
    p->cmd = cmd;
    p->total = total;
    p->start = cli_now();
    p->last = -1.0;
}

static void clock_text(char *buf, size_t n, double sec)
{
    long s = (long)(sec + 0.5);
    if (s >= 3600)
        snprintf(buf, n, "%ld:%02ld:%02ld", s / 3600, s / 60 % 60, s % 60);
    else
        snprintf(buf, n, "%ld:%02ld", s / 60, s % 60);
}

void cli_progress_update(cli_progress *p, long done)
{
    if (!p->on)
        return;
    double now = cli_now();
    if (done < p->total && p->last >= 0 && now - p->last < 0.1)
        return;
    p->last = now;
    double el = now - p->start;
    double fps = el > 0 ? (double)done / el : 0.0;
    char left[32] = "?";
    if (fps > 0)
        clock_text(left, sizeof left, (double)(p->total - done) / fps);
    char spent[32];
    clock_text(spent, sizeof spent, el);
    /* \r back to the start, \033[K clears what a longer line left */
    fprintf(stderr, "\rvoxwarp %s: %ld/%ld frames  %.1f fps  %s elapsed  %s left\033[K", p->cmd,
            done, p->total, fps, spent, left);
    fflush(stderr);
}

void cli_progress_end(cli_progress *p)
{
    if (p->on && p->last >= 0)
        fputc('\n', stderr);
    p->on = 0;
}
