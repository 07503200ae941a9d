/* figure.c — figures as NAME.dat + NAME.gp + NAME.png, drawn by gnuplot (pngcairo).
 *
 * The data go to NAME.dat as gnuplot index blocks (the heatmap first, as "x y value"
 * rows of cell centres with a blank line after each grid row, then one block per
 * non-empty series); NAME.gp plots them by index, with the figure's directory as the
 * working directory, so `cd DIR && gnuplot NAME.gp` redraws NAME.png from the two files
 * alone. gnuplot runs as a child process (fork + chdir + execv of the path found on
 * PATH once, with standard input from /dev/null and its output captured through a
 * pipe for the error message); no shell is involved, so paths need no quoting. When
 * gnuplot is missing the .dat and .gp are still written and the plotter warns once. */
#define _POSIX_C_SOURCE 200809L
#include "siloflow/figure.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include "io/io_util.h"

struct sf_plotter {
  sf_logger *log;
  bool can_render;
  bool warned;
  char gnuplot[SF_PATH_MAX]; /* absolute or PATH-relative path of the executable */
};

/* Runs argv[0] = exe with argv in directory cwd (NULL: ours); the last output of the
 * child goes into out (size bytes). Returns the exit status, or -1 if it could not run. */
static int run_captured(const char *exe, char *const argv[], const char *cwd, char *out,
                        size_t size) {
  out[0] = '\0';
  int fds[2];
  if (pipe(fds) != 0) return -1;
  pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return -1;
  }
  if (pid == 0) {
    /* Only async-signal-safe calls between fork and exec (the parent may be threaded). */
    int null_fd = open("/dev/null", O_RDONLY);
    if (null_fd >= 0) dup2(null_fd, STDIN_FILENO);
    dup2(fds[1], STDOUT_FILENO);
    dup2(fds[1], STDERR_FILENO);
    close(fds[0]);
    close(fds[1]);
    if (cwd && chdir(cwd) != 0) _exit(126);
    execv(exe, argv);
    _exit(127);
  }
  close(fds[1]);
  size_t used = 0;
  char chunk[512];
  for (;;) {
    ssize_t got = read(fds[0], chunk, sizeof chunk);
    if (got < 0 && errno == EINTR) continue;
    if (got <= 0) break;
    /* Keep the tail: gnuplot's error is at the end. */
    size_t n = (size_t)got;
    if (n >= size - 1) {
      memcpy(out, chunk + n - (size - 1), size - 1);
      used = size - 1;
    } else {
      if (used + n > size - 1) {
        size_t drop = used + n - (size - 1);
        memmove(out, out + drop, used - drop);
        used -= drop;
      }
      memcpy(out + used, chunk, n);
      used += n;
    }
  }
  out[used] = '\0';
  close(fds[0]);
  int status;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) return -1;
  }
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/* Finds an executable called name in the directories of PATH. */
static bool find_on_path(const char *name, char *out, size_t size) {
  const char *path = getenv("PATH");
  if (!path) return false;
  const char *p = path;
  for (;;) {
    const char *colon = strchr(p, ':');
    size_t len = colon ? (size_t)(colon - p) : strlen(p);
    const char *dir = len ? p : ".";
    int dir_len = len ? (int)len : 1;
    if (snprintf(out, size, "%.*s/%s", dir_len, dir, name) < (int)size) {
      struct stat st;
      if (stat(out, &st) == 0 && S_ISREG(st.st_mode) && access(out, X_OK) == 0) return true;
    }
    if (!colon) return false;
    p = colon + 1;
  }
}

sf_plotter *sf_plotter_create(sf_logger *log) {
  sf_plotter *p = calloc(1, sizeof *p);
  if (!p) return NULL;
  p->log = log;
  if (find_on_path("gnuplot", p->gnuplot, sizeof p->gnuplot)) {
    char output[512];
    char *argv[] = {"gnuplot", "-e", "set terminal pngcairo", NULL};
    int rc = run_captured(p->gnuplot, argv, NULL, output, sizeof output);
    p->can_render = (rc == 0);
    if (!p->can_render)
      sf_log_debug(log, "gnuplot at %s lacks the pngcairo terminal: %s", p->gnuplot, output);
  }
  return p;
}

void sf_plotter_destroy(sf_plotter **p) {
  if (!p || !*p) return;
  free(*p);
  *p = NULL;
}

bool sf_plotter_can_render(const sf_plotter *p) {
  return p && p->can_render;
}

