/* siconos_peer.c — Siconos numerics and siloflow's solver on the same recorded contact problems
 * (make bench when Siconos is installed; not a test).
 *
 *     siconos_peer [--tolerance T] [--max-sweeps N] [--solvers LIST] [--repeat R] [FILE...]
 *
 * Without a FILE (make bench) it records the problem of step 61 of discrete-2d-quick itself. Each
 * FILE is a contact problem written by sf_dem_record_next_problem / the problem observer
 * (contact_io.c). The program assembles its Delassus operator W = H^T M^-1 H as a sparse block
 * matrix (2x2 blocks, one per pair of contacts that share a disk) and q = H^T v_free + (b, 0), so
 * that u = W r + q is siloflow's local velocity with the Signorini bias, and solves
 *
 *     Siconos fc2d, the 2D friction-contact problem (dimension 2), with the solvers the package
 *     offers for a sparse W: NSGS (SICONOS_FRICTION_2D_NSGS); CPG (SICONOS_FRICTION_2D_CPG) is
 *     tried too and reported if it refuses the sparse storage. Lemke and enumeration build a
 *     dense LCP of 3 n_c unknowns (70000 for the reference), out of reach, and are not run;
 *     Siconos fc3d through the exact 3D embedding (a second tangent direction with the block
 *     diagonal W_tt, no coupling and q = 0: at a solution its impulse is 0, so the 3D solutions
 *     are the 2D ones): NSGS, the Alart–Curnier semismooth Newton (NSN_AC), the proximal-point
 *     (PROX) and ADMM solvers;
 *
 * each from the recorded warm start, with the tolerance T on Siconos' own error and at most N
 * iterations. By default only the two NSGS run (`make bench`); `--solvers fc3d-NSN_AC,fc3d-PROX`
 * (with a small N: minutes per iteration) and the others on request. Then the true residual of
 * contact.h is computed on every answer, and siloflow's NLGS solves the same problem to that same
 * residual (checked every sweep). Printed per problem and solver: wall time, iterations, the
 * residual reached, siloflow's time and sweeps to it, and the ratio of the times (Siconos /
 * siloflow; > 1: siloflow is faster). One thread. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "FrictionContactProblem.h"
#include "Friction_cst.h"
#include "NonSmoothDrivers.h"
#include "NumericsMatrix.h"
#include "SolverOptions.h"
#include "SparseBlockMatrix.h"
#include "bench_csv.h"
#include "bench_silo.h"
#include "core/progress.h"
#include "run/packing_cache.h"
#include "siloflow/contact.h"

/* Row of the 2D (dim 2) or 3D (dim 3) local velocity of contact k on body b: the Jacobian
 * J_kb (dim x 3: vx, vy, w) with u = sum_b J_kb v_b. */
static void jacobian(const sf_contact_problem *p, int k, int b, int dim, double J[3][3]) {
  const double nx = p->nx[k], ny = p->ny[k];
  const double s = p->body_i[k] == b ? 1.0 : -1.0; /* body i: +, body j: - (and the spin -r) */
  memset(J, 0, 9 * sizeof(double));
  J[0][0] = s * nx;
  J[0][1] = s * ny;
  J[1][0] = -s * ny;
  J[1][1] = s * nx;
  J[1][2] = -p->r[b];
  (void)dim;
}

typedef struct peer_problem {
  int dim, nc;
  NumericsMatrix *W;
  double *q, *mu;
  FrictionContactProblem *fc;
} peer_problem;

/* W and q of the problem in dimension dim (2, or 3 for the embedding); v0: the free velocities
 * (vx, vy, w, nbodies each). */
