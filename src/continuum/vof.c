/* vof.c — volume-of-fluid advection of the grain fraction f: PLIC reconstruction and the
 * conservative direction-split scheme of Weymouth & Yue (2010).
 *
 * Reconstruction. In a mixed cell (0 < f < 1) the interface is the line m . X = alpha in the
 * cell's unit square X in [0,1]^2, grains where m . X <= alpha, |m_x| + |m_y| = 1. The normal m
 * is the mixed Youngs-centred estimate (MYC) of Aulisa et al. (2007, J. Comput. Phys. 225, 2301),
 * the `mycs` of Basilisk: the centred (height-function) normal of the 3x3 block in the direction
 * closest to the interface normal, replaced by Youngs' gradient normal when that one is
 * steeper. The line constant alpha is the exact inverse of the cut area (Scardovelli & Zaleski
 * 2000, J. Comput. Phys. 164, 228): with m1 = min|m|, m2 = max|m| (reflected into the first
 * quadrant),
 *     A(a) = a^2 / (2 m1 m2)             0 <= a < m1
 *          = (a - m1/2) / m2             m1 <= a <= m2
 *          = 1 - (1 - a)^2 / (2 m1 m2)   m2 < a <= 1
 * and A(1 - a) = 1 - A(a), which inverts in closed form.
 *
 * Advection (Weymouth & Yue 2010, J. Comput. Phys. 229, 2853, eqs. 7-10). Each step is two
 * one-dimensional sweeps, x then y on even steps and y then x on odd ones. The sweep in
 * direction d, with a = u_d dt / h on each face (CFL numbers), is
 *     f_P <- f_P - (G_{P+1/2} - G_{P-1/2}) + c_P (a_{P+1/2} - a_{P-1/2})
 * where G = a F is the volume (in units of h^2) swept through the face in dt: F is the fraction
 * of the donor cell's strip of width |a| next to the face (upwind cell, reconstructed from the
 * current f) that lies on the grain side of its PLIC line. The cell-centred indicator
 * c = [f > 1/2] is computed once at the start of the step and used in both sweeps: the two
 * divergence terms then add up to c (div u) dt, which is zero for a discretely divergence-free
 * field, so sum f changes only by the boundary fluxes (the G telescope) — exact up to the
 * round-off of the additions. Boundedness: in a cell with c = 0 the update is the plain flux
 * difference, and with |a| <= 1/2 its two outgoing strips do not overlap, so it cannot lose
 * more grains than it holds (f >= 0); a cell with c = 1 evolves its light-fluid content 1 - f
 * in the same way (f <= 1). The opposite bounds (f <= 1 for c = 0, f >= 0 for c = 1) hold
 * while at most one face of the cell carries inflow, or the inflow CFL numbers of both sum
 * to at most 1/2 (f <= 1/2 + inflow).
 *
 * Boundary faces: outflow takes the PLIC flux of the interior donor; inflow carries the side's
 * value (SF_VOF_BC_OUTFLOW, SF_VOF_BC_VALUE) or the ghost's f (SF_VOF_BC_SYMMETRIC); on periodic
 * sides the first face's flux is set equal to the last face's, so the pair cancels exactly. */
#include "siloflow/vof.h"

#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/assert.h"

/* Cells within this of 0 or 1 are treated as uniform (no line); their fluxes are a f, which
 * keeps the scheme exactly conservative whatever the threshold. */
#define SF_VOF_UNIFORM_EPS 1e-12

/* Grids smaller than this (cells) run the sweeps on one thread: below it the cost of waking the
 * OpenMP team exceeds the work (measured: a 128 x 128 sweep is ~0.1 ms). */
#define SF_VOF_PARALLEL_CELLS 65536

struct sf_vof {
  sf_vof_def def;
  bool owns_memory; /* true: one malloc block starting at `block` */
  void *block;
  sf_real *mx, *my, *alpha; /* [nx ny] PLIC line of each cell in the current sweep */
  unsigned char *c;         /* [nx ny] indicator frozen over the step */
  sf_real *flux_x;          /* [(nx+1) ny] G on x-faces, indexed like uf */
  sf_real *flux_y;          /* [nx (ny+1)] G on y-faces, indexed like vf */
  sf_real *out_left, *out_right, *out_bottom, *out_top; /* areas of the last step */
  sf_real *row_dilation; /* [max(nx, ny)] per-row sums of c (a_out - a_in) */
  int threads;           /* resolved def.threads, >= 1 */
};

