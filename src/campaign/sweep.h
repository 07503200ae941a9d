/* sweep.h — campaigns: a matrix of runs of one base case, their results and their scale-out.
 *
 * A sweep file is an INI file (docs/sweep.md):
 *
 *   [sweep]
 *   name        = table1-continuum-2d        ; used for the default output root
 *   description = one line
 *   base        = continuum-2d               ; a built-in case name or a case file path
 *                                            ; (relative paths: relative to the sweep file)
 *   mode        = product                    ; product (Cartesian) | zip (element-wise)
 *   output      = runs/sweeps/table1         ; output root (default runs/sweeps/<name>)
 *   name_keys   = D, d                       ; optional: the varied keys that name the runs
 *   [vary]
 *   orifice.D   = 0.4375, 0.5, 0.5625        ; a list ...
 *   geometry.W  = 0.1:0.5:5                  ; ... or a linear range start:stop:count
 *   [set]
 *   numerics.cells = 32                      ; fixed overrides applied to every run
 *
 * Expansion gives one run per combination (product: the first [vary] key varies slowest;
 * zip: all lists have the same length and run i takes value i of each). Each run has a
 * stable name made of the varied values ("D=0.5_d=2mm": the key's name after the dot, or
 * the full SECTION.KEY when two varied keys share a name; characters other than
 * [A-Za-z0-9.+-] become '-') and the directory <output>/<name>. Its overrides are the
 * [set] entries followed by the varied values, in the SECTION.KEY=VALUE form of
 * `siloflow run --set`. Values are kept as text, exactly as written (units included).
 *
 * A *combined* sweep runs and analyses several sweeps together, so that one report compares
 * the solvers (docs/sweep.md, "Combined sweeps"):
 *
 *   [sweep]
 *   name  = table1-2d
 *   parts = table1-continuum-2d, table1-discrete-2d   ; sweep names or files
 *
 *   [outputs]                                        ; optional: a part run elsewhere
 *   table1-discrete-2d = /scratch/table1-discrete-2d
 *
 * It has no base, [vary] or [set] of its own. Its runs are the parts' runs, in order, named
 * PART/RUN, each with its part's base case and overrides, in <output>/PART/RUN, or in
 * DIR/RUN for a part given in [outputs] (so each part keeps the layout it has when run alone,
 * logs included, and a part computed alone is collected by the combination). Its axes are the
 * union of the parts' keys; a run has no value (SF_SWEEP_NO_VALUE) on the keys its part does
 * not vary.
 *
 * Errors (SF_ERR_INPUT) name the file, the line and the key. */
#ifndef SILOFLOW_SWEEP_H
#define SILOFLOW_SWEEP_H

#include <cjson/cJSON.h>
#include <stdbool.h>
#include <stddef.h>

#include "siloflow/case.h"
#include "siloflow/figure.h"
#include "siloflow/fit.h"
#include "siloflow/log.h"
#include "siloflow/status.h"

typedef enum { SF_SWEEP_PRODUCT, SF_SWEEP_ZIP } sf_sweep_mode;

/* The most runs a sweep expands to (product, zip or combined): an expanded run holds about
 * 2.5 kB before its overrides, so the bound keeps a sweep's expansion under about 40 MB; a
 * larger matrix is refused with SF_ERR_INPUT naming the key that crosses it. */
#define SF_SWEEP_MAX_RUNS 10000

/* One varied key. */
typedef struct sf_sweep_axis {
  char key[96];   /* "orifice.D" */
  char label[96]; /* its short name in run names: "D" (or the full key) */
  bool in_name;   /* part of the run names (all, unless name_keys says otherwise) */
  int line;       /* line of the key in the sweep file */
  size_t nvalues;
  char **values; /* the values as text: "0.5", "2mm" */
} sf_sweep_axis;

/* value_index of an axis that a run's part does not vary (combined sweeps). */
#define SF_SWEEP_NO_VALUE ((size_t)-1)

