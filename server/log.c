/* log.c: one line per message on stderr, with a UTC timestamp and the level. */
#include <stdarg.h>
#include <string.h>
#include <time.h>

#include "log.h"

static const char *const s_names[] = {"error", "warn", "info", "debug"};

const char *lugri_log_level_name(lugre_log_level level)
{
    return (level >= LUGRE_LOG_ERROR && level <= LUGRE_LOG_DEBUG) ? s_names[level] : "?";
}

int lugri_log_level_parse(const char *name, lugre_log_level *out)
{
    for (int i = 0; name && i <= (int)LUGRE_LOG_DEBUG; i++)
        if (strcmp(name, s_names[i]) == 0) {
            *out = (lugre_log_level)i;
            return 0;
        }
    return -1;
}

void lugri_log_write(const lugri_log *log, lugre_log_level level, const char *fmt, ...)
{
    char line[1024];
    struct timespec ts;
    struct tm tm;
    clock_gettime(CLOCK_REALTIME, &ts);
    gmtime_r(&ts.tv_sec, &tm);
    size_t n = strftime(line, sizeof line, "%Y-%m-%dT%H:%M:%S", &tm);
    int m = snprintf(line + n, sizeof line - n, ".%03ldZ lugred %-5s ", ts.tv_nsec / 1000000L,
                     lugri_log_level_name(level));
    if (m > 0)
        n += (size_t)m;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(line + n, sizeof line - n, fmt, ap);
    va_end(ap);
    /* one fputs per line so lines from several processes on one terminal do not interleave */
    FILE *out = log && log->out ? log->out : stderr;
    size_t len = strlen(line);
    if (len + 1 < sizeof line) {
        line[len] = '\n';
        line[len + 1] = '\0';
    } else {
        line[sizeof line - 2] = '\n';
    }
    fputs(line, out);
    fflush(out);
}
