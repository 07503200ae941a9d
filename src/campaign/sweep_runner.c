/* sweep_runner.c — a small process pool for the runs of a sweep (see sweep_runner.h).
 *
 * Processes are started with posix_spawn (stdout and stderr to the run's log, stdin from
 * /dev/null, OMP_NUM_THREADS set in a copy of the environment) and polled with
 * waitpid(WNOHANG) every 0.2 s, so that the progress display can be redrawn between
 * events. ETA = (queued runs x mean duration of the runs finished so far + the
 * remaining mean duration of each running run) / the number of slots in use. */
#define _POSIX_C_SOURCE 200809L
#include "campaign/sweep_runner.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include "core/progress.h"
#include "io/rundir.h"

extern char **environ;

typedef struct slot {
  bool busy;
  pid_t pid;
  size_t run;
  double t_start;
  double fraction; /* from its progress file at the last status line; < 0: none yet */
} slot;

typedef struct runner {
  const sf_sweep *s;
  const sf_sweep_runner_options *opt;
  sf_sweep_tally *tally;
  bool terminal;
  bool line_open; /* a status line is drawn on the terminal */
  double t_start, t_last_line;
  size_t queued;
  size_t running;
  char **env;
  /* The ETA: each run's estimated cost (sf_sweep_estimate, relative weights) and the done
   * fraction it had when this sweep started (a resumed run); the work finished in this sweep
   * and the work of the runs still queued, both in weight units. A resumed run without a
   * progress file (one left by an older siloflow, or deleted) has f0 pending: once the run
   * writes its file, the fraction it resumed from (its `start` line; else the first fraction
   * read) becomes its f0, so that its earlier work is not counted as done now. */
  double *weight, *f0;
  bool *f0_pending;
  double work_done, work_queued;
} runner;

static void format_duration(char *buf, size_t n, double seconds) {
  if (seconds < 0 || seconds > 1e7) {
    snprintf(buf, n, "--:--");
    return;
  }
  int s = (int)(seconds + 0.5); /* below 1e7 s */
  if (s >= 3600)
    snprintf(buf, n, "%dh%02dm", s / 3600, (s / 60) % 60);
  else
    snprintf(buf, n, "%02d:%02d", s / 60, s % 60);
}

static void clear_status(runner *r) {
  if (r->line_open) {
    fputs("\r\033[K", r->opt->out);
    r->line_open = false;
  }
}

