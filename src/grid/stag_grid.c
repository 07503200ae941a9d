/* stag_grid.c — the staggered grid over DMStag (stag.h): creation, boundary faces, fields,
 * norms and the discrete divergence, once for dim = 2 and 3. */
#include <fenv.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "grid/stag_internal.h"
#include "siloflow/hash.h"

sf_status sf_stag_petsc_fail(sf_error *err, PetscErrorCode ierr, const char *what) {
  return sf_error_set(err, SF_ERR_NUMERIC, "PETSc: %s failed (error %d)", what, (int)ierr);
}

static sf_status check_def(const sf_stag_def *def, sf_error *err) {
  if (def->dim != 2 && def->dim != 3)
    return sf_error_set(err, SF_ERR_INPUT, "stag grid: dim = %d; accepted: 2 or 3", def->dim);
  for (int d = 0; d < def->dim; d++) {
    if (def->n[d] < 4 || def->n[d] > 1 << 24)
      return sf_error_set(err, SF_ERR_INPUT, "stag grid: n[%d] = %d; accepted: 4 to %d", d,
                          def->n[d], 1 << 24);
    if (!(def->hi[d] > def->lo[d]) || !isfinite(def->hi[d] - def->lo[d]))
      return sf_error_set(err, SF_ERR_INPUT,
                          "stag grid: hi[%d] = %g, lo[%d] = %g; accepted: finite, hi > lo", d,
                          def->hi[d], d, def->lo[d]);
  }
  return SF_OK;
}

/* The other two directions of d, a < b (b = 2 unused in 2D). */
static void others(int d, int *a, int *b) {
  *a = d == 0 ? 1 : 0;
  *b = d == 2 ? 1 : 2;
}

static sf_status make_boundary(sf_stag *g, sf_error *err) {
  for (int d = 0; d < g->dim; d++) {
    if (g->periodic[d]) continue;
    int a, b;
    others(d, &a, &b);
    for (int s = 0; s < 2; s++) {
      const size_t count = (size_t)g->n[a] * (size_t)g->n[b];
      g->bc[d][s] = malloc(count);
      if (!g->bc[d][s])
        return sf_error_set(err, SF_ERR_NOMEM, "stag grid: boundary of %zu faces", count);
      g->bc_stride[d][s] = g->n[a];
      for (int jb = 0; jb < g->n[b]; jb++)
        for (int ja = 0; ja < g->n[a]; ja++) {
          int e[3] = {0, 0, 0};
          e[d] = s ? g->n[d] : 0;
          e[a] = ja;
          e[b] = jb;
          double x[3];
          sf_stag_point(g, d, e, x);
          const bool open = g->is_open && g->is_open(g->open_ctx, d, s, x);
          g->bc[d][s][(size_t)ja + (size_t)g->n[a] * (size_t)jb] =
              open ? SF_FACE_OPEN : SF_FACE_WALL;
        }
    }
  }
  return SF_OK;
}

int sf_stag_face_kind(const sf_stag *g, int d, const int e[3]) {
  if (g->periodic[d] || (e[d] > 0 && e[d] < g->n[d])) return SF_FACE_INTERIOR;
  int a, b;
  others(d, &a, &b);
  const int s = e[d] == 0 ? 0 : 1;
  /* a periodic direction along the boundary may be asked for its ghost index -1 or n */
  const int ia = (e[a] + g->n[a]) % g->n[a], ib = (e[b] + g->n[b]) % g->n[b];
  return g->bc[d][s][(size_t)ia + (size_t)g->bc_stride[d][s] * (size_t)ib];
}

void sf_stag_point(const sf_stag *g, int dir, const int e[3], double x[3]) {
  for (int a = 0; a < 3; a++)
    x[a] = a < g->dim ? g->lo[a] + ((double)e[a] + (a == dir ? 0.0 : 0.5)) * g->h[a] : 0.0;
}

