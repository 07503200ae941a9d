/* test_streamline.c — RK4 streamlines (circles of a solid-body rotation, fourth-order
 * closure error; straight lines of a uniform flow), seeding, the speed contour of a
 * radial field (a circle), the stagnant floor layer, and the flow-field writer shared by
 * the two solvers (stagnant.csv with the empty cells masked, the streamline figure). */
#define _POSIX_C_SOURCE 200809L
#include <stdio.h>
#include <stdlib.h>
#include <sys/stat.h>

#include "run/flow_field.h"
#include "sf_test.h"
#include "siloflow/csv.h"
#include "siloflow/streamline.h"
#include "siloflow/table.h"

#define PI 3.14159265358979323846

typedef struct {
  int n;
  double *u, *v;
  sf_vfield2 f;
} grid_field;

/* n x n cells on [0, 1]^2: kind 0 rotation about (0.5, 0.5) with omega, kind 1 uniform (a, b). */
static grid_field make_field(int n, int kind, double p, double q) {
  grid_field g;
  g.n = n;
  g.u = malloc((size_t)n * n * sizeof *g.u);
  g.v = malloc((size_t)n * n * sizeof *g.v);
  double h = 1.0 / n;
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) {
      double x = (i + 0.5) * h, y = (j + 0.5) * h;
      g.u[j * n + i] = kind == 0 ? -p * (y - 0.5) : p;
      g.v[j * n + i] = kind == 0 ? p * (x - 0.5) : q;
    }
  g.f = (sf_vfield2){n, n, 0.0, 0.0, h, h, g.u, g.v};
  return g;
}

static void free_field(grid_field *g) {
  free(g->u);
  free(g->v);
}

/* One revolution of radius 0.3 in N steps; returns the closure error |end - start|. */
static double closure_error(const grid_field *g, sf_step_mode mode, int N, double omega,
                            double *max_radius_err) {
  sf_streamline_options o = sf_streamline_default_options(&g->f);
  o.mode = mode;
  o.step = mode == SF_STEP_ARCLENGTH ? 2 * PI * 0.3 / N : 2 * PI / omega / N;
  o.max_steps = N;
  sf_polyline line;
  sf_polyline_init(&line);
  sf_stop_reason stop;
  sf_streamline_trace(&g->f, 0.8, 0.5, &o, &line, &stop, NULL);
  double e = NAN;
  *max_radius_err = 0;
  if (line.n == (size_t)N + 1 && stop == SF_STOP_MAX_STEPS) {
    e = hypot(line.x[N] - 0.8, line.y[N] - 0.5);
    for (size_t k = 0; k < line.n; k++)
      *max_radius_err = fmax(*max_radius_err, fabs(hypot(line.x[k] - 0.5, line.y[k] - 0.5) - 0.3));
  }
  sf_polyline_free(&line);
  return e;
}

static void rotation_gives_circles_fourth_order(sf_test *t) {
  /* The rotation is linear in x and y, so bilinear interpolation is exact and the error
   * is RK4's alone: O(h^4) globally (phase; the radius error is O(h^5) and dominates the
   * closure only at coarse steps, so the order is measured from 128 steps per turn on).
   * Halving the step divides the closure error by 16; accept an observed order in
   * [3.6, 4.4]. */
  grid_field g = make_field(32, 0, 2.0, 0.0);
  for (int mode = 0; mode < 2; mode++) {
    double r1, r2, r3;
    double e1 = closure_error(&g, (sf_step_mode)mode, 128, 2.0, &r1);
    double e2 = closure_error(&g, (sf_step_mode)mode, 256, 2.0, &r2);
    double e3 = closure_error(&g, (sf_step_mode)mode, 512, 2.0, &r3);
    double p1 = log2(e1 / e2), p2 = log2(e2 / e3);
    fprintf(stderr, "  %s: closure %.3e %.3e %.3e, order %.2f %.2f\n", mode ? "time" : "arclength",
            e1, e2, e3, p1, p2);
    SF_CHECK(t, p1 > 3.6 && p1 < 4.4);
    SF_CHECK(t, p2 > 3.6 && p2 < 4.4);
    /* On the circle: with 128 steps per turn the radius drifts by < 1e-7. */
    SF_CHECK(t, r1 < 1e-7);
  }
  free_field(&g);
}

