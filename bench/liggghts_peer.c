/* liggghts_peer.c — siloflow's thin silo of spheres against LIGGGHTS on the same case (make
 * bench, built only where the Debian package liggghts is installed; docs/discrete-3d.md, "The
 * LIGGGHTS peer"). The silo of sf_sphere_silo_default_params (L = 40 mm, W = 3.5 mm,
 * H = 60 mm, window y0 = 5 mm, D = 6 mm, d = 1.129 mm, dispersion 0.2, rho_p = 2500, mu = 0.4,
 * mu_w = 0.5) with N beads (default 2000): siloflow deposits them (contact dynamics,
 * dt = 0.2 ms, theta = 1, one thread), the deposit is written as a LIGGGHTS data file, and
 * both run `--time` seconds of discharge from that deposit: siloflow through the library
 * with re-insertion on top, LIGGGHTS (bench/peers/liggghts_thin_silo.sh: Hertz, E = 5e6 Pa,
 * e = 0.3, dt = 1e-5 s, one process) after 0.05 s of elastic settling with the door shut and
 * without re-insertion. Prints Q over [skip, time] of each, the wall time of each discharge
 * and their ratio, all measured in this run.
 * Options: --n N, --time T (default 0.4 s), --skip T (default 0.1 s), --seed S, --keep (keep
 * LIGGGHTS' work directory), --csv PATH (bench_csv.h). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/resource.h>
#include <time.h>

#include "bench_csv.h"
#include "bench_sphere_silo.h"
#include "siloflow/init.h"
#include "siloflow/sphere_silo.h"

#ifndef SF_LIGGGHTS_SCRIPT
#error "SF_LIGGGHTS_SCRIPT (bench/peers/liggghts_thin_silo.sh) must be defined by the build"
#endif

static double wall_time(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static double cpu_time(void) {
  struct timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* User + system CPU time of the waited-for children, s. */
static double children_cpu(void) {
  struct rusage u;
  getrusage(RUSAGE_CHILDREN, &u);
  return u.ru_utime.tv_sec + 1e-6 * u.ru_utime.tv_usec + u.ru_stime.tv_sec +
         1e-6 * u.ru_stime.tv_usec;
}

/* The deposit as a LIGGGHTS data file (atom_style granular: id type diameter density x y z). */
static int write_data(sf_sphere_silo *s, const char *path) {
  const sf_sphere_silo_params *p = sf_sphere_silo_get_params(s);
  const double m = 4.0 * sf_sphere_silo_rho(s), L = p->geometry.L, W = p->geometry.W;
  sf_spheres_bodies b = sf_spheres_get_bodies(sf_sphere_silo_world(s));
  FILE *f = fopen(path, "w");
  if (!f) return 4;
  fprintf(f, "siloflow deposit of the thin silo\n\n%d atoms\n2 atom types\n\n", b.n);
  fprintf(f, "%.9g %.9g xlo xhi\n%.9g %.9g ylo yhi\n%.9g %.9g zlo zhi\n\nAtoms\n\n", -m,
          L + 1.5 * m, -m, p->geometry.H + m, -m, W + m);
  for (int k = 0; k < b.n; k++)
    fprintf(f, "%d 1 %.17g %.17g %.17g %.17g %.17g\n", k + 1, 2.0 * b.r[k], p->rho_p, b.x[3 * k],
            b.x[3 * k + 1], b.x[3 * k + 2]);
  return fclose(f) == 0 ? 0 : 4;
}

