/* test_predict.c — the engineering correlation against values computed here by hand
 * from docs/model.md §5 (independently coded), the regime switch, warnings, bad input. */
#include "sf_test.h"
#include "siloflow/predict.h"

/* docs/model.md §5, written out again here: rectangular silo. */
static double hand_rect(double D, double W, double d, double phi, double rho, double g) {
  double cD = 0.51, cW = 0.68;
  double A = D / W;
  double GD = 1.0 - 1.0 * exp(-0.1 * D / d);
  double GW = 1.0 - 0.46 * exp(-0.1 * W / d);
  double QA = cD * A * sqrt(A) / sqrt(1.0 + (cD / cW) * (cD / cW) * A);
  return rho * phi * sqrt(g * W * W * W * W * W) * GD * GW * QA;
}

static void model_example_rect(sf_test *t) {
  sf_predict_input in = sf_predict_default_input(SF_SILO_RECT);
  in.D = 10e-3;
  in.W = 3.5e-3;
  in.d = 190e-6;
  sf_predict_result r;
  sf_error err;
  SF_CHECK_INT(t, sf_predict(&in, &r, &err), SF_OK);
  double Q = hand_rect(10e-3, 3.5e-3, 190e-6, 0.6, 2500, 9.81);
  /* Same formula, different code: agreement to round-off (1e-12 relative). */
  SF_CHECK_REL(t, r.mass_flow_rate, Q, 1e-12);
  /* Worked by hand with a calculator (4 significant digits): A = 2.857, G_D = 0.9948,
   * G_W = 0.9271, Q_A = 1.525, Q = 4.790 g/s, u_D = 9.12 cm/s. Tolerance 0.1 %: the
   * rounding of the hand values. */
  SF_CHECK_REL(t, r.A, 2.857, 1e-3);
  SF_CHECK_REL(t, r.G_D, 0.9948, 1e-3);
  SF_CHECK_REL(t, r.G_W, 0.9271, 1e-3);
  SF_CHECK_REL(t, r.Q_A, 1.525, 1e-3);
  SF_CHECK_REL(t, r.mass_flow_rate, 4.790e-3, 1e-3);
  SF_CHECK_REL(t, r.u_D, r.mass_flow_rate / (2500 * 0.6 * 3.5e-3 * 10e-3), 1e-12);
  SF_CHECK_REL(t, r.u_D, 0.0912, 2e-3);
  SF_CHECK_INT(t, r.regime, SF_REGIME_WALL_FRICTION);
  SF_CHECK_REL(t, r.A_c, (0.68 / 0.51) * (0.68 / 0.51), 1e-12);
  SF_CHECK(t, strcmp(sf_regime_name(r.regime), "wall-friction") == 0);
}

static void cylindrical_constants_and_overrides(sf_test *t) {
  sf_predict_input in = sf_predict_default_input(SF_SILO_CYL);
  in.D = 20e-3;
  in.W = 20.9e-3;
  in.d = 375e-6;
  in.phi_b = 0.62;
  in.rho_p = 2450;
  sf_predict_result r;
  SF_CHECK_INT(t, sf_predict(&in, &r, NULL), SF_OK);
  double A = 20.0 / 20.9, cD = 0.49, cW = 0.46;
  double GD = 1 - 0.59 * exp(-0.08 * 20e-3 / 375e-6), GW = 1 - 0.61 * exp(-0.08 * 20.9e-3 / 375e-6);
  double Q = 2450 * 0.62 * sqrt(9.81 * pow(20.9e-3, 5)) * GD * GW * cD * pow(A, 1.5) /
             sqrt(1 + (cD / cW) * (cD / cW) * A);
  SF_CHECK_REL(t, r.mass_flow_rate, Q, 1e-12);
  SF_CHECK_REL(t, r.A_c, (0.46 / 0.49) * (0.46 / 0.49), 1e-12);
  SF_CHECK_INT(t, r.regime, SF_REGIME_WALL_FRICTION); /* A = 0.957 > A_c = 0.881 */
  in.c_D = 0.6;
  in.c_W = 0.9;
  SF_CHECK_INT(t, sf_predict(&in, &r, NULL), SF_OK);
  SF_CHECK_REL(t, r.Q_A, 0.6 * pow(A, 1.5) / sqrt(1 + (0.6 / 0.9) * (0.6 / 0.9) * A), 1e-12);
  SF_CHECK_INT(t, r.regime, SF_REGIME_HAGEN_BEVERLOO); /* A_c = 2.25 */
}