/* A gnuplot single-quoted string (no escapes inside; ' doubled; line breaks become spaces). */
static void put_quoted(FILE *f, const char *text) {
  fputc('\'', f);
  for (const char *c = text ? text : ""; *c; c++) {
    if (*c == '\'')
      fputs("''", f);
    else if (*c == '\n' || *c == '\r')
      fputc(' ', f);
    else
      fputc(*c, f);
  }
  fputc('\'', f);
}

static void put_value(FILE *f, double v) {
  char text[SF_DOUBLE_CHARS];
  if (!isfinite(v)) {
    fputs("NaN", f);
    return;
  }
  sf_io_format_double(text, v);
  fputs(text, f);
}

static sf_status write_data(const sf_figure *fig, const char *dat_path, const char *name,
                            sf_error *err) {
  sf_atomic_file af;
  sf_status s = sf_atomic_open(&af, dat_path, err);
  if (s != SF_OK) return s;
  FILE *f = af.f;
  fprintf(f, "# %s.dat: data of %s.png, drawn by `gnuplot %s.gp` (gnuplot index blocks).\n", name,
          name, name);
  int index = 0;
  if (fig->heatmap) {
    const sf_heatmap *h = fig->heatmap;
    fprintf(f, "# index %d: heatmap %s: x y value (cell centres; one grid row per block)\n",
            index++, h->label ? h->label : "");
    for (int j = 0; j < h->ny; j++) {
      for (int i = 0; i < h->nx; i++) {
        double v = h->values[(size_t)j * (size_t)h->nx + (size_t)i];
        if (h->log_scale && !isgreater(v, 0.0)) v = NAN; /* no colour for log(v <= 0), NaN */
        put_value(f, h->x0 + (i + 0.5) * h->dx);
        fputc(' ', f);
        put_value(f, h->y0 + (j + 0.5) * h->dy);
        fputc(' ', f);
        put_value(f, v);
        fputc('\n', f);
      }
      fputc('\n', f);
    }
    fputs("\n", f);
  }
  if (fig->disks) {
    const sf_disks *d = fig->disks;
    fprintf(f, "# index %d: disks %s: x y r value\n", index++, d->label ? d->label : "");
    for (size_t i = 0; i < d->n; i++) {
      put_value(f, d->x[i]);
      fputc(' ', f);
      put_value(f, d->y[i]);
      fputc(' ', f);
      put_value(f, d->r[i]);
      fputc(' ', f);
      put_value(f, d->value[i]);
      fputc('\n', f);
    }
    fputs("\n\n", f);
  }
  for (size_t k = 0; k < fig->nseries; k++) {
    const sf_series *sr = &fig->series[k];
    if (sr->n == 0) continue;
    bool err_bars = (sr->style == SF_SERIES_ERRORBARS);
    fprintf(f, "# index %d: series %s: x y%s\n", index++, sr->title ? sr->title : "",
            err_bars ? " yerr" : "");
    for (size_t i = 0; i < sr->n; i++) {
      /* A NaN coordinate breaks the line: several polylines (streamlines) in one series. */
      if (!isfinite(sr->x[i]) || !isfinite(sr->y[i])) {
        fputc('\n', f);
        continue;
      }
      put_value(f, sr->x[i]);
      fputc(' ', f);
      put_value(f, sr->y[i]);
      if (err_bars) {
        fputc(' ', f);
        put_value(f, sr->yerr ? sr->yerr[i] : 0.0);
      }
      fputc('\n', f);
    }
    fputs("\n\n", f);
  }
  return sf_atomic_commit(&af, err);
}

static void write_range(FILE *f, const char *axis, double lo, double hi) {
  if (!(lo < hi)) return;
  fprintf(f, "set %srange [", axis);
  put_value(f, lo);
  fputc(':', f);
  put_value(f, hi);
  fputs("]\n", f);
}

/* A tic step of 1, 2 or 5 times a power of ten that cuts a width w into at most n pieces. */
static double tic_step(double w, int n) {
  double raw = w / n, mag = pow(10.0, floor(log10(raw)));
  static const double m[] = {1.0, 2.0, 5.0, 10.0};
  for (int k = 0; k < 4; k++)
    if (m[k] * mag >= raw * (1.0 - 1e-12)) return m[k] * mag;
  return 10.0 * mag;
}

/* Viridis (matplotlib's), sampled at t = 0, 1/8, ..., 1: perceptually uniform, readable in
 * grey and by colour-blind readers. */
