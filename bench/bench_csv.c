/* bench_csv.c — benchmark figures as long-form CSV (bench_csv.h). */
#include "bench_csv.h"

#include <stdlib.h>

bench_csv bench_csv_open(const char *path, const char *benchmark) {
  bench_csv csv = {NULL, benchmark};
  if (!path) return csv;
  csv.f = fopen(path, "w");
  if (!csv.f) {
    perror(path);
    exit(4);
  }
  fprintf(csv.f, "benchmark,section,metric,threads,size,value,unit\n");
  return csv;
}

void bench_csv_row(bench_csv *csv, const char *section, const char *metric, int threads, long size,
                   double value, const char *unit) {
  if (!csv->f) return;
  fprintf(csv->f, "%s,%s,%s,%d,%ld,%.17g,%s\n", csv->benchmark, section, metric, threads, size,
          value, unit);
}

void bench_csv_close(bench_csv *csv) {
  if (!csv->f) return;
  if (ferror(csv->f) || fclose(csv->f) != 0) {
    perror("bench csv");
    exit(4);
  }
  csv->f = NULL;
}
