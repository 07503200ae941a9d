/* arena.c — a chained bump allocator with 64-byte alignment (see arena.h). */
#include "siloflow/arena.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

enum { SF_ARENA_ALIGN = 64 };

typedef struct arena_block {
  struct arena_block *next;
  size_t capacity;
  size_t used;
  unsigned char *data; /* aligned start */
  void *raw;
} arena_block;

struct sf_arena {
  arena_block *head; /* current block; older ones chained behind */
  size_t total_used;
};

static arena_block *block_create(size_t capacity) {
  arena_block *b = calloc(1, sizeof *b);
  if (!b) return NULL;
  b->raw = aligned_alloc(SF_ARENA_ALIGN,
                         (capacity + SF_ARENA_ALIGN - 1) / SF_ARENA_ALIGN * SF_ARENA_ALIGN);
  if (!b->raw) {
    free(b);
    return NULL;
  }
  b->data = b->raw;
  b->capacity = capacity;
  return b;
}

sf_arena *sf_arena_create(size_t initial_bytes) {
  sf_arena *a = calloc(1, sizeof *a);
  if (!a) return NULL;
  a->head = block_create(initial_bytes < 4096 ? 4096 : initial_bytes);
  if (!a->head) {
    free(a);
    return NULL;
  }
  return a;
}

void sf_arena_destroy(sf_arena **arena) {
  if (!arena || !*arena) return;
  arena_block *b = (*arena)->head;
  while (b) {
    arena_block *next = b->next;
    free(b->raw);
    free(b);
    b = next;
  }
  free(*arena);
  *arena = NULL;
}

void *sf_arena_alloc(sf_arena *arena, size_t bytes) {
  size_t rounded = (bytes + SF_ARENA_ALIGN - 1) / SF_ARENA_ALIGN * SF_ARENA_ALIGN;
  if (rounded == 0) rounded = SF_ARENA_ALIGN;
  arena_block *b = arena->head;
  if (b->used + rounded > b->capacity) {
    size_t capacity = b->capacity * 2 > rounded ? b->capacity * 2 : rounded;
    arena_block *nb = block_create(capacity);
    if (!nb) return NULL;
    nb->next = b;
    arena->head = nb;
    b = nb;
  }
  void *p = b->data + b->used;
  b->used += rounded;
  arena->total_used += rounded;
#ifdef SF_ARENA_POISON
  /* Debug: every 8 bytes a signalling NaN, so that a double read before it is written traps
   * (SF_TRAP_FPE) or at least propagates a NaN, and an integer or pointer is absurd. */
  const uint64_t snan = UINT64_C(0x7FF4000000000000);
  for (size_t k = 0; k < rounded; k += sizeof snan)
    memcpy((unsigned char *)p + k, &snan, sizeof snan);
#else
  /* Otherwise zero, as before: not part of the contract (arena.h), but a read-before-write
   * that the poisoned Debug tests have not caught still gives reproducible results. */
  memset(p, 0, rounded);
#endif
  return p;
}

void *sf_arena_alloc_zeroed(sf_arena *arena, size_t bytes) {
  void *p = sf_arena_alloc(arena, bytes);
  if (p) memset(p, 0, bytes);
  return p;
}

double *sf_arena_doubles(sf_arena *arena, size_t n) {
  return sf_arena_alloc(arena, n * sizeof(double));
}

double *sf_arena_doubles_zeroed(sf_arena *arena, size_t n) {
  return sf_arena_alloc_zeroed(arena, n * sizeof(double));
}

size_t sf_arena_used(const sf_arena *arena) {
  return arena->total_used;
}
