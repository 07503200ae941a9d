/* rng.c — a seeded GSL Mersenne-Twister generator with savable state. */
#include "siloflow/rng.h"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
#include <stdbool.h>
#include <stdlib.h>
#include <string.h>

struct sf_rng {
  gsl_rng *gen;
};

sf_rng *sf_rng_create(uint64_t seed) {
  sf_rng *r = malloc(sizeof *r);
  if (!r) return NULL;
  r->gen = gsl_rng_alloc(gsl_rng_mt19937);
  if (!r->gen) {
    free(r);
    return NULL;
  }
  gsl_rng_set(r->gen, (unsigned long)seed);
  return r;
}

void sf_rng_destroy(sf_rng **rng) {
  if (!rng || !*rng) return;
  gsl_rng_free((*rng)->gen);
  free(*rng);
  *rng = NULL;
}

double sf_rng_uniform(sf_rng *rng) {
  return gsl_rng_uniform(rng->gen);
}

double sf_rng_uniform_range(sf_rng *rng, double a, double b) {
  return a + (b - a) * gsl_rng_uniform(rng->gen);
}

double sf_rng_gaussian(sf_rng *rng, double sigma) {
  return gsl_ran_gaussian(rng->gen, sigma);
}

size_t sf_rng_state_size(const sf_rng *rng) {
  return gsl_rng_size(rng->gen);
}

void sf_rng_state_save(const sf_rng *rng, void *buffer) {
  memcpy(buffer, gsl_rng_state(rng->gen), gsl_rng_size(rng->gen));
}

/* GSL's MT19937 state (gsl/rng/mt.c): 624 words of 32 bits, each in an unsigned long, and
 * the index of the next word, 0 to 624 (624: the block is regenerated at the next draw). An
 * index out of that range makes GSL read outside the array. */
#define MT_N 624
typedef struct mt_state {
  unsigned long mt[MT_N];
  int mti;
} mt_state;

sf_status sf_rng_state_load(sf_rng *rng, const void *buffer, size_t size, sf_error *err) {
  const size_t expected = gsl_rng_size(rng->gen);
  if (size != expected)
    return sf_error_set(err, SF_ERR_IO, "RNG state of %zu bytes, expected %zu (MT19937)", size,
                        expected);
  if (expected != sizeof(mt_state))
    return sf_error_set(err, SF_ERR_IO,
                        "this GSL's MT19937 state (%zu bytes) is not the known layout (%zu)",
                        expected, sizeof(mt_state));
  mt_state m;
  memcpy(&m, buffer, sizeof m);
  if (m.mti < 0 || m.mti > MT_N)
    return sf_error_set(err, SF_ERR_IO, "RNG state: MT19937 index %d out of range [0, %d]", m.mti,
                        MT_N);
  bool any = false;
  for (int k = 0; k < MT_N; k++) {
    if (m.mt[k] > 0xffffffffUL)
      return sf_error_set(err, SF_ERR_IO, "RNG state: MT19937 word %d (%lu) exceeds 32 bits", k,
                          m.mt[k]);
    any |= m.mt[k] != 0;
  }
  if (!any) return sf_error_set(err, SF_ERR_IO, "RNG state: all MT19937 words are zero");
  memcpy(gsl_rng_state(rng->gen), &m, sizeof m);
  return SF_OK;
}
