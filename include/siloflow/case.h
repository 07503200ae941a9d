/* case.h — the typed parameters of a siloflow run, read from an INI case file.
 *
 * A case file has the sections [case], [model], [geometry], [orifice], [material],
 * [numerics] and [output]. Every key has one entry in the key table (case_keys.c):
 * its type, default, unit, accepted range and a one-line doc. That table drives the
 * parser, the `--set SECTION.KEY=VALUE` overrides, validation, `siloflow cases --keys`,
 * the man page and the effective case.ini written into every run directory.
 *
 * All values are SI (m, s, kg/m^3, m/s^2). Lengths and times accept unit suffixes
 * (`10mm`, `190um`, `0.5ms`); a plain number is metres or seconds. Keys that only
 * one model uses say so in their doc and are ignored by the other model. */
#ifndef SILOFLOW_CASE_H
#define SILOFLOW_CASE_H

#include <stdbool.h>
#include <stdint.h>

#include "siloflow/status.h"

typedef enum { SF_MODEL_CONTINUUM, SF_MODEL_DISCRETE } sf_model_kind;
typedef enum { SF_DIM_2D, SF_DIM_PSEUDO3D, SF_DIM_3D } sf_dimension;
/* The silo's cross-section (geometry.h): rectangular (width L, thickness W) or a cylinder
 * (diameter L, window of arc length W). */
typedef enum { SF_SILO_RECT, SF_SILO_CYL } sf_silo_shape;
/* The continuum's discretisation (docs/continuum.md: collocated, the production solver;
 * docs/continuum-staggered.md: the staggered MAC grid on PETSc, on one or N MPI ranks). */
typedef enum { SF_ENGINE_COLLOCATED, SF_ENGINE_STAGGERED } sf_continuum_engine;

typedef struct sf_case_info {
  char name[64];         /* short name, used in the default run directory */
  char description[256]; /* one line */
} sf_case_info;

typedef struct sf_model_params {
  sf_model_kind kind;     /* continuum | discrete */
  sf_dimension dimension; /* 2 | pseudo-3d | 3 */
} sf_model_params;

typedef struct sf_geometry_params {
  sf_silo_shape shape; /* rect | cyl (cyl: discrete 3D only) */
  double L;            /* silo width (x, normal to the orifice wall), m */
  double H;            /* height of the computational domain, m (continuum) */
  double W;            /* silo thickness (pseudo-3D), m; 0 in pure 2D */
  double fill_height;  /* initial height of the granular column h_p, m (continuum) */
  double g;            /* gravity, m/s^2 */
} sf_geometry_params;

typedef struct sf_orifice_params {
  double D;  /* orifice height, m */
  double y0; /* height of the orifice's lower edge above the floor, m */
} sf_orifice_params;

typedef struct sf_material_params {
  double d;     /* mean grain diameter, m */
  double rho_p; /* grain density, kg/m^3 (the continuum's bulk density is rho_p phi_b) */
  double phi_b; /* bulk packing fraction (discrete: measured by the solver) */
  /* mu(I) rheology (continuum) */
  double mu_s, dmu, I0;
  double eta_max;             /* viscosity cap, units of rho sqrt(g) L^1.5 (dimensionless) */
  double eta_min;             /* viscosity floor, units of rho sqrt(g) d^1.5 (dimensionless) */
  double mu_w;                /* side-wall Coulomb friction (pseudo-3D) */
  double light_density_ratio; /* density of the light fluid / rho (continuum) */
  double light_viscosity;     /* viscosity of the light fluid, units of rho sqrt(g) L^1.5 */
  /* contact dynamics (discrete) */
  double dispersion;        /* diameters uniform in [d(1-dispersion/2), d(1+dispersion/2)] */
  double friction_particle; /* disk-disk Coulomb friction */
  double friction_wall;     /* disk-wall Coulomb friction */
  double restitution;       /* normal restitution (0 in the reference model) */
} sf_material_params;

typedef struct sf_numerics_params {
  /* continuum */
  int cells;                  /* grid cells across L */
  double t_end;               /* simulated end time, s (both models) */
  double cfl;                 /* advective CFL number */
  double dt_max;              /* time-step cap, s */
  double mg_tolerance;        /* relative residual tolerance of the multigrid solves */
  int mg_max_cycles;          /* cycle cap per solve */
  sf_continuum_engine engine; /* collocated | staggered */
  /* discrete */
  double dt;             /* contact-dynamics time step, s */
  double dt_star;        /* > 0: the time step in grain units dt / sqrt(d/g), replacing dt */
  int particles;         /* number of disks */
  int steps;             /* number of time steps after the outlet opens (0: from t_end) */
  double nlgs_tolerance; /* relative tolerance of the Gauss-Seidel on impulses */
  int nlgs_max_iterations;
  double nlgs_residual;       /* true-residual stopping rule of the contact solver (0: off) */
  int nlgs_residual_interval; /* sweeps between its checks */
  bool nlgs_skip_zero;        /* skip contacts whose impulse stays 0 (with nlgs_residual > 0) */
  double theta;               /* Moreau-Jean theta */
  /* both */
  int threads;       /* OpenMP threads; 0 = OMP_NUM_THREADS or all cores */
  int ranks;         /* MPI ranks a batch script starts the run on (sweep --emit slurm) */
  uint64_t seed;     /* random seed */
  double max_memory; /* bytes a run may use (estimated before allocating); 0: the
                      * machine's physical memory */
} sf_numerics_params;

