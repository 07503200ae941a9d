/* rundir.h — the run directory: its default name and the overwrite policy (docs/outputs.md).
 *
 * A run writes everything under one directory (case.ini, summary.json, flow.csv,
 * fields/, particles/, figures/, checkpoint.h5, log.txt). An existing non-empty
 * directory is never overwritten silently:
 *
 *   SF_RUNDIR_NEW     create it (parents too); an existing empty directory is accepted,
 *                     an existing non-empty one is refused with SF_ERR_EXISTS (the
 *                     message says to use --force or --resume).
 *   SF_RUNDIR_FORCE   create it, or remove the files of the earlier run — but only if it
 *                     is a siloflow run directory (it holds the marker SF_RUNDIR_MARKER
 *                     that every run leaves, or is empty); any other folder is refused with
 *                     SF_ERR_EXISTS, never wiped. Only the names a run writes are removed
 *                     (case.ini, summary.json, the CSV and .pvd files, checkpoint.h5,
 *                     log.txt, fields/, particles/, figures/); other files stay. Symbolic
 *                     links inside are removed, never followed.
 *   SF_RUNDIR_RESUME  it must exist and contain checkpoint.h5; otherwise SF_ERR_INPUT
 *                     ("nothing to resume"). Nothing is removed.
 *
 * A run holds an flock(2) on SF_RUNDIR_MARKER for its life (sf_rundir_open): a second run
 * into the same directory, in any mode, is refused with SF_ERR_IO (exit status 4) and
 * changes nothing. The marker stays when the run ends.
 *
 * File-system failures are SF_ERR_IO (exit status 4) with the path and strerror. */
#ifndef SILOFLOW_RUNDIR_H
#define SILOFLOW_RUNDIR_H

#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>

#include "siloflow/status.h"

/* Size of the path buffers used by siloflow (bytes, NUL included). */
#define SF_PATH_MAX 4096

typedef enum { SF_RUNDIR_NEW, SF_RUNDIR_FORCE, SF_RUNDIR_RESUME } sf_rundir_mode;

/* Writes "runs/<case>-<YYYYmmdd-HHMMSS>" (current time, UTC, like log.txt) into buffer
 * (size bytes). case_name may be a built-in name or a case file path: its directory
 * part and a ".ini" suffix are dropped, and characters other than letters, digits,
 * '.', '_' and '-' become '_'. SF_ERR_INPUT if case_name is empty or buffer too small. */
sf_status sf_rundir_default_name(const char *case_name, char *buffer, size_t size, sf_error *err);
/* The same for a given time (seconds since 1970-01-01T00:00:00Z), for tests and sweeps. */
sf_status sf_rundir_name_at(const char *case_name, int64_t unix_seconds, char *buffer, size_t size,
                            sf_error *err);

/* The marker file a run leaves in its directory and locks while it runs. */
#define SF_RUNDIR_MARKER ".siloflow-run"

/* Applies the policy above to path and locks it for the caller's run: on success path is an
 * existing directory and *lock_fd holds the lock (release with sf_rundir_unlock, or let the
 * process end); on failure *lock_fd is -1. */
sf_status sf_rundir_open(const char *path, sf_rundir_mode mode, int *lock_fd, sf_error *err);
void sf_rundir_unlock(int *lock_fd);
/* sf_rundir_open with the lock released at once (tests, and callers that run nothing). */
sf_status sf_rundir_prepare(const char *path, sf_rundir_mode mode, sf_error *err);

/* Creates run_dir/name (e.g. "fields", "particles", "figures") if missing and, when out
 * is not NULL, writes its path into out (size bytes). */
sf_status sf_rundir_subdir(const char *run_dir, const char *name, char *out, size_t size,
                           sf_error *err);

/* Creates directory path and its missing parents (like `mkdir -p`); SF_ERR_IO with the
 * path and strerror on failure. */
sf_status sf_mkdir_p(const char *path, sf_error *err);

/* Whether path names a file the run in run_dir writes (a name of the list above at the top
 * of run_dir, the marker, or anything inside its fields/, particles/, figures/). */
bool sf_rundir_is_run_path(const char *run_dir, const char *path);

/* Writes "dir/name" into out (size bytes); SF_ERR_IO if it does not fit. */
sf_status sf_path_join(char *out, size_t size, const char *dir, const char *name, sf_error *err);

#endif
