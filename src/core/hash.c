/* hash.c — FNV-1a over bytes (hash.h). */
#include "siloflow/hash.h"

uint64_t sf_hash_bytes(uint64_t h, const void *data, size_t bytes) {
  const unsigned char *c = data;
  for (size_t i = 0; i < bytes; i++) {
    h ^= c[i];
    h *= 1099511628211ULL;
  }
  return h;
}
