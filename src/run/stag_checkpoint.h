/* stag_checkpoint.h — the state of a run on the staggered grid (stag.h) in an HDF5 checkpoint
 * (checkpoint.h), independent of the number of ranks: a checkpoint written on N ranks resumes
 * on M.
 *
 * Every field is gathered to rank 0 in the natural order of stag.h (sf_stag_field_gather) and
 * written there, as one dataset each:
 *   stag/u             the face velocities (faces normal to x, then y, then z)
 *   stag/p             the pressure (cells)
 *   stag/cells/NAME    each further cell field (VOF fraction, viscosity, ...)
 * with root attributes stag_dim, stag_n0, stag_n1, stag_n2, stag_periodic (bit d for direction
 * d), time and step. Reading checks the grid's shape against them, reads on rank 0 and
 * scatters (sf_stag_field_scatter). Collective over the grid's ranks; the status and message
 * are rank 0's on every rank. */
#ifndef SF_RUN_STAG_CHECKPOINT_H
#define SF_RUN_STAG_CHECKPOINT_H

#include <stddef.h>
#include <stdint.h>

#include "siloflow/checkpoint.h"
#include "siloflow/stag.h"
#include "siloflow/status.h"

typedef struct sf_stag_state {
  sf_stag_field *u;            /* face velocity, length / time */
  sf_stag_field *p;            /* pressure (cells), mass / (length time^2) */
  size_t ncells;               /* further cell fields */
  sf_stag_field *const *cells; /* cells[i], stored as stag/cells/names[i] */
  const char *const *names;
  double time;  /* of the state, time */
  int64_t step; /* steps taken */
  /* More of a run's state in the same file, on rank 0 only (NULL: none): write_more after the
   * fields, before the file is committed; read_more after the fields were read. Their status
   * becomes every rank's. */
  sf_status (*write_more)(sf_checkpoint_writer *w, void *ctx, sf_error *err);
  sf_status (*read_more)(sf_checkpoint_reader *r, void *ctx, sf_error *err);
  void *more_ctx;
} sf_stag_state;

/* Writes s to path atomically (checkpoint.h). SF_ERR_IO when the file cannot be written,
 * SF_ERR_NOMEM when rank 0 cannot hold a field. */
sf_status sf_stag_checkpoint_write(const char *path, const sf_stag_state *s, sf_error *err);
/* Reads path into s: its fields (on the grid of s->u, made by the caller), time and step.
 * SF_ERR_IO for a missing or damaged file or a missing field; SF_ERR_INPUT when the file's
 * grid is not the grid of s (the message gives both). */
sf_status sf_stag_checkpoint_read(const char *path, sf_stag_state *s, sf_error *err);

#endif
