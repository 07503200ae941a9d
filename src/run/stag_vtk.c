/* stag_vtk.c — parallel VTK snapshots of a staggered-grid state (stag_vtk.h). */
#include "run/stag_vtk.h"

#include <stdio.h>
#include <stdlib.h>

enum { MAX_ARRAYS = 5 }; /* pressure, vof, 3 velocity components */

/* The piece of rank r. */
static sf_vtk_box rank_box(const sf_stag *g, int r) {
  sf_vtk_box b = {.dim = sf_stag_dim(g)};
  sf_stag_cells(g, b.n);
  sf_stag_rank_cells(g, r, b.start, b.count);
  sf_stag_origin(g, b.origin);
  for (int a = 0; a < 3; a++) b.spacing[a] = a < b.dim ? sf_stag_h(g, a) : sf_stag_h(g, 0);
  return b;
}

static void piece_name(char *out, size_t size, const char *stem, int r) {
  snprintf(out, size, "%s_p%04d.vti", stem, r);
}

/* This rank's cell arrays: out[0] pressure, out[1] vof (if any), out[2..] velocity. Returns
 * SF_ERR_NOMEM (on this rank) when they do not fit. */
static sf_status own_arrays(const sf_stag_field *u, const sf_stag_field *p,
                            const sf_stag_field *vof, size_t ncells, double *out[MAX_ARRAYS],
                            sf_error *err) {
  sf_stag *g = sf_stag_field_grid(u);
  const int dim = sf_stag_dim(g);
  sf_stag_field *c = NULL;
  sf_status st = sf_stag_field_create(g, SF_STAG_CELL, &c, err);
  bool room = true;
  for (int i = 0; i < MAX_ARRAYS; i++) {
    out[i] = malloc((ncells ? ncells : 1) * sizeof *out[i]);
    room = room && out[i];
  }
  if (st == SF_OK && !room) st = sf_error_set(err, SF_ERR_NOMEM, "VTK pieces: %zu cells", ncells);
  /* the halo reads below are collective: every rank takes part whatever its own status */
  sf_stag_field_owned_cells(p, room ? out[0] : NULL);
  if (vof) sf_stag_field_owned_cells(vof, room ? out[1] : NULL);
  for (int d = 0; d < 3; d++) {
    if (d < dim && c) {
      sf_stag_face_to_cell(u, d, c);
      if (room) sf_stag_field_owned_cells(c, out[2 + d]);
    } else if (room) {
      for (size_t k = 0; k < ncells; k++) out[2 + d][k] = 0.0;
    }
  }
  sf_stag_field_destroy(&c);
  return st;
}

sf_status sf_stag_vtk_write(const char *dir, const char *stem, const sf_stag_field *u,
                            const sf_stag_field *p, const sf_stag_field *vof, double time,
                            sf_pvd *pvd, sf_error *err) {
  const sf_stag *g = sf_stag_field_grid(u);
  const int rank = sf_parallel_rank(), ranks = sf_stag_ranks(g);
  const sf_vtk_box mine = rank_box(g, rank);
  const size_t ncells = (size_t)mine.count[0] * (size_t)mine.count[1] * (size_t)mine.count[2];
  double *arr[MAX_ARRAYS] = {0};
  sf_status st = own_arrays(u, p, vof, ncells, arr, err);
  sf_vtk_field fields[3];
  size_t nf = 0;
  fields[nf++] = (sf_vtk_field){.name = "pressure", .components = 1, .values = {arr[0]}};
  if (vof) fields[nf++] = (sf_vtk_field){.name = "vof", .components = 1, .values = {arr[1]}};
  fields[nf++] =
      (sf_vtk_field){.name = "velocity", .components = 3, .values = {arr[2], arr[3], arr[4]}};
  char name[1024], path[2048];
  piece_name(name, sizeof name, stem, rank);
  snprintf(path, sizeof path, "%s/%s", dir, name);
  if (st == SF_OK) st = sf_vtk_write_image_piece(path, &mine, fields, nf, SF_VTK_RAW, err);
  for (int i = 0; i < MAX_ARRAYS; i++) free(arr[i]);
  st = sf_parallel_share_status(st, err); /* every piece is there before the .pvti names it */
  if (st != SF_OK) return st;
  if (rank == 0) {
    sf_vtk_box *boxes = malloc((size_t)ranks * sizeof *boxes);
    char *names = malloc((size_t)ranks * 1024);
    const char **files = malloc((size_t)ranks * sizeof *files);
    if (!boxes || !names || !files) {
      st = sf_error_set(err, SF_ERR_NOMEM, "VTK: the list of %d pieces", ranks);
    } else {
      for (int r = 0; r < ranks; r++) {
        boxes[r] = rank_box(g, r);
        piece_name(names + 1024 * (size_t)r, 1024, stem, r);
        files[r] = names + 1024 * (size_t)r;
      }
      snprintf(path, sizeof path, "%s/%s.pvti", dir, stem);
      st = sf_vtk_write_pimage(path, boxes, files, (size_t)ranks, fields, nf, err);
      snprintf(name, sizeof name, "%s.pvti", stem);
      if (st == SF_OK && pvd) st = sf_pvd_add(pvd, time, name, err);
    }
    free(boxes);
    free(names);
    free(files);
  }
  return sf_parallel_share_status(st, err);
}
