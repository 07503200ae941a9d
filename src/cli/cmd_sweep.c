/* cmd_sweep.c — `siloflow sweep SWEEP`: expands a sweep file into runs, executes them as
 * separate processes N at a time (sweep_runner.c), collects results.csv and analyses the
 * campaign (fits, figures, report). --emit writes a SLURM job-array script or a commands
 * file instead of running; --collect / --analyse gather runs finished anywhere.
 *
 * Exit status: 0 when every run succeeded; 2 for a bad sweep file or command line, or
 * when a run failed on its case (exit 2); otherwise 4 when a run failed with an I/O
 * error, 3 for any other run failure (numerical failure, crash, no summary); 130 when
 * interrupted. An error of the analysis itself exits 4. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "campaign/sweep.h"
#include "campaign/sweep_runner.h"
#include "cli/cli.h"
#include "io/rundir.h"

static const sf_cli_option options[] = {
    {"-j", "N", "number of runs at a time (default 1)"},
    {"-o", "DIR", "output root (default: the sweep file's `output`, else runs/sweeps/NAME)"},
    {"--threads", "T", "OpenMP threads per run (default: cores / N, at least 1)"},
    {"--emit", "slurm|commands",
     "write a SLURM job-array script or one command line per run; run nothing"},
    {"--emit-file", "PATH",
     "where --emit writes (default OUTPUT/sweep.slurm or OUTPUT/commands.txt)"},
    {"--exe", "PATH", "siloflow executable named in emitted commands (default: this one)"},
    {"--partition", "NAME", "SLURM partition for --emit slurm"},
    {"--account", "NAME", "SLURM account for --emit slurm"},
    {"--max-parallel", "N", "SLURM array throttle (%N) for --emit slurm"},
    {"--collect", NULL, "gather finished runs into results.csv and the analysis; run nothing"},
    {"--analyse", NULL, "the analysis (fits, figures, report) of the finished runs; run nothing"},
    {"--no-analyse", NULL, "run and write results.csv, but skip the analysis"},
    {"--retry-failed", NULL, "rerun runs whose summary.json reports a failure"},
    {"--list", NULL, "print the runs (name, directory, overrides) and exit"},
    {"--quiet", NULL, "only failures and the final line"},
    {0, 0, 0},
};

/* The one signal flag of the process: set by SIGINT/SIGTERM, read by the runner. */
static volatile sig_atomic_t stop_requested = 0;

static void on_signal(int sig) {
  (void)sig;
  stop_requested = 1;
}

static bool parse_int(const char *text, int lo, int hi, int *out) {
  char *end;
  errno = 0;
  long v = strtol(text, &end, 10);
  if (end == text || *end || errno || v < lo || v > hi) return false;
  *out = (int)v;
  return true;
}

/* Prints the fitted constants, one line per parameter. */
static void print_fits(const sf_sweep_analysis *a) {
  for (size_t k = 0; k < a->nfits; k++) {
    const sf_sweep_fit *f = &a->fits[k];
    if (!f->has_result) {
      fprintf(stderr, "  %-18s law %-4s %s\n", sf_sweep_group_name(f->group), f->law, f->note);
      continue;
    }
    for (int q = 0; q < f->result.nparams; q++)
      fprintf(stderr, "  %-18s law %-4s %-9s = %-10.4g +- %-8.2g (n = %zu, R^2 = %.4f; %s)\n",
              sf_sweep_group_name(f->group), f->law, f->result.names[q], f->result.value[q],
              f->result.std_error[q], f->result.n, f->result.r2, f->note);
  }
}