static const unsigned viridis[9] = {0x440154, 0x472d7b, 0x3b528b, 0x2c728e, 0x21918c,
                                    0x28ae80, 0x5ec962, 0xaddc30, 0xfde725};

static void put_palette(FILE *f) {
  fputs("set palette defined (", f);
  for (int k = 0; k < 9; k++) fprintf(f, "%s%g '#%06x'", k ? ", " : "", k / 8.0, viridis[k]);
  fputs(")\n", f);
}

/* The viridis colour at t in [0, 1] (linear between the samples). */
static unsigned viridis_at(double t) {
  double u = fmin(1.0, fmax(0.0, t)) * 8.0;
  int k = (int)fmin(7.0, floor(u));
  double w = u - k;
  unsigned c = 0;
  for (int shift = 16; shift >= 0; shift -= 8) {
    double a = (viridis[k] >> shift) & 0xff, b = (viridis[k + 1] >> shift) & 0xff;
    c |= (unsigned)lround(a + w * (b - a)) << shift;
  }
  return c;
}

/* gnuplot's colours (its default cycle of 8) given to series without a colour of their own,
 * in order; 5, a yellow that does not show on white, is left out. */
static const int qualitative[SF_FIGURE_QUALITATIVE] = {1, 2, 3, 4, 6, 7, 8};

/* Whether series k gets a colour of its own: drawn, no colour asked, and titled or the first
 * such series (an untitled one continues the one before it, e.g. the other streamlines, and
 * shares its colour); *have says whether an own colour was given before. */
static bool own_colour(const sf_figure *fig, size_t k, bool *have) {
  const sf_series *sr = &fig->series[k];
  if (sr->n == 0 || (fig->series_colour && fig->series_colour[k] > 0)) return false;
  bool fresh = sr->title || !*have;
  *have = true;
  return fresh;
}

/* The key's position: always outside the plot area (by default above it, where long entries
 * take the width of the figure and not that of the plot). */
static void put_key(FILE *f, const sf_figure *fig) {
  bool titled = false;
  for (size_t k = 0; k < fig->nseries; k++)
    titled = titled || (fig->series[k].n > 0 && fig->series[k].title);
  if (!titled) { /* nothing to name: no empty key box */
    fputs("unset key\n", f);
    return;
  }
  const char *pos = fig->key_position;
  if (!pos) pos = "above";
  bool outside = strstr(pos, "outside") || strstr(pos, "below") || strstr(pos, "above") ||
                 strstr(pos, "bmargin") || strstr(pos, "tmargin") || strstr(pos, "lmargin") ||
                 strstr(pos, "rmargin");
  fprintf(f, "set key %s%s box\n", outside ? "" : "outside ", pos);
}

void sf_figure_field_canvas(double aspect, int *width_px, int *height_px) {
  if (!(aspect > 0) || !isfinite(aspect)) aspect = 1.0;
  if (aspect >= 1.0) {
    *height_px = 1000;
    *width_px = (int)fmax(560.0, lround(700.0 / aspect) + 300.0);
  } else {
    *width_px = 1000;
    *height_px = (int)fmax(460.0, lround(700.0 * aspect) + 300.0);
  }
}

