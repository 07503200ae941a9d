/* predict.c — the engineering flow-rate correlation of docs/model.md §5 with its warnings.
 *
 *   Q = rho_p phi_b sqrt(g W^5) G_D(D/d) G_W(W/d) c_D A^{3/2} / sqrt(1 + (c_D/c_W)^2 A)
 *
 * with G_l(x) = 1 - alpha_l exp(-beta_l x) and A = D/W; constants measured with glass
 * beads in a rectangular silo (L = 60 mm, W = 3.5..40 mm) and a 40 mm tube. The regime
 * boundary A_c = (c_W/c_D)^2 is where c_D A^{3/2} = c_W A. The warnings flag the places
 * where the correlation is extrapolated (see docs/predict.md for the thresholds). */
#include "siloflow/predict.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

/* Measured ranges of the experimental matrix (docs/matrix.md), m. */
#define SF_RECT_D_MIN 2.7e-3
#define SF_RECT_D_MAX 35e-3
#define SF_RECT_W_MIN 3.5e-3
#define SF_RECT_W_MAX 40e-3
#define SF_CYL_D_MIN 5e-3
#define SF_CYL_D_MAX 41.5e-3
#define SF_CYL_W_MIN 5e-3
#define SF_CYL_W_MAX 62.8e-3
#define SF_BEAD_D_MIN 124e-6
#define SF_BEAD_D_MAX 1347e-6
#define SF_CYL_TUBE_DIAMETER 40e-3
#define SF_PI 3.14159265358979323846
#define SF_FEW_BEADS 5.0 /* beads across the smaller aperture dimension */
#define SF_G_LOW 0.9     /* a finite-size factor below this changes Q by > 10 % */

sf_predict_constants sf_predict_constants_of(sf_silo_shape g) {
  if (g == SF_SILO_CYL) return (sf_predict_constants){0.49, 0.46, 0.59, 0.08, 0.61, 0.08};
  return (sf_predict_constants){0.51, 0.68, 1.0, 0.1, 0.46, 0.1};
}

sf_predict_input sf_predict_default_input(sf_silo_shape g) {
  return (sf_predict_input){g, 0.0, 0.0, 0.0, 0.6, 2500.0, 9.81, 0.0, 0.0};
}

const char *sf_regime_name(sf_regime r) {
  return r == SF_REGIME_WALL_FRICTION ? "wall-friction" : "hagen-beverloo";
}

void sf_predict_measured_A_span(sf_silo_shape g, double *A_min, double *A_max) {
  if (g == SF_SILO_CYL) {
    *A_min = SF_CYL_D_MIN / SF_CYL_W_MAX;
    *A_max = SF_CYL_D_MAX / SF_CYL_W_MIN;
  } else {
    *A_min = SF_RECT_D_MIN / SF_RECT_W_MAX;
    *A_max = SF_RECT_D_MAX / SF_RECT_W_MIN;
  }
}

static void warn(sf_predict_result *r, unsigned flag, const char *fmt, ...)
    __attribute__((format(printf, 3, 4)));
static void warn(sf_predict_result *r, unsigned flag, const char *fmt, ...) {
  r->warning_flags |= flag;
  if (r->nwarnings >= SF_PREDICT_MAX_WARNINGS) return;
  va_list ap;
  va_start(ap, fmt);
  vsnprintf(r->warnings[r->nwarnings], sizeof r->warnings[0], fmt, ap);
  va_end(ap);
  r->nwarnings++;
}

static sf_status check_range(const char *name, double v, double lo, bool lo_open, double hi,
                             const char *unit, sf_error *err) {
  bool ok = isfinite(v) && (lo_open ? v > lo : v >= lo) && v <= hi;
  if (ok) return SF_OK;
  const char *sep = unit[0] ? " " : "";
  return sf_error_set(err, SF_ERR_INPUT, "%s = %g%s%s is out of range: accepted %s%g, %g]%s%s",
                      name, v, sep, unit, lo_open ? "(" : "[", lo, hi, sep, unit);
}

