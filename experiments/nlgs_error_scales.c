/* nlgs_error_scales.c — where the error of a capped NLGS solve sits (make bench; a diagnostic,
 * not a test).
 *
 * The reference silo (discrete-2d, 10000 disks, packing from the cache as in
 * discrete_reference) is opened and advanced `--steps` steps (default 60) at its own cap; the
 * contact problem of the next step is written to a temporary file and replayed:
 *   * with the warm start and caps 30, 500 (the built-in cap), 2000 and 10000 sweeps (those
 *     below the reference's count),
 *   * with the warm start and `--reference` sweeps (default 40000): the reference velocities,
 *   * from zero impulses (cold start) and `--reference` sweeps,
 * every solve with tolerance 0, so that it runs its full count. For each solve it prints the
 * relative velocity error against the reference in the kinetic-energy norm,
 *     err = sqrt( sum_b m_b |v_b - v_b^ref|^2 + I_b (w_b - w_b^ref)^2 ) / (same of v^ref),
 * and the fraction of err^2 that rigid motions of square clumps of disks (side s = 2, 5, 20,
 * 60 d, binned by the disk centres) capture: the kinetic-energy-orthogonal projection of the
 * error onto each clump's translation and rotation about its centre of mass. A fraction near
 * 1 means the error is a smooth, large-scale motion (what a coarse correction on clumps would
 * remove); near 0, an error at the scale of single disks. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "bench_silo.h"
#include "core/progress.h"
#include "siloflow/contact.h"

typedef struct solution {
  int n;
  double *vx, *vy, *w;
  double residual, seconds;
} solution;

/* Replays the recorded problem with `sweeps` sweeps (tolerance 0), from its warm start or cold. */
static solution replay(const char *path, int sweeps, bool cold) {
  sf_contact_problem_file *f = NULL;
  sf_error err;
  if (sf_contact_problem_read(path, &f, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    exit(1);
  }
  sf_contact_problem *p = sf_contact_problem_file_problem(f);
  if (cold)
    for (int k = 0; k < p->ncontacts; k++) p->rn[k] = p->rt[k] = 0;
  sf_nlgs_options o = sf_nlgs_default_options();
  o.tolerance = 0;
  o.max_iterations = sweeps;
  o.threads = 1;
  sf_nlgs_stats st;
  double t0 = sf_wall_time();
  sf_contact_solve(p, &o, &st);
  solution s = {.n = p->nbodies, .residual = st.residual, .seconds = sf_wall_time() - t0};
  s.vx = malloc((size_t)s.n * sizeof(double));
  s.vy = malloc((size_t)s.n * sizeof(double));
  s.w = malloc((size_t)s.n * sizeof(double));
  for (int b = 0; b < s.n; b++) s.vx[b] = p->vx[b], s.vy[b] = p->vy[b], s.w[b] = p->w[b];
  sf_contact_problem_file_destroy(&f);
  return s;
}

static void solution_free(solution *s) {
  free(s->vx);
  free(s->vy);
  free(s->w);
}

/* The masses and positions the projections need. */
typedef struct bodies {
  int n;
  double *x, *y, *m, *I;
} bodies;

/* Fraction of the error's kinetic energy captured by the rigid motions of clumps of side s. */
static double clump_fraction(const bodies *b, const solution *a, const solution *ref, double s,
                             double total) {
  double xmin = b->x[0], ymin = b->y[0], xmax = b->x[0], ymax = b->y[0];
  for (int i = 1; i < b->n; i++) {
    xmin = fmin(xmin, b->x[i]), xmax = fmax(xmax, b->x[i]);
    ymin = fmin(ymin, b->y[i]), ymax = fmax(ymax, b->y[i]);
  }
  int nx = (int)((xmax - xmin) / s) + 1, ny = (int)((ymax - ymin) / s) + 1;
  size_t nc = (size_t)nx * (size_t)ny;
  double *acc = calloc(7 * nc, sizeof(double)); /* M, Mx, My, Px, Py, Lz, J per clump */
  int *cl = malloc((size_t)b->n * sizeof(int));
  for (int i = 0; i < b->n; i++) {
    int cx = (int)((b->x[i] - xmin) / s), cy = (int)((b->y[i] - ymin) / s);
    cl[i] = cy * nx + cx;
    double *c = acc + 7 * (size_t)cl[i];
    c[0] += b->m[i], c[1] += b->m[i] * b->x[i], c[2] += b->m[i] * b->y[i];
  }
  for (size_t c = 0; c < nc; c++)
    if (acc[7 * c] > 0) acc[7 * c + 1] /= acc[7 * c], acc[7 * c + 2] /= acc[7 * c];
  for (int i = 0; i < b->n; i++) {
    double *c = acc + 7 * (size_t)cl[i];
    double xx = b->x[i] - c[1], yy = b->y[i] - c[2];
    double ex = a->vx[i] - ref->vx[i], ey = a->vy[i] - ref->vy[i], ew = a->w[i] - ref->w[i];
    c[3] += b->m[i] * ex, c[4] += b->m[i] * ey;
    c[5] += b->m[i] * (xx * ey - yy * ex) + b->I[i] * ew;
    c[6] += b->m[i] * (xx * xx + yy * yy) + b->I[i];
  }
  double captured = 0;
  for (size_t c = 0; c < nc; c++) {
    const double *q = acc + 7 * c;
    if (q[0] > 0) captured += (q[3] * q[3] + q[4] * q[4]) / q[0] + q[5] * q[5] / q[6];
  }
  free(acc);
  free(cl);
  return captured / total;
}

static void report(const char *label, const bodies *b, const solution *a, const solution *ref,
                   double d) {
  double e2 = 0, v2 = 0;
  for (int i = 0; i < b->n; i++) {
    double ex = a->vx[i] - ref->vx[i], ey = a->vy[i] - ref->vy[i], ew = a->w[i] - ref->w[i];
    e2 += b->m[i] * (ex * ex + ey * ey) + b->I[i] * ew * ew;
    v2 += b->m[i] * (ref->vx[i] * ref->vx[i] + ref->vy[i] * ref->vy[i]) +
          b->I[i] * ref->w[i] * ref->w[i];
  }
  printf(
      "  %-24s e_k %.2e, %6.1f s; velocity error %6.2f %%; captured by clumps of 2 / 5 / 20 / 60 "
      "d:",
      label, a->residual, a->seconds, 100 * sqrt(e2 / v2));
  const double side[] = {2, 5, 20, 60};
  for (int q = 0; q < 4; q++) printf(" %.2f", clump_fraction(b, a, ref, side[q] * d, e2));
  printf("\n");
}

int main(int argc, char **argv) {
  int steps = 60, ref_sweeps = 40000;
  for (int i = 1; i < argc; i++) {
    if (!strcmp(argv[i], "--steps") && i + 1 < argc)
      steps = atoi(argv[++i]);
    else if (!strcmp(argv[i], "--reference") && i + 1 < argc)
      ref_sweeps = atoi(argv[++i]);
    else {
      fprintf(stderr, "usage: nlgs_error_scales [--steps N] [--reference SWEEPS]\n");
      return 2;
    }
  }
  sf_silo_params p;
  sf_silo *s = bench_reference_after(steps, 0.0, &p);
  sf_silo_step_info si;
  char path[] = "/tmp/nlgs_error_scales_XXXXXX";
  int fd = mkstemp(path);
  if (fd < 0) {
    perror("mkstemp");
    return 1;
  }
  close(fd);
  sf_dem *world = sf_silo_world(s);
  sf_contact_problem_recorder recorder = {.path = path};
  sf_dem_set_problem_observer(world, sf_contact_problem_record_once, &recorder);
  sf_dem_bodies db = sf_dem_get_bodies(world);
  bodies b = {.n = db.n};
  b.x = malloc((size_t)b.n * sizeof(double));
  b.y = malloc((size_t)b.n * sizeof(double));
  b.m = malloc((size_t)b.n * sizeof(double));
  b.I = malloc((size_t)b.n * sizeof(double));
  for (int i = 0; i < b.n; i++)
    b.x[i] = db.x[i], b.y[i] = db.y[i], b.m[i] = db.m[i],
    b.I[i] = 0.5 * db.m[i] * db.r[i] * db.r[i];
  bench_step(s, &si);
  sf_dem_set_problem_observer(world, NULL, NULL);
  printf(
      "reference silo (10000 disks), contact problem of step %d after opening: %d contacts; errors "
      "against "
      "%d sweeps from the warm start (tolerance 0 everywhere, one thread)\n",
      steps + 1, si.dem.contacts, ref_sweeps);
  solution ref = replay(path, ref_sweeps, false);
  const int caps[] = {30, 500, 2000, 10000};
  for (int q = 0; q < 4 && caps[q] < ref_sweeps; q++) {
    solution a = replay(path, caps[q], false);
    char label[64];
    snprintf(label, sizeof label, "%d sweeps, warm", caps[q]);
    report(label, &b, &a, &ref, p.d);
    solution_free(&a);
  }
  solution cold = replay(path, ref_sweeps, true);
  char label[64];
  snprintf(label, sizeof label, "%d sweeps, cold", ref_sweeps);
  report(label, &b, &cold, &ref, p.d);
  printf("  (reference: e_k %.2e, %.1f s)\n", ref.residual, ref.seconds);
  solution_free(&cold);
  solution_free(&ref);
  remove(path);
  free(b.x), free(b.y), free(b.m), free(b.I);
  sf_silo_destroy(&s);
  return 0;
}
