/* sweep_case.c — the effective case of each run, its cost estimate and the SLURM script.
 *
 * Cost model (docs/sweep.md), per run on one core, deliberately pessimistic because a
 * job that overruns its time limit is killed:
 *   continuum: N = cells * cells H/L grid cells; steps = t_end / dt with
 *     dt = min(dt_max, cfl dx / u_ref), dx = L / cells, u_ref = 2 sqrt(g L) (about twice the
 *     outlet speed); seconds = 2e-6 s * N * steps (several multigrid V-cycles per step);
 *     memory = 50 MB + N * 80 doubles (fields, multigrid levels, VOF, diagnostics).
 *   discrete: steps = numerics.steps (or t_end / dt), plus the deposition, taken as
 *     another 50 % of steps; seconds = 2e-6 s * particles * steps * 1.5 (the solver
 *     targets 1e-6 s per disk-step on two cores); memory = 50 MB + 4 kB per particle
 *     (state, contacts, cell list, snapshots).
 *   discrete 3D (spheres): the contact solve runs to its cap of sweeps at nearly every step
 *     (docs/discrete-3d.md), so seconds = 1e-7 s * particles * nlgs_max_iterations * steps * 1.5
 *     (measured 6e-8 to 8.3e-8 s per sphere and sweep, bench/RESULTS.md "The 3D run").
 * The SLURM script requests, for every array task, the largest run's memory times 1.5,
 * three times the longest run's estimated time divided by its ranks and the threads (at
 * least 10 minutes), and the most ranks of any run (numerics.ranks) as --ntasks: an array's
 * tasks share one request. A run of more than one rank is started with
 * `srun --ntasks=R --cpus-per-task=T` (its own ranks, in the job's allocation); a run of one
 * rank as before, without srun. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "campaign/sweep.h"

sf_status sf_sweep_run_case(const sf_sweep *s, size_t i, sf_case *c, sf_error *err) {
  sf_error inner;
  sf_error_clear(&inner);
  const char *base = s->runs[i].base;
  sf_status st = sf_case_load(c, base, &inner);
  for (size_t k = 0; st == SF_OK && k < s->runs[i].nsets; k++)
    st = sf_case_set(c, s->runs[i].sets[k], &inner);
  if (st == SF_OK) st = sf_case_validate(c, base, &inner);
  if (st != SF_OK)
    return sf_error_set(err, st, "%s: run %s: %s", s->origin, s->runs[i].name, inner.message);
  return SF_OK;
}

sf_run_resources sf_sweep_estimate(const sf_case *c) {
  sf_run_resources r = {0};
  if (c->model.kind == SF_MODEL_CONTINUUM) {
    double nx = c->numerics.cells;
    double ny = ceil(nx * c->geometry.H / c->geometry.L);
    double n = nx * ny;
    double dx = c->geometry.L / nx;
    double u_ref = 2.0 * sqrt(c->geometry.g * c->geometry.L);
    double dt = fmin(c->numerics.dt_max, c->numerics.cfl * dx / u_ref);
    double steps = ceil(c->numerics.t_end / dt);
    r.size = n;
    r.seconds = 2e-6 * n * steps;
    r.memory_mb = 50.0 + n * 80.0 * 8.0 / 1e6;
  } else {
    double steps = c->numerics.steps > 0 ? c->numerics.steps
                                         : ceil(c->numerics.t_end / sf_case_discrete_dt(c));
    double np = c->numerics.particles;
    r.size = np;
    if (c->model.dimension == SF_DIM_3D)
      r.seconds = 1e-7 * np * c->numerics.nlgs_max_iterations * steps * 1.5;
    else
      r.seconds = 2e-6 * np * steps * 1.5;
    r.memory_mb = 50.0 + np * 4096.0 / 1e6;
  }
  return r;
}

static void format_hms(char *out, size_t n, double seconds) {
  long s = (long)ceil(seconds);
  snprintf(out, n, "%02ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
}

sf_status sf_sweep_emit_slurm(const sf_sweep *s, const sf_emit_options *opt, const char *path,
                              sf_error *err) {
  int threads = opt && opt->threads > 0 ? opt->threads : 1;
  double max_seconds = 0, max_memory = 0, max_per_rank = 0;
  size_t largest = 0;
  int max_ranks = 1;
  int *ranks = malloc((s->nruns ? s->nruns : 1) * sizeof *ranks);
  if (!ranks) return sf_error_set(err, SF_ERR_NOMEM, "out of memory");
  for (size_t i = 0; i < s->nruns; i++) {
    sf_case c;
    sf_status st = sf_sweep_run_case(s, i, &c, err);
    if (st != SF_OK) {
      free(ranks);
      return st;
    }
    sf_run_resources r = sf_sweep_estimate(&c);
    if (r.seconds > max_seconds) {
      max_seconds = r.seconds;
      largest = i;
    }
    ranks[i] = c.numerics.ranks;
    if (ranks[i] > max_ranks) max_ranks = ranks[i];
    if (r.seconds / ranks[i] > max_per_rank) max_per_rank = r.seconds / ranks[i];
    if (r.memory_mb > max_memory) max_memory = r.memory_mb;
  }
  double limit = fmax(600.0, 3.0 * max_per_rank / threads);
  char hms[32], root[1400];
  format_hms(hms, sizeof hms, limit);
  if (s->output[0] == '/' || !opt || !opt->workdir)
    snprintf(root, sizeof root, "%s", s->output);
  else
    snprintf(root, sizeof root, "%s/%s", opt->workdir, s->output);

  FILE *f = fopen(path, "w");
  if (!f) {
    free(ranks);
    return sf_error_set(err, SF_ERR_IO, "%s: cannot write the SLURM script: %s", path,
                        strerror(errno));
  }
  fprintf(f, "#!/bin/bash\n");
  fprintf(f, "#SBATCH --job-name=%s\n", s->name);
  if (opt && opt->max_parallel > 0)
    fprintf(f, "#SBATCH --array=0-%zu%%%d\n", s->nruns - 1, opt->max_parallel);
  else
    fprintf(f, "#SBATCH --array=0-%zu\n", s->nruns - 1);
  fprintf(f, "#SBATCH --ntasks=%d\n#SBATCH --cpus-per-task=%d\n", max_ranks, threads);
  fprintf(f, "#SBATCH --mem=%.0fM\n", ceil(fmax(500.0, 1.5 * max_memory)));
  fprintf(f, "#SBATCH --time=%s\n", hms);
  fprintf(f, "#SBATCH --output=%s/logs/slurm-%%A_%%a.out\n", root);
  if (opt && opt->partition) fprintf(f, "#SBATCH --partition=%s\n", opt->partition);
  if (opt && opt->account) fprintf(f, "#SBATCH --account=%s\n", opt->account);
  fprintf(f,
          "#\n# siloflow sweep %s (%s): %zu runs of %s, one per array task.\n"
          "# Resources from the largest run (%s): about %.0f s on one core and %.0f MB\n"
          "# (cost model in docs/sweep.md); requested: 3x the time / threads, 1.5x the memory.\n"
          "# Submit: sbatch %s    Test one task locally: bash %s TASK\n"
          "# Afterwards: siloflow sweep %s --collect -o %s\n"
          "# A task whose run has a summary.json does nothing; an interrupted run resumes.\n",
          s->name, s->origin, s->nruns, s->base, s->runs[largest].name, max_seconds, max_memory,
          path, path, s->origin, root);
  if (max_ranks > 1)
    fprintf(f,
            "# MPI: up to %d ranks per run (numerics.ranks); a run of more than one rank starts\n"
            "# with srun inside the task's allocation of --ntasks=%d.\n",
            max_ranks, max_ranks);
  fputc('\n', f);
  fprintf(f, "set -u\nexport OMP_NUM_THREADS=\"${SLURM_CPUS_PER_TASK:-%d}\"\n", threads);
  fprintf(f, "task=\"${1:-${SLURM_ARRAY_TASK_ID:-}}\"\n");
  fprintf(f,
          "if [ -z \"$task\" ]; then echo \"usage: sbatch %s (or bash %s TASK)\" >&2; exit 2; fi\n",
          path, path);
  fprintf(f, "case \"$task\" in\n");
  sf_status st = SF_OK;
  for (size_t i = 0; i < s->nruns && st == SF_OK; i++) {
    char *line = sf_sweep_command(s, i, opt);
    if (!line) {
      st = sf_error_set(err, SF_ERR_NOMEM, "out of memory");
      break;
    }
    char qname[600], qdir[3000], dir[1400];
    if (s->runs[i].dir[0] == '/' || !opt || !opt->workdir)
      snprintf(dir, sizeof dir, "%s", s->runs[i].dir);
    else
      snprintf(dir, sizeof dir, "%s/%s", opt->workdir, s->runs[i].dir);
    sf_shell_quote(qname, sizeof qname, s->runs[i].name);
    sf_shell_quote(qdir, sizeof qdir, dir);
    char launch[96] = "";
    if (ranks[i] > 1)
      snprintf(launch, sizeof launch, "srun --ntasks=%d --cpus-per-task=%d ", ranks[i], threads);
    fprintf(f, "  %zu) name=%s; dir=%s\n     cmd=(%s%s) ;;\n", i, qname, qdir, launch, line);
    free(line);
  }
  fprintf(f, "  *) echo \"no task $task: this sweep has tasks 0 to %zu\" >&2; exit 2 ;;\nesac\n",
          s->nruns - 1);
  /* The logs lie beside the run directory, where the local runner keeps them
   * (sf_sweep_log_paths): <parent of dir>/logs/<last part of dir>.log and .exit. */
  fprintf(f,
          "logs=\"$(dirname -- \"$dir\")/logs\"\n"
          "log=\"$logs/$(basename -- \"$dir\")\"\n"
          "mkdir -p \"$logs\" || exit 4\n"
          "if [ -f \"$dir/summary.json\" ]; then echo \"$name: finished already\"; exit 0; fi\n"
          "extra=()\n"
          "if [ -f \"$dir/checkpoint.h5\" ]; then extra=(--resume); elif [ -d \"$dir\" ]; then "
          "extra=(--force); fi\n"
          "echo \"=== $(date -u +%%Y-%%m-%%dT%%H:%%M:%%SZ) SLURM task $task: ${cmd[*]} "
          "${extra[*]+${extra[*]}}\" >> \"$log.log\"\n"
          "\"${cmd[@]}\" ${extra[@]+\"${extra[@]}\"} >> \"$log.log\" 2>&1\n"
          "status=$?\n"
          "echo \"exit $status\" > \"$log.exit\"\n"
          "exit $status\n");
  free(ranks);
  if (fclose(f) != 0 && st == SF_OK) st = sf_error_set(err, SF_ERR_IO, "%s: write error", path);
  return st;
}
