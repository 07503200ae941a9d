/* cmd_predict.c — `siloflow predict`: the engineering flow-rate correlation (predict.h)
 * for one orifice or a range of orifice heights, as text, JSON (cJSON) or a figure.
 *
 * Lengths take unit suffixes through sf_parse_quantity; `--D START:STOP:COUNT` is a
 * linear range. Every input problem is reported with the option's name and accepted
 * range, exit status 2. docs/predict.md shows real output. */
#include <cjson/cJSON.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "cli/cli.h"
#include "siloflow/case.h"
#include "siloflow/figure.h"
#include "siloflow/log.h"
#include "siloflow/predict.h"

static const sf_cli_option options[] = {
    {"--geometry", "rect|cyl",
     "silo: rectangular (W = silo thickness) or cylindrical 40 mm tube (W = arc); default rect"},
    {"--D", "LENGTH[:LENGTH:N]",
     "orifice height, e.g. 10mm; START:STOP:N for N heights evenly spaced (required)"},
    {"--W", "LENGTH",
     "orifice width: silo thickness (rect) or arc length (cyl), e.g. 3.5mm (required)"},
    {"--d", "LENGTH", "bead diameter, e.g. 190um (required)"},
    {"--phi", "X", "bulk packing fraction phi_b, (0, 1] (default 0.6)"},
    {"--rho", "DENSITY", "grain density rho_p in kg/m^3 (default 2500)"},
    {"--g", "ACCEL", "gravity in m/s^2 (default 9.81)"},
    {"--cD", "X", "override the geometry's c_D (rect 0.51, cyl 0.49)"},
    {"--cW", "X", "override the geometry's c_W (rect 0.68, cyl 0.46)"},
    {"--json", NULL, "print one JSON object (an array of objects for a range of D)"},
    {"--plot", "FILE.png", "draw Q versus D (with FILE.dat and FILE.gp beside it)"},
    {0, 0, 0}};

static const char details[] =
    "Evaluates Q = rho_p phi_b sqrt(g W^5) G_D(D/d) G_W(W/d) c_D A^1.5 / sqrt(1 + (c_D/c_W)^2 A),\n"
    "A = D/W, with the constants measured with glass beads (docs/model.md section 5), and the "
    "mean\n"
    "outlet velocity u_D = Q / (rho_p phi_b W D). The regime is hagen-beverloo below the\n"
    "crossover A_c = (c_W/c_D)^2 of the two asymptotes and wall-friction above it. Warnings\n"
    "flag extrapolation: few beads across the orifice, strong size effects (G < 0.9), A, D, W\n"
    "or d outside the measured ranges, an arc longer than the tube. See docs/predict.md.";

typedef struct {
  sf_predict_input in;
  double D_start, D_stop;
  int count; /* 1: a single D */
  bool json;
  const char *plot;
} predict_args;

static int bad(const char *option, const char *message) {
  fprintf(stderr, "siloflow predict: %s: %s\n", option, message);
  return 2;
}

static int parse_value(const char *option, const char *text, sf_unit unit, double *value) {
  sf_error err;
  if (sf_parse_quantity(text, unit, value, &err) != SF_OK) return bad(option, err.message);
  return 0;
}

static int parse_D(const char *text, predict_args *a) {
  const char *c1 = strchr(text, ':');
  if (!c1) {
    a->count = 1;
    return parse_value("--D", text, SF_UNIT_LENGTH, &a->D_start);
  }
  const char *c2 = strchr(c1 + 1, ':');
  if (!c2 || strchr(c2 + 1, ':')) return bad("--D", "a range is START:STOP:COUNT, e.g. 5mm:40mm:8");
  char start[64], stop[64];
  snprintf(start, sizeof start, "%.*s", (int)(c1 - text), text);
  snprintf(stop, sizeof stop, "%.*s", (int)(c2 - c1 - 1), c1 + 1);
  if (parse_value("--D", start, SF_UNIT_LENGTH, &a->D_start) ||
      parse_value("--D", stop, SF_UNIT_LENGTH, &a->D_stop))
    return 2;
  char *end = NULL;
  long n = strtol(c2 + 1, &end, 10);
  if (end == c2 + 1 || *end != '\0' || n < 2 || n > 100000)
    return bad("--D", "the COUNT of a range START:STOP:COUNT must be an integer in [2, 100000]");
  a->count = (int)n;
  return 0;
}

