/* csv_read.c — the CSV reader of numeric tables (csv.h): a header of names, '#' comments, NaN
 * cells, into the in-memory table of table.h (core).
 *
 * One pass over the text, line by line: the first non-blank, non-comment line is the
 * header; each later data line must have exactly as many cells as the header. Numbers
 * are read with strtod and must use the whole cell; "", "nan" and "NaN" are NaN. Rows are
 * gathered row-major in a growing buffer and transposed once at the end, so a column is
 * a contiguous array (what the fits and the sweep collector want). */
#define _POSIX_C_SOURCE 200809L
#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/text.h"
#include "siloflow/assert.h"
#include "siloflow/csv.h"
#include "siloflow/table.h"

/* Copies the cell [begin, end) into buf, trimmed and unquoted; false if it did not fit. */
static bool cell_text(const char *begin, const char *end, char *buf, size_t n) {
  while (begin < end && isspace((unsigned char)*begin)) begin++;
  while (end > begin && isspace((unsigned char)end[-1])) end--;
  if (end - begin >= 2 && *begin == '"' && end[-1] == '"') {
    begin++;
    end--;
  }
  size_t len = (size_t)(end - begin);
  bool fits = len < n;
  if (!fits) len = n - 1;
  memcpy(buf, begin, len);
  buf[len] = '\0';
  return fits;
}

static bool is_blank_or_comment(const char *begin, const char *end) {
  while (begin < end && isspace((unsigned char)*begin)) begin++;
  return begin == end || *begin == '#';
}

/* The end of the cell that starts at p on the line [p, stop): the next comma outside double
 * quotes, or stop. A quoted cell ("a, b", with "" for a quote inside) may hold commas. */
static const char *cell_end(const char *p, const char *stop) {
  bool quoted = false;
  for (; p < stop; p++) {
    if (*p == '"')
      quoted = !quoted; /* "" inside a quoted cell toggles twice */
    else if (*p == ',' && !quoted)
      break;
  }
  return p;
}

/* Number of cells of the line [begin, end). */
static size_t count_cells(const char *begin, const char *end) {
  size_t n = 1;
  for (const char *p = cell_end(begin, end); p < end; p = cell_end(p + 1, end)) n++;
  return n;
}

static bool parse_number(const char *cell, double *value) {
  if (cell[0] == '\0' || sf_compare_nocase(cell, "nan") == 0 ||
      sf_compare_nocase(cell, "-nan") == 0) {
    *value = NAN;
    return true;
  }
  char *end = NULL;
  errno = 0;
  double v = sf_strtod(cell, &end);
  if (end == cell || *end != '\0') return false;
  if (errno == ERANGE && fabs(v) > 1.0) return false; /* overflow; underflow to 0 is fine */
  *value = v;
  return true;
}

/* True when a cell starts like a number (digit, sign or point): such a cell that does not
 * parse is a malformed number, an error; any other text makes a text column. */
static bool looks_numeric(const char *cell) {
  return isdigit((unsigned char)cell[0]) || cell[0] == '+' || cell[0] == '-' || cell[0] == '.';
}

static sf_status parse_header(sf_table *t, const char *begin, const char *end, size_t line,
                              sf_error *err) {
  t->ncols = count_cells(begin, end);
  t->names = calloc(t->ncols, sizeof *t->names);
  t->text_cell = calloc(t->ncols, sizeof *t->text_cell);
  if (!t->names || !t->text_cell)
    return sf_error_set(err, SF_ERR_NOMEM, "%s: out of memory", t->origin);
  const char *p = begin;
  for (size_t c = 0; c < t->ncols; c++) {
    const char *q = cell_end(p, end);
    char name[256];
    (void)cell_text(p, q, name, sizeof name); /* names are cut at 255 characters */
    if (name[0] == '\0') {
      t->ncols = c;
      return sf_error_set(err, SF_ERR_INPUT, "%s:%zu: column %zu of the header has no name",
                          t->origin, line, c + 1);
    }
    for (size_t k = 0; k < c; k++)
      if (strcmp(t->names[k], name) == 0) {
        t->ncols = c;
        return sf_error_set(err, SF_ERR_INPUT, "%s:%zu: column %zu ('%s') repeats column %zu",
                            t->origin, line, c + 1, name, k + 1);
      }
    t->names[c] = malloc(strlen(name) + 1);
    if (!t->names[c]) {
      t->ncols = c;
      return sf_error_set(err, SF_ERR_NOMEM, "%s: out of memory", t->origin);
    }
    strcpy(t->names[c], name);
    p = q + 1;
  }
  return SF_OK;
}

