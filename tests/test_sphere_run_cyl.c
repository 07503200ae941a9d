/* test_sphere_run_cyl.c — the driver of the 3D sphere silo with geometry.shape = cyl
 * (run_spheres.h, run_spheres_cyl.h; docs/discrete-3d.md, "The run"): a run of a small
 * cylinder writes flow.csv, summary.json and dumps that agree with each other, keeps every
 * sphere inside the tube's outlet radius, measures phi_b in the coaxial cylinder; an
 * interrupted run resumed from checkpoint.h5 ends bit for bit like an uninterrupted one; the
 * built-in quick case finds a steady flow rate whose Q_A uses the window's arc length. */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "run/run_spheres.h"
#include "sf_test.h"
#include "siloflow/checkpoint.h"
#include "siloflow/coarse_grain3d.h"
#include "siloflow/csv.h"
#include "siloflow/table.h"
#include "siloflow/vtk.h"
#include "test_run_util.h"

static const double pi = 3.14159265358979323846;

/* A small cylinder from the built-in quick one: 500 spheres of d = 1.129 mm in a tube of
 * diameter 10 mm (a column of about 8 mm), a window D = 4.5 mm of arc 5.5 mm at y0 = 1 mm, a
 * cap of 60 sweeps (these tests check the driver, not the accuracy of the flow). */
static bool small_cylinder(sf_case *c, int steps) {
  sf_error err;
  if (sf_case_load(c, "discrete-3d-cylinder-quick", &err) != SF_OK) return false;
  c->geometry.L = 10e-3;
  c->geometry.W = 5.5e-3;
  c->geometry.H = 40e-3;
  c->orifice.D = 4.5e-3;
  c->orifice.y0 = 1e-3;
  c->material.d = 1.129e-3;
  c->numerics.particles = 500;
  c->numerics.steps = steps;
  c->numerics.nlgs_max_iterations = 60;
  c->numerics.threads = 1;
  c->numerics.seed = 3;
  c->output.particle_interval = 0.02;
  c->output.checkpoint_interval = 0;
  return true;
}

static sf_status run(const sf_case *c, const char *dir, bool resume, int64_t stop_at,
                     sf_error *err) {
  return trun_run(sf_run_spheres_until, c, dir, resume, stop_at, err);
}

/* Equal spheres (dispersion 0), 300 steps: every row's mass out is spheres out times the mass
 * of one sphere (to the round-off of that many additions); summary.json's counts are the last
 * row's, re-insertions equal the spheres out; every dump holds all 500 spheres, each centre
 * within the outlet radius L/2 + d of the axis and between the floor and H (a sphere is
 * re-inserted in the step it leaves); phi_b is the spheres' volume inside the coaxial
 * cylinder of radius L/2 - 2 d over [h/4, 3h/4] (h the highest sphere top at the opening,
 * dump 0) over its volume: recounted here from that dump (to the dump's and the sum's
 * round-off, 1e-12), near the count of the centres inside, and a random packing's value,
 * 0.45 – 0.64. */
