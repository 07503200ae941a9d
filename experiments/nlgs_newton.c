/* nlgs_newton.c — a semismooth Newton solver with GMRES, tried on the reference silo's contact
 * problem against the NLGS (make bench; a diagnostic, not a test: docs/discrete.md, (h)).
 *
 * The reference silo (discrete-2d, 10000 disks, packing from the cache as in
 * discrete_reference; `--dt` sets another time step, whose packing is then deposited with it and
 * cached) is opened and advanced `--steps` steps (default 60) at its own cap; the contact problem
 * of the next step is recorded to a temporary file and solved twice (`--newton 0`: by the NLGS
 * only):
 *
 *   * by the library's NLGS from the warm start, tolerance 1e-4, up to 20000 sweeps (the peer);
 *   * by semismooth Newton on the Alart–Curnier function, from the warm start (or from `--pre`
 *     NLGS sweeps). With u = W r + q the local velocities (q: free velocities and bias) and
 *     rho_n = 1/W_nn, rho_t = 1/W_tt per contact,
 *         tau_n = r_n - rho_n (u_n + b),   tau_t = r_t - rho_t u_t,
 *         F_n = r_n - max(0, tau_n),       F_t = r_t - clamp(tau_t, -mu max(0, tau_n), +mu max(0,
 * tau_n)), F = 0 exactly at the Signorini–Coulomb solutions (F is the Jacobi form of the NLGS local
 *     map). Each Newton iteration classifies the contacts at the iterate (open: tau_n <= 0;
 *     sticking: |tau_t| < mu tau_n; sliding with s = sign tau_t otherwise) and solves the
 *     generalised Newton system, which for this F reduces to: open contacts r = 0; sliding
 *     contacts r_t = mu s r_n and u_n + b = 0; sticking contacts u_n + b = 0 and u_t = 0. The
 *     unknowns are the impulse corrections of the closed contacts (2 per sticking contact, 1 per
 *     sliding one); the matrix is the Delassus operator W = H^T M^-1 H restricted to them, rows
 *     scaled by rho (Jacobi), assembled as a GSL sparse matrix and solved by GSL's restarted
 *     GMRES to the relative residual `--forcing` (default 1e-2) or `--krylov` iterations
 *     (default 300; restart `--restart`, default 50; GSL does not say where in a cycle it
 *     stopped, so iterations are counted in whole cycles). A backtracking line search (Armijo,
 *     halving) on |F|^2 / 2 damps the step.
 *
 * Both are judged by the NLGS's own rule: the relative impulse change e_1 of one NLGS sweep
 * from the iterate (contact.h), <= 1e-4. The Newton iterations print the active set, the
 * GMRES iterations and relative residual reached, the step length, e_1 and the cumulated GMRES
 * iterations (each one sparse product with the assembled W, cheaper than an NLGS sweep) and
 * wall time; last, the NLGS sweeps and time to reach the Newton's last e_1 from the warm start. */
#define _POSIX_C_SOURCE 200809L
#include <gsl/gsl_blas.h>
#include <gsl/gsl_errno.h>
#include <gsl/gsl_splinalg.h>
#include <gsl/gsl_spmatrix.h>
#include <gsl/gsl_vector.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bench_silo.h"
#include "core/progress.h"
#include "siloflow/contact.h"

enum { OPEN, STICK, SLIDE_POS, SLIDE_NEG };

/* The recorded problem and the Newton solver's work arrays. */
typedef struct newton {
  sf_contact_problem_file *file;
  sf_contact_problem *p;
  int nb, nc;
  double *vfx, *vfy, *vfw;        /* free velocities */
  double *vx, *vy, *w;            /* body velocities of the last evaluation */
  double *un, *ut;                /* local velocities (u_n without the bias) */
  double *wnn, *wtt;              /* Delassus diagonal */
  double *mu;                     /* friction (0 everywhere with --frictionless) */
  double *rn, *rt;                /* the iterate */
  double *trn, *trt;              /* trial iterate of the line search */
  double *drn, *drt;              /* Newton direction */
  int *state, *offset;            /* per contact: OPEN ... SLIDE_NEG, first unknown */
  int *body_start, *body_contact; /* contacts of each body (CSR) */
} newton;