/* Collects results.csv (and the analysis unless skipped); returns an exit status. */
static int collect(const sf_sweep *s, bool analyse, bool quiet, bool print_states,
                   const sf_sweep_provenance *prov) {
  sf_error err;
  sf_sweep_results *res = NULL;
  if (sf_mkdir_p(s->output, &err) != SF_OK) {
    fprintf(stderr, "siloflow sweep: %s\n", err.message);
    return 4;
  }
  if (sf_sweep_collect(s, &res, &err) != SF_OK) {
    fprintf(stderr, "siloflow sweep: %s\n", err.message);
    return sf_status_exit_code(err.status);
  }
  char path[1200];
  snprintf(path, sizeof path, "%s/results.csv", s->output);
  int status = 0;
  if (sf_sweep_write_results_csv(s, res, path, &err) != SF_OK) {
    fprintf(stderr, "siloflow sweep: %s\n", err.message);
    status = 4;
  }
  size_t counts[4] = {0};
  for (size_t i = 0; i < res->nruns; i++) {
    counts[res->state[i]]++;
    if (print_states)
      printf("%-10s %s%s%s\n", sf_run_state_name(res->state[i]), s->runs[i].name,
             res->state[i] == SF_RUN_FAILED ? ": " : "",
             res->state[i] == SF_RUN_FAILED ? res->reason[i] : "");
  }
  if (!quiet || counts[SF_RUN_FAILED])
    fprintf(stderr,
            "siloflow sweep: %s: %zu done, %zu failed, %zu incomplete, %zu not started -> %s\n",
            s->name, counts[SF_RUN_DONE], counts[SF_RUN_FAILED], counts[SF_RUN_INCOMPLETE],
            counts[SF_RUN_PENDING], path);
  if (analyse && status == 0) {
    sf_logger log;
    sf_logger_init(&log, quiet);
    sf_sweep_analysis *a = NULL;
    if (sf_sweep_analyse(s, res, &log, &a, &err) != SF_OK ||
        sf_sweep_write_report(s, res, a, prov, &err) != SF_OK) {
      fprintf(stderr, "siloflow sweep: analysis: %s\n", err.message);
      status = 4;
    } else {
      if (!quiet) {
        fprintf(stderr,
                "siloflow sweep: %s: %zu fits, %zu figures -> %s/report.html, %s/report.md\n",
                s->name, a->nfits, a->nfigures, s->output, s->output);
        print_fits(a);
      }
    }
    sf_sweep_analysis_destroy(&a);
  }
  sf_sweep_results_destroy(&res);
  return status;
}

/* The provenance of the last invocation that finished runs, from the summary line it
 * appended to OUTPUT/sweep-log.txt ("# N runs: S skipped, D done, ...; wall T s, jobs J,
 * threads H"); NaN/0 when there is none. */
static sf_sweep_provenance last_provenance(const sf_sweep *s) {
  sf_sweep_provenance prov = {NAN, 0, 0};
  char path[1200], line[512];
  snprintf(path, sizeof path, "%s/sweep-log.txt", s->output);
  FILE *f = fopen(path, "r");
  if (!f) return prov;
  while (fgets(line, sizeof line, f)) {
    const char *w = line[0] == '#' ? strstr(line, "wall ") : NULL;
    double t;
    int j, h;
    unsigned long total, skipped, done;
    /* Invocations that ran nothing (everything finished earlier) do not count. */
    if (w && sscanf(line, "# %lu runs: %lu skipped, %lu done", &total, &skipped, &done) == 3 &&
        done > 0 && sscanf(w, "wall %lf s, jobs %d, threads %d", &t, &j, &h) == 3) {
      prov.sweep_wall_seconds = t;
      prov.jobs = j;
      prov.threads = h;
    }
  }
  fclose(f);
  return prov;
}

static int list_runs(const sf_sweep *s) {
  if (s->nparts)
    printf("# sweep %s (%s): %zu runs of %s, combined from %zu parts, output %s\n", s->name,
           s->origin, s->nruns, s->base, s->nparts, s->output);
  else
    printf("# sweep %s (%s): %zu runs of %s, mode %s, output %s\n", s->name, s->origin, s->nruns,
           s->base, s->mode == SF_SWEEP_ZIP ? "zip" : "product", s->output);
  for (size_t i = 0; i < s->nruns; i++) {
    printf("%s\t%s", s->runs[i].name, s->runs[i].dir);
    for (size_t k = 0; k < s->runs[i].nsets; k++) printf("\t--set %s", s->runs[i].sets[k]);
    printf("\n");
  }
  return 0;
}