/* ---------------------------------------------------------------- PLIC geometry */

sf_real sf_vof_plic_area(sf_real mx, sf_real my, sf_real alpha) {
  /* Reflect into m >= 0: X -> 1 - X turns mx X <= ... into |mx| X' <= ... + |mx|. */
  if (mx < 0) {
    alpha -= mx;
    mx = -mx;
  }
  if (my < 0) {
    alpha -= my;
    my = -my;
  }
  sf_real s = mx + my;
  if (!(s > 0)) return alpha >= 0 ? 1.0 : 0.0;
  sf_real a = alpha / s;
  if (a <= 0) return 0.0;
  if (a >= 1) return 1.0;
  sf_real m1 = fmin(mx, my) / s, m2 = 1.0 - m1;
  if (a < m1) return a * a / (2.0 * m1 * m2);
  if (a <= m2) return (a - 0.5 * m1) / m2;
  sf_real b = 1.0 - a;
  return 1.0 - b * b / (2.0 * m1 * m2);
}

sf_real sf_vof_plic_alpha(sf_real mx, sf_real my, sf_real area) {
  sf_real ax = fabs(mx), ay = fabs(my), s = ax + ay;
  SF_ASSERT(s > 0);
  sf_real m1 = fmin(ax, ay) / s, m2 = 1.0 - m1;
  sf_real v = area < 0 ? 0.0 : (area > 1 ? 1.0 : area);
  bool upper = v > 0.5;
  if (upper) v = 1.0 - v;
  /* v in [0, 1/2]: the triangle while v < A(m1) = m1 / (2 m2), then the trapezoid. */
  sf_real a = v < 0.5 * m1 / m2 ? sqrt(2.0 * m1 * m2 * v) : v * m2 + 0.5 * m1;
  if (upper) a = 1.0 - a;
  return a * s + fmin(mx, 0.0) + fmin(my, 0.0);
}

/* MYC normal of the cell whose ghosted index is k (row length w), |mx| + |my| = 1, pointing
 * from high f to low f. After Basilisk's mycs() (Aulisa et al. 2007). */
static void mycs_normal(const sf_real *f, size_t k, size_t w, sf_real *nx_out, sf_real *ny_out) {
  const sf_real *r0 = f + k - w, *r1 = f + k, *r2 = f + k + w; /* rows below, at, above */
  sf_real c_t = r2[-1] + r2[0] + r2[1];
  sf_real c_b = r0[-1] + r0[0] + r0[1];
  sf_real c_r = r0[1] + r1[1] + r2[1];
  sf_real c_l = r0[-1] + r1[-1] + r2[-1];
  /* Centred candidates: sgn(my) Y = mx0 X + alpha, or sgn(mx) X = my0 Y + alpha. */
  sf_real mx0 = 0.5 * (c_l - c_r), my0 = 0.5 * (c_b - c_t);
  bool ix;
  if (fabs(mx0) <= fabs(my0)) {
    my0 = my0 > 0 ? 1.0 : -1.0;
    ix = true;
  } else {
    mx0 = mx0 > 0 ? 1.0 : -1.0;
    ix = false;
  }
  /* Youngs' normal (the 1e-30 avoids 0/0 in a uniform block). */
  sf_real mx1 = (r0[-1] + 2.0 * r1[-1] + r2[-1]) - (r0[1] + 2.0 * r1[1] + r2[1]) + 1e-30;
  sf_real my1 = (r0[-1] + 2.0 * r0[0] + r0[1]) - (r2[-1] + 2.0 * r2[0] + r2[1]) + 1e-30;
  if (ix) {
    if (fabs(mx1) / fabs(my1) > fabs(mx0)) {
      mx0 = mx1;
      my0 = my1;
    }
  } else {
    if (fabs(my1) / fabs(mx1) > fabs(my0)) {
      mx0 = mx1;
      my0 = my1;
    }
  }
  sf_real norm = fabs(mx0) + fabs(my0);
  *nx_out = mx0 / norm;
  *ny_out = my0 / norm;
}