static void cylinder_outputs_agree(sf_test *t) {
  setenv("SILOFLOW_CACHE", "sphere_cyl_cache_outputs", 1);
  sf_case c;
  SF_CHECK(t, small_cylinder(&c, 300));
  c.material.dispersion = 0.0;
  sf_error err;
  sf_status s = run(&c, "sphere_cyl_outputs", false, -1, &err);
  if (!trun_finished(s)) fprintf(stderr, "%s\n", err.message);
  SF_CHECK(t, trun_finished(s));
  const double d = c.material.d, m = c.material.rho_p * pi / 6.0 * d * d * d;
  const double R = 0.5 * c.geometry.L;
  sf_table *tb = NULL;
  SF_CHECK(t, sf_table_read("sphere_cyl_outputs/flow.csv", &tb, NULL) == SF_OK);
  if (!tb) return;
  const double *mo = sf_table_column_exact(tb, "mass_out"),
               *no = sf_table_column_exact(tb, "spheres_out");
  SF_CHECK(t, mo && no);
  const size_t n = tb->nrows;
  SF_CHECK_INT(t, (long long)n, 15); /* a row every 20 steps */
  int bad = 0;
  for (size_t k = 0; mo && no && k < n; k++) {
    const double expect = no[k] * m, tol = (no[k] + 1.0) * 2.3e-16 * expect;
    if (!(fabs(mo[k] - expect) <= tol)) bad++;
  }
  SF_CHECK_INT(t, bad, 0);
  cJSON *j = trun_summary("sphere_cyl_outputs");
  SF_CHECK(t, j != NULL);
  double phi_b = NAN;
  if (j && mo && no) {
    phi_b = sf_json_number(j, "phi_b");
    printf("  %g spheres out, %g kg, phi_b = %g\n", no[n - 1], mo[n - 1], phi_b);
    SF_CHECK(t, no[n - 1] > 0);
    SF_CHECK(t, sf_json_number(j, "mass_out") == mo[n - 1]);
    SF_CHECK(t, sf_json_number(j, "spheres_out") == no[n - 1]);
    SF_CHECK(t, sf_json_number(j, "reinserted") == no[n - 1]);
    SF_CHECK(t, sf_json_number(j, "particles") == 500);
    SF_CHECK(t, isgreater(phi_b, 0.45) && isless(phi_b, 0.64));
  }
  /* The outlet bins over the window, height y and arc s = R phi in [-W/2, W/2] (without a
   * steady window, over the whole run T): their fluxes times the bins' areas, with the
   * crossings outside the bins, are the mass out over T; the map's bins sum to the profile's;
   * and most spheres leave inside the window's bins (a sphere is counted where its centre is
   * when it passes R + 2 d, after a fall of at most a few d: the bins' share is a bound that
   * a wrong arc coordinate, e.g. the angle instead of R phi or the wrong side, fails). */
  sf_table *op = NULL, *om = NULL;
  SF_CHECK(t, sf_table_read("sphere_cyl_outputs/outlet_profile.csv", &op, &err) == SF_OK);
  SF_CHECK(t, sf_table_read("sphere_cyl_outputs/outlet_map.csv", &om, &err) == SF_OK);
  if (j && op && om && mo) {
    const double D = c.orifice.D, W = c.geometry.W, T = 300 * c.numerics.dt;
    const double *fl = sf_table_column_exact(op, "flux"), *fm = sf_table_column_exact(om, "flux");
    const int nb = (int)op->nrows, nm = (int)om->nrows, nz = nb > 0 ? nm / nb : 0;
    SF_CHECK(t, fl && fm && nb == c.output.outlet_bins && nz >= 1 && nm == nb * nz);
    double sum = 0.0, sum_map = 0.0;
    for (int k = 0; fl && k < nb; k++) sum += fl[k] * (D / nb) * W;
    for (int k = 0; fm && nz > 0 && k < nm; k++) sum_map += fm[k] * (D / nb) * (W / nz);
    const double outside = sf_json_number(j, "outlet_mass_flow_rate_outside_bins");
    const double mass = mo[n - 1];
    printf("  outlet bins %.6g kg/s + outside %.3g kg/s, mass out / T %.6g kg/s\n", sum, outside,
           mass / T);
    SF_CHECK(t, mass > 0 && fabs((sum + outside) * T - mass) <= 1e-12 * mass);
    SF_CHECK(t, fabs(sum_map - sum) <= 1e-12 * sum);
    SF_CHECK(t, sum >= 0.7 * (sum + outside));
  }
  sf_table_destroy(&op);
  sf_table_destroy(&om);
  cJSON_Delete(j);
  sf_table_destroy(&tb);
  /* dumps at t = 0, 0.02, 0.04 and 0.06 s */
  for (int k = 0; k < 4; k++) {
    char path[128];
    snprintf(path, sizeof path, "sphere_cyl_outputs/particles/particles_%06d.vtp", k);
    sf_vtk_dataset *v = NULL;
    SF_CHECK(t, sf_vtk_read(path, &v, &err) == SF_OK);
    if (!v) continue;
    SF_CHECK_INT(t, (long long)v->npoints, 500);
    const sf_vtk_array *r = sf_vtk_dataset_array(v, "radius");
    SF_CHECK(t, r != NULL);
    int outside = 0;
    double top = 0.0, volume = 0.0;
    for (size_t i = 0; i < v->npoints; i++) {
      const double x = v->points[3 * i], y = v->points[3 * i + 1], z = v->points[3 * i + 2];
      if (!(hypot(x - R, z - R) <= R + d && y > 0.0 && y < c.geometry.H)) outside++;
      if (r) top = fmax(top, y + r->values[i]);
    }
    SF_CHECK_INT(t, outside, 0);
    if (k == 0 && r) {
      const double a = R - 2.0 * d, y0 = 0.25 * top, y1 = 0.75 * top;
      double centres = 0.0;
      for (size_t i = 0; i < v->npoints; i++) {
        const double x = v->points[3 * i], y = v->points[3 * i + 1], z = v->points[3 * i + 2];
        volume += sf_cg3_sphere_cylinder_volume(v->points + 3 * i, r->values[i], R, R, a, y0, y1);
        if (y >= y0 && y < y1 && hypot(x - R, z - R) < a)
          centres += 4.0 / 3.0 * pi * pow(r->values[i], 3);
      }
      const double V = pi * a * a * (y1 - y0), recount = volume / V;
      printf("  phi_b recounted from the opening's dump: %.15g (by centres %.4g)\n", recount,
             centres / V);
      SF_CHECK(t, fabs(recount - phi_b) <= 1e-12 * recount);
      /* the centre count estimates the same fraction: within a few spheres of the region's
       * volume V (about 25 spheres here) */
      SF_CHECK(t, fabs(centres / V - recount) <= 0.1 * recount);
    }
    sf_vtk_dataset_destroy(&v);
  }
}