static int cmd_main(const sf_cli_command *self, int argc, char **argv) {
  const char *sweep_name = NULL, *out = NULL, *emit = NULL, *emit_file = NULL, *exe_opt = NULL;
  const char *partition = NULL, *account = NULL, *text;
  int jobs = 1, threads = 0, max_parallel = 0;
  bool do_collect = false, do_analyse = false, no_analyse = false, retry = false, list = false,
       quiet = false;
  for (int i = 1; i < argc;) {
    bool bad = false;
    if (sf_cli_take(argc, argv, &i, "-j", &text, &bad)) {
      if (bad) return 2;
      if (!parse_int(text, 1, 4096, &jobs)) {
        fprintf(stderr, "siloflow sweep: -j '%s': give a number of runs from 1 to 4096\n", text);
        return 2;
      }
    } else if (sf_cli_take(argc, argv, &i, "--threads", &text, &bad)) {
      if (bad) return 2;
      if (!parse_int(text, 1, 4096, &threads)) {
        fprintf(stderr, "siloflow sweep: --threads '%s': give a number from 1 to 4096\n", text);
        return 2;
      }
    } else if (sf_cli_take(argc, argv, &i, "--max-parallel", &text, &bad)) {
      if (bad) return 2;
      if (!parse_int(text, 1, 1000000, &max_parallel)) {
        fprintf(stderr, "siloflow sweep: --max-parallel '%s': give a positive number\n", text);
        return 2;
      }
    } else if (sf_cli_take(argc, argv, &i, "-o", &out, &bad) ||
               sf_cli_take(argc, argv, &i, "--emit-file", &emit_file, &bad) ||
               sf_cli_take(argc, argv, &i, "--emit", &emit, &bad) ||
               sf_cli_take(argc, argv, &i, "--exe", &exe_opt, &bad) ||
               sf_cli_take(argc, argv, &i, "--partition", &partition, &bad) ||
               sf_cli_take(argc, argv, &i, "--account", &account, &bad)) {
      if (bad) return 2;
    } else if (sf_cli_take(argc, argv, &i, "--collect", NULL, &bad)) {
      do_collect = true;
    } else if (sf_cli_take(argc, argv, &i, "--analyse", NULL, &bad) ||
               sf_cli_take(argc, argv, &i, "--analyze", NULL, &bad)) {
      do_analyse = true;
    } else if (sf_cli_take(argc, argv, &i, "--no-analyse", NULL, &bad)) {
      no_analyse = true;
    } else if (sf_cli_take(argc, argv, &i, "--retry-failed", NULL, &bad)) {
      retry = true;
    } else if (sf_cli_take(argc, argv, &i, "--list", NULL, &bad)) {
      list = true;
    } else if (sf_cli_take(argc, argv, &i, "--quiet", NULL, &bad)) {
      quiet = true;
    } else if (argv[i][0] == '-' && argv[i][1] != '\0') {
      sf_cli_unknown_option(self, argv[i]);
      return 2;
    } else if (!sweep_name) {
      sweep_name = argv[i++];
    } else {
      fprintf(stderr, "siloflow sweep: one sweep at a time (got '%s' and '%s')\n", sweep_name,
              argv[i]);
      return 2;
    }
  }
  if (!sweep_name) {
    fprintf(
        stderr,
        "siloflow sweep: name a sweep file or a built-in sweep ('siloflow sweeps' lists them)\n");
    return 2;
  }
  if (emit && strcmp(emit, "slurm") != 0 && strcmp(emit, "commands") != 0) {
    fprintf(stderr, "siloflow sweep: --emit '%s': choose slurm or commands\n", emit);
    return 2;
  }
  sf_error err;
  sf_sweep *s = NULL;
  if (sf_sweep_load(&s, sweep_name, &err) != SF_OK) {
    fprintf(stderr, "siloflow sweep: %s\n", err.message);
    return sf_status_exit_code(err.status);
  }
  int status = 0;
  if (out && sf_sweep_set_output(s, out, &err) != SF_OK) {
    fprintf(stderr, "siloflow sweep: %s\n", err.message);
    sf_sweep_destroy(&s);
    return 2;
  }
  char exe[PATH_MAX + 1];
  ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
  if (n <= 0) {
    fprintf(stderr, "siloflow sweep: cannot find this executable (/proc/self/exe): %s\n",
            strerror(errno));
    sf_sweep_destroy(&s);
    return 4;
  }
  exe[n] = '\0';
  long ncores = sysconf(_SC_NPROCESSORS_ONLN);
  if (threads == 0) threads = ncores > jobs ? (int)(ncores / jobs) : 1;

  if (list) {
    status = list_runs(s);
  } else if (emit) {
    char cwd[PATH_MAX + 1], path[1200];
    if (!getcwd(cwd, sizeof cwd)) {
      fprintf(stderr, "siloflow sweep: cannot read the current directory: %s\n", strerror(errno));
      sf_sweep_destroy(&s);
      return 4;
    }
    bool slurm = strcmp(emit, "slurm") == 0;
    if (emit_file)
      snprintf(path, sizeof path, "%s", emit_file);
    else
      snprintf(path, sizeof path, "%s/%s", s->output, slurm ? "sweep.slurm" : "commands.txt");
    if (!emit_file && sf_mkdir_p(s->output, &err) != SF_OK) {
      fprintf(stderr, "siloflow sweep: %s\n", err.message);
      sf_sweep_destroy(&s);
      return 4;
    }
    sf_emit_options eo = {exe_opt ? exe_opt : exe, cwd, partition, account, max_parallel, threads};
    sf_status st = slurm ? sf_sweep_emit_slurm(s, &eo, path, &err)
                         : sf_sweep_emit_commands(s, &eo, path, &err);
    if (st != SF_OK) {
      fprintf(stderr, "siloflow sweep: %s\n", err.message);
      status = sf_status_exit_code(st);
    } else {
      fprintf(stderr, "siloflow sweep: %s: %zu runs -> %s\n", s->name, s->nruns, path);
    }
  } else if (do_collect || do_analyse) {
    sf_sweep_provenance prov = last_provenance(s);
    status = collect(s, true, quiet, do_collect, &prov);
  } else {
    if (sf_mkdir_p(s->output, &err) != SF_OK) {
      fprintf(stderr, "siloflow sweep: %s\n", err.message);
      sf_sweep_destroy(&s);
      return 4;
    }
    char path[1200];
    snprintf(path, sizeof path, "%s/sweep.ini", s->output);
    FILE *copy = fopen(path, "w");
    if (copy) {
      fputs(s->text, copy);
      fclose(copy);
    }
    snprintf(path, sizeof path, "%s/sweep-log.txt", s->output);
    FILE *log = fopen(path, "a");
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    struct sigaction old_int, old_term;
    sigaction(SIGINT, &sa, &old_int);
    sigaction(SIGTERM, &sa, &old_term);
    sf_sweep_runner_options ro = {jobs, threads, exe, retry, quiet, stderr, log, &stop_requested};
    sf_sweep_tally tally;
    if (!quiet)
      fprintf(stderr, "siloflow sweep: %s: %zu runs of %s, %d at a time, %d thread%s each -> %s\n",
              s->name, s->nruns, s->base, jobs, threads, threads > 1 ? "s" : "", s->output);
    sf_status st = sf_sweep_execute(s, &ro, &tally, &err);
    sigaction(SIGINT, &old_int, NULL);
    sigaction(SIGTERM, &old_term, NULL);
    if (log) {
      fprintf(log,
              "# %zu runs: %zu skipped, %zu done, %zu failed, %zu interrupted; wall %.1f s, jobs "
              "%d, threads %d\n",
              tally.total, tally.skipped, tally.done, tally.failed, tally.interrupted,
              tally.wall_seconds, jobs, threads);
      fclose(log);
    }
    if (st != SF_OK) {
      fprintf(stderr, "siloflow sweep: %s\n", err.message);
      status = sf_status_exit_code(st);
    } else {
      status = tally.worst_exit;
    }
    sf_sweep_provenance prov = {tally.wall_seconds, jobs, threads};
    int cs = collect(s, !no_analyse, quiet, false, &prov);
    if (status == 0) status = cs;
    fprintf(stderr,
            "siloflow sweep: %s: %zu runs: %zu finished earlier, %zu done now, %zu failed%s in "
            "%.1f s\n",
            s->name, tally.total, tally.skipped, tally.done, tally.failed,
            tally.interrupted ? ", some interrupted" : "", tally.wall_seconds);
  }
  sf_sweep_destroy(&s);
  return status;
}

const sf_cli_command sf_cmd_sweep = {
    "sweep",
    "SWEEP [-j N] [-o DIR] [--emit slurm|commands] [--collect] [--analyse]",
    "run a matrix of cases (a sweep), collect results.csv, fit the laws, draw the figures and the "
    "report",
    "SWEEP is a sweep file (INI: [sweep] name, base, mode, output; [vary] SECTION.KEY = list or "
    "start:stop:count; [set] fixed overrides; see docs/sweep.md) or the name of a built-in sweep "
    "('siloflow sweeps'). A combined sweep ([sweep] parts = SWEEP, SWEEP...) runs and analyses "
    "several "
    "sweeps together, each in OUTPUT/PART as it would be alone, so that one report compares the "
    "solvers "
    "(built-in: table1, table1-quick). Each run is a separate 'siloflow run' process, N at a time, "
    "with its log in "
    "OUTPUT/logs/. The sweep is resumable: a run with a complete summary.json is skipped and an "
    "interrupted one resumes. A failed run is reported with its reason and recorded in "
    "results.csv; "
    "the exit status is 0 only when every run succeeded (2: a run's case was invalid, 3: a run "
    "failed, "
    "4: an I/O error).",
    options,
    cmd_main};