bool sf_vof_cell_segment(sf_real mx, sf_real my, sf_real alpha, sf_real x0, sf_real y0, sf_real h,
                         sf_real seg[4]) {
  sf_real area = sf_vof_plic_area(mx, my, alpha);
  if (area <= 0 || area >= 1) return false;
  sf_real px[4], py[4];
  int n = 0;
  if (my != 0) {
    for (int e = 0; e < 2; e++) { /* edges X = 0, X = 1 */
      sf_real y = (alpha - mx * e) / my;
      if (y >= 0 && y <= 1) {
        px[n] = e;
        py[n] = y;
        n++;
      }
    }
  }
  if (mx != 0) {
    for (int e = 0; e < 2; e++) { /* edges Y = 0, Y = 1 */
      sf_real x = (alpha - my * e) / mx;
      if (x >= 0 && x <= 1) {
        px[n] = x;
        py[n] = e;
        n++;
      }
    }
  }
  if (n < 2) return false;
  /* A line through a corner is found twice: keep the pair farthest apart. */
  int best_a = 0, best_b = 1;
  sf_real best = -1;
  for (int a = 0; a < n; a++)
    for (int b = a + 1; b < n; b++) {
      sf_real d = (px[a] - px[b]) * (px[a] - px[b]) + (py[a] - py[b]) * (py[a] - py[b]);
      if (d > best) {
        best = d;
        best_a = a;
        best_b = b;
      }
    }
  seg[0] = x0 + h * px[best_a];
  seg[1] = y0 + h * py[best_a];
  seg[2] = x0 + h * px[best_b];
  seg[3] = y0 + h * py[best_b];
  return true;
}

/* ---------------------------------------------------------------- context */

sf_vof_def sf_vof_default_def(int nx, int ny, sf_real h) {
  sf_vof_def d;
  memset(&d, 0, sizeof d);
  d.nx = nx;
  d.ny = ny;
  d.h = h;
  for (int s = 0; s < SF_VOF_SIDES; s++) {
    d.bc[s].kind = SF_VOF_BC_SYMMETRIC;
    d.bc[s].value = 0.0;
  }
  d.max_cfl = 0.5;
  return d;
}

static const char *side_name(int s) {
  static const char *const names[SF_VOF_SIDES] = {"left", "right", "bottom", "top"};
  return names[s];
}

static sf_status check_def(const sf_vof_def *def, sf_error *err) {
  if (def->nx < 2 || def->ny < 2 || def->nx > (1 << 20) || def->ny > (1 << 20))
    return sf_error_set(err, SF_ERR_INPUT, "VOF grid %d x %d: need at least 2 cells each way",
                        def->nx, def->ny);
  if (!(def->h > 0) || !isfinite(def->h))
    return sf_error_set(err, SF_ERR_INPUT, "VOF cell size h = %g: must be positive", def->h);
  if (!(def->max_cfl > 0) || def->max_cfl > 1)
    return sf_error_set(err, SF_ERR_INPUT,
                        "VOF max_cfl = %g: must be in (0, 1] (0.5 keeps f within [0, 1])",
                        def->max_cfl);
  for (int s = 0; s < SF_VOF_SIDES; s++) {
    const sf_vof_bc *bc = &def->bc[s];
    if (bc->kind < SF_VOF_BC_SYMMETRIC || bc->kind > SF_VOF_BC_PERIODIC)
      return sf_error_set(err, SF_ERR_INPUT, "VOF %s boundary: unknown kind %d", side_name(s),
                          (int)bc->kind);
    if (!(bc->value >= 0 && bc->value <= 1))
      return sf_error_set(err, SF_ERR_INPUT, "VOF %s boundary value %g: must be in [0, 1]",
                          side_name(s), bc->value);
  }
  for (int s = 0; s < SF_VOF_SIDES; s += 2) {
    bool p0 = def->bc[s].kind == SF_VOF_BC_PERIODIC, p1 = def->bc[s + 1].kind == SF_VOF_BC_PERIODIC;
    if (p0 != p1)
      return sf_error_set(err, SF_ERR_INPUT,
                          "VOF boundaries: %s is%s periodic but %s is%s; make both periodic or "
                          "neither",
                          side_name(s), p0 ? "" : " not", side_name(s + 1), p1 ? "" : " not");
  }
  return SF_OK;
}

