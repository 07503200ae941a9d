/* bench_csv.h — the figures of a benchmark as CSV (not part of the library).
 *
 * Every benchmark program takes `--csv PATH` and writes one row per figure, in long form:
 *
 *   benchmark,section,metric,threads,size,value,unit
 *
 * (`size` is the problem size the row is about: cells across L, disks; 0 when none). The
 * figures are the same ones the program prints; `make bench` writes BUILD/bench/results/NAME.csv.
 * A failure to write exits with status 4. */
#ifndef SILOFLOW_BENCH_CSV_H
#define SILOFLOW_BENCH_CSV_H

#include <stdio.h>

typedef struct bench_csv {
  FILE *f;               /* NULL: no --csv given, rows are dropped */
  const char *benchmark; /* the program's name, first column */
} bench_csv;

/* Opens path (NULL: a bench_csv that drops its rows) and writes the header. */
bench_csv bench_csv_open(const char *path, const char *benchmark);
void bench_csv_row(bench_csv *csv, const char *section, const char *metric, int threads, long size,
                   double value, const char *unit);
/* Closes the file; exits with status 4 if the rows could not be written. */
void bench_csv_close(bench_csv *csv);

#endif
