/* rng.h — the seeded random number generator of a run (GSL's MT19937).
 *
 * Same seed, same sequence on every machine. The state can be saved into and
 * restored from a checkpoint, so a resumed run draws the same numbers. */
#ifndef SILOFLOW_RNG_H
#define SILOFLOW_RNG_H

#include <stddef.h>
#include <stdint.h>

#include "siloflow/status.h"

typedef struct sf_rng sf_rng;

sf_rng *sf_rng_create(uint64_t seed);
void sf_rng_destroy(sf_rng **rng);
/* Uniform on [0, 1). */
double sf_rng_uniform(sf_rng *rng);
/* Uniform on [a, b). */
double sf_rng_uniform_range(sf_rng *rng, double a, double b);
/* Normal with mean 0 and standard deviation sigma. */
double sf_rng_gaussian(sf_rng *rng, double sigma);
/* Size in bytes of the generator state, and copies of it out and in. */
size_t sf_rng_state_size(const sf_rng *rng);
void sf_rng_state_save(const sf_rng *rng, void *buffer);
/* Restores a state of size bytes saved by sf_rng_state_save. A state of another size or one
 * that is not a valid MT19937 state (index out of range, a word over 32 bits, all words
 * zero) is SF_ERR_IO and leaves the generator as it was. */
sf_status sf_rng_state_load(sf_rng *rng, const void *buffer, size_t size, sf_error *err);

#endif