/* One run of the expanded sweep. */
typedef struct sf_sweep_run {
  char name[256];      /* "D=0.5_d=2mm" (combined sweep: "PART/D=0.5_d=2mm") */
  char dir[1024];      /* <output>/<name> (combined: its part's run directory) */
  char base[1024];     /* its base case: the sweep's, or in a combined sweep its part's */
  size_t *value_index; /* per axis: the index of this run's value in axis.values, or
                        * SF_SWEEP_NO_VALUE */
  size_t nsets;
  char **sets; /* "SECTION.KEY=VALUE": [set] entries, then the varied values */
} sf_sweep_run;

typedef struct sf_sweep {
  char name[64];
  char description[256];
  char origin[1024]; /* the sweep file's path, or "builtin:NAME" */
  char base[1024];   /* the base case: built-in name or path (resolved); a combined
                      * sweep: its parts' bases joined by " + " (not a case) */
  sf_sweep_mode mode;
  char output[1024]; /* output root */
  size_t naxes;
  sf_sweep_axis *axes;
  size_t nfixed;
  char **fixed; /* [set] entries as "SECTION.KEY=VALUE" */
  size_t nruns;
  sf_sweep_run *runs;
  char *text;    /* the sweep file's text (kept for provenance) */
  size_t nparts; /* a combined sweep: its part sweeps (owned, outputs <output>/PART) */
  struct sf_sweep **parts;
  bool output_fixed; /* a part whose output the combining file's [outputs] gives */
} sf_sweep;

/* The built-in sweeps (sweeps/NAME.ini compiled in), terminated by {NULL, NULL}. */
const sf_builtin_text *sf_builtin_sweeps(void);

/* Parses sweep text and expands it; `origin` names it in messages and `dir` is the
 * directory relative paths in it are taken from (NULL: the current directory). */
sf_status sf_sweep_load_string(sf_sweep **out, const char *text, const char *origin,
                               const char *dir, sf_error *err);
/* Loads a sweep file, or a built-in sweep by name when no such file exists. */
sf_status sf_sweep_load(sf_sweep **out, const char *name_or_path, sf_error *err);
/* Replaces the output root (and every run's directory). */
sf_status sf_sweep_set_output(sf_sweep *s, const char *root, sf_error *err);
/* Frees the sweep and NULLs the pointer. */
void sf_sweep_destroy(sf_sweep **s);

/* The effective case of run i: its base case with every override applied and validated.
 * A value out of range or an inconsistent case gives SF_ERR_INPUT naming the run. */
sf_status sf_sweep_run_case(const sf_sweep *s, size_t i, sf_case *c, sf_error *err);

/* ---- Run states ------------------------------------------------------------------------------ */

typedef enum {
  SF_RUN_PENDING,    /* no run directory yet */
  SF_RUN_INCOMPLETE, /* a directory without a complete summary.json (interrupted, or running) */
  SF_RUN_DONE,       /* complete summary.json with status "ok" (or "clogged": a result) */
  SF_RUN_FAILED      /* complete summary.json with another status, or recorded as failed */
} sf_run_state;

/* The state of a run directory from its summary.json; `reason` (may be NULL) gets the
 * summary's status text or what is missing. A summary.json is complete when it parses
 * as a JSON object with a "status" string (the run writes it last, atomically). */
sf_run_state sf_sweep_run_state(const char *dir, char *reason, size_t reason_size);
/* The name of a state: "pending", "incomplete", "done", "failed". */
const char *sf_run_state_name(sf_run_state s);

/* What is known about every run of a sweep, read from the run directories and the
 * runner's logs (<output>/logs/<run>.log and <run>.exit). */
typedef struct sf_sweep_results {
  size_t nruns;        /* = the sweep's nruns, same order */
  sf_run_state *state; /* per run */
  char (
      *reason)[1024]; /* per run: why it failed ("exit 3: last lines of its log"), or why pending */
  cJSON **summary;    /* per run: its parsed summary.json (owned), NULL when none */
} sf_sweep_results;

