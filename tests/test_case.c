/* test_case.c — the case system: unit suffixes, the key table's defaults, parsing errors
 * (each names file, line, key and accepted range), --set overrides, validation, exact
 * round trips through the writer, the built-in cases and docs/cases.md.
 *
 * Tolerances: a suffixed value is the decimal number times the unit's factor, one rounded
 * multiplication, so it is within one ulp (relative 2.2e-16) of the exact decimal value;
 * the checks use 4e-16 (2 ulp) and exact equality where no multiplication happens. Round
 * trips are compared exactly (sf_case_equal compares the bits of every value). */
#define _POSIX_C_SOURCE 200809L
#include <inttypes.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "core/case_internal.h"
#include "sf_test.h"
#include "siloflow/case.h"
#include "siloflow/status.h"

#define ULP2 4e-16

static bool contains(const char *haystack, const char *needle) {
  return strstr(haystack, needle) != NULL;
}

/* Reports the message when a substring is missing, so a failure says what was printed. */
#define SF_CHECK_MSG(t, err, needle)                                            \
  do {                                                                          \
    if (!contains((err).message, (needle))) {                                   \
      fprintf(stderr, "  message: %s\n  lacks: %s\n", (err).message, (needle)); \
      SF_CHECK(t, contains((err).message, (needle)));                           \
    }                                                                           \
  } while (0)

