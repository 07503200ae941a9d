/* test_run_util.h — helpers of the tests that run a driver into a run directory
 * (test_discrete_run.c, test_sphere_run.c, test_sphere_run_cyl.c). */
#ifndef SF_TEST_RUN_UTIL_H
#define SF_TEST_RUN_UTIL_H

#include <stdbool.h>
#include <stdio.h>

#include "io/rundir.h"
#include "io/summary.h"
#include "run/run_env.h"

/* A run that reached its last step with all its outputs: SF_OK, or, for the short runs of
 * the tests, SF_ERR_NO_RESULT (too few samples for a steady window; docs/outputs.md). */
static inline bool trun_finished(sf_status s) {
  return s == SF_OK || s == SF_ERR_NO_RESULT;
}

/* Two files with the same bytes (both must exist). */
static inline bool trun_same_file(const char *a, const char *b) {
  FILE *fa = fopen(a, "rb"), *fb = fopen(b, "rb");
  bool same = fa && fb;
  while (same) {
    int ca = fgetc(fa), cb = fgetc(fb);
    if (ca != cb) same = false;
    if (ca == EOF || cb == EOF) break;
  }
  if (fa) fclose(fa);
  if (fb) fclose(fb);
  return same;
}

typedef sf_status (*trun_driver)(const sf_case *c, const sf_run_env *env, int64_t stop_at_step,
                                 sf_error *err);

/* Runs c with driver into dir (a new run empties it first; resume continues it), quiet, logging
 * warnings to stderr, never stopped by a signal; stop_at >= 0 stops it there as SIGTERM would. */
static inline sf_status trun_run(trun_driver driver, const sf_case *c, const char *dir, bool resume,
                                 int64_t stop_at, sf_error *err) {
  static volatile sig_atomic_t no_stop = 0;
  sf_logger log;
  sf_logger_init(&log, true);
  sf_run_env env = {.dir = dir,
                    .case_origin = "test",
                    .resume = resume,
                    .quiet = true,
                    .log = &log,
                    .stop_requested = &no_stop};
  if (!resume && sf_rundir_prepare(dir, SF_RUNDIR_FORCE, err) != SF_OK) return err->status;
  return driver(c, &env, stop_at, err);
}

/* dir/summary.json, or NULL when it cannot be read (cJSON_Delete it). */
static inline cJSON *trun_summary(const char *dir) {
  char path[512];
  snprintf(path, sizeof path, "%s/summary.json", dir);
  cJSON *j = NULL;
  return sf_json_read_file(path, &j, NULL) == SF_OK ? j : NULL;
}

#endif