static void *xcalloc(size_t n, size_t size) {
  void *p = calloc(n ? n : 1, size);
  if (!p) {
    fprintf(stderr, "nlgs_newton: out of memory\n");
    exit(1);
  }
  return p;
}

static sf_contact_problem_file *read_problem(const char *path) {
  sf_contact_problem_file *f = NULL;
  sf_error err;
  if (sf_contact_problem_read(path, &f, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    exit(1);
  }
  return f;
}

static newton newton_create(const char *path, bool frictionless) {
  newton s = {.file = read_problem(path)};
  s.p = sf_contact_problem_file_problem(s.file);
  const sf_contact_problem *p = s.p;
  const int nb = s.nb = p->nbodies, nc = s.nc = p->ncontacts;
  double **body_arrays[] = {&s.vfx, &s.vfy, &s.vfw, &s.vx, &s.vy, &s.w};
  for (size_t a = 0; a < sizeof body_arrays / sizeof *body_arrays; a++)
    *body_arrays[a] = xcalloc((size_t)nb, sizeof(double));
  double **contact_arrays[] = {&s.un, &s.ut,  &s.wnn, &s.wtt, &s.mu, &s.rn,
                               &s.rt, &s.trn, &s.trt, &s.drn, &s.drt};
  for (size_t a = 0; a < sizeof contact_arrays / sizeof *contact_arrays; a++)
    *contact_arrays[a] = xcalloc((size_t)nc, sizeof(double));
  s.state = xcalloc((size_t)nc, sizeof(int));
  s.offset = xcalloc((size_t)nc, sizeof(int));
  s.body_start = xcalloc((size_t)nb + 1, sizeof(int));
  s.body_contact = xcalloc(2 * (size_t)nc, sizeof(int));
  for (int b = 0; b < nb; b++) s.vfx[b] = p->vx[b], s.vfy[b] = p->vy[b], s.vfw[b] = p->w[b];
  for (int k = 0; k < nc; k++) {
    const int i = p->body_i[k], j = p->body_j[k];
    s.wnn[k] = p->inv_m[i];
    s.wtt[k] = p->inv_m[i] + p->r[i] * p->r[i] * p->inv_I[i];
    if (j >= 0) {
      s.wnn[k] += p->inv_m[j];
      s.wtt[k] += p->inv_m[j] + p->r[j] * p->r[j] * p->inv_I[j];
    }
    s.rn[k] = p->rn[k], s.rt[k] = frictionless ? 0 : p->rt[k];
    s.mu[k] = frictionless ? 0 : p->mu[k];
    s.body_start[i + 1]++;
    if (j >= 0) s.body_start[j + 1]++;
  }
  for (int b = 0; b < nb; b++) s.body_start[b + 1] += s.body_start[b];
  int *fill = xcalloc((size_t)nb, sizeof(int));
  for (int k = 0; k < nc; k++) {
    const int i = p->body_i[k], j = p->body_j[k];
    s.body_contact[s.body_start[i] + fill[i]++] = k;
    if (j >= 0) s.body_contact[s.body_start[j] + fill[j]++] = k;
  }
  free(fill);
  return s;
}

static void newton_destroy(newton *s) {
  double *arrays[] = {s->vfx, s->vfy, s->vfw, s->vx, s->vy,  s->w,   s->un,  s->ut, s->wnn,
                      s->wtt, s->mu,  s->rn,  s->rt, s->trn, s->trt, s->drn, s->drt};
  for (size_t a = 0; a < sizeof arrays / sizeof *arrays; a++) free(arrays[a]);
  free(s->state);
  free(s->offset);
  free(s->body_start);
  free(s->body_contact);
  sf_contact_problem_file_destroy(&s->file);
}

/* Body velocities v = v_free + M^-1 H r and the local velocities u = H^T v. */
static void velocities(newton *s, const double *rn, const double *rt) {
  const sf_contact_problem *p = s->p;
  memcpy(s->vx, s->vfx, (size_t)s->nb * sizeof(double));
  memcpy(s->vy, s->vfy, (size_t)s->nb * sizeof(double));
  memcpy(s->w, s->vfw, (size_t)s->nb * sizeof(double));
  for (int k = 0; k < s->nc; k++) {
    const double nx = p->nx[k], ny = p->ny[k];
    const double px = rn[k] * nx - rt[k] * ny, py = rn[k] * ny + rt[k] * nx;
    const int i = p->body_i[k], j = p->body_j[k];
    s->vx[i] += p->inv_m[i] * px;
    s->vy[i] += p->inv_m[i] * py;
    s->w[i] -= p->r[i] * rt[k] * p->inv_I[i];
    if (j >= 0) {
      s->vx[j] -= p->inv_m[j] * px;
      s->vy[j] -= p->inv_m[j] * py;
      s->w[j] -= p->r[j] * rt[k] * p->inv_I[j];
    }
  }
  for (int k = 0; k < s->nc; k++) {
    const int i = p->body_i[k], j = p->body_j[k];
    double dvx = s->vx[i], dvy = s->vy[i], spin = p->r[i] * s->w[i];
    if (j >= 0) dvx -= s->vx[j], dvy -= s->vy[j], spin += p->r[j] * s->w[j];
    s->un[k] = dvx * p->nx[k] + dvy * p->ny[k];
    s->ut[k] = -dvx * p->ny[k] + dvy * p->nx[k] - spin;
  }
}

/* |F|^2 / 2 at (rn, rt); with `classify`, also the contacts' states at that point. */
static double merit(newton *s, const double *rn, const double *rt, bool classify) {
  const sf_contact_problem *p = s->p;
  velocities(s, rn, rt);
  double phi = 0;
  for (int k = 0; k < s->nc; k++) {
    const double tn = rn[k] - (s->un[k] + p->bias[k]) / s->wnn[k];
    const double tt = rt[k] - s->ut[k] / s->wtt[k];
    const double pn = tn > 0 ? tn : 0, bound = s->mu[k] * pn;
    const double pt = tt > bound ? bound : (tt < -bound ? -bound : tt);
    phi += 0.5 * ((rn[k] - pn) * (rn[k] - pn) + (rt[k] - pt) * (rt[k] - pt));
    if (classify)
      s->state[k] = tn <= 0 ? OPEN : fabs(tt) < bound ? STICK : tt > 0 ? SLIDE_POS : SLIDE_NEG;
  }
  return phi;
}

/* Numbers the unknowns of the closed contacts; returns their count. */
static int number_unknowns(newton *s, int counts[4]) {
  int n = 0;
  memset(counts, 0, 4 * sizeof(int));
  for (int k = 0; k < s->nc; k++) {
    s->offset[k] = n;
    counts[s->state[k]]++;
    n += s->state[k] == OPEN ? 0 : s->state[k] == STICK ? 2 : 1;
  }
  return n;
}

/* Row a (0: normal, 1: tangent) of contact k's velocity Jacobian on body b: (d/dvx, d/dvy, d/dw).
 */
static void jacobian_row(const sf_contact_problem *p, int k, int b, int a, double g[3]) {
  const double sign = p->body_i[k] == b ? 1.0 : -1.0;
  if (a == 0) {
    g[0] = sign * p->nx[k], g[1] = sign * p->ny[k], g[2] = 0;
  } else {
    g[0] = -sign * p->ny[k], g[1] = sign * p->nx[k], g[2] = -p->r[b];
  }
}

/* Column of contact l's unknown c as a combination of its (normal, tangent) impulses. */
static void unknown_column(const newton *s, int l, int c, double coef[2]) {
  const int st = s->state[l];
  if (st == STICK)
    coef[0] = c == 0, coef[1] = c == 1;
  else
    coef[0] = 1, coef[1] = (st == SLIDE_POS ? 1 : -1) * s->mu[l];
}

static int unknowns_of(const newton *s, int k) {
  return s->state[k] == OPEN ? 0 : s->state[k] == STICK ? 2 : 1;
}

/* The Newton matrix (rows scaled by rho), CSC. */
static gsl_spmatrix *assemble(const newton *s, int n) {
  const sf_contact_problem *p = s->p;
  gsl_spmatrix *T =
      gsl_spmatrix_alloc_nzmax((size_t)n, (size_t)n, 40 * (size_t)n, GSL_SPMATRIX_COO);
  for (int k = 0; k < s->nc; k++) {
    const int nk = unknowns_of(s, k);
    for (int a = 0; a < nk; a++) {
      const double rho = a == 0 ? 1 / s->wnn[k] : 1 / s->wtt[k];
      const int bodies[2] = {p->body_i[k], p->body_j[k]};
      for (int q = 0; q < 2; q++) {
        const int b = bodies[q];
        if (b < 0) continue;
        const double im[3] = {p->inv_m[b], p->inv_m[b], p->inv_I[b]};
        double gk[3];
        jacobian_row(p, k, b, a, gk);
        for (int e = s->body_start[b]; e < s->body_start[b + 1]; e++) {
          const int l = s->body_contact[e], nl = unknowns_of(s, l);
          double gl[2][3];
          jacobian_row(p, l, b, 0, gl[0]);
          jacobian_row(p, l, b, 1, gl[1]);
          const double wn =
              gk[0] * im[0] * gl[0][0] + gk[1] * im[1] * gl[0][1] + gk[2] * im[2] * gl[0][2];
          const double wt =
              gk[0] * im[0] * gl[1][0] + gk[1] * im[1] * gl[1][1] + gk[2] * im[2] * gl[1][2];
          for (int c = 0; c < nl; c++) {
            double coef[2];
            unknown_column(s, l, c, coef);
            const size_t row = (size_t)(s->offset[k] + a), col = (size_t)(s->offset[l] + c);
            double *entry = gsl_spmatrix_ptr(T, row, col);
            const double v = rho * (coef[0] * wn + coef[1] * wt);
            if (entry)
              *entry += v;
            else
              gsl_spmatrix_set(T, row, col, v);
          }
        }
      }
    }
  }
  gsl_spmatrix *A = gsl_spmatrix_compress(T, GSL_SPMATRIX_CSC);
  gsl_spmatrix_free(T);
  return A;
}

typedef struct newton_step {
  int unknowns, counts[4], krylov;
  double krylov_residual, alpha;
} newton_step;

/* One damped Newton iteration from s->rn, s->rt. */
static newton_step newton_iterate(newton *s, double forcing, int max_krylov, int restart) {
  const sf_contact_problem *p = s->p;
  newton_step out = {0};
  const double phi = merit(s, s->rn, s->rt, true);
  const int n = out.unknowns = number_unknowns(s, out.counts);
  /* The part of the direction the states fix: open contacts to zero, sliding ones to the edge. */
  for (int k = 0; k < s->nc; k++) {
    const int st = s->state[k];
    s->drn[k] = st == OPEN ? -s->rn[k] : 0;
    s->drt[k] = st == OPEN    ? -s->rt[k]
                : st == STICK ? 0
                              : (st == SLIDE_POS ? 1 : -1) * s->mu[k] * s->rn[k] - s->rt[k];
    s->trn[k] = s->rn[k] + s->drn[k], s->trt[k] = s->rt[k] + s->drt[k];
  }
  velocities(s, s->trn, s->trt);
  if (n == 0) { /* every contact open: the direction is fixed */
    out.alpha = 1;
    memcpy(s->rn, s->trn, (size_t)s->nc * sizeof(double));
    memcpy(s->rt, s->trt, (size_t)s->nc * sizeof(double));
    return out;
  }
  gsl_vector *rhs = gsl_vector_alloc((size_t)n), *z = gsl_vector_calloc((size_t)n);
  for (int k = 0; k < s->nc; k++) {
    const int o = s->offset[k];
    if (s->state[k] == OPEN) continue;
    gsl_vector_set(rhs, (size_t)o, -(s->un[k] + p->bias[k]) / s->wnn[k]);
    if (s->state[k] == STICK) gsl_vector_set(rhs, (size_t)o + 1, -s->ut[k] / s->wtt[k]);
  }
  gsl_spmatrix *A = assemble(s, n);
  gsl_splinalg_itersolve *gm =
      gsl_splinalg_itersolve_alloc(gsl_splinalg_itersolve_gmres, (size_t)n, (size_t)restart);
  const double bnorm = gsl_blas_dnrm2(rhs);
  int status = GSL_CONTINUE;
  out.krylov_residual = 1;
  while (status == GSL_CONTINUE && out.krylov < max_krylov && bnorm > 0) {
    status = gsl_splinalg_itersolve_iterate(A, rhs, forcing, z, gm);
    out.krylov += restart;
    out.krylov_residual = gsl_splinalg_itersolve_normr(gm) / bnorm;
  }
  for (int k = 0; k < s->nc; k++) {
    const int nk = unknowns_of(s, k);
    for (int c = 0; c < nk; c++) {
      double coef[2];
      unknown_column(s, k, c, coef);
      const double zc = gsl_vector_get(z, (size_t)(s->offset[k] + c));
      s->drn[k] += coef[0] * zc, s->drt[k] += coef[1] * zc;
    }
  }
  gsl_splinalg_itersolve_free(gm);
  gsl_spmatrix_free(A);
  gsl_vector_free(rhs);
  gsl_vector_free(z);
  out.alpha = 1;
  for (int ls = 0; ls < 12; ls++, out.alpha *= 0.5) {
    for (int k = 0; k < s->nc; k++)
      s->trn[k] = s->rn[k] + out.alpha * s->drn[k], s->trt[k] = s->rt[k] + out.alpha * s->drt[k];
    if (merit(s, s->trn, s->trt, false) <= (1 - 1e-4 * out.alpha) * phi) break;
  }
  memcpy(s->rn, s->trn, (size_t)s->nc * sizeof(double));
  memcpy(s->rt, s->trt, (size_t)s->nc * sizeof(double));
  return out;
}

/* The library's NLGS on `scratch` (a second copy of the recorded problem), started from the
 * recorded free velocities and from (rn, rt), or from the recorded warm start when rn is NULL;
 * with `tolerance` and `cap`. The solve's wall time in *seconds (when not NULL); its impulses
 * are left in scratch. */
static sf_nlgs_stats nlgs_solve(const newton *s, sf_contact_problem *scratch, sf_contact_law law,
                                const double *rn, const double *rt, double tolerance, int cap,
                                double *seconds) {
  const sf_contact_problem *p = s->p;
  const size_t nb = (size_t)s->nb * sizeof(double), nc = (size_t)s->nc * sizeof(double);
  memcpy(scratch->vx, p->vx, nb);
  memcpy(scratch->vy, p->vy, nb);
  memcpy(scratch->w, p->w, nb);
  memcpy(scratch->rn, rn ? rn : p->rn, nc);
  memcpy(scratch->rt, rn ? rt : p->rt, nc);
  sf_nlgs_options o = sf_nlgs_default_options();
  o.tolerance = tolerance;
  o.max_iterations = cap;
  o.law = law;
  sf_nlgs_stats st;
  const double t0 = sf_wall_time();
  sf_contact_solve(scratch, &o, &st);
  if (seconds) *seconds = sf_wall_time() - t0;
  return st;
}

/* e_k of one NLGS sweep from (rn, rt). */
static double nlgs_change(const newton *s, sf_contact_problem *scratch, sf_contact_law law,
                          const double *rn, const double *rt) {
  return nlgs_solve(s, scratch, law, rn, rt, 0, 1, NULL).residual;
}

/* Records the problem into path (a mkstemp template); returns the time step used. */
static double record_problem(int steps, double dt, char *path) {
  sf_silo_params p;
  sf_silo *s = bench_reference_after(steps, dt, &p);
  sf_silo_step_info si;
  const int fd = mkstemp(path);
  if (fd < 0) {
    perror("mkstemp");
    exit(1);
  }
  close(fd);
  sf_contact_problem_recorder recorder = {.path = path};
  sf_dem_set_problem_observer(sf_silo_world(s), sf_contact_problem_record_once, &recorder);
  bench_step(s, &si);
  sf_dem_set_problem_observer(sf_silo_world(s), NULL, NULL);
  sf_silo_destroy(&s);
  return p.dt;
}

int main(int argc, char **argv) {
  int steps = 60, iterations = 10, max_krylov = 300, restart = 50, pre = 0;
  double forcing = 1e-2, dt = 0.0;
  bool frictionless = false;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--steps") && i + 1 < argc)
      steps = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--newton") && i + 1 < argc)
      iterations = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--krylov") && i + 1 < argc)
      max_krylov = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--restart") && i + 1 < argc)
      restart = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--forcing") && i + 1 < argc)
      forcing = atof(argv[++i]);
    else if (!strcmp(argv[i], "--pre") && i + 1 < argc)
      pre = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--frictionless"))
      frictionless = true;
    else if (!strcmp(argv[i], "--dt") && i + 1 < argc)
      dt = atof(argv[++i]);
    else {
      fprintf(stderr,
              "usage: nlgs_newton [--steps N] [--newton N] [--krylov N] [--restart M] [--forcing "
              "ETA] [--pre SWEEPS] [--frictionless] [--dt SECONDS]\n");
      return 2;
    }
  }
  if (restart < 1 || max_krylov < 1) {
    fprintf(stderr, "nlgs_newton: --krylov and --restart must be >= 1\n");
    return 2;
  }
  char path[] = "/tmp/nlgs_newton_XXXXXX";
  const double p_dt = record_problem(steps, dt, path);
  newton s = newton_create(path, frictionless);
  sf_contact_problem_file *scratch_file = read_problem(path);
  sf_contact_problem *scratch = sf_contact_problem_file_problem(scratch_file);
  const sf_contact_law law = frictionless ? SF_LOCAL_FRICTIONLESS : SF_LOCAL_COULOMB;
  printf(
      "reference silo (10000 disks, dt = %g s), contact problem of step %d after opening: %d "
      "contacts; one thread%s\n",
      p_dt, steps + 1, s.nc,
      frictionless ? "; friction set to 0 (warm start: normal impulses only)" : "");
  double seconds;
  sf_nlgs_stats ref = nlgs_solve(&s, scratch, law, NULL, NULL, 1e-4, 20000, &seconds);
  printf("NLGS from the warm start to e_k <= 1e-4: %d sweeps, e_k %.2e, %.2f s%s\n", ref.iterations,
         ref.residual, seconds, ref.converged ? "" : " (not converged)");
  if (pre > 0) {
    sf_nlgs_stats st = nlgs_solve(&s, scratch, law, NULL, NULL, 0, pre, &seconds);
    memcpy(s.rn, scratch->rn, (size_t)s.nc * sizeof(double));
    memcpy(s.rt, scratch->rt, (size_t)s.nc * sizeof(double));
    printf("Newton starts from %d NLGS sweeps (e_k %.2e, %.2f s)\n", pre, st.residual, seconds);
  }
  printf("start: NLGS e_1 = %.3e\n", nlgs_change(&s, scratch, law, s.rn, s.rt));
  if (iterations > 0) {
    printf("Newton (forcing %g, at most %d GMRES iterations, restart %d):\n", forcing, max_krylov,
           restart);
    printf("%4s %6s %6s %6s %7s %8s %10s %8s %10s %8s %8s\n", "it", "open", "stick", "slide",
           "unknwn", "gmres", "gmres res", "alpha", "NLGS e_1", "sum gm", "wall s");
  }
  const double t0 = sf_wall_time();
  long total_krylov = 0;
  double last = 1;
  for (int it = 0; it < iterations; it++) {
    newton_step st = newton_iterate(&s, forcing, max_krylov, restart);
    total_krylov += st.krylov;
    const double e1 = nlgs_change(&s, scratch, law, s.rn, s.rt);
    printf("%4d %6d %6d %6d %7d %8d %10.2e %8.4f %10.3e %8ld %8.2f\n", it, st.counts[OPEN],
           st.counts[STICK], st.counts[SLIDE_POS] + st.counts[SLIDE_NEG], st.unknowns, st.krylov,
           st.krylov_residual, st.alpha, e1, total_krylov, sf_wall_time() - t0);
    fflush(stdout);
    last = e1;
    if (e1 <= 1e-4) break;
  }
  if (iterations > 0) {
    sf_nlgs_stats same = nlgs_solve(&s, scratch, law, NULL, NULL, last, 20000, &seconds);
    printf("NLGS from the warm start to the Newton's last e_1 = %.3e: %d sweeps, %.3f s\n", last,
           same.iterations, seconds);
  }
  unlink(path);
  sf_contact_problem_file_destroy(&scratch_file);
  newton_destroy(&s);
  return 0;
}