static sf_status write_script(const sf_figure *fig, const char *gp_path, const char *name,
                              int width, int height, sf_error *err) {
  sf_atomic_file af;
  sf_status s = sf_atomic_open(&af, gp_path, err);
  if (s != SF_OK) return s;
  FILE *f = af.f;
  double scale = fmin(width / 800.0, height / 600.0);
  int font = (int)lround(fmin(24.0, fmax(7.0, 12.0 * scale)));
  fprintf(f, "# %s.gp: draws %s.png from %s.dat; run `gnuplot %s.gp` in this directory.\n", name,
          name, name, name);
  fprintf(f, "set terminal pngcairo size %d,%d enhanced font 'Sans,%d' linewidth 1.2\nset output ",
          width, height, font);
  char png_name[SF_PATH_MAX + 8];
  snprintf(png_name, sizeof png_name, "%s.png", name);
  put_quoted(f, png_name);
  fputs("\nset encoding utf8\nset grid back lw 0.5 lc rgb '#c8c8c8'\n", f);
  put_key(f, fig);
  fputs("set border lw 1.0\nset tics out nomirror\nset mxtics\nset mytics\n", f);
  if (fig->title) {
    fputs("set title ", f);
    put_quoted(f, fig->title);
    fputc('\n', f);
  }
  if (fig->xlabel) {
    fputs("set xlabel ", f);
    put_quoted(f, fig->xlabel);
    fputc('\n', f);
  }
  if (fig->ylabel) {
    fputs("set ylabel ", f);
    put_quoted(f, fig->ylabel);
    fputc('\n', f);
  }
  if (fig->logx) fputs("set logscale x 10\nset format x '10^{%L}'\n", f);
  if (fig->logy) fputs("set logscale y 10\nset format y '10^{%L}'\n", f);
  if (fig->equal_axes) fputs("set size ratio -1\n", f);
  const sf_heatmap *h = fig->heatmap;
  const sf_disks *dk = fig->disks;
  for (size_t k = 0; k < fig->nrects; k++) {
    const sf_rect *rc = &fig->rects[k];
    fprintf(f, "set object %zu rect from ", k + 1);
    put_value(f, rc->x0);
    fputc(',', f);
    put_value(f, rc->y0);
    fputs(" to ", f);
    put_value(f, rc->x1);
    fputc(',', f);
    put_value(f, rc->y1);
    fputs(" back fc rgb '#9a9a9a' fs solid noborder\n", f);
  }
  if (dk) {
    double vmax = dk->vmax;
    for (size_t i = 0; !(dk->vmax > 0) && i < dk->n; i++) /* the largest value, when not given */
      if (isfinite(dk->value[i])) vmax = fmax(vmax, dk->value[i]);
    put_palette(f);
    fputs("set colorbox\nset format cb '%g'\nset cbrange [0:", f);
    put_value(f, vmax > 0 ? vmax : 1.0);
    fputs("]\nset style fill solid noborder\n", f);
    if (dk->label) {
      fputs("set cblabel ", f);
      put_quoted(f, dk->label);
      fputc('\n', f);
    }
  }
  if (h) {
    put_palette(f);
    fputs("set colorbox\n", f);
    if (h->label) {
      fputs("set cblabel ", f);
      put_quoted(f, h->label);
      fputc('\n', f);
    }
    /* gnuplot's default colour-bar labels carry trailing zeros ("2.00000"). */
    if (h->log_scale)
      fputs("set logscale cb 10\nset format cb '10^{%L}'\n", f);
    else
      fputs("set format cb '%g'\n", f);
    fputs("set autoscale fix\n", f);
    if (!(fig->xmin < fig->xmax)) write_range(f, "x", h->x0, h->x0 + h->nx * h->dx);
    if (!(fig->ymin < fig->ymax)) write_range(f, "y", h->y0, h->y0 + h->ny * h->dy);
  }
  write_range(f, "x", fig->xmin, fig->xmax);
  write_range(f, "y", fig->ymin, fig->ymax);
  /* A narrow field (a silo of equal axes, several times taller than wide) gets at most 4 x
   * tic intervals: gnuplot's default spacing ran its labels into each other. */
  double xlo = fig->xmin < fig->xmax ? fig->xmin : h ? h->x0 : NAN;
  double xhi = fig->xmin < fig->xmax ? fig->xmax : h ? h->x0 + h->nx * h->dx : NAN;
  if (fig->equal_axes && !fig->logx && isfinite(xlo) && isfinite(xhi) && xlo < xhi) {
    fputs("set xtics ", f);
    put_value(f, tic_step(xhi - xlo, 4));
    fputc('\n', f);
  }
  char dat_name[SF_PATH_MAX + 8];
  snprintf(dat_name, sizeof dat_name, "%s.dat", name);
  fputs("plot ", f);
  int index = 0;
  bool first = true;
  if (h) {
    put_quoted(f, dat_name);
    fprintf(f, " index %d using 1:2:3 with image notitle", index++);
    first = false;
  }
  if (dk && dk->n > 0) {
    if (!first) fputs(", \\\n     ", f);
    put_quoted(f, dat_name);
    fprintf(f, " index %d using 1:2:3:4 with circles lc palette notitle", index++);
    first = false;
  } else if (dk) {
    index++;
  }
  /* Colours of their own: the qualitative colours not asked for by another series, then (more
   * series than those) evenly spaced viridis colours, up to its green-yellow (t <= 0.85). */
  bool taken[9] = {false}, have = false;
  size_t nauto = 0;
  for (size_t k = 0; k < fig->nseries; k++) {
    if (fig->series_colour && fig->series_colour[k] > 0 && fig->series[k].n > 0)
      taken[(fig->series_colour[k] - 1) % 8 + 1] = true;
    if (own_colour(fig, k, &have)) nauto++;
  }
  have = false;
  int free_colours[SF_FIGURE_QUALITATIVE];
  size_t nfree = 0;
  for (int q = 0; q < SF_FIGURE_QUALITATIVE; q++)
    if (!taken[qualitative[q]]) free_colours[nfree++] = qualitative[q];
  size_t nth = 0;
  char colour[32] = "";
  /* Visible on every viridis colour and on the white key box (white lines would vanish there). */
  static const char *const over_heatmap[] = {"#e41a1c", "black", "#ff7f00", "#f781bf", "#999999"};
  for (size_t k = 0; k < fig->nseries; k++) {
    const sf_series *sr = &fig->series[k];
    if (sr->n == 0) continue;
    if (!first) fputs(", \\\n     ", f);
    first = false;
    put_quoted(f, dat_name);
    fprintf(f, " index %d ", index++);
    const int pt = fig->series_point && fig->series_point[k] > 0 ? fig->series_point[k]
                                                                 : 7; /* filled circle */
    switch (sr->style) {
      case SF_SERIES_POINTS:
        fprintf(f, "using 1:2 with points pt %d ps 0.8", pt);
        break;
      case SF_SERIES_LINES:
        fputs("using 1:2 with lines lw 2", f);
        break;
      case SF_SERIES_LINESPOINTS:
        fprintf(f, "using 1:2 with linespoints lw 2 pt %d ps 0.8", pt);
        break;
      case SF_SERIES_ERRORBARS:
        fprintf(f, "using 1:2:3 with yerrorbars pt %d ps 0.8", pt);
        break;
    }
    const int asked = fig->series_colour ? fig->series_colour[k] : 0;
    if (asked > 0) {
      fprintf(f, " lc %d", asked);
    } else {
      if (own_colour(fig, k, &have)) {
        if (h || dk)
          snprintf(colour, sizeof colour, "rgb '%s'", over_heatmap[nth % 5]);
        else if (nauto <= nfree)
          snprintf(colour, sizeof colour, "%d", free_colours[nth]);
        else
          snprintf(colour, sizeof colour, "rgb '#%06x'",
                   viridis_at(nauto > 1 ? 0.85 * (double)nth / (double)(nauto - 1) : 0.0));
        nth++;
      }
      fprintf(f, " lc %s", colour);
    }
    if (sr->title) {
      fputs(" title ", f);
      put_quoted(f, sr->title);
    } else {
      fputs(" notitle", f);
    }
  }
  fputc('\n', f);
  return sf_atomic_commit(&af, err);
}

