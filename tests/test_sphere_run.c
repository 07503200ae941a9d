/* test_sphere_run.c — the driver of the 3D sphere silo (run_spheres.h): a run writes flow.csv,
 * summary.json, the particle dumps and the diagnostics (slab fields, outlet profiles, surface),
 * and they agree with each other; a run from the packing
 * cache equals one that deposited; an interrupted run resumed from checkpoint.h5 ends bit for
 * bit like an uninterrupted one; a window smaller than the spheres clogs; the built-in quick
 * case finds a steady flow rate that is the slope of its own cumulative mass. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "io/rundir.h"
#include "io/summary.h"
#include "run/run_spheres.h"
#include "sf_test.h"
#include "siloflow/checkpoint.h"
#include "siloflow/csv.h"
#include "siloflow/table.h"
#include "siloflow/vtk.h"
#include "test_run_util.h"

static const double pi = 3.14159265358979323846;

/* A small thin silo: 300 spheres of d = 1.129 mm in L = 12 mm, W = 3.5 mm (a column of about
 * 10 mm), window D = 5 mm at y0 = 2 mm, a cap of 60 sweeps (these tests check the driver, not
 * the accuracy of the flow). */
static void small_case(sf_case *c, int steps) {
  sf_case_defaults(c);
  snprintf(c->info.name, sizeof c->info.name, "sphere-test");
  c->model.kind = SF_MODEL_DISCRETE;
  c->model.dimension = SF_DIM_3D;
  c->geometry.L = 12e-3;
  c->geometry.W = 3.5e-3;
  c->geometry.H = 40e-3;
  c->geometry.g = 9.81;
  c->orifice.D = 5e-3;
  c->orifice.y0 = 2e-3;
  c->material.d = 1.129e-3;
  c->material.dispersion = 0.2;
  c->material.rho_p = 2500;
  c->material.friction_particle = 0.4;
  c->material.friction_wall = 0.5;
  c->numerics.dt = 2e-4;
  c->numerics.theta = 1.0;
  c->numerics.particles = 300;
  c->numerics.steps = steps;
  c->numerics.nlgs_residual = 1e-3;
  c->numerics.nlgs_max_iterations = 60;
  c->numerics.threads = 1;
  c->numerics.seed = 3;
  c->output.particle_interval = 0.02;
  c->output.field_interval = 0.02;
  c->output.surface_interval = 0.02;
  c->output.checkpoint_interval = 0;
  c->output.figures = false;
}

static sf_status run(const sf_case *c, const char *dir, bool resume, int64_t stop_at,
                     sf_error *err) {
  return trun_run(sf_run_spheres_until, c, dir, resume, stop_at, err);
}

static cJSON *summary(const char *dir) {
  char path[512];
  snprintf(path, sizeof path, "%s/summary.json", dir);
  cJSON *j = NULL;
  return sf_json_read_file(path, &j, NULL) == SF_OK ? j : NULL;
}

static sf_table *flow_table(const char *dir) {
  char path[512];
  snprintf(path, sizeof path, "%s/flow.csv", dir);
  sf_table *tb = NULL;
  return sf_table_read(path, &tb, NULL) == SF_OK ? tb : NULL;
}

static void diagnostics_are_consistent(sf_test *t);

/* Equal spheres (dispersion 0): every row's mass out is spheres out times the mass rho pi d^3
 * / 6 of one sphere, to the round-off of that many additions; Q_i is the difference quotient
 * of consecutive rows; the last row's counts are summary.json's; the dumps carry id, radius,
 * velocity and a 3-component spin for every sphere, listed in particles.pvd. */
