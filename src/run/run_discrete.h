/* run_discrete.h — the discrete driver's entry with a deterministic stop (for tests).
 *
 * sf_run_discrete (run_env.h) is sf_run_discrete_until(c, env, -1, err). With
 * stop_at_step >= 0 the run behaves as if SIGTERM arrived just before the step of that
 * index (counted from the opening of the outlet): it writes checkpoint.h5 and returns
 * SF_ERR_INTERRUPTED, so a test can check that --resume continues bit for bit. */
#ifndef SF_CLI_RUN_DISCRETE_H
#define SF_CLI_RUN_DISCRETE_H

#include <stdint.h>

#include "run/run_env.h"

sf_status sf_run_discrete_until(const sf_case *c, const sf_run_env *env, int64_t stop_at_step,
                                sf_error *err);

#endif
