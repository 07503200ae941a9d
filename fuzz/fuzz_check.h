/* fuzz_check.h — what the case harnesses check besides "no crash, no leak, no UB".
 *
 * A case that was accepted must survive a round trip exactly: written by sf_case_to_string
 * and read back, every value is identical (sf_case_equal). A rejected input must come back
 * as SF_ERR_INPUT with a non-empty message. Violations abort, which libFuzzer reports as a
 * crash with the input saved. */
#ifndef SF_FUZZ_CHECK_H
#define SF_FUZZ_CHECK_H

#include <stdio.h>
#include <stdlib.h>

#include "siloflow/case.h"

static inline void sf_fuzz_fail(const char *what, const char *message) {
  fprintf(stderr, "fuzz check failed: %s\n%s\n", what, message ? message : "");
  abort();
}

static inline void sf_fuzz_check_rejected(sf_status s, const sf_error *err) {
  if (s != SF_ERR_INPUT) sf_fuzz_fail("error status is not SF_ERR_INPUT", err->message);
  if (err->message[0] == '\0') sf_fuzz_fail("error without a message", NULL);
}

static inline void sf_fuzz_check_round_trip(const sf_case *c) {
  char *text = sf_case_to_string(c);
  if (!text) sf_fuzz_fail("sf_case_to_string returned NULL", NULL);
  sf_case back;
  sf_error err;
  sf_error_clear(&err);
  if (sf_case_load_string(&back, text, "round-trip", &err) != SF_OK)
    sf_fuzz_fail("written case does not read back", err.message);
  if (!sf_case_equal(c, &back)) sf_fuzz_fail("written case reads back different values", text);
  free(text);
  /* Validation must not crash; any outcome is fine, but a failure needs a message. */
  sf_status s = sf_case_validate(c, NULL, &err);
  if (s != SF_OK) sf_fuzz_check_rejected(s, &err);
}

#endif
