/* test_geometry.c — the silo description (geometry.h): which boundary points are open, the
 * outlet coordinates and bins, the flow-rate scalings, against values worked out by hand. */
#include <math.h>
#include <string.h>

#include "sf_test.h"
#include "siloflow/geometry.h"

static sf_case pseudo3d_case(void) {
  sf_case c;
  memset(&c, 0, sizeof c);
  c.model.kind = SF_MODEL_CONTINUUM;
  c.model.dimension = SF_DIM_PSEUDO3D;
  c.geometry.L = 0.06;
  c.geometry.H = 0.24;
  c.geometry.W = 0.01;
  c.geometry.g = 9.81;
  c.orifice.D = 0.02;
  c.orifice.y0 = 0.005;
  return c;
}

/* The case's silo, and the silo in units of L. */
static void silo_of_a_case(sf_test *t) {
  sf_case c = pseudo3d_case();
  sf_geometry g;
  sf_error err = {0};
  SF_CHECK(t, sf_geometry_from_case(&c, &g, &err) == SF_OK);
  SF_CHECK(t, g.shape == SF_SILO_RECT && g.dimension == SF_DIM_PSEUDO3D);
  SF_CHECK(t, g.orifice.wall == SF_WALL_RIGHT);
  SF_CHECK_CLOSE(t, g.W, 0.01, 0);
  sf_geometry s = sf_geometry_scaled(&g, 0.06);
  SF_CHECK_CLOSE(t, s.L, 1.0, 1e-15);
  SF_CHECK_CLOSE(t, s.H, 4.0, 1e-15);
  SF_CHECK_CLOSE(t, s.orifice.D, 1.0 / 3.0, 1e-15);
  SF_CHECK_CLOSE(t, s.g, 9.81, 0);
  c.model.dimension = SF_DIM_2D; /* pure 2D: no thickness, whatever the case says */
  SF_CHECK(t, sf_geometry_from_case(&c, &g, &err) == SF_OK);
  SF_CHECK_CLOSE(t, g.W, 0.0, 0);
  c.orifice.y0 = -1e-3;
  SF_CHECK(t, sf_geometry_from_case(&c, &g, &err) == SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "orifice.y0") != NULL);
}

/* Open strictly inside [y0, y0 + D] of the orifice's wall only; D = 0 closes the silo. */
static void orifice_is_open_strictly_inside(sf_test *t) {
  sf_geometry g = {.shape = SF_SILO_RECT,
                   .dimension = SF_DIM_2D,
                   .L = 1,
                   .H = 4,
                   .g = 1,
                   .orifice = {.wall = SF_WALL_RIGHT, .y0 = 0.1, .D = 0.5}};
  SF_CHECK(t, !sf_geometry_is_open(&g, SF_WALL_RIGHT, 0.1));
  SF_CHECK(t, sf_geometry_is_open(&g, SF_WALL_RIGHT, 0.100001));
  SF_CHECK(t, sf_geometry_is_open(&g, SF_WALL_RIGHT, 0.35));
  SF_CHECK(t, !sf_geometry_is_open(&g, SF_WALL_RIGHT, 0.6));
  SF_CHECK(t, !sf_geometry_is_open(&g, SF_WALL_LEFT, 0.35));
  SF_CHECK(t, !sf_geometry_is_open(&g, SF_WALL_FLOOR, 0.35));
  g.orifice.D = 0;
  SF_CHECK(t, !sf_geometry_is_open(&g, SF_WALL_RIGHT, 0.1));
}

/* y/R is -1 and 1 at the edges, 0 at the centre; 4 bins are centred at -3/4, -1/4, 1/4, 3/4. */
static void outlet_coordinates(sf_test *t) {
  sf_geometry g = {.orifice = {.wall = SF_WALL_RIGHT, .y0 = 0.1, .D = 0.5}};
  SF_CHECK_CLOSE(t, sf_geometry_y_over_R(&g, 0.1), -1.0, 1e-15);
  SF_CHECK_CLOSE(t, sf_geometry_y_over_R(&g, 0.35), 0.0, 1e-15);
  SF_CHECK_CLOSE(t, sf_geometry_y_over_R(&g, 0.6), 1.0, 1e-15);
  double b[4];
  sf_geometry_outlet_bins(4, b);
  const double want[4] = {-0.75, -0.25, 0.25, 0.75};
  for (int k = 0; k < 4; k++) SF_CHECK_CLOSE(t, b[k], want[k], 1e-15);
}

/* Q = rho_p phi_b sqrt(g) D^1.5 W is Q_hb = 1 through a thickness W; with D = W it is also
 * Q_A = 1 (sqrt(g W^5) = sqrt(g) W^1.5 W). In pure 2D, Q per metre gives Q_hb and no Q_A. */
static void flow_rate_scalings(sf_test *t) {
  const double rho = 2500, phi = 0.6, gacc = 9.81, D = 0.01, W = 0.01;
  sf_geometry g = {.shape = SF_SILO_RECT,
                   .dimension = SF_DIM_PSEUDO3D,
                   .L = 0.06,
                   .W = W,
                   .H = 0.3,
                   .g = gacc,
                   .orifice = {.wall = SF_WALL_RIGHT, .y0 = 0.005, .D = D}};
  const double Q = rho * phi * sqrt(gacc) * pow(D, 1.5) * W;
  double Q_hb, Q_A;
  sf_geometry_flow_numbers(&g, rho, phi, Q, &Q_hb, &Q_A);
  SF_CHECK_REL(t, Q_hb, 1.0, 1e-14);
  SF_CHECK_REL(t, Q_A, 1.0, 1e-14);
  SF_CHECK_REL(t, sf_flow_unit_A(rho, phi, gacc, W), rho * phi * sqrt(gacc) * pow(W, 2.5), 1e-14);
  g.dimension = SF_DIM_2D;
  g.W = 0;
  sf_geometry_flow_numbers(&g, rho, phi, Q / W, &Q_hb, &Q_A);
  SF_CHECK_REL(t, Q_hb, 1.0, 1e-14);
  SF_CHECK(t, isnan(Q_A));
}

static void shape_names(sf_test *t) {
  sf_silo_shape s = SF_SILO_RECT;
  SF_CHECK(t, sf_silo_shape_parse("cylindrical", &s) && s == SF_SILO_CYL);
  SF_CHECK(t, strcmp(sf_silo_shape_name(s), "cyl") == 0);
  SF_CHECK(t, sf_silo_shape_parse("rect", &s) && s == SF_SILO_RECT);
  SF_CHECK(t, !sf_silo_shape_parse("hexagonal", &s));
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(silo_of_a_case), SF_TEST_ENTRY(orifice_is_open_strictly_inside),
      SF_TEST_ENTRY(outlet_coordinates), SF_TEST_ENTRY(flow_rate_scalings),
      SF_TEST_ENTRY(shape_names)};
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
