/* table.c — the numeric table in memory: columns by name (table.h). Reading one from CSV
 * text is the io layer's (csv.h: sf_table_parse, sf_table_read). */
#include "siloflow/table.h"

#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/text.h"

void sf_table_destroy(sf_table **table) {
  if (!table || !*table) return;
  sf_table *t = *table;
  for (size_t c = 0; c < t->ncols; c++) {
    free(t->names[c]);
    if (t->text_cell) free(t->text_cell[c]);
  }
  free(t->names);
  free(t->text_cell);
  free(t->values);
  free(t->line);
  free(t);
  *table = NULL;
}

int sf_table_find_exact(const sf_table *table, const char *name) {
  for (size_t c = 0; c < table->ncols; c++)
    if (strcmp(table->names[c], name) == 0) return (int)c;
  return -1;
}

int sf_table_find(const sf_table *table, const char *name) {
  int exact = sf_table_find_exact(table, name);
  if (exact >= 0) return exact;
  for (size_t c = 0; c < table->ncols; c++)
    if (sf_compare_nocase(table->names[c], name) == 0) return (int)c;
  return -1;
}

const double *sf_table_column_exact(const sf_table *table, const char *name) {
  int c = sf_table_find_exact(table, name);
  return c < 0 || table->text_cell[c] ? NULL : table->values + (size_t)c * table->nrows;
}

const double *sf_table_column(const sf_table *table, const char *name) {
  int c = sf_table_find(table, name);
  return c < 0 || table->text_cell[c] ? NULL : table->values + (size_t)c * table->nrows;
}

const char *sf_table_text_column(const sf_table *table, const char *name) {
  int c = sf_table_find(table, name);
  return c < 0 ? NULL : table->text_cell[c];
}

sf_status sf_table_require(const sf_table *table, const char *name, const char *purpose,
                           const double **column, sf_error *err) {
  *column = sf_table_column(table, name);
  if (*column) return SF_OK;
  const char *text = sf_table_text_column(table, name);
  if (text)
    return sf_error_set(err, SF_ERR_INPUT, "%s%s%s: a text column, not numbers", text,
                        purpose ? ", needed by " : "", purpose ? purpose : "");
  char present[512] = "";
  size_t used = 0;
  for (size_t c = 0; c < table->ncols && used + 1 < sizeof present; c++) {
    int w = snprintf(present + used, sizeof present - used, "%s%s", c ? ", " : "", table->names[c]);
    if (w < 0 || (size_t)w >= sizeof present - used) break;
    used += (size_t)w;
  }
  return sf_error_set(err, SF_ERR_INPUT, "%s: no column '%s'%s%s (columns: %s)", table->origin,
                      name, purpose ? " needed by " : "", purpose ? purpose : "", present);
}