sf_status sf_vof_create(const sf_vof_def *def, sf_arena *arena, sf_vof **out, sf_error *err) {
  SF_ASSERT(def != NULL && out != NULL);
  *out = NULL;
  sf_status st = check_def(def, err);
  if (st != SF_OK) return st;
  size_t nx = (size_t)def->nx, ny = (size_t)def->ny, nmax = nx > ny ? nx : ny;
  size_t nreal = 3 * nx * ny + (nx + 1) * ny + nx * (ny + 1) + 2 * ny + 2 * nx + nmax;
  size_t bytes = sizeof(struct sf_vof) + 64 + nreal * sizeof(sf_real) + nx * ny + 64;
  unsigned char *mem = arena ? sf_arena_alloc_zeroed(arena, bytes) : calloc(1, bytes);
  if (mem == NULL)
    return sf_error_set(err, SF_ERR_NOMEM, "VOF %zu x %zu: cannot allocate %zu bytes", nx, ny,
                        bytes);
  sf_vof *v = (sf_vof *)mem;
  v->def = *def;
  v->threads = def->threads > 0 ? def->threads : omp_get_max_threads();
  v->owns_memory = arena == NULL;
  v->block = mem;
  /* Carve the arrays after the struct, the reals 64-byte aligned. */
  size_t off = (sizeof(struct sf_vof) + 63) / 64 * 64;
  size_t skip = (64 - (size_t)((uintptr_t)(mem + off) % 64)) % 64;
  sf_real *r = (sf_real *)(mem + off + skip);
  v->mx = r;
  r += nx * ny;
  v->my = r;
  r += nx * ny;
  v->alpha = r;
  r += nx * ny;
  v->flux_x = r;
  r += (nx + 1) * ny;
  v->flux_y = r;
  r += nx * (ny + 1);
  v->out_left = r;
  r += ny;
  v->out_right = r;
  r += ny;
  v->out_bottom = r;
  r += nx;
  v->out_top = r;
  r += nx;
  v->row_dilation = r;
  r += nmax;
  v->c = (unsigned char *)r;
  SF_ASSERT((unsigned char *)r + nx * ny <= mem + bytes);
  *out = v;
  return SF_OK;
}

void sf_vof_destroy(sf_vof **vof) {
  if (vof == NULL || *vof == NULL) return;
  if ((*vof)->owns_memory) free((*vof)->block);
  *vof = NULL;
}

const sf_vof_def *sf_vof_get_def(const sf_vof *vof) {
  return &vof->def;
}

size_t sf_vof_field_size(const sf_vof *vof) {
  return (size_t)(vof->def.nx + 2 * SF_VOF_GHOSTS) * (size_t)(vof->def.ny + 2 * SF_VOF_GHOSTS);
}

/* ---------------------------------------------------------------- ghosts */

/* Value of ghost layer g (1 or 2) beyond the low (low = true) or high end of a line of n cells
 * whose cell p is at line[p * stride]. */
static sf_real ghost_value(const sf_vof_bc *bc, const sf_real *line, ptrdiff_t stride, int n, int g,
                           bool low) {
  switch (bc->kind) {
    case SF_VOF_BC_SYMMETRIC:
      return low ? line[(g - 1) * stride] : line[(n - g) * stride];
    case SF_VOF_BC_OUTFLOW:
      return low ? line[0] : line[(n - 1) * stride];
    case SF_VOF_BC_VALUE:
      return bc->value;
    case SF_VOF_BC_PERIODIC:
      return low ? line[(n - g) * stride] : line[(g - 1) * stride];
  }
  return bc->value;
}