/* Reads the state and summary of every run (no run needs to be finished). */
sf_status sf_sweep_collect(const sf_sweep *s, sf_sweep_results **out, sf_error *err);
void sf_sweep_results_destroy(sf_sweep_results **r);
/* A number of run i's summary (NaN when absent, null or not a number). */
double sf_sweep_results_number(const sf_sweep_results *r, size_t i, const char *key);
/* A string of run i's summary, NULL when absent. */
const char *sf_sweep_results_text(const sf_sweep_results *r, size_t i, const char *key);
/* Writes results.csv (format: sweep_results.c and docs/sweep.md), atomically. */
sf_status sf_sweep_write_results_csv(const sf_sweep *s, const sf_sweep_results *r, const char *path,
                                     sf_error *err);
/* The SI value of a varied value ("2mm" for material.d -> 0.002); false when the key is
 * not numeric or the text does not parse. */
bool sf_sweep_value_number(const char *key, const char *text, double *value);

/* Where the runner keeps run i's output (stdout + stderr) and exit record ("exit N" or
 * "signal N"): beside the run directory, <parent of dir>/logs/<last part of dir>.log and
 * .exit, i.e. <output>/logs/<run>.log (combined sweeps: <output>/PART/logs/RUN.log, where the
 * part alone keeps them). Buffers of n bytes. */
void sf_sweep_log_paths(const sf_sweep *s, size_t i, char *log_path, char *exit_path, size_t n);
/* "WHAT: last lines of the run's log" into out (n bytes). */
void sf_sweep_failure_reason(const sf_sweep *s, size_t i, const char *what, char *out, size_t n);

/* ---- Analysis (sweep_analysis.c, sweep_report.c; docs/sweep.md) ------------------------------ */

/* Runs are grouped by model and dimension (from their summary.json: "dimension" 2,
 * "pseudo-3d" or 3). */
typedef enum {
  SF_GROUP_CONTINUUM_2D,
  SF_GROUP_PSEUDO3D,
  SF_GROUP_DISCRETE,    /* the 2D disks */
  SF_GROUP_DISCRETE_3D, /* the 3D spheres of the thin silo (docs/discrete-3d.md) */
  SF_SWEEP_NGROUPS
} sf_sweep_group;
/* "continuum-2d", "continuum-pseudo3d", "discrete-2d", "discrete-3d". */
const char *sf_sweep_group_name(sf_sweep_group g);

/* One finished run on the common axes (SI; NaN where it does not apply). */
typedef struct sf_sweep_point {
  size_t run; /* index in the sweep */
  sf_sweep_group group;
  double D, W, d, g, rho_p, phi_b; /* m, m (NaN in 2D), m, m/s^2, kg/m^3, - (3D: measured) */
  double Q, Q_err;                 /* mass flow rate and its standard error, kg/s (2D: kg/s/m) */
  double A;                        /* D/W (pseudo-3D and 3D) */
  double Q_hb;                     /* Q_per_thickness/(rho_p phi_b sqrt(g) D^1.5) */
  double Q_hb_predicted; /* the same from the predictor (predict.h, rectangular constants) */
  double Q_predicted;    /* the predictor's Q at the run's D, W, d, rho_p, phi_b, g, kg/s
                          * (pseudo-3D and 3D; NaN in 2D or out of the predictor's range) */
  double Q_A;            /* Q/(rho_p phi_b sqrt(g W^5)) (pseudo-3D and 3D) */
  double u_D;            /* Q_per_thickness/(rho_p phi_b D), m/s */
  double u_mean, v_mean, phi_mean, U0, theta_deg; /* summary's outlet values (m/s, degrees) */
  double wall;                                    /* the run's wall time, s */
  bool has_profile;                               /* an outlet.csv was read */
  double nu_phi, nu_phi_err, nu_u, nu_u_err;      /* A3/A4 exponents and standard errors */
  double nu_phi_r2, nu_u_r2;                      /* R^2 of the A3/A4 fits */
  double profile_phi_mean, profile_u_mean;        /* A3/A4 fitted means */
} sf_sweep_point;

