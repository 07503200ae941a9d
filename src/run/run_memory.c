/* run_memory.c — the memory a run will need, estimated from the case before anything is
 * allocated, and the refusal of a case that needs more than it may use.
 *
 * Continuum: the solver's arena holds about 1 kB per cell of the padded grid (fields, face
 * arrays, the two multigrid hierarchies, the VOF); measured at 923 B (2D) and 1000 B
 * (pseudo-3D, with the wall-friction drift) per cell from 16 x 16 to 1024 x 4096 cells, so
 * 1024 B per padded cell bounds it. The driver adds the per-interval field integrals
 * (accumulator, sized as run_continuum.c sizes it) and, while a checkpoint is written, the
 * solver state and the in-memory file image (128 B per padded cell plus the integrals again).
 * Discrete: the disk world reserves 16 reals per disk and 20 per contact slot (6 per disk,
 * dem.c), about 1.1 kB per disk; 2 kB per disk covers it with the silo's and the driver's
 * arrays, plus, for both models, 32 MiB of fixed costs (libraries, the HDF5 image's headers, the
 * series). */
#define _POSIX_C_SOURCE 200809L
#include <math.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

#include "run/continuum_run.h"
#include "run/run_env.h"

enum { BYTES_PER_CELL = 1024, CHECKPOINT_BYTES_PER_CELL = 128, BYTES_PER_DISK = 2048 };
static const double FIXED_BYTES = 32.0 * 1048576.0;

static double continuum_estimate(const sf_case *c, char *what, size_t n, sf_error *err,
                                 sf_status *st) {
  sf_continuum_params p;
  *st = sf_continuum_params_from_case(c, &p, err);
  if (*st != SF_OK) return 0.0;
  /* as sf_continuum_create sizes its grid, in doubles (the count may exceed an int) */
  double h = p.L / p.nx, ny = round(p.H / h);
  double padded = (p.nx + 2.0 * SF_CONTINUUM_GHOSTS) * (ny + 2.0 * SF_CONTINUUM_GHOSTS);
  double integrals = sf_cr_field_integral_bytes((double)p.nx * ny);
  snprintf(what, n, "a %d x %.0f grid", p.nx, ny);
  return BYTES_PER_CELL * padded + CHECKPOINT_BYTES_PER_CELL * padded + 2.0 * integrals +
         FIXED_BYTES;
}

double sf_run_memory_estimate(const sf_case *c, char *what, size_t n, sf_error *err,
                              sf_status *status) {
  *status = SF_OK;
  if (c->model.kind == SF_MODEL_CONTINUUM) return continuum_estimate(c, what, n, err, status);
  snprintf(what, n, "%d disks", c->numerics.particles);
  return (double)BYTES_PER_DISK * c->numerics.particles + FIXED_BYTES;
}

/* "12.3 GiB", "640 MiB", ... */
static void bytes_text(double b, char *buf, size_t n) {
  static const char *const units[] = {"B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"};
  int u = 0;
  while (b >= 1024.0 && u < 6) b /= 1024.0, u++;
  snprintf(buf, n, "%.3g %s", b, units[u]);
}

sf_status sf_run_check_memory(const sf_case *c, sf_error *err) {
  char what[96];
  sf_status st;
  double need = sf_run_memory_estimate(c, what, sizeof what, err, &st);
  if (st != SF_OK) return st;
  double limit = c->numerics.max_memory;
  const char *whose = "numerics.max_memory";
  if (!(limit > 0)) {
    long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGESIZE);
    if (pages <= 0 || page <= 0) return SF_OK; /* unknown: nothing to compare with */
    limit = (double)pages * (double)page;
    whose = "the machine's memory";
  }
  if (need <= limit) return SF_OK;
  char need_text[32], limit_text[32];
  bytes_text(need, need_text, sizeof need_text);
  bytes_text(limit, limit_text, sizeof limit_text);
  const char *fix = c->model.kind == SF_MODEL_CONTINUUM
                        ? "fewer numerics.cells, or a smaller geometry.H / geometry.L"
                        : "fewer numerics.particles";
  return sf_error_set(
      err, SF_ERR_INPUT,
      "the case needs an estimated %s of memory (%s), more than %s (%s); "
      "accepted: an estimate of at most %s (%s%s)",
      need_text, what, whose, limit_text, limit_text, fix,
      c->numerics.max_memory > 0 ? "" : "; or numerics.max_memory above it to try anyway");
}