static int parse_args(int argc, char **argv, predict_args *a) {
  bool have_D = false, have_W = false, have_d = false;
  sf_silo_shape geometry = SF_SILO_RECT;
  const char *values[9] = {0};
  for (int i = 1; i < argc;) {
    const char *v = NULL;
    bool missing = false;
    if (sf_cli_take(argc, argv, &i, "--geometry", &v, &missing)) {
      if (missing) return 2;
      if (!sf_silo_shape_parse(v, &geometry))
        return bad("--geometry", "accepted values: rect, cyl");
    } else if (sf_cli_take(argc, argv, &i, "--D", &v, &missing)) {
      if (missing || parse_D(v, a)) return 2;
      have_D = true;
    } else if (sf_cli_take(argc, argv, &i, "--W", &v, &missing)) {
      if (missing) return 2;
      values[0] = v;
      have_W = true;
    } else if (sf_cli_take(argc, argv, &i, "--d", &v, &missing)) {
      if (missing) return 2;
      values[1] = v;
      have_d = true;
    } else if (sf_cli_take(argc, argv, &i, "--phi", &v, &missing)) {
      if (missing) return 2;
      values[2] = v;
    } else if (sf_cli_take(argc, argv, &i, "--rho", &v, &missing)) {
      if (missing) return 2;
      values[3] = v;
    } else if (sf_cli_take(argc, argv, &i, "--g", &v, &missing)) {
      if (missing) return 2;
      values[4] = v;
    } else if (sf_cli_take(argc, argv, &i, "--cD", &v, &missing)) {
      if (missing) return 2;
      values[5] = v;
    } else if (sf_cli_take(argc, argv, &i, "--cW", &v, &missing)) {
      if (missing) return 2;
      values[6] = v;
    } else if (sf_cli_take(argc, argv, &i, "--json", NULL, &missing)) {
      a->json = true;
    } else if (sf_cli_take(argc, argv, &i, "--plot", &v, &missing)) {
      if (missing) return 2;
      a->plot = v;
    } else {
      sf_cli_unknown_option(&sf_cmd_predict, argv[i]);
      return 2;
    }
  }
  a->in = sf_predict_default_input(geometry);
  if (!have_D)
    return bad("--D", "required: the orifice height, e.g. --D 10mm (or a range 5mm:40mm:8)");
  if (!have_W)
    return bad(
        "--W",
        "required: the orifice width (rect: silo thickness; cyl: arc length), e.g. --W 3.5mm");
  if (!have_d) return bad("--d", "required: the bead diameter, e.g. --d 190um");
  static const char *const names[7] = {"--W", "--d", "--phi", "--rho", "--g", "--cD", "--cW"};
  static const sf_unit units[7] = {SF_UNIT_LENGTH, SF_UNIT_LENGTH, SF_UNIT_NONE, SF_UNIT_DENSITY,
                                   SF_UNIT_ACCEL,  SF_UNIT_NONE,   SF_UNIT_NONE};
  double *targets[7] = {&a->in.W, &a->in.d,   &a->in.phi_b, &a->in.rho_p,
                        &a->in.g, &a->in.c_D, &a->in.c_W};
  for (int k = 0; k < 7; k++)
    if (values[k] && parse_value(names[k], values[k], units[k], targets[k])) return 2;
  if ((values[5] && !(a->in.c_D > 0)) || (values[6] && !(a->in.c_W > 0)))
    return bad(values[5] && !(a->in.c_D > 0) ? "--cD" : "--cW", "must be > 0 (accepted (0, 10])");
  a->in.D = a->D_start;
  return 0;
}

static double D_at(const predict_args *a, int k) {
  return a->count == 1 ? a->D_start : a->D_start + (a->D_stop - a->D_start) * k / (a->count - 1);
}

static const char *warning_tags(unsigned flags, char *buf, size_t n) {
  static const char *const tags[] = {"few-beads",  "size-effect", "A-range",
                                     "size-range", "geometry",    "packing"};
  buf[0] = '\0';
  size_t used = 0;
  for (int b = 0; b < 6; b++)
    if (flags & (1u << b)) {
      int w = snprintf(buf + used, n - used, "%s%s", used ? "," : "", tags[b]);
      if (w < 0 || (size_t)w >= n - used) break;
      used += (size_t)w;
    }
  if (!buf[0]) snprintf(buf, n, "-");
  return buf;
}

