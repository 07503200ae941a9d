/* test_stag_io.c — a staggered-grid state in files that do not depend on the rank count:
 * HDF5 checkpoints (run/stag_checkpoint.h) written on N ranks and read on M, a resumed step
 * equal to the uninterrupted one, and a time-stepped flow on 2 ranks against 1 rank. Runs on any
 * number of ranks (tests/stag_io.cmake runs it on 1 and 2).
 *
 * Modes of the tests that pair two processes (SF_STAG_CKPT = the file, SF_STAG_MODE):
 *   write     the process writes its state to the file;
 *   read      it reads the file (written on another rank count) and compares;
 *   bits      as read, and the values must be the same bits (the same rank count);
 *   tolerance as read, to the solver tolerance (another rank count). */
#include <math.h>
#include <stdlib.h>

#include "run/stag_checkpoint.h"
#include "run/stag_vtk.h"
#include "sf_test.h"
#include "siloflow/stag.h"
#include "siloflow/stag_step.h"

/* ---- a state of analytic fields, exact in binary ------------------------------------------ */

/* h = 1/4 on [0, 2.5] x [0, 1.75] x [0, 1.5]: coordinates and these values are exact */
static sf_stag_def box(void) {
  sf_stag_def def = {.dim = 3, .n = {10, 7, 6}, .hi = {2.5, 1.75, 1.5}};
  def.periodic[2] = true;
  return def;
}
static double field_a(void *ctx, int dir, const double x[3]) {
  const double scale = *(const double *)ctx;
  return scale * (1.0 + x[0] + 8.0 * x[1] + 64.0 * x[2] + 512.0 * (dir + 1));
}

typedef struct {
  sf_stag *g;
  sf_stag_field *u, *p, *vof, *eta;
  sf_stag_state s;
  sf_stag_field *cells[2];
} state;
static const char *const CELL_NAMES[2] = {"vof", "eta"};

