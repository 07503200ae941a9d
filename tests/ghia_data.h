/* ghia_data.h — the lid-driven cavity tables of Ghia, Ghia & Shin (J. Comput. Phys. 48 (1982)
 * 387) in tests/data: u on the vertical centre line, v on the horizontal one, at Re = 100, 400
 * and 1000. Shared by the collocated and the staggered solvers' cavity tests. */
#ifndef SF_TEST_GHIA_DATA_H
#define SF_TEST_GHIA_DATA_H

#include <stdio.h>

typedef struct ghia_row {
  double pos, re100, re400, re1000; /* position along the line; velocity / lid speed */
} ghia_row;

/* Reads up to max rows of tests/data/<name> ("pos,re100,re400,re1000"); returns their number
 * (0 when the file cannot be read). */
static inline int read_ghia(const char *name, ghia_row *rows, int max) {
  char path[512];
  snprintf(path, sizeof path, "%s/%s", SF_TEST_DATA_DIR, name);
  FILE *fp = fopen(path, "r");
  if (!fp) return 0;
  char line[256];
  int n = 0;
  while (fgets(line, sizeof line, fp) && n < max) {
    ghia_row r;
    if (sscanf(line, "%lf,%lf,%lf,%lf", &r.pos, &r.re100, &r.re400, &r.re1000) == 4) rows[n++] = r;
  }
  fclose(fp);
  return n;
}

#endif
