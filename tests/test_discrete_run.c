/* test_discrete_run.c — the discrete silo and its driver: a small silo run writes the
 * outputs of docs/outputs.md with the extra solver keys; the disk count and mass stay constant
 * and the outlet crossings account for the disks that left; a run from the packing cache
 * equals one that deposited; an interrupted run resumed from checkpoint.h5 ends bit for
 * bit like an uninterrupted one. */
#define _POSIX_C_SOURCE 200809L
#include <dirent.h>
#include <hdf5.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "core/progress.h"
#include "io/rundir.h"
#include "io/summary.h"
#include "run/packing_cache.h"
#include "run/run_discrete.h"
#include "sf_test.h"
#include "siloflow/checkpoint.h"
#include "siloflow/csv.h"
#include "siloflow/silo_discrete.h"
#include "siloflow/table.h"
#include "siloflow/vtk.h"
#include "test_run_util.h"

/* A small silo: d = 2 mm, D = 6 d, L = 3 D, 500 disks (a column of about 5 D), a cap of 60
 * sweeps (these tests check the driver, not the accuracy of the flow). */
static void small_case(sf_case *c, int steps) {
  sf_case_defaults(c);
  snprintf(c->info.name, sizeof c->info.name, "discrete-test");
  c->model.kind = SF_MODEL_DISCRETE;
  c->model.dimension = SF_DIM_2D;
  c->material.d = 2e-3;
  c->orifice.D = 12e-3;
  c->geometry.L = 36e-3;
  c->orifice.y0 = 3.5 * 2.2e-3;
  c->geometry.g = 9.81;
  c->material.rho_p = 2500;
  c->material.dispersion = 0.2;
  c->material.friction_particle = 0.4;
  c->material.friction_wall = 0.5;
  c->material.restitution = 0.0;
  c->numerics.dt = 5e-4;
  c->numerics.theta = 0.5;
  c->numerics.particles = 500;
  c->numerics.steps = steps;
  c->numerics.nlgs_tolerance = 1e-4;
  c->numerics.nlgs_max_iterations = 60;
  c->numerics.seed = 3;
  c->output.field_interval = 0.05;
  c->output.surface_interval = 0.025;
  c->output.checkpoint_interval = 0;
  c->output.outlet_bins = 8;
  c->output.figures = false;
}

static sf_status run(const sf_case *c, const char *dir, bool resume, int64_t stop_at,
                     sf_error *err) {
  return trun_run(sf_run_discrete_until, c, dir, resume, stop_at, err);
}

static void use_test_cache(void) {
  setenv("SILOFLOW_CACHE", "discrete_test_cache", 1);
}

/* Runs c into a fresh dir and reads its summary.json (NULL, with a failed check, if either
 * fails). */
static cJSON *run_summary_expect(sf_test *t, const sf_case *c, const char *dir, sf_status expect) {
  sf_error err;
  sf_error_clear(&err);
  sf_status s = run(c, dir, false, -1, &err);
  if (s != SF_OK) fprintf(stderr, "%s\n", err.message);
  SF_CHECK_INT(t, s, expect);
  char path[512];
  snprintf(path, sizeof path, "%s/summary.json", dir);
  cJSON *j = NULL;
  SF_CHECK(t, sf_json_read_file(path, &j, NULL) == SF_OK);
  return j;
}

static cJSON *run_summary(sf_test *t, const sf_case *c, const char *dir) {
  return run_summary_expect(t, c, dir, SF_OK);
}

static double *read_array(const char *path, const char *name, size_t *n) {
  sf_checkpoint_reader *r = NULL;
  if (sf_checkpoint_open(&r, path, NULL) != SF_OK) return NULL;
  double *v = NULL;
  if (sf_checkpoint_length(r, name, n, NULL) == SF_OK) {
    v = malloc((*n + 1) * sizeof *v);
    if (sf_checkpoint_read_double(r, name, v, *n, NULL) != SF_OK) {
      free(v);
      v = NULL;
    }
  }
  sf_checkpoint_close(&r);
  return v;
}

/* Same array in two checkpoints, bit for bit. */
static bool same_array(const char *a, const char *b, const char *name) {
  size_t na = 0, nb = 0;
  double *x = read_array(a, name, &na), *y = read_array(b, name, &nb);
  bool same = x && y && na == nb && memcmp(x, y, na * sizeof *x) == 0;
  free(x);
  free(y);
  return same;
}

/* Area of the circular segment of depth h of a disk of radius r: (r^2 / 2)(a - sin a) with the
 * central angle a = 4 asin(sqrt(h / 2r)), by its series for small a (the overlaps with the walls
 * are nanometres to micrometres: r^2 acos(1 - h/r) - (r - h) sqrt(2 r h - h^2) would cancel to
 * nothing there). */
static double segment_area(double r, double h) {
  const double a = 4.0 * asin(sqrt(h / (2.0 * r)));
  const double a2 = a * a;
  const double a_minus_sin =
      a < 0.1 ? a * a2 / 6.0 * (1.0 - a2 / 20.0 * (1.0 - a2 / 42.0 * (1.0 - a2 / 72.0)))
              : a - sin(a);
  return 0.5 * r * r * a_minus_sin;
}

