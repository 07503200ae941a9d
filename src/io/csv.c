/* csv.c — streaming CSV writer: header, rows of doubles written exactly (shortest
 * round-trip %.15g..%.17g), append mode for resumed runs. */
#define _POSIX_C_SOURCE 200809L
#include "siloflow/csv.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "io/io_util.h"
#include "siloflow/assert.h"

struct sf_csv {
  FILE *f;
  size_t ncolumns;
  bool failed; /* a write error happened (reported at the latest by close) */
  char path[SF_PATH_MAX];
};

/* Normalised header: names trimmed of blanks, joined by ','. Counts the columns. */
static sf_status normalise_header(const char *header, char *out, size_t size, size_t *ncolumns,
                                  sf_error *err) {
  size_t n = 0, columns = 0;
  const char *p = header;
  for (;;) {
    while (*p == ' ' || *p == '\t') p++;
    const char *start = p;
    while (*p && *p != ',') p++;
    const char *end = p;
    while (end > start && (end[-1] == ' ' || end[-1] == '\t')) end--;
    if (end == start)
      return sf_error_set(err, SF_ERR_INPUT, "CSV header '%s' has an empty column name", header);
    for (const char *c = start; c < end; c++)
      if (*c == '"' || *c == '\n' || *c == '\r')
        return sf_error_set(err, SF_ERR_INPUT,
                            "CSV header '%s': names may not contain quotes or line breaks", header);
    size_t len = (size_t)(end - start);
    if (n + len + 2 > size) return sf_error_set(err, SF_ERR_INPUT, "CSV header too long");
    if (columns > 0) out[n++] = ',';
    memcpy(out + n, start, len);
    n += len;
    columns++;
    if (*p == '\0') break;
    p++;
  }
  out[n] = '\0';
  *ncolumns = columns;
  return SF_OK;
}

/* Append mode: checks the header of an existing file and drops an unfinished last line. */
static sf_status prepare_append(FILE *f, const char *path, const char *header, sf_error *err) {
  char line[8192];
  if (!fgets(line, sizeof line, f))
    return sf_error_set(err, SF_ERR_IO, "cannot append to '%s': it is empty", path);
  line[strcspn(line, "\r\n")] = '\0';
  char existing[8192];
  size_t columns;
  if (normalise_header(line, existing, sizeof existing, &columns, NULL) != SF_OK ||
      strcmp(existing, header) != 0)
    return sf_error_set(err, SF_ERR_IO, "cannot append to '%s': its columns are '%s', not '%s'",
                        path, line, header);
  if (fseek(f, 0, SEEK_END) != 0)
    return sf_error_set(err, SF_ERR_IO, "cannot seek in '%s': %s", path, strerror(errno));
  long size = ftell(f);
  long keep = size;
  while (keep > 0) {
    if (fseek(f, keep - 1, SEEK_SET) != 0)
      return sf_error_set(err, SF_ERR_IO, "cannot seek in '%s'", path);
    if (fgetc(f) == '\n') break;
    keep--;
  }
  if (keep < size) {
    fflush(f);
    if (ftruncate(fileno(f), (off_t)keep) != 0)
      return sf_error_set(err, SF_ERR_IO, "cannot truncate '%s': %s", path, strerror(errno));
  }
  if (fseek(f, 0, SEEK_END) != 0) return sf_error_set(err, SF_ERR_IO, "cannot seek in '%s'", path);
  return SF_OK;
}

sf_status sf_csv_open(sf_csv **out, const char *path, const char *header, sf_csv_mode mode,
                      sf_error *err) {
  *out = NULL;
  char normal[8192];
  size_t ncolumns;
  sf_status s = normalise_header(header, normal, sizeof normal, &ncolumns, err);
  if (s != SF_OK) return s;
  sf_csv *csv = calloc(1, sizeof *csv);
  if (!csv) return sf_error_set(err, SF_ERR_NOMEM, "out of memory opening '%s'", path);
  if (snprintf(csv->path, sizeof csv->path, "%s", path) >= (int)sizeof csv->path) {
    free(csv);
    return sf_error_set(err, SF_ERR_IO, "path too long: '%s'", path);
  }
  csv->ncolumns = ncolumns;
  struct stat st;
  bool append = (mode == SF_CSV_APPEND) && stat(path, &st) == 0;
  csv->f = fopen(path, append ? "r+" : "w");
  if (!csv->f) {
    s = sf_error_set(err, SF_ERR_IO, "cannot open '%s' for writing: %s", path, strerror(errno));
    free(csv);
    return s;
  }
  if (append) {
    s = prepare_append(csv->f, path, normal, err);
  } else if (fprintf(csv->f, "%s\n", normal) < 0) {
    s = sf_error_set(err, SF_ERR_IO, "cannot write '%s': %s", path, strerror(errno));
  }
  if (s != SF_OK) {
    fclose(csv->f);
    free(csv);
    return s;
  }
  *out = csv;
  return SF_OK;
}

size_t sf_csv_columns(const sf_csv *csv) {
  return csv->ncolumns;
}

sf_status sf_csv_write_row(sf_csv *csv, const double *values, size_t n, sf_error *err) {
  SF_ASSERT(n == csv->ncolumns);
  char line[SF_DOUBLE_CHARS];
  for (size_t i = 0; i < n; i++) {
    sf_io_format_double(line, values[i]);
    if ((i > 0 && fputc(',', csv->f) == EOF) || fputs(line, csv->f) == EOF) csv->failed = true;
  }
  if (fputc('\n', csv->f) == EOF) csv->failed = true;
  if (csv->failed)
    return sf_error_set(err, SF_ERR_IO, "cannot write '%s': %s", csv->path, strerror(errno));
  return SF_OK;
}

sf_status sf_csv_flush(sf_csv *csv, sf_error *err) {
  if (fflush(csv->f) != 0 || csv->failed) {
    csv->failed = true;
    return sf_error_set(err, SF_ERR_IO, "cannot write '%s': %s", csv->path, strerror(errno));
  }
  return SF_OK;
}

sf_status sf_csv_close(sf_csv **csv, sf_error *err) {
  if (!csv || !*csv) return SF_OK;
  sf_csv *c = *csv;
  *csv = NULL;
  bool failed = c->failed || fflush(c->f) != 0 || ferror(c->f) || fsync(fileno(c->f)) != 0;
  int saved = errno;
  if (fclose(c->f) != 0) failed = true;
  sf_status s = SF_OK;
  if (failed)
    s = sf_error_set(err, SF_ERR_IO, "cannot write '%s': %s", c->path,
                     strerror(saved ? saved : EIO));
  free(c);
  return s;
}