static void uniform_flow_gives_straight_lines(sf_test *t) {
  grid_field g = make_field(20, 1, 1.0, 0.5);
  sf_streamline_options o = sf_streamline_default_options(&g.f);
  sf_polyline line;
  sf_polyline_init(&line);
  sf_stop_reason stop;
  SF_CHECK_INT(t, sf_streamline_trace(&g.f, 0.1, 0.2, &o, &line, &stop, NULL), SF_OK);
  SF_CHECK_INT(t, stop, SF_STOP_BOUNDARY);
  SF_CHECK(t, line.n > 10);
  double worst = 0;
  for (size_t k = 0; k < line.n; k++)
    worst = fmax(worst, fabs((line.y[k] - 0.2) - 0.5 * (line.x[k] - 0.1)));
  SF_CHECK_CLOSE(t, worst, 0.0, 1e-12);
  /* Stops within one step of the right wall x = 1. */
  SF_CHECK(t, line.x[line.n - 1] <= 1.0 && line.x[line.n - 1] > 1.0 - o.step);
  /* Backwards it goes to the left wall. */
  o.backward = true;
  SF_CHECK_INT(t, sf_streamline_trace(&g.f, 0.5, 0.5, &o, &line, &stop, NULL), SF_OK);
  SF_CHECK_INT(t, stop, SF_STOP_BOUNDARY);
  SF_CHECK(t, line.x[line.n - 1] < 0.5 * o.step + o.step && line.x[line.n - 1] >= 0.0);
  /* Seeds along a vertical line: 4 lines starting at y = 0.125, 0.375, ... */
  sf_polyline lines[4];
  for (int k = 0; k < 4; k++) sf_polyline_init(&lines[k]);
  o.backward = false;
  SF_CHECK_INT(t, sf_streamlines_from_line(&g.f, 0.05, 0.0, 0.05, 1.0, 4, &o, lines, NULL), SF_OK);
  for (int k = 0; k < 4; k++) {
    SF_CHECK(t, lines[k].n > 2);
    if (lines[k].n) SF_CHECK_CLOSE(t, lines[k].y[0], 0.125 + 0.25 * k, 1e-15);
    sf_polyline_free(&lines[k]);
  }
  /* Slow stop: a threshold above the speed stops at once. */
  o.min_speed = 2.0;
  SF_CHECK_INT(t, sf_streamline_trace(&g.f, 0.5, 0.5, &o, &line, &stop, NULL), SF_OK);
  SF_CHECK_INT(t, stop, SF_STOP_SLOW);
  SF_CHECK_INT(t, line.n, 1);
  SF_CHECK_INT(t, sf_streamline_trace(&g.f, 1.5, 0.5, &o, &line, &stop, NULL), SF_OK);
  SF_CHECK_INT(t, stop, SF_STOP_START_OUTSIDE);
  sf_polyline_free(&line);
  free_field(&g);
}

/* Speed |x - c| on n x n cells of [0, 1]^2; contour at 0.3: the worst radius error. */
static double contour_radius_error(sf_test *t, int n) {
  double *speed = malloc((size_t)n * n * sizeof *speed), h = 1.0 / n;
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++)
      speed[j * n + i] = hypot((i + 0.5) * h - 0.45, (j + 0.5) * h - 0.55);
  sf_polyline *lines = NULL;
  int nlines = 0;
  SF_CHECK_INT(t, sf_speed_contour(speed, n, n, 0, 0, h, h, 0.3, &lines, &nlines, NULL), SF_OK);
  SF_CHECK_INT(t, nlines, 1);
  double worst = INFINITY;
  if (nlines == 1) {
    SF_CHECK(t, lines[0].closed);
    /* The polygon's length approaches the circumference. */
    double len = 0;
    for (size_t k = 0; k < lines[0].n; k++) {
      size_t k1 = (k + 1) % lines[0].n;
      len += hypot(lines[0].x[k1] - lines[0].x[k], lines[0].y[k1] - lines[0].y[k]);
    }
    SF_CHECK_REL(t, len, 2 * PI * 0.3, 0.01);
    worst = 0;
    for (size_t k = 0; k < lines[0].n; k++)
      worst = fmax(worst, fabs(hypot(lines[0].x[k] - 0.45, lines[0].y[k] - 0.55) - 0.3));
  }
  for (int k = 0; k < nlines; k++) sf_polyline_free(&lines[k]);
  free(lines);
  free(speed);
  return worst;
}