static void silo_run_writes_outputs(sf_test *t) {
  use_test_cache();
  sf_case c;
  small_case(&c, 200);
  cJSON *j =
      run_summary_expect(t, &c, "discrete_run_a", SF_ERR_NO_RESULT); /* 200 steps: no window */
  if (!j) return;
  SF_CHECK(t, strcmp(sf_json_string(j, "model"), "discrete") == 0);
  SF_CHECK_CLOSE(t, sf_json_number(j, "particles"), 500, 0);
  SF_CHECK_CLOSE(t, sf_json_number(j, "steps"), 200, 0);
  SF_CHECK_CLOSE(t, sf_json_number(j, "solver_tolerance"), 1e-4, 0);
  /* the time step in units of sqrt(d/g): 5e-4 s / sqrt(2e-3 m / 9.81 m/s^2) */
  SF_CHECK_CLOSE(t, sf_json_number(j, "dt_star"), 5e-4 / sqrt(2e-3 / 9.81), 1e-12);
  double it = sf_json_number(j, "mean_iterations"), hit = sf_json_number(j, "max_iterations_hit");
  SF_CHECK(t, it >= 1 && it <= 60);
  SF_CHECK(t, hit >= 0 && hit <= 200);
  SF_CHECK(t, sf_json_number(j, "mean_contacts") > 500);
  /* the mean final e_k against flow.csv's per-row maxima: each row's max is one of its steps'
   * e_k and bounds the others, so sum(row max) / steps <= mean <= max(row max); every step
   * converged means mean <= tolerance, every step capped means mean > tolerance */
  double mean_res = sf_json_number(j, "mean_final_residual");
  sf_table *flow = NULL;
  SF_CHECK(t, sf_table_read("discrete_run_a/flow.csv", &flow, NULL) == SF_OK);
  const double *row_max = flow ? sf_table_column(flow, "max_residual") : NULL;
  SF_CHECK(t, row_max != NULL);
  if (row_max) {
    double sum = 0.0, largest = 0.0;
    for (size_t q = 0; q < flow->nrows; q++) sum += row_max[q], largest = fmax(largest, row_max[q]);
    printf(
        "  mean final e_k %.3e; flow.csv rows: %zu, largest %.3e, sum / steps %.3e; %g of 200 "
        "steps capped\n",
        mean_res, flow->nrows, largest, sum / 200, hit);
    SF_CHECK(t, mean_res >= sum / 200 * (1 - 1e-12) && mean_res <= largest * (1 + 1e-12));
  }
  /* the true residual (contact.h) the same way: summary's mean and max against the rows' maxima;
   * it lies in (0, 2] for a step with contacts */
  const double *true_max = flow ? sf_table_column(flow, "max_true_residual") : NULL;
  SF_CHECK(t, true_max != NULL);
  if (true_max) {
    double sum = 0.0, largest = 0.0;
    for (size_t q = 0; q < flow->nrows; q++)
      sum += true_max[q], largest = fmax(largest, true_max[q]);
    const double mean_true = sf_json_number(j, "mean_true_residual");
    SF_CHECK(t, largest > 0.0 && largest <= 2.0);
    SF_CHECK(t, mean_true >= sum / 200 * (1 - 1e-12) && mean_true <= largest * (1 + 1e-12));
    SF_CHECK_CLOSE(t, sf_json_number(j, "max_true_residual"), largest, 0);
    SF_CHECK_CLOSE(t, sf_json_number(j, "mean_residual_checks"), 1, 0); /* once, after the last */
  }
  sf_table_destroy(&flow);
  if (hit == 0) SF_CHECK(t, mean_res <= 1e-4);
  if (hit == 200) SF_CHECK(t, mean_res > 1e-4);
  /* phi_b of a random 2D packing of disks of dispersion 0.2: 0.78 to 0.86 */
  double phi_b = sf_json_number(j, "phi_b");
  SF_CHECK(t, phi_b > 0.76 && phi_b < 0.87);
  /* 0.1 s of discharge: disks have left through the outlet */
  SF_CHECK(t, sf_json_number(j, "disks_out") > 5);
  SF_CHECK(t, sf_json_string(j, "status") != NULL);
  cJSON_Delete(j);
  struct stat st;
  SF_CHECK(t, stat("discrete_run_a/flow.csv", &st) == 0 && st.st_size > 100);
  SF_CHECK(t, stat("discrete_run_a/outlet.csv", &st) == 0);
  SF_CHECK(t, stat("discrete_run_a/particles.pvd", &st) == 0);
  SF_CHECK(t, stat("discrete_run_a/particles/particles_000001.vtp", &st) == 0);
  /* a run that ends without a result (these 200 steps) keeps its checkpoint, to be extended;
   * one with a result removes it (the shared sf_run_drop_checkpoint, tested by continuum_run) */
  SF_CHECK(t, stat("discrete_run_a/checkpoint.h5", &st) == 0);
  SF_CHECK(t, stat("discrete_run_a/fields/fields_steady.vti", &st) == 0 ||
                  stat("discrete_run_a/fields.pvd", &st) != 0);
}

/* The snapshots of a 400-step run (0.2 s: disks leave and are re-inserted; one every 0.05 s)
 * as ParaView and OVITO users read them: every file parses (sf_vtk_read); the particles carry
 * "id" = their index and keep it (the radius of each id is the same in every snapshot, after
 * re-insertions too) and their "force" is the sum of their chains' forces; the force chains
 * have one segment per contact with r_n > 0 (at the last
 * snapshot, the end of the run: the contacts of the final checkpoint) and the particles'
 * "contacts" add up to two per disk pair and one per wall contact; the coarse-grained fields
 * of the deposited packing (t = 0) hold the disks' area inside the silo (sum phi A = sum of
 * pi r^2 less the circular segments beyond the walls x = 0, x = L and the floor of the disks
 * that overlap them, to 1e-12; segment_area) with phi <= 1
 * (binning by centre, the old method, is printed for comparison), the stress is a symmetric
 * 9-component tensor, and surface.csv's fill heights hold the area inside the walls
 * (sum h_fill phi_b dx, strips of all heights). */
