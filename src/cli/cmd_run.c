/* cmd_run.c — `siloflow run`: case -> run directory -> the model's driver.
 *
 * Order of work: load CASE (file or built-in), apply --set overrides, validate, apply
 * the run-directory policy (never overwrite silently: --force or --resume), write the
 * effective case.ini, open log.txt, install SIGINT/SIGTERM handlers that ask the driver
 * to checkpoint and stop, then hand over to the continuum or discrete driver. The
 * driver writes summary.json last; its status becomes the exit status (docs/outputs.md). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <omp.h>
#include <signal.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "cli/cli.h"
#include "io/io_util.h"
#include "io/rundir.h"
#include "run/run_env.h"
#include "siloflow/case.h"
#include "siloflow/stag.h"

enum { MAX_OVERRIDES = 256 };

static const sf_cli_option options[] = {
    {"-o", "DIR", "run directory (default runs/<case>-<timestamp>/)"},
    {"--set", "SECTION.KEY=VALUE", "override one key of the case (repeatable)"},
    {"--force", NULL, "empty an existing run directory first"},
    {"--resume", NULL, "continue the run in DIR from its checkpoint.h5"},
    {"--threads", "N",
     "OpenMP threads (overrides numerics.threads; 0 = OMP_NUM_THREADS or all cores)"},
    {"--quiet", NULL, "no progress display, warnings and errors only"},
    {"--progress-file", "FILE",
     "keep FILE up to date with the run's progress (fraction done, elapsed)"},
    {NULL, NULL, NULL},
};

static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int sig) {
  (void)sig;
  stop_requested = 1;
}

/* SIGINT/SIGTERM ask the driver to checkpoint and stop: it polls the flag between steps and
 * between the stages of its set-up (a sweep's Ctrl-C reaches a run twice, from the terminal
 * and from the runner, so a second signal must not end it without its checkpoint). */
static void install_handlers(void) {
  struct sigaction sa;
  memset(&sa, 0, sizeof sa);
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, NULL);
  sigaction(SIGTERM, &sa, NULL);
}

/* The message once (rank 0's; every rank of an MPI run meets the same failure) and the exit
 * status on every rank. */
static int fail(const char *context, const sf_error *err) {
  if (sf_parallel_rank() == 0)
    fprintf(stderr, "siloflow run: %s%s%s\n", context ? context : "", context ? ": " : "",
            err->message[0] ? err->message : sf_status_message(err->status));
  return sf_status_exit_code(err->status);
}

/* On --resume the run's own case.ini is the case; a CASE given as well must agree with it,
 * except for a later numerics.t_end of a continuum run, which extends the run (*extended
 * set, c the extended case). */
static sf_status load_resumed_case(sf_case *c, const char *dir, const char *case_arg,
                                   const char *const *overrides, int n_overrides, bool *extended,
                                   double *t_end_before, sf_error *err) {
  *extended = false;
  *t_end_before = 0.0;
  char path[SF_PATH_MAX];
  sf_status s = sf_path_join(path, sizeof path, dir, "case.ini", err);
  if (s != SF_OK) return s;
  s = sf_case_load_file(c, path, err);
  if (s != SF_OK) return s;
  if (case_arg || n_overrides > 0) {
    sf_case given;
    s = sf_case_load(&given, case_arg ? case_arg : path, err);
    if (s != SF_OK) return s;
    for (int i = 0; i < n_overrides; i++) {
      s = sf_case_set(&given, overrides[i], err);
      if (s != SF_OK) return s;
    }
    sf_case same_end = given;
    same_end.numerics.t_end = c->numerics.t_end;
    const bool only_t_end = !sf_case_equal(&given, c) && sf_case_equal(&same_end, c);
    if (only_t_end && c->model.kind != SF_MODEL_CONTINUUM)
      return sf_error_set(err, SF_ERR_INPUT,
                          "numerics.t_end differs from %s: only a continuum run can be extended "
                          "by --resume; start a new discrete run",
                          path);
    if (only_t_end && !(given.numerics.t_end > c->numerics.t_end))
      return sf_error_set(err, SF_ERR_INPUT,
                          "numerics.t_end = %g s is before the run's t_end in %s (%g s); accepted: "
                          "numerics.t_end > %g s (--resume can lengthen a run, not shorten it)",
                          given.numerics.t_end, path, c->numerics.t_end, c->numerics.t_end);
    if (only_t_end) {
      *extended = true;
      *t_end_before = c->numerics.t_end;
      *c = given;
      return SF_OK;
    }
    if (!sf_case_equal(&given, c))
      return sf_error_set(err, SF_ERR_INPUT,
                          "the case given differs from %s; resume with the run's own case "
                          "(give no CASE and no --set, or only a later --set numerics.t_end=T to "
                          "extend a continuum run) or start a new run",
                          path);
  }
  return SF_OK;
}

