/* fuzz_case_set.c — libFuzzer harness: arbitrary bytes as `--set` assignments (sf_case_set).
 * Each line of the input is one assignment, applied in order over the defaults, as a
 * command line with several --set options would. See fuzz_check.h for the checks. */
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
  sf_case_defaults(&c);
  char *line = text;
  while (line) {
    char *next = strchr(line, '\n');
    if (next) *next++ = '\0';
    sf_case before = c;
    sf_error err;
    sf_error_clear(&err);
    sf_status s = sf_case_set(&c, line, &err);
    if (s != SF_OK) {
      sf_fuzz_check_rejected(s, &err);
      if (!sf_case_equal(&c, &before)) sf_fuzz_fail("a rejected --set changed the case", line);
    }
    line = next;
  }
  sf_fuzz_check_round_trip(&c);
  free(text);
  return 0;
}
