/* fuzz_sweep_load.c — libFuzzer harness: arbitrary bytes as a sweep file (sf_sweep_load_string).
 *
 * The bytes are made a C string, as for the case harness. A rejected sweep must come back as
 * SF_ERR_INPUT with a message. An accepted sweep must be well formed: at least one run, every
 * run named, the names distinct, every value index inside its axis (or SF_SWEEP_NO_VALUE in
 * a combined sweep), every override a SECTION.KEY=VALUE; each run's command line can be
 * written; and the effective case of each of the first runs is either accepted by the case
 * system or refused with SF_ERR_INPUT and a message (sf_sweep_run_case). Violations abort,
 * which libFuzzer reports as a crash with the input saved. Relative paths in the input are
 * taken from the current directory. */
#include <stdint.h>
#include <string.h>

#include "campaign/sweep.h"
#include "fuzz_check.h"

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size);

/* Runs whose effective case is built and validated (each loads its base case). */
enum { CHECKED_RUNS = 4 };

static void check_sweep(const sf_sweep *s) {
  if (s->nruns == 0 || !s->runs) sf_fuzz_fail("accepted sweep without runs", s->origin);
  for (size_t r = 0; r < s->nruns; r++) {
    const sf_sweep_run *run = &s->runs[r];
    if (run->name[0] == '\0') sf_fuzz_fail("run without a name", s->origin);
    if (run->dir[0] == '\0') sf_fuzz_fail("run without a directory", run->name);
    for (size_t q = 0; q < r && q < 64; q++)
      if (strcmp(run->name, s->runs[q].name) == 0) sf_fuzz_fail("two runs share a name", run->name);
    for (size_t k = 0; k < s->naxes; k++) {
      size_t v = run->value_index[k];
      if (v == SF_SWEEP_NO_VALUE && s->nparts) continue;
      if (v >= s->axes[k].nvalues) sf_fuzz_fail("value index outside its axis", run->name);
    }
    for (size_t k = 0; k < run->nsets; k++)
      if (!strchr(run->sets[k], '=') || run->sets[k][0] == '=')
        sf_fuzz_fail("override is not SECTION.KEY=VALUE", run->sets[k]);
  }
  size_t n = s->nruns < CHECKED_RUNS ? s->nruns : CHECKED_RUNS;
  for (size_t r = 0; r < n; r++) {
    char *command = sf_sweep_command(s, r, NULL);
    if (!command) sf_fuzz_fail("sf_sweep_command returned NULL", s->runs[r].name);
    free(command);
    sf_case c;
    sf_error err;
    sf_error_clear(&err);
    sf_status st = sf_sweep_run_case(s, r, &c, &err);
    if (st != SF_OK) sf_fuzz_check_rejected(st, &err);
  }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size) {
  char *text = malloc(size + 1);
  if (!text) return 0;
  memcpy(text, data, size);
  text[size] = '\0';
  sf_sweep *s = NULL;
  sf_error err;
  sf_error_clear(&err);
  sf_status st = sf_sweep_load_string(&s, text, "fuzz-sweep.ini", NULL, &err);
  if (st == SF_OK) {
    if (!s) sf_fuzz_fail("accepted sweep is NULL", NULL);
    check_sweep(s);
    sf_sweep_destroy(&s);
  } else {
    if (s) sf_fuzz_fail("rejected sweep was returned", err.message);
    sf_fuzz_check_rejected(st, &err);
  }
  free(text);
  return 0;
}