static sf_status make_dms(sf_stag *g, sf_error *err) {
  DMBoundaryType bt[3];
  for (int d = 0; d < 3; d++) bt[d] = g->periodic[d] ? DM_BOUNDARY_PERIODIC : DM_BOUNDARY_NONE;
  fenv_t env;
  feholdexcept(&env); /* PETSc's set-up may raise and clear FP flags itself */
  PetscErrorCode ierr;
  if (g->dim == 2)
    ierr = DMStagCreate2d(PETSC_COMM_WORLD, bt[0], bt[1], g->n[0], g->n[1], PETSC_DECIDE,
                          PETSC_DECIDE, 0, 0, 1, DMSTAG_STENCIL_BOX, 1, NULL, NULL, &g->cell_dm);
  else
    ierr = DMStagCreate3d(PETSC_COMM_WORLD, bt[0], bt[1], bt[2], g->n[0], g->n[1], g->n[2],
                          PETSC_DECIDE, PETSC_DECIDE, PETSC_DECIDE, 0, 0, 0, 1, DMSTAG_STENCIL_BOX,
                          1, NULL, NULL, NULL, &g->cell_dm);
  if (!ierr) ierr = DMSetUp(g->cell_dm);
  if (!ierr)
    ierr = DMStagCreateCompatibleDMStag(g->cell_dm, 0, g->dim == 2 ? 1 : 0, g->dim == 2 ? 0 : 1, 0,
                                        &g->face_dm);
  if (!ierr) ierr = DMSetUp(g->face_dm);
  fesetenv(&env);
  if (ierr) return sf_stag_petsc_fail(err, ierr, "DMStagCreate");
  PetscInt s[3], c[3], x[3], gs[3], gc[3], epe;
  SF_PETSC(err, DMStagGetCorners(g->face_dm, &s[0], &s[1], &s[2], &c[0], &c[1], &c[2], &x[0], &x[1],
                                 &x[2]));
  SF_PETSC(err, DMStagGetGhostCorners(g->face_dm, &gs[0], &gs[1], &gs[2], &gc[0], &gc[1], &gc[2]));
  SF_PETSC(err, DMStagGetEntriesPerElement(g->face_dm, &epe));
  for (int d = 0; d < 3; d++) {
    const bool used = d < g->dim;
    g->start[d] = used ? (int)s[d] : 0;
    g->count[d] = used ? (int)c[d] : 1;
    g->extra[d] = used ? (int)x[d] : 0;
    g->gstart[d] = used ? (int)gs[d] : 0;
    g->gcount[d] = used ? (int)gc[d] : 1;
  }
  g->face_epe = (int)epe;
  static const DMStagStencilLocation face_loc[3] = {DMSTAG_LEFT, DMSTAG_DOWN, DMSTAG_BACK};
  for (int d = 0; d < g->dim; d++) {
    PetscInt slot;
    SF_PETSC(err, DMStagGetLocationSlot(g->face_dm, face_loc[d], 0, &slot));
    g->face_slot[d] = (int)slot;
  }
  /* the cell DM's local vectors have the same ghosted elements, one entry each */
  PetscInt cgs[3], cgc[3];
  SF_PETSC(err,
           DMStagGetGhostCorners(g->cell_dm, &cgs[0], &cgs[1], &cgs[2], &cgc[0], &cgc[1], &cgc[2]));
  for (int d = 0; d < g->dim; d++)
    if (cgs[d] != gs[d] || cgc[d] != gc[d])
      return sf_error_set(err, SF_ERR_NUMERIC, "stag grid: cell and face DMs differ in ghosts");
  g->ranks = sf_parallel_size();
  if (g->ranks > 1) {
    const PetscInt *l[3] = {NULL, NULL, NULL};
    PetscInt m[3] = {1, 1, 1};
    SF_PETSC(err, DMStagGetNumRanks(g->cell_dm, &m[0], &m[1], &m[2]));
    SF_PETSC(err, DMStagGetOwnershipRanges(g->cell_dm, &l[0], &l[1], &l[2]));
    feholdexcept(&env);
    if (g->dim == 2)
      ierr = DMStagCreate2d(PETSC_COMM_WORLD, bt[0], bt[1], g->n[0], g->n[1], m[0], m[1], 0, 0, 1,
                            DMSTAG_STENCIL_BOX, 2, l[0], l[1], &g->wide_dm);
    else
      ierr = DMStagCreate3d(PETSC_COMM_WORLD, bt[0], bt[1], bt[2], g->n[0], g->n[1], g->n[2], m[0],
                            m[1], m[2], 0, 0, 0, 1, DMSTAG_STENCIL_BOX, 2, l[0], l[1], l[2],
                            &g->wide_dm);
    if (!ierr) ierr = DMSetUp(g->wide_dm);
    if (!ierr) ierr = DMCreateGlobalVector(g->wide_dm, &g->wide_global);
    if (!ierr) ierr = DMCreateLocalVector(g->wide_dm, &g->wide_local);
    fesetenv(&env);
    if (ierr) return sf_stag_petsc_fail(err, ierr, "DMStagCreate (stencil width 2)");
    PetscInt ws[3], wc[3];
    SF_PETSC(err,
             DMStagGetGhostCorners(g->wide_dm, &ws[0], &ws[1], &ws[2], &wc[0], &wc[1], &wc[2]));
    for (int d = 0; d < 3; d++) {
      g->wgstart[d] = d < g->dim ? (int)ws[d] : 0;
      g->wgcount[d] = d < g->dim ? (int)wc[d] : 1;
    }
  }
  g->boxes = malloc((size_t)g->ranks * 6 * sizeof *g->boxes);
  int box[6] = {g->start[0], g->start[1], g->start[2], g->count[0], g->count[1], g->count[2]};
  int have = g->boxes != NULL, all_have = 0;
  MPI_Allreduce(&have, &all_have, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
  if (!all_have) return sf_error_set(err, SF_ERR_NOMEM, "stag grid: boxes of %d ranks", g->ranks);
  MPI_Allgather(box, 6, MPI_INT, g->boxes, 6, MPI_INT, PETSC_COMM_WORLD);
  return SF_OK;
}

sf_status sf_stag_create(const sf_stag_def *def, sf_stag **out, sf_error *err) {
  *out = NULL;
  sf_status st = check_def(def, err);
  if (st != SF_OK) return st;
  sf_stag *g = calloc(1, sizeof *g);
  if (!g) return sf_error_set(err, SF_ERR_NOMEM, "stag grid");
  g->dim = def->dim;
  for (int d = 0; d < 3; d++) {
    const bool used = d < def->dim;
    g->n[d] = used ? def->n[d] : 1;
    g->lo[d] = used ? def->lo[d] : 0.0;
    g->h[d] = used ? (def->hi[d] - def->lo[d]) / def->n[d] : 1.0;
    g->periodic[d] = used && def->periodic[d];
    g->slip[d][0] = used && def->slip[d][0];
    g->slip[d][1] = used && def->slip[d][1];
  }
  g->is_open = def->is_open;
  g->open_ctx = def->open_ctx;
  st = make_dms(g, err);
  if (st == SF_OK) st = make_boundary(g, err);
  if (st != SF_OK) {
    sf_stag_destroy(&g);
    return st;
  }
  *out = g;
  return SF_OK;
}

void sf_stag_destroy(sf_stag **pg) {
  sf_stag *g = *pg;
  if (!g) return;
  VecDestroy(&g->wide_global);
  VecDestroy(&g->wide_local);
  DMDestroy(&g->wide_dm);
  DMDestroy(&g->face_dm);
  DMDestroy(&g->cell_dm);
  for (int d = 0; d < 3; d++) {
    free(g->bc[d][0]);
    free(g->bc[d][1]);
  }
  free(g->boxes);
  free(g);
  *pg = NULL;
}

int sf_stag_dim(const sf_stag *g) {
  return g->dim;
}
void sf_stag_cells(const sf_stag *g, int n[3]) {
  for (int d = 0; d < 3; d++) n[d] = g->n[d];
}
bool sf_stag_periodic(const sf_stag *g, int d) {
  return g->periodic[d];
}
void sf_stag_origin(const sf_stag *g, double lo[3]) {
  for (int d = 0; d < 3; d++) lo[d] = g->lo[d];
}
sf_stag *sf_stag_field_grid(const sf_stag_field *f) {
  return f->g;
}
sf_stag_location sf_stag_field_location(const sf_stag_field *f) {
  return f->loc;
}
double sf_stag_h(const sf_stag *g, int d) {
  return g->h[d];
}

long sf_stag_count(const sf_stag *g, sf_stag_location loc) {
  long cells = 1;
  for (int d = 0; d < g->dim; d++) cells *= g->n[d];
  if (loc == SF_STAG_CELL) return cells;
  long faces = 0;
  for (int d = 0; d < g->dim; d++) faces += cells / g->n[d] * (g->n[d] + (g->periodic[d] ? 0 : 1));
  return faces;
}

sf_status sf_stag_field_create(sf_stag *g, sf_stag_location loc, sf_stag_field **out,
                               sf_error *err) {
  *out = NULL;
  sf_stag_field *f = calloc(1, sizeof *f);
  if (!f) return sf_error_set(err, SF_ERR_NOMEM, "stag field");
  f->g = g;
  f->loc = loc;
  DM dm = loc == SF_STAG_CELL ? g->cell_dm : g->face_dm;
  PetscErrorCode ierr = DMCreateGlobalVector(dm, &f->global);
  if (!ierr) ierr = DMCreateLocalVector(dm, &f->local);
  if (!ierr) ierr = VecZeroEntries(f->global);
  if (!ierr) ierr = VecZeroEntries(f->local);
  if (ierr) {
    sf_stag_field_destroy(&f);
    return sf_stag_petsc_fail(err, ierr, "DMCreateGlobalVector");
  }
  *out = f;
  return SF_OK;
}

void sf_stag_field_destroy(sf_stag_field **pf) {
  sf_stag_field *f = *pf;
  if (!f) return;
  VecDestroy(&f->global);
  VecDestroy(&f->local);
  free(f);
  *pf = NULL;
}

/* Calls visit(ctx, dir, e, local index) for every owned point of f (dir -1 for cells). */
typedef void (*visit_fn)(void *ctx, int dir, const int e[3], PetscInt li);
static void for_each_point(const sf_stag_field *f, int only_dir, visit_fn visit, void *ctx) {
  const sf_stag *g = f->g;
  if (f->loc == SF_STAG_CELL) {
    SF_STAG_FOR_OWNED(g, e, false) visit(ctx, -1, e, sf_stag_cell_lidx(g, e));
    return;
  }
  SF_STAG_FOR_OWNED(g, e, true) {
    for (int d = 0; d < g->dim; d++)
      if ((only_dir < 0 || d == only_dir) && sf_stag_is_face(g, d, e))
        visit(ctx, d, e, sf_stag_face_lidx(g, d, e));
  }
}

static DM field_dm(const sf_stag_field *f) {
  return f->loc == SF_STAG_CELL ? f->g->cell_dm : f->g->face_dm;
}

const PetscScalar *sf_stag_field_read(const sf_stag_field *f) {
  sf_stag_field *m = (sf_stag_field *)f; /* the scratch vector is not part of the value */
  DMGlobalToLocal(field_dm(f), m->global, INSERT_VALUES, m->local);
  const PetscScalar *a = NULL;
  VecGetArrayRead(m->local, &a);
  return a;
}
void sf_stag_field_read_end(const sf_stag_field *f, const PetscScalar **a) {
  VecRestoreArrayRead(((sf_stag_field *)f)->local, a);
}
PetscScalar *sf_stag_field_write(sf_stag_field *f) {
  DMGlobalToLocal(field_dm(f), f->global, INSERT_VALUES, f->local);
  PetscScalar *a = NULL;
  VecGetArray(f->local, &a);
  return a;
}
void sf_stag_field_write_end(sf_stag_field *f, PetscScalar **a) {
  VecRestoreArray(f->local, a);
  DMLocalToGlobal(field_dm(f), f->local, INSERT_VALUES, f->global);
}

typedef struct {
  const sf_stag *g;
  PetscScalar *a;
  const PetscScalar *ra;
  sf_stag_fn fn;
  void *ctx;
  double acc, count;
} point_job;

static void set_point(void *ctx, int dir, const int e[3], PetscInt li) {
  point_job *j = ctx;
  double x[3];
  sf_stag_point(j->g, dir, e, x);
  j->a[li] = j->fn(j->ctx, dir, x);
}

void sf_stag_field_set(sf_stag_field *f, sf_stag_fn fn, void *ctx) {
  point_job j = {.g = f->g, .fn = fn, .ctx = ctx};
  j.a = sf_stag_field_write(f);
  for_each_point(f, -1, set_point, &j);
  sf_stag_field_write_end(f, &j.a);
}

void sf_stag_field_axpby(sf_stag_field *f, double a, double b, const sf_stag_field *g) {
  VecAXPBY(f->global, b, a, g->global);
}

static double point_error(point_job *j, int dir, const int e[3], PetscInt li) {
  double ref = 0.0;
  if (j->fn) {
    double x[3];
    sf_stag_point(j->g, dir, e, x);
    ref = j->fn(j->ctx, dir, x);
  }
  return j->ra[li] - ref;
}
static void max_point(void *ctx, int dir, const int e[3], PetscInt li) {
  point_job *j = ctx;
  const double v = fabs(point_error(j, dir, e, li));
  if (isnan(v) || isgreater(v, j->acc)) j->acc = v; /* a NaN wins; quiet compares (FP traps) */
}
static void sq_point(void *ctx, int dir, const int e[3], PetscInt li) {
  point_job *j = ctx;
  const double v = point_error(j, dir, e, li);
  j->acc += v * v;
  j->count += 1.0;
}
static void sum_point(void *ctx, int dir, const int e[3], PetscInt li) {
  point_job *j = ctx;
  j->acc += j->ra[li];
}

double sf_stag_field_max_error(const sf_stag_field *f, int dir, sf_stag_fn fn, void *ctx) {
  point_job j = {.g = f->g, .fn = fn, .ctx = ctx};
  j.ra = sf_stag_field_read(f);
  for_each_point(f, dir, max_point, &j);
  sf_stag_field_read_end(f, &j.ra);
  double all = 0.0;
  MPI_Allreduce(&j.acc, &all, 1, MPI_DOUBLE, MPI_MAX, PETSC_COMM_WORLD);
  return isnan(j.acc) ? NAN : all;
}

double sf_stag_field_rms_error(const sf_stag_field *f, sf_stag_fn fn, void *ctx) {
  point_job j = {.g = f->g, .fn = fn, .ctx = ctx};
  j.ra = sf_stag_field_read(f);
  for_each_point(f, -1, sq_point, &j);
  sf_stag_field_read_end(f, &j.ra);
  double mine[2] = {j.acc, j.count}, all[2] = {0.0, 0.0};
  MPI_Allreduce(mine, all, 2, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  return sqrt(all[0] / all[1]);
}

double sf_stag_field_integral(const sf_stag_field *f) {
  point_job j = {.g = f->g};
  j.ra = sf_stag_field_read(f);
  for_each_point(f, -1, sum_point, &j);
  sf_stag_field_read_end(f, &j.ra);
  double all = 0.0;
  MPI_Allreduce(&j.acc, &all, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  double vol = 1.0;
  for (int d = 0; d < f->g->dim; d++) vol *= f->g->h[d];
  return all * vol;
}

double sf_stag_field_probe(const sf_stag_field *f, int dir, const double x[3]) {
  const sf_stag *g = f->g;
  int e[3] = {0, 0, 0};
  bool mine = true;
  for (int a = 0; a < g->dim; a++) {
    const double t = (x[a] - g->lo[a]) / g->h[a];
    e[a] = a == dir ? (int)lround(t) : (int)floor(t);
    const int top = a == dir && !g->periodic[a] ? g->n[a] : g->n[a] - 1;
    e[a] = e[a] < 0 ? 0 : e[a] > top ? top : e[a];
    const int end = g->start[a] + g->count[a] + (f->loc == SF_STAG_FACE ? g->extra[a] : 0);
    mine = mine && e[a] >= g->start[a] && e[a] < end;
  }
  double v = 0.0, all = 0.0;
  if (mine) {
    const PetscScalar *a = sf_stag_field_read(f);
    v = a[f->loc == SF_STAG_CELL ? sf_stag_cell_lidx(g, e) : sf_stag_face_lidx(g, dir, e)];
    sf_stag_field_read_end(f, &a);
  } else {
    DMGlobalToLocal(field_dm(f), f->global, INSERT_VALUES, ((sf_stag_field *)f)->local);
  }
  MPI_Allreduce(&v, &all, 1, MPI_DOUBLE, MPI_SUM, PETSC_COMM_WORLD);
  return all;
}

unsigned long long sf_stag_field_hash(const sf_stag_field *f) {
  VecScatter sc;
  Vec all;
  VecScatterCreateToZero(f->global, &sc, &all);
  VecScatterBegin(sc, f->global, all, INSERT_VALUES, SCATTER_FORWARD);
  VecScatterEnd(sc, f->global, all, INSERT_VALUES, SCATTER_FORWARD);
  unsigned long long h = SF_HASH_SEED;
  if (sf_parallel_rank() == 0) {
    PetscInt n = 0;
    const PetscScalar *a = NULL;
    VecGetLocalSize(all, &n);
    VecGetArrayRead(all, &a);
    h = sf_hash_bytes(h, a, (size_t)n * sizeof *a);
    VecRestoreArrayRead(all, &a);
  }
  MPI_Bcast(&h, 1, MPI_UNSIGNED_LONG_LONG, 0, PETSC_COMM_WORLD);
  VecScatterDestroy(&sc);
  VecDestroy(&all);
  return h;
}

void sf_stag_divergence(const sf_stag_field *u, sf_stag_field *div) {
  const sf_stag *g = u->g;
  const PetscScalar *ua = sf_stag_field_read(u);
  PetscScalar *da = sf_stag_field_write(div);
  SF_STAG_FOR_OWNED(g, e, false) {
    double s = 0.0;
    for (int d = 0; d < g->dim; d++) {
      int up[3] = {e[0], e[1], e[2]};
      up[d]++;
      s += (ua[sf_stag_face_lidx(g, d, up)] - ua[sf_stag_face_lidx(g, d, e)]) / g->h[d];
    }
    da[sf_stag_cell_lidx(g, e)] = s;
  }
  sf_stag_field_write_end(div, &da);
  sf_stag_field_read_end(u, &ua);
}

double sf_stag_edge_mean(const sf_stag *g, const PetscScalar *arr, int a, int b, const int e[3]) {
  double s = 0.0;
  int k = 0;
  for (int ob = -1; ob <= 0; ob++)
    for (int oa = -1; oa <= 0; oa++) {
      int c[3] = {e[0], e[1], e[2]};
      c[a] += oa;
      c[b] += ob;
      if (!g->periodic[a] && (c[a] < 0 || c[a] >= g->n[a])) continue;
      if (!g->periodic[b] && (c[b] < 0 || c[b] >= g->n[b])) continue;
      s += arr[sf_stag_cell_lidx(g, c)];
      k++;
    }
  return s / k;
}

sf_status sf_stag_matrix_create(DM dm, int per_row, Mat *out, sf_error *err) {
  PetscInt n = 0;
  ISLocalToGlobalMapping ltog;
  Mat A;
  SF_PETSC(err, DMStagGetEntries(dm, &n));
  SF_PETSC(err, DMGetLocalToGlobalMapping(dm, &ltog));
  SF_PETSC(err, MatCreate(PETSC_COMM_WORLD, &A));
  *out = A;
  SF_PETSC(err, MatSetSizes(A, n, n, PETSC_DETERMINE, PETSC_DETERMINE));
  SF_PETSC(err, MatSetType(A, MATAIJ));
  SF_PETSC(err, MatSeqAIJSetPreallocation(A, per_row, NULL));
  SF_PETSC(err, MatMPIAIJSetPreallocation(A, per_row, NULL, per_row, NULL));
  SF_PETSC(err, MatSetLocalToGlobalMapping(A, ltog, ltog));
  SF_PETSC(err, MatSetOption(A, MAT_NO_OFF_PROC_ENTRIES, PETSC_TRUE));
  return SF_OK;
}

int sf_stag_mg_levels(const sf_stag *g) {
  int twos = 30; /* halvings every rank's owned cells allow in every direction, >= 2 left */
  for (int d = 0; d < g->dim; d++) {
    int k = 0;
    for (int c = g->count[d]; c % 2 == 0 && c / 2 >= 2; c /= 2) k++;
    twos = k < twos ? k : twos;
  }
  int all = 0;
  MPI_Allreduce(&twos, &all, 1, MPI_INT, MPI_MIN, PETSC_COMM_WORLD);
  return all + 1 < 6 ? all + 1 : 6;
}

sf_status sf_stag_ksp_create(sf_stag *g, DM dm, Mat A, const char *prefix, KSPType type,
                             bool geometric, const sf_stag_solver_def *def, KSP *out,
                             sf_error *err) {
  KSP ksp;
  PC pc;
  SF_PETSC(err, KSPCreate(PETSC_COMM_WORLD, &ksp));
  *out = ksp;
  SF_PETSC(err, KSPSetOptionsPrefix(ksp, prefix));
  SF_PETSC(err, KSPSetDM(ksp, dm));
  SF_PETSC(err, KSPSetDMActive(ksp, PETSC_FALSE));
  SF_PETSC(err, KSPSetOperators(ksp, A, A));
  SF_PETSC(err, KSPSetType(ksp, type));
  SF_PETSC(err, KSPGetPC(ksp, &pc));
  const int levels = geometric ? sf_stag_mg_levels(g) : 0;
  if (levels >= 3) { /* geometric multigrid, Galerkin coarse operators A_c = R A P */
    SF_PETSC(err, PCSetType(pc, PCMG));
    SF_PETSC(err, PCMGSetLevels(pc, levels, NULL));
    SF_PETSC(err, PCMGSetGalerkin(pc, PC_MG_GALERKIN_PMAT));
  } else {
    SF_PETSC(err, PCSetType(pc, PCHYPRE));
  }
  SF_PETSC(err, KSPSetPCSide(ksp, PC_RIGHT));
  if (strcmp(type, KSPCG) == 0) SF_PETSC(err, KSPSetPCSide(ksp, PC_LEFT));
  SF_PETSC(err, KSPSetNormType(ksp, KSP_NORM_UNPRECONDITIONED));
  SF_PETSC(err, KSPSetTolerances(ksp, def->rtol, def->atol, PETSC_DEFAULT, def->max_iterations));
  SF_PETSC(err, KSPSetInitialGuessNonzero(ksp, PETSC_TRUE));
  SF_PETSC(err, KSPSetResidualHistory(ksp, NULL, PETSC_DECIDE, PETSC_TRUE));
  fenv_t env;
  feholdexcept(&env);
  PetscErrorCode ierr = KSPSetFromOptions(ksp);
  fesetenv(&env);
  if (ierr) return sf_stag_petsc_fail(err, ierr, "KSPSetFromOptions");
  return SF_OK;
}

sf_status sf_stag_ksp_solve(KSP ksp, Vec b, Vec x, const char *what, sf_stag_solve_info *info,
                            sf_error *err) {
  fenv_t env;
  feholdexcept(&env); /* hypre and LAPACK raise and handle FP exceptions themselves */
  PetscErrorCode ierr = KSPSolve(ksp, b, x);
  fesetenv(&env);
  if (ierr) return sf_stag_petsc_fail(err, ierr, "KSPSolve");
  const char *pre = NULL;
  KSPGetOptionsPrefix(ksp, &pre);
  if (!pre) pre = "";
  KSPConvergedReason reason;
  PetscInt its = 0, nh = 0;
  PetscReal rnorm = 0.0;
  const PetscReal *hist = NULL;
  KSPGetConvergedReason(ksp, &reason);
  KSPGetIterationNumber(ksp, &its);
  KSPGetResidualNorm(ksp, &rnorm);
  KSPGetResidualHistory(ksp, &hist, &nh);
  sf_stag_solve_info local = {.iterations = (int)its, .residual = rnorm, .reduction = 0.0};
  if (nh >= 2 && its > 0 && hist[0] > 0.0)
    local.reduction = pow(hist[nh - 1] / hist[0], 1.0 / (double)its);
  if (info) *info = local;
  if (reason < 0)
    return sf_error_set(err, SF_ERR_NOT_CONVERGED,
                        "%s: the linear solve did not converge (%s after %d iterations, residual "
                        "%.3g); try more iterations or another preconditioner (-%sksp_*, -%spc_*)",
                        what, KSPConvergedReasons[reason], (int)its, rnorm, pre, pre);
  return SF_OK;
}

sf_status sf_stag_cells_wide(const sf_stag_field *f, double *out, sf_error *err) {
  const sf_stag *g = f->g;
  int w[3] = {1, 1, 1}; /* the ghosted box of out */
  for (int a = 0; a < g->dim; a++) w[a] = g->count[a] + 4;
  const int lo[3] = {g->start[0] - 2, g->start[1] - 2, g->dim == 3 ? g->start[2] - 2 : 0};
  Vec src = f->local;
  int gs[3], gc[3];
  if (g->wide_dm) {
    SF_PETSC(err, VecCopy(f->global, g->wide_global)); /* the same layout (same decomposition) */
    SF_PETSC(err, DMGlobalToLocal(g->wide_dm, g->wide_global, INSERT_VALUES, g->wide_local));
    src = g->wide_local;
    for (int a = 0; a < 3; a++) gs[a] = g->wgstart[a], gc[a] = g->wgcount[a];
  } else {
    SF_PETSC(err, DMGlobalToLocal(g->cell_dm, f->global, INSERT_VALUES, f->local));
    for (int a = 0; a < 3; a++) gs[a] = g->gstart[a], gc[a] = g->gcount[a];
  }
  const PetscScalar *a = NULL;
  SF_PETSC(err, VecGetArrayRead(src, &a));
  /* every element of the ghosted region that out has a place for (one rank: its width-1 halo,
   * which holds only the periodic wrap) */
  for (int k = gs[2]; k < gs[2] + gc[2]; k++)
    for (int j = gs[1]; j < gs[1] + gc[1]; j++)
      for (int i = gs[0]; i < gs[0] + gc[0]; i++) {
        const int q[3] = {i - lo[0], j - lo[1], k - lo[2]};
        bool inside = true;
        for (int d = 0; d < 3; d++) inside = inside && q[d] >= 0 && q[d] < w[d];
        if (!inside) continue;
        const PetscInt li = ((PetscInt)(k - gs[2]) * gc[1] + (j - gs[1])) * gc[0] + (i - gs[0]);
        out[((size_t)q[2] * (size_t)w[1] + (size_t)q[1]) * (size_t)w[0] + (size_t)q[0]] = a[li];
      }
  SF_PETSC(err, VecRestoreArrayRead(src, &a));
  return SF_OK;
}
