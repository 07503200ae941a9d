/* test_io.c — run-directory policy, summary.json round trips, CSV writer.
 *
 * Every check is exact: these modules move bits, they compute nothing, so a value
 * written and read back must be the same double (compared bit for bit), and the
 * policy must refuse or allow exactly the cases of docs/outputs.md. */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <fenv.h>
#include <float.h>
#include <math.h>
#include <stdint.h>
#include <time.h>

#include "io/rundir.h"
#include "io/summary.h"
#include "sf_test.h"
#include "siloflow/csv.h"
#include "siloflow/rng.h"
#include "test_io_util.h"

static char scratch[1024];

static void rundir_default_names(sf_test *t) {
  char name[256];
  sf_error err;
  SF_CHECK_INT(t, sf_rundir_name_at("continuum-2d", 0, name, sizeof name, &err), SF_OK);
  SF_CHECK(t, strcmp(name, "runs/continuum-2d-19700101-000000") == 0);
  /* 1765543210 s = 2025-12-12 12:40:10 UTC (date -u -d @1765543210). */
  SF_CHECK_INT(t, sf_rundir_name_at("cases/my silo.ini", 1765543210, name, sizeof name, &err),
               SF_OK);
  SF_CHECK(t, strcmp(name, "runs/my_silo-20251212-124010") == 0);
  SF_CHECK_INT(t, sf_rundir_name_at("", 0, name, sizeof name, &err), SF_ERR_INPUT);
  SF_CHECK_INT(t, sf_rundir_name_at("continuum-2d", 0, name, 10, &err), SF_ERR_INPUT);
  /* The default name is the name at the current time (one of the seconds around the call). */
  time_t before = time(NULL);
  SF_CHECK_INT(t, sf_rundir_default_name("discrete-2d", name, sizeof name, &err), SF_OK);
  time_t after = time(NULL);
  bool matched = false;
  for (time_t s = before; s <= after; s++) {
    char expected[256];
    sf_rundir_name_at("discrete-2d", (int64_t)s, expected, sizeof expected, NULL);
    matched |= strcmp(expected, name) == 0;
  }
  SF_CHECK(t, matched);
}

static void rundir_new_refuses_non_empty(sf_test *t) {
  char dir[2048], file[2048];
  sf_error err;
  tio_path(dir, sizeof dir, scratch, "new/a/b");
  SF_CHECK_INT(t, sf_rundir_prepare(dir, SF_RUNDIR_NEW, &err), SF_OK); /* parents created */
  SF_CHECK(t, tio_exists(dir));
  SF_CHECK_INT(t, sf_rundir_prepare(dir, SF_RUNDIR_NEW, &err), SF_OK); /* empty: accepted */
  tio_path(file, sizeof file, dir, "flow.csv");
  SF_CHECK(t, tio_write(file, "t\n", 2));
  SF_CHECK_INT(t, sf_rundir_prepare(dir, SF_RUNDIR_NEW, &err), SF_ERR_EXISTS);
  SF_CHECK(t, strstr(err.message, "--force") && strstr(err.message, "--resume") &&
                  strstr(err.message, dir));
  SF_CHECK_INT(t, sf_status_exit_code(SF_ERR_EXISTS), 2);
  SF_CHECK(t, tio_exists(file));
  /* A file where the directory should be: an I/O error (exit 4) naming the path. */
  SF_CHECK_INT(t, sf_rundir_prepare(file, SF_RUNDIR_NEW, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, file) && strstr(err.message, strerror(ENOTDIR)));
  SF_CHECK_INT(t, sf_status_exit_code(err.status), 4);
}