static void snapshots_carry_ids_forces_and_chains(sf_test *t) {
  use_test_cache();
  sf_case c;
  small_case(&c, 400);
  c.output.keep_checkpoint = true;
  sf_error err;
  sf_status st = run(&c, "discrete_run_snap", false, -1, &err);
  if (!trun_finished(st)) fprintf(stderr, "%s\n", err.message);
  SF_CHECK(t, trun_finished(st));
  cJSON *j = NULL;
  SF_CHECK(t, sf_json_read_file("discrete_run_snap/summary.json", &j, NULL) == SF_OK);
  const double phi_b = j ? sf_json_number(j, "phi_b") : NAN;
  const double reinserted = j ? sf_json_number(j, "reinserted") : NAN;
  cJSON_Delete(j);
  SF_CHECK(t, reinserted > 0);
  sf_pvd *pp = NULL, *pc = NULL, *pf = NULL;
  SF_CHECK(t, sf_pvd_open(&pp, "discrete_run_snap/particles.pvd", true, &err) == SF_OK);
  SF_CHECK(t, sf_pvd_open(&pc, "discrete_run_snap/force_chains.pvd", true, &err) == SF_OK);
  SF_CHECK(t, sf_pvd_open(&pf, "discrete_run_snap/fields.pvd", true, &err) == SF_OK);
  if (!pp || !pc || !pf) {
    sf_pvd_destroy(&pp);
    sf_pvd_destroy(&pc);
    sf_pvd_destroy(&pf);
    return;
  }
  const size_t ns = sf_pvd_count(pp);
  SF_CHECK_INT(t, ns, 5);
  SF_CHECK_INT(t, sf_pvd_count(pc), ns);
  SF_CHECK_INT(t, sf_pvd_count(pf), ns);
  double *radius0 = NULL;
  size_t n0 = 0;
  double disk_area = 0.0, below_floor = 0.0;
  int last_segments = -1;
  for (size_t i = 0; i < ns; i++) {
    char path[512];
    sf_vtk_dataset *dp = NULL, *dc = NULL, *df = NULL;
    snprintf(path, sizeof path, "discrete_run_snap/%s", sf_pvd_file(pp, i));
    SF_CHECK_INT(t, sf_vtk_read(path, &dp, &err), SF_OK);
    snprintf(path, sizeof path, "discrete_run_snap/%s", sf_pvd_file(pc, i));
    SF_CHECK_INT(t, sf_vtk_read(path, &dc, &err), SF_OK);
    snprintf(path, sizeof path, "discrete_run_snap/%s", sf_pvd_file(pf, i));
    SF_CHECK_INT(t, sf_vtk_read(path, &df, &err), SF_OK);
    SF_CHECK(t,
             sf_pvd_time(pp, i) == sf_pvd_time(pc, i) && sf_pvd_time(pp, i) == sf_pvd_time(pf, i));
    const sf_vtk_array *id = dp ? sf_vtk_dataset_array(dp, "id") : NULL,
                       *rad = dp ? sf_vtk_dataset_array(dp, "radius") : NULL,
                       *force = dp ? sf_vtk_dataset_array(dp, "force") : NULL,
                       *coord = dp ? sf_vtk_dataset_array(dp, "contacts") : NULL,
                       *spin = dp ? sf_vtk_dataset_array(dp, "spin") : NULL,
                       *vel = dp ? sf_vtk_dataset_array(dp, "velocity") : NULL;
    SF_CHECK(t, id && rad && force && coord && spin && vel);
    const sf_vtk_array *fn = dc ? sf_vtk_dataset_array(dc, "normal_force") : NULL,
                       *ft = dc ? sf_vtk_dataset_array(dc, "tangential_force") : NULL,
                       *idj = dc ? sf_vtk_dataset_array(dc, "id_j") : NULL,
                       *idi = dc ? sf_vtk_dataset_array(dc, "id_i") : NULL,
                       *fc = dc ? sf_vtk_dataset_array(dc, "force") : NULL;
    SF_CHECK(t, fn && ft && idj && idi && fc);
    /* every particle's force is the sum of its chains' forces (on i, minus on j) */
    if (force && idi && idj && fc && fc->components == 3) {
      double *sum = calloc(2 * force->ntuples + 2, sizeof *sum), worst = 0.0, scale = 0.0;
      for (size_t q = 0; sum && q < fc->ntuples; q++) {
        const size_t a = (size_t)idi->values[q];
        sum[2 * a] += fc->values[3 * q];
        sum[2 * a + 1] += fc->values[3 * q + 1];
        if (idj->values[q] >= 0) {
          const size_t b = (size_t)idj->values[q];
          sum[2 * b] -= fc->values[3 * q];
          sum[2 * b + 1] -= fc->values[3 * q + 1];
        }
        scale = fmax(scale, hypot(fc->values[3 * q], fc->values[3 * q + 1]));
      }
      for (size_t k = 0; sum && k < force->ntuples; k++)
        worst = fmax(worst, fabs(sum[2 * k] - force->values[3 * k]) +
                                fabs(sum[2 * k + 1] - force->values[3 * k + 1]));
      free(sum);
      SF_CHECK(t, worst <= 1e-12 * scale); /* the same sums, in another order */
    }
    if (id && rad && force && coord && fn && idj) {
      SF_CHECK_INT(t, id->ntuples, 500);
      SF_CHECK_INT(t, force->components, 3);
      int ids_ok = 0;
      for (size_t k = 0; k < id->ntuples; k++) ids_ok += id->values[k] == (double)k;
      SF_CHECK_INT(t, ids_ok, id->ntuples);
      if (!radius0) {
        n0 = rad->ntuples;
        radius0 = malloc(n0 * sizeof *radius0);
        if (radius0) memcpy(radius0, rad->values, n0 * sizeof *radius0);
      } else {
        SF_CHECK(t, rad->ntuples == n0 && memcmp(rad->values, radius0, n0 * sizeof *radius0) == 0);
      }
      /* contacts per disk: 2 per disk pair, 1 per wall contact */
      double coord_sum = 0.0, expect = 0.0;
      for (size_t k = 0; k < coord->ntuples; k++) coord_sum += coord->values[k];
      for (size_t k = 0; k < idj->ntuples; k++) expect += idj->values[k] >= 0 ? 2.0 : 1.0;
      SF_CHECK_CLOSE(t, coord_sum, expect, 0.0);
      double fmin_n = INFINITY;
      for (size_t k = 0; k < fn->ntuples; k++) fmin_n = fmin(fmin_n, fn->values[k]);
      SF_CHECK(t, fn->ntuples == 0 || fmin_n > 0.0);
      SF_CHECK_INT(t, dc->npoints, 2 * fn->ntuples);
      last_segments = (int)fn->ntuples;
    }
    const sf_vtk_array *phi = df ? sf_vtk_dataset_array(df, "phi") : NULL,
                       *stress = df ? sf_vtk_dataset_array(df, "stress") : NULL;
    SF_CHECK(t, phi && stress && stress->components == 9);
    if (phi && stress && stress->components == 9) {
      const double A = df->spacing[0] * df->spacing[1];
      double sum = 0.0, phi_max = 0.0, asym = 0.0, out_of_plane = 0.0;
      for (size_t k = 0; k < phi->ntuples; k++) {
        sum += phi->values[k] * A;
        phi_max = fmax(phi_max, phi->values[k]);
        const double *T = stress->values + 9 * k;
        asym = fmax(asym, fabs(T[1] - T[3]));
        out_of_plane =
            fmax(out_of_plane, fabs(T[2]) + fabs(T[5]) + fabs(T[6]) + fabs(T[7]) + fabs(T[8]));
      }
      SF_CHECK(t, phi_max <= 1.0 + 1e-9);
      SF_CHECK(t, asym == 0.0 && out_of_plane == 0.0);
      if (i == 0 && rad && dp) {
        /* binning by centre, for comparison */
        const int nx = df->extent[1], ny = df->extent[3];
        double *bin = calloc((size_t)nx * ny, sizeof *bin), bin_max = 0.0;
        double overlap = 0.0;
        for (size_t k = 0; k < rad->ntuples; k++) {
          const double rk = rad->values[k], xk = dp->points[3 * k], yk = dp->points[3 * k + 1];
          const double e[3] = {xk, c.geometry.L - xk, yk}; /* to the walls and the floor */
          disk_area += 3.14159265358979323846 * rk * rk;
          for (int w = 0; w < 3; w++)
            if (e[w] < rk) {
              disk_area -= segment_area(rk, rk - e[w]);
              if (w == 2) below_floor += segment_area(rk, rk - e[w]);
              overlap = fmax(overlap, rk - e[w]);
            }
          int ci = (int)floor(dp->points[3 * k] / df->spacing[0]),
              cj = (int)floor(dp->points[3 * k + 1] / df->spacing[1]);
          if (bin && ci >= 0 && cj >= 0 && ci < nx && cj < ny)
            bin[(size_t)cj * nx + ci] +=
                3.14159265358979323846 * rad->values[k] * rad->values[k] / A;
        }
        for (size_t k = 0; bin && k < (size_t)nx * ny; k++) bin_max = fmax(bin_max, bin[k]);
        free(bin);
        printf(
            "  deposited packing: sum phi A / area inside - 1 = %.2e (largest overlap with a "
            "wall %.2g d), max phi %.4f (binned by centre: %.4f)\n",
            sum / disk_area - 1.0, overlap / c.material.d, phi_max, bin_max);
        SF_CHECK_REL(t, sum, disk_area, 1e-12);
      }
    }
    sf_vtk_dataset_destroy(&dp);
    sf_vtk_dataset_destroy(&dc);
    sf_vtk_dataset_destroy(&df);
  }
  SF_CHECK_CLOSE(t, sf_pvd_time(pp, ns - 1), 0.2, 1e-12);
  sf_pvd_destroy(&pp);
  sf_pvd_destroy(&pc);
  sf_pvd_destroy(&pf);
  free(radius0);
  /* the last snapshot is the end of the run: its chains are the final active contacts */
  size_t nc = 0;
  double *rn = read_array("discrete_run_snap/checkpoint.h5", "contacts/rn", &nc);
  int active = 0;
  for (size_t q = 0; rn && q < nc; q++) active += rn[q] > 0.0;
  free(rn);
  printf("  last snapshot: %d force-chain segments, %d active contacts at the end\n", last_segments,
         active);
  SF_CHECK(t, active > 0 && last_segments == active);
  /* surface.csv at t = 0: the fill heights hold the disks' area */
  sf_table *surf = NULL;
  SF_CHECK(t, sf_table_read("discrete_run_snap/surface.csv", &surf, NULL) == SF_OK);
  const double *ts = surf ? sf_table_column(surf, "t") : NULL,
               *hf = surf ? sf_table_column(surf, "h_fill") : NULL,
               *h = surf ? sf_table_column(surf, "h") : NULL,
               *hd = surf ? sf_table_column(surf, "h_over_d") : NULL;
  SF_CHECK(t, ts && hf && h && hd);
  if (ts && hf && h && hd) {
    const double dx = c.geometry.L / 18; /* strips of d across L = 18 d */
    double fill_area = 0.0, hmin = INFINITY, hmax = 0.0;
    size_t rows0 = 0, times = 0;
    for (size_t r = 0; r < surf->nrows; r++) {
      if (r == 0 || ts[r] != ts[r - 1]) times++;
      SF_CHECK_CLOSE(t, hd[r], h[r] / c.material.d, 1e-12 * hd[r]);
      if (ts[r] != 0.0) continue;
      rows0++;
      fill_area += hf[r] * phi_b * dx;
      hmin = fmin(hmin, h[r]);
      hmax = fmax(hmax, h[r]);
    }
    printf("  surface.csv: %zu profiles; at t = 0 the top of the column is %.2f to %.2f d\n", times,
           hmin / c.material.d, hmax / c.material.d);
    SF_CHECK_INT(t, rows0, 18);
    SF_CHECK_INT(t, times, 9);                                  /* every 0.025 s over 0.2 s */
    SF_CHECK_REL(t, fill_area, disk_area + below_floor, 1e-12); /* strips of all y */
    SF_CHECK(t, hmin > 0.0 && hmax - hmin < 5.0 * c.material.d);
  }
  sf_table_destroy(&surf);
}

