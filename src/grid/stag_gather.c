/* stag_gather.c — a field in the natural (i, j, k) order, the same on any number of ranks
 * (stag.h, "Rank-independent order"): gather to rank 0 and scatter from it, the ranks' owned
 * boxes, a rank's own cells as a plain array, and the cell-centred velocity. */
#include <stdlib.h>

#include "grid/stag_internal.h"
#include "siloflow/assert.h"

/* Points per direction of the block of faces normal to d (d < 0: of the cells). */
static void block_shape(const sf_stag *g, int d, long m[3]) {
  for (int a = 0; a < 3; a++) m[a] = g->n[a] + (a == d && !g->periodic[a] ? 1 : 0);
}

long sf_stag_natural_index(const sf_stag *g, int dir, const int e[3]) {
  long offset = 0, m[3];
  for (int d = 0; d < dir; d++) {
    block_shape(g, d, m);
    offset += m[0] * m[1] * m[2];
  }
  block_shape(g, dir, m);
  return offset + e[0] + m[0] * (e[1] + m[1] * (long)e[2]);
}

/* This rank's points of f in the order of for_each below: their natural indices (idx may be
 * NULL) and their local (ghosted) indices (li may be NULL); returns how many. */
static long owned_points(const sf_stag_field *f, long *idx, PetscInt *li) {
  const sf_stag *g = f->g;
  long k = 0;
  if (f->loc == SF_STAG_CELL) {
    SF_STAG_FOR_OWNED(g, e, false) {
      if (idx) idx[k] = sf_stag_natural_index(g, -1, e);
      if (li) li[k] = sf_stag_cell_lidx(g, e);
      k++;
    }
    return k;
  }
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim; d++) {
      if (!sf_stag_is_face(g, d, e)) continue;
      if (idx) idx[k] = sf_stag_natural_index(g, d, e);
      if (li) li[k] = sf_stag_face_lidx(g, d, e);
      k++;
    }
  }
  return k;
}

/* The plan of a gather or scatter: this rank's points and, on rank 0, every rank's count,
 * displacement and natural indices (in rank order). */
typedef struct {
  long mine;
  long *idx;
  PetscInt *li;
  int ranks, *counts, *displs;
  long *all_idx;
  double *buf, *all_buf;
} plan;

static void plan_free(plan *p) {
  free(p->idx);
  free(p->li);
  free(p->counts);
  free(p->displs);
  free(p->all_idx);
  free(p->buf);
  free(p->all_buf);
}

