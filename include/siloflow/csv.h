/* csv.h — the CSV writer of flow.csv, outlet.csv, surface.csv and sweep tables.
 *
 * Format: one header line of column names separated by commas, then one line per row,
 * '\n' line ends, no quoting (names may not contain ',', '"' or line breaks). Values
 * are written with the shortest of %.15g, %.16g, %.17g that reads back to the same
 * double (so the file round-trips exactly and short values stay short: 0.1, not
 * 0.10000000000000001); NaN and infinities as `nan`, `inf`, `-inf` (strtod reads them).
 *
 * A CSV file grows while the run goes on, so it is written in place, not atomically;
 * sf_csv_flush pushes the rows written so far to the file (e.g. at each checkpoint).
 * The reader (sf_table_read, sf_table_parse below) gives a table.h table. */
#ifndef SILOFLOW_CSV_H
#define SILOFLOW_CSV_H

#include <stddef.h>

#include "siloflow/status.h"
#include "siloflow/table.h"

typedef struct sf_csv sf_csv;

typedef enum {
  SF_CSV_CREATE, /* create or truncate the file and write the header */
  SF_CSV_APPEND  /* (resume) keep an existing file whose header equals `header` and append
                    to it; an unfinished last line (no '\n', left by a crash) is dropped.
                    A missing file is created as with SF_CSV_CREATE. */
} sf_csv_mode;

/* Opens path with the comma-separated column names in header ("t,inside,outflow,Q_i").
 * SF_ERR_INPUT for an invalid header, SF_ERR_IO when the file cannot be opened or, in
 * append mode, has another header. */
sf_status sf_csv_open(sf_csv **out, const char *path, const char *header, sf_csv_mode mode,
                      sf_error *err);
/* Number of columns of the open file. */
size_t sf_csv_columns(const sf_csv *csv);
/* Writes one row; n must equal sf_csv_columns (checked by SF_ASSERT). */
sf_status sf_csv_write_row(sf_csv *csv, const double *values, size_t n, sf_error *err);
/* Flushes the rows written so far to the operating system. */
sf_status sf_csv_flush(sf_csv *csv, sf_error *err);
/* Flushes, fsyncs and closes; reports any write error that happened on the way. *csv
 * becomes NULL. Safe with *csv == NULL. */
sf_status sf_csv_close(sf_csv **csv, sf_error *err);

/* ---- Reading: CSV text into a table (table.h; the format of its header comment) ---- */

/* Reads path into a new table (*out, destroy with sf_table_destroy). */
sf_status sf_table_read(const char *path, sf_table **out, sf_error *err);
/* Parses CSV text; `origin` names it in messages. */
sf_status sf_table_parse(const char *text, const char *origin, sf_table **out, sf_error *err);

#endif