/* The second run reads the packing from the cache and must end exactly like the first, with
 * the same contact forces in its first snapshot. */
static void cached_packing_gives_the_same_run(sf_test *t) {
  use_test_cache();
  sf_case c;
  small_case(&c, 100);
  c.output.keep_checkpoint = true; /* the final states are compared */
  sf_error err;
  SF_CHECK(t, trun_finished(run(&c, "discrete_run_c1", false, -1, &err)));
  SF_CHECK(t, trun_finished(run(&c, "discrete_run_c2", false, -1, &err)));
  cJSON *j = NULL;
  SF_CHECK(t, sf_json_read_file("discrete_run_c2/summary.json", &j, NULL) == SF_OK);
  if (j) {
    cJSON *b = cJSON_GetObjectItem(j, "packing_from_cache");
    SF_CHECK(t, b && cJSON_IsTrue(b));
    cJSON_Delete(j);
  }
  SF_CHECK(t,
           same_array("discrete_run_c1/checkpoint.h5", "discrete_run_c2/checkpoint.h5", "disks/x"));
  SF_CHECK(
      t, same_array("discrete_run_c1/checkpoint.h5", "discrete_run_c2/checkpoint.h5", "disks/vy"));
  /* the snapshot at the opening has the packing's contacts in both runs (a world read from the
   * cache has taken no step: its force chains come from the warm-start list) */
  sf_vtk_dataset *a = NULL, *b = NULL;
  SF_CHECK(t, sf_vtk_read("discrete_run_c1/particles/force_chains_000000.vtp", &a, &err) == SF_OK);
  SF_CHECK(t, sf_vtk_read("discrete_run_c2/particles/force_chains_000000.vtp", &b, &err) == SF_OK);
  const sf_vtk_array *fa = a ? sf_vtk_dataset_array(a, "normal_force") : NULL,
                     *fb = b ? sf_vtk_dataset_array(b, "normal_force") : NULL;
  SF_CHECK(t, fa && fb && fa->ntuples > 500 && fa->ntuples == fb->ntuples &&
                  memcmp(fa->values, fb->values, fa->ntuples * sizeof(double)) == 0);
  sf_vtk_dataset_destroy(&a);
  sf_vtk_dataset_destroy(&b);
}

