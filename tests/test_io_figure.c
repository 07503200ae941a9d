/* test_io_figure.c — figures through gnuplot: PNG files with the requested size (from
 * the PNG signature and IHDR chunk, PNG spec section 11.2.2), heatmaps with series
 * drawn over them, scripts that re-render on their own, the data file holding the
 * exact values, and the path without gnuplot (PATH pointing at an empty directory). */
#define _POSIX_C_SOURCE 200809L
#include <errno.h>
#include <math.h>
#include <stdint.h>
#include <sys/wait.h>

#include "sf_test.h"
#include "siloflow/figure.h"
#include "test_io_util.h"

static char scratch[1024];

/* Reads width and height from a PNG's IHDR; false unless the file is a PNG. */
static bool png_size(const char *path, uint32_t *width, uint32_t *height, long *bytes) {
  static const unsigned char signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  size_t size = 0;
  unsigned char *data = (unsigned char *)tio_read(path, &size);
  if (!data) return false;
  bool ok = size > 33 && memcmp(data, signature, 8) == 0 && memcmp(data + 12, "IHDR", 4) == 0;
  if (ok) {
    *width =
        (uint32_t)data[16] << 24 | (uint32_t)data[17] << 16 | (uint32_t)data[18] << 8 | data[19];
    *height =
        (uint32_t)data[20] << 24 | (uint32_t)data[21] << 16 | (uint32_t)data[22] << 8 | data[23];
    *bytes = (long)size;
  }
  free(data);
  return ok;
}

