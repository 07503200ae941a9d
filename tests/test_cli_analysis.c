/* test_cli_analysis.c — `siloflow predict` and `siloflow fit` run as processes: JSON keys
 * and values (parsed with cJSON), the range table's row count, figures written, exit
 * status 2 on bad input. Usage: test_cli_analysis PATH_TO_SILOFLOW [TEST]. */
#define _POSIX_C_SOURCE 200809L
#include <cjson/cJSON.h>
#include <stdlib.h>
#include <sys/wait.h>
#include <unistd.h>

#include "sf_test.h"

static const char *cli = "siloflow";

/* Runs `cli ARGS`, captures stdout into a malloc'ed string (*out, may be NULL), returns
 * the exit status (-1 if it could not run). stderr is discarded. */
static int run(const char *args, char **out) {
  char cmd[2048];
  snprintf(cmd, sizeof cmd, "'%s' %s 2>/dev/null", cli, args);
  FILE *p = popen(cmd, "r");
  if (!p) return -1;
  size_t cap = 4096, len = 0;
  char *buf = malloc(cap);
  size_t got;
  while (buf && (got = fread(buf + len, 1, cap - len - 1, p)) > 0) {
    len += got;
    if (len + 1 >= cap) {
      char *grown = realloc(buf, cap * 2);
      if (!grown) break;
      buf = grown;
      cap *= 2;
    }
  }
  if (buf) buf[len] = '\0';
  int status = pclose(p);
  if (out)
    *out = buf;
  else
    free(buf);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

static double number(const cJSON *o, const char *key) {
  const cJSON *v = cJSON_GetObjectItemCaseSensitive(o, key);
  return cJSON_IsNumber(v) ? v->valuedouble : NAN;
}

static void predict_json_has_the_contract_keys(sf_test *t) {
  char *out = NULL;
  SF_CHECK_INT(t, run("predict --geometry rect --D 10mm --W 3.5mm --d 190um --json", &out), 0);
  cJSON *o = out ? cJSON_Parse(out) : NULL;
  SF_CHECK(t, cJSON_IsObject(o));
  if (cJSON_IsObject(o)) {
    static const char *const keys[] = {"mass_flow_rate", "u_D", "A", "regime", "G_D", "G_W"};
    for (int k = 0; k < 6; k++) SF_CHECK(t, cJSON_GetObjectItemCaseSensitive(o, keys[k]) != NULL);
    /* docs/model.md §5 by hand (see test_predict.c): Q = 4.790 g/s, u_D = 9.124 cm/s. */
    SF_CHECK_REL(t, number(o, "mass_flow_rate"), 4.790e-3, 1e-3);
    SF_CHECK_REL(t, number(o, "u_D"), 0.09124, 1e-3);
    SF_CHECK_REL(t, number(o, "A"), 10.0 / 3.5, 1e-12);
    const cJSON *regime = cJSON_GetObjectItemCaseSensitive(o, "regime");
    SF_CHECK(t, cJSON_IsString(regime) && strcmp(regime->valuestring, "wall-friction") == 0);
  }
  cJSON_Delete(o);
  free(out);
  /* Thick silo: Hagen–Beverloo regime. */
  SF_CHECK_INT(t, run("predict --D 10mm --W 40mm --d 190um --json", &out), 0);
  o = out ? cJSON_Parse(out) : NULL;
  const cJSON *regime = cJSON_GetObjectItemCaseSensitive(o, "regime");
  SF_CHECK(t, cJSON_IsString(regime) && strcmp(regime->valuestring, "hagen-beverloo") == 0);
  cJSON_Delete(o);
  free(out);
}

static void predict_range_rows(sf_test *t) {
  char *out = NULL;
  SF_CHECK_INT(t, run("predict --D 5mm:40mm:8 --W 10mm --d 190um", &out), 0);
  int rows = 0;
  for (char *line = out ? strtok(out, "\n") : NULL; line; line = strtok(NULL, "\n"))
    if (line[0] != '#') rows++;
  SF_CHECK_INT(t, rows, 8);
  free(out);
  SF_CHECK_INT(t, run("predict --D 5mm:40mm:8 --W 10mm --d 190um --json --geometry cyl", &out), 0);
  cJSON *a = out ? cJSON_Parse(out) : NULL;
  SF_CHECK(t, cJSON_IsArray(a) && cJSON_GetArraySize(a) == 8);
  if (cJSON_IsArray(a) && cJSON_GetArraySize(a) == 8) {
    SF_CHECK_REL(t, number(cJSON_GetArrayItem(a, 0), "D"), 5e-3, 1e-12);
    SF_CHECK_REL(t, number(cJSON_GetArrayItem(a, 7), "D"), 40e-3, 1e-12);
    /* Q grows with D at fixed W. */
    for (int k = 1; k < 8; k++)
      SF_CHECK(t, number(cJSON_GetArrayItem(a, k), "mass_flow_rate") >
                      number(cJSON_GetArrayItem(a, k - 1), "mass_flow_rate"));
  }
  cJSON_Delete(a);
  free(out);
}

static void predict_plot_files(sf_test *t) {
  remove("cli_predict_plot.png");
  remove("cli_predict_plot.dat");
  remove("cli_predict_plot.gp");
  SF_CHECK_INT(
      t, run("predict --D 5mm:40mm:4 --W 10mm --d 190um --plot cli_predict_plot.png", NULL), 0);
  SF_CHECK(t, access("cli_predict_plot.dat", R_OK) == 0);
  SF_CHECK(t, access("cli_predict_plot.gp", R_OK) == 0);
}

static void predict_bad_input_exits_2(sf_test *t) {
  SF_CHECK_INT(t, run("predict --D -1mm --W 3.5mm --d 190um", NULL), 2);
  SF_CHECK_INT(t, run("predict --D 10parsecs --W 3.5mm --d 190um", NULL), 2);
  SF_CHECK_INT(t, run("predict --W 3.5mm --d 190um", NULL), 2);
  SF_CHECK_INT(t, run("predict --D 10mm --W 3.5mm --d 190um --geometry hexagonal", NULL), 2);
  SF_CHECK_INT(t, run("predict --D 10mm --W 3.5mm --d 190um --phi 1.5", NULL), 2);
  SF_CHECK_INT(t, run("predict --D 10mm:20mm --W 3.5mm --d 190um", NULL), 2);
  SF_CHECK_INT(t, run("predict --D 10mm --W 3.5mm --d 190um --frobnicate", NULL), 2);
}

/* Eq. 3.4 data without noise on the 8 x 6 experimental matrix: the fit returns the
 * constants to the solver's tolerance. */
static void write_eq34_table(const char *path) {
  FILE *f = fopen(path, "w");
  if (!f) return;
  static const double Ds[] = {2.7e-3, 5.4e-3, 10e-3, 15e-3, 20e-3, 25e-3, 30e-3, 35e-3};
  static const double Ws[] = {3.5e-3, 5e-3, 10e-3, 20e-3, 30e-3, 40e-3};
  fprintf(f, "# D, W in m; Q in kg/s\nD,W,Q,phi_b,rho_p\n");
  for (int i = 0; i < 8; i++)
    for (int j = 0; j < 6; j++) {
      double A = Ds[i] / Ws[j], r = 0.5 / 0.7;
      /* a deterministic +-2 % wiggle so that the residuals are not zero */
      double wiggle = 1 + 0.02 * ((i + j) % 2 ? 1 : -1);
      double Q = 2500 * 0.6 * sqrt(9.81 * pow(Ws[j], 5)) * 0.5 * pow(A, 1.5) / sqrt(1 + r * r * A) *
                 wiggle;
      fprintf(f, "%.17g,%.17g,%.17g,0.6,2500\n", Ds[i], Ws[j], Q);
    }
  fclose(f);
}

static void fit_json_has_parameters_errors_and_quality(sf_test *t) {
  write_eq34_table("cli_fit_34.csv");
  char *out = NULL;
  remove("cli_fit_34.json");
  SF_CHECK_INT(
      t,
      run("fit --law 3.4 cli_fit_34.csv --json --output cli_fit_34.json --plot cli_fit_34.png",
          &out),
      0);
  cJSON *o = out ? cJSON_Parse(out) : NULL;
  SF_CHECK(t, cJSON_IsObject(o));
  const cJSON *p = cJSON_GetObjectItemCaseSensitive(o, "parameters"),
              *e = cJSON_GetObjectItemCaseSensitive(o, "stderr");
  SF_CHECK(t, cJSON_IsObject(p) && cJSON_IsObject(e));
  if (cJSON_IsObject(p) && cJSON_IsObject(e)) {
    double cD = number(p, "c_D"), cW = number(p, "c_W");
    SF_CHECK_CLOSE(t, cD, 0.5, 3 * number(e, "c_D"));
    SF_CHECK_CLOSE(t, cW, 0.7, 3 * number(e, "c_W"));
    SF_CHECK(t, number(e, "c_D") > 0 && number(e, "c_D") < 0.02);
  }
  /* +-2 % alternating: rms of ln(1 +- 0.02) about the fit is about 0.02. */
  SF_CHECK_CLOSE(t, number(o, "rms_residual"), 0.02, 0.005);
  SF_CHECK(t, number(o, "r2") > 0.99 && number(o, "r2") <= 1.0);
  SF_CHECK(t, cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(o, "converged")));
  cJSON_Delete(o);
  free(out);
  SF_CHECK(t, access("cli_fit_34.json", R_OK) == 0);
  SF_CHECK(t, access("cli_fit_34.gp", R_OK) == 0);
  /* Text output names the parameters. */
  SF_CHECK_INT(t, run("fit --law 3.2 cli_fit_34.csv --A-max 0.5", &out), 0);
  SF_CHECK(t, out && strstr(out, "c_D") && strstr(out, "R^2"));
  free(out);
}