/* Overwrites the bytes of dataset "rng" of an HDF5 file in place with 0x80 (an MT19937 index
 * far out of range, words over 32 bits): a valid file whose checksums HDF5 recomputes, so only
 * the reader's own checks can refuse it. */
static bool corrupt_rng(const char *path) {
  hid_t f = H5Fopen(path, H5F_ACC_RDWR, H5P_DEFAULT);
  if (f < 0) return false;
  hid_t ds = H5Dopen2(f, "rng", H5P_DEFAULT);
  hid_t space = ds < 0 ? -1 : H5Dget_space(ds);
  hssize_t n = space < 0 ? -1 : H5Sget_simple_extent_npoints(space);
  bool ok = false;
  if (n > 0) {
    unsigned char *bytes = malloc((size_t)n);
    if (bytes) {
      memset(bytes, 0x80, (size_t)n);
      ok = H5Dwrite(ds, H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, bytes) >= 0;
      free(bytes);
    }
  }
  if (space >= 0) H5Sclose(space);
  if (ds >= 0) H5Dclose(ds);
  return H5Fclose(f) >= 0 && ok;
}

static bool packing_from_cache(const char *dir) {
  char path[512];
  snprintf(path, sizeof path, "%s/summary.json", dir);
  cJSON *j = NULL;
  if (sf_json_read_file(path, &j, NULL) != SF_OK) return false;
  cJSON *b = cJSON_GetObjectItem(j, "packing_from_cache");
  bool yes = b && cJSON_IsTrue(b);
  cJSON_Delete(j);
  return yes;
}

/* A checkpoint whose RNG state is corrupt is refused (SF_ERR_IO, the file named) instead of
 * handing the state to GSL (SIGSEGV); a packing-cache entry with the same fault is discarded
 * and deposited again, and the rebuilt entry serves the next run. */
static void corrupt_rng_state_is_refused(sf_test *t) {
  setenv("SILOFLOW_CACHE", "corrupt_cache", 1);
  /* a fresh start: the driver alone leaves no marker of a run directory */
  SF_CHECK(t, system("rm -rf corrupt_cache discrete_run_k1 discrete_run_k2 discrete_run_k3") == 0);
  sf_case c;
  small_case(&c, 40);
  sf_error err;
  sf_status s = run(&c, "discrete_run_k1", false, 20, &err);
  if (s != SF_ERR_INTERRUPTED) printf("  first segment: %s\n", err.message);
  SF_CHECK_INT(t, s, SF_ERR_INTERRUPTED);
  SF_CHECK(t, corrupt_rng("discrete_run_k1/checkpoint.h5"));
  s = run(&c, "discrete_run_k1", true, -1, &err);
  SF_CHECK_INT(t, s, SF_ERR_IO);
  if (s != SF_OK) printf("  resume: %s\n", err.message);
  SF_CHECK(t, s == SF_OK || strstr(err.message, "discrete_run_k1/checkpoint.h5") != NULL);
  /* the cache entry of this case */
  char entry[1024] = "";
  DIR *d = opendir("corrupt_cache");
  for (struct dirent *e; d && (e = readdir(d));)
    if (strncmp(e->d_name, "packing-", 8) == 0)
      snprintf(entry, sizeof entry, "corrupt_cache/%s", e->d_name);
  if (d) closedir(d);
  SF_CHECK(t, entry[0] && corrupt_rng(entry));
  s = run(&c, "discrete_run_k2", false, -1, &err);
  if (!trun_finished(s)) printf("  run with the corrupt cache entry: %s\n", err.message);
  SF_CHECK(t, trun_finished(s));
  SF_CHECK(t, !packing_from_cache("discrete_run_k2"));
  SF_CHECK(t, trun_finished(run(&c, "discrete_run_k3", false, -1, &err)));
  SF_CHECK(t, packing_from_cache("discrete_run_k3"));
}

/* Interrupt at step 120 of 240 (as SIGTERM would), resume: the final state, the flow rows
 * and the accumulated outlet sums are bit-identical to an uninterrupted run. */