/* early: before the run directory is made (a directory that does not exist yet may be the
 * run's own, made next) */
static sf_status check_progress_file(const char *path, const char *run_dir, bool early,
                                     sf_error *err) {
  if (sf_rundir_is_run_path(run_dir, path))
    return sf_error_set(err, SF_ERR_INPUT,
                        "--progress-file %s is one of the run's own files in %s: give a "
                        "path outside them",
                        path, run_dir);
  char parent[SF_PATH_MAX];
  struct stat st;
  if (early && (sf_io_dirname(path, parent, sizeof parent, err) != SF_OK || stat(parent, &st) != 0))
    return SF_OK;
  return sf_io_check_own_file(path, "fraction ", "--progress-file", err);
}

/* Rank 0's part of the set-up: the run directory's name, the progress file's checks, the
 * directory policy (never overwrite silently) and case.ini. */
static sf_status prepare_dir(const sf_case *c, const char *dir_arg, const char *case_arg,
                             const char *progress_file, bool force, bool resume, bool extended,
                             char *dir, int *lock_fd, sf_error *err) {
  sf_status s = SF_OK;
  if (dir_arg)
    snprintf(dir, SF_PATH_MAX, "%s", dir_arg);
  else if ((s = sf_rundir_default_name(
                c->info.name[0] ? c->info.name : (case_arg ? case_arg : "run"), dir, SF_PATH_MAX,
                err)) != SF_OK)
    return s;
  /* the progress file: none of the run's own files, and a new file or one a run wrote (never
   * a device, a FIFO, a link or another file) in a directory that exists; checked before
   * --force empties the directory, and again once it exists (it may be the new run's) */
  if (progress_file && (s = check_progress_file(progress_file, dir, true, err)) != SF_OK) return s;
  if (!resume) {
    s = sf_rundir_open(dir, force ? SF_RUNDIR_FORCE : SF_RUNDIR_NEW, lock_fd, err);
    if (s != SF_OK) return s;
  }
  if (progress_file && (s = check_progress_file(progress_file, dir, false, err)) != SF_OK) return s;
  if (!resume || extended) {
    /* an extended run's case.ini gets the new t_end, and its summary.json goes until the
     * longer run has finished (a run directory with summary.json is a finished run) */
    char path[SF_PATH_MAX];
    s = sf_path_join(path, sizeof path, dir, "case.ini", err);
    if (s == SF_OK) s = sf_case_write(c, path, err);
    if (s == SF_OK && extended) s = sf_path_join(path, sizeof path, dir, "summary.json", err);
    if (s == SF_OK && extended && remove(path) != 0 && errno != ENOENT)
      s = sf_error_set(err, SF_ERR_IO, "cannot remove %s: %s", path, strerror(errno));
    if (s != SF_OK) return s;
  }
  return SF_OK;
}