static void run_outputs_agree(sf_test *t) {
  setenv("SILOFLOW_CACHE", "sphere_cache_outputs", 1);
  sf_case c;
  small_case(&c, 200);
  c.material.dispersion = 0.0;
  sf_error err;
  sf_status s = run(&c, "sphere_run_outputs", false, -1, &err);
  if (!trun_finished(s)) fprintf(stderr, "%s\n", err.message);
  SF_CHECK(t, trun_finished(s));
  const double d = c.material.d, m = c.material.rho_p * pi / 6.0 * d * d * d;
  sf_table *tb = flow_table("sphere_run_outputs");
  SF_CHECK(t, tb != NULL);
  if (!tb) return;
  const double *tt = sf_table_column_exact(tb, "t"), *mo = sf_table_column_exact(tb, "mass_out"),
               *qi = sf_table_column_exact(tb, "Q_i"),
               *no = sf_table_column_exact(tb, "spheres_out"),
               *sw = sf_table_column_exact(tb, "mean_sweeps");
  SF_CHECK(t, tt && mo && qi && no && sw);
  const size_t n = tb->nrows;
  SF_CHECK_INT(t, (long long)n, 10); /* a row every 20 steps */
  int bad = 0;
  for (size_t k = 0; tt && mo && qi && no && sw && k < n; k++) {
    const double expect = no[k] * m, tol = (no[k] + 1.0) * 2.3e-16 * expect;
    if (!(fabs(mo[k] - expect) <= tol)) bad++;
    const double t0 = k > 0 ? tt[k - 1] : 0.0, m0 = k > 0 ? mo[k - 1] : 0.0;
    if (!(fabs(qi[k] - (mo[k] - m0) / (tt[k] - t0)) <= 1e-12 * fabs(qi[k]) + 1e-300)) bad++;
    if (!(sw[k] >= 1.0 && sw[k] <= 60.0)) bad++;
  }
  SF_CHECK_INT(t, bad, 0);
  cJSON *j = summary("sphere_run_outputs");
  SF_CHECK(t, j != NULL);
  if (j && mo && no) {
    printf("  %g spheres out, %g kg, phi_b = %g\n", no[n - 1], mo[n - 1],
           sf_json_number(j, "phi_b"));
    SF_CHECK(t, no[n - 1] > 0);
    SF_CHECK(t, sf_json_number(j, "mass_out") == mo[n - 1]);
    SF_CHECK(t, sf_json_number(j, "spheres_out") == no[n - 1]);
    SF_CHECK(t, sf_json_number(j, "reinserted") == no[n - 1]);
    SF_CHECK(t, sf_json_number(j, "steps") == 200);
    SF_CHECK(t, sf_json_number(j, "dimension") == 3);
    /* random packings of equal spheres between walls three diameters apart: 0.5 – 0.64 */
    const double phi_b = sf_json_number(j, "phi_b");
    SF_CHECK(t, phi_b > 0.45 && phi_b < 0.64);
  }
  cJSON_Delete(j);
  sf_table_destroy(&tb);
  /* dumps at t = 0, 0.02 and 0.04 s */
  sf_vtk_dataset *v = NULL;
  SF_CHECK(t, sf_vtk_read("sphere_run_outputs/particles/particles_000002.vtp", &v, &err) == SF_OK);
  if (v) {
    SF_CHECK_INT(t, (long long)v->npoints, 300);
    const sf_vtk_array *id = sf_vtk_dataset_array(v, "id"), *r = sf_vtk_dataset_array(v, "radius"),
                       *vel = sf_vtk_dataset_array(v, "velocity"),
                       *spin = sf_vtk_dataset_array(v, "spin");
    SF_CHECK(t, id && r && vel && spin && vel->components == 3 && spin->components == 3);
    int wrong = 0;
    for (size_t k = 0; id && r && k < 300; k++)
      wrong += id->values[k] != (double)k || r->values[k] != 0.5 * d;
    SF_CHECK_INT(t, wrong, 0);
    sf_vtk_dataset_destroy(&v);
  }
  sf_pvd *pvd = NULL;
  SF_CHECK(t, sf_pvd_open(&pvd, "sphere_run_outputs/particles.pvd", true, &err) == SF_OK);
  if (pvd) {
    SF_CHECK_INT(t, (long long)sf_pvd_count(pvd), 3);
    SF_CHECK(t, sf_pvd_count(pvd) == 3 && fabs(sf_pvd_time(pvd, 2) - 0.04) < 1e-12);
    sf_pvd_destroy(&pvd);
  }
  diagnostics_are_consistent(t);
}

