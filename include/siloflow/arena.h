/* arena.h — a per-run bump allocator.
 *
 * All long-lived arrays of a run (fields, particle arrays, scratch) are carved out of
 * one arena at set-up, so the time loop allocates nothing and the whole run is freed
 * at once. Allocations are aligned to 64 bytes (cache lines, SIMD). The arena grows
 * by chaining blocks when it runs out; pointers already handed out stay valid. */
#ifndef SILOFLOW_ARENA_H
#define SILOFLOW_ARENA_H

#include <stddef.h>

typedef struct sf_arena sf_arena;

/* A new arena whose first block holds `initial_bytes`; NULL if out of memory. */
sf_arena *sf_arena_create(size_t initial_bytes);
/* Frees every block and sets *arena to NULL. */
void sf_arena_destroy(sf_arena **arena);
/* `bytes` of UNINITIALISED memory aligned to 64 bytes; NULL if out of memory. The caller
 * writes every element before reading it. Built with SF_ARENA_POISON (the default in Debug
 * builds) the memory is filled with the signalling-NaN pattern 0x7FF4000000000000 every
 * 8 bytes, so a double read before it is written traps under the Debug FPE traps; other
 * builds zero it, which no caller may rely on (use the _zeroed variants). */
void *sf_arena_alloc(sf_arena *arena, size_t bytes);
/* `bytes` of zeroed memory (as sf_arena_alloc, then set to zero): for callers whose initial
 * value is zero (structs with counters and NULL pointers, accumulators, ghost layers). */
void *sf_arena_alloc_zeroed(sf_arena *arena, size_t bytes);
/* Convenience: an array of n doubles, uninitialised (poisoned in debug) as sf_arena_alloc. */
double *sf_arena_doubles(sf_arena *arena, size_t n);
/* An array of n doubles, zeroed. */
double *sf_arena_doubles_zeroed(sf_arena *arena, size_t n);
/* Bytes handed out so far (for statistics). */
size_t sf_arena_used(const sf_arena *arena);

#endif