/* One fitted law on one group of runs. */
typedef struct sf_sweep_fit {
  sf_sweep_group group;
  char law[8];     /* "3.4", "A5", ... */
  bool has_result; /* result holds the fit (owned) */
  bool failed;     /* could not be fitted (note says why) */
  sf_fit_result result;
  char note[320]; /* which runs, or why not */
} sf_sweep_fit;

typedef struct sf_sweep_figure {
  char path[1200]; /* PNG (its .gp and .dat beside it) */
  char name[64];
  char caption[256];
} sf_sweep_figure;

#define SF_SWEEP_MAX_FITS 24
#define SF_SWEEP_MAX_FIGURES 32

typedef struct sf_sweep_analysis {
  char dir[1100]; /* <output>/analysis */
  size_t npoints;
  sf_sweep_point *points; /* the finished runs */
  size_t count[SF_SWEEP_NGROUPS];
  size_t nfits;
  sf_sweep_fit fits[SF_SWEEP_MAX_FITS];
  size_t nfigures;
  sf_sweep_figure figures[SF_SWEEP_MAX_FIGURES];
  const char **run_dirs, **run_names; /* borrowed from the sweep, per run */
  double *run_y0;                     /* per run: orifice lower edge from the summary, m */
} sf_sweep_analysis;

/* ---- The thin silo's sweep over D (sweep_thin.c) ---- */

/* One orifice size of a sweep with 3D sphere runs: the spheres' Q, the experiments'
 * correlation at the same D, W, d and the run's measured phi_b (predict.h, rectangular
 * silo), and the pseudo-3D continuum run at the same D and W when the sweep has one. */
typedef struct sf_sweep_thin_row {
  size_t point;              /* the 3D run: index in sf_sweep_analysis.points */
  size_t twin;               /* the pseudo-3D run at the same D and W, or SF_SWEEP_NO_VALUE */
  double D, W, d, phi_b;     /* m, m, m, the 3D run's measured phi_b */
  double Q, Q_err;           /* 3D spheres: kg/s and its standard error */
  double Q_correlation;      /* kg/s (NaN when D, W, d or phi_b are out of the predictor's range) */
  double ratio;              /* Q / Q_correlation */
  double Q_twin, Q_twin_err; /* pseudo-3D continuum, kg/s (NaN: no twin) */
} sf_sweep_thin_row;

/* The rows of the 3D runs in order of increasing D (then W), into rows (at most max);
 * returns how many 3D runs the analysis has. The twin is the pseudo-3D run with the same
 * D and W to 1e-9 relative, the one with the same d when several. */
size_t sf_sweep_thin_rows(const sf_sweep_analysis *a, sf_sweep_thin_row *rows, size_t max);
/* analysis/thin-silo.csv (the rows; docs/sweep.md), when the analysis has 3D runs. */
sf_status sf_sweep_write_thin_csv(const sf_sweep_analysis *a, sf_error *err);
/* The figures of the 3D runs: Q_vs_D_thin (Q(D) of the spheres with their errors, the
 * correlation and the pseudo-3D twins) and QA_vs_A_3d (Q_A versus D/W with the eq. 3.4 fit of
 * the 3D runs and the correlation). Called by sf_sweep_analyse. */
void sf_sweep_thin_figures(sf_sweep_analysis *a, sf_plotter *plotter, const char *figdir,
                           sf_logger *log);
/* Draws fig into figdir/NAME.png (its .gp and .dat beside it) and records it in the
 * analysis; a figure that cannot be drawn is logged as a warning and left out. */
