/* test_core.c — status list, arena alignment and growth, RNG determinism and state, the
 * progress status file. */
#define _POSIX_C_SOURCE 200809L
#include <stdint.h>
#include <stdlib.h>
#include <unistd.h>

#include "core/progress.h"
#include "sf_test.h"
#include "siloflow/arena.h"
#include "siloflow/rng.h"
#include "siloflow/status.h"

static void status_codes_map_to_exit_codes(sf_test *t) {
  SF_CHECK_INT(t, sf_status_exit_code(SF_OK), 0);
  SF_CHECK_INT(t, sf_status_exit_code(SF_ERR_INPUT), 2);
  SF_CHECK_INT(t, sf_status_exit_code(SF_ERR_USAGE), 2);
  SF_CHECK_INT(t, sf_status_exit_code(SF_ERR_NUMERIC), 3);
  SF_CHECK_INT(t, sf_status_exit_code(SF_ERR_IO), 4);
  SF_CHECK(t, strcmp(sf_status_name(SF_ERR_IO), "SF_ERR_IO") == 0);
  sf_error err;
  sf_status s = sf_error_set(&err, SF_ERR_INPUT, "key %s out of range", "orifice.D");
  SF_CHECK_INT(t, s, SF_ERR_INPUT);
  SF_CHECK(t, strcmp(err.message, "key orifice.D out of range") == 0);
}

static void arena_aligns_and_grows(sf_test *t) {
  sf_arena *a = sf_arena_create(1000);
  SF_CHECK(t, a != NULL);
  double *first = sf_arena_doubles(a, 10);
  for (int i = 0; i < 10; i++) first[i] = i;
  for (int k = 0; k < 100; k++) {
    /* every other block uninitialised (sf_arena_alloc), the others zeroed */
    unsigned char *p =
        k % 2 ? sf_arena_alloc(a, 1000 + (size_t)k) : sf_arena_alloc_zeroed(a, 1000 + (size_t)k);
    SF_CHECK(t, ((uintptr_t)p % 64) == 0);
    if (k % 2 == 0) SF_CHECK(t, p[0] == 0 && p[999] == 0 && p[999 + k] == 0);
    memset(p, 0xAB, 1000 + (size_t)k);
  }
  for (int i = 0; i < 10; i++) SF_CHECK_CLOSE(t, first[i], (double)i, 0.0);
  double *z = sf_arena_doubles_zeroed(a, 100);
  for (int i = 0; i < 100; i++) SF_CHECK(t, z[i] == 0.0);
#ifdef SF_ARENA_POISON
  /* the debug arena: signalling NaNs, every 8 bytes */
  double *u = sf_arena_doubles(a, 100);
  for (int i = 0; i < 100; i++) {
    uint64_t bits;
    memcpy(&bits, &u[i], sizeof bits);
    SF_CHECK(t, bits == UINT64_C(0x7FF4000000000000));
  }
#endif
  SF_CHECK(t, sf_arena_used(a) >= 100 * 1000);
  sf_arena_destroy(&a);
  SF_CHECK(t, a == NULL);
}

