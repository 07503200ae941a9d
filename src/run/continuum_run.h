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
#include <stdint.h>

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
  /* the staggered engine's run (run_stag.c; solver is NULL): what summary.json reports of its
   * flow, set before sf_cr_write_results */
  long steps;
  uint64_t state_hash; /* of the final u, p, f in the natural order of stag.h */
  const char *engine;  /* "staggered" (summary.json engine, with ranks) */
} sf_cr;

/* Appends one row (s->width values); SF_ERR_NOMEM when it cannot grow. */
/* Number of intervals of the per-interval field integrals for ncells cells, and their
 * bytes (setup and the memory estimate of run_memory.c size them alike). */
int sf_cr_field_intervals(double ncells);
double sf_cr_field_integral_bytes(double ncells);

sf_status sf_cr_series_push(sf_cr_series *s, const double *row, sf_error *err);
void sf_cr_series_free(sf_cr_series *s);

/* ---- shared by the drivers of both engines (continuum_checkpoint.c) ---- */
#include "siloflow/checkpoint.h"

/* r->sc and r->t_end from r->c. */
void sf_cr_set_scales(sf_cr *r);
/* SILOFLOW_STOP_AFTER_STEPS=N (N > 0): the driver acts as if SIGINT arrived right after step
 * N (a reproducible interruption for the resume tests); -1 when unset or not a count. */
long sf_cr_stop_after_steps(void);
/* The driver's part of checkpoint.h5: format, nx, ny, the output schedule, wall_seconds,
 * dt_last, t_end, the volume balance, the multigrid counts, the flow and surface series and
 * the window accumulators. */
sf_status sf_cr_checkpoint_put(sf_checkpoint_writer *w, const sf_cr *r, const char *format,
                               double wall_seconds, sf_error *err);
/* Reads it back into r, calling load_solver(cr, solver_ctx, err) for the solver's own part
 * after the schedule; a format or grid that does not fit, or values out of range, are
 * SF_ERR_IO naming path; a t_end of the case before the checkpoint's is SF_ERR_INPUT. A
 * later t_end merges the accumulators' intervals (the run is extended). */
typedef sf_status (*sf_cr_load_fn)(sf_checkpoint_reader *cr, void *ctx, sf_error *err);
sf_status sf_cr_checkpoint_get(sf_checkpoint_reader *cr, sf_cr *r, const char *path,
                               const char *format, sf_cr_load_fn load_solver, void *solver_ctx,
                               sf_error *err);
/* flow.csv, surface.csv (rewritten from the series on resume) and fields.pvd in the run
 * directory. */
sf_status sf_cr_open_writers(sf_cr *r, sf_error *err);
/* Closes the writers (errors ignored: a finished run closed them itself) and frees the series
 * and accumulators. */
void sf_cr_close_outputs(sf_cr *r);

/* The run of numerics.engine = staggered (run_stag.c), from sf_run_continuum: the same
 * contract (run_env.h) on one or N MPI ranks, rank 0 writing the run directory. */
sf_status sf_run_stag(const sf_case *c, const sf_run_env *env, sf_error *err);

/* End of run: steady window, outlet.csv, mean fields, stagnant zone, figures and, last,
 * summary.json. wall_seconds is the total over all segments of the run. */
sf_status sf_cr_write_results(sf_cr *r, double wall_seconds, sf_error *err);

#endif
