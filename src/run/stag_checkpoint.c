/* stag_checkpoint.c — a staggered-grid state to and from an HDF5 checkpoint on any number of
 * ranks (stag_checkpoint.h): gathered to rank 0, written or read there, scattered back. */
#include "run/stag_checkpoint.h"

#include <stdio.h>
#include <stdlib.h>

#include "siloflow/checkpoint.h"

enum { NAME_MAX_LEN = 160 };

/* The dataset name of cell field i (i < 0: u, i == ncells: p). */
static void dataset_name(const sf_stag_state *s, long i, char *name) {
  if (i < 0)
    snprintf(name, NAME_MAX_LEN, "stag/u");
  else if ((size_t)i == s->ncells)
    snprintf(name, NAME_MAX_LEN, "stag/p");
  else
    snprintf(name, NAME_MAX_LEN, "stag/cells/%s", s->names[i]);
}
static sf_stag_field *field_of(const sf_stag_state *s, long i) {
  return i < 0 ? s->u : (size_t)i == s->ncells ? s->p : s->cells[i];
}

static const char *const SHAPE_KEYS[5] = {"stag_dim", "stag_n0", "stag_n1", "stag_n2",
                                          "stag_periodic"};

/* The grid's shape as stored: dim, n0, n1, n2 (1 in 2D), periodic bits. */
static void grid_shape(const sf_stag *g, int64_t shape[5]) {
  int n[3];
  sf_stag_cells(g, n);
  shape[0] = sf_stag_dim(g);
  shape[4] = 0;
  for (int d = 0; d < 3; d++) {
    shape[1 + d] = n[d];
    if (sf_stag_periodic(g, d)) shape[4] |= (int64_t)1 << d;
  }
}

sf_status sf_stag_checkpoint_write(const char *path, const sf_stag_state *s, sf_error *err) {
  const bool root = sf_parallel_rank() == 0;
  const long nfaces = sf_stag_count(sf_stag_field_grid(s->u), SF_STAG_FACE);
  double *all = root ? malloc((size_t)nfaces * sizeof *all) : NULL;
  sf_status st =
      root && !all ? sf_error_set(err, SF_ERR_NOMEM, "%s: %ld faces", path, nfaces) : SF_OK;
  st = sf_parallel_share_status(st, err);
  if (st != SF_OK) return st;
  sf_checkpoint_writer *w = NULL;
  if (root) st = sf_checkpoint_create(&w, path, err);
  const sf_stag *g = sf_stag_field_grid(s->u);
  int64_t shape[5];
  grid_shape(g, shape);
  for (int k = 0; root && st == SF_OK && k < 5; k++)
    st = sf_checkpoint_set_int64(w, SHAPE_KEYS[k], shape[k], err);
  if (root && st == SF_OK) st = sf_checkpoint_set_double(w, "time", s->time, err);
  if (root && st == SF_OK) st = sf_checkpoint_set_int64(w, "step", s->step, err);
  for (long i = -1; i <= (long)s->ncells; i++) {
    /* every rank takes part in every gather, whatever rank 0's file did */
    const sf_stag_field *f = field_of(s, i);
    sf_status gs = sf_stag_field_gather(f, all, err);
    if (gs != SF_OK) {
      st = gs;
      break;
    }
    char name[NAME_MAX_LEN];
    dataset_name(s, i, name);
    if (root && st == SF_OK)
      st = sf_checkpoint_write_double(w, name, all,
                                      (size_t)sf_stag_count(g, sf_stag_field_location(f)), err);
  }
  if (root && st == SF_OK && s->write_more) st = s->write_more(w, s->more_ctx, err);
  if (root && st == SF_OK)
    st = sf_checkpoint_commit(&w, err);
  else if (root)
    sf_checkpoint_abort(&w);
  free(all);
  return sf_parallel_share_status(st, err);
}

sf_status sf_stag_checkpoint_read(const char *path, sf_stag_state *s, sf_error *err) {
  const bool root = sf_parallel_rank() == 0;
  const sf_stag *g = sf_stag_field_grid(s->u);
  const long nfaces = sf_stag_count(g, SF_STAG_FACE);
  double *all = root ? malloc((size_t)nfaces * sizeof *all) : NULL;
  sf_status st =
      root && !all ? sf_error_set(err, SF_ERR_NOMEM, "%s: %ld faces", path, nfaces) : SF_OK;
  sf_checkpoint_reader *r = NULL;
  if (root && st == SF_OK) st = sf_checkpoint_open(&r, path, err);
  int64_t shape[5], file_shape[5] = {0};
  grid_shape(g, shape);
  for (int k = 0; root && st == SF_OK && k < 5; k++)
    st = sf_checkpoint_get_int64(r, SHAPE_KEYS[k], &file_shape[k], err);
  for (int k = 0; root && st == SF_OK && k < 5; k++)
    if (file_shape[k] != shape[k])
      st = sf_error_set(err, SF_ERR_INPUT,
                        "%s: the checkpoint's grid (dim %lld, %lld x %lld x %lld cells, periodic "
                        "bits %lld) is not this run's (dim %lld, %lld x %lld x %lld, %lld)",
                        path, (long long)file_shape[0], (long long)file_shape[1],
                        (long long)file_shape[2], (long long)file_shape[3],
                        (long long)file_shape[4], (long long)shape[0], (long long)shape[1],
                        (long long)shape[2], (long long)shape[3], (long long)shape[4]);
  double time = 0.0;
  int64_t step = 0;
  if (root && st == SF_OK) st = sf_checkpoint_get_double(r, "time", &time, err);
  if (root && st == SF_OK) st = sf_checkpoint_get_int64(r, "step", &step, err);
  for (long i = -1; i <= (long)s->ncells; i++) {
    sf_stag_field *f = field_of(s, i);
    char name[NAME_MAX_LEN];
    dataset_name(s, i, name);
    if (root && st == SF_OK)
      st = sf_checkpoint_read_double(r, name, all,
                                     (size_t)sf_stag_count(g, sf_stag_field_location(f)), err);
    st = sf_parallel_share_status(st, err);
    if (st != SF_OK) break;
    st = sf_stag_field_scatter(f, all, err);
    if (st != SF_OK) break;
  }
  if (root && st == SF_OK && s->read_more) st = s->read_more(r, s->more_ctx, err);
  sf_checkpoint_close(&r);
  free(all);
  st = sf_parallel_share_status(st, err);
  if (st != SF_OK) return st;
  sf_parallel_broadcast(&time, sizeof time);
  sf_parallel_broadcast(&step, sizeof step);
  s->time = time;
  s->step = step;
  return SF_OK;
}