static peer_problem build(const sf_contact_problem *p, const double *v0, int dim) {
  peer_problem pp = {.dim = dim, .nc = p->ncontacts};
  const int nc = p->ncontacts, nb = p->nbodies;
  /* contacts of each body */
  int *start = calloc((size_t)nb + 1, sizeof(int)), *list = malloc(2 * (size_t)nc * sizeof(int));
  for (int k = 0; k < nc; k++) {
    start[p->body_i[k] + 1]++;
    if (p->body_j[k] >= 0) start[p->body_j[k] + 1]++;
  }
  for (int b = 0; b < nb; b++) start[b + 1] += start[b];
  int *fill = malloc((size_t)nb * sizeof(int));
  memcpy(fill, start, (size_t)nb * sizeof(int));
  for (int k = 0; k < nc; k++) {
    list[fill[p->body_i[k]]++] = k;
    if (p->body_j[k] >= 0) list[fill[p->body_j[k]]++] = k;
  }
  /* blocks (k, l): accumulated per row k in a dense scratch of the row's neighbours */
  int *slot = malloc((size_t)nc * sizeof(int));
  for (int k = 0; k < nc; k++) slot[k] = -1;
  double(*acc)[9] = malloc((size_t)nc * sizeof *acc);
  int *cols = malloc((size_t)nc * sizeof(int));
  pp.W = NM_create(NM_SPARSE, dim * nc, dim * nc);
  NM_triplet_alloc(pp.W, (CS_INT)(dim * dim) * 8 * nc);
  pp.q = calloc((size_t)dim * nc, sizeof(double));
  pp.mu = malloc((size_t)nc * sizeof(double));
  for (int k = 0; k < nc; k++) {
    int ncols = 0;
    const int bodies[2] = {p->body_i[k], p->body_j[k]};
    for (int side = 0; side < 2; side++) {
      const int b = bodies[side];
      if (b < 0) continue;
      double Jk[3][3];
      jacobian(p, k, b, dim, Jk);
      const double im[3] = {p->inv_m[b], p->inv_m[b], p->inv_I[b]};
      for (int e = start[b]; e < start[b + 1]; e++) {
        const int l = list[e];
        double Jl[3][3];
        jacobian(p, l, b, dim, Jl);
        if (slot[l] < 0) {
          slot[l] = ncols;
          cols[ncols] = l;
          memset(acc[ncols], 0, sizeof acc[ncols]);
          ncols++;
        }
        double *a = acc[slot[l]];
        for (int r = 0; r < 2; r++)
          for (int c = 0; c < 2; c++)
            for (int m = 0; m < 3; m++) a[3 * r + c] += Jk[r][m] * im[m] * Jl[c][m];
      }
      for (int r = 0; r < 2; r++)
        for (int m = 0; m < 3; m++) {
          const double v = v0[m * p->nbodies + b];
          pp.q[dim * k + r] += Jk[r][m] * v;
        }
    }
    for (int c = 0; c < ncols; c++) {
      const int l = cols[c];
      for (int r = 0; r < 2; r++)
        for (int s = 0; s < 2; s++)
          if (acc[c][3 * r + s] != 0.0) NM_entry(pp.W, dim * k + r, dim * l + s, acc[c][3 * r + s]);
      if (dim == 3 && l == k) NM_entry(pp.W, dim * k + 2, dim * k + 2, acc[c][4]); /* W_tt */
      slot[l] = -1;
    }
    pp.q[dim * k] += p->bias[k];
    pp.mu[k] = p->mu[k];
  }
  free(start);
  free(list);
  free(fill);
  free(slot);
  free(acc);
  free(cols);
  /* the sparse block storage the NSGS solvers work on */
  SparseBlockStructuredMatrix *sbm = SBM_new();
  if (SBM_from_csparse(dim, NM_csc(pp.W), sbm) != 0) {
    fprintf(stderr, "siconos_peer: SBM_from_csparse failed\n");
    exit(1);
  }
  NM_clear(pp.W);
  free(pp.W);
  pp.W = NM_new_SBM(dim * nc, dim * nc, sbm);
  pp.fc = frictionContactProblem_new_with_data(dim, nc, pp.W, pp.q, pp.mu);
  return pp;
}