static void rundir_force_empties_only_run_directories(sf_test *t) {
  char dir[2048], p[2048], outside[2048];
  sf_error err;
  tio_path(dir, sizeof dir, scratch, "force");
  SF_CHECK_INT(t, sf_rundir_prepare(dir, SF_RUNDIR_FORCE, &err), SF_OK); /* missing: created */
  tio_path(p, sizeof p, dir, "case.ini");
  SF_CHECK(t, tio_write(p, "[silo]\n", 7));
  SF_CHECK_INT(t, sf_rundir_subdir(dir, "fields", p, sizeof p, &err), SF_OK);
  tio_path(p, sizeof p, dir, "fields/f_0001.vti");
  SF_CHECK(t, tio_write(p, "x", 1));
  /* A link to a file outside: removing the run must not touch its target. */
  tio_path(outside, sizeof outside, scratch, "outside.txt");
  SF_CHECK(t, tio_write(outside, "keep", 4));
  tio_path(p, sizeof p, dir, "fields/link");
  SF_CHECK(t, symlink(outside, p) == 0);
  SF_CHECK_INT(t, sf_rundir_prepare(dir, SF_RUNDIR_FORCE, &err), SF_OK);
  tio_path(p, sizeof p, dir, "case.ini");
  SF_CHECK(t, !tio_exists(p));
  tio_path(p, sizeof p, dir, "fields");
  SF_CHECK(t, !tio_exists(p));
  SF_CHECK(t, tio_exists(dir));
  SF_CHECK_INT(t, tio_file_size(outside), 4);

  /* A folder that is not a run directory is never wiped. */
  char other[2048];
  tio_path(other, sizeof other, scratch, "precious");
  SF_CHECK(t, mkdir(other, 0777) == 0);
  tio_path(p, sizeof p, other, "thesis.tex");
  SF_CHECK(t, tio_write(p, "abc", 3));
  SF_CHECK_INT(t, sf_rundir_prepare(other, SF_RUNDIR_FORCE, &err), SF_ERR_EXISTS);
  SF_CHECK(t, strstr(err.message, "does not look like a siloflow run directory") != NULL);
  SF_CHECK_INT(t, tio_file_size(p), 3);
  /* Nor one that merely holds a log.txt, a case.ini or a summary.json: only the marker a run
   * leaves makes a run directory (a log.txt beside a thesis used to get the thesis wiped). */
  const char *looks_like[3] = {"log.txt", "case.ini", "summary.json"};
  for (int k = 0; k < 3; k++) {
    tio_path(p, sizeof p, other, looks_like[k]);
    SF_CHECK(t, tio_write(p, "x", 1));
    SF_CHECK_INT(t, sf_rundir_prepare(other, SF_RUNDIR_FORCE, &err), SF_ERR_EXISTS);
    tio_path(p, sizeof p, other, "thesis.tex");
    SF_CHECK_INT(t, tio_file_size(p), 3);
  }
  tio_path(p, sizeof p, other, SF_RUNDIR_MARKER);
  SF_CHECK(t, !tio_exists(p));
  /* In a run directory, FORCE removes what a run writes and leaves anything else. */
  tio_path(p, sizeof p, dir, "summary.json");
  SF_CHECK(t, tio_write(p, "{}", 2));
  tio_path(p, sizeof p, dir, "flow.csv.tmp");
  SF_CHECK(t, tio_write(p, "t", 1));
  tio_path(p, sizeof p, dir, "notes.txt");
  SF_CHECK(t, tio_write(p, "mine", 4));
  SF_CHECK_INT(t, sf_rundir_prepare(dir, SF_RUNDIR_FORCE, &err), SF_OK);
  tio_path(p, sizeof p, dir, "summary.json");
  SF_CHECK(t, !tio_exists(p));
  tio_path(p, sizeof p, dir, "flow.csv.tmp");
  SF_CHECK(t, !tio_exists(p));
  tio_path(p, sizeof p, dir, "notes.txt");
  SF_CHECK_INT(t, tio_file_size(p), 4);
  tio_path(p, sizeof p, dir, SF_RUNDIR_MARKER);
  SF_CHECK(t, tio_exists(p));
}

/* While a run holds its directory, a second run into it (FORCE, NEW or RESUME) is refused
 * with an I/O error (exit status 4) and removes nothing; once the first ends it may go on. */