sf_status sf_table_parse(const char *text, const char *origin, sf_table **out, sf_error *err) {
  SF_ASSERT(text && out);
  *out = NULL;
  sf_table *t = calloc(1, sizeof *t);
  if (!t) return sf_error_set(err, SF_ERR_NOMEM, "out of memory reading %s", origin);
  snprintf(t->origin, sizeof t->origin, "%s", origin ? origin : "(table)");
  double *rows = NULL; /* row-major while reading */
  size_t *lines = NULL;
  size_t cap = 0, line_cap = 0;
  sf_status s = SF_OK;
  bool have_header = false;
  size_t line = 0;
  const char *p = text;
  /* A UTF-8 byte-order mark (spreadsheets write one) is not part of the first column's name. */
  if ((unsigned char)p[0] == 0xEF && (unsigned char)p[1] == 0xBB && (unsigned char)p[2] == 0xBF)
    p += 3;
  while (*p && s == SF_OK) {
    const char *end = p;
    while (*end && *end != '\n') end++;
    const char *stop = end;
    if (stop > p && stop[-1] == '\r') stop--;
    line++;
    if (!is_blank_or_comment(p, stop)) {
      if (!have_header) {
        s = parse_header(t, p, stop, line, err);
        have_header = true;
      } else {
        size_t ncells = count_cells(p, stop);
        if (ncells != t->ncols) {
          s = sf_error_set(err, SF_ERR_INPUT, "%s:%zu: %zu cells, but the header has %zu columns",
                           t->origin, line, ncells, t->ncols);
          break;
        }
        if ((t->nrows + 1) * t->ncols > cap) {
          size_t ncap = cap ? 2 * cap : 64 * t->ncols;
          double *grown = realloc(rows, ncap * sizeof *rows);
          if (!grown) {
            s = sf_error_set(err, SF_ERR_NOMEM, "%s: out of memory", t->origin);
            break;
          }
          rows = grown;
          cap = ncap;
        }
        if (t->nrows + 1 > line_cap) {
          size_t ncap = line_cap ? 2 * line_cap : 64;
          size_t *grown = realloc(lines, ncap * sizeof *lines);
          if (!grown) {
            s = sf_error_set(err, SF_ERR_NOMEM, "%s: out of memory", t->origin);
            break;
          }
          lines = grown;
          line_cap = ncap;
        }
        lines[t->nrows] = line;
        const char *c0 = p;
        for (size_t c = 0; c < t->ncols; c++) {
          const char *c1 = cell_end(c0, stop);
          char cell[128];
          bool fits = cell_text(c0, c1, cell, sizeof cell);
          double v;
          if (!fits || !parse_number(cell, &v)) {
            char message[sizeof err->message];
            snprintf(message, sizeof message, "%s:%zu: column %zu ('%s'): '%s' is not a number",
                     t->origin, line, c + 1, t->names[c], cell);
            if (looks_numeric(cell)) {
              s = sf_error_set(err, SF_ERR_INPUT, "%s", message);
              break;
            }
            /* A text cell: the column becomes a text column (see table.h). */
            v = NAN;
            if (!t->text_cell[c] && !(t->text_cell[c] = strdup(message))) {
              s = sf_error_set(err, SF_ERR_NOMEM, "%s: out of memory", t->origin);
              break;
            }
          }
          rows[t->nrows * t->ncols + c] = v;
          c0 = c1 + 1;
        }
        if (s == SF_OK) t->nrows++;
      }
    }
    p = *end ? end + 1 : end;
  }
  if (s == SF_OK && !have_header)
    s = sf_error_set(err, SF_ERR_INPUT, "%s: no header line (the file is empty or only comments)",
                     t->origin);
  if (s == SF_OK) {
    size_t total = t->ncols * (t->nrows ? t->nrows : 1);
    t->values = malloc(total * sizeof *t->values);
    if (!t->values) s = sf_error_set(err, SF_ERR_NOMEM, "%s: out of memory", t->origin);
    for (size_t r = 0; s == SF_OK && r < t->nrows; r++)
      for (size_t c = 0; c < t->ncols; c++) t->values[c * t->nrows + r] = rows[r * t->ncols + c];
  }
  free(rows);
  if (s == SF_OK) {
    t->line = lines ? lines : malloc(sizeof *t->line);
    lines = NULL;
    if (!t->line) s = sf_error_set(err, SF_ERR_NOMEM, "%s: out of memory", t->origin);
  }
  free(lines);
  if (s != SF_OK) {
    sf_table_destroy(&t);
    return s;
  }
  *out = t;
  return SF_OK;
}

sf_status sf_table_read(const char *path, sf_table **out, sf_error *err) {
  *out = NULL;
  FILE *f = fopen(path, "rb");
  if (!f) return sf_error_set(err, SF_ERR_IO, "%s: cannot open: %s", path, strerror(errno));
  size_t cap = 4096, len = 0;
  char *text = malloc(cap);
  if (!text) {
    fclose(f);
    return sf_error_set(err, SF_ERR_NOMEM, "%s: out of memory", path);
  }
  for (;;) {
    if (len + 1 >= cap) {
      char *grown = realloc(text, 2 * cap);
      if (!grown) {
        free(text);
        fclose(f);
        return sf_error_set(err, SF_ERR_NOMEM, "%s: out of memory", path);
      }
      text = grown;
      cap *= 2;
    }
    size_t got = fread(text + len, 1, cap - 1 - len, f);
    len += got;
    if (got == 0) break;
  }
  bool failed = ferror(f) != 0;
  fclose(f);
  if (failed) {
    free(text);
    return sf_error_set(err, SF_ERR_IO, "%s: read error", path);
  }
  text[len] = '\0';
  if (memchr(text, '\0', len)) {
    free(text);
    return sf_error_set(err, SF_ERR_INPUT, "%s: contains a NUL byte: not a CSV text file", path);
  }
  sf_status s = sf_table_parse(text, path, out, err);
  free(text);
  return s;
}