static void parses_unit_suffixes(sf_test *t) {
  double x = 0;
  sf_error err;
  SF_CHECK_INT(t, sf_parse_quantity("10mm", SF_UNIT_LENGTH, &x, &err), SF_OK);
  SF_CHECK_REL(t, x, 0.01, ULP2);
  SF_CHECK_INT(t, sf_parse_quantity("190um", SF_UNIT_LENGTH, &x, &err), SF_OK);
  SF_CHECK_REL(t, x, 1.9e-4, ULP2);
  SF_CHECK_INT(t, sf_parse_quantity("190\xc2\xb5m", SF_UNIT_LENGTH, &x, &err), SF_OK);
  SF_CHECK_REL(t, x, 1.9e-4, ULP2);
  SF_CHECK_INT(t, sf_parse_quantity("0.5ms", SF_UNIT_TIME, &x, &err), SF_OK);
  SF_CHECK_REL(t, x, 5e-4, ULP2);
  SF_CHECK_INT(t, sf_parse_quantity("2.5e-3 m", SF_UNIT_LENGTH, &x, &err), SF_OK);
  SF_CHECK(t, x == 2.5e-3); /* factor 1: no rounding */
  SF_CHECK_INT(t, sf_parse_quantity("1.5km", SF_UNIT_LENGTH, &x, &err), SF_OK);
  SF_CHECK(t, x == 1500.0); /* 1.5 * 1000 is exact in binary */
  SF_CHECK_INT(t, sf_parse_quantity("30nm", SF_UNIT_LENGTH, &x, &err), SF_OK);
  SF_CHECK_REL(t, x, 3e-8, ULP2);
  SF_CHECK_INT(t, sf_parse_quantity("2.5cm", SF_UNIT_LENGTH, &x, &err), SF_OK);
  SF_CHECK_REL(t, x, 0.025, ULP2);
  SF_CHECK_INT(t, sf_parse_quantity("250us", SF_UNIT_TIME, &x, &err), SF_OK);
  SF_CHECK_REL(t, x, 2.5e-4, ULP2);
  SF_CHECK_INT(t, sf_parse_quantity("0.06", SF_UNIT_LENGTH, &x, &err), SF_OK);
  SF_CHECK(t, x == 0.06);
  SF_CHECK_INT(t, sf_parse_quantity("8GiB", SF_UNIT_MEMORY, &x, &err), SF_OK);
  SF_CHECK(t, x == 8589934592.0);
  SF_CHECK_INT(t, sf_parse_quantity("500 MB", SF_UNIT_MEMORY, &x, &err), SF_OK);
  SF_CHECK(t, x == 5e8);
  SF_CHECK_INT(t, sf_parse_quantity("2 GHz", SF_UNIT_MEMORY, &x, &err), SF_ERR_INPUT);
  SF_CHECK_INT(t, sf_parse_quantity("2min", SF_UNIT_WALLTIME, &x, &err), SF_OK);
  SF_CHECK(t, x == 120.0);
  SF_CHECK_INT(t, sf_parse_quantity("2.5 g/cm^3", SF_UNIT_DENSITY, &x, &err), SF_OK);
  SF_CHECK(t, x == 2500.0);

  /* A mass unit for a length, a length unit for a time, junk and non-decimal forms. */
  SF_CHECK_INT(t, sf_parse_quantity("10kg", SF_UNIT_LENGTH, &x, &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "'kg' is not a length unit");
  SF_CHECK_MSG(t, err, "mm");
  SF_CHECK_INT(t, sf_parse_quantity("5mm", SF_UNIT_TIME, &x, &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "not a time unit");
  SF_CHECK_INT(t, sf_parse_quantity("0.4x", SF_UNIT_NONE, &x, &err), SF_ERR_INPUT);
  const char *bad[] = {"abc", "", "1.2.3", "inf", "nan", "0x10", "1e999", "--1", "e5", ". 5"};
  for (size_t i = 0; i < sizeof bad / sizeof bad[0]; i++) {
    sf_error_clear(&err);
    SF_CHECK_INT(t, sf_parse_quantity(bad[i], SF_UNIT_LENGTH, &x, &err), SF_ERR_INPUT);
    SF_CHECK(t, err.message[0] != '\0');
  }
}

static void defaults_are_the_continuum_reference(sf_test *t) {
  sf_case c;
  sf_case_defaults(&c);
  SF_CHECK_INT(t, c.model.kind, SF_MODEL_CONTINUUM);
  SF_CHECK_INT(t, c.model.dimension, SF_DIM_2D);
  SF_CHECK(t, c.geometry.L == 1 && c.geometry.H == 4 && c.geometry.W == 0);
  SF_CHECK(t, c.geometry.fill_height == 3.9 && c.geometry.g == 9.81);
  SF_CHECK(t, c.orifice.D == 0.5 && c.orifice.y0 == 0.1);
  SF_CHECK(t, c.material.d == 1.0 / 90); /* written with 17 digits: the same double */
  SF_CHECK(t, c.material.rho_p == 1500 && c.material.phi_b == 1);
  SF_CHECK(t, c.material.mu_s == 0.4 && c.material.dmu == 0.28 && c.material.I0 == 0.4);
  SF_CHECK(t, c.material.eta_max == 100 && c.material.mu_w == 0.1);
  SF_CHECK(t, c.material.light_density_ratio == 1e-3 && c.material.light_viscosity == 1e-4);
  SF_CHECK(t, c.material.dispersion == 0.2 && c.material.restitution == 0);
  SF_CHECK(t, c.material.friction_particle == 0.4 && c.material.friction_wall == 0.5);
  SF_CHECK_INT(t, c.numerics.cells, 64);
  /* t_end = 8 sqrt(L/g) = 2.55420 s, rounded up to 2.5543 s. */
  SF_CHECK_CLOSE(t, c.numerics.t_end, 8 * sqrt(1 / 9.81), 1e-4);
  SF_CHECK(t, c.numerics.cfl == 0.5 && c.numerics.dt_max == 0.01);
  SF_CHECK(t, c.numerics.mg_tolerance == 1e-6 && c.numerics.mg_max_cycles == 50);
  SF_CHECK(t, c.numerics.dt == 5e-4 && c.numerics.particles == 10000 && c.numerics.steps == 20000);
  SF_CHECK(t, c.numerics.nlgs_tolerance == 1e-4 && c.numerics.nlgs_max_iterations == 500);
  SF_CHECK(t, c.numerics.theta == 0.5 && c.numerics.threads == 0 && c.numerics.seed == 1);
  SF_CHECK(t, c.output.field_interval == 0.25 && c.output.surface_interval == 0.25);
  SF_CHECK(t, c.output.checkpoint_interval == 60 && c.output.outlet_bins == 20);
  SF_CHECK(t, c.output.figures);
  sf_error err;
  SF_CHECK_INT(t, sf_case_validate(&c, "defaults", &err), SF_OK);
  /* Every key has a doc, a known section and a range that holds its default. */
  int count = 0;
  for (const sf_key *k = sf_case_keys(); k->name; k++, count++) {
    SF_CHECK(t, k->doc && strlen(k->doc) > 10);
    SF_CHECK(t, sf_case_find_key(k->section, k->name) == k);
  }
  SF_CHECK(t, count >= 45 && count <= SF_CASE_MAX_KEYS); /* the 45 keys of the task list */
}

static void defaults_round_trip_exactly(sf_test *t) {
  sf_case a, b;
  sf_case_defaults(&a);
  char *text = sf_case_to_string(&a);
  SF_CHECK(t, text != NULL);
  if (!text) return;
  memset(&b, 0xA5, sizeof b);
  sf_error err;
  SF_CHECK_INT(t, sf_case_load_string(&b, text, "written.ini", &err), SF_OK);
  SF_CHECK(t, sf_case_equal(&a, &b));
  SF_CHECK(t, memcmp(&a.material.d, &b.material.d, sizeof(double)) == 0);
  /* Every key is written (as "name = "), each under its section. */
  for (const sf_key *k = sf_case_keys(); k->name; k++) {
    char needle[80];
    snprintf(needle, sizeof needle, "\n%s = ", k->name);
    SF_CHECK(t, contains(text, needle));
    SF_CHECK(t, b.source.line[k - sf_case_keys()] > 0); /* read from the text, not defaulted */
  }
  free(text);
}

/* Sets every key of c to a value different from its default, with full 17-digit mantissas
 * for reals so that a writer with fewer digits would fail. */
static void change_every_key(sf_test *t, sf_case *c) {
  sf_error err;
  for (const sf_key *k = sf_case_keys(); k->name; k++) {
    char assignment[400], value[300];
    switch (k->type) {
      case SF_KEY_REAL: {
        double x = k->min + (k->max - k->min) * 0.123456789012345678;
        if (k->min > 0 && k->max / k->min > 1e6) x = k->min * 3.14159265358979312; /* log-wide */
        snprintf(value, sizeof value, "%.17g", x);
        break;
      }
      case SF_KEY_INT:
        snprintf(value, sizeof value, "%d", (int)k->min + 3);
        break;
      case SF_KEY_UINT64:
        snprintf(value, sizeof value, "%" PRIu64, UINT64_C(12345678901234567890));
        break;
      case SF_KEY_BOOL:
        snprintf(value, sizeof value, "%s", strcmp(k->default_value, "true") ? "yes" : "off");
        break;
      case SF_KEY_ENUM:
        snprintf(value, sizeof value, "%s", strrchr(k->choices, '|') + 1);
        break;
      case SF_KEY_STRING:
        snprintf(value, sizeof value, "%s",
                 strcmp(k->name, "name") == 0
                     ? "Changed_name-2.0+x"
                     : "a description: with = signs, #hash, 'quotes' & (parens)");
        break;
    }
    snprintf(assignment, sizeof assignment, "%s.%s=%s", k->section, k->name, value);
    sf_error_clear(&err);
    SF_CHECK_INT(t, sf_case_set(c, assignment, &err), SF_OK);
    if (err.status != SF_OK) fprintf(stderr, "  %s\n", err.message);
  }
}

static void every_key_changed_round_trips(sf_test *t) {
  sf_case defaults, a, b;
  sf_case_defaults(&defaults);
  sf_case_defaults(&a);
  change_every_key(t, &a);
  /* Each key really differs from its default. */
  for (const sf_key *k = sf_case_keys(); k->name; k++) {
    char va[300], vd[300];
    sf_case_value_text(&a, k, va, sizeof va);
    sf_case_value_text(&defaults, k, vd, sizeof vd);
    if (strcmp(va, vd) == 0) fprintf(stderr, "  %s.%s unchanged (%s)\n", k->section, k->name, va);
    SF_CHECK(t, strcmp(va, vd) != 0);
    SF_CHECK_INT(t, a.source.line[k - sf_case_keys()], -1);
  }
  char *text = sf_case_to_string(&a);
  SF_CHECK(t, text != NULL);
  if (!text) return;
  sf_error err;
  sf_error_clear(&err);
  SF_CHECK_INT(t, sf_case_load_string(&b, text, "changed.ini", &err), SF_OK);
  if (err.status != SF_OK) fprintf(stderr, "  %s\n", err.message);
  SF_CHECK(t, sf_case_equal(&a, &b));
  SF_CHECK(t, !sf_case_equal(&defaults, &b));
  SF_CHECK(t, b.numerics.seed == UINT64_C(12345678901234567890));
  free(text);

  /* Through a file as well (written in the test's working directory). */
  const char *path = "test_case_roundtrip.ini";
  SF_CHECK_INT(t, sf_case_write(&a, path, &err), SF_OK);
  sf_case c;
  SF_CHECK_INT(t, sf_case_load_file(&c, path, &err), SF_OK);
  SF_CHECK(t, sf_case_equal(&a, &c));
  SF_CHECK(t, strcmp(c.source.origin, path) == 0);
  remove(path);
}

/* Loads text as "bad.ini" and checks the error names the file and line, and more. */
static void expect_error(sf_test *t, const char *text, int line, const char *key,
                         const char *also) {
  sf_case c;
  sf_error err;
  sf_error_clear(&err);
  sf_status s = sf_case_load_string(&c, text, "bad.ini", &err);
  SF_CHECK_INT(t, s, SF_ERR_INPUT);
  char where[32];
  snprintf(where, sizeof where, "bad.ini:%d:", line);
  SF_CHECK_MSG(t, err, where);
  if (key) SF_CHECK_MSG(t, err, key);
  if (also) SF_CHECK_MSG(t, err, also);
}

static void parse_errors_name_file_line_key_and_range(sf_test *t) {
  /* unknown key, with the nearest key of the section */
  expect_error(t, "[orifice]\nD = 0.3\nDD = 0.3\n", 3, "orifice.DD", "did you mean 'D'?");
  expect_error(t, "[orifice]\nDD = 0.3\n", 2, "orifice.DD", "keys of [orifice]: D, y0");
  /* a key of another section */
  expect_error(t, "[geometry]\nD = 0.3\n", 2, "geometry.D", "did you mean 'orifice.D'?");
  /* unknown section, reported on its header line even when empty */
  expect_error(t, "[case]\nname = x\n\n[geomtry]\nL = 1\n", 4, "[geomtry]",
               "did you mean [geometry]?");
  expect_error(t, "[nonsense]\n", 1, "[nonsense]", "unknown section");
  /* malformed number */
  expect_error(t, "[geometry]\n\nL = 1.2.3\n", 3, "geometry.L", "accepted: 1e-06 to");
  expect_error(t, "[geometry]\nL = \n", 2, "geometry.L", "no value given");
  /* wrong unit suffix */
  expect_error(t, "[geometry]\nL = 10kg\n", 2, "geometry.L", "'kg' is not a length unit");
  expect_error(t, "[numerics]\nt_end = 3mm\n", 2, "numerics.t_end", "not a time unit");
  /* out of range */
  expect_error(t, "[numerics]\ncells = 4\n", 2, "numerics.cells", "whole number 8 to 4096");
  expect_error(t, "[material]\nmu_s = 2.5\n", 2, "material.mu_s", "0 to 2");
  expect_error(t, "[numerics]\ncells = 64.5\n", 2, "numerics.cells", "not a whole number");
  expect_error(t, "[numerics]\nseed = -1\n", 2, "numerics.seed", "whole number 0 to");
  expect_error(t, "[numerics]\nseed = 99999999999999999999\n", 2, "numerics.seed", "out of range");
  /* negative length */
  expect_error(t, "[orifice]\nD = -0.1\n", 2, "orifice.D", "a length cannot be negative");
  expect_error(t, "[orifice]\ny0 = -1mm\n", 2, "orifice.y0", "accepted: 0 to");
  /* duplicate key */
  expect_error(t, "[numerics]\ncells = 32\n; again\ncells = 64\n", 4, "numerics.cells",
               "first set on line 2");
  /* enums and booleans */
  expect_error(t, "[model]\ntype = continuous\n", 2, "model.type", "did you mean 'continuum'?");
  expect_error(t, "[model]\ndimension = 4\n", 2, "model.dimension", "one of 2, pseudo-3d, 3");
  expect_error(t, "[output]\nfigures = maybe\n", 2, "output.figures", "true or false");
  /* text */
  expect_error(t, "[case]\nname = my case\n", 2, "case.name", "A-Z a-z 0-9");
  /* syntax, keys outside sections, indented continuation lines, over-long lines */
  expect_error(t, "[case]\nname = x\n\njust words\n", 4, NULL, "syntax error in 'just words'");
  expect_error(t, "[case\n", 1, NULL, "syntax error");
  expect_error(t, "L = 1\n[geometry]\n", 1, "'L'", "did you mean geometry.L");
  expect_error(t, "[geometry]\nL = 1\n  H = 4\n", 3, "[geometry] L", "indented line");
  /* ... and right after a section header, where inih would take it as a key of its own */
  expect_error(t, "[geometry]\n  L = 1\n", 2, NULL, "indented line");
  expect_error(t, "[geometry]\n; note\n\n\tL = 1\n", 4, NULL, "indented line");
  expect_error(t, "  [geometry]\nL = 1\n", 1, NULL, "indented line");
  expect_error(t, "[case]\nname = x\n[geometry]\n  L = 1\n", 4, NULL, "indented line");
  char long_line[400];
  snprintf(long_line, sizeof long_line, "[case]\ndescription = %0250d\n", 7);
  expect_error(t, long_line, 2, NULL, "too long");
  /* ... but long comments are fine */
  char long_comment[400];
  snprintf(long_comment, sizeof long_comment, "; %0300d\n[case]\nname = ok\n", 7);
  sf_case c;
  sf_error err;
  SF_CHECK_INT(t, sf_case_load_string(&c, long_comment, "ok.ini", &err), SF_OK);
  SF_CHECK(t, strcmp(c.info.name, "ok") == 0);
  /* the first error wins */
  expect_error(t, "[orifice]\nD = x\n[bad]\n", 2, "orifice.D", NULL);
  /* an inline comment after a value is allowed; CRLF line ends too */
  SF_CHECK_INT(t, sf_case_load_string(&c, "[orifice]\r\nD = 20mm ; ten grains\r\n", "ok.ini", &err),
               SF_OK);
  SF_CHECK_REL(t, c.orifice.D, 0.02, ULP2);
  SF_CHECK_INT(t, c.source.line[sf_case_find_key("orifice", "D") - sf_case_keys()], 2);
}

static void failed_load_leaves_case_unchanged(sf_test *t) {
  sf_case c, before;
  sf_case_defaults(&c);
  SF_CHECK_INT(t, sf_case_set(&c, "orifice.D=0.3", NULL), SF_OK);
  before = c;
  SF_CHECK_INT(t, sf_case_load_string(&c, "[orifice]\ny0 = 0.2\nD = oops\n", "bad.ini", NULL),
               SF_ERR_INPUT);
  SF_CHECK(t, sf_case_equal(&c, &before));
  SF_CHECK_INT(t, sf_case_set(&c, "orifice.D=-3", NULL), SF_ERR_INPUT);
  SF_CHECK(t, c.orifice.D == 0.3);
}

static void file_errors_name_file_and_line(sf_test *t) {
  sf_case c;
  sf_error err;
  const char *missing = "/nonexistent-dir/no-such-case.ini";
  SF_CHECK_INT(t, sf_case_load_file(&c, missing, &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, missing);
  SF_CHECK_MSG(t, err, "does not exist");
  /* A CASE argument that looks like a path is a missing file, not an unknown built-in. */
  SF_CHECK_INT(t, sf_case_load(&c, missing, &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "does not exist");
  SF_CHECK_INT(t, sf_case_load(&c, "no-such-case.ini", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "does not exist");
  SF_CHECK_INT(t, sf_case_load_file(&c, SF_TEST_DATA_DIR, &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "is a directory");
  SF_CHECK_INT(t, sf_case_load(&c, SF_TEST_DATA_DIR, &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "is a directory");
  /* A FIFO nobody writes to is refused at once, not waited on (the test's TIMEOUT catches
   * a block); so is a character device. */
  const char *fifo = "test_case_fifo.ini";
  remove(fifo);
  SF_CHECK_INT(t, mkfifo(fifo, 0600), 0);
  SF_CHECK_INT(t, sf_case_load_file(&c, fifo, &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "FIFO");
  SF_CHECK_MSG(t, err, "not a regular file");
  SF_CHECK_INT(t, sf_case_load(&c, fifo, &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "FIFO");
  remove(fifo);
  SF_CHECK_INT(t, sf_case_load_file(&c, "/dev/null", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "character device");
  const char *bad = SF_TEST_DATA_DIR "/case/bad_key.ini";
  SF_CHECK_INT(t, sf_case_load_file(&c, bad, &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "bad_key.ini:7:");
  SF_CHECK_MSG(t, err, "orifice.DD");
  SF_CHECK_MSG(t, err, "did you mean 'D'?");
  /* sf_case_load: a path, a built-in name, or neither */
  SF_CHECK_INT(t, sf_case_load(&c, bad, &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "bad_key.ini:7:");
  SF_CHECK_INT(t, sf_case_load(&c, "no-such-case", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "no case file or built-in case named 'no-such-case'");
  SF_CHECK_MSG(t, err, "continuum-2d");
  SF_CHECK_MSG(t, err, "discrete-2d-quick");
}

/* A quantity with a power-of-ten suffix is the double nearest the decimal quantity, so it is
 * written back as the decimal a person would write: "36mm" is 0.036, not 36 * 1e-3 =
 * 0.036000000000000004 (1e-3 is not exact in binary). The expected doubles are strtod's of the
 * SI decimal (correctly rounded, C17 7.22.1.3), independent of the code under test. */
static void unit_values_write_back_without_round_off(sf_test *t) {
  static const struct {
    const char *text, *si;
    sf_unit unit;
  } cases[] = {{"36mm", "0.036", SF_UNIT_LENGTH},       {"0.1 m", "0.1", SF_UNIT_LENGTH},
               {"2.5cm", "0.025", SF_UNIT_LENGTH},      {"190um", "0.00019", SF_UNIT_LENGTH},
               {"7.7mm", "0.0077", SF_UNIT_LENGTH},     {"12mm", "0.012", SF_UNIT_LENGTH},
               {"108mm", "0.108", SF_UNIT_LENGTH},      {"3.3e1 mm", "0.033", SF_UNIT_LENGTH},
               {"1.9E+2um", "0.00019", SF_UNIT_LENGTH}, {"30nm", "3e-08", SF_UNIT_LENGTH},
               {"250ms", "0.25", SF_UNIT_TIME},         {"100us", "0.0001", SF_UNIT_TIME},
               {"0.7ms", "0.0007", SF_UNIT_TIME},       {"2.6 g/cm^3", "2600", SF_UNIT_DENSITY},
               {"1.5km", "1500", SF_UNIT_LENGTH},       {"-36.mm", "-0.036", SF_UNIT_LENGTH},
               {"1e-320mm", "1e-323", SF_UNIT_LENGTH},  {"1e310mm", "1e+307", SF_UNIT_LENGTH}};
  for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
    double x = 0;
    sf_error err;
    sf_error_clear(&err);
    SF_CHECK_INT(t, sf_parse_quantity(cases[i].text, cases[i].unit, &x, &err), SF_OK);
    char written[64];
    sf_format_real(x, written, sizeof written);
    bool same = x == strtod(cases[i].si, NULL) && strcmp(written, cases[i].si) == 0;
    if (!same) fprintf(stderr, "  %s -> %.17g, written %s\n", cases[i].text, x, written);
    SF_CHECK(t, same);
  }
  /* and in the resolved case (the run's case.ini) */
  sf_case c;
  sf_error err;
  sf_error_clear(&err);
  SF_CHECK_INT(
      t, sf_case_load_string(&c, "[geometry]\nL = 36mm\n[material]\nd = 190um\n", "u.ini", &err),
      SF_OK);
  char *text = sf_case_to_string(&c);
  SF_CHECK(t, text && strstr(text, "\nL = 0.036\n") && strstr(text, "\nd = 0.00019\n"));
  free(text);
}

static void loads_a_file_with_units(sf_test *t) {
  sf_case c;
  sf_error err;
  const char *path = SF_TEST_DATA_DIR "/case/units.ini";
  sf_error_clear(&err);
  SF_CHECK_INT(t, sf_case_load(&c, path, &err), SF_OK);
  if (err.status != SF_OK) fprintf(stderr, "  %s\n", err.message);
  SF_CHECK(t, strcmp(c.info.name, "units-test") == 0);
  SF_CHECK_REL(t, c.geometry.L, 0.06, ULP2);
  SF_CHECK(t, c.geometry.H == 0.24);
  SF_CHECK_REL(t, c.geometry.fill_height, 0.234, ULP2);
  SF_CHECK_REL(t, c.orifice.D, 0.03, ULP2);
  SF_CHECK_REL(t, c.orifice.y0, 0.006, ULP2);
  SF_CHECK_REL(t, c.material.d, 190e-6, ULP2);
  SF_CHECK_REL(t, c.numerics.t_end, 0.25, ULP2);
  SF_CHECK_REL(t, c.numerics.dt_max, 1e-4, ULP2);
  SF_CHECK(t, c.output.checkpoint_interval == 120);
  SF_CHECK(t, !c.output.figures);
  SF_CHECK(t, c.material.mu_s == 0.4); /* not in the file: default */
  SF_CHECK_INT(t, c.source.line[sf_case_find_key("material", "mu_s") - sf_case_keys()], 0);
  SF_CHECK_INT(t, c.source.line[sf_case_find_key("orifice", "D") - sf_case_keys()], 12);
  SF_CHECK_INT(t, sf_case_validate(&c, NULL, &err), SF_OK);
}

static void overrides_apply_and_explain(sf_test *t) {
  sf_case c;
  sf_error err;
  sf_case_defaults(&c);
  SF_CHECK_INT(t, sf_case_set(&c, "orifice.D=0.25", &err), SF_OK);
  SF_CHECK(t, c.orifice.D == 0.25);
  SF_CHECK_INT(t, sf_case_set(&c, "numerics.cells=128", &err), SF_OK);
  SF_CHECK_INT(t, c.numerics.cells, 128);
  SF_CHECK_INT(t, sf_case_set(&c, " material.d = 190um ", &err), SF_OK);
  SF_CHECK_REL(t, c.material.d, 1.9e-4, ULP2);
  SF_CHECK_INT(t, sf_case_set(&c, "model.dimension=pseudo-3d", &err), SF_OK);
  SF_CHECK_INT(t, c.model.dimension, SF_DIM_PSEUDO3D);
  SF_CHECK_INT(t, sf_case_set(&c, "output.figures=no", &err), SF_OK);
  SF_CHECK(t, !c.output.figures);
  SF_CHECK_INT(t, sf_case_set(&c, "numerics.seed=18446744073709551615", &err), SF_OK);
  SF_CHECK(t, c.numerics.seed == UINT64_MAX);
  SF_CHECK_INT(t, c.source.line[sf_case_find_key("orifice", "D") - sf_case_keys()], -1);

  SF_CHECK_INT(t, sf_case_set(&c, "orifice.DD=0.3", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "--set orifice.DD=0.3");
  SF_CHECK_MSG(t, err, "did you mean 'D'?");
  SF_CHECK_INT(t, sf_case_set(&c, "D=0.3", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "did you mean orifice.D?");
  SF_CHECK_INT(t, sf_case_set(&c, "orifice.D", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "SECTION.KEY=VALUE");
  SF_CHECK_INT(t, sf_case_set(&c, "orifce.D=1", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "did you mean [orifice]?");
  SF_CHECK_INT(t, sf_case_set(&c, "geometry.L=-1", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "--set geometry.L=-1");
  SF_CHECK_MSG(t, err, "geometry.L");
  SF_CHECK_MSG(t, err, "cannot be negative");
  SF_CHECK_MSG(t, err, "1e-06 to");
  SF_CHECK_INT(t, sf_case_set(&c, "numerics.cells=1e9", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "8 to 4096");
  SF_CHECK_INT(t, sf_case_set(&c, "case.description=x ; y", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "';'");
  /* control bytes are refused and shown escaped, never echoed raw to the terminal */
  static const char *const controlled[] = {"orifice.D=0.3\x1b[2J", "case.description=a\007b",
                                           "orif\x1b]0;x\x07ice.D=1", "numerics.cells=64\r",
                                           "case.name=x\x7f"};
  for (size_t i = 0; i < sizeof controlled / sizeof controlled[0]; i++) {
    sf_error_clear(&err);
    SF_CHECK_INT(t, sf_case_set(&c, controlled[i], &err), SF_ERR_INPUT);
    SF_CHECK_MSG(t, err, "control character");
    SF_CHECK_MSG(t, err, "\\x");
    bool raw = false;
    for (const unsigned char *p = (const unsigned char *)err.message; *p; p++)
      raw = raw || *p < 0x20 || *p == 0x7f;
    SF_CHECK(t, !raw);
  }
}

/* Validation errors name the file and the line of the key to change, the other key, and
 * what is accepted. */
static void expect_invalid(sf_test *t, const char *text, int line, const char *key1,
                           const char *key2) {
  sf_case c;
  sf_error err;
  SF_CHECK_INT(t, sf_case_load_string(&c, text, "bad.ini", &err), SF_OK);
  sf_error_clear(&err);
  SF_CHECK_INT(t, sf_case_validate(&c, NULL, &err), SF_ERR_INPUT);
  char where[32];
  snprintf(where, sizeof where, "bad.ini:%d:", line);
  SF_CHECK_MSG(t, err, where);
  SF_CHECK_MSG(t, err, key1);
  SF_CHECK_MSG(t, err, key2);
  SF_CHECK_MSG(t, err, "accepted:");
}

static void validation_names_the_keys(sf_test *t) {
  /* orifice that does not fit in the wall */
  expect_invalid(t, "[geometry]\nH = 4\n[orifice]\ny0 = 0.1\nD = 3.95\n", 5, "orifice.D",
                 "geometry.H");
  /* fill height above H */
  expect_invalid(t, "[geometry]\nfill_height = 4.5\n", 2, "geometry.fill_height", "geometry.H");
  /* pseudo-3d without thickness, 2D with a thickness */
  expect_invalid(t, "[model]\ndimension = pseudo-3d\n", 2, "model.dimension", "geometry.W = 0");
  expect_invalid(t, "[geometry]\nW = 0.2\n", 2, "geometry.W", "model.dimension = 2");
  /* grains not smaller than the orifice */
  expect_invalid(t, "[material]\nd = 0.6\n", 2, "material.d", "orifice.D");
  /* discrete model in pseudo-3d */
  expect_invalid(t, "[model]\ntype = discrete\ndimension = pseudo-3d\n[geometry]\nW = 0.1\n", 3,
                 "model.dimension", "discrete");
  /* an orifice narrower than two cells */
  expect_invalid(t, "[orifice]\nD = 0.02\n[numerics]\ncells = 32\n", 4, "numerics.cells",
                 "orifice.D");
  /* too few disks to cover the orifice */
  expect_invalid(t,
                 "[model]\ntype = discrete\n[geometry]\nL = 60mm\n[orifice]\nD = 20mm\ny0 = 7.7mm\n"
                 "[material]\nd = 2mm\n[numerics]\nparticles = 50\n",
                 11, "numerics.particles", "orifice.D");
  /* through --set: the message says so and still names the file of the other key */
  sf_case c;
  sf_error err;
  SF_CHECK_INT(t, sf_case_load_string(&c, "[geometry]\nH = 4\n", "bad.ini", &err), SF_OK);
  SF_CHECK_INT(t, sf_case_set(&c, "orifice.D=4", &err), SF_OK);
  SF_CHECK_INT(t, sf_case_validate(&c, NULL, &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "--set orifice.D");
  SF_CHECK_MSG(t, err, "bad.ini:2");
  /* values set directly in C are range-checked too */
  sf_case_defaults(&c);
  c.numerics.cells = 3;
  SF_CHECK_INT(t, sf_case_validate(&c, "direct", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "numerics.cells");
  c.numerics.cells = 64;
  c.orifice.D = NAN;
  SF_CHECK_INT(t, sf_case_validate(&c, "direct", &err), SF_ERR_INPUT);
  SF_CHECK_MSG(t, err, "orifice.D");
}

static void builtin_cases_load_and_validate(sf_test *t) {
  int count = 0;
  for (const sf_builtin_text *b = sf_builtin_cases(); b->name; b++, count++) {
    sf_case c;
    sf_error err;
    sf_error_clear(&err);
    SF_CHECK_INT(t, sf_case_load(&c, b->name, &err), SF_OK);
    if (err.status != SF_OK) fprintf(stderr, "  %s: %s\n", b->name, err.message);
    SF_CHECK_INT(t, sf_case_validate(&c, NULL, &err), SF_OK);
    if (err.status != SF_OK) fprintf(stderr, "  %s: %s\n", b->name, err.message);
    SF_CHECK(t, strcmp(c.info.name, b->name) == 0);
    SF_CHECK(t, strlen(c.info.description) > 10);
    SF_CHECK(t, strncmp(c.source.origin, "builtin:", 8) == 0);
    /* Each file starts (after comments) with its [case] section. */
    const char *p = b->text;
    while (*p == ';' || *p == '#' || *p == '\n') p = *p == '\n' ? p + 1 : strchr(p, '\n') + 1;
    SF_CHECK(t, strncmp(p, "[case]", 6) == 0);
  }
  SF_CHECK(t, count >= 4); /* the four reference cases below, and any others */

  sf_case c, defaults;
  sf_case_defaults(&defaults);
  SF_CHECK_INT(t, sf_case_load(&c, "continuum-2d", NULL), SF_OK);
  /* The reference case file and the table's defaults agree on every parameter. */
  snprintf(defaults.info.name, sizeof defaults.info.name, "%s", c.info.name);
  snprintf(defaults.info.description, sizeof defaults.info.description, "%s", c.info.description);
  SF_CHECK(t, sf_case_equal(&c, &defaults));

  SF_CHECK_INT(t, sf_case_load(&c, "continuum-pseudo3d", NULL), SF_OK);
  SF_CHECK_INT(t, c.model.dimension, SF_DIM_PSEUDO3D);
  SF_CHECK(t, c.geometry.W == 0.5 && c.material.mu_w == 0.1);
  SF_CHECK_CLOSE(t, c.numerics.t_end, 12 * sqrt(1 / 9.81), 1e-4);

  SF_CHECK_INT(t, sf_case_load(&c, "discrete-2d", NULL), SF_OK);
  SF_CHECK_INT(t, c.model.kind, SF_MODEL_DISCRETE);
  SF_CHECK_REL(t, c.material.d, 2e-3, ULP2);
  SF_CHECK_REL(t, c.orifice.D, 10 * c.material.d, ULP2);
  SF_CHECK_REL(t, c.geometry.L, 3 * c.orifice.D, ULP2);
  /* y0 = 3.5 d_M with d_M = 1.1 d: 7.7 mm, to the rounding of 3.5 * 1.1 * 2e-3 */
  SF_CHECK_REL(t, c.orifice.y0, 3.5 * 1.1 * c.material.d, 1e-15);
  SF_CHECK(t, c.material.rho_p == 2500 && c.material.phi_b == 0.8);
  SF_CHECK(t, c.numerics.particles == 10000 && c.numerics.steps == 20000 && c.numerics.dt == 5e-4);

  SF_CHECK_INT(t, sf_case_load(&c, "discrete-2d-quick", NULL), SF_OK);
  SF_CHECK_REL(t, c.orifice.D, 6 * c.material.d, ULP2);
  SF_CHECK_REL(t, c.geometry.L, 3 * c.orifice.D, ULP2);
  SF_CHECK(t, c.numerics.particles == 5000 && c.numerics.steps == 3000);
}

/* numerics.dt_star: the discrete time step in grain units. Off (0) the step is numerics.dt; set,
 * dt = dt_star sqrt(d/g): 0.020 for d = 2 mm, g = 9.81 is 0.020 * 0.0142784... s = 2.8557e-4 s
 * (docs/discrete.md: dt* <= 0.020 is converged in dt to 1 - 2 %), to 2 ulp (one square root, one
 * division, one product). */
static void dt_star_sets_the_discrete_time_step(sf_test *t) {
  sf_case c;
  SF_CHECK_INT(t, sf_case_load(&c, "discrete-2d", NULL), SF_OK);
  SF_CHECK(t, c.numerics.dt_star == 0.0 && sf_case_discrete_dt(&c) == 5e-4);
  SF_CHECK_INT(t, sf_case_set(&c, "numerics.dt_star=0.02", NULL), SF_OK);
  SF_CHECK_REL(t, sf_case_discrete_dt(&c), 0.02 * sqrt(0.002 / 9.81), ULP2);
  SF_CHECK_CLOSE(t, sf_case_discrete_dt(&c), 2.8557e-4, 1e-8);
  SF_CHECK(t, sf_case_set(&c, "numerics.dt_star=-1", NULL) == SF_ERR_INPUT);
}

static void docs_list_every_key(sf_test *t) {
  FILE *f = fopen(SF_SOURCE_DIR "/docs/cases.md", "rb");
  SF_CHECK(t, f != NULL);
  if (!f) return;
  static char text[1 << 17];
  size_t n = fread(text, 1, sizeof text - 1, f);
  fclose(f);
  text[n] = '\0';
  for (const sf_key *k = sf_case_keys(); k->name; k++) {
    char needle[80];
    snprintf(needle, sizeof needle, "| `%s.%s` |", k->section, k->name);
    if (!contains(text, needle)) fprintf(stderr, "  docs/cases.md lacks %s\n", needle);
    SF_CHECK(t, contains(text, needle));
  }
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(parses_unit_suffixes),
      SF_TEST_ENTRY(dt_star_sets_the_discrete_time_step),
      SF_TEST_ENTRY(defaults_are_the_continuum_reference),
      SF_TEST_ENTRY(defaults_round_trip_exactly),
      SF_TEST_ENTRY(every_key_changed_round_trips),
      SF_TEST_ENTRY(parse_errors_name_file_line_key_and_range),
      SF_TEST_ENTRY(failed_load_leaves_case_unchanged),
      SF_TEST_ENTRY(file_errors_name_file_and_line),
      SF_TEST_ENTRY(unit_values_write_back_without_round_off),
      SF_TEST_ENTRY(loads_a_file_with_units),
      SF_TEST_ENTRY(overrides_apply_and_explain),
      SF_TEST_ENTRY(validation_names_the_keys),
      SF_TEST_ENTRY(builtin_cases_load_and_validate),
      SF_TEST_ENTRY(docs_list_every_key),
  };
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
