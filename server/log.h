/* log.h: leveled logging to stderr. No global state: every module that logs holds a
 * lugri_log pointer; LUGRI_LOG() checks the level before anything is formatted. */
#ifndef LUGRI_SERVER_LOG_H
#define LUGRI_SERVER_LOG_H

#include <stdio.h>

#include "lugre/server.h"

typedef struct lugri_log {
    lugre_log_level level; /* messages above this level are dropped unformatted */
    FILE *out;             /* NULL: stderr */
} lugri_log;

/* Formats and writes one line "2024-01-01T12:00:00.123Z lugred LEVEL message\n". */
void lugri_log_write(const lugri_log *log, lugre_log_level level, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

/* Name of a level ("error", "warn", "info", "debug"); parse returns -1 for unknown names. */
const char *lugri_log_level_name(lugre_log_level level);
int lugri_log_level_parse(const char *name, lugre_log_level *out);

#define LUGRI_LOG(log, lvl, ...)                                                                   \
    do {                                                                                           \
        if ((log) && (lvl) <= (log)->level)                                                        \
            lugri_log_write((log), (lvl), __VA_ARGS__);                                            \
    } while (0)

#define LOG_ERROR(log, ...) LUGRI_LOG(log, LUGRE_LOG_ERROR, __VA_ARGS__)
#define LOG_WARN(log, ...)  LUGRI_LOG(log, LUGRE_LOG_WARN, __VA_ARGS__)
#define LOG_INFO(log, ...)  LUGRI_LOG(log, LUGRE_LOG_INFO, __VA_ARGS__)
#define LOG_DEBUG(log, ...) LUGRI_LOG(log, LUGRE_LOG_DEBUG, __VA_ARGS__)

#endif
