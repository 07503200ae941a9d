/* status.h — error codes of siloflow and the error record that carries a message.
 *
 * Every fallible function returns an sf_status. When it is not SF_OK the function has
 * also written a human-readable message (what went wrong and what the user should
 * change) into the sf_error it was given, if any. The list below is the single
 * source of the codes, their messages and the process exit status they map to
 * (docs/outputs.md: 2 bad input, 3 numerical failure or no result, 4 input/output error). */
#ifndef SILOFLOW_STATUS_H
#define SILOFLOW_STATUS_H

#include <stdarg.h>

/* X(name, exit status, message) */
#define SF_STATUS_LIST(X)                                               \
  X(SF_OK, 0, "success")                                                \
  X(SF_ERR_USAGE, 2, "bad command line")                                \
  X(SF_ERR_INPUT, 2, "bad case or input value")                         \
  X(SF_ERR_UNSUPPORTED, 2, "not supported by this build or this model") \
  X(SF_ERR_NUMERIC, 3, "numerical failure")                             \
  X(SF_ERR_NOT_CONVERGED, 3, "iterative solver did not converge")       \
  X(SF_ERR_IO, 4, "input/output error")                                 \
  X(SF_ERR_EXISTS, 2, "output exists and would be overwritten")         \
  X(SF_ERR_NOMEM, 4, "out of memory")                                   \
  X(SF_ERR_INTERRUPTED, 130, "interrupted by a signal")                 \
  X(SF_ERR_NO_RESULT, 3, "the run finished without a result")

typedef enum {
#define SF_STATUS_ENUM(name, code, text) name,
  SF_STATUS_LIST(SF_STATUS_ENUM)
#undef SF_STATUS_ENUM
      SF_STATUS_COUNT
} sf_status;

/* The message of a status code ("bad case or input value"). */
const char *sf_status_message(sf_status s);
/* The process exit status that a command returning s must exit with. */
int sf_status_exit_code(sf_status s);
/* The enum name as text ("SF_ERR_INPUT"), for logs and tests. */
const char *sf_status_name(sf_status s);

/* An error record: the status and a specific message. */
typedef struct sf_error {
  sf_status status;
  char message[1024];
} sf_error;

/* Sets err (when not NULL) to status s with a printf-style message; returns s so that
 * callers can write `return sf_error_set(err, SF_ERR_INPUT, "...", ...);`. */
sf_status sf_error_set(sf_error *err, sf_status s, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
sf_status sf_error_vset(sf_error *err, sf_status s, const char *fmt, va_list ap);
/* Resets err to SF_OK with an empty message. */
void sf_error_clear(sf_error *err);

#endif