/* One event line, on the terminal above the status line, and in the sweep log. */
static void event(runner *r, bool important, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void event(runner *r, bool important, const char *fmt, ...) {
  char line[2048];
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(line, sizeof line, fmt, ap);
  va_end(ap);
  if (important || !r->opt->quiet) {
    clear_status(r);
    fprintf(r->opt->out, "%s\n", line);
    fflush(r->opt->out);
  }
  if (r->opt->log) {
    char stamp[32];
    time_t now = time(NULL);
    struct tm tm;
    gmtime_r(&now, &tm);
    strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", &tm);
    fprintf(r->opt->log, "%s %s\n", stamp, line);
    fflush(r->opt->log);
  }
}

/* Where a run keeps its progress file (progress.h): beside its log, RUN.progress. */
static void progress_path(const sf_sweep *s, size_t i, char *out, size_t n) {
  char log_path[1400];
  sf_sweep_log_paths(s, i, log_path, NULL, sizeof log_path);
  size_t len = strlen(log_path);
  if (len > 4) log_path[len - 4] = '\0'; /* drop ".log" */
  snprintf(out, n, "%s.progress", log_path);
}

/* The done fraction in a run's progress file, or `otherwise` when it has none; *start (when
 * not NULL) gets the fraction its present attempt started from, or -1 when the file does not
 * say (progress.h). */
static double read_progress(const sf_sweep *s, size_t i, double otherwise, double *start) {
  char path[1500];
  progress_path(s, i, path, sizeof path);
  if (start) *start = -1;
  FILE *f = fopen(path, "r");
  if (!f) return otherwise;
  double v, v0;
  bool ok = fscanf(f, "fraction %lf", &v) == 1 && v >= 0 && v <= 1;
  char line[256];
  while (ok && start && fgets(line, sizeof line, f))
    if (sscanf(line, "start %lf", &v0) == 1 && v0 >= 0 && v0 <= v) *start = v0;
  fclose(f);
  return ok ? v : otherwise;
}

static double read_fraction(const sf_sweep *s, size_t i, double otherwise) {
  return read_progress(s, i, otherwise, NULL);
}

/* Seconds left: the work left (queued runs and the rest of the running ones, each weighted by
 * its estimated cost) at the throughput of this sweep so far, and at least the longest time
 * a running run needs at its own pace. -1 while nothing has progressed. */
static double eta(const runner *r, const slot *slots, int nslots, double now) {
  double done = r->work_done, left = r->work_queued, longest = 0;
  for (int k = 0; k < nslots; k++) {
    if (!slots[k].busy) continue;
    size_t i = slots[k].run;
    double f = slots[k].fraction >= 0 ? slots[k].fraction : r->f0[i];
    done += r->weight[i] * (f - r->f0[i]);
    left += r->weight[i] * (1.0 - f);
    if (f > r->f0[i])
      longest = fmax(longest, (now - slots[k].t_start) * (1.0 - f) / (f - r->f0[i]));
  }
  if (done <= 0) return -1;
  return fmax(left * (now - r->t_start) / done, longest);
}

/* "; running NAME 42%, NAME 7%" for the plain status lines. */
static void running_list(const runner *r, const slot *slots, int nslots, char *out, size_t n) {
  size_t len = 0;
  out[0] = '\0';
  for (int k = 0; k < nslots && len + 1 < n; k++) {
    if (!slots[k].busy) continue;
    size_t i = slots[k].run;
    double f = slots[k].fraction;
    int m =
        f >= 0 ? snprintf(out + len, n - len, "%s %s %.0f%%", len ? "," : "; running",
                          r->s->runs[i].name, 100 * f)
               : snprintf(out + len, n - len, "%s %s", len ? "," : "; running", r->s->runs[i].name);
    if (m < 0 || (size_t)m >= n - len) break;
    len += (size_t)m;
  }
}

static void status_line(runner *r, slot *slots, int nslots, bool force) {
  if (r->opt->quiet) return;
  double now = sf_wall_time();
  double interval = r->terminal ? 0.5 : 30.0;
  if (!force && now - r->t_last_line < interval) return;
  r->t_last_line = now;
  for (int k = 0; k < nslots; k++) /* each progress file read once per line */
    if (slots[k].busy) {
      size_t i = slots[k].run;
      double start;
      slots[k].fraction = read_progress(r->s, i, -1, &start);
      if (r->f0_pending[i] && slots[k].fraction >= 0) {
        r->f0[i] = start >= 0 ? start : slots[k].fraction;
        r->f0_pending[i] = false;
      }
    }
  const sf_sweep_tally *t = r->tally;
  char el[48], et[48];
  format_duration(el, sizeof el, now - r->t_start);
  format_duration(et, sizeof et, eta(r, slots, nslots, now));
  size_t finished = t->skipped + t->done + t->failed;
  if (r->terminal) {
    fprintf(r->opt->out,
            "\r%s: %zu/%zu done, %zu running, %zu failed, %zu queued  elapsed %s  ETA %s\033[K",
            r->s->name, t->skipped + t->done, t->total, r->running, t->failed, r->queued, el, et);
    r->line_open = true;
  } else {
    char running[600];
    running_list(r, slots, nslots, running, sizeof running);
    fprintf(r->opt->out,
            "%s: %zu/%zu finished (%zu failed), %zu running, %zu queued, elapsed %s, ETA %s%s\n",
            r->s->name, finished, t->total, t->failed, r->running, r->queued, el, et, running);
  }
  fflush(r->opt->out);
}

/* A copy of the environment with OMP_NUM_THREADS replaced. */
static char **make_env(int threads) {
  size_t n = 0;
  while (environ && environ[n]) n++;
  char **env = calloc(n + 2, sizeof *env);
  if (!env) return NULL;
  size_t k = 0;
  for (size_t i = 0; i < n; i++)
    if (strncmp(environ[i], "OMP_NUM_THREADS=", 16) != 0) env[k++] = environ[i];
  char *omp = malloc(40);
  if (!omp) {
    free(env);
    return NULL;
  }
  snprintf(omp, 40, "OMP_NUM_THREADS=%d", threads);
  env[k++] = omp;
  env[k] = NULL;
  return env;
}

static void free_env(char **env) {
  if (!env) return;
  size_t k = 0;
  while (env[k]) k++;
  if (k) free(env[k - 1]); /* the OMP_NUM_THREADS entry, the only one we allocated */
  free(env);
}

static sf_status start_run(runner *r, slot *sl, size_t i, const char *extra, sf_error *err) {
  const sf_sweep *s = r->s;
  const sf_sweep_run *run = &s->runs[i];
  char log_path[1400], exit_path[1400];
  sf_sweep_log_paths(s, i, log_path, exit_path, sizeof log_path);
  unlink(exit_path);
  char progress[1500];
  progress_path(s, i, progress, sizeof progress);
  if (!extra || strcmp(extra, "--resume") != 0)
    unlink(progress); /* a fresh start: no stale fraction */
  size_t argc = 0, cap = 10 + 2 * run->nsets;
  char **argv = calloc(cap, sizeof *argv);
  if (!argv) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  argv[argc++] = (char *)r->opt->exe;
  argv[argc++] = "run";
  argv[argc++] = (char *)run->base;
  argv[argc++] = "-o";
  argv[argc++] = (char *)run->dir;
  for (size_t k = 0; k < run->nsets; k++) {
    argv[argc++] = "--set";
    argv[argc++] = run->sets[k];
  }
  argv[argc++] = "--quiet";
  argv[argc++] = "--progress-file";
  argv[argc++] = progress;
  if (extra) argv[argc++] = (char *)extra;
  argv[argc] = NULL;
  /* The log keeps every attempt (a resumed run appends), each after a header line. */
  FILE *lf = fopen(log_path, "a");
  if (lf) {
    char stamp[32];
    time_t now = time(NULL);
    struct tm tm;
    gmtime_r(&now, &tm);
    strftime(stamp, sizeof stamp, "%Y-%m-%dT%H:%M:%SZ", &tm);
    fprintf(lf, "=== %s siloflow sweep: %s run %s -o %s (%zu overrides)%s%s\n", stamp, r->opt->exe,
            run->base, run->dir, run->nsets, extra ? " " : "", extra ? extra : "");
    fclose(lf);
  }
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log_path, O_WRONLY | O_CREAT | O_APPEND,
                                   0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  pid_t pid;
  int rc = posix_spawn(&pid, r->opt->exe, &fa, NULL, argv, r->env);
  posix_spawn_file_actions_destroy(&fa);
  free(argv);
  if (rc != 0)
    return sf_error_set(err, SF_ERR_IO, "cannot start %s: %s", r->opt->exe, strerror(rc));
  sl->busy = true;
  sl->pid = pid;
  sl->run = i;
  sl->t_start = sf_wall_time();
  sl->fraction = -1;
  r->running++;
  r->work_queued -= r->weight[i] * (1.0 - r->f0[i]);
  event(r, false, "started  %s%s%s", run->name, extra ? " " : "", extra ? extra : "");
  return SF_OK;
}

static void finish_run(runner *r, slot *sl, int wstatus, bool stopping) {
  const sf_sweep *s = r->s;
  size_t i = sl->run;
  double wall = sf_wall_time() - sl->t_start;
  sl->busy = false;
  r->running--;
  char log_path[1400], exit_path[1400], what[64];
  sf_sweep_log_paths(s, i, log_path, exit_path, sizeof log_path);
  int code = WIFEXITED(wstatus) ? WEXITSTATUS(wstatus)
                                : 128 + (WIFSIGNALED(wstatus) ? WTERMSIG(wstatus) : 0);
  if (WIFEXITED(wstatus))
    snprintf(what, sizeof what, "exit %d", code);
  else
    snprintf(what, sizeof what, "signal %d", WIFSIGNALED(wstatus) ? WTERMSIG(wstatus) : 0);
  char reason[1024];
  sf_run_state state = sf_sweep_run_state(s->runs[i].dir, reason, sizeof reason);
  r->work_done +=
      r->weight[i] * ((state == SF_RUN_DONE ? 1.0 : read_fraction(s, i, r->f0[i])) - r->f0[i]);
  if (stopping && state != SF_RUN_DONE && state != SF_RUN_FAILED) {
    /* Interrupted on purpose: leave it incomplete (no .exit), to be resumed. */
    r->tally->interrupted++;
    event(r, true, "stopped  %s (%s after %.1f s; it resumes on the next sweep)", s->runs[i].name,
          what, wall);
    return;
  }
  FILE *f = fopen(exit_path, "w");
  if (f) {
    fprintf(f, "%s\nwall_seconds %.3f\n", what, wall);
    fclose(f);
  }
  if (code == 0 && state == SF_RUN_DONE) {
    r->tally->done++;
    event(r, false, "done     %s (%.1f s)", s->runs[i].name, wall);
    return;
  }
  char full[1400];
  if (code == 0 && state == SF_RUN_FAILED)
    sf_sweep_failure_reason(s, i, reason, full, sizeof full);
  else if (code == 0)
    sf_sweep_failure_reason(s, i, "exit 0 but no complete summary.json", full, sizeof full);
  else
    sf_sweep_failure_reason(s, i, what, full, sizeof full);
  r->tally->failed++;
  int as_exit = code == 2 || code == 4 ? code : 3;
  if (r->tally->worst_exit == 0 || as_exit == 2 || (as_exit == 4 && r->tally->worst_exit == 3))
    r->tally->worst_exit = as_exit;
  event(r, true, "FAILED   %s after %.1f s: %s (log: %s)", s->runs[i].name, wall, full, log_path);
}

sf_status sf_sweep_execute(const sf_sweep *s, const sf_sweep_runner_options *opt,
                           sf_sweep_tally *tally, sf_error *err) {
  memset(tally, 0, sizeof *tally);
  tally->total = s->nruns;
  runner r = {0};
  r.s = s;
  r.opt = opt;
  r.tally = tally;
  r.terminal = isatty(fileno(opt->out)) != 0;
  r.t_start = sf_wall_time();
  r.t_last_line = r.t_start;
  /* The logs directories (one per sweep, or per part of a combined sweep). */
  for (size_t i = 0; i < s->nruns; i++) {
    char log_dir[1400];
    sf_sweep_log_paths(s, i, log_dir, NULL, sizeof log_dir);
    char *slash = strrchr(log_dir, '/');
    if (slash) *slash = '\0';
    sf_status st = sf_mkdir_p(log_dir, err); /* cheap when it exists */
    if (st != SF_OK) return st;
  }
  /* Decide what each run needs. */
  const char **extra = calloc(s->nruns ? s->nruns : 1, sizeof *extra);
  bool *todo = calloc(s->nruns ? s->nruns : 1, sizeof *todo);
  if (!extra || !todo) {
    free(extra);
    free(todo);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  for (size_t i = 0; i < s->nruns; i++) {
    char reason[1024];
    sf_run_state st = sf_sweep_run_state(s->runs[i].dir, reason, sizeof reason);
    char ck[1200];
    struct stat sb;
    snprintf(ck, sizeof ck, "%s/checkpoint.h5", s->runs[i].dir);
    switch (st) {
      case SF_RUN_DONE:
        tally->skipped++;
        break;
      case SF_RUN_FAILED:
        if (opt->retry_failed) {
          todo[i] = true;
          extra[i] = "--force";
        } else {
          char full[1400];
          sf_sweep_failure_reason(s, i, reason, full, sizeof full);
          tally->failed++;
          if (tally->worst_exit == 0) tally->worst_exit = 3;
          event(&r, true, "FAILED   %s (earlier; --retry-failed reruns it): %s", s->runs[i].name,
                full);
        }
        break;
      case SF_RUN_INCOMPLETE:
        todo[i] = true;
        extra[i] = stat(ck, &sb) == 0 ? "--resume" : "--force";
        break;
      case SF_RUN_PENDING:
        todo[i] = true;
        break;
    }
    if (todo[i]) r.queued++;
  }
  /* Weights for the ETA: the cost model's seconds, relative; a run whose case does not load
   * (it will fail at once) weighs the mean of the others. */
  r.weight = calloc(s->nruns ? s->nruns : 1, sizeof *r.weight);
  r.f0 = calloc(s->nruns ? s->nruns : 1, sizeof *r.f0);
  r.f0_pending = calloc(s->nruns ? s->nruns : 1, sizeof *r.f0_pending);
  if (!r.weight || !r.f0 || !r.f0_pending) {
    free(extra);
    free(todo);
    free(r.weight);
    free(r.f0);
    free(r.f0_pending);
    return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  }
  double wsum = 0;
  size_t wn = 0;
  for (size_t i = 0; i < s->nruns; i++) {
    if (!todo[i]) continue;
    sf_case c;
    sf_error ignored;
    r.weight[i] = sf_sweep_run_case(s, i, &c, &ignored) == SF_OK
                      ? fmax(sf_sweep_estimate(&c).seconds, 1e-6)
                      : NAN;
    if (isfinite(r.weight[i])) wsum += r.weight[i], wn++;
    bool resumed = strcmp(extra[i] ? extra[i] : "", "--resume") == 0;
    double f0 = resumed ? read_fraction(s, i, -1) : 0.0;
    r.f0_pending[i] = f0 < 0; /* no progress file: counted as all left while queued */
    r.f0[i] = r.f0_pending[i] ? 0.0 : f0;
  }
  for (size_t i = 0; i < s->nruns; i++) {
    if (!todo[i]) continue;
    if (!isfinite(r.weight[i])) r.weight[i] = wn ? wsum / (double)wn : 1.0;
    r.work_queued += r.weight[i] * (1.0 - r.f0[i]);
  }
  if (tally->skipped)
    event(&r, false, "%s: %zu of %zu runs finished earlier (skipped)", s->name, tally->skipped,
          s->nruns);
  r.env = make_env(opt->threads);
  int nslots = opt->jobs > 0 ? opt->jobs : 1;
  slot *slots = calloc((size_t)nslots, sizeof *slots);
  sf_status status = (r.env && slots) ? SF_OK : sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  size_t next = 0;
  bool stopping = false, any = true;
  while (status == SF_OK) {
    if (!stopping && opt->stop && *opt->stop) {
      stopping = true;
      event(&r, true, "%s: stopping: no new runs; the running ones checkpoint and stop", s->name);
      for (int k = 0; k < nslots; k++)
        if (slots[k].busy) kill(slots[k].pid, SIGTERM);
    }
    /* Fill free slots. */
    for (int k = 0; k < nslots && !stopping && status == SF_OK; k++) {
      if (slots[k].busy) continue;
      while (next < s->nruns && !todo[next]) next++;
      if (next >= s->nruns) break;
      r.queued--;
      status = start_run(&r, &slots[k], next, extra[next], err);
      next++;
    }
    if (r.running == 0) break;
    status_line(&r, slots, nslots, any);
    /* Reap. */
    any = false;
    for (int k = 0; k < nslots; k++) {
      if (!slots[k].busy) continue;
      int ws;
      pid_t got = waitpid(slots[k].pid, &ws, WNOHANG);
      if (got == slots[k].pid) {
        finish_run(&r, &slots[k], ws, stopping);
        any = true;
      } else if (got < 0 && errno != EINTR) {
        slots[k].busy = false;
        r.running--;
        tally->failed++;
        tally->worst_exit = tally->worst_exit ? tally->worst_exit : 3;
        event(&r, true, "FAILED   %s: lost the process: %s", s->runs[slots[k].run].name,
              strerror(errno));
      }
    }
    if (!any) {
      struct timespec ts = {0, 200000000L};
      nanosleep(&ts, NULL);
    }
  }
  /* Leave no child behind on an error. */
  for (int k = 0; slots && k < nslots; k++)
    if (slots[k].busy) {
      kill(slots[k].pid, SIGTERM);
      int ws;
      waitpid(slots[k].pid, &ws, 0);
    }
  if (stopping && r.queued) tally->interrupted += r.queued;
  clear_status(&r);
  tally->wall_seconds = sf_wall_time() - r.t_start;
  free(slots);
  free_env(r.env);
  free(extra);
  free(todo);
  free(r.weight);
  free(r.f0);
  free(r.f0_pending);
  if (status == SF_OK && stopping)
    return sf_error_set(err, SF_ERR_INTERRUPTED, "sweep %s interrupted: %zu runs left to resume",
                        s->name, tally->interrupted);
  return status;
}