void sf_vof_fill_ghosts(const sf_vof *vof, sf_real *f) {
  const int nx = vof->def.nx, ny = vof->def.ny;
  const ptrdiff_t w = nx + 2 * SF_VOF_GHOSTS;
  /* x ghosts of the interior rows, then y ghosts of whole rows (which fills the corners). */
  for (int j = 0; j < ny; j++) {
    sf_real *line = f + sf_vof_index(nx, 0, j);
    for (int g = 1; g <= SF_VOF_GHOSTS; g++) {
      line[-g] = ghost_value(&vof->def.bc[SF_VOF_LEFT], line, 1, nx, g, true);
      line[nx - 1 + g] = ghost_value(&vof->def.bc[SF_VOF_RIGHT], line, 1, nx, g, false);
    }
  }
  for (int i = -SF_VOF_GHOSTS; i < nx + SF_VOF_GHOSTS; i++) {
    sf_real *line = f + sf_vof_index(nx, i, 0);
    for (int g = 1; g <= SF_VOF_GHOSTS; g++) {
      line[-g * w] = ghost_value(&vof->def.bc[SF_VOF_BOTTOM], line, w, ny, g, true);
      line[(ny - 1 + g) * w] = ghost_value(&vof->def.bc[SF_VOF_TOP], line, w, ny, g, false);
    }
  }
}

/* ---------------------------------------------------------------- reconstruction */

/* PLIC lines of all interior cells from f (ghosts filled). */
static void reconstruct_all(const sf_vof *vof, const sf_real *f, sf_real *mx, sf_real *my,
                            sf_real *alpha) {
  const int nx = vof->def.nx, ny = vof->def.ny;
  const size_t w = (size_t)nx + 2 * SF_VOF_GHOSTS;
  const bool parallel = (long)nx * ny >= SF_VOF_PARALLEL_CELLS;
#pragma omp parallel for schedule(static) if (parallel) num_threads(vof->threads)
  for (int j = 0; j < ny; j++) {
    for (int i = 0; i < nx; i++) {
      size_t k = sf_vof_index(nx, i, j), c = (size_t)j * (size_t)nx + (size_t)i;
      sf_real fc = f[k];
      if (fc <= SF_VOF_UNIFORM_EPS || fc >= 1.0 - SF_VOF_UNIFORM_EPS) {
        mx[c] = 0.0;
        my[c] = 0.0;
        alpha[c] = fc >= 0.5 ? 1.0 : -1.0;
      } else {
        mycs_normal(f, k, w, &mx[c], &my[c]);
        alpha[c] = sf_vof_plic_alpha(mx[c], my[c], fc);
      }
    }
  }
}

void sf_vof_reconstruct(const sf_vof *vof, sf_real *f, sf_real *mx, sf_real *my, sf_real *alpha) {
  sf_vof_fill_ghosts(vof, f);
  reconstruct_all(vof, f, mx, my, alpha);
}

/* ---------------------------------------------------------------- advection */

/* Fraction of grains in the donor's strip of width |a| next to the face it crosses: the strip
 * is [1 - a, 1] along d for a > 0 (flow towards +d), [0, -a] for a < 0. m_d, m_t: the normal's
 * components along and across d. Uniform donors give f itself. */
static sf_real strip_fraction(sf_real fd, sf_real m_d, sf_real m_t, sf_real alpha, sf_real a) {
  if (fd <= SF_VOF_UNIFORM_EPS || fd >= 1.0 - SF_VOF_UNIFORM_EPS) return fd;
  sf_real w = fabs(a), start = a > 0 ? 1.0 - w : 0.0;
  /* In the strip's own unit coordinate xi (X = start + w xi) the line reads
   * (m_d w) xi + m_t Y <= alpha - m_d start. */
  return sf_vof_plic_area(m_d * w, m_t, alpha - m_d * start);
}

/* The layout of one sweep direction: cell p along the sweep, q across; strides into the
 * ghosted f, the interior arrays and the face arrays (velocity and flux share the layout). */
typedef struct sweep_layout {
  int n_d, n_t;
  ptrdiff_t f_sd, f_st;       /* ghosted f */
  ptrdiff_t c_sd, c_st;       /* interior arrays (mx, my, alpha, c) */
  ptrdiff_t face_sd, face_st; /* face arrays */
  const sf_real *m_d, *m_t;   /* normal components along and across the sweep */
  const sf_vof_bc *bc_low, *bc_high;
  sf_real *out_low, *out_high; /* boundary outflow per q, area */
} sweep_layout;