static int run_main(const sf_cli_command *self, int argc, char **argv) {
  const char *case_arg = NULL, *dir_arg = NULL, *threads_arg = NULL, *progress_file = NULL;
  const char *overrides[MAX_OVERRIDES];
  int n_overrides = 0;
  bool force = false, resume = false, quiet = false, bad = false;
  for (int i = 1; i < argc && !bad;) {
    const char *value = NULL;
    if (sf_cli_take(argc, argv, &i, "-o", &value, &bad))
      dir_arg = value;
    else if (sf_cli_take(argc, argv, &i, "--set", &value, &bad)) {
      if (value && n_overrides == MAX_OVERRIDES) {
        fprintf(stderr,
                "siloflow run: more than %d --set options: put the keys in a case file "
                "(see 'siloflow cases --show NAME')\n",
                MAX_OVERRIDES);
        return 2;
      }
      if (value) overrides[n_overrides++] = value;
    } else if (sf_cli_take(argc, argv, &i, "--force", NULL, &bad))
      force = true;
    else if (sf_cli_take(argc, argv, &i, "--resume", NULL, &bad))
      resume = true;
    else if (sf_cli_take(argc, argv, &i, "--quiet", NULL, &bad))
      quiet = true;
    else if (sf_cli_take(argc, argv, &i, "--threads", &value, &bad))
      threads_arg = value;
    else if (sf_cli_take(argc, argv, &i, "--progress-file", &value, &bad))
      progress_file = value;
    else if (argv[i][0] == '-' && argv[i][1] != '\0') {
      sf_cli_unknown_option(self, argv[i]);
      return 2;
    } else if (!case_arg)
      case_arg = argv[i++];
    else {
      fprintf(stderr, "siloflow run: more than one CASE given ('%s' and '%s')\n", case_arg,
              argv[i]);
      return 2;
    }
  }
  if (bad) return 2;
  if (force && resume) {
    fprintf(stderr, "siloflow run: --force and --resume exclude each other\n");
    return 2;
  }
  if (resume && !dir_arg) {
    fprintf(stderr, "siloflow run: --resume needs the run directory: -o DIR\n");
    return 2;
  }
  int threads = -1; /* -1: not given, numerics.threads decides */
  if (threads_arg) {
    char *end = NULL;
    long t = strtol(threads_arg, &end, 10);
    if (!end || end == threads_arg || *end != '\0' || t < 0 || t > 1024) {
      fprintf(stderr,
              "siloflow run: --threads takes a whole number from 0 (OMP_NUM_THREADS or all "
              "cores, as numerics.threads = 0) to 1024, not '%s'\n",
              threads_arg);
      return 2;
    }
    threads = (int)t;
  }

  sf_error err;
  sf_error_clear(&err);
  sf_case c;
  sf_status s;
  /* the run directory's lock, held until the process ends (rundir.h) */
  int lock_fd = -1;
  bool extended = false;
  double t_end_before = 0.0;
  if (resume) {
    /* rank 0 holds the run directory (and its lock); every rank reads its case */
    s = sf_parallel_rank() == 0 ? sf_rundir_open(dir_arg, SF_RUNDIR_RESUME, &lock_fd, &err) : SF_OK;
    s = sf_parallel_share_status(s, &err);
    if (s == SF_OK)
      s = load_resumed_case(&c, dir_arg, case_arg, overrides, n_overrides, &extended, &t_end_before,
                            &err);
    if (s != SF_OK) return fail(NULL, &err);
  } else {
    s = sf_case_load(&c, case_arg ? case_arg : "continuum-2d", &err);
    for (int i = 0; s == SF_OK && i < n_overrides; i++) s = sf_case_set(&c, overrides[i], &err);
    if (s != SF_OK) return fail(NULL, &err);
  }
  s = sf_case_validate(&c, NULL, &err);
  /* a case too large for the memory is refused before its run directory is made */
  if (s == SF_OK) s = sf_run_check_memory(&c, &err);
  /* Only the staggered continuum engine distributes its run; another model on N ranks would
   * run the same case N times into one directory. */
  const int ranks = sf_parallel_size();
  const bool root = sf_parallel_rank() == 0;
  if (s == SF_OK && ranks > 1 &&
      !(c.model.kind == SF_MODEL_CONTINUUM && c.numerics.engine == SF_ENGINE_STAGGERED))
    s = sf_error_set(&err, SF_ERR_INPUT,
                     "started on %d MPI ranks, but only the staggered continuum engine runs on "
                     "several (numerics.engine = staggered); the collocated continuum and the "
                     "discrete solvers run in one process (threads: --threads); run it without "
                     "mpirun",
                     ranks);
  if (s != SF_OK) return fail(NULL, &err);

  char dir[SF_PATH_MAX] = "";
  s = root ? prepare_dir(&c, dir_arg, case_arg, progress_file, force, resume, extended, dir,
                         &lock_fd, &err)
           : SF_OK;
  s = sf_parallel_share_status(s, &err);
  if (s != SF_OK) return fail(NULL, &err);
  sf_parallel_broadcast(dir, sizeof dir); /* rank 0's name (a default one has a timestamp) */

  /* --threads N overrides numerics.threads, 0 included (the key's meaning: OMP_NUM_THREADS,
   * else all cores), so the case's own count is dropped too. */
  if (threads < 0)
    threads = c.numerics.threads;
  else
    c.numerics.threads = threads;
  if (threads > 0) omp_set_num_threads(threads);

  /* log.txt and the terminal are rank 0's; the other ranks log nothing but errors */
  sf_logger log;
  sf_logger_init(&log, quiet || !root);
  char log_path[SF_PATH_MAX];
  int log_failed =
      root && (sf_path_join(log_path, sizeof log_path, dir, "log.txt", &err) != SF_OK ||
               sf_logger_open_file(&log, log_path) != 0);
  sf_parallel_broadcast(&log_failed, sizeof log_failed);
  if (log_failed) {
    if (root) fprintf(stderr, "siloflow run: cannot open the log %s/log.txt\n", dir);
    return 4;
  }
  const char *wait_policy = getenv("OMP_WAIT_POLICY");
  sf_log_info(&log, "%s case %s (%s) into %s with %d thread(s), OpenMP wait policy %s%s",
              resume ? "resuming" : "running", c.info.name, c.source.origin, dir,
              omp_get_max_threads(), wait_policy ? wait_policy : "(library default)",
              ranks > 1 ? ", on MPI ranks" : "");
  if (extended)
    sf_log_info(&log, "extending the run from numerics.t_end = %g s to %g s", t_end_before,
                c.numerics.t_end);

  install_handlers();
  sf_run_env env = {
      .dir = dir,
      .case_origin = c.source.origin,
      .resume = resume,
      .resumed_t_end = t_end_before,
      .quiet = quiet,
      .progress_file = progress_file,
      .log = &log,
      .stop_requested = &stop_requested,
  };
  s = c.model.kind == SF_MODEL_DISCRETE ? sf_run_discrete(&c, &env, &err)
                                        : sf_run_continuum(&c, &env, &err);
  int code = 0;
  if (!root) {
    code = sf_status_exit_code(s); /* rank 0 reports the run's end */
  } else if (s == SF_OK) {
    sf_log_info(&log, "done: results in %s", dir);
  } else {
    const char *message = err.message[0] ? err.message : sf_status_message(s);
    if (s == SF_ERR_INTERRUPTED) {
      sf_log_warn(&log, "%s", message);
      /* A run stopped before its first checkpoint (e.g. during the discrete deposition) has
       * nothing to resume: say so rather than promise a saved state. */
      char checkpoint[SF_PATH_MAX];
      struct stat st;
      if (sf_path_join(checkpoint, sizeof checkpoint, dir, "checkpoint.h5", NULL) == SF_OK &&
          stat(checkpoint, &st) == 0)
        sf_log_warn(&log, "the state is saved: continue with 'siloflow run --resume -o %s'", dir);
      else
        sf_log_warn(&log, "stopped before the first checkpoint: nothing to resume, run it again");
    } else {
      sf_log_error(&log, "%s", message);
    }
    code = sf_status_exit_code(s);
  }
  sf_logger_close(&log);
  sf_rundir_unlock(&lock_fd);
  return code;
}