static void state_open(sf_test *t, state *st, const sf_stag_def *def) {
  sf_error err = {0};
  SF_CHECK(t, sf_stag_create(def, &st->g, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(st->g, SF_STAG_FACE, &st->u, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(st->g, SF_STAG_CELL, &st->p, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(st->g, SF_STAG_CELL, &st->vof, &err) == SF_OK);
  SF_CHECK(t, sf_stag_field_create(st->g, SF_STAG_CELL, &st->eta, &err) == SF_OK);
  st->cells[0] = st->vof;
  st->cells[1] = st->eta;
  st->s =
      (sf_stag_state){.u = st->u, .p = st->p, .ncells = 2, .cells = st->cells, .names = CELL_NAMES};
}
static void state_close(state *st) {
  sf_stag_field_destroy(&st->u);
  sf_stag_field_destroy(&st->p);
  sf_stag_field_destroy(&st->vof);
  sf_stag_field_destroy(&st->eta);
  sf_stag_destroy(&st->g);
}

static const double SCALE[4] = {1.0, -0.5, 0.25, 3.0}; /* u, p, vof, eta */

/* Write on one rank count, read on another: every value the same bits as the analytic field. */
static void checkpoint_any_ranks(sf_test *t) {
  const char *path = getenv("SF_STAG_CKPT"), *mode = getenv("SF_STAG_MODE");
  if (!path || !mode) {
    printf("  (SF_STAG_CKPT and SF_STAG_MODE not set: nothing to do)\n");
    return;
  }
  sf_stag_def def = box();
  state st = {0};
  state_open(t, &st, &def);
  sf_error err = {0};
  sf_stag_field *f[4] = {st.u, st.p, st.vof, st.eta};
  if (strcmp(mode, "write") == 0) {
    for (int i = 0; i < 4; i++) sf_stag_field_set(f[i], field_a, (void *)&SCALE[i]);
    st.s.time = 0.1 + 0.2; /* not a short decimal: the attribute keeps all bits */
    st.s.step = 123456789012LL;
    SF_CHECK(t, sf_stag_checkpoint_write(path, &st.s, &err) == SF_OK);
  } else {
    SF_CHECK(t, sf_stag_checkpoint_read(path, &st.s, &err) == SF_OK);
    for (int i = 0; i < 4; i++)
      SF_CHECK(t, sf_stag_field_max_error(f[i], -1, field_a, (void *)&SCALE[i]) == 0.0);
    SF_CHECK(t, st.s.time == 0.1 + 0.2);
    SF_CHECK_INT(t, st.s.step, 123456789012LL);
    printf("  read on %d rank(s): u, p, vof, eta, time and step as written\n", sf_parallel_size());
  }
  if (err.message[0]) fprintf(stderr, "  %s\n", err.message);
  state_close(&st);
}

/* A checkpoint of another grid is refused with both shapes; a missing file is an I/O error. */
static void checkpoint_of_another_grid_is_refused(sf_test *t) {
  const char *path = "stag_io_other_grid.h5";
  sf_stag_def def = box();
  state a = {0}, b = {0};
  state_open(t, &a, &def);
  sf_error err = {0};
  SF_CHECK(t, sf_stag_checkpoint_write(path, &a.s, &err) == SF_OK);
  def.n[1] = 8;
  state_open(t, &b, &def);
  SF_CHECK(t, sf_stag_checkpoint_read(path, &b.s, &err) == SF_ERR_INPUT);
  SF_CHECK(t, strstr(err.message, "10 x 7 x 6") && strstr(err.message, "10 x 8 x 6"));
  printf("  %s\n", err.message);
  SF_CHECK(t, sf_stag_checkpoint_read("no/such/dir/x.h5", &b.s, &err) == SF_ERR_IO);
  state_close(&a);
  state_close(&b);
  if (sf_parallel_rank() == 0) remove(path);
}

/* ---- a time-stepped flow: the lid-driven cube at Re = 100 ---------------------------------- */

static const sf_stag_solver_def TIGHT = {.rtol = 1e-12, .atol = 1e-50, .max_iterations = 500};

typedef struct {
  state st;
  sf_stag_step *S;
} cube;

static void cube_open(sf_test *t, cube *c) {
  sf_stag_def def = {.dim = 3, .n = {12, 12, 12}, .hi = {1, 1, 1}};
  sf_stag_step_def sd = {.rho = 1, .eta = 0.01, .cfl = 0.5, .poisson = TIGHT, .viscous = TIGHT};
  sd.wall_velocity[1][1][0] = 1.0; /* the lid y = 1 slides along x */
  state_open(t, &c->st, &def);
  sf_error err = {0};
  SF_CHECK(t, sf_stag_step_create(c->st.g, &sd, &c->S, &err) == SF_OK);
}
static void cube_close(cube *c) {
  sf_stag_step_destroy(&c->S);
  state_close(&c->st);
}
static const double DT = 0.02;
static void cube_run(sf_test *t, cube *c, int steps) {
  sf_error err = {0};
  for (int k = 0; k < steps; k++) {
    const sf_status st = sf_stag_step_advance(c->S, c->st.u, c->st.p, DT, NULL, &err);
    SF_CHECK(t, st == SF_OK);
    if (st != SF_OK) fprintf(stderr, "  %s\n", err.message);
    c->st.s.time += DT;
    c->st.s.step++;
  }
}

/* 3 steps, a checkpoint, 3 more; then a fresh grid and stepper from the checkpoint, 3 steps:
 * the same bits (at this rank count). */
static void resume_is_uninterrupted(sf_test *t) {
  const char *path = "stag_io_resume.h5";
  cube a = {0}, b = {0};
  cube_open(t, &a);
  cube_run(t, &a, 3);
  sf_error err = {0};
  SF_CHECK(t, sf_stag_checkpoint_write(path, &a.st.s, &err) == SF_OK);
  cube_run(t, &a, 3);
  cube_open(t, &b);
  SF_CHECK(t, sf_stag_checkpoint_read(path, &b.st.s, &err) == SF_OK);
  SF_CHECK_INT(t, b.st.s.step, 3);
  cube_run(t, &b, 3);
  const unsigned long long hu = sf_stag_field_hash(a.st.u), hp = sf_stag_field_hash(a.st.p);
  SF_CHECK(t, sf_stag_field_hash(b.st.u) == hu);
  SF_CHECK(t, sf_stag_field_hash(b.st.p) == hp);
  SF_CHECK(t, a.st.s.time == b.st.s.time);
  SF_CHECK(t, sf_stag_field_max_error(a.st.u, -1, NULL, NULL) > 0.01); /* the lid moved it */
  printf("  %d rank(s): resumed at step 3, step 6 equal bit for bit (u %016llx, p %016llx)\n",
         sf_parallel_size(), hu, hp);
  cube_close(&a);
  cube_close(&b);
  if (sf_parallel_rank() == 0) remove(path);
}

/* max |a - b| over a field, through the difference of two fields of one grid */
static double max_difference(sf_stag_field *a, const sf_stag_field *b) {
  sf_stag_field_axpby(a, 1.0, -1.0, b);
  const double d = sf_stag_field_max_error(a, -1, NULL, NULL);
  sf_stag_field_axpby(a, 1.0, 1.0, b);
  return d;
}

/* 6 steps of the cube; write, or compare with the file of another process. */
static void step_ranks_agree(sf_test *t) {
  const char *path = getenv("SF_STAG_CKPT"), *mode = getenv("SF_STAG_MODE");
  if (!path || !mode) {
    printf("  (SF_STAG_CKPT and SF_STAG_MODE not set: nothing to do)\n");
    return;
  }
  cube c = {0};
  cube_open(t, &c);
  cube_run(t, &c, 6);
  sf_error err = {0};
  if (strcmp(mode, "write") == 0) {
    SF_CHECK(t, sf_stag_checkpoint_write(path, &c.st.s, &err) == SF_OK);
    cube_close(&c);
    return;
  }
  state ref = {0};
  sf_stag_def def = {.dim = 3, .n = {12, 12, 12}, .hi = {1, 1, 1}};
  state_open(t, &ref, &def);
  SF_CHECK(t, sf_stag_checkpoint_read(path, &ref.s, &err) == SF_OK);
  const double umax = sf_stag_field_max_error(ref.u, -1, NULL, NULL);
  const double pmax = sf_stag_field_max_error(ref.p, -1, NULL, NULL);
  const double du = max_difference(c.st.u, ref.u), dp = max_difference(c.st.p, ref.p);
  printf("  %d rank(s) against the file: max |du| = %.3g (of %.3g), max |dp| = %.3g (of %.3g)\n",
         sf_parallel_size(), du, umax, dp, pmax);
  SF_CHECK(t, umax > 0.01 && pmax > 0.0);
  if (strcmp(mode, "bits") == 0) {
    SF_CHECK(t, du == 0.0);
    SF_CHECK(t, dp == 0.0);
  } else {
    /* each solve stops at a relative residual of 1e-12; the decompositions' different rounding
     * and Krylov paths leave differences of that order times the operators' conditioning
     * (measured: 1.3e-12 of max |u|, 1.8e-12 of max |p|, after 6 steps) */
    SF_CHECK(t, du <= 1e-10 * umax);
    SF_CHECK(t, dp <= 1e-10 * pmax);
  }
  state_close(&ref);
  cube_close(&c);
}

/* ---- parallel VTK: the pieces read back through the .pvti are the analytic fields ---------- */

/* u_d = 0.25 + (d + 1) x_d / 2 on the faces: the cell-centred component is exactly that at the
 * cell centre (the mean of two exactly representable values) */
static double linear_u(void *ctx, int dir, const double x[3]) {
  return dir < 0 ? 0.0 : 0.25 + (dir + 1) * 0.5 * x[dir];
}

static void vtk_pieces(sf_test *t, int dim) {
  sf_stag_def def = box();
  def.dim = dim;
  def.periodic[2] = false;
  state st = {0};
  state_open(t, &st, &def);
  sf_stag_field_set(st.u, linear_u, NULL);
  sf_stag_field_set(st.p, field_a, (void *)&SCALE[1]);
  sf_stag_field_set(st.vof, field_a, (void *)&SCALE[2]);
  char dir[64];
  snprintf(dir, sizeof dir, ".");
  char pvd_path[128], stem[64];
  snprintf(pvd_path, sizeof pvd_path, "stag_vtk_%dd_r%d.pvd", dim, sf_parallel_size());
  snprintf(stem, sizeof stem, "stag_vtk_%dd_r%d_000007", dim, sf_parallel_size());
  sf_error err = {0};
  sf_pvd *pvd = NULL;
  if (sf_parallel_rank() == 0) SF_CHECK(t, sf_pvd_open(&pvd, pvd_path, false, &err) == SF_OK);
  SF_CHECK(t, sf_stag_vtk_write(dir, stem, st.u, st.p, st.vof, 0.375, pvd, &err) == SF_OK);
  if (sf_parallel_rank() == 0) {
    sf_pvd_destroy(&pvd);
    SF_CHECK(t, sf_pvd_open(&pvd, pvd_path, true, &err) == SF_OK); /* the file as written */
    SF_CHECK_INT(t, sf_pvd_count(pvd), 1);
    SF_CHECK(t, sf_pvd_time(pvd, 0) == 0.375);
    char want[96];
    snprintf(want, sizeof want, "%s.pvti", stem);
    SF_CHECK(t, strcmp(sf_pvd_file(pvd, 0), want) == 0);
    sf_pvd_destroy(&pvd);
    sf_vtk_dataset *d = NULL;
    SF_CHECK(t, sf_vtk_read(want, &d, &err) == SF_OK);
    if (!d) fprintf(stderr, "  %s\n", err.message);
    const int ext[6] = {0, def.n[0], 0, def.n[1], 0, dim == 3 ? def.n[2] : 0};
    const sf_vtk_array *p = d ? sf_vtk_dataset_array(d, "pressure") : NULL;
    const sf_vtk_array *vof = d ? sf_vtk_dataset_array(d, "vof") : NULL;
    const sf_vtk_array *vel = d ? sf_vtk_dataset_array(d, "velocity") : NULL;
    SF_CHECK(t, p && vof && vel && vel->components == 3);
    long wrong = 0, cells = 0;
    if (p && vof && vel) {
      SF_CHECK(t, memcmp(d->extent, ext, sizeof ext) == 0);
      SF_CHECK(t, d->spacing[0] == 0.25 && d->origin[0] == 0.0);
      const int nz = dim == 3 ? def.n[2] : 1;
      for (int k = 0; k < nz; k++)
        for (int j = 0; j < def.n[1]; j++)
          for (int i = 0; i < def.n[0]; i++, cells++) {
            const double x[3] = {(i + 0.5) * 0.25, (j + 0.5) * 0.25,
                                 dim == 3 ? (k + 0.5) * 0.25 : 0};
            wrong += p->values[cells] != field_a((void *)&SCALE[1], -1, x);
            wrong += vof->values[cells] != field_a((void *)&SCALE[2], -1, x);
            for (int a = 0; a < 3; a++)
              wrong += vel->values[3 * cells + a] != (a < dim ? linear_u(NULL, a, x) : 0.0);
          }
      SF_CHECK_INT(t, p->ntuples, cells);
    }
    SF_CHECK_INT(t, wrong, 0);
    printf("  %dD on %d rank(s): %ld cells from the pieces of %s, every value exact\n", dim,
           sf_parallel_size(), cells, want);
    sf_vtk_dataset_destroy(&d);
  }
  state_close(&st);
}
static void vtk_pieces_read_back(sf_test *t) {
  vtk_pieces(t, 2);
  vtk_pieces(t, 3);
}

int main(int argc, char **argv) {
  sf_error err = {0};
  if (sf_parallel_init(NULL, &err) != SF_OK) {
    fprintf(stderr, "%s\n", err.message);
    return 1;
  }
  static const sf_test_entry tests[] = {
      SF_TEST_ENTRY(checkpoint_any_ranks),    SF_TEST_ENTRY(checkpoint_of_another_grid_is_refused),
      SF_TEST_ENTRY(resume_is_uninterrupted), SF_TEST_ENTRY(step_ranks_agree),
      SF_TEST_ENTRY(vtk_pieces_read_back),
  };
  const int code = sf_test_run(argc, argv, tests, sizeof tests / sizeof tests[0]);
  sf_parallel_finalize();
  return code;
}