bool sf_figure_has_data(const sf_figure *fig) {
  if (fig->heatmap) return true;
  if (fig->disks)
    for (size_t i = 0; i < fig->disks->n; i++)
      if (isfinite(fig->disks->x[i]) && isfinite(fig->disks->y[i])) return true;
  for (size_t k = 0; k < fig->nseries; k++) {
    const sf_series *sr = &fig->series[k];
    if (!sr->x || !sr->y) continue;
    for (size_t i = 0; i < sr->n; i++)
      if (isfinite(sr->x[i]) && isfinite(sr->y[i])) return true;
  }
  return false;
}

static sf_status check_figure(const sf_figure *fig, const char *png_path, sf_error *err) {
  for (size_t k = 0; k < fig->nseries; k++) {
    const sf_series *sr = &fig->series[k];
    if (sr->n > 0 && (!sr->x || !sr->y))
      return sf_error_set(err, SF_ERR_INPUT, "figure '%s': series %zu has no data", png_path, k);
  }
  if (!sf_figure_has_data(fig))
    return sf_error_set(err, SF_ERR_INPUT,
                        "figure '%s' has nothing to plot (no point with finite coordinates)",
                        png_path);
  const sf_heatmap *h = fig->heatmap;
  if (h && (h->nx < 1 || h->ny < 1 || !h->values || !(h->dx > 0) || !(h->dy > 0)))
    return sf_error_set(err, SF_ERR_INPUT, "figure '%s': invalid heatmap grid", png_path);
  const sf_disks *d = fig->disks;
  if (d && d->n > 0 && (!d->x || !d->y || !d->r || !d->value))
    return sf_error_set(err, SF_ERR_INPUT, "figure '%s': disks without data", png_path);
  return SF_OK;
}