/* The diagnostics of the equal-sphere run of run_outputs_agree (dispersion 0, no steady window:
 * the means are over the whole run):
 *   * fields.pvd lists fields/fields_N.vti at t = 0, 0.02, 0.04 s, each with phi, velocity (3
 *     components), speed, p and stress (9 components) per slab (_mid, _front, _avg);
 *   * phi <= 1 in every cell of every slab (the spheres hardly overlap: the solver's overlaps
 *     are far below a cell's volume);
 *   * the whole-thickness phi integrated over the grid equals the spheres' volume / W (the
 *     spheres of the dump at the same time) to round-off, less at most the volume of the
 *     spheres that reach out of the grid's box;
 *   * the outlet bins' rates plus the rate outside the bins times the run's length give the
 *     mass out (every crossing counted once; the window sums add exactly over [0, T]), and the
 *     (y, z) map sums to the profile;
 *   * surface.csv holds a profile per 0.02 s, round(L/d) strips each, heights within the
 *     walls. */
static void diagnostics_are_consistent(sf_test *t) {
  sf_error err;
  cJSON *j = summary("sphere_run_outputs");
  SF_CHECK(t, j != NULL);
  if (!j) return;
  sf_pvd *pvd = NULL;
  SF_CHECK(t, sf_pvd_open(&pvd, "sphere_run_outputs/fields.pvd", true, &err) == SF_OK);
  if (pvd) {
    SF_CHECK_INT(t, (long long)sf_pvd_count(pvd), 3);
    sf_pvd_destroy(&pvd);
  }
  sf_vtk_dataset *f = NULL, *p = NULL;
  SF_CHECK(t, sf_vtk_read("sphere_run_outputs/fields/fields_000002.vti", &f, &err) == SF_OK);
  SF_CHECK(t, sf_vtk_read("sphere_run_outputs/particles/particles_000002.vtp", &p, &err) == SF_OK);
  if (f && p) {
    const int nx = f->extent[1] - f->extent[0], ny = f->extent[3] - f->extent[2];
    const double dx = f->spacing[0], dy = f->spacing[1], W = 3.5e-3, d = 1.129e-3;
    static const char *const slabs[] = {"mid", "front", "avg"};
    int above = 0;
    for (int k = 0; k < 3; k++) {
      char name[4][32];
      snprintf(name[0], 32, "phi_%s", slabs[k]);
      snprintf(name[1], 32, "velocity_%s", slabs[k]);
      snprintf(name[2], 32, "stress_%s", slabs[k]);
      snprintf(name[3], 32, "p_%s", slabs[k]);
      const sf_vtk_array *phi = sf_vtk_dataset_array(f, name[0]),
                         *vel = sf_vtk_dataset_array(f, name[1]),
                         *st = sf_vtk_dataset_array(f, name[2]),
                         *pr = sf_vtk_dataset_array(f, name[3]);
      SF_CHECK(t, phi && vel && st && pr && vel->components == 3 && st->components == 9);
      for (int c = 0; phi && c < nx * ny; c++) above += !(phi->values[c] <= 1.0);
    }
    SF_CHECK_INT(t, above, 0);
    SF_CHECK(t, nx == 11 && fabs(dx - 12e-3 / 11) < 1e-15);
    const sf_vtk_array *phi = sf_vtk_dataset_array(f, "phi_avg"),
                       *r = sf_vtk_dataset_array(p, "radius");
    if (phi && r) {
      double integral = 0.0, volume = 0.0, reaching_out = 0.0;
      for (int c = 0; c < nx * ny; c++) integral += phi->values[c] * dx * dy;
      const double X = nx * dx, Y = ny * dy;
      for (size_t k = 0; k < p->npoints; k++) {
        const double *x = p->points + 3 * k, rk = r->values[k], v = 4.0 / 3.0 * pi * rk * rk * rk;
        volume += v;
        /* how far it reaches out of the box: by more than 0.01 d, all of it counted; a sphere
         * pressed into a wall (an overlap of the solver) loses at most three caps that high */
        const double e = fmax(fmax(fmax(rk - x[0], x[0] + rk - X), fmax(rk - x[1], x[1] + rk - Y)),
                              fmax(rk - x[2], x[2] + rk - W));
        if (e > 0.01 * d)
          reaching_out += v;
        else if (e > 0.0)
          reaching_out += 3.0 * pi * e * e * (3.0 * rk - e) / 3.0;
      }
      printf(
          "  integral of phi_avg %.6g m^2, spheres' volume / W %.6g m^2 (%.3g of it reaching "
          "out of the grid)\n",
          integral, volume / W, reaching_out / W);
      SF_CHECK(t, integral <= volume / W * (1.0 + 1e-12));
      SF_CHECK(t, integral >= (volume - reaching_out) / W * (1.0 - 1e-12));
      SF_CHECK(t, reaching_out < 0.1 * volume);
    }
  }
  sf_vtk_dataset_destroy(&f);
  sf_vtk_dataset_destroy(&p);
  /* outlet: bins' rate + outside = mass out / T over the whole run */
  sf_table *op = NULL, *om = NULL, *sf = NULL;
  SF_CHECK(t, sf_table_read("sphere_run_outputs/outlet_profile.csv", &op, &err) == SF_OK);
  SF_CHECK(t, sf_table_read("sphere_run_outputs/outlet_map.csv", &om, &err) == SF_OK);
  SF_CHECK(t, sf_table_read("sphere_run_outputs/surface.csv", &sf, &err) == SF_OK);
  if (op && om) {
    const double D = 5e-3, W = 3.5e-3, T = 200 * 2e-4;
    const double *fl = sf_table_column_exact(op, "flux"), *fm = sf_table_column_exact(om, "flux");
    SF_CHECK(t, fl && fm && op->nrows == 20 && om->nrows == 60);
    double sum = 0.0, sum_map = 0.0;
    for (size_t k = 0; fl && k < op->nrows; k++) sum += fl[k] * (D / 20) * W;
    for (size_t k = 0; fm && k < om->nrows; k++) sum_map += fm[k] * (D / 20) * (W / 3);
    const double outside = sf_json_number(j, "outlet_mass_flow_rate_outside_bins");
    const double mass = sf_json_number(j, "mass_out");
    printf("  outlet bins %.6g kg/s + outside %.3g kg/s, mass out / T %.6g kg/s\n", sum, outside,
           mass / T);
    SF_CHECK(t, mass > 0 && fabs((sum + outside) * T - mass) <= 1e-12 * mass);
    SF_CHECK(t, fabs(sum_map - sum) <= 1e-12 * sum);
    SF_CHECK(t, fabs(sf_json_number(j, "outlet_mass_flow_rate") - sum) <= 1e-12 * sum);
  }
  if (sf) {
    const double *h = sf_table_column_exact(sf, "h"), *tt = sf_table_column_exact(sf, "t");
    SF_CHECK(t, h && tt && sf->nrows == 3 * 11);
    int bad = 0;
    for (size_t k = 0; h && k < sf->nrows; k++) bad += !(h[k] >= 0.0 && h[k] <= 40e-3);
    SF_CHECK_INT(t, bad, 0);
    SF_CHECK(t, tt && fabs(tt[sf->nrows - 1] - 0.04) < 1e-12);
  }
  sf_table_destroy(&op);
  sf_table_destroy(&om);
  sf_table_destroy(&sf);
  cJSON_Delete(j);
}

