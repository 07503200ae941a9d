/* geometry.h — the silo: its shape, walls and orifice, the outlet over which flow is measured,
 * and the flow-rate scalings (docs/model.md §1, §4). Every solver, driver, summary and the
 * predictor read the silo from here.
 *
 * Frame: x horizontal, normal to the orifice wall; y up, the floor at y = 0; z across the
 * thickness W (front wall z = 0, back wall z = W). The rectangular silo is [0, L] x [0, H]
 * (x [0, W] in z); the cylindrical silo is a vertical tube of diameter L whose axis is at
 * x = L/2. The lateral orifice is cut in the wall x = L (SF_WALL_RIGHT): heights
 * y0 <= y <= y0 + D, spanning the whole thickness (rectangular) or an arc length W
 * (cylindrical). A new shape or orifice is an addition here, not an edit of the solvers: they
 * ask whether a boundary point is open (sf_geometry_is_open) and where the outlet is.
 *
 * Flow-rate scalings (docs/model.md §4), with Q the mass flow rate through the orifice (kg/s
 * through the whole thickness, or kg/(m s) per metre of thickness in pure 2D):
 *   Q_hb = Q' / (rho_p phi_b sqrt(g) D^1.5),  Q' = Q / W in pseudo-3D and 3D, Q in 2D
 *   Q_A  = Q  / (rho_p phi_b sqrt(g W^5))     (pseudo-3D and 3D; undefined in 2D)
 * The outlet profiles use y/R = (y - y_c) / R with y_c = y0 + D/2, R = D/2. */
#ifndef SILOFLOW_GEOMETRY_H
#define SILOFLOW_GEOMETRY_H

#include <stdbool.h>

#include "siloflow/case.h"
#include "siloflow/status.h"

/* The silo's cross-section, sf_silo_shape (case.h, the key geometry.shape): SF_SILO_RECT
 * (width L, thickness W) or SF_SILO_CYL (diameter L, window of arc length W). */

/* The walls of the silo. In 2D the front and back walls do not exist. */
typedef enum {
  SF_WALL_LEFT,  /* x = 0 */
  SF_WALL_RIGHT, /* x = L: the wall with the lateral orifice */
  SF_WALL_FLOOR, /* y = 0 */
  SF_WALL_FRONT, /* z = 0 (pseudo-3D: the side walls whose friction is averaged) */
  SF_WALL_BACK,  /* z = W */
  SF_WALL_COUNT
} sf_wall;

typedef struct sf_orifice {
  sf_wall wall; /* the wall it is cut in (SF_WALL_RIGHT: the lateral orifice) */
  double y0;    /* height of its lower edge above the floor, length */
  double D;     /* its height, length; 0 closes the silo */
} sf_orifice;

typedef struct sf_geometry {
  sf_silo_shape shape;
  sf_dimension dimension; /* 2D, thickness-averaged pseudo-3D, or 3D */
  double L;               /* width (x) of the rectangular silo, diameter of the cylinder, length */
  double W;               /* thickness (rectangular), arc length of the window (cylindrical);
                           * 0 in pure 2D, length */
  double H;               /* height of the domain, length */
  double g;               /* gravity, m/s^2 (in SI geometries) */
  sf_orifice orifice;
} sf_geometry;

/* The silo of a case (SI): the lateral orifice of [orifice] in the silo of geometry.shape.
 * Errors: SF_ERR_INPUT when the orifice does not fit in its wall (the message names the keys). */
sf_status sf_geometry_from_case(const sf_case *c, sf_geometry *g, sf_error *err);

/* The same silo with every length divided by length_unit (g unchanged): the dimensionless
 * silo of a solver that measures lengths in L. */
sf_geometry sf_geometry_scaled(const sf_geometry *g, double length_unit);

/* Whether the point at height y on wall `wall` is open: strictly inside the orifice,
 * y0 < y < y0 + D (a face whose centre is open is open). False on every other wall. */
bool sf_geometry_is_open(const sf_geometry *g, sf_wall wall, double y);

/* y/R of height y: (y - (y0 + D/2)) / (D/2). */
double sf_geometry_y_over_R(const sf_geometry *g, double y);
/* Centres of nbins equal bins across the orifice, in y/R: -1 + (k + 1/2) 2 / nbins. */
void sf_geometry_outlet_bins(int nbins, double *y_over_R);

/* The units of the two flow-rate scalings, kg/s: rho_p phi_b sqrt(g) D^1.5 and
 * rho_p phi_b sqrt(g W^5) (the expressions above, evaluated in that order). */
double sf_flow_unit_hb(double rho_p, double phi_b, double g, double D);
double sf_flow_unit_A(double rho_p, double phi_b, double g, double W);

/* Q_hb and Q_A of the mass flow rate Q through the silo's orifice (NaN Q_A in pure 2D). */
void sf_geometry_flow_numbers(const sf_geometry *g, double rho_p, double phi_b, double Q,
                              double *Q_hb, double *Q_A);

/* "rect" / "cyl"; parse returns false on anything else. */
const char *sf_silo_shape_name(sf_silo_shape s);
bool sf_silo_shape_parse(const char *text, sf_silo_shape *s);

#endif