static void fit_bad_file_or_columns_exits_2(sf_test *t) {
  /* a file that cannot be read is an input/output error, as everywhere else */
  SF_CHECK_INT(t, run("fit --law 3.4 no_such_table.csv", NULL), 4);
  SF_CHECK_INT(t, run("fit --law A3 cli_fit_34.csv", NULL), 2);  /* no y_over_R column */
  SF_CHECK_INT(t, run("fit --law 3.7 cli_fit_34.csv", NULL), 2); /* unknown law */
  SF_CHECK_INT(t, run("fit cli_fit_34.csv", NULL), 2);           /* no --law */
  FILE *f = fopen("cli_fit_bad.csv", "w");
  if (f) {
    fprintf(f, "D,W,Q\n0.01,0.0035,abc\n");
    fclose(f);
  }
  SF_CHECK_INT(t, run("fit --law 3.4 cli_fit_bad.csv", NULL), 2);
}

/* Rows at a single A cannot determine the two constants of law 3.4 (it "converged" with
 * R^2 = 0 and 63 % / 144 % standard errors): the fit is refused, exit status 2. */
static void fit_at_a_single_A_is_refused(sf_test *t) {
  FILE *f = fopen("cli_fit_one_A.csv", "w");
  if (!f) return;
  fprintf(f,
          "D,W,Q\n0.01,0.004,0.00200\n0.01,0.004,0.00210\n0.01,0.004,0.00205\n"
          "0.01,0.004,0.00198\n");
  fclose(f);
  char *out = NULL;
  SF_CHECK_INT(t, run("fit --law 3.4 cli_fit_one_A.csv", &out), 2);
  SF_CHECK(t, out && !strstr(out, "c_W")); /* no constants reported */
  free(out);
  /* one parameter (law 3.2) is determined by one A */
  SF_CHECK_INT(t, run("fit --law 3.2 cli_fit_one_A.csv", NULL), 0);
}