static sweep_layout layout_of(sf_vof *vof, int d) {
  const int nx = vof->def.nx, ny = vof->def.ny;
  const ptrdiff_t w = nx + 2 * SF_VOF_GHOSTS;
  if (d == 0)
    return (sweep_layout){.n_d = nx,
                          .n_t = ny,
                          .f_sd = 1,
                          .f_st = w,
                          .c_sd = 1,
                          .c_st = nx,
                          .face_sd = 1,
                          .face_st = nx + 1,
                          .m_d = vof->mx,
                          .m_t = vof->my,
                          .bc_low = &vof->def.bc[SF_VOF_LEFT],
                          .bc_high = &vof->def.bc[SF_VOF_RIGHT],
                          .out_low = vof->out_left,
                          .out_high = vof->out_right};
  return (sweep_layout){.n_d = ny,
                        .n_t = nx,
                        .f_sd = w,
                        .f_st = 1,
                        .c_sd = nx,
                        .c_st = 1,
                        .face_sd = nx,
                        .face_st = 1,
                        .m_d = vof->my,
                        .m_t = vof->mx,
                        .bc_low = &vof->def.bc[SF_VOF_BOTTOM],
                        .bc_high = &vof->def.bc[SF_VOF_TOP],
                        .out_low = vof->out_bottom,
                        .out_high = vof->out_top};
}

/* Fraction carried by inflow through a boundary face: the side's value, or the ghost's f. */
static sf_real inflow_fraction(const sf_vof_bc *bc, sf_real f_ghost) {
  if (bc->kind == SF_VOF_BC_OUTFLOW || bc->kind == SF_VOF_BC_VALUE) return bc->value;
  return f_ghost;
}

/* One sweep along direction d (0: x, 1: y) with CFL numbers a = vel dt / h on its faces. f has
 * its ghosts filled and the PLIC lines of its interior in vof->mx/my/alpha. */
static void sweep(sf_vof *vof, sf_real *f, const sf_real *vel, sf_real dt, int d) {
  const sweep_layout L = layout_of(vof, d);
  const sf_real h = vof->def.h, h2 = h * h, k = dt / h;
  const size_t f0 = sf_vof_index(vof->def.nx, 0, 0);
  const bool periodic = L.bc_low->kind == SF_VOF_BC_PERIODIC;
  sf_real *flux = d == 0 ? vof->flux_x : vof->flux_y;
  const sf_real *alpha = vof->alpha;
  const unsigned char *c = vof->c;
  const bool parallel = (long)L.n_d * L.n_t >= SF_VOF_PARALLEL_CELLS;
#pragma omp parallel for schedule(static) if (parallel) num_threads(vof->threads)
  for (int q = 0; q < L.n_t; q++) {
    const sf_real *vrow = vel + q * L.face_st;
    sf_real *G = flux + q * L.face_st;
    sf_real *frow = f + f0 + q * L.f_st;
    const ptrdiff_t crow = q * L.c_st;
    /* Fluxes G (volume / h^2, positive towards +d) on faces p = 0..n_d. */
    for (int p = 0; p <= L.n_d; p++) {
      sf_real a = vrow[p * L.face_sd] * k;
      int donor = a > 0 ? p - 1 : p;
      sf_real frac;
      if (a == 0) {
        frac = 0.0;
      } else if (donor < 0 || donor >= L.n_d) {
        if (periodic) {
          donor = donor < 0 ? L.n_d - 1 : 0;
          ptrdiff_t cd = crow + donor * L.c_sd;
          frac = strip_fraction(frow[donor * L.f_sd], L.m_d[cd], L.m_t[cd], alpha[cd], a);
        } else {
          bool low = donor < 0;
          frac = inflow_fraction(low ? L.bc_low : L.bc_high, frow[donor * L.f_sd]);
        }
      } else {
        ptrdiff_t cd = crow + donor * L.c_sd;
        frac = strip_fraction(frow[donor * L.f_sd], L.m_d[cd], L.m_t[cd], alpha[cd], a);
      }
      G[p * L.face_sd] = a * frac;
    }
    /* Periodic: the first face is the last one; its flux is the same number. */
    if (periodic) G[0] = G[L.n_d * L.face_sd];
    sf_real dil = 0.0;
    for (int p = 0; p < L.n_d; p++) {
      sf_real a_in = vrow[p * L.face_sd] * k, a_out = vrow[(p + 1) * L.face_sd] * k;
      sf_real div = c[crow + p * L.c_sd] ? a_out - a_in : 0.0;
      frow[p * L.f_sd] += -(G[(p + 1) * L.face_sd] - G[p * L.face_sd]) + div;
      dil += div;
    }
    vof->row_dilation[q] = dil;
    L.out_low[q] = -G[0] * h2;
    L.out_high[q] = G[L.n_d * L.face_sd] * h2;
  }
}