static void radial_speed_contour_is_a_circle(sf_test *t) {
  /* Points lie on cell edges, linearly interpolated in a field whose curvature is 1/r:
   * the radius error is O(dx^2 / R) <= dx / 8 here, well within O(dx); check < dx / 4
   * and that it shrinks with the cell size. */
  double e1 = contour_radius_error(t, 40), e2 = contour_radius_error(t, 80);
  fprintf(stderr, "  contour radius error %.2e (dx 1/40), %.2e (dx 1/80)\n", e1, e2);
  SF_CHECK(t, e1 < 0.25 / 40);
  SF_CHECK(t, e2 < 0.25 / 80);
  SF_CHECK(t, e2 < e1);
}

static void open_contour_and_stagnant_floor(sf_test *t) {
  /* Speed = y - 0.1 (cell centres): contour at 0.2 is the open line y = 0.3, and the
   * stagnant floor layer is 0.3 thick in every column (linear interpolation is exact). */
  enum { NX = 12, NY = 20 };
  double speed[NX * NY], h = 1.0 / NY, height[NX];
  for (int j = 0; j < NY; j++)
    for (int i = 0; i < NX; i++) speed[j * NX + i] = (j + 0.5) * h - 0.1;
  sf_polyline *lines = NULL;
  int nlines = 0;
  SF_CHECK_INT(t, sf_speed_contour(speed, NX, NY, 0, 0, 0.1, h, 0.2, &lines, &nlines, NULL), SF_OK);
  SF_CHECK_INT(t, nlines, 1);
  if (nlines == 1) {
    SF_CHECK(t, !lines[0].closed);
    SF_CHECK_INT(t, lines[0].n, NX);
    for (size_t k = 0; k < lines[0].n; k++) SF_CHECK_CLOSE(t, lines[0].y[k], 0.3, 1e-12);
  }
  for (int k = 0; k < nlines; k++) sf_polyline_free(&lines[k]);
  free(lines);
  sf_stagnant_height(speed, NX, NY, 0.0, h, 0.2, height);
  for (int i = 0; i < NX; i++) SF_CHECK_CLOSE(t, height[i], 0.3, 1e-12);
  /* A column that moves at the floor has no stagnant layer; an immobile one is all stagnant. */
  for (int j = 0; j < NY; j++) {
    speed[j * NX + 0] = 1.0;
    speed[j * NX + 1] = 0.0;
  }
  sf_stagnant_height(speed, NX, NY, 0.0, h, 0.2, height);
  SF_CHECK_CLOSE(t, height[0], 0.0, 0.0);
  SF_CHECK_CLOSE(t, height[1], 1.0, 1e-12);
}

/* Whether the text file at path has a line equal to `line`. */
static bool file_has_line(const char *path, const char *line) {
  FILE *f = fopen(path, "r");
  if (!f) return false;
  char buf[1024];
  bool found = false;
  while (!found && fgets(buf, sizeof buf, f)) {
    buf[strcspn(buf, "\n")] = '\0';
    found = strcmp(buf, line) == 0;
  }
  fclose(f);
  return found;
}

/* A silo-like field on [0, 1] x [0, 2] (10 x 20 cells of 0.1): grains below y = 1.5 except in
 * the last column (empty); downward speed s(y) = clamp((y - 0.5) / 0.5, 0, 1) in the grains,
 * zero velocity in the empty cells. With the threshold 0.2 the stagnant floor is y = 0.6
 * exactly (linear between the centres 0.55 and 0.65); the empty column has no stagnant
 * layer (masked as moving), where the unmasked zero speed would make it all stagnant (2.0). */