static cJSON *result_json(const predict_args *a, const sf_predict_input *in,
                          const sf_predict_result *r) {
  cJSON *o = cJSON_CreateObject();
  cJSON_AddStringToObject(o, "geometry", sf_silo_shape_name(in->geometry));
  cJSON_AddNumberToObject(o, "D", in->D);
  cJSON_AddNumberToObject(o, "W", in->W);
  cJSON_AddNumberToObject(o, "d", in->d);
  cJSON_AddNumberToObject(o, "phi_b", in->phi_b);
  cJSON_AddNumberToObject(o, "rho_p", in->rho_p);
  cJSON_AddNumberToObject(o, "g", in->g);
  cJSON_AddNumberToObject(o, "c_D", r->c_D);
  cJSON_AddNumberToObject(o, "c_W", r->c_W);
  cJSON_AddNumberToObject(o, "A", r->A);
  cJSON_AddNumberToObject(o, "A_c", r->A_c);
  cJSON_AddNumberToObject(o, "G_D", r->G_D);
  cJSON_AddNumberToObject(o, "G_W", r->G_W);
  cJSON_AddNumberToObject(o, "Q_A", r->Q_A);
  cJSON_AddNumberToObject(o, "mass_flow_rate", r->mass_flow_rate);
  cJSON_AddNumberToObject(o, "u_D", r->u_D);
  cJSON_AddStringToObject(o, "regime", sf_regime_name(r->regime));
  cJSON *w = cJSON_AddArrayToObject(o, "warnings");
  for (int k = 0; k < r->nwarnings; k++)
    cJSON_AddItemToArray(w, cJSON_CreateString(r->warnings[k]));
  (void)a;
  return o;
}

static void print_single(const sf_predict_input *in, const sf_predict_result *r) {
  printf("%s silo: D = %.4g mm, W = %.4g mm, d = %.4g um, phi_b = %.3g, rho_p = %.4g kg/m^3\n",
         in->geometry == SF_SILO_CYL ? "cylindrical (40 mm tube)" : "rectangular", in->D * 1e3,
         in->W * 1e3, in->d * 1e6, in->phi_b, in->rho_p);
  printf("  mass flow rate   Q   = %.4g g/s (%.4e kg/s)\n", r->mass_flow_rate * 1e3,
         r->mass_flow_rate);
  printf("  outlet velocity  u_D = %.4g m/s (%.4g cm/s)\n", r->u_D, r->u_D * 100);
  printf("  aspect ratio     A   = %.4g (crossover A_c = (c_W/c_D)^2 = %.4g)\n", r->A, r->A_c);
  printf("  regime               = %s\n", sf_regime_name(r->regime));
  printf("  size factors     G_D = %.4f, G_W = %.4f\n", r->G_D, r->G_W);
  printf("  constants        c_D = %.4g, c_W = %.4g, Q_A = %.4g\n", r->c_D, r->c_W, r->Q_A);
  for (int k = 0; k < r->nwarnings; k++) printf("  warning: %s\n", r->warnings[k]);
}

enum { CURVE_POINTS = 200 };

/* Q versus D: the predicted points, the law as a curve over their span (D/4..4D for a
 * single D) and its two asymptotes, Hagen-Beverloo c_D A^1.5 and wall friction c_W A
 * (each with the same G_D G_W), which cross at D = A_c W. */
static int draw(const predict_args *a, const double *D, const double *Q, int n) {
  sf_logger log;
  sf_logger_init(&log, false);
  sf_plotter *p = sf_plotter_create(&log);
  double *buf = malloc((2 * (size_t)n + 4 * CURVE_POINTS) * sizeof *buf);
  if (!p || !buf) {
    free(buf);
    sf_plotter_destroy(&p);
    fprintf(stderr, "siloflow predict: out of memory\n");
    return 4;
  }
  double *x = buf, *y = buf + n, *cx = buf + 2 * n, *cy = cx + CURVE_POINTS;
  double *hb = cy + CURVE_POINTS, *wf = hb + CURVE_POINTS;
  double lo = INFINITY, hi = 0, ymax = 0;
  for (int k = 0; k < n; k++) {
    x[k] = D[k] * 1e3;
    y[k] = Q[k] * 1e3;
    lo = fmin(lo, D[k]);
    hi = fmax(hi, D[k]);
  }
  if (n == 1) {
    lo /= 4;
    hi *= 4;
  }
  for (int k = 0; k < CURVE_POINTS; k++) {
    sf_predict_input in = a->in;
    in.D = lo + (hi - lo) * k / (CURVE_POINTS - 1);
    sf_predict_result r;
    cx[k] = in.D * 1e3;
    cy[k] = hb[k] = wf[k] = NAN;
    if (sf_predict(&in, &r, NULL) != SF_OK) continue;
    cy[k] = r.mass_flow_rate * 1e3;
    hb[k] = cy[k] * r.c_D * pow(r.A, 1.5) / r.Q_A;
    wf[k] = cy[k] * r.c_W * r.A / r.Q_A;
    ymax = fmax(ymax, cy[k]);
  }
  char title[160];
  snprintf(title, sizeof title, "%s silo, W = %.3g mm, d = %.3g um, phi_b = %.3g",
           a->in.geometry == SF_SILO_CYL ? "cylindrical" : "rectangular", a->in.W * 1e3,
           a->in.d * 1e6, a->in.phi_b);
  sf_series s[4] = {
      {"eq. 3.4 with G_D G_W", cx, cy, NULL, CURVE_POINTS, SF_SERIES_LINES},
      {"Hagen-Beverloo asymptote c_D A^{1.5}", cx, hb, NULL, CURVE_POINTS, SF_SERIES_LINES},
      {"wall-friction asymptote c_W A", cx, wf, NULL, CURVE_POINTS, SF_SERIES_LINES},
      {"requested D", x, y, NULL, (size_t)n, SF_SERIES_POINTS}};
  sf_figure fig;
  memset(&fig, 0, sizeof fig);
  fig.title = title;
  fig.xlabel = "orifice height D (mm)";
  fig.ylabel = "mass flow rate Q (g/s)";
  fig.xmin = lo * 1e3;
  fig.xmax = hi * 1e3;
  fig.ymin = 0;
  fig.ymax = 1.3 * ymax;
  fig.series = s;
  fig.nseries = 4;
  sf_error err;
  sf_status st = sf_figure_write(p, &fig, a->plot, &err);
  free(buf);
  sf_plotter_destroy(&p);
  if (st != SF_OK) {
    fprintf(stderr, "siloflow predict: --plot %s: %s\n", a->plot, err.message);
    return sf_status_exit_code(st);
  }
  return 0;
}

