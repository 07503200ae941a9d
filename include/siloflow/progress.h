/* progress.h — progress reporting for long runs.
 *
 * On a terminal: one self-overwriting bar with percentage, rate and ETA, redrawn at
 * most 10 times a second. Otherwise (log file, CI): one plain line every
 * `line_interval` seconds (default 5 s). Silent when quiet. The clock is the
 * monotonic wall clock. */
#ifndef SILOFLOW_PROGRESS_H
#define SILOFLOW_PROGRESS_H

#include <stdbool.h>
#include <stdio.h>

typedef struct sf_progress {
  FILE *out;
  bool quiet;
  bool terminal;
  double total;         /* the quantity at completion (e.g. simulated end time) */
  double start_value;   /* value at begin (a resumed run starts part-way) */
  double t_start;       /* wall clock at begin, s */
  double t_last_draw;   /* wall clock of the last output, s */
  double line_interval; /* seconds between plain lines */
  char label[64];
  char extra[96];       /* caller's extra text, e.g. "Q_i = 0.31" */
} sf_progress;

/* Starts reporting towards `total`, from `start`. out NULL means stderr. */
void sf_progress_begin(sf_progress *p, FILE *out, const char *label, double start, double total,
                       bool quiet);
/* Reports that the work has reached `value`; extra may be NULL. Cheap to call often. */
void sf_progress_update(sf_progress *p, double value, const char *extra);
/* Final line (ends the bar on a terminal). */
void sf_progress_end(sf_progress *p, double value);
/* The monotonic wall clock in seconds. */
double sf_wall_time(void);

#endif