enum { PETSC_OPTIONS_MAX = 4096 };

/* PETSc and MPI are started once for the process here, the layer that owns it (a singleton
 * MPI process without mpirun). PETSc's options (-ksp_*, -pc_*, -sf_poisson_*, ...; stag.h) are
 * taken out of argv, each with its value when the next argument does not start with '-', and
 * given to PETSc; the rest is the command's own. */
static int cmd_main(const sf_cli_command *self, int argc, char **argv) {
  char **own = malloc(sizeof *own * (size_t)(argc + 1));
  char petsc[PETSC_OPTIONS_MAX] = "";
  if (!own) {
    fprintf(stderr, "siloflow run: out of memory\n");
    return 4;
  }
  int n = 0;
  size_t used = 0;
  for (int i = 0; i < argc; i++) {
    if (i == 0 || !sf_parallel_is_option(argv[i])) {
      own[n++] = argv[i];
      continue;
    }
    const bool has_value = i + 1 < argc && argv[i + 1][0] != '-';
    const int w = snprintf(petsc + used, sizeof petsc - used, "%s%s%s%s", used ? " " : "", argv[i],
                           has_value ? " " : "", has_value ? argv[i + 1] : "");
    if (w < 0 || (size_t)w >= sizeof petsc - used) {
      fprintf(stderr, "siloflow run: the PETSc options exceed %d characters\n",
              PETSC_OPTIONS_MAX - 1);
      free(own);
      return 2;
    }
    used += (size_t)w;
    i += has_value;
  }
  own[n] = NULL;
  sf_error err = {0};
  if (sf_parallel_init(petsc, &err) != SF_OK) {
    free(own);
    return fail("PETSc", &err);
  }
  const int code = run_main(self, n, own);
  sf_parallel_finalize();
  free(own);
  return code;
}

