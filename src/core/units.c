/* units.c — numbers with unit suffixes in case files ("10mm", "190um", "0.5ms", "2.5e-3 m").
 *
 * A value is a decimal number, optional blanks, then an optional suffix from the key's unit
 * family; it is stored in SI (m, s, kg/m^3, m/s^2). A plain number is already SI. Only
 * decimal notation is accepted: strtod's "inf", "nan" and hexadecimal floats are rejected
 * because they are never what a case file means. A power-of-ten suffix moves the decimal
 * exponent ("36mm" is read as "36e-3"), so the SI value is the double nearest the decimal
 * quantity and is written back as 0.036; other factors (min, h, KiB) multiply. Reals are
 * written back with the shortest %.Ng that reads back as the same double, so a written case
 * re-reads identically. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/case_internal.h"
#include "core/text.h"

/* A factor that is not a power of ten (min, h, KiB, ...): the value is multiplied by it. */
#define NOT_DECIMAL 99

typedef struct unit_suffix {
  const char *text;
  double factor; /* SI value of one unit */
  int exp10;     /* factor = 10^exp10, or NOT_DECIMAL */
} unit_suffix;

/* "\xc2\xb5" is MICRO SIGN, "\xce\xbc" GREEK SMALL LETTER MU; both are written as micro. */
static const unit_suffix length_suffixes[] = {
    {"km", 1e3, 3},          {"m", 1.0, 0},    {"cm", 1e-2, -2},
    {"mm", 1e-3, -3},        {"um", 1e-6, -6}, {"\xc2\xb5m", 1e-6, -6},
    {"\xce\xbcm", 1e-6, -6}, {"nm", 1e-9, -9}, {NULL, 0, 0}};
static const unit_suffix time_suffixes[] = {{"s", 1.0, 0},           {"ms", 1e-3, -3},
                                            {"us", 1e-6, -6},        {"\xc2\xb5s", 1e-6, -6},
                                            {"\xce\xbcs", 1e-6, -6}, {NULL, 0, 0}};
static const unit_suffix walltime_suffixes[] = {{"s", 1.0, 0},
                                                {"ms", 1e-3, -3},
                                                {"min", 60.0, NOT_DECIMAL},
                                                {"h", 3600.0, NOT_DECIMAL},
                                                {NULL, 0, 0}};
static const unit_suffix density_suffixes[] = {
    {"kg/m^3", 1.0, 0}, {"kg/m3", 1.0, 0}, {"g/cm^3", 1e3, 3}, {"g/cm3", 1e3, 3}, {NULL, 0, 0}};
static const unit_suffix accel_suffixes[] = {{"m/s^2", 1.0, 0}, {"m/s2", 1.0, 0}, {NULL, 0, 0}};
static const unit_suffix memory_suffixes[] = {{"B", 1.0, 0},
                                              {"kB", 1e3, 3},
                                              {"MB", 1e6, 6},
                                              {"GB", 1e9, 9},
                                              {"TB", 1e12, 12},
                                              {"KiB", 1024.0, NOT_DECIMAL},
                                              {"MiB", 1048576.0, NOT_DECIMAL},
                                              {"GiB", 1073741824.0, NOT_DECIMAL},
                                              {"TiB", 1099511627776.0, NOT_DECIMAL},
                                              {NULL, 0, 0}};
static const unit_suffix no_suffixes[] = {{NULL, 0, 0}};

static const unit_suffix *suffixes_of(sf_unit u) {
  switch (u) {
    case SF_UNIT_LENGTH:
      return length_suffixes;
    case SF_UNIT_TIME:
      return time_suffixes;
    case SF_UNIT_WALLTIME:
      return walltime_suffixes;
    case SF_UNIT_DENSITY:
      return density_suffixes;
    case SF_UNIT_ACCEL:
      return accel_suffixes;
    case SF_UNIT_MEMORY:
      return memory_suffixes;
    case SF_UNIT_NONE:
      break;
  }
  return no_suffixes;
}

const char *sf_unit_symbol(sf_unit u) {
  switch (u) {
    case SF_UNIT_LENGTH:
      return "m";
    case SF_UNIT_TIME:
      return "s";
    case SF_UNIT_WALLTIME:
      return "s";
    case SF_UNIT_DENSITY:
      return "kg/m^3";
    case SF_UNIT_ACCEL:
      return "m/s^2";
    case SF_UNIT_MEMORY:
      return "B";
    case SF_UNIT_NONE:
      break;
  }
  return "";
}

const char *sf_unit_name(sf_unit u) {
  switch (u) {
    case SF_UNIT_LENGTH:
      return "length";
    case SF_UNIT_TIME:
      return "time";
    case SF_UNIT_WALLTIME:
      return "wall-clock time";
    case SF_UNIT_DENSITY:
      return "density";
    case SF_UNIT_ACCEL:
      return "acceleration";
    case SF_UNIT_MEMORY:
      return "memory size";
    case SF_UNIT_NONE:
      break;
  }
  return "dimensionless number";
}

