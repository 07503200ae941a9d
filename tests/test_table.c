/* test_table.c — the CSV table reader: header, comments, NaN cells, lookup, errors. */
#include <stdio.h>
#include <stdlib.h>

#include "sf_test.h"
#include "siloflow/csv.h"
#include "siloflow/table.h"

static void parses_header_comments_and_nan(sf_test *t) {
  const char *text =
      "# a comment line\n"
      "D, W ,Q\r\n"
      "\n"
      "0.01,0.0035,4.8e-3\r\n"
      "  # indented comment\n"
      "0.02, 0.005 ,nan\n"
      "0.03,,\"1.5\"\n";
  sf_table *tab = NULL;
  sf_error err;
  SF_CHECK_INT(t, sf_table_parse(text, "mem.csv", &tab, &err), SF_OK);
  if (!tab) return;
  SF_CHECK_INT(t, tab->ncols, 3);
  SF_CHECK_INT(t, tab->nrows, 3);
  SF_CHECK(t, strcmp(tab->names[1], "W") == 0);
  SF_CHECK_INT(t, sf_table_find(tab, "q"), 2);
  SF_CHECK_INT(t, sf_table_find(tab, "w"), 1);
  SF_CHECK_INT(t, sf_table_find(tab, "phi"), -1);
  const double *Q = sf_table_column(tab, "Q"), *W = sf_table_column(tab, "w");
  SF_CHECK(t, Q && W);
  if (Q && W) {
    SF_CHECK_CLOSE(t, Q[0], 4.8e-3, 0.0);
    SF_CHECK(t, isnan(Q[1]));
    SF_CHECK_CLOSE(t, Q[2], 1.5, 0.0);
    SF_CHECK_CLOSE(t, W[1], 0.005, 0.0);
    SF_CHECK(t, isnan(W[2]));
  }
  sf_table_destroy(&tab);
  SF_CHECK(t, tab == NULL);
}

/* A quoted cell may hold commas (results.csv quotes a failed run's reason), and a hash such
 * as summary.json's state_hash is a text cell, not a malformed number. */
static void quoted_cells_and_text_columns(sf_test *t) {
  const char *text =
      "run,failure,D,state_hash\n"
      "a,,0.5,fnv1a:84a29377c9531dd1\n"
      "b,\"exit 2: orifice [0.1, 9.1] m, \"\"H\"\"\",9,\n";
  sf_table *tab = NULL;
  sf_error err;
  SF_CHECK_INT(t, sf_table_parse(text, "results.csv", &tab, &err), SF_OK);
  if (!tab) return;
  SF_CHECK_INT(t, tab->ncols, 4);
  SF_CHECK_INT(t, tab->nrows, 2);
  const double *D = sf_table_column(tab, "D");
  SF_CHECK(t, D && D[0] == 0.5 && D[1] == 9);
  SF_CHECK(t,
           sf_table_column(tab, "failure") == NULL && sf_table_column(tab, "state_hash") == NULL);
  sf_table_destroy(&tab);
}