const sf_cli_command sf_cmd_run = {
    "run",
    "[CASE] [-o DIR] [--set SECTION.KEY=VALUE ...] [--force|--resume] [--quiet] [--progress-file "
    "FILE]",
    "run a case (a case file or a built-in case; default continuum-2d)",
    "CASE is an INI case file or the name of a built-in case (see 'siloflow cases').\n"
    "The run directory receives case.ini, summary.json, flow.csv, outlet.csv,\n"
    "surface.csv, ParaView files, figures/, checkpoint.h5 and log.txt. An existing\n"
    "non-empty directory is never overwritten: give --force to replace a previous run\n"
    "or --resume to continue it from its checkpoint (SIGINT/SIGTERM save one). A\n"
    "finished run removes its checkpoint unless output.keep_checkpoint = true; with\n"
    "it kept, --resume --set numerics.t_end=T extends a continuum run to a later T.\n"
    "--progress-file FILE is rewritten every 10 s and at the end with 'fraction F',\n"
    "'value V total T', 'elapsed S' and 'start F0' lines (the sweep runner's ETA\n"
    "reads it; F0 is the fraction this attempt started from).\n"
    "Exit status: 0 done, 2 bad command line or case, 3 no result: a numerical\n"
    "failure (the last good state is kept) or no steady discharge by the end (the\n"
    "outputs are kept; summary.json status says why), 4 input/output error,\n"
    "130 interrupted (resumable).\n"
    "PETSc options (-ksp_*, -pc_*, -mg_*, -sf_poisson_*, -sf_viscous_*, -log_view),\n"
    "after CASE, each followed by its value, go to the linear solvers.",
    options,
    cmd_main,
};
