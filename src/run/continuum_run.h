/* continuum_run.h — the state of one continuum silo run inside the driver (run_continuum.c)
 * and its end-of-run results (continuum_results.c). Internal to the command line.
 *
 * Units. The solver is dimensionless (continuum.h: lengths in L, times in sqrt(L/g),
 * velocities in sqrt(g L), pressures in rho g L, viscosities in rho sqrt(g) L^1.5); every
 * file the driver writes is SI: lengths * L, times * sqrt(L/g), a grain area a (length^2)
 * becomes the mass rho a L^2 per metre of thickness (pure 2D) or rho a L^2 W through the
 * whole thickness W (pseudo-3D), rho = rho_p phi_b the bulk density. */
#ifndef SF_CLI_CONTINUUM_RUN_H
#define SF_CLI_CONTINUUM_RUN_H

#include <stdbool.h>
#include <stddef.h>

#include "run/run_env.h"
#include "siloflow/arena.h"
#include "siloflow/continuum.h"
#include "siloflow/csv.h"
#include "siloflow/diagnostics.h"
#include "siloflow/vof.h"
#include "siloflow/vtk.h"

/* A growable series of rows of `width` doubles (flow.csv rows, surface profiles). */
typedef struct sf_cr_series {
  size_t width, n, capacity;
  double *values; /* n * width */
} sf_cr_series;

/* Conversions from solver units to SI. */
typedef struct sf_cr_scales {
  double length;    /* m per length unit (L) */
  double time;      /* s per time unit (sqrt(L/g)) */
  double velocity;  /* m/s per velocity unit (sqrt(g L)) */
  double pressure;  /* Pa per pressure unit (rho g L, rho = rho_p phi_b) */
  double viscosity; /* Pa s per viscosity unit (rho sqrt(g) L^1.5) */
  double mass;      /* kg (per m in pure 2D) per grain area unit (rho L^2 [W]) */
} sf_cr_scales;

/* Per orifice face: the four values accumulated for outlet profiles. */
enum { SF_CR_OUT_PHI, SF_CR_OUT_U, SF_CR_OUT_V, SF_CR_OUT_SPEED, SF_CR_OUT_COUNT };
/* Per cell: the three values accumulated for the mean fields. */
enum { SF_CR_MEAN_U, SF_CR_MEAN_V, SF_CR_MEAN_F, SF_CR_MEAN_COUNT };

typedef struct sf_cr {
  const sf_case *c;
  const sf_run_env *env;
  sf_continuum_params p;
  sf_cr_scales sc;
  sf_arena *arena;
  sf_continuum *solver;
  sf_vof *probe; /* VOF context used only for surface heights */
  int nx, ny;
  double h;     /* cell side, length unit */
  double t_end; /* stop time, time unit */
  /* orifice faces j_lo .. j_lo + nof - 1 on x = L (nof = 0: closed) */
  int j_lo, nof;
  /* diagnostics */
  sf_balance balance;
  sf_cr_series flow;     /* t, inside, outflow, Q_i (SI) */
  sf_cr_series surface;  /* t, then nx heights (SI) */
  sf_window_acc *outlet; /* SF_CR_OUT_COUNT * nof values */
  sf_window_acc *fields; /* SF_CR_MEAN_COUNT * nx * ny values */
  double mg_viscous_cycles, mg_pressure_cycles, mg_solves_steps; /* sums over steps */
  /* output schedule */
  long field_index, surface_index; /* next snapshot numbers; snapshot k at k * interval */
  double wall_before;              /* wall seconds of earlier segments (resume) */
  double dt_last;                  /* the last step, time unit (0 before the first) */
  /* writers */
  sf_csv *flow_csv, *surface_csv;
  sf_pvd *pvd;
  /* scratch, from the arena */
  double *step_values; /* max(SF_CR_OUT_COUNT * nof, SF_CR_MEAN_COUNT * nx * ny) */
  double *snap[8];     /* interior SI fields for a snapshot: u v p f eta I speed */
  double *heights;     /* nx */
} sf_cr;

/* Appends one row (s->width values); SF_ERR_NOMEM when it cannot grow. */
/* Number of intervals of the per-interval field integrals for ncells cells, and their
 * bytes (setup and the memory estimate of run_memory.c size them alike). */
int sf_cr_field_intervals(double ncells);
double sf_cr_field_integral_bytes(double ncells);

sf_status sf_cr_series_push(sf_cr_series *s, const double *row, sf_error *err);
void sf_cr_series_free(sf_cr_series *s);

/* End of run: steady window, outlet.csv, mean fields, stagnant zone, figures and, last,
 * summary.json. wall_seconds is the total over all segments of the run. */
sf_status sf_cr_write_results(sf_cr *r, double wall_seconds, sf_error *err);

#endif