/* The second run of a case reads its deposit from the cache: the same state after the same
 * steps, bit for bit, and the same flow.csv, surface profiles and field snapshot at the
 * opening. */
static void cached_packing_gives_the_same_run(sf_test *t) {
  setenv("SILOFLOW_CACHE", "sphere_cache_hit", 1);
  SF_CHECK(t, system("rm -rf sphere_cache_hit") == 0);
  sf_case c;
  small_case(&c, 60);
  sf_error err;
  SF_CHECK(t, trun_finished(run(&c, "sphere_run_miss", false, -1, &err)));
  SF_CHECK(t, trun_finished(run(&c, "sphere_run_hit", false, -1, &err)));
  cJSON *a = summary("sphere_run_miss"), *b = summary("sphere_run_hit");
  SF_CHECK(t, a && b);
  if (a && b) {
    SF_CHECK(t, cJSON_IsFalse(cJSON_GetObjectItem(a, "packing_from_cache")));
    SF_CHECK(t, cJSON_IsTrue(cJSON_GetObjectItem(b, "packing_from_cache")));
    const char *ha = sf_json_string(a, "state_hash"), *hb = sf_json_string(b, "state_hash");
    SF_CHECK(t, ha && hb && strcmp(ha, hb) == 0);
    SF_CHECK(t, sf_json_number(a, "phi_b") == sf_json_number(b, "phi_b"));
    SF_CHECK(t, sf_json_number(a, "deposition_steps") == sf_json_number(b, "deposition_steps"));
  }
  cJSON_Delete(a);
  cJSON_Delete(b);
  SF_CHECK(t, trun_same_file("sphere_run_miss/flow.csv", "sphere_run_hit/flow.csv"));
  SF_CHECK(t, trun_same_file("sphere_run_miss/particles/particles_000000.vtp",
                             "sphere_run_hit/particles/particles_000000.vtp"));
  /* the outputs at the opening use the warm-start list, which the cache keeps: the same */
  SF_CHECK(t, trun_same_file("sphere_run_miss/surface.csv", "sphere_run_hit/surface.csv"));
  SF_CHECK(t, trun_same_file("sphere_run_miss/fields/fields_000000.vti",
                             "sphere_run_hit/fields/fields_000000.vti"));
}