static void resume_is_bit_identical(sf_test *t) {
  use_test_cache();
  sf_case c;
  small_case(&c, 240);
  c.output.keep_checkpoint = true; /* the final states are compared */
  sf_error err;
  SF_CHECK(t, trun_finished(run(&c, "discrete_run_full", false, -1, &err)));
  sf_status s = run(&c, "discrete_run_part", false, 120, &err);
  SF_CHECK(t, s == SF_ERR_INTERRUPTED);
  /* the wall time of the first segment, kept in the checkpoint */
  double wall_first = NAN;
  sf_checkpoint_reader *cr = NULL;
  if (sf_checkpoint_open(&cr, "discrete_run_part/checkpoint.h5", NULL) == SF_OK) {
    if (sf_checkpoint_get_double(cr, "wall_seconds", &wall_first, NULL) != SF_OK) wall_first = NAN;
    sf_checkpoint_close(&cr);
  }
  SF_CHECK(t, wall_first > 0.0);
  double t0 = sf_wall_time();
  s = run(&c, "discrete_run_part", true, -1, &err);
  double wall_second = sf_wall_time() - t0;
  if (!trun_finished(s)) fprintf(stderr, "%s\n", err.message);
  SF_CHECK(t, trun_finished(s));
  /* summary.json's wall_seconds is the whole run's: both segments (the second measured here
   * around the call, so slightly longer than the run's own count of it). Counting the second
   * alone, as before, fails the lower bound: both segments are 120 steps. */
  cJSON *j = NULL;
  SF_CHECK(t, sf_json_read_file("discrete_run_part/summary.json", &j, NULL) == SF_OK);
  double wall = j ? sf_json_number(j, "wall_seconds") : NAN;
  printf("  resumed run: wall_seconds %.3f s = %.3f s before the stop + at most %.3f s after\n",
         wall, wall_first, wall_second);
  SF_CHECK(t, wall >= wall_first + 0.5 * wall_second && wall <= wall_first + wall_second);
  /* the mean final e_k covers both segments: the same bits as the uninterrupted run's */
  cJSON *full = NULL;
  SF_CHECK(t, sf_json_read_file("discrete_run_full/summary.json", &full, NULL) == SF_OK);
  if (j && full) {
    const double ra = sf_json_number(full, "mean_final_residual"),
                 rb = sf_json_number(j, "mean_final_residual");
    SF_CHECK(t, ra > 0.0 && ra == rb);
  }
  cJSON_Delete(full);
  cJSON_Delete(j);
  const char *a = "discrete_run_full/checkpoint.h5", *b = "discrete_run_part/checkpoint.h5";
  SF_CHECK(t, same_array(a, b, "disks/x"));
  SF_CHECK(t, same_array(a, b, "disks/y"));
  SF_CHECK(t, same_array(a, b, "disks/w"));
  SF_CHECK(t, same_array(a, b, "contacts/rn"));
  SF_CHECK(t, same_array(a, b, "flow_rows"));
  SF_CHECK(t, same_array(a, b, "outlet/sums"));
  SF_CHECK(t, same_array(a, b, "fields/sums"));
  /* the outputs written in both segments: the free-surface rows (kept in the checkpoint and
   * surface.csv written again from them), the collections and the last snapshot (t = 0.1 s,
   * written after the resume at 0.06 s) */
  SF_CHECK(t, same_array(a, b, "surface_rows"));
  static const char *const files[] = {"surface.csv",
                                      "fields.pvd",
                                      "particles.pvd",
                                      "force_chains.pvd",
                                      "fields/fields_000002.vti",
                                      "particles/particles_000002.vtp",
                                      "particles/force_chains_000002.vtp"};
  for (size_t k = 0; k < sizeof files / sizeof files[0]; k++) {
    char pa[256], pb[256];
    snprintf(pa, sizeof pa, "discrete_run_full/%s", files[k]);
    snprintf(pb, sizeof pb, "discrete_run_part/%s", files[k]);
    bool same = trun_same_file(pa, pb);
    if (!same) fprintf(stderr, "  %s differs after the resume\n", files[k]);
    SF_CHECK(t, same);
  }
}

/* An outlet of 2.5 d (D = 5 mm, L = 15 mm, 150 disks) arches almost at once: the run
 * ends early with status "clogged" and SF_OK (a result, not a failure), after no disk has
 * crossed for max(0.5 s, 20 sqrt(D/g)) = 0.5 s. */
static void narrow_outlet_clogs(sf_test *t) {
  use_test_cache();
  sf_case c;
  small_case(&c, 6000);
  c.orifice.D = 5e-3;
  c.geometry.L = 15e-3;
  c.numerics.particles = 150;
  c.numerics.nlgs_max_iterations = 40;
  c.output.field_interval = 0.0;
  cJSON *j = run_summary(t, &c, "discrete_run_clog");
  if (!j) return;
  const char *status = sf_json_string(j, "status");
  printf("  narrow outlet: status %s after %g steps, %g disks out\n", status ? status : "(none)",
         sf_json_number(j, "steps"), sf_json_number(j, "disks_out"));
  SF_CHECK(t, status && strcmp(status, "clogged") == 0);
  SF_CHECK(t, sf_json_number(j, "steps") < 6000);
  cJSON_Delete(j);
}

/* A run in which no disk reaches the outlet line (here: two steps after the opening) has no
 * outlet profile and no flow rate. It keeps its outputs: summary.json is written with a status
 * saying that no steady discharge was found, the flow-rate figure is drawn and the profile
 * figures are left out (before, gnuplot's "x range is invalid" on the all-NaN profile ended
 * the run without a summary). It is not a success: the run returns SF_ERR_NO_RESULT (exit
 * status 3, docs/outputs.md), as the sweep runner counts it. */
static void run_without_outflow_writes_its_summary(sf_test *t) {
  use_test_cache();
  sf_case c;
  small_case(&c, 2);
  c.output.figures = true;
  cJSON *j = run_summary_expect(t, &c, "discrete_run_no_outflow", SF_ERR_NO_RESULT);
  if (!j) return;
  const char *status = sf_json_string(j, "status");
  printf("  no outflow: status '%s', %g disks out\n", status ? status : "(none)",
         sf_json_number(j, "disks_out"));
  SF_CHECK(t, status && strncmp(status, "no steady discharge: ", 21) == 0);
  SF_CHECK(t, isnan(sf_json_number(j, "mass_flow_rate")));
  SF_CHECK(t, sf_json_number(j, "disks_out") == 0.0);
  SF_CHECK(t, isnan(sf_json_number(j, "u_mean")));
  struct stat st;
  SF_CHECK(t, stat("discrete_run_no_outflow/figures/flow_rate.dat", &st) == 0);
  SF_CHECK(t, stat("discrete_run_no_outflow/figures/outlet_velocity.png", &st) != 0);
  cJSON_Delete(j);
}

