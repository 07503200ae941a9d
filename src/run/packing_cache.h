/* packing_cache.h — where a discrete run keeps its deposited packings.
 *
 * The deposition (sf_silo_deposit, silo_discrete.h) reads and writes
 * <cache_dir>/packing-<key>.h5 in the directory it is given; choosing that directory from
 * the environment, and creating it, is the run's business, not the solver's. */
#ifndef SF_RUN_PACKING_CACHE_H
#define SF_RUN_PACKING_CACHE_H

#include <stddef.h>

#include "siloflow/status.h"

/* The cache directory: $SILOFLOW_CACHE, else $XDG_CACHE_HOME/siloflow, else
 * $HOME/.cache/siloflow, created if missing; NUL-terminated path into buf.
 * Errors: SF_ERR_IO (no HOME, path too long, cannot create it). */
sf_status sf_packing_cache_dir(char *buf, size_t size, sf_error *err);

#endif
