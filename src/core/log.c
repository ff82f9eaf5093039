/* log.c: messages and the terminal progress bar (see log.h). */
#include "core/log.h"

#include <stdarg.h>
#include <stdio.h>
#include <time.h>
#include <unistd.h>

int log_level = LOG_NORMAL;

double now_seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}

static void vlog(int min, const char *prefix, const char *fmt, va_list ap)
{
    if (log_level < min) return;
    flockfile(stderr); /* one whole line even when render threads log at once */
    fputs(prefix, stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    funlockfile(stderr);
}

void log_info(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(LOG_NORMAL, "", fmt, ap);
    va_end(ap);
}

void log_verbose(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(LOG_VERBOSE, "", fmt, ap);
    va_end(ap);
}

void log_warn(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vlog(LOG_NORMAL, "ldir: warning: ", fmt, ap);
    va_end(ap);
}

void progress_begin(progress *p, const char *label, long total)
{
    p->label = label;
    p->total = total;
    p->done = 0;
    p->t0 = p->last_draw = now_seconds();
    p->active = log_level >= LOG_NORMAL && isatty(STDERR_FILENO);
}

static void progress_draw(progress *p, double t)
{
    double el = t - p->t0;
    double rate = el > 0 ? (double)p->done / el : 0;
    double left = rate > 0 ? (double)(p->total - p->done) / rate : 0;
    int width = 30;
    int fill = p->total > 0 ? (int)((double)width * (double)p->done / (double)p->total) : 0;
    fprintf(stderr, "\r%s [", p->label);
    for (int i = 0; i < width; i++) fputc(i < fill ? '#' : '.', stderr);
    fprintf(stderr, "] %ld/%ld %.1f/s %.0fs left ", p->done, p->total, rate, left);
    fflush(stderr);
    p->last_draw = t;
}

void progress_step(progress *p, long n)
{
    p->done += n;
    if (!p->active) return;
    double t = now_seconds();
    if (t - p->last_draw > 0.1 || p->done >= p->total) progress_draw(p, t);
}

void progress_end(progress *p)
{
    if (!p->active) return;
    progress_draw(p, now_seconds());
    fputc('\n', stderr);
    p->active = 0;
}