/* Velocities of the problem's free state plus the impulses rn, rt (siloflow's apply_impulse). */
static void set_state(sf_contact_problem *p, const double *v0, const double *rn, const double *rt) {
  const int nb = p->nbodies;
  memcpy(p->vx, v0, (size_t)nb * sizeof(double));
  memcpy(p->vy, v0 + nb, (size_t)nb * sizeof(double));
  memcpy(p->w, v0 + 2 * nb, (size_t)nb * sizeof(double));
  for (int k = 0; k < p->ncontacts; k++) {
    p->rn[k] = rn[k];
    p->rt[k] = rt[k];
    sf_contact_apply_impulse(p, k, rn[k], rt[k]);
  }
}

/* siloflow's NLGS from the warm start to the true residual `target` (checked every sweep). */
static double siloflow_to(sf_contact_problem *p, const double *v0, const double *rn0,
                          const double *rt0, double target, int cap, sf_nlgs_stats *st) {
  const int nb = p->nbodies;
  memcpy(p->vx, v0, (size_t)nb * sizeof(double));
  memcpy(p->vy, v0 + nb, (size_t)nb * sizeof(double));
  memcpy(p->w, v0 + 2 * nb, (size_t)nb * sizeof(double));
  memcpy(p->rn, rn0, (size_t)p->ncontacts * sizeof(double));
  memcpy(p->rt, rt0, (size_t)p->ncontacts * sizeof(double));
  sf_nlgs_options o = sf_nlgs_default_options();
  o.residual_tolerance = target;
  o.residual_interval = 1;
  o.max_iterations = cap;
  double t0 = sf_wall_time();
  sf_contact_solve(p, &o, st);
  return sf_wall_time() - t0;
}

/* Without a FILE: records the problem of step 61 after the opening of discrete-2d-quick (packing
 * from the cache) to a temporary file, named in path. */
