/* run_spheres.h — the driver of the 3D discrete model: rigid spheres in the thin rectangular
 * silo (sphere_silo.h; docs/discrete-3d.md, "The run").
 *
 * sf_run_discrete (run_env.h) hands a case with model.dimension = 3 to
 * sf_run_spheres_until(c, env, -1, err). With stop_at_step >= 0 the run behaves as if SIGTERM
 * arrived just before the step of that index (counted from the opening of the window): it
 * writes checkpoint.h5 and returns SF_ERR_INTERRUPTED, so a test can check that --resume
 * continues bit for bit.
 *
 * The case is taken as validated (sf_case_validate) except for one thing a test needs: a
 * window smaller than the spheres (orifice.D < material.d, which validation refuses) runs,
 * and clogs. */
#ifndef SF_RUN_RUN_SPHERES_H
#define SF_RUN_RUN_SPHERES_H

#include <stdint.h>

#include "run/run_env.h"

sf_status sf_run_spheres_until(const sf_case *c, const sf_run_env *env, int64_t stop_at_step,
                               sf_error *err);

#endif
