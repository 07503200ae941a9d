/* fuzz_case_load.c — libFuzzer harness: arbitrary bytes as a case file (sf_case_load_string).
 * The bytes are made a C string (the parser's input; an embedded NUL ends the text as it
 * would for sf_case_load_string's callers). See fuzz_check.h for the checks. */
#include <stdint.h>
#include <string.h>

#include "fuzz_check.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  char *text = malloc(size + 1);
  if (!text) return 0;
  memcpy(text, data, size);
  text[size] = '\0';
  sf_case c;
  sf_error err;
  sf_error_clear(&err);
  sf_status s = sf_case_load_string(&c, text, "fuzz.ini", &err);
  if (s == SF_OK)
    sf_fuzz_check_round_trip(&c);
  else
    sf_fuzz_check_rejected(s, &err);
  free(text);
  return 0;
}
