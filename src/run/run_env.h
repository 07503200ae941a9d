/* run_env.h — what `siloflow run` hands to a model's driver.
 *
 * cmd_run.c loads and validates the case, applies the run-directory policy, writes
 * case.ini, opens log.txt, installs the SIGINT/SIGTERM handlers and then calls the
 * driver of the case's model. A driver composes solver -> diagnostics -> writers: it
 * steps its solver, feeds the diagnostics, writes flow.csv, outlet.csv, surface.csv,
 * the ParaView files, figures/, checkpoint.h5 and finally summary.json (written last,
 * so a run directory with a complete summary.json is a finished run).
 *
 * Drivers must: poll *stop_requested between steps and, when set, write a checkpoint
 * and return SF_ERR_INTERRUPTED; on a numerical failure keep the last good state in
 * checkpoint.h5 and return SF_ERR_NUMERIC with a message saying where and when;
 * resume bit-identically from checkpoint.h5 when env->resume is true. */
#ifndef SF_CLI_RUN_ENV_H
#define SF_CLI_RUN_ENV_H

#include <signal.h>
#include <stdbool.h>
#include <stddef.h>

#include "siloflow/case.h"
#include "siloflow/log.h"
#include "siloflow/status.h"

typedef struct sf_run_env {
  const char *dir;           /* the run directory (exists; policy applied) */
  const char *case_origin;   /* file path or "builtin:NAME" */
  bool resume;               /* continue from dir/checkpoint.h5 */
  double resumed_t_end;      /* extending a run (resume, a later numerics.t_end): the t_end its
                              * case.ini had, s; 0 otherwise */
  bool quiet;                /* no progress bar */
  const char *progress_file; /* NULL, or the progress status file (progress.h) */
  sf_logger *log;            /* the run's logger (stderr + dir/log.txt) */
  volatile sig_atomic_t *stop_requested; /* set by SIGINT/SIGTERM */
} sf_run_env;

/* The memory the run of case c will need, in bytes, estimated from its grid size or disk
 * count before anything is allocated (run_memory.c); what names the size ("a 16 x 32
 * grid", "10000 disks"). On a case the continuum cannot take, *status says why. */
double sf_run_memory_estimate(const sf_case *c, char *what, size_t n, sf_error *err,
                              sf_status *status);
/* SF_ERR_INPUT, with the estimate and the limit, when that estimate exceeds
 * numerics.max_memory or, where that is 0, the machine's physical memory. */
sf_status sf_run_check_memory(const sf_case *c, sf_error *err);

/* After summary.json: removes dir/checkpoint.h5 of the finished run unless the case sets
 * output.keep_checkpoint (run_summary.c); a failure to remove it is SF_ERR_IO. */
sf_status sf_run_drop_checkpoint(const sf_case *c, const char *dir, sf_error *err);

/* The model drivers (src/cli/run_continuum.c, src/cli/run_discrete.c). */
sf_status sf_run_continuum(const sf_case *c, const sf_run_env *env, sf_error *err);
sf_status sf_run_discrete(const sf_case *c, const sf_run_env *env, sf_error *err);

#endif

/* ---- Shared by both drivers (run_summary.c) ----------------------------------------- */
#include <cjson/cJSON.h>
#include <stdint.h>

/* The summary.json keys every run carries (docs/outputs.md), from the case: model,
 * dimension, L, W (null in pure 2D), D, d, y0, g, rho_p, phi_b (the value the case
 * gives; a driver that measures phi_b overwrites it). */
sf_status sf_summary_add_case(cJSON *summary, const sf_case *c);

/* The flow-rate keys: mass_flow_rate and its stderr (kg/s; per metre of thickness in
 * pure 2D), steady_window, and the dimensionless Q_hb = Q2D / (rho_p phi_b sqrt(g) D^1.5)
 * and Q_A = Q / (rho_p phi_b sqrt(g W^5)) (null in pure 2D), where Q is the mass flow
 * rate through the whole thickness W in pseudo-3D (Q = W Q2D). When found is false the
 * numbers are null and status carries the reason. phi_b is the packing fraction used. */
sf_status sf_summary_add_flow(cJSON *summary, const sf_case *c, double phi_b, bool found,
                              double mass_flow_rate, double mass_flow_rate_stderr, double t_start,
                              double t_end);

/* state_hash: the hash of the final solver state (hash.h) as "fnv1a:" and 16 hex digits (a
 * text cell, never taken for a number in results.csv); equal for bit-identical runs (the
 * answer files of tests/answers/ compare it per build type). */
sf_status sf_summary_add_state_hash(cJSON *summary, uint64_t hash);
