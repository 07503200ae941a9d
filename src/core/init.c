/* init.c — process-wide set-up: GSL's abort handler off, FP traps in debug builds. */
#define _GNU_SOURCE
#include "siloflow/init.h"

#include <fenv.h>
#include <gsl/gsl_errno.h>

#ifndef SF_VERSION_STRING
#define SF_VERSION_STRING "0.0.0"
#endif

void sf_init(void) {
  gsl_set_error_handler_off();
#if defined(SF_TRAP_FPE) && defined(__GLIBC__)
  feenableexcept(FE_INVALID | FE_DIVBYZERO | FE_OVERFLOW);
#endif
}

const char *sf_version(void) {
  return SF_VERSION_STRING;
}