static int cmd_main(const sf_cli_command *self, int argc, char **argv) {
  (void)self;
  predict_args a;
  memset(&a, 0, sizeof a);
  a.count = 1;
  int rc = parse_args(argc, argv, &a);
  if (rc) return rc;
  int n = a.count;
  double *D = malloc((size_t)n * sizeof *D), *Q = malloc((size_t)n * sizeof *Q);
  sf_predict_result *res = malloc((size_t)n * sizeof *res);
  if (!D || !Q || !res) {
    free(D);
    free(Q);
    free(res);
    fprintf(stderr, "siloflow predict: out of memory\n");
    return 4;
  }
  for (int k = 0; k < n && rc == 0; k++) {
    sf_predict_input in = a.in;
    in.D = D[k] = D_at(&a, k);
    sf_error err;
    if (sf_predict(&in, &res[k], &err) != SF_OK) {
      fprintf(stderr, "siloflow predict: --%s\n", err.message);
      rc = 2;
      break;
    }
    Q[k] = res[k].mass_flow_rate;
  }
  if (rc == 0) {
    if (a.json) {
      cJSON *root = NULL;
      if (n == 1) {
        sf_predict_input in = a.in;
        root = result_json(&a, &in, &res[0]);
      } else {
        root = cJSON_CreateArray();
        for (int k = 0; k < n; k++) {
          sf_predict_input in = a.in;
          in.D = D[k];
          cJSON_AddItemToArray(root, result_json(&a, &in, &res[k]));
        }
      }
      char *text = cJSON_Print(root);
      if (text) printf("%s\n", text);
      free(text);
      cJSON_Delete(root);
    } else if (n == 1) {
      print_single(&a.in, &res[0]);
    } else {
      printf("# %s silo, W = %.4g mm, d = %.4g um, phi_b = %.3g, rho_p = %.4g kg/m^3, A_c = %.4g\n",
             sf_silo_shape_name(a.in.geometry), a.in.W * 1e3, a.in.d * 1e6, a.in.phi_b, a.in.rho_p,
             res[0].A_c);
      printf("# %9s %9s %11s %11s %10s %7s %7s  %-15s %s\n", "D_mm", "A", "Q_g_per_s", "Q_kg_per_s",
             "u_D_m_s", "G_D", "G_W", "regime", "warnings");
      for (int k = 0; k < n; k++) {
        char tags[96];
        printf("  %9.4g %9.4g %11.5g %11.4e %10.4g %7.4f %7.4f  %-15s %s\n", D[k] * 1e3, res[k].A,
               Q[k] * 1e3, Q[k], res[k].u_D, res[k].G_D, res[k].G_W, sf_regime_name(res[k].regime),
               warning_tags(res[k].warning_flags, tags, sizeof tags));
      }
    }
    fflush(stdout);
    if (a.plot) rc = draw(&a, D, Q, n);
  }
  free(D);
  free(Q);
  free(res);
  return rc;
}

const sf_cli_command sf_cmd_predict = {
    "predict",
    "--D LENGTH[:LENGTH:N] --W LENGTH --d LENGTH [options]",
    "engineering flow-rate prediction from the measured correlation (no simulation)",
    details,
    options,
    cmd_main};