const char *sf_unit_suffixes(sf_unit u) {
  switch (u) {
    case SF_UNIT_LENGTH:
      return "km, m, cm, mm, um (or \xc2\xb5m), nm";
    case SF_UNIT_TIME:
      return "s, ms, us (or \xc2\xb5s)";
    case SF_UNIT_WALLTIME:
      return "s, ms, min, h";
    case SF_UNIT_DENSITY:
      return "kg/m^3, g/cm^3";
    case SF_UNIT_ACCEL:
      return "m/s^2";
    case SF_UNIT_MEMORY:
      return "B, kB, MB, GB, TB, KiB, MiB, GiB, TiB";
    case SF_UNIT_NONE:
      break;
  }
  return "";
}

static bool is_digit(char c) {
  return c >= '0' && c <= '9';
}
static bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n';
}

bool sf_parse_decimal(const char *text, double *value, const char **end) {
  const char *p = text;
  if (*p == '+' || *p == '-') p++;
  size_t int_digits = 0, frac_digits = 0;
  while (is_digit(*p)) p++, int_digits++;
  if (*p == '.') {
    p++;
    while (is_digit(*p)) p++, frac_digits++;
  }
  if (int_digits + frac_digits == 0) return false;
  if (*p == 'e' || *p == 'E') {
    const char *q = p + 1;
    if (*q == '+' || *q == '-') q++;
    if (is_digit(*q)) {
      while (is_digit(*q)) q++;
      p = q;
    }
  }
  /* strtod reads at least what the grammar above matched (it is a subset of strtod's). */
  char *strtod_end = NULL;
  double x = sf_strtod(text, &strtod_end);
  if (strtod_end != p) return false;
  *value = x;
  *end = p;
  return true;
}

/* The decimal number text[0, len) times 10^exp10, correctly rounded: the exponent is moved
 * into the text and strtod rounds once ("36mm" is strtod("36e-3") = 0.036, where 36 * 1e-3
 * would be 0.036000000000000004, 1e-3 being inexact). false when out of memory. */
static bool scaled_decimal(const char *text, size_t len, int exp10, double *x) {
  size_t mantissa = 0;
  while (mantissa < len && text[mantissa] != 'e' && text[mantissa] != 'E') mantissa++;
  long exponent = 0;
  if (mantissa < len) {
    /* at most 9 digits of it matter: beyond, strtod gives 0 or overflows either way */
    const char *q = text + mantissa + 1;
    bool negative = *q == '-';
    if (*q == '+' || *q == '-') q++;
    while (q < text + len && *q == '0') q++;
    for (int k = 0; q < text + len && k < 9; q++, k++) exponent = 10 * exponent + (*q - '0');
    if (q < text + len) exponent = 999999999; /* more digits: far beyond any double */
    if (negative) exponent = -exponent;
  }
  exponent += exp10;
  char *buf = malloc(mantissa + 16);
  if (!buf) return false;
  snprintf(buf, mantissa + 16, "%.*se%ld", (int)mantissa, text, exponent);
  *x = sf_strtod(buf, NULL);
  free(buf);
  return true;
}

sf_status sf_parse_quantity(const char *text, sf_unit unit, double *value, sf_error *err) {
  const char *p = text;
  while (is_blank(*p)) p++;
  double x = 0;
  const char *end = NULL;
  if (!sf_parse_decimal(p, &x, &end)) {
    return sf_error_set(err, SF_ERR_INPUT, "'%s' is not a number (expected a %s%s%s)", text,
                        sf_unit_name(unit), unit == SF_UNIT_NONE ? "" : " in ",
                        sf_unit_symbol(unit));
  }
  const char *number = p;
  size_t number_len = (size_t)(end - p);
  while (is_blank(*end)) end++;
  /* The suffix is the rest without trailing blanks. */
  size_t len = strlen(end);
  while (len > 0 && is_blank(end[len - 1])) len--;
  double factor = 1.0;
  if (len > 0) {
    const unit_suffix *s = suffixes_of(unit);
    for (; s->text; s++)
      if (strlen(s->text) == len && strncmp(s->text, end, len) == 0) break;
    if (!s->text) {
      if (unit == SF_UNIT_NONE)
        return sf_error_set(err, SF_ERR_INPUT, "'%s': a dimensionless number takes no unit suffix",
                            text);
      return sf_error_set(
          err, SF_ERR_INPUT, "'%.*s' is not a %s unit in '%s' (use %s, or no suffix for %s)",
          (int)len, end, sf_unit_name(unit), text, sf_unit_suffixes(unit), sf_unit_symbol(unit));
    }
    factor = s->factor;
    if (s->exp10 != NOT_DECIMAL && s->exp10 != 0) {
      if (!scaled_decimal(number, number_len, s->exp10, &x))
        return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading '%s'", text);
      factor = 1.0;
    }
  }
  x *= factor;
  if (!isfinite(x)) return sf_error_set(err, SF_ERR_INPUT, "'%s' is too large to represent", text);
  *value = x;
  return SF_OK;
}

void sf_format_real(double x, char *buf, size_t n) {
  for (int digits = 1; digits <= 17; digits++) {
    snprintf(buf, n, "%.*g", digits, x);
    if (sf_strtod(buf, NULL) == x) break; /* near DBL_MAX a shorter text overflows */
  }
  /* %g switches to an exponent when the exponent reaches the precision: write 2500 rather
   * than 2.5e+03 (same digits, so the value still reads back exactly). */
  const char *e = strchr(buf, 'e');
  if (e) {
    int exponent = atoi(e + 1);
    if (exponent > 0 && exponent < 16) snprintf(buf, n, "%.*g", exponent + 1, x);
  }
}
