/* log.h — the run's logger: levelled messages to stderr and, optionally, to a file.
 *
 * A logger is an object passed explicitly (no global); a NULL logger is valid and
 * discards everything, so library code can log unconditionally. */
#ifndef SILOFLOW_LOG_H
#define SILOFLOW_LOG_H

#include <stdbool.h>
#include <stdio.h>

typedef enum { SF_LOG_DEBUG, SF_LOG_INFO, SF_LOG_WARN, SF_LOG_ERROR } sf_log_level;

typedef struct sf_logger {
  sf_log_level stderr_level; /* messages at or above this go to stderr */
  bool quiet;                /* when true, only warnings and errors reach stderr */
  FILE *file;                /* optional: every message at or above DEBUG, owned */
} sf_logger;

/* A logger that writes INFO and above to stderr (WARN and above when quiet). */
void sf_logger_init(sf_logger *log, bool quiet);
/* Also copy every message to path (appended); returns 0 on success, -1 on failure. */
int sf_logger_open_file(sf_logger *log, const char *path);
/* Closes the log file, if any. */
void sf_logger_close(sf_logger *log);

void sf_log(sf_logger *log, sf_log_level level, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));

#define sf_log_info(log, ...) sf_log((log), SF_LOG_INFO, __VA_ARGS__)
#define sf_log_warn(log, ...) sf_log((log), SF_LOG_WARN, __VA_ARGS__)
#define sf_log_error(log, ...) sf_log((log), SF_LOG_ERROR, __VA_ARGS__)
#define sf_log_debug(log, ...) sf_log((log), SF_LOG_DEBUG, __VA_ARGS__)

#endif