static void rundir_is_locked_by_its_run(sf_test *t) {
  char dir[2048], p[2048];
  sf_error err;
  tio_path(dir, sizeof dir, scratch, "locked");
  int first = -1, second = -1;
  SF_CHECK_INT(t, sf_rundir_open(dir, SF_RUNDIR_NEW, &first, &err), SF_OK);
  SF_CHECK(t, first >= 0);
  tio_path(p, sizeof p, dir, "case.ini");
  SF_CHECK(t, tio_write(p, "[a]\n", 4));
  tio_path(p, sizeof p, dir, "checkpoint.h5");
  SF_CHECK(t, tio_write(p, "h5", 2));
  const sf_rundir_mode modes[3] = {SF_RUNDIR_FORCE, SF_RUNDIR_RESUME, SF_RUNDIR_NEW};
  const sf_status expected[3] = {SF_ERR_IO, SF_ERR_IO, SF_ERR_EXISTS};
  for (int k = 0; k < 3; k++) {
    SF_CHECK_INT(t, sf_rundir_open(dir, modes[k], &second, &err), expected[k]);
    SF_CHECK(t, second == -1);
    if (k < 2)
      SF_CHECK(t,
               strstr(err.message, "in use by another siloflow run") && strstr(err.message, dir));
  }
  SF_CHECK_INT(t, sf_status_exit_code(SF_ERR_IO), 4);
  tio_path(p, sizeof p, dir, "case.ini");
  SF_CHECK_INT(t, tio_file_size(p), 4);
  sf_rundir_unlock(&first);
  SF_CHECK(t, first == -1);
  SF_CHECK_INT(t, sf_rundir_open(dir, SF_RUNDIR_FORCE, &second, &err), SF_OK);
  SF_CHECK(t, !tio_exists(p));
  sf_rundir_unlock(&second);
}

static void rundir_resume_needs_a_checkpoint(sf_test *t) {
  char dir[2048], p[2048];
  sf_error err;
  tio_path(dir, sizeof dir, scratch, "resume");
  SF_CHECK_INT(t, sf_rundir_prepare(dir, SF_RUNDIR_RESUME, &err), SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "nothing to resume") != NULL);
  SF_CHECK(t, !tio_exists(dir));
  SF_CHECK(t, mkdir(dir, 0777) == 0);
  tio_path(p, sizeof p, dir, "log.txt");
  SF_CHECK(t, tio_write(p, "log", 3));
  SF_CHECK_INT(t, sf_rundir_prepare(dir, SF_RUNDIR_RESUME, &err), SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "checkpoint.h5") != NULL);
  tio_path(p, sizeof p, dir, "checkpoint.h5");
  SF_CHECK(t, tio_write(p, "h5", 2));
  SF_CHECK_INT(t, sf_rundir_prepare(dir, SF_RUNDIR_RESUME, &err), SF_OK);
  tio_path(p, sizeof p, dir, "log.txt");
  SF_CHECK_INT(t, tio_file_size(p), 3); /* nothing removed */
}

static void rundir_subdirs_on_demand(sf_test *t) {
  char dir[2048], sub[2048], p[2048];
  sf_error err;
  tio_path(dir, sizeof dir, scratch, "subdirs");
  SF_CHECK_INT(t, sf_rundir_prepare(dir, SF_RUNDIR_NEW, &err), SF_OK);
  SF_CHECK_INT(t, sf_rundir_subdir(dir, "figures", sub, sizeof sub, &err), SF_OK);
  tio_path(p, sizeof p, dir, "figures");
  SF_CHECK(t, strcmp(sub, p) == 0);
  SF_CHECK(t, tio_exists(p));
  SF_CHECK_INT(t, sf_rundir_subdir(dir, "figures", NULL, 0, &err), SF_OK);
  tio_path(p, sizeof p, dir, "particles");
  SF_CHECK(t, tio_write(p, "", 0));
  SF_CHECK_INT(t, sf_rundir_subdir(dir, "particles", NULL, 0, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, p) != NULL);
  char joined[8];
  SF_CHECK_INT(t, sf_path_join(joined, sizeof joined, "runs", "abcdef", &err), SF_ERR_IO);
  SF_CHECK_INT(t, sf_path_join(joined, sizeof joined, "a/", "b", &err), SF_OK);
  SF_CHECK(t, strcmp(joined, "a/b") == 0);
}

/* Doubles that are hard to print exactly. 0.1 + 0.2 = 0.30000000000000004 is the case
 * cJSON's own printer gets wrong ("%1.15g" gives 0.3, accepted by its approximate check). */
static const double hard_values[] = {0.1 + 0.2,
                                     0.1,
                                     1.0 / 3.0,
                                     3.141592653589793,
                                     1e-300,
                                     4.9406564584124654e-324,
                                     DBL_MAX,
                                     -DBL_MIN,
                                     9007199254740993.0,
                                     123456789.12345679,
                                     1e22,
                                     -0.0,
                                     2.5,
                                     6.02214076e23};
#define NHARD (sizeof hard_values / sizeof hard_values[0])