/* Interrupted at step 150 of 300 (as SIGTERM would: checkpoint.h5, SF_ERR_INTERRUPTED); the
 * checkpoint refused to a case it does not belong to (SF_ERR_IO); then resumed: flow.csv,
 * particles.pvd, the last dump and the summary's numbers are byte for byte those of the
 * uninterrupted run. */
static void resume_is_bit_identical(sf_test *t) {
  setenv("SILOFLOW_CACHE", "sphere_cache_resume", 1);
  sf_case c;
  small_case(&c, 300);
  sf_error err;
  SF_CHECK(t, trun_finished(run(&c, "sphere_run_full", false, -1, &err)));
  sf_status s = run(&c, "sphere_run_part", false, 150, &err);
  SF_CHECK_INT(t, s, SF_ERR_INTERRUPTED);
  /* spheres out by the stop: the test needs re-insertions after it (they draw from the RNG) */
  int64_t out_at_stop = -1;
  sf_checkpoint_reader *cr = NULL;
  if (sf_checkpoint_open(&cr, "sphere_run_part/checkpoint.h5", NULL) == SF_OK) {
    if (sf_checkpoint_get_int64(cr, "silo_spheres_out", &out_at_stop, NULL) != SF_OK)
      out_at_stop = -1;
    sf_checkpoint_close(&cr);
  }
  SF_CHECK(t, out_at_stop >= 0);
  /* the checkpoint of another case (one sphere more, another time step) is refused, the file
   * named, and left as it was */
  sf_case other = c;
  other.numerics.particles = 301;
  s = run(&other, "sphere_run_part", true, -1, &err);
  SF_CHECK_INT(t, s, SF_ERR_IO);
  SF_CHECK(t, s == SF_OK || strstr(err.message, "sphere_run_part/checkpoint.h5") != NULL);
  other = c;
  other.numerics.dt = 1e-4;
  s = run(&other, "sphere_run_part", true, -1, &err);
  SF_CHECK_INT(t, s, SF_ERR_IO);
  SF_CHECK(t, s == SF_OK || strstr(err.message, "run_dt") != NULL);
  s = run(&c, "sphere_run_part", true, -1, &err);
  if (!trun_finished(s)) fprintf(stderr, "%s\n", err.message);
  SF_CHECK(t, trun_finished(s));
  /* the dumps at t = 0.04 and 0.06 s (steps 200, 300) are written after the resume */
  static const char *const files[] = {"flow.csv",
                                      "particles.pvd",
                                      "particles/particles_000002.vtp",
                                      "particles/particles_000003.vtp",
                                      "fields.pvd",
                                      "fields/fields_000002.vti",
                                      "fields/fields_000003.vti",
                                      "fields/fields_steady.vti",
                                      "surface.csv",
                                      "outlet_profile.csv",
                                      "outlet_map.csv"};
  for (size_t k = 0; k < sizeof files / sizeof files[0]; k++) {
    char pa[256], pb[256];
    snprintf(pa, sizeof pa, "sphere_run_full/%s", files[k]);
    snprintf(pb, sizeof pb, "sphere_run_part/%s", files[k]);
    bool same = trun_same_file(pa, pb);
    if (!same) fprintf(stderr, "  %s differs after the resume\n", files[k]);
    SF_CHECK(t, same);
  }
  cJSON *a = summary("sphere_run_full"), *b = summary("sphere_run_part");
  SF_CHECK(t, a && b);
  static const char *const numbers[] = {
      "mass_out",          "spheres_out",        "steps",
      "mean_iterations",   "max_iterations_hit", "mean_true_residual",
      "max_true_residual", "mean_contacts",      "phi_b"};
  for (size_t k = 0; a && b && k < sizeof numbers / sizeof numbers[0]; k++) {
    const double x = sf_json_number(a, numbers[k]), y = sf_json_number(b, numbers[k]);
    if (!(x == y)) fprintf(stderr, "  summary %s: %.17g then %.17g\n", numbers[k], x, y);
    SF_CHECK(t, x == y);
  }
  if (a && b) {
    const char *ha = sf_json_string(a, "state_hash"), *hb = sf_json_string(b, "state_hash");
    SF_CHECK(t, ha && hb && strcmp(ha, hb) == 0);
    SF_CHECK(t, sf_json_number(b, "wall_seconds") > 0.0);
    printf("  %lld spheres out by the stop at step 150, %g by step 300\n", (long long)out_at_stop,
           sf_json_number(b, "spheres_out"));
    SF_CHECK(t, sf_json_number(b, "spheres_out") > (double)out_at_stop);
  }
  cJSON_Delete(a);
  cJSON_Delete(b);
}

