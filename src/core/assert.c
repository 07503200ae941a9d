/* assert.c — the failure path of SF_ASSERT. */
#include "siloflow/assert.h"

#include <stdio.h>
#include <stdlib.h>

_Noreturn void sf_assert_fail(const char *expr, const char *file, int line) {
  fprintf(stderr, "siloflow: internal error: assertion `%s` failed at %s:%d\n", expr, file, line);
  fflush(stderr);
  abort();
}