static void record_quick(char *path, size_t size) {
  sf_case c;
  sf_error err;
  if (sf_case_load(&c, "discrete-2d-quick", &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    exit(1);
  }
  sf_silo_params sp = sf_silo_params_from_case(&c);
  sp.threads = 1;
  char cache[4096];
  const char *cache_dir = sf_packing_cache_dir(cache, sizeof cache, &err) == SF_OK ? cache : NULL;
  sf_silo *s = bench_open_silo(&sp, cache_dir);
  sf_silo_step_info si;
  for (int k = 0; k < 60; k++) bench_step(s, &si);
  snprintf(path, size, "/tmp/siconos_peer_XXXXXX");
  int fd = mkstemp(path);
  if (fd < 0) {
    fprintf(stderr, "siconos_peer: cannot create a temporary file\n");
    exit(4);
  }
  close(fd);
  sf_contact_problem_recorder rec = {.path = path};
  sf_dem_set_problem_observer(sf_silo_world(s), sf_contact_problem_record_once, &rec);
  bench_step(s, &si);
  sf_silo_destroy(&s);
  printf("recorded the problem of step 61 of discrete-2d-quick to %s\n", path);
}

typedef struct peer_solver {
  const char *name;
  int dim, id;
} peer_solver;

static const peer_solver solvers[] = {
    {"fc2d-NSGS", 2, SICONOS_FRICTION_2D_NSGS}, {"fc2d-CPG", 2, SICONOS_FRICTION_2D_CPG},
    {"fc3d-NSGS", 3, SICONOS_FRICTION_3D_NSGS}, {"fc3d-NSN_AC", 3, SICONOS_FRICTION_3D_NSN_AC},
    {"fc3d-PROX", 3, SICONOS_FRICTION_3D_PROX}, {"fc3d-ADMM", 3, SICONOS_FRICTION_3D_ADMM},
};
enum { NSOLVERS = sizeof solvers / sizeof solvers[0] };

int main(int argc, char **argv) {
  double tol = 1e-4;
  int max_it = 2000, repeat = 1, first_file = argc;
  /* by default the two NSGS: the Newton, proximal and ADMM solvers take minutes per iteration on
   * these problems and CPG converts W to a dense matrix (--solvers names them) */
  const char *only = "fc2d-NSGS,fc3d-NSGS", *csv_path = NULL;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--tolerance") && i + 1 < argc)
      tol = atof(argv[++i]);
    else if (!strcmp(argv[i], "--max-sweeps") && i + 1 < argc)
      max_it = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--solvers") && i + 1 < argc)
      only = argv[++i];
    else if (!strcmp(argv[i], "--repeat") && i + 1 < argc)
      repeat = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--csv") && i + 1 < argc)
      csv_path = argv[++i];
    else if (argv[i][0] == '-') {
      fprintf(stderr,
              "usage: siconos_peer [--tolerance T] [--max-sweeps N] [--solvers a,b] [--repeat R] "
              "[--csv PATH] FILE...\n");
      return 2;
    } else {
      first_file = i;
      break;
    }
  }
  char own[64] = "";
  char *own_argv[1] = {own};
  if (first_file >= argc) { /* make bench: the quick case's problem of step 61 */
    record_quick(own, sizeof own);
    argv = own_argv;
    first_file = 0;
    argc = 1;
  }
  if (repeat < 1) repeat = 1;
  bench_csv csv = bench_csv_open(csv_path, "siconos_peer");
  for (int fi = first_file; fi < argc; fi++) {
    sf_contact_problem_file *f = NULL;
    sf_error err;
    if (sf_contact_problem_read(argv[fi], &f, &err) != SF_OK) {
      fprintf(stderr, "%s\n", err.message);
      return 4;
    }
    sf_contact_problem *p = sf_contact_problem_file_problem(f);
    const int nb = p->nbodies, nc = p->ncontacts;
    double *v0 = malloc(3 * (size_t)nb * sizeof(double));
    memcpy(v0, p->vx, (size_t)nb * sizeof(double));
    memcpy(v0 + nb, p->vy, (size_t)nb * sizeof(double));
    memcpy(v0 + 2 * nb, p->w, (size_t)nb * sizeof(double));
    double *rn0 = malloc((size_t)nc * sizeof(double)), *rt0 = malloc((size_t)nc * sizeof(double));
    memcpy(rn0, p->rn, (size_t)nc * sizeof(double));
    memcpy(rt0, p->rt, (size_t)nc * sizeof(double));
    double *rn = malloc((size_t)nc * sizeof(double)), *rt = malloc((size_t)nc * sizeof(double));
    sf_contact_residual start;
    set_state(p, v0, rn0, rt0);
    sf_contact_problem_residual(p, SF_LOCAL_COULOMB, 1, &start);
    printf("%s: %d bodies, %d contacts, warm-start residual %.3g (quad), %.3g (max)\n", argv[fi],
           nb, nc, start.quad, start.max);
    peer_problem pp[2] = {{0}, {0}};
    for (int s = 0; s < NSOLVERS; s++) {
      const peer_solver *ps = &solvers[s];
      if (only && !strstr(only, ps->name)) continue;
      peer_problem *q = &pp[ps->dim - 2];
      double tb = sf_wall_time();
      const bool fresh = !q->fc;
      if (fresh) *q = build(p, v0, ps->dim);
      const double t_build = sf_wall_time() - tb;
      if (fresh) { /* just assembled: u = W r + q must be siloflow's local velocity */
        double *x = calloc((size_t)ps->dim * nc, sizeof(double)),
               *u = malloc((size_t)ps->dim * nc * sizeof(double));
        for (int k = 0; k < nc; k++) {
          x[ps->dim * k] = rn0[k];
          x[ps->dim * k + 1] = rt0[k];
        }
        memcpy(u, q->q, (size_t)ps->dim * nc * sizeof(double));
        NM_gemv(1.0, q->W, x, 1.0, u);
        set_state(p, v0, rn0, rt0);
        double worst = 0.0, scale = 0.0;
        for (int k = 0; k < nc; k++) {
          sf_real un, ut;
          sf_contact_local_velocity(p, k, &un, &ut);
          un += p->bias[k];
          worst = fmax(worst, fmax(fabs(u[ps->dim * k] - un), fabs(u[ps->dim * k + 1] - ut)));
          scale = fmax(scale, fmax(fabs(un), fabs(ut)));
        }
        printf("  dimension %d: W r + q against siloflow's local velocity: %.2e of %.2e\n", ps->dim,
               worst, scale);
        free(x);
        free(u);
      }
      double *reaction = calloc((size_t)ps->dim * nc, sizeof(double)),
             *velocity = calloc((size_t)ps->dim * nc, sizeof(double));
      double best = INFINITY;
      int info = 0, iters = 0;
      double sic_err = NAN;
      for (int rep = 0; rep < repeat; rep++) {
        for (int k = 0; k < nc; k++) {
          reaction[ps->dim * k] = rn0[k];
          reaction[ps->dim * k + 1] = rt0[k];
          if (ps->dim == 3) reaction[3 * k + 2] = 0.0;
        }
        SolverOptions *so = solver_options_create(ps->id);
        so->iparam[SICONOS_IPARAM_MAX_ITER] = max_it;
        so->dparam[SICONOS_DPARAM_TOL] = tol;
        double t0 = sf_wall_time();
        info = ps->dim == 2 ? fc2d_driver(q->fc, reaction, velocity, so)
                            : fc3d_driver(q->fc, reaction, velocity, so);
        const double t = sf_wall_time() - t0;
        if (t < best) best = t;
        iters = so->iparam[SICONOS_IPARAM_ITER_DONE];
        sic_err = so->dparam[SICONOS_DPARAM_RESIDU];
        solver_options_delete(so);
      }
      for (int k = 0; k < nc; k++) {
        rn[k] = reaction[ps->dim * k];
        rt[k] = reaction[ps->dim * k + 1];
      }
      double r2 = 0.0;
      if (ps->dim == 3)
        for (int k = 0; k < nc; k++) r2 = fmax(r2, fabs(reaction[3 * k + 2]));
      sf_contact_residual reached;
      set_state(p, v0, rn, rt);
      sf_contact_problem_residual(p, SF_LOCAL_COULOMB, 1, &reached);
      free(reaction);
      free(velocity);
      if (!isfinite(reached.quad)) {
        printf("  %-12s info %d after %d iterations: no finite answer\n", ps->name, info, iters);
        continue;
      }
      /* siloflow to the same residual */
      double ours = INFINITY;
      sf_nlgs_stats st = {0};
      for (int rep = 0; rep < repeat; rep++) {
        double t = siloflow_to(p, v0, rn0, rt0, reached.quad, 200000, &st);
        if (t < ours) ours = t;
      }
      printf(
          "  %-12s info %d, %5d iterations, %.3f s (assembly %.2f s), Siconos error %.2e, "
          "residual %.3e (max %.2e)%s; siloflow NLGS to it: %d sweeps, %.3f s%s; time ratio "
          "%.2f\n",
          ps->name, info, iters, best, t_build, sic_err, reached.quad, reached.max,
          ps->dim == 3 && r2 > 0.0 ? " [r_t2 != 0]" : "", st.iterations, ours,
          st.converged ? "" : " (not reached)", best / ours);
      bench_csv_row(&csv, ps->name, "seconds", 1, nc, best, "s");
      bench_csv_row(&csv, ps->name, "iterations", 1, nc, iters, "1");
      bench_csv_row(&csv, ps->name, "residual", 1, nc, reached.quad, "1");
      bench_csv_row(&csv, ps->name, "siloflow_seconds", 1, nc, ours, "s");
      bench_csv_row(&csv, ps->name, "siloflow_sweeps", 1, nc, st.iterations, "1");
      fflush(stdout);
    }
    for (int d = 0; d < 2; d++)
      if (pp[d].fc) {
        /* the problem owns W, q, mu */
        frictionContactProblem_free(pp[d].fc);
      }
    free(v0);
    free(rn0);
    free(rt0);
    free(rn);
    free(rt);
    sf_contact_problem_file_destroy(&f);
  }
  bench_csv_close(&csv);
  if (own[0]) remove(own);
  return 0;
}