/* Skipped rows are named by their line with the reason (a negative D is not "outside the A
 * filter"), and a UTF-8 byte-order mark before the header is not part of the name "D". */
static void fit_names_skipped_rows_and_strips_a_bom(sf_test *t) {
  FILE *f = fopen("cli_fit_bom.csv", "w");
  if (!f) return;
  fprintf(f,
          "\xEF\xBB\xBF"
          "D,W,Q\n0.01,0.004,0.002\n-0.02,0.004,0.0021\n0.02,0.004,0.005\n"
          "0.03,0.004,0.009\n,0.004,0.001\n0.015,0.004,0.003\n0.05,0.004,0.0001\n");
  fclose(f);
  char *out = NULL;
  SF_CHECK_INT(t, run("fit --law 3.4 --A-max 10 cli_fit_bom.csv", &out), 0);
  printf("%s", out ? out : "");
  SF_CHECK(t, out && strstr(out, "3 rows skipped"));
  SF_CHECK(t, out && strstr(out, "line 3: D = -0.02 is not positive"));
  SF_CHECK(t, out && strstr(out, "line 6: D is empty or NaN"));
  SF_CHECK(t, out && strstr(out, "line 8: A = 12.5 is outside the A filter"));
  SF_CHECK(t,
           out && strstr(out, "c_D        = ") && strstr(strstr(out, "c_D        = "), "R^2 = "));
  free(out);
  SF_CHECK_INT(t, run("fit --law 3.4 --A-max 10 cli_fit_bom.csv --json", &out), 0);
  cJSON *o = out ? cJSON_Parse(out) : NULL;
  const cJSON *rows = cJSON_GetObjectItemCaseSensitive(o, "skipped_rows");
  SF_CHECK(t, cJSON_IsString(rows) && strstr(rows->valuestring, "line 3: D = -0.02"));
  SF_CHECK(t, cJSON_IsFalse(cJSON_GetObjectItemCaseSensitive(o, "r2_below_threshold")));
  cJSON_Delete(o);
  free(out);
}

