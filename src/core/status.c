/* status.c — messages and exit codes of sf_status, from the X-macro list in status.h. */
#include "siloflow/status.h"

#include <stdio.h>
#include <string.h>

static const char *const status_messages[] = {
#define SF_STATUS_TEXT(name, code, text) text,
    SF_STATUS_LIST(SF_STATUS_TEXT)
#undef SF_STATUS_TEXT
};

static const char *const status_names[] = {
#define SF_STATUS_NAME(name, code, text) #name,
    SF_STATUS_LIST(SF_STATUS_NAME)
#undef SF_STATUS_NAME
};

static const int status_codes[] = {
#define SF_STATUS_CODE(name, code, text) code,
    SF_STATUS_LIST(SF_STATUS_CODE)
#undef SF_STATUS_CODE
};

const char *sf_status_message(sf_status s) {
  return (s >= 0 && s < SF_STATUS_COUNT) ? status_messages[s] : "unknown status";
}

const char *sf_status_name(sf_status s) {
  return (s >= 0 && s < SF_STATUS_COUNT) ? status_names[s] : "SF_UNKNOWN";
}

int sf_status_exit_code(sf_status s) {
  return (s >= 0 && s < SF_STATUS_COUNT) ? status_codes[s] : 1;
}

sf_status sf_error_vset(sf_error *err, sf_status s, const char *fmt, va_list ap) {
  if (err) {
    err->status = s;
    vsnprintf(err->message, sizeof err->message, fmt, ap);
  }
  return s;
}

sf_status sf_error_set(sf_error *err, sf_status s, const char *fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  sf_error_vset(err, s, fmt, ap);
  va_end(ap);
  return s;
}

void sf_error_clear(sf_error *err) {
  if (err) {
    err->status = SF_OK;
    err->message[0] = '\0';
  }
}