static void json_round_trip_is_exact(sf_test *t) {
  char path[2048];
  sf_error err;
  tio_path(path, sizeof path, scratch, "summary.json");
  cJSON *obj = cJSON_CreateObject();
  SF_CHECK_INT(t, sf_json_set_string(obj, "model", "continuum \"2d\" \xc2\xb5"), SF_OK);
  SF_CHECK_INT(t, sf_json_set_int(obj, "dimension", 2), SF_OK);
  SF_CHECK_INT(t, sf_json_set_int(obj, "steps", (int64_t)1 << 53), SF_OK);
  SF_CHECK_INT(t, sf_json_set_numbers(obj, "hard", hard_values, NHARD), SF_OK);
  double randoms[200];
  sf_rng *rng = sf_rng_create(7);
  for (int i = 0; i < 200; i++)
    randoms[i] = ldexp(sf_rng_uniform(rng) - 0.5, (int)(sf_rng_uniform(rng) * 400) - 200);
  sf_rng_destroy(&rng);
  SF_CHECK_INT(t, sf_json_set_numbers(obj, "random", randoms, 200), SF_OK);
  SF_CHECK_INT(t, sf_json_set_number(obj, "Q_A", NAN), SF_OK);
  SF_CHECK_INT(t, sf_json_set_number(obj, "W", INFINITY), SF_OK);
  SF_CHECK_INT(t, sf_json_set_number(obj, "mass_flow_rate", 0.1 + 0.2), SF_OK);
  /* A number stored through plain cJSON (and NaN stored as a number) must be exact too. */
  cJSON_AddNumberToObject(obj, "raw_cjson", 0.1 + 0.2);
  fenv_t env; /* cJSON converts the number to int too: invalid for NaN, a trap in Debug builds */
  feholdexcept(&env);
  cJSON_AddNumberToObject(obj, "raw_nan", NAN);
  fesetenv(&env);
  SF_CHECK_INT(t, sf_json_write_file(obj, path, &err), SF_OK);
  cJSON_Delete(obj);

  char tmp[2100];
  snprintf(tmp, sizeof tmp, "%s.tmp", path);
  SF_CHECK(t, !tio_exists(tmp));
  cJSON *back = NULL;
  SF_CHECK_INT(t, sf_json_read_file(path, &back, &err), SF_OK);
  if (!back) return;
  SF_CHECK(t, strcmp(sf_json_string(back, "model"), "continuum \"2d\" \xc2\xb5") == 0);
  SF_CHECK(t, sf_json_number(back, "dimension") == 2.0);
  SF_CHECK(t, sf_json_number(back, "steps") == 9007199254740992.0);
  double got = sf_json_number(back, "mass_flow_rate"), want = 0.1 + 0.2;
  SF_CHECK(t, tio_same_bits(&got, &want, 1));
  got = sf_json_number(back, "raw_cjson");
  SF_CHECK(t, tio_same_bits(&got, &want, 1));
  SF_CHECK(t, cJSON_IsNull(cJSON_GetObjectItemCaseSensitive(back, "Q_A")));
  SF_CHECK(t, cJSON_IsNull(cJSON_GetObjectItemCaseSensitive(back, "W")));
  SF_CHECK(t, cJSON_IsNull(cJSON_GetObjectItemCaseSensitive(back, "raw_nan")));
  SF_CHECK(t, isnan(sf_json_number(back, "Q_A")));
  SF_CHECK(t, isnan(sf_json_number(back, "missing")));
  const cJSON *hard = cJSON_GetObjectItemCaseSensitive(back, "hard");
  SF_CHECK_INT(t, cJSON_GetArraySize(hard), NHARD);
  for (size_t i = 0; i < NHARD; i++) {
    double v = cJSON_GetArrayItem(hard, (int)i)->valuedouble;
    SF_CHECK(t, tio_same_bits(&v, &hard_values[i], 1));
  }
  const cJSON *random = cJSON_GetObjectItemCaseSensitive(back, "random");
  int exact = 0;
  for (int i = 0; i < 200; i++) {
    double v = cJSON_GetArrayItem(random, i)->valuedouble;
    exact += tio_same_bits(&v, &randoms[i], 1);
  }
  SF_CHECK_INT(t, exact, 200);
  cJSON_Delete(back);
}