/* A fit whose law does not describe the data (here a lopsided outlet profile, as the
 * continuum's, fitted with the symmetric A4 profile) says so: R^2 below the threshold gives
 * a warning and r2_below_threshold in the JSON. */
static void fit_below_the_R2_threshold_warns(sf_test *t) {
  FILE *f = fopen("cli_fit_lopsided.csv", "w");
  if (!f) return;
  fprintf(f, "y_over_R,u\n");
  for (int i = 0; i < 21; i++) {
    double s = -0.95 + 0.095 * i;
    fprintf(f, "%.17g,%.17g\n", s, 0.2 + 0.8 * (1 + s) * (1 + s) * (1 - s) * (1 - s > 0));
  }
  fclose(f);
  char *out = NULL;
  SF_CHECK_INT(t, run("fit --law A4 cli_fit_lopsided.csv --json", &out), 0);
  cJSON *o = out ? cJSON_Parse(out) : NULL;
  printf("  lopsided profile: R^2 = %g\n", number(o, "r2"));
  SF_CHECK(t, number(o, "r2") < 0.9);
  SF_CHECK(t, cJSON_IsTrue(cJSON_GetObjectItemCaseSensitive(o, "r2_below_threshold")));
  cJSON_Delete(o);
  free(out);
  SF_CHECK_INT(t, run("fit --law A4 cli_fit_lopsided.csv", &out), 0);
  SF_CHECK(t, out && strstr(out, "warning: R^2 = ") && strstr(out, "do not use its constants"));
  free(out);
}

static void fit_outlet_means_gives_four_laws(sf_test *t) {
  FILE *f = fopen("cli_fit_2d.csv", "w");
  if (!f) return;
  fprintf(f, "D,d,phi_mean,u_mean,v_mean,Q,phi_b,rho_p\n");
  for (int i = 0; i < 16; i++) {
    double d = i < 8 ? 2e-3 : 6e-3, x = 6 + 2 * (i % 8), D = x * d, G = exp(-0.2 * x),
           sg = sqrt(9.81 * D);
    double w = 1 + 0.004 * ((i % 3) - 1);
    fprintf(f, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,0.8,2500\n", D, d,
            0.9 * 0.8 * (1 - 0.3 * G) * w, 0.6 * sg * (1 - 0.5 * G) / w,
            -0.3 * sg * (1 - 0.4 * G) * w, 0.55 * 2500 * 0.8 * D * sg * (1 - 0.6 * G) / w);
  }
  fclose(f);
  char *out = NULL;
  SF_CHECK_INT(t, run("fit --law A5-A8 cli_fit_2d.csv --json", &out), 0);
  cJSON *a = out ? cJSON_Parse(out) : NULL;
  SF_CHECK(t, cJSON_IsArray(a) && cJSON_GetArraySize(a) == 4);
  if (cJSON_IsArray(a) && cJSON_GetArraySize(a) == 4) {
    const cJSON *p0 = cJSON_GetObjectItemCaseSensitive(cJSON_GetArrayItem(a, 0), "parameters");
    const cJSON *p3 = cJSON_GetObjectItemCaseSensitive(cJSON_GetArrayItem(a, 3), "parameters");
    SF_CHECK_CLOSE(t, number(p0, "beta"), number(p3, "beta"), 0.0);
    SF_CHECK_CLOSE(t, number(p0, "xi_phi"), 0.9, 0.01);
    SF_CHECK_CLOSE(t, number(p3, "C_prime"), 0.55, 0.01);
  }
  cJSON_Delete(a);
  free(out);
}

int main(int argc, char **argv) {
  if (argc < 2) {
    fprintf(stderr, "usage: %s PATH_TO_SILOFLOW [TEST]\n", argv[0]);
    return 2;
  }
  cli = argv[1];
  static const sf_test_entry tests[] = {SF_TEST_ENTRY(predict_json_has_the_contract_keys),
                                        SF_TEST_ENTRY(predict_range_rows),
                                        SF_TEST_ENTRY(predict_plot_files),
                                        SF_TEST_ENTRY(predict_bad_input_exits_2),
                                        SF_TEST_ENTRY(fit_json_has_parameters_errors_and_quality),
                                        SF_TEST_ENTRY(fit_bad_file_or_columns_exits_2),
                                        SF_TEST_ENTRY(fit_at_a_single_A_is_refused),
                                        SF_TEST_ENTRY(fit_names_skipped_rows_and_strips_a_bom),
                                        SF_TEST_ENTRY(fit_below_the_R2_threshold_warns),
                                        SF_TEST_ENTRY(fit_outlet_means_gives_four_laws)};
  return sf_test_run(argc - 1, argv + 1, tests, sizeof tests / sizeof tests[0]);
}
