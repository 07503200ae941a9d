/* rng.c — a seeded GSL Mersenne-Twister generator with savable state. */
#include "siloflow/rng.h"

#include <gsl/gsl_randist.h>
#include <gsl/gsl_rng.h>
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

double sf_rng_uniform(sf_rng *rng) { return gsl_rng_uniform(rng->gen); }

double sf_rng_uniform_range(sf_rng *rng, double a, double b) {
  return a + (b - a) * gsl_rng_uniform(rng->gen);
}

double sf_rng_gaussian(sf_rng *rng, double sigma) { return gsl_ran_gaussian(rng->gen, sigma); }

size_t sf_rng_state_size(const sf_rng *rng) { return gsl_rng_size(rng->gen); }

void sf_rng_state_save(const sf_rng *rng, void *buffer) {
  memcpy(buffer, gsl_rng_state(rng->gen), gsl_rng_size(rng->gen));
}

void sf_rng_state_load(sf_rng *rng, const void *buffer) {
  memcpy(gsl_rng_state(rng->gen), buffer, gsl_rng_size(rng->gen));
}