void sf_sweep_add_figure(sf_sweep_analysis *a, sf_plotter *plotter, const char *figdir,
                         const sf_figure *fig, const char *name, const char *caption,
                         sf_logger *log);

/* Fits, comparison and figures of the finished runs, written into <output>/analysis/
 * (fit-GROUP.csv inputs, fits.json, comparison.csv, figures/). A law that cannot be
 * fitted (too few runs, no convergence) is recorded with its reason, not an error. */
sf_status sf_sweep_analyse(const sf_sweep *s, const sf_sweep_results *r, sf_logger *log,
                           sf_sweep_analysis **out, sf_error *err);
void sf_sweep_analysis_destroy(sf_sweep_analysis **a);
/* The fit of `law` on group g (NULL when not fitted). */
const sf_sweep_fit *sf_sweep_analysis_fit(const sf_sweep_analysis *a, sf_sweep_group g,
                                          const char *law);
/* A fitted parameter (NaN when absent), its standard error into *std_error (may be NULL). */
double sf_sweep_analysis_param(const sf_sweep_analysis *a, sf_sweep_group g, const char *law,
                               const char *name, double *std_error);
/* analysis/fits.json (one object per law: parameters, standard errors, rms_residual, r2)
 * and analysis/comparison.csv. Called by sf_sweep_analyse. */
sf_status sf_sweep_write_analysis_files(const sf_sweep *s, const sf_sweep_results *r,
                                        const sf_sweep_analysis *a, sf_error *err);

/* Where the numbers came from, for the report. */
typedef struct sf_sweep_provenance {
  double sweep_wall_seconds; /* wall time of the invocation that ran the runs (NaN: unknown) */
  int jobs;                  /* runs at a time (0: unknown) */
  int threads;               /* threads per run (0: unknown) */
} sf_sweep_provenance;

/* <output>/report.md and <output>/report.html (self-contained: figures embedded as
 * base64 PNG): fitted constants with standard errors, profile exponents, the comparison
 * table, the figures, the run table and the provenance (version, sweep and base case
 * files, machine, wall times). */
sf_status sf_sweep_write_report(const sf_sweep *s, const sf_sweep_results *r,
                                const sf_sweep_analysis *a, const sf_sweep_provenance *prov,
                                sf_error *err);

/* ---- Scale-out ---- */

typedef struct sf_emit_options {
  const char *exe;     /* the siloflow executable written into the commands (absolute path) */
  const char *workdir; /* directory the commands run in (absolute); relative paths are from here */
  const char *partition; /* SLURM partition, NULL: none */
  const char *account;   /* SLURM account, NULL: none */
  int max_parallel;      /* SLURM array throttle (%N), 0: none */
  int threads;           /* threads per run (SLURM cpus-per-task, OMP_NUM_THREADS), >= 1 */
} sf_emit_options;

/* The resources one run needs, estimated from its case (docs/sweep.md: cost model). */
typedef struct sf_run_resources {
  double memory_mb; /* resident memory, MB */
  double seconds;   /* wall time on one core of this machine's class, s */
  double size;      /* cells (continuum) or particles (discrete) */
} sf_run_resources;

/* Estimate for one case. */
sf_run_resources sf_sweep_estimate(const sf_case *c);

/* The command line of run i as one shell-quoted line (no trailing newline); malloc'ed. */
char *sf_sweep_command(const sf_sweep *s, size_t i, const sf_emit_options *opt);
/* One command line per run (for GNU parallel or xargs), comments first. */
sf_status sf_sweep_emit_commands(const sf_sweep *s, const sf_emit_options *opt, const char *path,
                                 sf_error *err);
/* A SLURM job-array script: one run per array task, resources from the largest run. */
sf_status sf_sweep_emit_slurm(const sf_sweep *s, const sf_emit_options *opt, const char *path,
                              sf_error *err);

/* Quotes text for a POSIX shell (single quotes); writes at most n bytes; returns the length. */
size_t sf_shell_quote(char *out, size_t n, const char *text);

#endif