sf_status sf_figure_write(sf_plotter *p, const sf_figure *fig, const char *png_path,
                          sf_error *err) {
  size_t len = strlen(png_path);
  if (len < 5 || strcmp(png_path + len - 4, ".png") != 0)
    return sf_error_set(err, SF_ERR_INPUT, "figure path '%s' must end in .png", png_path);
  sf_status s = check_figure(fig, png_path, err);
  if (s != SF_OK) return s;
  char dir[SF_PATH_MAX], stem[SF_PATH_MAX], dat[SF_PATH_MAX], gp[SF_PATH_MAX];
  s = sf_io_dirname(png_path, dir, sizeof dir, err);
  if (s != SF_OK) return s;
  const char *slash = strrchr(png_path, '/');
  const char *base = slash ? slash + 1 : png_path;
  snprintf(stem, sizeof stem, "%.*s", (int)(strlen(base) - 4), base);
  if (snprintf(dat, sizeof dat, "%.*s.dat", (int)(len - 4), png_path) >= (int)sizeof dat ||
      snprintf(gp, sizeof gp, "%.*s.gp", (int)(len - 4), png_path) >= (int)sizeof gp)
    return sf_error_set(err, SF_ERR_IO, "figure path too long: '%s'", png_path);
  /* the three files are the figure's own: new, or written by an earlier siloflow figure of
   * the same name (never a device, a FIFO, a link or a file of other content) */
  char sig_dat[SF_PATH_MAX + 16], sig_gp[SF_PATH_MAX + 16];
  snprintf(sig_dat, sizeof sig_dat, "# %.40s.dat:", stem);
  snprintf(sig_gp, sizeof sig_gp, "# %.40s.gp:", stem);
  if ((s = sf_io_check_own_file(png_path, "\x89PNG", "figure", err)) != SF_OK ||
      (s = sf_io_check_own_file(dat, strlen(stem) <= 40 ? sig_dat : "# ", "figure data", err)) !=
          SF_OK ||
      (s = sf_io_check_own_file(gp, strlen(stem) <= 40 ? sig_gp : "# ", "figure script", err)) !=
          SF_OK)
    return s;
  int width = 800, height = 600;
  if (fig->equal_axes && fig->xmin < fig->xmax && fig->ymin < fig->ymax)
    sf_figure_field_canvas((fig->ymax - fig->ymin) / (fig->xmax - fig->xmin), &width, &height);
  else if (fig->equal_axes && fig->heatmap)
    sf_figure_field_canvas(
        fig->heatmap->ny * fig->heatmap->dy / (fig->heatmap->nx * fig->heatmap->dx), &width,
        &height);
  if (fig->width_px > 0) width = fig->width_px;
  if (fig->height_px > 0) height = fig->height_px;
  s = write_data(fig, dat, stem, err);
  if (s == SF_OK) s = write_script(fig, gp, stem, width, height, err);
  if (s != SF_OK) return s;
  if (!p || !p->can_render) {
    if (p && !p->warned) {
      sf_log_warn(
          p->log,
          "gnuplot with the pngcairo terminal was not found on PATH: figures are written as "
          ".dat and .gp only (install gnuplot and run `gnuplot NAME.gp` to draw them)");
      p->warned = true;
    }
    return SF_OK;
  }
  /* An old picture must not pass for the new one if gnuplot fails. */
  if (unlink(png_path) != 0 && errno != ENOENT)
    return sf_error_set(err, SF_ERR_IO, "cannot replace '%s': %s", png_path, strerror(errno));
  char gp_name[SF_PATH_MAX + 4];
  snprintf(gp_name, sizeof gp_name, "%s.gp", stem);
  char *argv[] = {"gnuplot", gp_name, NULL};
  char output[1024];
  int rc = run_captured(p->gnuplot, argv, dir, output, sizeof output);
  if (output[0]) sf_log_debug(p->log, "gnuplot %s: %s", gp, output);
  struct stat st;
  if (rc != 0 || stat(png_path, &st) != 0 || st.st_size == 0) {
    size_t n = strlen(output);
    while (n > 0 && (output[n - 1] == '\n' || output[n - 1] == ' ')) output[--n] = '\0';
    unlink(png_path); /* gnuplot opens the output before it fails: no empty or partial picture */
    return sf_error_set(err, SF_ERR_IO, "gnuplot could not draw '%s' (exit status %d)%s%s",
                        png_path, rc, output[0] ? ": " : "", output);
  }
  return SF_OK;
}
