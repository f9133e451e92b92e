/* movie.c - the view sequences of rotate beyond equal steps of azimuth:
 * rocking back and forth, forward then backward (bounce), a constant
 * angular step whatever the frame count, and turns about an axis of the
 * camera frame (vw_view's turn), which pass over the poles without the
 * flip of an elevation sweep.  Also render's --turn / --turn-angle, so
 * that every frame of a movie is a view `render` can make.
 *
 * Every sequence is a walk at constant angular speed: frame k has
 * travelled d = k * step degrees (step = --step, else the sequence's
 * period over the frame count), folded into the sequence's path:
 *   turn:   from + d (period to - from);
 *   bounce: from .. to .. from, a triangle of period 2 (to - from);
 *   rock:   from, up to from + DEG/2, down to from - DEG/2, back: a
 *           triangle of period 2 DEG about from.
 * With the default step every period ends where it began: frame N would
 * be frame 0, so the sequence loops without a seam, and the step between
 * frames is constant (for rock and bounce when N is a multiple of 4 or 2:
 * else the turning point falls between two frames, which are then closer). */
#include <math.h>
#include <string.h>

#include "cli.h"

static const cli_opt rotate_movie_opts[] = {
    { "rock", "DEG", "rock back and forth through DEG degrees about --from (even speed, "
                     "a seamless loop)" },
    { "bounce", NULL, "forward from --from to --to, then back (a seamless loop)" },
    { "step", "DEG", "degrees between frames, whatever --frames (default: the sequence over "
                     "--frames)" },
    { "turn", "yaw|pitch|roll|X,Y,Z", "turn about an axis of the camera frame (x right, y up, "
                                      "z toward the viewer) after the view's angles: over the "
                                      "poles without flipping; angles then start at 0" },
    { NULL, NULL, NULL },
};

static const cli_opt render_movie_opts[] = {
    { "turn", "yaw|pitch|roll|X,Y,Z", "an extra rotation about an axis of the camera frame "
                                      "after the view's angles (as rotate --turn)" },
    { "turn-angle", "DEG", "the angle of --turn (frame k of rotate --turn: see rotate --list)" },
    { NULL, NULL, NULL },
};

int cli_parse_turn_axis(const char *s, double axis[3])
{
    static const char *names[3] = { "pitch", "yaw", "roll" };
    for (int a = 0; a < 3; a++)
        if (!strcmp(s, names[a])) {
            axis[0] = axis[1] = axis[2] = 0;
            axis[a] = 1;
            return 0;
        }
    if (cli_parse_doubles(s, axis, 3))
        return -1;
    double n = sqrt(axis[0] * axis[0] + axis[1] * axis[1] + axis[2] * axis[2]);
    return n > 0 && isfinite(n) ? 0 : -1;
}

static int movie_handle(void *state, const char *name, const char *value)
{
    cli_movie *m = state;
    if (!strcmp(name, "bounce")) {
        m->bounce = 1;
        return 0;
    }
    if (!strcmp(name, "turn")) {
        if (cli_parse_turn_axis(value, m->axis))
            return cli_usage_error(m->cmd, "--turn '%s': expected yaw, pitch, roll or a "
                                   "nonzero axis X,Y,Z", value);
        m->turn = 1;
        return 0;
    }
    double d;
    if (cli_parse_double(value, &d) || !isfinite(d))
        return cli_usage_error(m->cmd, "--%s '%s': expected an angle in degrees", name, value);
    if (!strcmp(name, "turn-angle")) {
        m->angle = d;
        m->have_angle = 1;
    } else if (!strcmp(name, "rock")) {
        if (!(d > 0 && d <= 360))
            return cli_usage_error(m->cmd, "--rock '%s': expected a swing in (0, 360] degrees",
                                   value);
        m->rock = d;
    } else {
        if (!(fabs(d) > 0 && fabs(d) <= 360))
            return cli_usage_error(m->cmd, "--step '%s': expected a nonzero step of at most "
                                   "360 degrees", value);
        m->step = d;
    }
    return 0;
}

void cli_movie_init(cli_movie *m, const char *cmd)
{
    memset(m, 0, sizeof *m);
    m->cmd = cmd;
}

int cli_movie_groups(cli_movie *m, int render, cli_group *groups, int max)
{
    if (max < 1)
        return 0;
    groups[0] = (cli_group){ render ? "Turn" : "Movie", render ? render_movie_opts
                                                               : rotate_movie_opts,
                             movie_handle, m };
    return 1;
}

int cli_movie_check(const cli_movie *m, int have_to, int have_axis)
{
    if (m->rock && m->bounce)
        return cli_usage_error(m->cmd, "--rock and --bounce exclude each other");
    if (m->rock && have_to)
        return cli_usage_error(m->cmd, "--rock swings about --from: --to does not apply");
    if (m->turn && have_axis)
        return cli_usage_error(m->cmd, "--turn and --axis exclude each other: --turn turns "
                               "about a camera axis, --axis about a volume axis");
    if (m->have_angle && !m->turn)
        return cli_usage_error(m->cmd, "--turn-angle needs --turn AXIS");
    return CLI_OK;
}

double cli_movie_angle(const cli_movie *m, double from, double to, long n, long k)
{
    if (!m->rock && !m->bounce && !m->step)
        return cli_frame_angle(from, to, n, k); /* the plain turn, as before */
    double span = to - from;
    double period = m->rock ? 2 * m->rock : m->bounce ? 2 * span : span;
    double step = m->step ? m->step : period / (double)n;
    double d = step * (double)k;
    if (m->rock) {
        double A = m->rock, u = fmod(fabs(d), 2 * A);
        double pos = u <= A / 2 ? u : u <= 1.5 * A ? A - u : u - 2 * A;
        return from + (d < 0 ? -pos : pos);
    }
    if (m->bounce) {
        double L = fabs(span), u = fmod(fabs(d), 2 * L);
        double pos = u <= L ? u : 2 * L - u;
        return from + (span < 0 ? -pos : pos);
    }
    return from + d;
}

void cli_movie_view(const cli_movie *m, vw_view *view, double angle)
{
    if (m->turn) {
        memcpy(view->turn_axis, m->axis, sizeof view->turn_axis);
        view->turn = angle;
    } else {
        view->azimuth = angle;
    }
}
