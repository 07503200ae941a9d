/* table.h — a numeric table: named columns of doubles, as read from a CSV file with a header
 * of column names (the reader, sf_table_read / sf_table_parse, is csv.h's).
 *
 * Format: the first line that is neither blank nor a comment holds the column names,
 * separated by commas; every following line holds one number per column. Lines whose
 * first non-blank character is '#' are comments and are skipped, as are blank lines.
 * A UTF-8 byte-order mark at the start of the text is ignored.
 * Cells are trimmed of white space (and of one pair of double quotes); an empty cell
 * or "nan" (any case) is a NaN, "inf"/"-inf" are infinities. Column names are looked
 * up exactly first, then without regard to case ("q" finds "Q"); two columns may differ
 * only by case ("D" the orifice, "d" the grain size), and the _exact functions are for
 * such names, where case carries meaning. Errors (SF_ERR_INPUT) name the file, the line and the
 * column; a file that cannot be read is SF_ERR_IO.
 *
 * Text columns: a cell that is not a number and does not look like one (it does not
 * start with a digit, a sign or a point: "continuum", "ok") makes its column a text
 * column, e.g. the `model` and `status` columns of a sweep's results.csv. The table still
 * reads; a text column has no numeric values (sf_table_column returns NULL) and asking
 * for it with sf_table_require is an error that names the first such cell (file, line,
 * column). A malformed number ("3.2.1", "1e999") is an error when the file is read.
 *
 * Values are stored column by column, so a column is one contiguous array of nrows
 * doubles, in whatever unit the file uses (the table does not interpret them). */
#ifndef SILOFLOW_TABLE_H
#define SILOFLOW_TABLE_H

#include <stddef.h>

#include "siloflow/status.h"

typedef struct sf_table {
  size_t ncols, nrows;
  char **names;     /* ncols column names, as written in the header (trimmed) */
  double *values;   /* ncols * nrows: column c is values[c * nrows ... c * nrows + nrows - 1] */
  char **text_cell; /* ncols: NULL for a numeric column, else the message naming its first
                     * text cell ("runs.csv:3: column 2 ('b'): 'x7' is not a number") */
  size_t *line;     /* nrows: the 1-based line of the text each row was read from */
  char origin[256]; /* the file name (or the origin given to sf_table_parse) */
} sf_table;

/* Frees the table and NULLs *table. */
void sf_table_destroy(sf_table **table);
/* Index of the column called name (exact match first, then case-insensitive), or -1. */
int sf_table_find(const sf_table *table, const char *name);
/* Index of the column called exactly name (case-sensitive), or -1. */
int sf_table_find_exact(const sf_table *table, const char *name);
/* The message of the first text cell of the column called name (exact match first, then
 * case-insensitive), or NULL when the column is numeric or missing. */
const char *sf_table_text_column(const sf_table *table, const char *name);
/* The numeric column called exactly name, or NULL (missing, or a text column). */
const double *sf_table_column_exact(const sf_table *table, const char *name);
/* The numeric column called name (nrows values), or NULL (missing, or a text column). */
const double *sf_table_column(const sf_table *table, const char *name);
/* Like sf_table_column (case-insensitive fallback), but a missing column is an SF_ERR_INPUT error
 * that names the file, the column wanted and the columns present; `purpose` says what needs it
 * ("law 3.4"), may be NULL. */
sf_status sf_table_require(const sf_table *table, const char *name, const char *purpose,
                           const double **column, sf_error *err);

#endif