/* Collective; the status is the same on every rank. */
static sf_status plan_make(const sf_stag_field *f, plan *p, sf_error *err) {
  *p = (plan){0};
  const bool root = sf_parallel_rank() == 0;
  p->ranks = sf_parallel_size();
  p->mine = owned_points(f, NULL, NULL);
  const long total = sf_stag_count(f->g, f->loc);
  p->idx = malloc((size_t)(p->mine ? p->mine : 1) * sizeof *p->idx);
  p->li = malloc((size_t)(p->mine ? p->mine : 1) * sizeof *p->li);
  p->buf = malloc((size_t)(p->mine ? p->mine : 1) * sizeof *p->buf);
  p->counts = calloc((size_t)p->ranks, sizeof *p->counts);
  p->displs = calloc((size_t)p->ranks, sizeof *p->displs);
  if (root) {
    p->all_idx = malloc((size_t)total * sizeof *p->all_idx);
    p->all_buf = malloc((size_t)total * sizeof *p->all_buf);
  }
  int ok = p->idx && p->li && p->buf && p->counts && p->displs &&
           (!root || (p->all_idx && p->all_buf)) && p->mine <= 0x7fffffffL;
  int all_ok = 0;
  MPI_Allreduce(&ok, &all_ok, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
  if (!all_ok) {
    plan_free(p);
    return sf_error_set(err, SF_ERR_NOMEM, "stag gather: %ld points on rank 0", total);
  }
  owned_points(f, p->idx, p->li);
  const int mine = (int)p->mine;
  MPI_Gather(&mine, 1, MPI_INT, p->counts, 1, MPI_INT, 0, PETSC_COMM_WORLD);
  if (root)
    for (int r = 1; r < p->ranks; r++) p->displs[r] = p->displs[r - 1] + p->counts[r - 1];
  MPI_Gatherv(p->idx, mine, MPI_LONG, p->all_idx, p->counts, p->displs, MPI_LONG, 0,
              PETSC_COMM_WORLD);
  return SF_OK;
}

sf_status sf_stag_field_gather(const sf_stag_field *f, double *all, sf_error *err) {
  plan p;
  sf_status st = plan_make(f, &p, err);
  if (st != SF_OK) return st;
  const PetscScalar *ga = sf_stag_field_read(f);
  for (long k = 0; k < p.mine; k++) p.buf[k] = ga[p.li[k]];
  sf_stag_field_read_end(f, &ga);
  MPI_Gatherv(p.buf, (int)p.mine, MPI_DOUBLE, p.all_buf, p.counts, p.displs, MPI_DOUBLE, 0,
              PETSC_COMM_WORLD);
  if (sf_parallel_rank() == 0) {
    const long total = sf_stag_count(f->g, f->loc);
    for (long k = 0; k < total; k++) all[p.all_idx[k]] = p.all_buf[k];
  }
  plan_free(&p);
  return SF_OK;
}

sf_status sf_stag_field_scatter(sf_stag_field *f, const double *all, sf_error *err) {
  plan p;
  sf_status st = plan_make(f, &p, err);
  if (st != SF_OK) return st;
  if (sf_parallel_rank() == 0) {
    const long total = sf_stag_count(f->g, f->loc);
    for (long k = 0; k < total; k++) p.all_buf[k] = all[p.all_idx[k]];
  }
  MPI_Scatterv(p.all_buf, p.counts, p.displs, MPI_DOUBLE, p.buf, (int)p.mine, MPI_DOUBLE, 0,
               PETSC_COMM_WORLD);
  PetscScalar *la = sf_stag_field_write(f);
  for (long k = 0; k < p.mine; k++) la[p.li[k]] = p.buf[k];
  sf_stag_field_write_end(f, &la);
  plan_free(&p);
  return SF_OK;
}

int sf_stag_ranks(const sf_stag *g) {
  return g->ranks;
}

void sf_stag_rank_cells(const sf_stag *g, int rank, int start[3], int count[3]) {
  for (int a = 0; a < 3; a++) {
    start[a] = g->boxes[6 * rank + a];
    count[a] = g->boxes[6 * rank + 3 + a];
  }
}

void sf_stag_field_owned_cells(const sf_stag_field *f, double *out) {
  SF_ASSERT(f->loc == SF_STAG_CELL);
  const sf_stag *g = f->g;
  const PetscScalar *a = sf_stag_field_read(f);
  long k = 0;
  if (out) SF_STAG_FOR_OWNED(g, e, false) out[k++] = a[sf_stag_cell_lidx(g, e)];
  sf_stag_field_read_end(f, &a);
}

void sf_stag_face_to_cell(const sf_stag_field *u, int d, sf_stag_field *c) {
  SF_ASSERT(u->loc == SF_STAG_FACE && c->loc == SF_STAG_CELL && d >= 0 && d < u->g->dim);
  const sf_stag *g = u->g;
  const PetscScalar *ua = sf_stag_field_read(u);
  PetscScalar *ca = sf_stag_field_write(c);
  SF_STAG_FOR_OWNED(g, e, false) {
    int up[3] = {e[0], e[1], e[2]};
    up[d]++;
    ca[sf_stag_cell_lidx(g, e)] =
        0.5 * (ua[sf_stag_face_lidx(g, d, e)] + ua[sf_stag_face_lidx(g, d, up)]);
  }
  sf_stag_field_write_end(c, &ca);
  sf_stag_field_read_end(u, &ua);
}
