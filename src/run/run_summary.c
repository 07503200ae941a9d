/* run_summary.c — the summary.json keys shared by every model's driver (docs/outputs.md).
 *
 * The flow-rate scalings Q_hb and Q_A are the silo's (geometry.h): in pseudo-3D, Q = rho W Q2D
 * is the mass rate through the whole thickness. */
#include <errno.h>
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "io/rundir.h"
#include "io/summary.h"
#include "run/run_env.h"
#include "siloflow/geometry.h"

sf_status sf_summary_add_case(cJSON *summary, const sf_case *c) {
  sf_status s = sf_json_set_string(summary, "model",
                                   c->model.kind == SF_MODEL_DISCRETE ? "discrete" : "continuum");
  /* docs/outputs.md: 2 (pure 2D), "pseudo-3d", or 3. */
  if (s == SF_OK) {
    if (c->model.dimension == SF_DIM_PSEUDO3D)
      s = sf_json_set_string(summary, "dimension", "pseudo-3d");
    else
      s = sf_json_set_int(summary, "dimension", c->model.dimension == SF_DIM_3D ? 3 : 2);
  }
  if (s == SF_OK) s = sf_json_set_string(summary, "case", c->info.name);
  if (s == SF_OK) s = sf_json_set_number(summary, "L", c->geometry.L);
  if (s == SF_OK) {
    if (c->model.dimension == SF_DIM_2D)
      s = sf_json_set_null(summary, "W");
    else
      s = sf_json_set_number(summary, "W", c->geometry.W);
  }
  if (s == SF_OK) s = sf_json_set_number(summary, "D", c->orifice.D);
  if (s == SF_OK) s = sf_json_set_number(summary, "d", c->material.d);
  if (s == SF_OK) s = sf_json_set_number(summary, "y0", c->orifice.y0);
  if (s == SF_OK) s = sf_json_set_number(summary, "g", c->geometry.g);
  if (s == SF_OK) s = sf_json_set_number(summary, "rho_p", c->material.rho_p);
  if (s == SF_OK) s = sf_json_set_number(summary, "phi_b", c->material.phi_b);
  return s;
}

sf_status sf_summary_add_flow(cJSON *summary, const sf_case *c, double phi_b, bool found,
                              double mass_flow_rate, double mass_flow_rate_stderr, double t_start,
                              double t_end) {
  double nan = NAN;
  double Q = found ? mass_flow_rate : nan;
  double Q_err = found ? mass_flow_rate_stderr : nan;
  sf_geometry geo;
  sf_error ignored;
  if (sf_geometry_from_case(c, &geo, &ignored) != SF_OK) return SF_ERR_INPUT; /* validated: fits */
  double Q_hb, Q_A;
  sf_geometry_flow_numbers(&geo, c->material.rho_p, phi_b, Q, &Q_hb, &Q_A);
  double window[2] = {found ? t_start : nan, found ? t_end : nan};
  sf_status s = sf_json_set_number(summary, "mass_flow_rate", Q);
  if (s == SF_OK) s = sf_json_set_number(summary, "mass_flow_rate_stderr", Q_err);
  if (s == SF_OK) s = sf_json_set_numbers(summary, "steady_window", window, 2);
  if (s == SF_OK) s = sf_json_set_number(summary, "Q_hb", Q_hb);
  if (s == SF_OK) s = sf_json_set_number(summary, "Q_A", Q_A);
  return s;
}

sf_status sf_summary_add_state_hash(cJSON *summary, uint64_t hash) {
  char text[24];
  snprintf(text, sizeof text, "fnv1a:%016" PRIx64, hash);
  return sf_json_set_string(summary, "state_hash", text);
}

/* A finished run's checkpoint is only needed to inspect its final state; it was half of a
 * sweep's disk use. */
sf_status sf_run_drop_checkpoint(const sf_case *c, const char *dir, sf_error *err) {
  if (c->output.keep_checkpoint) return SF_OK;
  char path[SF_PATH_MAX];
  sf_status st = sf_path_join(path, sizeof path, dir, "checkpoint.h5", err);
  if (st != SF_OK) return st;
  if (remove(path) != 0 && errno != ENOENT)
    return sf_error_set(err, SF_ERR_IO, "cannot remove the finished run's %s: %s", path,
                        strerror(errno));
  return SF_OK;
}