static void errors_name_file_line_and_column(sf_test *t) {
  sf_table *tab = NULL;
  sf_error err;
  /* A text cell makes a text column: the table reads, the column cannot be used. */
  SF_CHECK_INT(t, sf_table_parse("a,b\n1,2\n3,x7\n", "runs.csv", &tab, &err), SF_OK);
  const double *col = NULL;
  if (tab) {
    SF_CHECK(t, sf_table_column(tab, "b") == NULL);
    SF_CHECK(t, sf_table_column(tab, "a") != NULL);
    SF_CHECK_INT(t, sf_table_require(tab, "b", "law 3.4", &col, &err), SF_ERR_INPUT);
    SF_CHECK(t, strstr(err.message, "runs.csv:3") != NULL);
    SF_CHECK(t, strstr(err.message, "column 2") != NULL);
    SF_CHECK(t, strstr(err.message, "'b'") != NULL);
    SF_CHECK(t, strstr(err.message, "x7") != NULL);
    SF_CHECK(t, strstr(err.message, "law 3.4") != NULL);
    sf_table_destroy(&tab);
  }
  /* A malformed number is an error when the file is read. */
  SF_CHECK_INT(t, sf_table_parse("a,b\n1,2\n3,3.2.1\n", "runs.csv", &tab, &err), SF_ERR_INPUT);
  SF_CHECK(t, tab == NULL);
  SF_CHECK(t, strstr(err.message, "runs.csv:3") != NULL && strstr(err.message, "3.2.1") != NULL);
  SF_CHECK_INT(t, sf_table_parse("a,b\n1,2,3\n", "runs.csv", &tab, &err), SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "runs.csv:2") != NULL && strstr(err.message, "3 cells") != NULL);
  SF_CHECK_INT(t, sf_table_parse("# only a comment\n", "c.csv", &tab, &err), SF_ERR_INPUT);
  SF_CHECK_INT(t, sf_table_parse("a,b,a\n1,2,3\n", "dup.csv", &tab, &err), SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "repeats") != NULL);
  SF_CHECK_INT(t, sf_table_parse("a,,b\n1,2,3\n", "e.csv", &tab, &err), SF_ERR_INPUT);
  SF_CHECK_INT(t, sf_table_parse("a\n1e999\n", "o.csv", &tab, &err), SF_ERR_INPUT);
  /* A cell longer than the reader's 127-character buffer is refused, not truncated. */
  char longcell[260] = "a\n";
  for (int i = 0; i < 200; i++) strcat(longcell, "1");
  strcat(longcell, "\n");
  SF_CHECK_INT(t, sf_table_parse(longcell, "l.csv", &tab, &err), SF_ERR_INPUT);
}

static void require_lists_the_columns(sf_test *t) {
  sf_table *tab = NULL;
  sf_error err;
  SF_CHECK_INT(t, sf_table_parse("D,W\n1,2\n", "m.csv", &tab, &err), SF_OK);
  if (!tab) return;
  const double *col = NULL;
  SF_CHECK_INT(t, sf_table_require(tab, "Q", "law 3.4", &col, &err), SF_ERR_INPUT);
  SF_CHECK(t, col == NULL);
  SF_CHECK(t, strstr(err.message, "'Q'") && strstr(err.message, "law 3.4") &&
                  strstr(err.message, "D, W"));
  SF_CHECK_INT(t, sf_table_require(tab, "w", NULL, &col, &err), SF_OK); /* case-insensitive */
  SF_CHECK(t, sf_table_column_exact(tab, "w") == NULL);
  sf_table_destroy(&tab);
  /* D (orifice) and d (grain) may both be columns: exact names win. */
  SF_CHECK_INT(t, sf_table_parse("D,d\n0.01,0.0002\n", "m.csv", &tab, &err), SF_OK);
  if (!tab) return;
  SF_CHECK_CLOSE(t, sf_table_column(tab, "d")[0], 0.0002, 0.0);
  SF_CHECK_CLOSE(t, sf_table_column(tab, "D")[0], 0.01, 0.0);
  sf_table_destroy(&tab);
}

static void reads_files(sf_test *t) {
  const char *path = "test_table_tmp.csv";
  FILE *f = fopen(path, "w");
  SF_CHECK(t, f != NULL);
  if (!f) return;
  fprintf(f, "t,outflow\n");
  for (int i = 0; i < 5000; i++) fprintf(f, "%d,%.17g\n", i, 0.5 * i);
  fclose(f);
  sf_table *tab = NULL;
  sf_error err;
  SF_CHECK_INT(t, sf_table_read(path, &tab, &err), SF_OK);
  if (tab) {
    SF_CHECK_INT(t, tab->nrows, 5000);
    const double *m = sf_table_column(tab, "outflow");
    SF_CHECK(t, m && m[4999] == 0.5 * 4999);
    SF_CHECK(t, strcmp(tab->origin, path) == 0);
  }
  sf_table_destroy(&tab);
  remove(path);
  SF_CHECK_INT(t, sf_table_read("no/such/file.csv", &tab, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "no/such/file.csv") != NULL);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(parses_header_comments_and_nan), SF_TEST_ENTRY(quoted_cells_and_text_columns),
      SF_TEST_ENTRY(errors_name_file_line_and_column), SF_TEST_ENTRY(require_lists_the_columns),
      SF_TEST_ENTRY(reads_files)};
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