typedef struct sf_output_params {
  double field_interval;      /* s between field snapshots (0: none) */
  double surface_interval;    /* s between free-surface profiles */
  double particle_interval;   /* s between particle dumps of the 3D discrete run (0: none) */
  double checkpoint_interval; /* wall-clock seconds between checkpoints (0: only at the end) */
  int outlet_bins;            /* bins across the orifice for outlet profiles */
  bool figures;               /* render PNG figures with gnuplot */
  bool keep_checkpoint;       /* keep checkpoint.h5 once the run has finished */
} sf_output_params;

/* Upper bound on the number of keys in the table (case_keys.c checks it). */
#define SF_CASE_MAX_KEYS 96

/* Where the values came from, so that sf_case_validate can name the file and the line of
 * the keys it complains about. Not a parameter: compare cases with sf_case_equal. */
typedef struct sf_case_source {
  char origin[512];           /* file path or "builtin:NAME" last loaded ("" = defaults only) */
  int line[SF_CASE_MAX_KEYS]; /* per key of sf_case_keys(): line in origin, 0 default, -1 --set */
} sf_case_source;

typedef struct sf_case {
  sf_case_info info;
  sf_model_params model;
  sf_geometry_params geometry;
  sf_orifice_params orifice;
  sf_material_params material;
  sf_numerics_params numerics;
  sf_output_params output;
  sf_case_source source;
} sf_case;

/* ---- The key table --------------------------------------------------------------- */

typedef enum {
  SF_KEY_REAL,
  SF_KEY_INT,
  SF_KEY_UINT64,
  SF_KEY_BOOL,
  SF_KEY_ENUM,
  SF_KEY_STRING
} sf_key_type;
typedef enum {
  SF_UNIT_NONE,     /* dimensionless */
  SF_UNIT_LENGTH,   /* m; accepts km, m, cm, mm, um, nm */
  SF_UNIT_TIME,     /* s; accepts s, ms, us */
  SF_UNIT_DENSITY,  /* kg/m^3 */
  SF_UNIT_ACCEL,    /* m/s^2 */
  SF_UNIT_WALLTIME, /* wall-clock s */
  SF_UNIT_MEMORY    /* bytes; accepts B, kB, MB, GB, TB, KiB, MiB, GiB, TiB */
} sf_unit;

typedef struct sf_key {
  const char *section;
  const char *name;
  sf_key_type type;
  sf_unit unit;
  const char *default_value; /* as text, exactly as a case file would write it */
  double min, max;           /* accepted closed range (REAL, INT, UINT64) */
  const char *choices;       /* ENUM: "a|b|c"; STRING: maximum length as text */
  const char *doc;           /* one line */
  unsigned offset;           /* byte offset of the value inside sf_case */
} sf_key;

/* The table, terminated by an entry whose name is NULL. */
const sf_key *sf_case_keys(void);
/* The unit symbol of u ("m", "s", "", ...). */
const char *sf_unit_symbol(sf_unit u);
/* The entry of SECTION.NAME, or NULL when there is no such key. */
const sf_key *sf_case_find_key(const char *section, const char *name);
/* The value of key k in c as a case file writes it (reals round-trip exactly), into buf[n]. */
void sf_case_value_text(const sf_case *c, const sf_key *k, char *buf, unsigned n);

/* ---- Reading, overriding, validating, writing ------------------------------------ */

/* Fills c with every key's default. */
void sf_case_defaults(sf_case *c);
/* Reads an INI file over c (defaults first, then the file). Errors name file, line, key.
 * c is reset to the defaults, then the file's keys are applied; on error c is unchanged.
 * Reading does not validate: apply the --set overrides, then call sf_case_validate. */
sf_status sf_case_load_file(sf_case *c, const char *path, sf_error *err);
/* Reads INI text over c; `origin` names it in messages (a file name or "builtin:NAME"). */
sf_status sf_case_load_string(sf_case *c, const char *text, const char *origin, sf_error *err);
/* Applies one override "SECTION.KEY=VALUE". */
sf_status sf_case_set(sf_case *c, const char *assignment, sf_error *err);
/* Checks cross-key consistency (orifice fits in the wall, fill below the top, ...).
 * origin names the case in messages; NULL means c->source.origin. */
sf_status sf_case_validate(const sf_case *c, const char *origin, sf_error *err);
/* The discrete model's time step, s: numerics.dt_star sqrt(material.d / geometry.g) when
 * numerics.dt_star > 0, else numerics.dt. */
double sf_case_discrete_dt(const sf_case *c);
/* True when every key has the same value in a and b (sources are not compared). */
bool sf_case_equal(const sf_case *a, const sf_case *b);
/* Writes every key with its effective value (a complete, re-readable case file). */
sf_status sf_case_write(const sf_case *c, const char *path, sf_error *err);
/* The same into a malloc'ed string (caller frees). */
char *sf_case_to_string(const sf_case *c);
/* Parses a length or time with an optional unit suffix ("10mm", "0.5ms"). */
sf_status sf_parse_quantity(const char *text, sf_unit unit, double *value, sf_error *err);

/* ---- Built-in cases (the files cases/NAME.ini, compiled into the executable) ---- */

typedef struct sf_builtin_text {
  const char *name; /* file stem: "continuum-2d" */
  const char *text; /* the INI text */
} sf_builtin_text;

/* The built-in cases, terminated by {NULL, NULL}. */
const sf_builtin_text *sf_builtin_cases(void);
/* Loads CASE: a path to an INI file or the name of a built-in case. */
sf_status sf_case_load(sf_case *c, const char *name_or_path, sf_error *err);

#endif
