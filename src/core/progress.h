/* progress.h — progress reporting for long runs.
 *
 * On a terminal: one self-overwriting bar with percentage, rate and ETA, redrawn at
 * most 10 times a second. Otherwise (log file, CI): one plain line every
 * `line_interval` seconds (default 5 s). Silent when quiet. The clock is the
 * monotonic wall clock.
 *
 * Status file (optional, written even when quiet): every `status_interval` seconds (default
 * 10 s) and at the end, the file named by sf_progress_set_status_file is replaced atomically
 * (written beside it, then renamed) by four lines, for whoever watches the run (the sweep
 * runner's ETA):
 *     fraction F      value / total, 0..1: the done part of the whole run (1 when it
 *                     completes; a resumed run starts at the fraction it had reached)
 *     value V total T the reported quantity and its value at completion
 *     elapsed S       wall seconds since sf_progress_begin (this attempt)
 *     start F0        the fraction this attempt started from (0, or where a resumed run
 *                     took up), so that a watcher can tell this attempt's work from earlier
 *                     attempts' */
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
  char extra[96];         /* caller's extra text, e.g. "Q_i = 0.31" */
  char status_path[1024]; /* the status file ("" = none) */
  double status_interval; /* seconds between status-file writes */
  double t_last_status;   /* wall clock of the last write, s */
} sf_progress;

/* Starts reporting towards `total`, from `start`. out NULL means stderr. */
void sf_progress_begin(sf_progress *p, FILE *out, const char *label, double start, double total,
                       bool quiet);
/* Reports that the work has reached `value`; extra may be NULL. Cheap to call often. */
void sf_progress_update(sf_progress *p, double value, const char *extra);
/* Final line (ends the bar on a terminal). */
void sf_progress_end(sf_progress *p, double value);
/* Names the status file (top of file); NULL or "" switches it off. Writes it at once. */
void sf_progress_set_status_file(sf_progress *p, const char *path, double value);
/* The monotonic wall clock in seconds. */
double sf_wall_time(void);

#endif