sf_real sf_vof_max_dt(const sf_vof *vof, const sf_real *uf, const sf_real *vf) {
  const int nx = vof->def.nx, ny = vof->def.ny;
  sf_real umax = 0.0;
  for (size_t n = 0; n < (size_t)(nx + 1) * (size_t)ny; n++) umax = fmax(umax, fabs(uf[n]));
  for (size_t n = 0; n < (size_t)nx * (size_t)(ny + 1); n++) umax = fmax(umax, fabs(vf[n]));
  return umax > 0 ? vof->def.max_cfl * vof->def.h / umax : INFINITY;
}

/* Largest |vel| over n values, NaN if any is not finite. */
static sf_real max_abs(const sf_real *vel, size_t n) {
  sf_real m = 0.0;
  for (size_t i = 0; i < n; i++) {
    if (!isfinite(vel[i])) return NAN;
    m = fmax(m, fabs(vel[i]));
  }
  return m;
}

sf_status sf_vof_advect(sf_vof *vof, sf_real *f, const sf_real *uf, const sf_real *vf, sf_real dt,
                        long step_index, sf_vof_fluxes *fluxes, sf_error *err) {
  SF_ASSERT(vof != NULL && f != NULL && uf != NULL && vf != NULL);
  const int nx = vof->def.nx, ny = vof->def.ny;
  const sf_real h = vof->def.h;
  /* (fmax would drop a NaN: test each maximum.) */
  sf_real umax_x = max_abs(uf, (size_t)(nx + 1) * (size_t)ny);
  sf_real umax_y = max_abs(vf, (size_t)nx * (size_t)(ny + 1));
  if (isnan(umax_x) || isnan(umax_y) || !isfinite(dt) || dt < 0)
    return sf_error_set(err, SF_ERR_NUMERIC,
                        "VOF advection: non-finite face velocity or time step (dt = %g)", dt);
  sf_real umax = umax_x > umax_y ? umax_x : umax_y;
  sf_real cfl = umax * dt / h;
  if (cfl > vof->def.max_cfl * (1.0 + 1e-12))
    return sf_error_set(err, SF_ERR_NUMERIC,
                        "VOF advection: CFL number %g exceeds %g (max |u| = %g, dt = %g, h = %g); "
                        "reduce the time step to at most %g",
                        cfl, vof->def.max_cfl, umax, dt, h, vof->def.max_cfl * h / umax);

  /* Weymouth & Yue's indicator, frozen over both sweeps. */
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++)
      vof->c[(size_t)j * (size_t)nx + (size_t)i] = f[sf_vof_index(nx, i, j)] > 0.5;

  sf_real dilation = 0.0;
  const int order[2][2] = {{0, 1}, {1, 0}};
  const int *dirs = order[step_index % 2 == 0 ? 0 : 1];
  for (int s = 0; s < 2; s++) {
    int d = dirs[s];
    sf_vof_fill_ghosts(vof, f);
    reconstruct_all(vof, f, vof->mx, vof->my, vof->alpha);
    sweep(vof, f, d == 0 ? uf : vf, dt, d);
    int n_rows = d == 0 ? ny : nx;
    sf_real sum = 0.0;
    for (int q = 0; q < n_rows; q++) sum += vof->row_dilation[q];
    dilation += sum * h * h;
  }
  sf_vof_fill_ghosts(vof, f);

  if (fluxes != NULL) {
    sf_real out = 0.0;
    for (int j = 0; j < ny; j++) out += vof->out_left[j] + vof->out_right[j];
    for (int i = 0; i < nx; i++) out += vof->out_bottom[i] + vof->out_top[i];
    fluxes->left = vof->out_left;
    fluxes->right = vof->out_right;
    fluxes->bottom = vof->out_bottom;
    fluxes->top = vof->out_top;
    fluxes->outflow = out;
    fluxes->dilation = dilation;
  }
  return SF_OK;
}