/* A window lower than the smallest sphere (D = 0.8 d (1 - dispersion/2)) lets nothing out:
 * the run stops with status "clogged" and SF_OK (a result) once no sphere has left for
 * max(0.5 s, 20 sqrt(D/g)) = 0.5 s, i.e. after 2501 steps of 0.2 ms, not at its 5000. */
static void small_window_clogs(sf_test *t) {
  setenv("SILOFLOW_CACHE", "sphere_cache_clog", 1);
  sf_case c;
  small_case(&c, 5000);
  c.orifice.D = 0.8 * c.material.d * 0.9;
  c.numerics.nlgs_max_iterations = 30;
  c.output.particle_interval = 0.0;
  sf_error err;
  sf_status s = run(&c, "sphere_run_clog", false, -1, &err);
  if (s != SF_OK) fprintf(stderr, "%s\n", err.message);
  SF_CHECK_INT(t, s, SF_OK);
  cJSON *j = summary("sphere_run_clog");
  SF_CHECK(t, j != NULL);
  if (!j) return;
  const char *status = sf_json_string(j, "status");
  printf("  window D = %g m: status %s after %g steps\n", c.orifice.D, status ? status : "(none)",
         sf_json_number(j, "steps"));
  SF_CHECK(t, status && strcmp(status, "clogged") == 0);
  SF_CHECK(t, sf_json_number(j, "steps") == 2501);
  SF_CHECK(t, sf_json_number(j, "spheres_out") == 0);
  cJSON_Delete(j);
}