/* Re-insertion puts a disk back on top of the *column*: the disks still falling from earlier
 * re-insertions are not a floor to stack on. Under the former rule a re-inserted disk was put
 * above every disk under it, falling ones included; at a high re-insertion rate each new disk
 * then landed on the previous one still in the air and the rain of re-inserted disks climbed
 * (about 0.16 m/s in the 5100-disk D = 10 d sweep run) until it reached the top of the walls:
 * exit 3, "the column has dilated unexpectedly", with the column itself 0.14 m lower.
 * Here a 1000-disk D = 10 d silo (L = 3 D, a column of about 3.4 D) discharges for 0.5 s
 * (about 400 re-insertions). Checked for every re-inserted disk: it touches no disk; its top
 * is at most 1.5 d above the highest disk that carries load (a contact with r_n > 0 in the
 * step: a disk laid on the column is at most d_M + 0.05 d = 1.15 d above its support, the
 * fall-back for a width covered by falling disks took the lowest of 64 places: measured
 * 1.13 d); and at most 4 d above the top h0 of the settled packing (the flowing column
 * dilates and heaps by a few d: measured 1.95 d). The former rule fails here: after 292
 * re-insertions, up to 13.6 d above h0 and 15.2 d above the highest loaded disk, exit 3 at
 * step 746 (the disk would have been above the walls). */
static void reinserted_disks_land_on_the_column(sf_test *t) {
  use_test_cache();
  sf_case c;
  small_case(&c, 1000);
  c.orifice.D = 20e-3;
  c.geometry.L = 60e-3;
  c.numerics.particles = 1000;
  sf_silo_params p = sf_silo_params_from_case(&c);
  p.threads = 1;
  sf_silo *s = NULL;
  sf_error err;
  SF_CHECK(t, sf_silo_create(&p, &s, &err) == SF_OK);
  if (!s) return;
  char cache[4096];
  sf_deposit_info di;
  SF_CHECK(t, sf_packing_cache_dir(cache, sizeof cache, &err) == SF_OK);
  sf_status st = sf_silo_deposit(s, cache, NULL, &di, &err);
  SF_CHECK(t, st == SF_OK);
  if (st != SF_OK) {
    sf_silo_destroy(&s);
    return;
  }
  const sf_silo_layout *g = sf_silo_get_layout(s);
  const double h0 = di.column_height, d = p.d;
  sf_dem_bodies b = sf_dem_get_bodies(sf_silo_world(s));
  sf_real *xb = malloc((size_t)b.n * sizeof *xb);
  char *loaded = malloc((size_t)b.n);
  int reinserted = 0, overlaps = 0;
  double highest = -1e9, above_load = -1e9;
  sf_silo_open(s);
  for (int step = 0; step < c.numerics.steps && xb && loaded; step++) {
    memcpy(xb, b.x, (size_t)b.n * sizeof *xb);
    sf_silo_step_info si;
    st = sf_silo_step(s, &si, &err);
    if (st != SF_OK) {
      fprintf(stderr, "step %d: %s\n", step, err.message);
      break;
    }
    if (si.reinserted == 0) continue;
    sf_dem_contacts cc = sf_dem_get_contacts(sf_silo_world(s));
    memset(loaded, 0, (size_t)b.n);
    for (int q = 0; q < cc.n; q++)
      if (cc.rn[q] > 0.0) {
        loaded[cc.body_i[q]] = 1;
        if (cc.body_j[q] >= 0) loaded[cc.body_j[q]] = 1;
      }
    double top = 0.0;
    for (int q = 0; q < b.n; q++)
      if (loaded[q] && b.x[q] < g->silo->L && !(xb[q] > g->silo->L + g->d_M && b.x[q] < g->silo->L))
        top = fmax(top, b.y[q] + b.r[q]);
    for (int k = 0; k < b.n; k++) {
      if (!(xb[k] > g->silo->L + g->d_M && b.x[k] < g->silo->L)) continue; /* not re-inserted now */
      reinserted++;
      highest = fmax(highest, (b.y[k] + b.r[k] - h0) / d);
      above_load = fmax(above_load, (b.y[k] + b.r[k] - top) / d);
      for (int q = 0; q < b.n; q++) {
        double dx = b.x[q] - b.x[k], dy = b.y[q] - b.y[k];
        if (q != k && dx * dx + dy * dy < (b.r[q] + b.r[k]) * (b.r[q] + b.r[k])) overlaps++;
      }
    }
  }
  printf(
      "  re-insertion: %d disks re-inserted, the highest %.2f d above the settled top (%.4f m) "
      "and %.2f d above the highest loaded disk, %d overlaps\n",
      reinserted, highest, h0, above_load, overlaps);
  SF_CHECK(t, st == SF_OK);
  SF_CHECK(t, reinserted >= 200);
  SF_CHECK(t, above_load <= 1.5);
  SF_CHECK(t, highest <= 4.0);
  SF_CHECK(t, overlaps == 0);
  free(xb);
  free(loaded);
  sf_silo_destroy(&s);
}

/* A run long enough for a steady window (the small silo, D = 6 d, 500 disks, 3000 steps = 1.5 s;
 * measured window [0.47, 1.39] s) gets the continuum's streamline and stagnant-zone analysis
 * (flow_field.h): summary.json's stagnant_threshold is 1 % of the coverage-weighted mean outlet
 * speed, recomputed here from outlet.csv (sum phi speed / sum phi; 1e-12 relative: the CSV keeps
 * the shortest exact digits, so only the order of the sums differs); stagnant.csv has one row
 * per field column (cells of size d across L = 18 d) with heights inside the silo. */