sf_status sf_predict(const sf_predict_input *in, sf_predict_result *out, sf_error *err) {
  memset(out, 0, sizeof *out);
  sf_status s;
  if ((s = check_range("D", in->D, 0.0, true, 10.0, "m", err)) != SF_OK) return s;
  if ((s = check_range("W", in->W, 0.0, true, 10.0, "m", err)) != SF_OK) return s;
  if ((s = check_range("d", in->d, 0.0, true, 0.1, "m", err)) != SF_OK) return s;
  if ((s = check_range("phi", in->phi_b, 0.0, true, 1.0, "", err)) != SF_OK) return s;
  if ((s = check_range("rho", in->rho_p, 0.0, true, 1e5, "kg/m^3", err)) != SF_OK) return s;
  if ((s = check_range("g", in->g, 0.0, true, 1e3, "m/s^2", err)) != SF_OK) return s;
  if ((s = check_range("cD", in->c_D, 0.0, false, 10.0, "(0: the table value)", err)) != SF_OK)
    return s;
  if ((s = check_range("cW", in->c_W, 0.0, false, 10.0, "(0: the table value)", err)) != SF_OK)
    return s;

  sf_predict_constants k = sf_predict_constants_of(in->geometry);
  double c_D = in->c_D > 0 ? in->c_D : k.c_D;
  double c_W = in->c_W > 0 ? in->c_W : k.c_W;
  double D = in->D, W = in->W, d = in->d;
  out->c_D = c_D;
  out->c_W = c_W;
  out->A = D / W;
  out->A_c = (c_W / c_D) * (c_W / c_D);
  out->G_D = 1.0 - k.alpha_D * exp(-k.beta_D * D / d);
  out->G_W = 1.0 - k.alpha_W * exp(-k.beta_W * W / d);
  double ratio = c_D / c_W;
  out->Q_A = c_D * pow(out->A, 1.5) / sqrt(1.0 + ratio * ratio * out->A);
  out->mass_flow_rate =
      sf_flow_unit_A(in->rho_p, in->phi_b, in->g, W) * out->G_D * out->G_W * out->Q_A;
  out->u_D = out->mass_flow_rate / (in->rho_p * in->phi_b * W * D);
  out->regime = out->A < out->A_c ? SF_REGIME_HAGEN_BEVERLOO : SF_REGIME_WALL_FRICTION;

  double across = fmin(D, W) / d;
  if (across < SF_FEW_BEADS)
    warn(out, SF_PREDICT_WARN_FEW_BEADS,
         "only %.1f beads across the %s: below ~%g beads the orifice clogs and the correlation "
         "does not apply",
         across, D <= W ? "orifice height D" : "width W", SF_FEW_BEADS);
  if (out->G_D < SF_G_LOW || out->G_W < SF_G_LOW)
    warn(out, SF_PREDICT_WARN_SIZE_EFFECT,
         "strong bead-size effect (G_D = %.3f, G_W = %.3f < %.1f): Q depends on the fitted "
         "finite-size functions, expect a larger uncertainty",
         out->G_D, out->G_W, SF_G_LOW);
  double A_min, A_max;
  sf_predict_measured_A_span(in->geometry, &A_min, &A_max);
  if (out->A < A_min || out->A > A_max)
    warn(out, SF_PREDICT_WARN_A_RANGE,
         "A = %.3g is outside the measured span %.3g..%.3g: extrapolation", out->A, A_min, A_max);
  bool cyl = in->geometry == SF_SILO_CYL;
  double D_lo = cyl ? SF_CYL_D_MIN : SF_RECT_D_MIN, D_hi = cyl ? SF_CYL_D_MAX : SF_RECT_D_MAX;
  double W_lo = cyl ? SF_CYL_W_MIN : SF_RECT_W_MIN, W_hi = cyl ? SF_CYL_W_MAX : SF_RECT_W_MAX;
  if (D < D_lo || D > D_hi)
    warn(out, SF_PREDICT_WARN_SIZE_RANGE, "D = %.3g mm is outside the measured %.3g..%.3g mm",
         D * 1e3, D_lo * 1e3, D_hi * 1e3);
  if (W < W_lo || W > W_hi)
    warn(out, SF_PREDICT_WARN_SIZE_RANGE, "W = %.3g mm is outside the measured %.3g..%.3g mm",
         W * 1e3, W_lo * 1e3, W_hi * 1e3);
  if (d < SF_BEAD_D_MIN || d > SF_BEAD_D_MAX)
    warn(out, SF_PREDICT_WARN_SIZE_RANGE, "d = %.4g um is outside the measured %.0f..%.0f um",
         d * 1e6, SF_BEAD_D_MIN * 1e6, SF_BEAD_D_MAX * 1e6);
  if (cyl && W > SF_PI * SF_CYL_TUBE_DIAMETER)
    warn(out, SF_PREDICT_WARN_GEOMETRY,
         "the arc W = %.3g mm is longer than the circumference of the 40 mm tube (%.1f mm): the "
         "orifice is larger than the silo",
         W * 1e3, SF_PI * SF_CYL_TUBE_DIAMETER * 1e3);
  if (in->phi_b < 0.55 || in->phi_b > 0.65)
    warn(out, SF_PREDICT_WARN_PACKING,
         "phi_b = %.3g is unusual for glass beads (0.55..0.65): the constants were measured with "
         "phi_b ~ 0.6",
         in->phi_b);
  return SF_OK;
}