/* Interrupted at step 150 of 300 (as SIGTERM would), then resumed: flow.csv, particles.pvd,
 * the last dump and the state hash are byte for byte those of the uninterrupted run, with
 * spheres leaving (and re-inserted from the RNG) after the stop. */
static void cylinder_resume_is_bit_identical(sf_test *t) {
  setenv("SILOFLOW_CACHE", "sphere_cyl_cache_resume", 1);
  sf_case c;
  SF_CHECK(t, small_cylinder(&c, 300));
  sf_error err;
  SF_CHECK(t, trun_finished(run(&c, "sphere_cyl_full", false, -1, &err)));
  sf_status s = run(&c, "sphere_cyl_part", false, 150, &err);
  SF_CHECK_INT(t, s, SF_ERR_INTERRUPTED);
  int64_t out_at_stop = -1;
  sf_checkpoint_reader *cr = NULL;
  if (sf_checkpoint_open(&cr, "sphere_cyl_part/checkpoint.h5", NULL) == SF_OK) {
    if (sf_checkpoint_get_int64(cr, "silo_spheres_out", &out_at_stop, NULL) != SF_OK)
      out_at_stop = -1;
    sf_checkpoint_close(&cr);
  }
  SF_CHECK(t, out_at_stop >= 0);
  s = run(&c, "sphere_cyl_part", true, -1, &err);
  if (!trun_finished(s)) fprintf(stderr, "%s\n", err.message);
  SF_CHECK(t, trun_finished(s));
  static const char *const files[] = {"flow.csv", "particles.pvd",
                                      "particles/particles_000003.vtp"};
  for (size_t k = 0; k < sizeof files / sizeof files[0]; k++) {
    char pa[256], pb[256];
    snprintf(pa, sizeof pa, "sphere_cyl_full/%s", files[k]);
    snprintf(pb, sizeof pb, "sphere_cyl_part/%s", files[k]);
    bool same = trun_same_file(pa, pb);
    if (!same) fprintf(stderr, "  %s differs after the resume\n", files[k]);
    SF_CHECK(t, same);
  }
  cJSON *a = trun_summary("sphere_cyl_full"), *b = trun_summary("sphere_cyl_part");
  SF_CHECK(t, a && b);
  if (a && b) {
    const char *ha = sf_json_string(a, "state_hash"), *hb = sf_json_string(b, "state_hash");
    SF_CHECK(t, ha && hb && strcmp(ha, hb) == 0);
    SF_CHECK(t, sf_json_number(a, "phi_b") == sf_json_number(b, "phi_b"));
    printf("  %lld spheres out by the stop at step 150, %g by step 300\n", (long long)out_at_stop,
           sf_json_number(b, "spheres_out"));
    SF_CHECK(t, sf_json_number(b, "spheres_out") > (double)out_at_stop);
  }
  cJSON_Delete(a);
  cJSON_Delete(b);
}