static void json_files_replace_atomically_and_report_errors(sf_test *t) {
  char path[2048], bad[2048];
  sf_error err;
  cJSON *obj = cJSON_CreateObject();
  sf_json_set_number(obj, "a", 1.0);
  tio_path(bad, sizeof bad, scratch, "no/such/dir/summary.json");
  SF_CHECK_INT(t, sf_json_write_file(obj, bad, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "no/such/dir/summary.json") != NULL);
  /* Replacing: the old content is gone, the new one complete, no temporary left. */
  tio_path(path, sizeof path, scratch, "replace.json");
  SF_CHECK(t, tio_write(path, "{\"old\": true}", 13));
  sf_json_set_number(obj, "a", 2.0);
  SF_CHECK_INT(t, sf_json_write_file(obj, path, &err), SF_OK);
  cJSON *back = NULL;
  SF_CHECK_INT(t, sf_json_read_file(path, &back, &err), SF_OK);
  SF_CHECK(t, back && sf_json_number(back, "a") == 2.0 && !cJSON_GetObjectItem(back, "old"));
  SF_CHECK_INT(t, cJSON_GetArraySize(back), 1); /* set_number replaced, not duplicated */
  cJSON_Delete(back);
  cJSON_Delete(obj);
  /* Reading: missing file, invalid JSON (line reported), trailing garbage. */
  SF_CHECK_INT(t, sf_json_read_file(bad, &back, &err), SF_ERR_IO);
  SF_CHECK(t, back == NULL && strstr(err.message, strerror(ENOENT)));
  SF_CHECK(t, tio_write(path, "{\n  \"a\": 1,\n  \"b\": [1, 2,,]\n}\n", 29));
  SF_CHECK_INT(t, sf_json_read_file(path, &back, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "line 3") != NULL);
  SF_CHECK(t, tio_write(path, "{} x", 4));
  SF_CHECK_INT(t, sf_json_read_file(path, &back, &err), SF_ERR_IO);
}

/* Splits a CSV line into doubles with strtod (independent of the writer). */
static size_t parse_row(char *line, double *out, size_t max) {
  size_t n = 0;
  for (char *tok = strtok(line, ","); tok && n < max; tok = strtok(NULL, ","))
    out[n++] = strtod(tok, NULL);
  return n;
}

static void csv_rows_are_exact(sf_test *t) {
  char path[2048];
  sf_error err;
  tio_path(path, sizeof path, scratch, "flow.csv");
  sf_csv *csv = NULL;
  SF_CHECK_INT(t, sf_csv_open(&csv, path, " t, inside ,outflow,Q_i", SF_CSV_CREATE, &err), SF_OK);
  if (!csv) return;
  SF_CHECK_INT(t, sf_csv_columns(csv), 4);
  double rows[5][4];
  for (int r = 0; r < 5; r++)
    for (int c = 0; c < 4; c++) rows[r][c] = hard_values[(size_t)(r * 4 + c) % NHARD];
  rows[4][1] = NAN;
  rows[4][2] = INFINITY;
  rows[4][3] = -INFINITY;
  for (int r = 0; r < 5; r++) SF_CHECK_INT(t, sf_csv_write_row(csv, rows[r], 4, &err), SF_OK);
  SF_CHECK_INT(t, sf_csv_close(&csv, &err), SF_OK);
  SF_CHECK(t, csv == NULL);

  char *text = tio_read(path, NULL);
  if (!text) return;
  char *save = NULL;
  char *line = strtok_r(text, "\n", &save);
  SF_CHECK(t, line && strcmp(line, "t,inside,outflow,Q_i") == 0);
  int r = 0;
  while ((line = strtok_r(NULL, "\n", &save)) != NULL && r < 6) {
    /* Shortest exact form: 0.1 is written "0.1", not 0.10000000000000001. */
    if (r == 0) SF_CHECK(t, strstr(line, ",0.1,") != NULL);
    double got[4];
    SF_CHECK_INT(t, parse_row(line, got, 4), 4);
    if (r < 4)
      SF_CHECK(t, tio_same_bits(got, rows[r], 4));
    else
      SF_CHECK(t,
               got[0] == rows[4][0] && isnan(got[1]) && got[2] == INFINITY && got[3] == -INFINITY);
    r++;
  }
  SF_CHECK_INT(t, r, 5);
  free(text);
}

static int count_lines(const char *path) {
  char *text = tio_read(path, NULL);
  if (!text) return -1;
  int n = 0;
  for (char *c = text; *c; c++) n += (*c == '\n');
  free(text);
  return n;
}