/* Runs `gnuplot NAME` in dir (no shell); returns its exit status. */
static int run_gnuplot(const char *dir, const char *script) {
  fflush(NULL);
  pid_t pid = fork();
  if (pid == 0) {
    if (chdir(dir) != 0) _exit(126);
    freopen("/dev/null", "w", stdout);
    freopen("/dev/null", "w", stderr);
    execlp("gnuplot", "gnuplot", script, (char *)NULL);
    _exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

enum { N = 40 };
static double xs[N], ys[N], ys2[N], errs[N];

static void make_series(void) {
  for (int i = 0; i < N; i++) {
    xs[i] = 0.01 * pow(10.0, i / 10.0); /* 0.01 .. ~80, log axes */
    ys[i] = 2.0 * pow(xs[i], 1.5);
    ys2[i] = 1.5 * pow(xs[i], 1.5) * (1 + 0.1 * sin(i));
    errs[i] = 0.1 * ys2[i];
  }
}

static void figure_with_two_series_renders_png(sf_test *t) {
  sf_logger log;
  sf_logger_init(&log, true);
  sf_plotter *p = sf_plotter_create(&log);
  SF_CHECK(t, p != NULL);
  SF_CHECK(t, sf_plotter_can_render(p)); /* gnuplot is a dependency of the project */
  make_series();
  const sf_series series[] = {
      {"Q = 2 D^{1.5}", xs, ys, NULL, N, SF_SERIES_LINES},
      {"runs (it's ok)", xs, ys2, errs, N, SF_SERIES_ERRORBARS},
  };
  sf_figure fig = {.title = "flow rate",
                   .xlabel = "D (m)",
                   .ylabel = "Q (kg/s)",
                   .logx = true,
                   .logy = true,
                   .series = series,
                   .nseries = 2,
                   .width_px = 640,
                   .height_px = 480};
  char png[2048], dat[2048], gp[2048];
  sf_error err;
  tio_path(png, sizeof png, scratch, "flow.png");
  tio_path(dat, sizeof dat, scratch, "flow.dat");
  tio_path(gp, sizeof gp, scratch, "flow.gp");
  SF_CHECK_INT(t, sf_figure_write(p, &fig, png, &err), SF_OK);
  uint32_t w = 0, h = 0;
  long bytes = 0;
  SF_CHECK(t, png_size(png, &w, &h, &bytes));
  SF_CHECK_INT(t, w, 640);
  SF_CHECK_INT(t, h, 480);
  SF_CHECK(t, bytes > 5000); /* axes, text and two curves: tens of kB; an empty PNG is ~2 kB */
  SF_CHECK(t, tio_exists(dat) && tio_exists(gp));

  /* The data file holds the second series exactly (index 1: x y yerr rows). */
  char *text = tio_read(dat, NULL);
  int block = 0, row = 0, exact = 0;
  char *save = NULL;
  for (char *line = text ? strtok_r(text, "\n", &save) : NULL; line;
       line = strtok_r(NULL, "\n", &save)) {
    if (strncmp(line, "# index", 7) == 0) {
      block = atoi(line + 8);
      row = 0;
      continue;
    }
    if (block != 1 || line[0] == '#') continue;
    double x, y, e;
    if (sscanf(line, "%lf %lf %lf", &x, &y, &e) == 3 && row < N)
      exact += x == xs[row] && y == ys2[row] && e == errs[row];
    row++;
  }
  SF_CHECK_INT(t, exact, N);
  free(text);

  /* The script alone draws the picture again. */
  SF_CHECK(t, unlink(png) == 0);
  SF_CHECK_INT(t, run_gnuplot(scratch, "flow.gp"), 0);
  SF_CHECK(t, png_size(png, &w, &h, &bytes) && w == 640 && h == 480);

  /* Series can share a colour (a data series and its fit): gnuplot's colour 3 on both; the
   * error bars get gnuplot's point type 5 (a filled square) instead of the filled circle. */
  const int colours[2] = {3, 3}, points[2] = {0, 5};
  fig.series_colour = colours;
  fig.series_point = points;
  SF_CHECK_INT(t, sf_figure_write(p, &fig, png, &err), SF_OK);
  text = tio_read(gp, NULL);
  int shared = 0;
  for (const char *c = text; c && (c = strstr(c, " lc 3")) != NULL; c++) shared++;
  SF_CHECK_INT(t, shared, 2);
  SF_CHECK(t, text && strstr(text, "with yerrorbars pt 5 ") != NULL);
  free(text);
  sf_plotter_destroy(&p);
  SF_CHECK(t, p == NULL);
}

static void heatmap_with_streamlines_renders_png(sf_test *t) {
  sf_plotter *p = sf_plotter_create(NULL);
  enum { NXH = 24, NYH = 36 };
  double speed[NXH * NYH];
  for (int j = 0; j < NYH; j++)
    for (int i = 0; i < NXH; i++)
      speed[j * NXH + i] = exp(-((i - 12.0) * (i - 12.0) + j * j / 4.0) / 60.0);
  speed[5] = NAN; /* outside the material: no colour */
  speed[6] = 0.0; /* not drawn on the log colour scale */
  /* Two streamlines in one series, separated by a NaN point. */
  double sx[21], sy[21];
  for (int k = 0; k < 10; k++) {
    sx[k] = 0.2 + 0.01 * k;
    sy[k] = 0.9 - 0.08 * k;
  }
  sx[10] = sy[10] = NAN;
  for (int k = 11; k < 21; k++) {
    sx[k] = 0.5 - 0.01 * (k - 11);
    sy[k] = 0.9 - 0.08 * (k - 11);
  }
  double hx[2] = {0.0, 0.6}, hy[2] = {0.85, 0.85};
  const sf_series series[] = {{"streamlines", sx, sy, NULL, 21, SF_SERIES_LINES},
                              {"free surface", hx, hy, NULL, 2, SF_SERIES_LINESPOINTS},
                              {"empty", NULL, NULL, NULL, 0, SF_SERIES_POINTS}};
  const sf_heatmap heat = {speed, NXH, NYH, 0.0, 0.0, 0.025, 0.025, "|u| (m/s)", true};
  sf_figure fig = {.title = "speed",
                   .xlabel = "x (m)",
                   .ylabel = "y (m)",
                   .equal_axes = true,
                   .series = series,
                   .nseries = 3,
                   .heatmap = &heat};
  char png[2048];
  sf_error err;
  tio_path(png, sizeof png, scratch, "speed.png");
  SF_CHECK_INT(t, sf_figure_write(p, &fig, png, &err), SF_OK);
  uint32_t w = 0, h = 0;
  long bytes = 0;
  SF_CHECK(t, png_size(png, &w, &h, &bytes));
  /* a field map's canvas from its aspect 0.9 / 0.6 = 1.5: 1000 px tall, 700 / 1.5 + 300 = 767
   * wide (figure.h, sf_figure_field_canvas) */
  SF_CHECK_INT(t, w, 767);
  SF_CHECK_INT(t, h, 1000);
  SF_CHECK(t, bytes > 5000);
  SF_CHECK(t, unlink(png) == 0);
  SF_CHECK_INT(t, run_gnuplot(scratch, "speed.gp"), 0);
  SF_CHECK(t, png_size(png, &w, &h, &bytes) && w == 767);
  /* equal axes, x in [0, 0.6]: at most 4 tic intervals of 1, 2 or 5 times a power of ten */
  char gp[2048];
  tio_path(gp, sizeof gp, scratch, "speed.gp");
  char *script = tio_read(gp, NULL);
  SF_CHECK(t, script && strstr(script, "\nset xtics 0.2\n") != NULL);
  free(script);
  sf_plotter_destroy(&p);
}

/* The colour of each plotted series in a script: the words after " lc " up to " title" or
 * " notitle" (the plot command's clauses, in order). Returns their number. */
static int plot_colours(const char *script, char colours[][40], int max) {
  const char *plot = script ? strstr(script, "\nplot ") : NULL;
  int n = 0;
  for (const char *c = plot; c && n < max && (c = strstr(c, " lc ")) != NULL; n++) {
    c += 4;
    const char *end = strstr(c, "title");
    size_t len = end ? (size_t)(end - c) : strlen(c);
    if (len > 0 && c[len - 1] == ' ') len--;
    if (len > 3 && strncmp(c + len - 3, " no", 3) == 0) len -= 3;
    snprintf(colours[n], 40, "%.*s", (int)len, c);
  }
  return n;
}

static char *render_script(sf_test *t, sf_plotter *p, const sf_figure *fig, const char *name) {
  char png[2048], gp[2048], stem[64];
  sf_error err;
  snprintf(stem, sizeof stem, "%s.png", name);
  tio_path(png, sizeof png, scratch, stem);
  snprintf(stem, sizeof stem, "%s.gp", name);
  tio_path(gp, sizeof gp, scratch, stem);
  SF_CHECK_INT(t, sf_figure_write(p, fig, png, &err), SF_OK);
  return tio_read(gp, NULL);
}

/* The figure conventions of figure.h, read from the scripts: viridis and no rainbow, the key
 * outside the plot, a colour of its own for every series, field canvases from their aspect. */
static void figure_conventions_hold(sf_test *t) {
  sf_plotter *p = sf_plotter_create(NULL);
  enum { NC = 10 };
  double x[2] = {0, 1}, y[NC][2];
  sf_series many[NC];
  char titles[NC][16];
  for (int k = 0; k < NC; k++) {
    y[k][0] = k;
    y[k][1] = k + 0.5;
    snprintf(titles[k], sizeof titles[k], "t = %d s", k);
    many[k] = (sf_series){titles[k], x, y[k], NULL, 2, SF_SERIES_LINES};
  }
  /* up to 7 series: gnuplot's colours 1, 2, 3, 4, 6, 7, 8 (no yellow 5), distinct */
  sf_figure fig = {.title = "curves", .series = many, .nseries = 7};
  char *script = render_script(t, p, &fig, "seven");
  char colours[NC][40];
  SF_CHECK_INT(t, plot_colours(script, colours, NC), 7);
  const char *want7[] = {"1", "2", "3", "4", "6", "7", "8"};
  for (int k = 0; k < 7; k++) SF_CHECK(t, strcmp(colours[k], want7[k]) == 0);
  /* the key above the plot by default, and outside wherever it is asked */
  SF_CHECK(t, script && strstr(script, "\nset key above box\n") != NULL);
  SF_CHECK(t, script && !strstr(script, "opaque"));
  free(script);
  fig.key_position = "top left";
  script = render_script(t, p, &fig, "seven");
  SF_CHECK(t, script && strstr(script, "\nset key outside top left box\n") != NULL);
  free(script);
  fig.key_position = NULL;
  /* 10 series: evenly spaced viridis colours, all distinct, first the dark end */
  fig.nseries = NC;
  script = render_script(t, p, &fig, "ten");
  SF_CHECK_INT(t, plot_colours(script, colours, NC), NC);
  SF_CHECK(t, strcmp(colours[0], "rgb '#440154'") == 0);
  for (int a = 0; a < NC; a++)
    for (int b = 0; b < a; b++) SF_CHECK(t, strcmp(colours[a], colours[b]) != 0);
  free(script);
  /* an asked colour is kept and no other series gets it; an untitled series continues the one
   * before it and shares its colour */
  const int asked[4] = {0, 1, 0, 0};
  sf_series four[4] = {many[0], many[1], many[2], many[3]};
  four[3].title = NULL;
  fig.series = four;
  fig.nseries = 4;
  fig.series_colour = asked;
  script = render_script(t, p, &fig, "asked");
  SF_CHECK_INT(t, plot_colours(script, colours, NC), 4);
  SF_CHECK(t, strcmp(colours[0], "2") == 0 && strcmp(colours[1], "1") == 0);
  SF_CHECK(t, strcmp(colours[2], "3") == 0 && strcmp(colours[3], "3") == 0);
  free(script);
  /* maps (heatmap, disks): the viridis palette, never a rainbow, and a tall map's canvas */
  double cells[6] = {0, 1, 2, 3, 4, 5}, dx[3] = {0.1, 0.5, 0.9}, dy[3] = {0.2, 1.0, 2.4};
  double dr[3] = {0.05, 0.05, 0.05}, dv[3] = {0.0, 1.0, 2.0};
  const sf_heatmap heat = {cells, 2, 3, 0.0, 0.0, 0.5, 0.5, "speed", false};
  const sf_disks disks = {dx, dy, dr, dv, 3, 0.0, "speed (m/s)"};
  const sf_rect wall = {-0.1, 0.0, 0.0, 2.5};
  const sf_figure maps[2] = {{.equal_axes = true, .heatmap = &heat},
                             {.equal_axes = true,
                              .xmin = -0.1,
                              .xmax = 1.0,
                              .ymin = 0.0,
                              .ymax = 2.5,
                              .disks = &disks,
                              .rects = &wall,
                              .nrects = 1}};
  for (int m = 0; m < 2; m++) {
    script = render_script(t, p, &maps[m], m ? "disks" : "heat");
    SF_CHECK(t, script && strstr(script, "set palette defined (0 '#440154',") != NULL);
    SF_CHECK(t, script && strstr(script, "1 '#fde725')") != NULL);
    SF_CHECK(t, script && !strstr(script, "rainbow") && !strstr(script, "palette rgb"));
    free(script);
  }
  script = render_script(t, p, &maps[1], "disks");
  SF_CHECK(t, script && strstr(script, "with circles lc palette") != NULL);
  SF_CHECK(t, script && strstr(script, "\nunset key\n") != NULL);     /* nothing titled: no key */
  SF_CHECK(t, script && strstr(script, "set cbrange [0:2]") != NULL); /* the largest value */
  SF_CHECK(t, script && strstr(script, "set object 1 rect from -0.1,0 to 0,2.5") != NULL);
  free(script);
  if (sf_plotter_can_render(p)) {
    /* aspect 2.5 / 1.1: 1000 px tall, 700 / 2.273 + 300 = 608 px wide */
    uint32_t w = 0, h = 0;
    long bytes = 0;
    char png[2048];
    tio_path(png, sizeof png, scratch, "disks.png");
    SF_CHECK(t, png_size(png, &w, &h, &bytes));
    SF_CHECK_INT(t, w, 608);
    SF_CHECK_INT(t, h, 1000);
  }
  /* canvases: tall maps 1000 px high and at least 560 wide, wide maps 1000 px wide */
  int cw = 0, ch = 0;
  sf_figure_field_canvas(2.5, &cw, &ch);
  SF_CHECK(t, cw == 580 && ch == 1000);
  sf_figure_field_canvas(0.5, &cw, &ch);
  SF_CHECK(t, cw == 1000 && ch == 650);
  sf_figure_field_canvas(10.0, &cw, &ch);
  SF_CHECK(t, cw == 560 && ch == 1000);
  sf_plotter_destroy(&p);
}

static void figure_errors_are_reported(sf_test *t) {
  sf_plotter *p = sf_plotter_create(NULL);
  make_series();
  char png[2048];
  sf_error err;
  const sf_series one[] = {{"a", xs, ys, NULL, N, SF_SERIES_POINTS}};
  sf_figure fig = {.series = one, .nseries = 1};
  tio_path(png, sizeof png, scratch, "bad.svg");
  SF_CHECK_INT(t, sf_figure_write(p, &fig, png, &err), SF_ERR_INPUT);
  tio_path(png, sizeof png, scratch, "nothing.png");
  sf_figure empty = {.title = "empty"};
  SF_CHECK_INT(t, sf_figure_write(p, &empty, png, &err), SF_ERR_INPUT);
  tio_path(png, sizeof png, scratch, "no/such/dir/a.png");
  SF_CHECK_INT(t, sf_figure_write(p, &fig, png, &err), SF_ERR_IO);
  /* gnuplot itself fails (a log axis with only negative values): an I/O error with its
   * message, and no stale picture left behind. */
  double neg[3] = {-1, -2, -3};
  const sf_series bad[] = {{"neg", neg, neg, NULL, 3, SF_SERIES_POINTS}};
  sf_figure fails = {.logx = true, .logy = true, .series = bad, .nseries = 1};
  tio_path(png, sizeof png, scratch, "fails.png");
  SF_CHECK(t, tio_write(png, "\x89PNG old", 8)); /* an earlier picture (PNG signature) */
  SF_CHECK_INT(t, sf_figure_write(p, &fails, png, &err), SF_ERR_IO);
  SF_CHECK(t, strstr(err.message, "gnuplot") != NULL);
  SF_CHECK(t, !tio_exists(png));
  sf_plotter_destroy(&p);
}

static void figures_without_gnuplot_keep_data_and_script(sf_test *t) {
  char empty_dir[2048], logpath[2048], png[2048], dat[2048], gp[2048];
  tio_path(empty_dir, sizeof empty_dir, scratch, "empty-bin");
  SF_CHECK(t, mkdir(empty_dir, 0777) == 0);
  const char *old = getenv("PATH");
  char *saved = old ? strdup(old) : NULL;
  setenv("PATH", empty_dir, 1);
  sf_logger log;
  sf_logger_init(&log, true);
  log.stderr_level = SF_LOG_ERROR; /* the warning goes to the log file only */
  tio_path(logpath, sizeof logpath, scratch, "log.txt");
  SF_CHECK_INT(t, sf_logger_open_file(&log, logpath), 0);
  sf_plotter *p = sf_plotter_create(&log);
  SF_CHECK(t, p && !sf_plotter_can_render(p));
  make_series();
  const sf_series one[] = {{"a", xs, ys, NULL, N, SF_SERIES_LINES}};
  sf_figure fig = {.series = one, .nseries = 1};
  sf_error err;
  for (int k = 0; k < 2; k++) {
    char name[32];
    snprintf(name, sizeof name, "nognuplot%d.png", k);
    tio_path(png, sizeof png, scratch, name);
    SF_CHECK_INT(t, sf_figure_write(p, &fig, png, &err), SF_OK);
    SF_CHECK(t, !tio_exists(png));
    snprintf(name, sizeof name, "nognuplot%d.dat", k);
    tio_path(dat, sizeof dat, scratch, name);
    snprintf(name, sizeof name, "nognuplot%d.gp", k);
    tio_path(gp, sizeof gp, scratch, name);
    SF_CHECK(t, tio_file_size(dat) > 0 && tio_file_size(gp) > 0);
  }
  sf_plotter_destroy(&p);
  sf_logger_close(&log);
  if (saved) {
    setenv("PATH", saved, 1);
    free(saved);
  }
  /* Warned exactly once for the two figures. */
  char *text = tio_read(logpath, NULL);
  int warnings = 0;
  for (char *c = text; c && (c = strstr(c, "[warning]")) != NULL; c++) warnings++;
  SF_CHECK_INT(t, warnings, 1);
  SF_CHECK(t, text && strstr(text, "gnuplot") != NULL);
  free(text);
  /* With gnuplot back, the kept script draws the figure. */
  SF_CHECK_INT(t, run_gnuplot(scratch, "nognuplot1.gp"), 0);
  uint32_t w = 0, h = 0;
  long bytes = 0;
  tio_path(png, sizeof png, scratch, "nognuplot1.png");
  SF_CHECK(t, png_size(png, &w, &h, &bytes) && w == 800 && h == 600);
}

int main(int argc, char **argv) {
  if (!tio_scratch("sf_test_io_figure", scratch, sizeof scratch)) return 1;
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(figure_with_two_series_renders_png),
      SF_TEST_ENTRY(heatmap_with_streamlines_renders_png),
      SF_TEST_ENTRY(figure_conventions_hold),
      SF_TEST_ENTRY(figure_errors_are_reported),
      SF_TEST_ENTRY(figures_without_gnuplot_keep_data_and_script),
  };
  int rc = sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
  if (getenv("SF_KEEP_SCRATCH"))
    printf("scratch kept in %s\n", scratch);
  else
    tio_remove_tree(scratch);
  return rc;
}