/* The built-in quick cylinder: status ok with a steady window, Q > 0 inside the mass out over
 * the run's time, N constant (every sphere out re-inserted), Q_A = Q / (rho_p phi_b sqrt(g
 * W^5)) with W the window's arc length and Q_hb = Q / (rho_p phi_b sqrt(g) W D^1.5), from the
 * summary's phi_b (docs/model.md §4). */
static void quick_cylinder_case(sf_test *t) {
  setenv("SILOFLOW_CACHE", "sphere_cyl_cache_quick", 1);
  sf_case c;
  sf_error err;
  SF_CHECK(t, sf_case_load(&c, "discrete-3d-cylinder-quick", &err) == SF_OK);
  SF_CHECK(t, c.geometry.shape == SF_SILO_CYL);
  c.numerics.threads = 1;
  sf_status s = run(&c, "sphere_cyl_quick", false, -1, &err);
  if (s != SF_OK) fprintf(stderr, "%s\n", err.message);
  SF_CHECK_INT(t, s, SF_OK);
  cJSON *j = trun_summary("sphere_cyl_quick");
  SF_CHECK(t, j != NULL);
  if (!j) return;
  const char *status = sf_json_string(j, "status");
  const double Q = sf_json_number(j, "mass_flow_rate"), phi_b = sf_json_number(j, "phi_b");
  const double t_end = sf_json_number(j, "t_end"), mass_out = sf_json_number(j, "mass_out");
  printf("  status %s, Q = %g kg/s, phi_b = %g, Q_A = %g, %g spheres out\n",
         status ? status : "(none)", Q, phi_b, sf_json_number(j, "Q_A"),
         sf_json_number(j, "spheres_out"));
  SF_CHECK(t, status && strcmp(status, "ok") == 0);
  SF_CHECK(t, isgreater(Q, 0.0) && isless(Q, 2.0 * mass_out / t_end));
  SF_CHECK(t, sf_json_number(j, "reinserted") == sf_json_number(j, "spheres_out"));
  SF_CHECK(t, sf_json_number(j, "particles") == c.numerics.particles);
  const double W = c.geometry.W, D = c.orifice.D, g = c.geometry.g, rho = c.material.rho_p;
  SF_CHECK(t, fabs(sf_json_number(j, "Q_A") - Q / (rho * phi_b * sqrt(g * pow(W, 5)))) <=
                  1e-12 * sf_json_number(j, "Q_A"));
  SF_CHECK(t, fabs(sf_json_number(j, "Q_hb") - Q / (rho * phi_b * sqrt(g) * W * pow(D, 1.5))) <=
                  1e-12 * sf_json_number(j, "Q_hb"));
  cJSON_Delete(j);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(cylinder_outputs_agree),
      SF_TEST_ENTRY(cylinder_resume_is_bit_identical),
      SF_TEST_ENTRY(quick_cylinder_case),
  };
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