static void csv_append_resumes_and_drops_a_partial_line(sf_test *t) {
  char path[2048];
  sf_error err;
  tio_path(path, sizeof path, scratch, "append.csv");
  sf_csv *csv = NULL;
  double row[3] = {1, 2, 3};
  SF_CHECK_INT(t, sf_csv_open(&csv, path, "t,x,h", SF_CSV_APPEND, &err),
               SF_OK); /* missing: created */
  sf_csv_write_row(csv, row, 3, &err);
  sf_csv_write_row(csv, row, 3, &err);
  SF_CHECK_INT(t, sf_csv_close(&csv, &err), SF_OK);
  /* A crash in the middle of a row leaves an unfinished line. */
  FILE *f = fopen(path, "a");
  fputs("4.5,1", f);
  fclose(f);
  SF_CHECK_INT(t, sf_csv_open(&csv, path, "t, x, h", SF_CSV_APPEND, &err), SF_OK);
  row[0] = 0.1 + 0.2;
  sf_csv_write_row(csv, row, 3, &err);
  SF_CHECK_INT(t, sf_csv_close(&csv, &err), SF_OK);
  SF_CHECK_INT(t, count_lines(path), 4);
  char *text = tio_read(path, NULL);
  char *last = text ? strrchr(text, '\n') : NULL;
  if (last) {
    *last = '\0';
    last = strrchr(text, '\n') + 1;
    double got[3];
    SF_CHECK_INT(t, parse_row(last, got, 3), 3);
    SF_CHECK(t, tio_same_bits(got, row, 3));
  }
  SF_CHECK(t, text && strstr(text, "4.5") == NULL);
  free(text);
  /* Another header: refuse to mix tables. Invalid headers are input errors. */
  SF_CHECK_INT(t, sf_csv_open(&csv, path, "t,x", SF_CSV_APPEND, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "t,x,h") != NULL);
  SF_CHECK_INT(t, sf_csv_open(&csv, path, "a,,b", SF_CSV_CREATE, &err), SF_ERR_INPUT);
  SF_CHECK_INT(t, sf_csv_open(&csv, path, "a,\"b\"", SF_CSV_CREATE, &err), SF_ERR_INPUT);
  SF_CHECK(t, csv == NULL);
  SF_CHECK_INT(t, count_lines(path), 4); /* refused opens did not truncate it */
}

static void csv_reports_write_errors(sf_test *t) {
  char path[2048];
  sf_error err;
  sf_csv *csv = NULL;
  tio_path(path, sizeof path, scratch, "missing/dir/x.csv");
  SF_CHECK_INT(t, sf_csv_open(&csv, path, "a", SF_CSV_CREATE, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, path) != NULL);
  /* /dev/full accepts the open and fails every write with ENOSPC: the failure must surface. */
  if (!tio_exists("/dev/full")) return;
  SF_CHECK_INT(t, sf_csv_open(&csv, "/dev/full", "a,b", SF_CSV_CREATE, &err), SF_OK);
  if (!csv) return;
  double row[2] = {1, 2};
  sf_status s = SF_OK;
  for (int i = 0; i < 10000 && s == SF_OK; i++) s = sf_csv_write_row(csv, row, 2, &err);
  sf_status closed = sf_csv_close(&csv, &err);
  SF_CHECK(t, s == SF_ERR_IO || closed == SF_ERR_IO);
  SF_CHECK_INT(t, closed, SF_ERR_IO);
}

int main(int argc, char **argv) {
  if (!tio_scratch("sf_test_io", scratch, sizeof scratch)) return 1;
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(rundir_default_names),
      SF_TEST_ENTRY(rundir_new_refuses_non_empty),
      SF_TEST_ENTRY(rundir_force_empties_only_run_directories),
      SF_TEST_ENTRY(rundir_resume_needs_a_checkpoint),
      SF_TEST_ENTRY(rundir_is_locked_by_its_run),
      SF_TEST_ENTRY(rundir_subdirs_on_demand),
      SF_TEST_ENTRY(json_round_trip_is_exact),
      SF_TEST_ENTRY(json_files_replace_atomically_and_report_errors),
      SF_TEST_ENTRY(csv_rows_are_exact),
      SF_TEST_ENTRY(csv_append_resumes_and_drops_a_partial_line),
      SF_TEST_ENTRY(csv_reports_write_errors),
  };
  int rc = sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
  tio_remove_tree(scratch);
  return rc;
}