static void rng_is_seeded_and_restorable(sf_test *t) {
  sf_rng *a = sf_rng_create(42), *b = sf_rng_create(42), *c = sf_rng_create(43);
  int same = 1, differs = 0;
  for (int i = 0; i < 100; i++) {
    double x = sf_rng_uniform(a), y = sf_rng_uniform(b), z = sf_rng_uniform(c);
    same &= (x == y);
    differs |= (x != z);
    SF_CHECK(t, x >= 0 && x < 1);
  }
  SF_CHECK(t, same);
  SF_CHECK(t, differs);
  size_t n = sf_rng_state_size(a);
  void *state = malloc(n);
  sf_rng_state_save(a, state);
  double next[5];
  for (int i = 0; i < 5; i++) next[i] = sf_rng_uniform(a);
  SF_CHECK(t, sf_rng_state_load(b, state, n, NULL) == SF_OK);
  for (int i = 0; i < 5; i++) SF_CHECK(t, sf_rng_uniform(b) == next[i]);
  /* a corrupted state (bytes 0x80: the MT19937 index negative, words over 32 bits), a short
   * one and an all-zero one are refused and leave the generator as it was */
  unsigned char *bad = malloc(n);
  sf_error err;
  sf_rng_state_save(b, state);
  memset(bad, 0x80, n);
  SF_CHECK(t, sf_rng_state_load(b, bad, n, &err) == SF_ERR_IO);
  SF_CHECK(t, sf_rng_state_load(b, state, n - 1, &err) == SF_ERR_IO);
  memset(bad, 0, n);
  SF_CHECK(t, sf_rng_state_load(b, bad, n, &err) == SF_ERR_IO);
  free(bad);
  sf_rng_state_load(a, state, n, NULL);
  for (int i = 0; i < 5; i++) SF_CHECK(t, sf_rng_uniform(b) == sf_rng_uniform(a));
  /* Mean of uniforms on [2,4) over 1e5 draws: 3 +- 3 sigma, sigma = (2/sqrt(12))/sqrt(1e5). */
  double sum = 0;
  for (int i = 0; i < 100000; i++) sum += sf_rng_uniform_range(c, 2.0, 4.0);
  SF_CHECK_CLOSE(t, sum / 100000, 3.0, 3 * 0.57735 / sqrt(1e5));
  free(state);
  sf_rng_destroy(&a);
  sf_rng_destroy(&b);
  sf_rng_destroy(&c);
}

/* The status file of a quiet progress: written at once and at the end, with the fraction of
 * the whole run (a resumed run starts part-way), replaced atomically (no .tmp left). */
static void progress_status_file_tracks_the_run(sf_test *t) {
  char path[] = "/tmp/sf_test_progress_XXXXXX";
  int fd = mkstemp(path);
  SF_CHECK(t, fd >= 0);
  if (fd < 0) return;
  close(fd);
  sf_progress p;
  sf_progress_begin(&p, NULL, "test", 25.0, 100.0, true);
  sf_progress_set_status_file(&p, path, 25.0);
  double fraction = -1, value = -1, total = -1, elapsed = -1, start = -1;
  FILE *f = fopen(path, "r");
  SF_CHECK(t, f != NULL);
  if (f) {
    SF_CHECK_INT(t,
                 fscanf(f, "fraction %lf value %lf total %lf elapsed %lf start %lf", &fraction,
                        &value, &total, &elapsed, &start),
                 5);
    fclose(f);
  }
  SF_CHECK_CLOSE(t, fraction, 0.25, 1e-9);
  SF_CHECK_CLOSE(t, start, 0.25, 1e-9); /* where this attempt took up */
  SF_CHECK_CLOSE(t, value, 25.0, 1e-12);
  SF_CHECK_CLOSE(t, total, 100.0, 1e-12);
  SF_CHECK(t, elapsed >= 0 && elapsed < 60);
  p.status_interval = 0; /* every update writes */
  sf_progress_update(&p, 60.0, NULL);
  f = fopen(path, "r");
  if (f) {
    SF_CHECK_INT(t,
                 fscanf(f, "fraction %lf value %lf total %lf elapsed %lf start %lf", &fraction,
                        &value, &total, &elapsed, &start),
                 5);
    fclose(f);
  }
  SF_CHECK_CLOSE(t, fraction, 0.6, 1e-9);
  SF_CHECK_CLOSE(t, start, 0.25, 1e-9); /* still the attempt's start, not the last value */
  sf_progress_end(&p, 100.0);
  f = fopen(path, "r");
  if (f) {
    SF_CHECK_INT(t, fscanf(f, "fraction %lf", &fraction), 1);
    fclose(f);
  }
  SF_CHECK_CLOSE(t, fraction, 1.0, 1e-12);
  char tmp[64];
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  SF_CHECK(t, access(tmp, F_OK) != 0);
  remove(path);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(status_codes_map_to_exit_codes),
      SF_TEST_ENTRY(arena_aligns_and_grows),
      SF_TEST_ENTRY(rng_is_seeded_and_restorable),
      SF_TEST_ENTRY(progress_status_file_tracks_the_run),
  };
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
