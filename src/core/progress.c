/* progress.c — a progress bar with ETA on terminals, periodic plain lines elsewhere. */
/* gmtime_r, clock_gettime, fileno are POSIX: declare them under -std=c17 (gcc's -fopenmp
 * happened to expose them, clang's does not). */
#define _POSIX_C_SOURCE 200809L
#include "core/progress.h"

#include <fcntl.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

double sf_wall_time(void) {
  struct timespec ts;
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void sf_progress_begin(sf_progress *p, FILE *out, const char *label, double start, double total,
                       bool quiet) {
  memset(p, 0, sizeof *p);
  p->out = out ? out : stderr;
  p->quiet = quiet;
  p->terminal = isatty(fileno(p->out)) != 0;
  p->total = total;
  p->start_value = start;
  p->t_start = sf_wall_time();
  p->t_last_draw = p->t_start;
  p->line_interval = 5.0;
  p->status_interval = 10.0;
  snprintf(p->label, sizeof p->label, "%s", label ? label : "");
}

static double fraction(const sf_progress *p, double value) {
  double span = p->total - p->start_value;
  double frac = span > 0 ? (value - p->start_value) / span : 1.0;
  return frac < 0 ? 0 : frac > 1 ? 1 : frac;
}

/* The status file, replaced atomically; a failure to write it is not the run's failure. */
static void write_status(sf_progress *p, double value) {
  if (!p->status_path[0]) return;
  double now = sf_wall_time();
  char tmp[1100];
  snprintf(tmp, sizeof tmp, "%s.tmp", p->status_path);
  /* only regular files: never through a link or into a FIFO or device (the path was checked
   * when the run began; this keeps a later swap from making the run replace one) */
  struct stat st;
  if (lstat(p->status_path, &st) == 0 && !S_ISREG(st.st_mode)) return;
  int fd = open(tmp, O_WRONLY | O_CREAT | O_TRUNC | O_NOFOLLOW | O_NONBLOCK, 0666);
  if (fd < 0) return;
  if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
    close(fd);
    return;
  }
  FILE *f = fdopen(fd, "w");
  if (!f) {
    close(fd);
    remove(tmp);
    return;
  }
  double done = p->total > 0 ? value / p->total : 1.0; /* of the whole run, not of this attempt */
  done = done < 0 ? 0 : done > 1 ? 1 : done;
  double start = p->total > 0 ? p->start_value / p->total : 1.0;
  start = start < 0 ? 0 : start > 1 ? 1 : start;
  fprintf(f, "fraction %.6f\nvalue %.17g total %.17g\nelapsed %.3f\nstart %.6f\n", done, value,
          p->total, now - p->t_start, start);
  if (fclose(f) == 0)
    rename(tmp, p->status_path);
  else
    remove(tmp);
  p->t_last_status = now;
}

void sf_progress_set_status_file(sf_progress *p, const char *path, double value) {
  snprintf(p->status_path, sizeof p->status_path, "%s", path ? path : "");
  write_status(p, value);
}

static void format_duration(char *buf, size_t n, double seconds) {
  if (seconds < 0 || seconds > 1e7) {
    snprintf(buf, n, "--:--");
    return;
  }
  int s = (int)(seconds + 0.5);
  if (s >= 3600)
    snprintf(buf, n, "%dh%02dm", s / 3600, (s / 60) % 60);
  else
    snprintf(buf, n, "%02d:%02d", s / 60, s % 60);
}

static void draw(sf_progress *p, double value, bool final) {
  double now = sf_wall_time();
  double elapsed = now - p->t_start;
  double frac = fraction(p, value);
  double eta = frac > 1e-9 ? elapsed * (1.0 - frac) / frac : -1.0;
  char eta_text[16], elapsed_text[16];
  format_duration(eta_text, sizeof eta_text, eta);
  format_duration(elapsed_text, sizeof elapsed_text, elapsed);
  double pct = 100.0 * (p->total > 0 ? value / p->total : 1.0);
  if (p->terminal) {
    enum { WIDTH = 30 };
    char bar[WIDTH + 1];
    int filled = (int)(pct / 100.0 * WIDTH);
    for (int i = 0; i < WIDTH; i++) bar[i] = i < filled ? '#' : '.';
    bar[WIDTH] = '\0';
    fprintf(p->out, "\r%s [%s] %5.1f%%  elapsed %s  ETA %s  %s\033[K", p->label, bar, pct,
            elapsed_text, final ? "00:00" : eta_text, p->extra);
    if (final) fputc('\n', p->out);
  } else {
    fprintf(p->out, "%s: %5.1f%% elapsed %s ETA %s %s\n", p->label, pct, elapsed_text,
            final ? "00:00" : eta_text, p->extra);
  }
  fflush(p->out);
  p->t_last_draw = now;
}

void sf_progress_update(sf_progress *p, double value, const char *extra) {
  double now = sf_wall_time();
  if (p->status_path[0] && now - p->t_last_status >= p->status_interval) write_status(p, value);
  if (p->quiet) return;
  if (extra) snprintf(p->extra, sizeof p->extra, "%s", extra);
  double interval = p->terminal ? 0.1 : p->line_interval;
  if (now - p->t_last_draw >= interval) draw(p, value, false);
}

void sf_progress_end(sf_progress *p, double value) {
  write_status(p, value);
  if (p->quiet) return;
  draw(p, value, true);
}
