/* packing_cache.c — the packing cache directory from the environment (packing_cache.h). */
#include "run/packing_cache.h"

#include <stdio.h>
#include <stdlib.h>

#include "io/rundir.h"

sf_status sf_packing_cache_dir(char *buf, size_t size, sf_error *err) {
  const char *env = getenv("SILOFLOW_CACHE");
  int n;
  if (env && *env)
    n = snprintf(buf, size, "%s", env);
  else if ((env = getenv("XDG_CACHE_HOME")) && *env)
    n = snprintf(buf, size, "%s/siloflow", env);
  else if ((env = getenv("HOME")) && *env)
    n = snprintf(buf, size, "%s/.cache/siloflow", env);
  else
    return sf_error_set(err, SF_ERR_IO, "no cache directory: set SILOFLOW_CACHE or HOME");
  if (n < 0 || (size_t)n >= size)
    return sf_error_set(err, SF_ERR_IO, "cache directory path too long");
  return sf_mkdir_p(buf, err);
}