static void steady_run_has_a_stagnant_zone(sf_test *t) {
  use_test_cache();
  sf_case c;
  small_case(&c, 3000);
  c.output.field_interval = 0.0;
  sf_error err;
  cJSON *j = run_summary(t, &c, "discrete_run_steady");
  if (!j) return;
  const char *status = sf_json_string(j, "status");
  printf("  steady run: status %s, stagnant threshold %g m/s\n", status ? status : "(none)",
         sf_json_number(j, "stagnant_threshold"));
  SF_CHECK(t, status && strcmp(status, "ok") == 0);
  double threshold = sf_json_number(j, "stagnant_threshold"), column_top = 0.0;
  cJSON_Delete(j);
  sf_table *out = NULL, *st = NULL;
  SF_CHECK(t, sf_table_read("discrete_run_steady/outlet.csv", &out, &err) == SF_OK);
  SF_CHECK(t, sf_table_read("discrete_run_steady/stagnant.csv", &st, &err) == SF_OK);
  if (out) {
    const double *phi = sf_table_column(out, "phi"), *speed = sf_table_column(out, "speed");
    double ps = 0.0, p = 0.0;
    for (size_t k = 0; phi && speed && k < out->nrows; k++) {
      ps += phi[k] * speed[k];
      p += phi[k];
    }
    SF_CHECK(t, p > 0.0);
    SF_CHECK_REL(t, threshold, 0.01 * ps / p, 1e-12);
  }
  if (st) {
    const double *x = sf_table_column(st, "x"), *h = sf_table_column(st, "h_stagnant");
    SF_CHECK_INT(t, (int)st->nrows, 18);
    /* the largest disks' area over L: the column height at phi = 1 (the real one is ~1 / phi_b
     * = 1.2 x more) */
    column_top = c.numerics.particles * 3.14159 * 1.1e-3 * 1.1e-3 / c.geometry.L;
    for (size_t k = 0; x && h && k < st->nrows; k++) {
      SF_CHECK_CLOSE(t, x[k], (k + 0.5) * 2e-3, 1e-12);
      SF_CHECK(t, h[k] >= 0.0 && h[k] <= 2.0 * column_top);
    }
  }
  sf_table_destroy(&out);
  sf_table_destroy(&st);
  /* the mean fields over the steady window: phi <= 1 everywhere (exact disk areas; with the
   * disks binned by their centre the mean reached 1.60 in this run, 0.90 with the exact areas) */
  sf_vtk_dataset *f = NULL;
  SF_CHECK(t, sf_vtk_read("discrete_run_steady/fields/fields_steady.vti", &f, &err) == SF_OK);
  const sf_vtk_array *phi = f ? sf_vtk_dataset_array(f, "phi") : NULL;
  SF_CHECK(t, phi != NULL);
  double phi_max = 0.0;
  for (size_t k = 0; phi && k < phi->ntuples; k++) phi_max = fmax(phi_max, phi->values[k]);
  printf("  mean fields: max phi %.4f\n", phi_max);
  SF_CHECK(t, phi_max > 0.5 && phi_max <= 1.0);
  sf_vtk_dataset_destroy(&f);
}

/* A run that blows up (dt = 3 ms: disks leaving the outlet soon move a diameter per step)
 * saves the state before the failed step in checkpoint.h5, bit for bit the state of the same
 * run stopped at that step, and --resume with a smaller dt continues from it. */
static int64_t checkpoint_step(const char *path) {
  sf_checkpoint_reader *r = NULL;
  int64_t step = -1;
  if (sf_checkpoint_open(&r, path, NULL) == SF_OK)
    sf_checkpoint_get_int64(r, "run_step", &step, NULL);
  sf_checkpoint_close(&r);
  return step;
}

static void blow_up_keeps_the_last_good_state(sf_test *t) {
  use_test_cache();
  sf_case c;
  small_case(&c, 400);
  c.numerics.dt = 3e-3;
  sf_error err;
  sf_status s = run(&c, "discrete_run_blowup", false, -1, &err);
  printf("  blow-up: %s\n", err.message);
  SF_CHECK(t, s == SF_ERR_NUMERIC);
  SF_CHECK(t, strstr(err.message, "is in checkpoint.h5") != NULL);
  const int64_t k = checkpoint_step("discrete_run_blowup/checkpoint.h5");
  SF_CHECK(t, k > 0 && k < 400);
  if (!(k > 0 && k < 400)) return;
  s = run(&c, "discrete_run_blowup_ref", false, k, &err);
  SF_CHECK(t, s == SF_ERR_INTERRUPTED);
  const char *names[] = {"disks/x",     "disks/y",   "disks/vx",    "disks/vy",   "disks/w",
                         "contacts/rn", "flow_rows", "outlet/sums", "fields/sums"};
  for (size_t q = 0; q < sizeof names / sizeof names[0]; q++) {
    bool same = same_array("discrete_run_blowup/checkpoint.h5",
                           "discrete_run_blowup_ref/checkpoint.h5", names[q]);
    if (!same) printf("  %s differs from the run stopped at step %lld\n", names[q], (long long)k);
    SF_CHECK(t, same);
  }
  /* the resumed run reaches its end; 400 short steps find no steady discharge, which is the
   * "no result" status with every output written (docs/outputs.md), not a failure */
  c.numerics.dt = 1e-3;
  s = run(&c, "discrete_run_blowup", true, -1, &err);
  if (s != SF_OK && s != SF_ERR_NO_RESULT) printf("  resume with dt = 1 ms: %s\n", err.message);
  SF_CHECK(t, s == SF_OK || s == SF_ERR_NO_RESULT);
  SF_CHECK(t, access("discrete_run_blowup/summary.json", F_OK) == 0);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(silo_run_writes_outputs),
      SF_TEST_ENTRY(snapshots_carry_ids_forces_and_chains),
      SF_TEST_ENTRY(cached_packing_gives_the_same_run),
      SF_TEST_ENTRY(resume_is_bit_identical),
      SF_TEST_ENTRY(corrupt_rng_state_is_refused),
      SF_TEST_ENTRY(narrow_outlet_clogs),
      SF_TEST_ENTRY(run_without_outflow_writes_its_summary),
      SF_TEST_ENTRY(reinserted_disks_land_on_the_column),
      SF_TEST_ENTRY(steady_run_has_a_stagnant_zone),
      SF_TEST_ENTRY(blow_up_keeps_the_last_good_state),
  };
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
