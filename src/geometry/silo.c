/* silo.c — the silo description and the flow-rate scalings (geometry.h; docs/model.md §1, §4). */
#include <math.h>
#include <string.h>

#include "siloflow/geometry.h"

sf_status sf_geometry_from_case(const sf_case *c, sf_geometry *g, sf_error *err) {
  memset(g, 0, sizeof *g);
  g->shape = c->geometry.shape;
  g->dimension = c->model.dimension;
  g->L = c->geometry.L;
  g->W = c->model.dimension == SF_DIM_2D ? 0.0 : c->geometry.W;
  g->H = c->geometry.H;
  g->g = c->geometry.g;
  g->orifice = (sf_orifice){.wall = SF_WALL_RIGHT, .y0 = c->orifice.y0, .D = c->orifice.D};
  if (!(g->orifice.y0 >= 0) || !(g->orifice.D >= 0))
    return sf_error_set(err, SF_ERR_INPUT,
                        "orifice.y0 = %g m, orifice.D = %g m: both must be >= 0 (the orifice "
                        "[y0, y0 + D] lies on the wall x = L above the floor)",
                        g->orifice.y0, g->orifice.D);
  return SF_OK;
}

sf_geometry sf_geometry_scaled(const sf_geometry *g, double length_unit) {
  sf_geometry s = *g;
  s.L = g->L / length_unit;
  s.W = g->W / length_unit;
  s.H = g->H / length_unit;
  s.orifice.y0 = g->orifice.y0 / length_unit;
  s.orifice.D = g->orifice.D / length_unit;
  return s;
}

bool sf_geometry_is_open(const sf_geometry *g, sf_wall wall, double y) {
  const sf_orifice *o = &g->orifice;
  return wall == o->wall && o->D > 0 && y > o->y0 && y < o->y0 + o->D;
}

double sf_geometry_y_over_R(const sf_geometry *g, double y) {
  const double R = 0.5 * g->orifice.D;
  return (y - (g->orifice.y0 + R)) / R;
}

void sf_geometry_outlet_bins(int nbins, double *y_over_R) {
  for (int k = 0; k < nbins; k++) y_over_R[k] = -1.0 + (k + 0.5) * 2.0 / nbins;
}

double sf_flow_unit_hb(double rho_p, double phi_b, double g, double D) {
  return rho_p * phi_b * sqrt(g) * pow(D, 1.5);
}

double sf_flow_unit_A(double rho_p, double phi_b, double g, double W) {
  return rho_p * phi_b * sqrt(g * pow(W, 5));
}

void sf_geometry_flow_numbers(const sf_geometry *g, double rho_p, double phi_b, double Q,
                              double *Q_hb, double *Q_A) {
  const bool thick = g->dimension != SF_DIM_2D;
  const double Q_per_thickness = thick ? Q / g->W : Q;
  *Q_hb = Q_per_thickness / sf_flow_unit_hb(rho_p, phi_b, g->g, g->orifice.D);
  *Q_A = thick ? Q / sf_flow_unit_A(rho_p, phi_b, g->g, g->W) : NAN;
}

const char *sf_silo_shape_name(sf_silo_shape s) {
  return s == SF_SILO_CYL ? "cyl" : "rect";
}

bool sf_silo_shape_parse(const char *text, sf_silo_shape *s) {
  if (strcmp(text, "rect") == 0 || strcmp(text, "rectangular") == 0) {
    *s = SF_SILO_RECT;
    return true;
  }
  if (strcmp(text, "cyl") == 0 || strcmp(text, "cylindrical") == 0) {
    *s = SF_SILO_CYL;
    return true;
  }
  return false;
}
