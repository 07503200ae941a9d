/* hash.h — FNV-1a, the 64-bit hash of bytes that identifies a solver state.
 *
 *   h_0 = SF_HASH_SEED,  h_{k+1} = (h_k XOR byte_k) * 1099511628211  (mod 2^64)
 *
 * Fowler–Noll–Vo FNV-1a. Not cryptographic: two states with the same hash are taken to be
 * the same bits (determinism tests, summary.json `state_hash`, the answer files). */
#ifndef SILOFLOW_HASH_H
#define SILOFLOW_HASH_H

#include <stddef.h>
#include <stdint.h>

#define SF_HASH_SEED 1469598103934665603ULL

/* Continues the hash h over bytes bytes at data (data may be NULL when bytes is 0). */
uint64_t sf_hash_bytes(uint64_t h, const void *data, size_t bytes);

#endif
