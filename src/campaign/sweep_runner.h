/* sweep_runner.h — runs the runs of a sweep as separate `siloflow run` processes, N at a time.
 *
 * Each run is `EXE run BASE -o DIR --set ... --quiet` with its stdout and stderr appended to
 * <output>/logs/<run>.log (after a header line per attempt); when it ends the runner writes
 * <output>/logs/<run>.exit
 * ("exit N" or "signal N", then "wall_seconds T"). Before launching, the state of the
 * run directory decides (docs/sweep.md):
 *   complete summary.json, status ok/clogged    skipped (counted as done)
 *   complete summary.json, another status       skipped and reported as failed, unless
 *                                               retry_failed (then rerun with --force)
 *   directory without a complete summary.json   rerun: --resume when checkpoint.h5 exists,
 *                                               else --force
 *   no directory                                run
 * A run succeeded when it exited 0 and left a complete summary.json with status ok (or
 * clogged); anything else is a failure, reported with its reason (exit status and the
 * last lines of its log). On SIGINT/SIGTERM (stop flag) no new run starts, the running
 * ones get SIGTERM (they checkpoint and exit) and are left incomplete, to be resumed by
 * the next `siloflow sweep`. */
#ifndef SF_CLI_SWEEP_RUNNER_H
#define SF_CLI_SWEEP_RUNNER_H

#include <signal.h>
#include <stdbool.h>
#include <stdio.h>

#include "campaign/sweep.h"

typedef struct sf_sweep_runner_options {
  int jobs;                    /* runs at a time, >= 1 */
  int threads;                 /* OMP_NUM_THREADS given to each run, >= 1 */
  const char *exe;             /* the siloflow executable */
  bool retry_failed;           /* rerun runs whose summary says they failed */
  bool quiet;                  /* only failures and the final line */
  FILE *out;                   /* progress and events (stderr) */
  FILE *log;                   /* also every event line (the sweep's log file), may be NULL */
  volatile sig_atomic_t *stop; /* set by the signal handler */
} sf_sweep_runner_options;

typedef struct sf_sweep_tally {
  size_t total;       /* runs in the sweep */
  size_t skipped;     /* finished before this invocation */
  size_t done;        /* finished now */
  size_t failed;      /* failed now, or skipped with a failed summary */
  size_t interrupted; /* stopped by a signal, left to resume */
  int worst_exit;     /* exit status the sweep should return (0: all succeeded) */
  double wall_seconds;
} sf_sweep_tally;

/* Executes every run that needs it. Returns SF_OK when it could run the sweep (failures
 * of single runs are in the tally), SF_ERR_IO when it cannot create the log folder or
 * start processes, SF_ERR_INTERRUPTED when stopped. */
sf_status sf_sweep_execute(const sf_sweep *s, const sf_sweep_runner_options *opt,
                           sf_sweep_tally *tally, sf_error *err);

#endif