int main(int argc, char **argv) {
  sf_sphere_silo_params p = sf_sphere_silo_default_params();
  p.particles = 2000;
  double T = 0.4, skip = 0.1;
  const char *csv_path = NULL;
  int keep = 0;
  for (int a = 1; a < argc; a++) {
    const char *k = argv[a], *v = a + 1 < argc ? argv[a + 1] : NULL;
    if (!strcmp(k, "--keep")) {
      keep = 1;
      continue;
    }
    if (!v) {
      fprintf(stderr, "option %s needs a value\n", k);
      return 2;
    }
    a++;
    if (!strcmp(k, "--n"))
      p.particles = atoi(v);
    else if (!strcmp(k, "--time"))
      T = atof(v);
    else if (!strcmp(k, "--skip"))
      skip = atof(v);
    else if (!strcmp(k, "--seed"))
      p.seed = (uint64_t)atoll(v);
    else if (!strcmp(k, "--csv"))
      csv_path = v;
    else {
      fprintf(stderr, "unknown option %s (--n, --time, --skip, --seed, --keep, --csv)\n", k);
      return 2;
    }
  }
  if (!(T > skip && skip >= 0.0)) {
    fprintf(stderr, "--time %g must exceed --skip %g >= 0\n", T, skip);
    return 2;
  }
  sf_init();
  bench_csv csv = bench_csv_open(csv_path, "liggghts_peer");
  sf_error err;
  sf_sphere_deposit_info di;
  double t0 = wall_time();
  sf_sphere_silo *s = bench_sphere_silo_deposited(&p, &di);
  const double deposit_wall = wall_time() - t0;
  const sf_geometry *g = &p.geometry;
  printf(
      "thin silo L = %g mm, W = %g mm, H = %g mm, window y0 = %g mm, D = %g mm; N = %d, seed "
      "%llu\n",
      1e3 * g->L, 1e3 * g->W, 1e3 * g->H, 1e3 * g->orifice.y0, 1e3 * g->orifice.D, p.particles,
      (unsigned long long)p.seed);
  printf("siloflow deposit: %d steps (%s), column %.2f mm, %.1f s wall\n", di.steps,
         di.settled ? "settled" : "cap", 1e3 * di.column_height, deposit_wall);
  char dir[] = "/tmp/sf-liggghts-XXXXXX";
  if (!mkdtemp(dir)) {
    perror("mkdtemp");
    return 4;
  }
  char data[sizeof dir + 16];
  snprintf(data, sizeof data, "%s/deposit.data", dir);
  if (write_data(s, data) != 0) {
    fprintf(stderr, "cannot write %s\n", data);
    return 4;
  }

  /* siloflow: T of discharge with re-insertion */
  sf_sphere_silo_open(s);
  const sf_sphere_silo_counters *c = sf_sphere_silo_get_counters(s);
  const int steps = (int)lround(T / p.dt), skip_steps = (int)lround(skip / p.dt);
  double m1 = 0.0, t1 = 0.0;
  t0 = wall_time();
  const double c0 = cpu_time();
  for (int k = 0; k < steps; k++) {
    if (k == skip_steps) {
      m1 = c->mass_out;
      t1 = sf_spheres_time(sf_sphere_silo_world(s));
    }
    sf_sphere_silo_step_info si;
    if (sf_sphere_silo_step(s, &si, &err) != SF_OK) {
      fprintf(stderr, "%s\n", err.message);
      return 3;
    }
  }
  const double silo_wall = wall_time() - t0, silo_cpu = cpu_time() - c0;
  const double sf_q =
      sf_sphere_silo_flow_rate(m1, t1, c->mass_out, sf_spheres_time(sf_sphere_silo_world(s)));
  printf(
      "siloflow: Q = %.4f g/s over [%.2f, %.2f] s, %lld beads out (re-inserted); discharge "
      "%d steps, %.1f s wall, %.1f s CPU\n",
      1e3 * sf_q, skip, T, (long long)c->spheres_out, steps, silo_wall, silo_cpu);
  sf_sphere_silo_destroy(&s);

  /* LIGGGHTS from the same deposit */
  char cmd[2048];
  snprintf(cmd, sizeof cmd,
           "'%s' L=%.9g W=%.9g H=%.9g y0=%.9g D=%.9g d=%.9g dispersion=%.9g rho_p=%.9g mu=%.9g "
           "mu_w=%.9g g=%.9g T=%.9g skip=%.9g data='%s' dir='%s/run'",
           SF_LIGGGHTS_SCRIPT, g->L, g->W, g->H, g->orifice.y0, g->orifice.D, p.d, p.dispersion,
           p.rho_p, p.friction_particle, p.friction_wall, g->g, T, skip, data, dir);
  const double cc0 = children_cpu();
  FILE *pipe = popen(cmd, "r");
  if (!pipe) {
    perror("popen");
    return 4;
  }
  char line[1024];
  double lg_q = NAN, lg_wall = NAN, a, b;
  int n0 = 0, out = 0;
  while (fgets(line, sizeof line, pipe))
    if (sscanf(line,
               "Q = %lf kg/s over [%lf, %lf] s; %d beads at t = 0, %d out; discharge wall %lf",
               &lg_q, &a, &b, &n0, &out, &lg_wall) == 6)
      break;
  while (fgets(line, sizeof line, pipe)) {
  }
  const int rc = pclose(pipe);
  /* LIGGGHTS' CPU time over its whole run (settling, 0.05 s, and discharge, T: the same
   * beads), and the discharge's share by the steps */
  const double lg_cpu_all = children_cpu() - cc0, lg_cpu = lg_cpu_all * T / (T + 0.05);
  if (rc != 0 || isnan(lg_q)) {
    fprintf(stderr, "LIGGGHTS run failed (%s, status %d)\n", dir, rc);
    return 3;
  }
  printf(
      "LIGGGHTS: Q = %.4f g/s over [%.2f, %.2f] s, %d of %d beads out (no re-insertion); "
      "discharge %d steps, %.1f s wall (loop time), %.1f s CPU (%.1f s for the whole run with "
      "the settling, times the discharge's share of the steps)\n",
      1e3 * lg_q, skip, T, out, n0, (int)lround(T / 1e-5), lg_wall, lg_cpu, lg_cpu_all);
  printf(
      "Q siloflow / LIGGGHTS = %.3f; wall siloflow / LIGGGHTS = %.3f, CPU siloflow / LIGGGHTS "
      "= %.3f (same run, one core each, one after the other)\n",
      sf_q / lg_q, silo_wall / lg_wall, silo_cpu / lg_cpu);
  bench_csv_row(&csv, "siloflow", "Q", 1, p.particles, sf_q, "kg/s");
  bench_csv_row(&csv, "siloflow", "wall", 1, p.particles, silo_wall, "s");
  bench_csv_row(&csv, "liggghts", "Q", 1, p.particles, lg_q, "kg/s");
  bench_csv_row(&csv, "siloflow", "cpu", 1, p.particles, silo_cpu, "s");
  bench_csv_row(&csv, "liggghts", "wall", 1, p.particles, lg_wall, "s");
  bench_csv_row(&csv, "liggghts", "cpu", 1, p.particles, lg_cpu, "s");
  bench_csv_row(&csv, "ratio", "wall_siloflow_over_liggghts", 1, p.particles, silo_wall / lg_wall,
                "");
  bench_csv_close(&csv);
  if (!keep) {
    snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
    if (system(cmd) != 0) fprintf(stderr, "could not remove %s\n", dir);
  } else {
    printf("LIGGGHTS work directory: %s/run\n", dir);
  }
  return 0;
}
