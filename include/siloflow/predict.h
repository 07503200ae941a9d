/* predict.h — the engineering predictor: the mass flow rate through a lateral orifice
 * from the experimental correlation of docs/model.md §5 (no simulation).
 *
 *   A    = D / W                                      aperture aspect ratio
 *   G_D  = 1 - alpha_D exp(-beta_D D/d)               finite-size corrections
 *   G_W  = 1 - alpha_W exp(-beta_W W/d)
 *   Q_A  = c_D A^{3/2} / sqrt(1 + (c_D/c_W)^2 A)      eq. 3.4
 *   Q    = rho_p phi_b sqrt(g W^5) G_D G_W Q_A        kg/s
 *   u_D  = Q / (rho_p phi_b W D)                      mean outlet velocity, m/s
 *
 * The regime is "hagen-beverloo" when A < A_c and "wall-friction" otherwise, with
 * A_c = (c_W/c_D)^2, the aspect ratio at which the two asymptotes c_D A^{3/2} (eq. 3.2)
 * and c_W A (eq. 3.3) cross (1.78 rectangular, 0.88 cylindrical with the default
 * constants; docs/model.md quotes ~2 and ~1). docs/predict.md lists the warnings. */
#ifndef SILOFLOW_PREDICT_H
#define SILOFLOW_PREDICT_H

#include <stdbool.h>

#include "siloflow/geometry.h"
#include "siloflow/status.h"

typedef enum { SF_REGIME_HAGEN_BEVERLOO, SF_REGIME_WALL_FRICTION } sf_regime;

/* The constants of one silo geometry (dimensionless), docs/model.md §5. */
typedef struct sf_predict_constants {
  double c_D, c_W;
  double alpha_D, beta_D;
  double alpha_W, beta_W;
} sf_predict_constants;

typedef struct sf_predict_input {
  sf_silo_shape geometry;
  double D;     /* orifice height, m */
  double W;     /* rect: silo thickness (= orifice width); cyl: orifice arc length, m */
  double d;     /* bead diameter, m */
  double phi_b; /* bulk packing fraction (default 0.6) */
  double rho_p; /* grain density, kg/m^3 (default 2500) */
  double g;     /* gravity, m/s^2 (default 9.81) */
  double c_D;   /* override of the geometry's c_D; 0 = use the table */
  double c_W;   /* override of the geometry's c_W; 0 = use the table */
} sf_predict_input;

enum {
  SF_PREDICT_WARN_FEW_BEADS = 1u << 0,   /* fewer than 5 beads across D or W */
  SF_PREDICT_WARN_SIZE_EFFECT = 1u << 1, /* G_D or G_W < 0.9 */
  SF_PREDICT_WARN_A_RANGE = 1u << 2,     /* A outside the measured span */
  SF_PREDICT_WARN_SIZE_RANGE = 1u << 3,  /* D, W or d outside the measured ranges */
  SF_PREDICT_WARN_GEOMETRY = 1u << 4,    /* orifice larger than the silo */
  SF_PREDICT_WARN_PACKING = 1u << 5      /* phi_b outside 0.55..0.65 (glass beads) */
};
#define SF_PREDICT_MAX_WARNINGS 8

typedef struct sf_predict_result {
  double A;              /* D / W */
  double A_c;            /* regime crossover (c_W/c_D)^2 */
  double G_D, G_W;       /* finite-size factors */
  double Q_A;            /* eq. 3.4, dimensionless */
  double mass_flow_rate; /* Q, kg/s */
  double u_D;            /* m/s */
  double c_D, c_W;       /* the constants used */
  sf_regime regime;
  unsigned warning_flags; /* SF_PREDICT_WARN_* */
  int nwarnings;
  char warnings[SF_PREDICT_MAX_WARNINGS][200]; /* one sentence each */
} sf_predict_result;

/* docs/model.md §5 constants of geometry g. */
sf_predict_constants sf_predict_constants_of(sf_silo_shape g);
/* An input with the defaults (phi_b 0.6, rho_p 2500, g 9.81, table constants) and D = W = d = 0. */
sf_predict_input sf_predict_default_input(sf_silo_shape g);
/* "hagen-beverloo" / "wall-friction". */
const char *sf_regime_name(sf_regime r);
/* The measured span of A = D/W of the experimental matrix (docs/matrix.md) for geometry g. */
void sf_predict_measured_A_span(sf_silo_shape g, double *A_min, double *A_max);
/* Evaluates the correlation. SF_ERR_INPUT (message names the input and its accepted
 * range) when a value is not finite or out of range. */
sf_status sf_predict(const sf_predict_input *in, sf_predict_result *out, sf_error *err);

#endif
