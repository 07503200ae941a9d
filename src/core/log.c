/* log.c — levelled logging to stderr and an optional log file (the run's log.txt). */
/* gmtime_r, clock_gettime, fileno are POSIX: declare them under -std=c17 (gcc's -fopenmp
 * happened to expose them, clang's does not). */
#define _POSIX_C_SOURCE 200809L
#include "siloflow/log.h"

#include <stdarg.h>
#include <time.h>

static const char *const level_names[] = {"debug", "info", "warning", "error"};

void sf_logger_init(sf_logger *log, bool quiet) {
  log->stderr_level = quiet ? SF_LOG_WARN : SF_LOG_INFO;
  log->quiet = quiet;
  log->file = NULL;
}

int sf_logger_open_file(sf_logger *log, const char *path) {
  log->file = fopen(path, "a");
  return log->file ? 0 : -1;
}

void sf_logger_close(sf_logger *log) {
  if (log && log->file) {
    fclose(log->file);
    log->file = NULL;
  }
}

void sf_log(sf_logger *log, sf_log_level level, const char *fmt, ...) {
  if (!log) return;
  va_list ap;
  if (level >= log->stderr_level) {
    va_start(ap, fmt);
    if (level >= SF_LOG_WARN)
      fprintf(stderr, "siloflow: %s: ", level_names[level]);
    else
      fputs("siloflow: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
  }
  if (log->file) {
    char stamp[32];
    time_t now = time(NULL);
    struct tm tm_now;
    gmtime_r(&now, &tm_now);
    strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", &tm_now);
    va_start(ap, fmt);
    fprintf(log->file, "%s [%s] ", stamp, level_names[level]);
    vfprintf(log->file, fmt, ap);
    fputc('\n', log->file);
    fflush(log->file);
    va_end(ap);
  }
}