static void regime_switches_at_the_asymptotes_crossing(sf_test *t) {
  double Ac = (0.68 / 0.51) * (0.68 / 0.51);
  sf_predict_input in = sf_predict_default_input(SF_SILO_RECT);
  in.W = 10e-3;
  in.d = 190e-6;
  sf_predict_result r;
  in.D = 0.99 * Ac * in.W;
  SF_CHECK_INT(t, sf_predict(&in, &r, NULL), SF_OK);
  SF_CHECK_INT(t, r.regime, SF_REGIME_HAGEN_BEVERLOO);
  in.D = 1.01 * Ac * in.W;
  SF_CHECK_INT(t, sf_predict(&in, &r, NULL), SF_OK);
  SF_CHECK_INT(t, r.regime, SF_REGIME_WALL_FRICTION);
  /* Asymptotes: Q_A -> c_D A^1.5 for A -> 0, c_W A for A -> infinity (relative deviation
   * (c_D/c_W)^2 A / 2 resp. A_c / (2 A) to first order). */
  in.D = 1e-3 * in.W;
  SF_CHECK_INT(t, sf_predict(&in, &r, NULL), SF_OK);
  SF_CHECK_REL(t, r.Q_A, 0.51 * pow(1e-3, 1.5), 1e-3);
  in.D = 1e3 * in.W;
  SF_CHECK_INT(t, sf_predict(&in, &r, NULL), SF_OK);
  SF_CHECK_REL(t, r.Q_A, 0.68 * 1e3, 1e-3);
}

static void warnings_flag_extrapolation(sf_test *t) {
  sf_predict_input in = sf_predict_default_input(SF_SILO_RECT);
  in.D = 10e-3;
  in.W = 10e-3;
  in.d = 190e-6;
  sf_predict_result r;
  SF_CHECK_INT(t, sf_predict(&in, &r, NULL), SF_OK);
  SF_CHECK_INT(t, r.warning_flags, 0);
  SF_CHECK_INT(t, r.nwarnings, 0);
  in.D = 2.7e-3;
  in.W = 3.5e-3;
  in.d = 1e-3; /* 2.7 beads across D */
  SF_CHECK_INT(t, sf_predict(&in, &r, NULL), SF_OK);
  SF_CHECK(t, r.warning_flags & SF_PREDICT_WARN_FEW_BEADS);
  SF_CHECK(t, r.warning_flags & SF_PREDICT_WARN_SIZE_EFFECT);
  SF_CHECK(t, r.nwarnings >= 2 && strstr(r.warnings[0], "beads") != NULL);
  in.D = 50e-3; /* A = 14.3 > 10 */
  in.d = 190e-6;
  SF_CHECK_INT(t, sf_predict(&in, &r, NULL), SF_OK);
  SF_CHECK(t, r.warning_flags & SF_PREDICT_WARN_A_RANGE);
  SF_CHECK(t, r.warning_flags & SF_PREDICT_WARN_SIZE_RANGE);
  in.geometry = SF_SILO_CYL;
  in.D = 30e-3;
  in.W = 130e-3; /* arc longer than pi * 40 mm */
  SF_CHECK_INT(t, sf_predict(&in, &r, NULL), SF_OK);
  SF_CHECK(t, r.warning_flags & SF_PREDICT_WARN_GEOMETRY);
  double lo, hi;
  sf_predict_measured_A_span(SF_SILO_RECT, &lo, &hi);
  SF_CHECK_REL(t, lo, 2.7 / 40, 1e-12);
  SF_CHECK_REL(t, hi, 35 / 3.5, 1e-12);
  sf_predict_measured_A_span(SF_SILO_CYL, &lo, &hi);
  SF_CHECK_REL(t, lo, 5 / 62.8, 1e-12);
  SF_CHECK_REL(t, hi, 41.5 / 5, 1e-12);
}

static void bad_input_is_rejected(sf_test *t) {
  sf_predict_input in = sf_predict_default_input(SF_SILO_RECT);
  in.D = 10e-3;
  in.W = 0.0;
  in.d = 190e-6;
  sf_predict_result r;
  sf_error err;
  SF_CHECK_INT(t, sf_predict(&in, &r, &err), SF_ERR_INPUT);
  SF_CHECK(t, strncmp(err.message, "W = 0", 5) == 0);
  in.W = 3.5e-3;
  in.phi_b = 1.5;
  SF_CHECK_INT(t, sf_predict(&in, &r, &err), SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "phi") != NULL && strstr(err.message, "(0, 1]") != NULL);
  in.phi_b = 0.6;
  in.c_D = -1;
  SF_CHECK_INT(t, sf_predict(&in, &r, &err), SF_ERR_INPUT);
  in.c_D = NAN;
  SF_CHECK_INT(t, sf_predict(&in, &r, &err), SF_ERR_INPUT);
  sf_silo_shape g;
  SF_CHECK(t, sf_silo_shape_parse("cyl", &g) && g == SF_SILO_CYL);
  SF_CHECK(t, !sf_silo_shape_parse("square", &g));
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(model_example_rect), SF_TEST_ENTRY(cylindrical_constants_and_overrides),
      SF_TEST_ENTRY(regime_switches_at_the_asymptotes_crossing),
      SF_TEST_ENTRY(warnings_flag_extrapolation), SF_TEST_ENTRY(bad_input_is_rejected)};
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