/* The built-in quick case: a steady window is found, and its Q is the least-squares slope of
 * flow.csv's cumulative mass over the rows inside that window (computed here, centred, in
 * another order of summation than steady.c's prefix sums: 1e-9 relative), with Q_A = Q / (rho_p
 * phi_b sqrt(g W^5)) and Q_hb = Q / (rho_p phi_b sqrt(g) W D^1.5) from the summary's phi_b. */
static void quick_case_rate_is_the_slope(sf_test *t) {
  setenv("SILOFLOW_CACHE", "sphere_cache_quick", 1);
  sf_case c;
  sf_error err;
  SF_CHECK(t, sf_case_load(&c, "discrete-3d-thin-quick", &err) == SF_OK);
  c.numerics.threads = 1;
  sf_status s = run(&c, "sphere_run_quick", false, -1, &err);
  if (s != SF_OK) fprintf(stderr, "%s\n", err.message);
  SF_CHECK_INT(t, s, SF_OK);
  cJSON *j = summary("sphere_run_quick");
  sf_table *tb = flow_table("sphere_run_quick");
  SF_CHECK(t, j && tb);
  if (!j || !tb) {
    cJSON_Delete(j);
    sf_table_destroy(&tb);
    return;
  }
  const double Q = sf_json_number(j, "mass_flow_rate"), phi_b = sf_json_number(j, "phi_b");
  const cJSON *win = cJSON_GetObjectItem(j, "steady_window");
  const double t0 = cJSON_GetArrayItem(win, 0) ? cJSON_GetArrayItem(win, 0)->valuedouble : NAN,
               t1 = cJSON_GetArrayItem(win, 1) ? cJSON_GetArrayItem(win, 1)->valuedouble : NAN;
  printf("  Q = %g kg/s over [%g, %g] s, phi_b = %g, Q_A = %g\n", Q, t0, t1, phi_b,
         sf_json_number(j, "Q_A"));
  const double *tt = sf_table_column_exact(tb, "t"), *mo = sf_table_column_exact(tb, "mass_out");
  double st = 0, sm = 0;
  int n = 0;
  for (size_t k = 0; tt && mo && k < tb->nrows; k++)
    if (tt[k] >= t0 - 1e-12 && tt[k] <= t1 + 1e-12) st += tt[k], sm += mo[k], n++;
  double stt = 0, stm = 0;
  for (size_t k = 0; n > 1 && k < tb->nrows; k++)
    if (tt[k] >= t0 - 1e-12 && tt[k] <= t1 + 1e-12) {
      const double a = tt[k] - st / n, b = mo[k] - sm / n;
      stt += a * a;
      stm += a * b;
    }
  const double slope = stt > 0 ? stm / stt : NAN;
  SF_CHECK(t, n >= 10 && Q > 0 && fabs(Q - slope) <= 1e-9 * Q);
  const double W = c.geometry.W, D = c.orifice.D, g = c.geometry.g, rho = c.material.rho_p;
  SF_CHECK(t, fabs(sf_json_number(j, "Q_A") - Q / (rho * phi_b * sqrt(g * pow(W, 5)))) <=
                  1e-12 * sf_json_number(j, "Q_A"));
  SF_CHECK(t, fabs(sf_json_number(j, "Q_hb") - Q / (rho * phi_b * sqrt(g) * W * pow(D, 1.5))) <=
                  1e-12 * sf_json_number(j, "Q_hb"));
  SF_CHECK(t, sf_json_number(j, "mass_flow_rate_stderr") > 0);
  /* The outlet profile over the steady window: its fluxes times the bins' areas, with the
   * crossings outside the bins, are the mass out over the window actually averaged (the
   * intervals of T/40 inside it) — flow.csv's mass out at its ends, interpolated linearly
   * between rows, is within one row's increase of it at each end — and that rate is Q within
   * the statistics (5 standard errors of Q plus the row increments). */
  sf_table *op = NULL;
  SF_CHECK(t, sf_table_read("sphere_run_quick/outlet_profile.csv", &op, &err) == SF_OK);
  const cJSON *used = cJSON_GetObjectItem(j, "outlet_window");
  const double u0 = cJSON_GetArrayItem(used, 0) ? cJSON_GetArrayItem(used, 0)->valuedouble : NAN,
               u1 = cJSON_GetArrayItem(used, 1) ? cJSON_GetArrayItem(used, 1)->valuedouble : NAN;
  if (op && tt && mo) {
    const double *fl = sf_table_column_exact(op, "flux");
    const int nb = (int)op->nrows;
    double sum = 0.0;
    for (int k = 0; fl && k < nb; k++) sum += fl[k] * (D / nb) * W;
    const double rate = sum + sf_json_number(j, "outlet_mass_flow_rate_outside_bins");
    double m0 = NAN, m1 = NAN, step_max = 0.0;
    for (size_t k = 1; k < tb->nrows; k++) {
      const double a = tt[k - 1], b = tt[k];
      step_max = fmax(step_max, mo[k] - mo[k - 1]);
      if (u0 >= a && u0 <= b) m0 = mo[k - 1] + (mo[k] - mo[k - 1]) * (u0 - a) / (b - a);
      if (u1 >= a && u1 <= b) m1 = mo[k - 1] + (mo[k] - mo[k - 1]) * (u1 - a) / (b - a);
    }
    const double direct = (m1 - m0) / (u1 - u0), slack = 2.0 * step_max / (u1 - u0);
    printf(
        "  outlet bins + outside %g kg/s over [%g, %g] s (%g outside), mass out over it %g "
        "kg/s (+- %g), Q %g +- %g\n",
        rate, u0, u1, sf_json_number(j, "outlet_mass_flow_rate_outside_bins"), direct, slack, Q,
        sf_json_number(j, "mass_flow_rate_stderr"));
    SF_CHECK(t, nb == c.output.outlet_bins && u1 > u0);
    SF_CHECK(t, fabs(rate - direct) <= slack);
    SF_CHECK(t, fabs(rate - Q) <= 5.0 * sf_json_number(j, "mass_flow_rate_stderr") + slack);
  }
  sf_table_destroy(&op);
  cJSON_Delete(j);
  sf_table_destroy(&tb);
}