static void flow_field_writes_the_stagnant_floor(sf_test *t) {
  enum { NX = 10, NY = 20 };
  static double u[NX * NY], v[NX * NY], speed[NX * NY], frac[NX * NY];
  for (int j = 0; j < NY; j++)
    for (int i = 0; i < NX; i++) {
      double y = (j + 0.5) * 0.1, sy = fmin(1.0, fmax(0.0, (y - 0.5) / 0.5));
      bool grains = y < 1.5 && i < NX - 1;
      frac[j * NX + i] = grains ? 0.8 : 0.0;
      u[j * NX + i] = 0.0;
      v[j * NX + i] = grains ? -sy : 0.0;
      speed[j * NX + i] = grains ? sy : 0.0;
    }
  char dir[] = "/tmp/sf_test_flow_field_XXXXXX";
  if (!mkdtemp(dir)) {
    SF_CHECK(t, false);
    return;
  }
  sf_flow_field ff = {.nx = NX,
                      .ny = NY,
                      .dx = 0.1,
                      .dy = 0.1,
                      .u = u,
                      .v = v,
                      .speed = speed,
                      .fraction = frac,
                      .fraction_min = 0.4,
                      .seed_x = 0.85,
                      .seed_y0 = 1.0,
                      .seed_y1 = 1.4,
                      .nlines = 4,
                      .stagnant_threshold = 0.2};
  sf_plotter *plotter = sf_plotter_create(NULL);
  sf_error err;
  SF_CHECK_INT(t, sf_flow_field_write(&ff, dir, plotter, &err), SF_OK);
  char path[512];
  snprintf(path, sizeof path, "%s/stagnant.csv", dir);
  sf_table *tab = NULL;
  SF_CHECK_INT(t, sf_table_read(path, &tab, &err), SF_OK);
  if (tab) {
    const double *x = sf_table_column(tab, "x"), *h = sf_table_column(tab, "h_stagnant");
    SF_CHECK_INT(t, (int)tab->nrows, NX);
    for (int i = 0; x && h && i < NX && i < (int)tab->nrows; i++) {
      SF_CHECK_CLOSE(t, x[i], (i + 0.5) * 0.1, 1e-15);
      SF_CHECK_CLOSE(t, h[i], i < NX - 1 ? 0.6 : 0.0, 1e-12);
    }
    sf_table_destroy(&tab);
  }
  /* the figure's data and script always, the PNG when gnuplot renders */
  struct stat sb;
  snprintf(path, sizeof path, "%s/figures/speed_streamlines.dat", dir);
  SF_CHECK(t, stat(path, &sb) == 0 && sb.st_size > 0);
  snprintf(path, sizeof path, "%s/figures/speed_streamlines.png", dir);
  if (sf_plotter_can_render(plotter)) SF_CHECK(t, stat(path, &sb) == 0 && sb.st_size > 0);
  /* a field up to 2.5 widths tall (SF_FIGURE_MAX_ASPECT) is drawn whole, with at most 4 x tic
   * intervals */
  snprintf(path, sizeof path, "%s/figures/speed_streamlines.gp", dir);
  SF_CHECK(t, file_has_line(path, "set yrange [0:2]"));
  SF_CHECK(t, file_has_line(path, "set xtics 0.5"));
  /* the same field 0.2 wide (10 widths tall): the bottom 2.5 widths, said in the title */
  ff.dx = 0.02;
  ff.seed_x = 0.17;
  SF_CHECK_INT(t, sf_flow_field_write(&ff, dir, plotter, &err), SF_OK);
  SF_CHECK(t, file_has_line(path, "set yrange [0:0.5]"));
  SF_CHECK(t, file_has_line(path, "set xrange [0:0.2]"));
  SF_CHECK(t, file_has_line(path, "set xtics 0.05"));
  SF_CHECK(t, file_has_line(path,
                            "set title 'mean speed over the steady window (bottom 0.5 m of 2 m)'"));
  /* the shown part of any field is at most 2.5 times as tall as wide, and all of a field up to
   * that aspect */
  const double heights[] = {0.5, 1.0, 2.5, 2.6, 4.0, 15.0};
  for (int k = 0; k < 6; k++) {
    double shown = sf_flow_field_view_height(1.0, heights[k]);
    SF_CHECK(t, shown <= 2.5);
    SF_CHECK(t, shown == (heights[k] <= 2.5 ? heights[k] : 2.5));
  }
  sf_plotter_destroy(&plotter);
  /* bad input is refused */
  ff.stagnant_threshold = 0.0;
  SF_CHECK_INT(t, sf_flow_field_write(&ff, dir, NULL, &err), SF_ERR_INPUT);
  char cmd[600];
  snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
  SF_CHECK_INT(t, system(cmd), 0);
}

int main(int argc, char **argv) {
  static const sf_test_entry tests[] = {SF_TEST_ENTRY(rotation_gives_circles_fourth_order),
                                        SF_TEST_ENTRY(uniform_flow_gives_straight_lines),
                                        SF_TEST_ENTRY(radial_speed_contour_is_a_circle),
                                        SF_TEST_ENTRY(open_contour_and_stagnant_floor),
                                        SF_TEST_ENTRY(flow_field_writes_the_stagnant_floor)};
  return sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
}