/* ---------------------------------------------------------------- diagnostics */

sf_real sf_vof_volume(const sf_vof *vof, const sf_real *f) {
  const int nx = vof->def.nx, ny = vof->def.ny;
  sf_real total = 0.0;
  for (int j = 0; j < ny; j++) {
    const sf_real *row = f + sf_vof_index(nx, 0, j);
    sf_real s = 0.0;
    for (int i = 0; i < nx; i++) s += row[i];
    total += s;
  }
  return total * vof->def.h * vof->def.h;
}

void sf_vof_range(const sf_vof *vof, const sf_real *f, sf_real *f_min, sf_real *f_max) {
  const int nx = vof->def.nx, ny = vof->def.ny;
  sf_real lo = INFINITY, hi = -INFINITY;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      sf_real v = f[sf_vof_index(nx, i, j)];
      lo = fmin(lo, v);
      hi = fmax(hi, v);
    }
  if (f_min) *f_min = lo;
  if (f_max) *f_max = hi;
}

void sf_vof_surface_height(const sf_vof *vof, const sf_real *f, sf_real *height) {
  const int nx = vof->def.nx, ny = vof->def.ny;
  const sf_real h = vof->def.h, tol = SF_VOF_UNIFORM_EPS;
  for (int i = 0; i < nx; i++) {
    int full = ny - 1; /* topmost full cell of the column */
    while (full >= 0 && f[sf_vof_index(nx, i, full)] < 1.0 - tol) full--;
    sf_real sum = 0.0;
    if (full < 0) { /* no full cell: a film or nothing */
      for (int j = 0; j < ny; j++) sum += f[sf_vof_index(nx, i, j)];
      height[i] = h * sum;
      continue;
    }
    /* The mixed cells stacked on it, up to the first empty one. */
    for (int j = full + 1; j < ny && f[sf_vof_index(nx, i, j)] > tol; j++)
      sum += f[sf_vof_index(nx, i, j)];
    height[i] = h * ((full + 1) + sum);
  }
}

/* ---------------------------------------------------------------- initialisation */

void sf_vof_init_half_plane(const sf_vof *vof, sf_real *f, sf_real a, sf_real b, sf_real c) {
  SF_ASSERT(a != 0 || b != 0);
  const int nx = vof->def.nx, ny = vof->def.ny;
  const sf_real h = vof->def.h;
  /* a x + b y <= c with x = h (i + X), y = h (j + Y): (a h) X + (b h) Y <= c - a h i - b h j. */
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++)
      f[sf_vof_index(nx, i, j)] = sf_vof_plic_area(a * h, b * h, c - a * h * i - b * h * j);
  sf_vof_fill_ghosts(vof, f);
}

void sf_vof_init_implicit(const sf_vof *vof, sf_real *f,
                          sf_real (*phi)(sf_real x, sf_real y, void *user), void *user, int samples,
                          sf_real lipschitz) {
  SF_ASSERT(phi != NULL && samples >= 1);
  const int nx = vof->def.nx, ny = vof->def.ny;
  const sf_real h = vof->def.h;
  /* Every point of a cell is within h / sqrt(2) of its centre. */
  const sf_real reach = lipschitz > 0 ? lipschitz * h * sqrt(0.5) : INFINITY;
  for (int j = 0; j < ny; j++)
    for (int i = 0; i < nx; i++) {
      sf_real centre = phi((i + 0.5) * h, (j + 0.5) * h, user);
      sf_real value;
      if (fabs(centre) > reach) {
        value = centre < 0 ? 1.0 : 0.0;
      } else {
        int inside = 0;
        for (int sj = 0; sj < samples; sj++)
          for (int si = 0; si < samples; si++) {
            sf_real x = (i + (si + 0.5) / samples) * h, y = (j + (sj + 0.5) / samples) * h;
            inside += phi(x, y, user) < 0;
          }
        value = (sf_real)inside / ((sf_real)samples * samples);
      }
      f[sf_vof_index(nx, i, j)] = value;
    }
  sf_vof_fill_ghosts(vof, f);
}