/* SIGINT/SIGTERM during the deposition (the flag already set): the run stops there with
 * SF_ERR_INTERRUPTED (exit 130), saying that there is nothing to resume, and caches nothing. */
static void signal_during_deposition_stops_it(sf_test *t) {
  setenv("SILOFLOW_CACHE", "sphere_cache_signal", 1);
  SF_CHECK(t, system("rm -rf sphere_cache_signal sphere_run_signal") == 0);
  sf_case c;
  small_case(&c, 10);
  sf_error err;
  SF_CHECK(t, sf_rundir_prepare("sphere_run_signal", SF_RUNDIR_FORCE, &err) == SF_OK);
  static volatile sig_atomic_t stop = 1;
  sf_logger log;
  sf_logger_init(&log, true);
  sf_run_env env = {.dir = "sphere_run_signal",
                    .case_origin = "test",
                    .quiet = true,
                    .log = &log,
                    .stop_requested = &stop};
  sf_status s = sf_run_spheres_until(&c, &env, -1, &err);
  SF_CHECK_INT(t, s, SF_ERR_INTERRUPTED);
  SF_CHECK(t, s == SF_OK || strstr(err.message, "during the deposition") != NULL);
  SF_CHECK(t, system("test -z \"$(ls -A sphere_cache_signal)\"") == 0);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(run_outputs_agree),
      SF_TEST_ENTRY(cached_packing_gives_the_same_run),
      SF_TEST_ENTRY(resume_is_bit_identical),
      SF_TEST_ENTRY(small_window_clogs),
      SF_TEST_ENTRY(signal_during_deposition_stops_it),
      SF_TEST_ENTRY(quick_case_rate_is_the_slope),
  };
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
