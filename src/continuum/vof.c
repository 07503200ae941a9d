/* vof.c — volume-of-fluid advection of the grain fraction f in 2D and 3D: the context, the ghost
 * layers, the reconstruction of every cell and the conservative direction-split scheme of
 * Weymouth & Yue (2010). The cell geometry (areas, volumes, normals) is in vof_plic.c.
 *
 * Advection (Weymouth & Yue 2010, J. Comput. Phys. 229, 2853, eqs. 7-10). Each step is one
 * one-dimensional sweep per direction: 2D x y on even steps, y x on odd ones; 3D x y z, y z x,
 * z x y in rotation. The sweep in direction d, with a = u_d dt / h on each face (CFL numbers),
 * is
 *     f_P <- f_P - (G_{P+1/2} - G_{P-1/2}) + c_P (a_{P+1/2} - a_{P-1/2})
 * where G = a F is the volume (in units of h^dim) swept through the face in dt: F is the fraction
 * of the donor cell's strip (2D) or slab (3D) of width |a| next to the face (upwind cell,
 * reconstructed from the current f) that lies on the grain side of its PLIC line or plane.
 * The cell-centred indicator c = [f > 1/2] is computed once at the start of the step and used
 * in all sweeps: the divergence terms then add up to c (div u) dt, which is zero for a
 * discretely divergence-free field, so sum f changes only by the boundary fluxes (the G
 * telescope along every line) — exact up to the round-off of the additions. Boundedness: in a
 * cell with c = 0 the update is the plain flux difference, and with |a| <= 1/2 its two outgoing
 * strips do not overlap, so it cannot lose more grains than it holds (f >= 0); a cell with
 * c = 1 evolves its light-fluid content 1 - f in the same way (f <= 1). The opposite bounds
 * (f <= 1 for c = 0, f >= 0 for c = 1) hold while at most one face of the cell carries inflow,
 * or the inflow CFL numbers of both sum to at most 1/2 (f <= 1/2 + inflow).
 *
 * One code for both dimensions: a sweep runs over the grid lines along d (2D: the rows or the
 * columns; 3D: the lines of the two transverse directions), with strides from the layout of
 * that direction; only the cell geometry differs (line or plane).
 *
 * Boundary faces: outflow takes the PLIC flux of the interior donor; inflow carries the side's
 * value (SF_VOF_BC_OUTFLOW, SF_VOF_BC_VALUE) or the ghost's f (SF_VOF_BC_SYMMETRIC); on periodic
 * sides the first face's flux is set equal to the last face's, so the pair cancels exactly. */
#include <math.h>
#include <omp.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "siloflow/assert.h"
#include "vof_internal.h"

/* Grids smaller than this (cells) run the sweeps on one thread: below it the cost of waking the
 * OpenMP team exceeds the work (measured: a 128 x 128 sweep is ~0.1 ms). */
#define SF_VOF_PARALLEL_CELLS 65536

/* ---------------------------------------------------------------- context */

sf_vof_def sf_vof_default_def(int nx, int ny, sf_real h) {
  sf_vof_def d;
  memset(&d, 0, sizeof d);
  d.nx = nx;
  d.ny = ny;
  d.nz = 1;
  d.h = h;
  for (int s = 0; s < SF_VOF_SIDES; s++) {
    d.bc[s].kind = SF_VOF_BC_SYMMETRIC;
    d.bc[s].value = 0.0;
  }
  d.max_cfl = 0.5;
  return d;
}

sf_vof_def sf_vof_default_def_3d(int nx, int ny, int nz, sf_real h) {
  sf_vof_def d = sf_vof_default_def(nx, ny, h);
  d.nz = nz;
  return d;
}

static const char *side_name(int s) {
  static const char *const names[SF_VOF_SIDES] = {"left", "right", "bottom",
                                                  "top",  "front", "back"};
  return names[s];
}

static sf_status check_def(const sf_vof_def *def, sf_error *err) {
  if (def->nx < 2 || def->ny < 2 || def->nx > (1 << 20) || def->ny > (1 << 20))
    return sf_error_set(err, SF_ERR_INPUT, "VOF grid %d x %d: need at least 2 cells each way",
                        def->nx, def->ny);
  if (def->nz < 1 || def->nz > (1 << 20))
    return sf_error_set(err, SF_ERR_INPUT,
                        "VOF grid nz = %d: must be 1 (a 2D field) or at least 2 (3D)", def->nz);
  if ((double)def->nx * def->ny * def->nz > 4e9)
    return sf_error_set(err, SF_ERR_INPUT, "VOF grid %d x %d x %d: more than 4e9 cells", def->nx,
                        def->ny, def->nz);
  if (!(def->h > 0) || !isfinite(def->h))
    return sf_error_set(err, SF_ERR_INPUT, "VOF cell size h = %g: must be positive", def->h);
  if (!(def->max_cfl > 0) || def->max_cfl > 1)
    return sf_error_set(err, SF_ERR_INPUT,
                        "VOF max_cfl = %g: must be in (0, 1] (0.5 keeps f within [0, 1])",
                        def->max_cfl);
  const int sides = def->nz > 1 ? 6 : 4;
  for (int s = 0; s < sides; s++) {
    const sf_vof_bc *bc = &def->bc[s];
    if (bc->kind < SF_VOF_BC_SYMMETRIC || bc->kind > SF_VOF_BC_HALO)
      return sf_error_set(err, SF_ERR_INPUT, "VOF %s boundary: unknown kind %d", side_name(s),
                          (int)bc->kind);
    if (!(bc->value >= 0 && bc->value <= 1))
      return sf_error_set(err, SF_ERR_INPUT, "VOF %s boundary value %g: must be in [0, 1]",
                          side_name(s), bc->value);
  }
  for (int s = 0; s < sides; s += 2) {
    bool p0 = def->bc[s].kind == SF_VOF_BC_PERIODIC, p1 = def->bc[s + 1].kind == SF_VOF_BC_PERIODIC;
    if (p0 != p1)
      return sf_error_set(err, SF_ERR_INPUT,
                          "VOF boundaries: %s is%s periodic but %s is%s; make both periodic or "
                          "neither",
                          side_name(s), p0 ? "" : " not", side_name(s + 1), p1 ? "" : " not");
  }
  return SF_OK;
}

/* Cells of the directions other than d (the number of grid lines along d). */
static size_t lines_of(const sf_vof *v, int d) {
  size_t n = 1;
  for (int e = 0; e < v->dim; e++)
    if (e != d) n *= (size_t)v->n[e];
  return n;
}

size_t sf_vof_face_count(const sf_vof *vof, int d) {
  SF_ASSERT(d >= 0 && d < vof->dim);
  return (size_t)(vof->n[d] + 1) * lines_of(vof, d);
}

sf_status sf_vof_create(const sf_vof_def *def, sf_arena *arena, sf_vof **out, sf_error *err) {
  SF_ASSERT(def != NULL && out != NULL);
  *out = NULL;
  sf_status st = check_def(def, err);
  if (st != SF_OK) return st;
  sf_vof tmp;
  memset(&tmp, 0, sizeof tmp);
  tmp.dim = def->nz > 1 ? 3 : 2;
  tmp.n[0] = def->nx;
  tmp.n[1] = def->ny;
  tmp.n[2] = def->nz;
  tmp.cells = (size_t)def->nx * (size_t)def->ny * (size_t)def->nz;
  size_t faces = 0, lines_max = 0, boundary = 0;
  for (int d = 0; d < tmp.dim; d++) {
    size_t lines = lines_of(&tmp, d);
    faces += (size_t)(tmp.n[d] + 1) * lines;
    boundary += 2 * lines;
    if (lines > lines_max) lines_max = lines;
  }
  size_t nreal = faces + boundary + lines_max;
  size_t bytes = sizeof(struct sf_vof) + 64 + nreal * sizeof(sf_real) + tmp.cells + 64;
  unsigned char *mem = arena ? sf_arena_alloc_zeroed(arena, bytes) : calloc(1, bytes);
  if (mem == NULL)
    return sf_error_set(err, SF_ERR_NOMEM, "VOF %d x %d x %d: cannot allocate %zu bytes", def->nx,
                        def->ny, def->nz, bytes);
  sf_vof *v = (sf_vof *)mem;
  *v = tmp;
  v->def = *def;
  v->threads = def->threads > 0 ? def->threads : omp_get_max_threads();
  v->owns_memory = arena == NULL;
  v->block = mem;
  v->sweeps_done = -1;
  const ptrdiff_t w = def->nx + 2 * SF_VOF_GHOSTS;
  v->fs[0] = 1;
  v->fs[1] = w;
  v->fs[2] = w * (def->ny + 2 * SF_VOF_GHOSTS);
  v->f0 = (size_t)(SF_VOF_GHOSTS * (v->fs[0] + v->fs[1] + (v->dim == 3 ? v->fs[2] : 0)));
  v->cell_volume = def->h * def->h;
  if (v->dim == 3) v->cell_volume *= def->h;
  /* Carve the arrays after the struct, the reals 64-byte aligned. */
  size_t off = (sizeof(struct sf_vof) + 63) / 64 * 64;
  size_t skip = (64 - (size_t)((uintptr_t)(mem + off) % 64)) % 64;
  sf_real *r = (sf_real *)(mem + off + skip);
  for (int d = 0; d < v->dim; d++) {
    v->flux[d] = r;
    r += (size_t)(v->n[d] + 1) * lines_of(v, d);
  }
  for (int d = 0; d < v->dim; d++)
    for (int e = 0; e < 2; e++) {
      v->out[2 * d + e] = r;
      r += lines_of(v, d);
    }
  v->line_dilation = r;
  r += lines_max;
  v->c = (unsigned char *)r;
  SF_ASSERT((unsigned char *)r + v->cells <= mem + bytes);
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

int sf_vof_dim(const sf_vof *vof) {
  return vof->dim;
}

size_t sf_vof_field_size(const sf_vof *vof) {
  size_t n = (size_t)(vof->def.nx + 2 * SF_VOF_GHOSTS) * (size_t)(vof->def.ny + 2 * SF_VOF_GHOSTS);
  return vof->dim == 3 ? n * (size_t)(vof->def.nz + 2 * SF_VOF_GHOSTS) : n;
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
    case SF_VOF_BC_HALO: /* never asked: the caller fills these ghosts */
      break;
  }
  return bc->value;
}

void sf_vof_fill_ghosts(const sf_vof *vof, sf_real *f) {
  const int G = SF_VOF_GHOSTS;
  /* Direction d fills the ghosts of the lines along d whose other coordinates run over the
   * interior, extended over the ghosts of the directions before d (already filled) and over
   * those of halo sides (filled by the caller): x ghosts of interior rows, y ghosts of whole
   * rows, z ghosts of whole planes. The ghosts of halo sides are left as they are. */
  for (int d = 0; d < vof->dim; d++) {
    const int n = vof->n[d];
    const ptrdiff_t sd = vof->fs[d];
    const sf_vof_bc *lo = &vof->def.bc[2 * d], *hi = &vof->def.bc[2 * d + 1];
    const bool fill_lo = lo->kind != SF_VOF_BC_HALO, fill_hi = hi->kind != SF_VOF_BC_HALO;
    if (!fill_lo && !fill_hi) continue;
    int from[SF_VOF_MAX_DIM] = {0, 0, 0}, to[SF_VOF_MAX_DIM] = {1, 1, 1};
    for (int e = 0; e < vof->dim; e++) {
      if (e == d) continue;
      bool before = e < d;
      from[e] = before || vof->def.bc[2 * e].kind == SF_VOF_BC_HALO ? -G : 0;
      to[e] = vof->n[e] + (before || vof->def.bc[2 * e + 1].kind == SF_VOF_BC_HALO ? G : 0);
    }
    for (int k = from[2]; k < to[2]; k++)
      for (int j = from[1]; j < to[1]; j++)
        for (int i = from[0]; i < to[0]; i++) {
          sf_real *line = f + sf_vof_cell(vof, i, j, k);
          for (int g = 1; g <= G; g++) {
            if (fill_lo) line[-g * sd] = ghost_value(lo, line, sd, n, g, true);
            if (fill_hi) line[(n - 1 + g) * sd] = ghost_value(hi, line, sd, n, g, false);
          }
        }
  }
}

/* ---------------------------------------------------------------- reconstruction */

/* PLIC lines or planes of all interior cells from f (ghosts filled). */
static void reconstruct_all(const sf_vof *vof, const sf_real *f, sf_real *const m[],
                            sf_real *alpha) {
  const int nx = vof->n[0], ny = vof->n[1], nz = vof->n[2], nrows = ny * nz;
  const size_t w = (size_t)vof->fs[1];
  const bool parallel = (long)vof->cells >= SF_VOF_PARALLEL_CELLS;
  const bool three = vof->dim == 3;
#pragma omp parallel for schedule(static) if (parallel) num_threads(vof->threads)
  for (int row = 0; row < nrows; row++) {
    const int j = row % ny, k = row / ny;
    for (int i = 0; i < nx; i++) {
      size_t kf = sf_vof_cell(vof, i, j, k), c = (size_t)row * (size_t)nx + (size_t)i;
      sf_real fc = f[kf];
      if (sf_vof_uniform(fc)) {
        for (int d = 0; d < vof->dim; d++) m[d][c] = 0.0;
        alpha[c] = fc >= 0.5 ? 1.0 : -1.0;
      } else if (!three) {
        sf_vof_mycs_2d(f, kf, w, &m[0][c], &m[1][c]);
        alpha[c] = sf_vof_plic_alpha(m[0][c], m[1][c], fc);
      } else {
        sf_real n[3];
        sf_vof_mycs_3d(f, kf, vof->fs, n);
        for (int d = 0; d < 3; d++) m[d][c] = n[d];
        alpha[c] = sf_vof_plane_alpha(n, fc);
      }
    }
  }
}

void sf_vof_reconstruct_nd(const sf_vof *vof, sf_real *f, sf_real *const m[], sf_real *alpha) {
  sf_vof_fill_ghosts(vof, f);
  reconstruct_all(vof, f, m, alpha);
}

void sf_vof_reconstruct(const sf_vof *vof, sf_real *f, sf_real *mx, sf_real *my, sf_real *alpha) {
  SF_ASSERT(vof->dim == 2);
  sf_real *const m[2] = {mx, my};
  sf_vof_reconstruct_nd(vof, f, m, alpha);
}

/* ---------------------------------------------------------------- advection */

/* The layout of one sweep direction d: cell p along the sweep; the lines along d are numbered
 * q = q2 n_t1 + q1 over the transverse directions t1, t2 (t2 has one cell in 2D). Strides into
 * the ghosted f, the indicator and the face arrays (velocity and flux share the layout). */
typedef struct sweep_layout {
  int d, t1, t2;
  int n_d, n_t1, n_lines;
  ptrdiff_t f_sd, f_st1, f_st2;          /* ghosted f */
  ptrdiff_t c_sd, c_st1, c_st2;          /* interior arrays (c) */
  ptrdiff_t face_sd, face_st1, face_st2; /* face arrays of direction d */
  const sf_vof_bc *bc_low, *bc_high;
  sf_real *out_low, *out_high; /* boundary outflow per line, volume */
} sweep_layout;

static sweep_layout layout_of(sf_vof *vof, int d) {
  /* 2D: x-sweeps run along the rows (t1 = y), y-sweeps along the columns (t1 = x); 3D adds z
   * (or y for the z-sweep) as t2. */
  const int t1 = d == 0 ? 1 : 0, t2 = d == 2 ? 1 : 2;
  ptrdiff_t cs[SF_VOF_MAX_DIM], fcs[SF_VOF_MAX_DIM];
  cs[0] = 1;
  fcs[0] = 1;
  for (int e = 1; e < SF_VOF_MAX_DIM; e++) {
    cs[e] = cs[e - 1] * vof->n[e - 1];
    fcs[e] = fcs[e - 1] * (vof->n[e - 1] + (e - 1 == d));
  }
  return (sweep_layout){.d = d,
                        .t1 = t1,
                        .t2 = t2,
                        .n_d = vof->n[d],
                        .n_t1 = vof->n[t1],
                        .n_lines = vof->n[t1] * vof->n[t2],
                        .f_sd = vof->fs[d],
                        .f_st1 = vof->fs[t1],
                        .f_st2 = vof->fs[t2],
                        .c_sd = cs[d],
                        .c_st1 = cs[t1],
                        .c_st2 = cs[t2],
                        .face_sd = fcs[d],
                        .face_st1 = fcs[t1],
                        .face_st2 = fcs[t2],
                        .bc_low = &vof->def.bc[2 * d],
                        .bc_high = &vof->def.bc[2 * d + 1],
                        .out_low = vof->out[2 * d],
                        .out_high = vof->out[2 * d + 1]};
}

/* Fraction of grains in the donor's strip (slab in 3D) of width |a| next to the face it
 * crosses: the strip is [1 - a, 1] along d for a > 0 (flow towards +d), [0, -a] for a < 0.
 * The donor (f at ghosted index kf, an interior cell or, on a halo side, a ghost) is
 * reconstructed here from f: its MYC normal and the exact alpha of its fraction. In the strip's
 * own unit coordinate xi (X_d = start + |a| xi) the line or plane reads
 * (m_d |a|) xi + m_t . X_t <= alpha - m_d start, so its fraction is again the exact area or
 * volume. Uniform donors give f itself. */
static sf_real donor_fraction(const sf_vof *vof, const sweep_layout *L, const sf_real *f, size_t kf,
                              sf_real a) {
  const sf_real fd = f[kf];
  if (sf_vof_uniform(fd)) return fd;
  const sf_real w = fabs(a), start = a > 0 ? 1.0 - w : 0.0;
  if (vof->dim == 2) {
    sf_real m[2];
    sf_vof_mycs_2d(f, kf, (size_t)vof->fs[1], &m[0], &m[1]);
    const sf_real alpha = sf_vof_plic_alpha(m[0], m[1], fd), m_d = m[L->d];
    return sf_vof_plic_area(m_d * w, m[L->t1], alpha - m_d * start);
  }
  sf_real m[3];
  sf_vof_mycs_3d(f, kf, vof->fs, m);
  const sf_real alpha = sf_vof_plane_alpha(m, fd), m_d = m[L->d];
  const sf_real strip[3] = {m_d * w, m[L->t1], m[L->t2]};
  return sf_vof_plane_volume(strip, alpha - m_d * start);
}

/* Fraction carried by inflow through a boundary face: the side's value, or the ghost's f. */
static sf_real inflow_fraction(const sf_vof_bc *bc, sf_real f_ghost) {
  if (bc->kind == SF_VOF_BC_OUTFLOW || bc->kind == SF_VOF_BC_VALUE) return bc->value;
  return f_ghost;
}

/* One sweep along direction d with CFL numbers a = vel dt / h on its faces; f has its ghosts
 * filled. Two passes: the fluxes of every face from the unchanged f (each donor reconstructed
 * from its own block), then the update of every cell; so a line's update never changes what
 * another line's donors see. */
static void sweep_direction(sf_vof *vof, sf_real *f, const sf_real *vel, sf_real dt, int d) {
  const sweep_layout L = layout_of(vof, d);
  const sf_real k = dt / vof->def.h, cell_volume = vof->cell_volume;
  const bool periodic = L.bc_low->kind == SF_VOF_BC_PERIODIC;
  const bool halo_low = L.bc_low->kind == SF_VOF_BC_HALO;
  const bool halo_high = L.bc_high->kind == SF_VOF_BC_HALO;
  sf_real *flux = vof->flux[d];
  const unsigned char *c = vof->c;
  const bool parallel = (long)L.n_d * L.n_lines >= SF_VOF_PARALLEL_CELLS;
#pragma omp parallel for schedule(static) if (parallel) num_threads(vof->threads)
  for (int q = 0; q < L.n_lines; q++) {
    const int q1 = q % L.n_t1, q2 = q / L.n_t1;
    const ptrdiff_t face0 = q1 * L.face_st1 + q2 * L.face_st2;
    const sf_real *vrow = vel + face0;
    sf_real *G = flux + face0;
    const size_t frow = vof->f0 + (size_t)(q1 * L.f_st1 + q2 * L.f_st2);
    /* Fluxes G (volume / h^dim, positive towards +d) on faces p = 0..n_d. */
    for (int p = 0; p <= L.n_d; p++) {
      sf_real a = vrow[p * L.face_sd] * k;
      int donor = a > 0 ? p - 1 : p;
      sf_real frac;
      bool low = donor < 0;
      if (a == 0) {
        frac = 0.0;
      } else if ((low || donor >= L.n_d) && !(low ? halo_low : halo_high)) {
        if (periodic) {
          donor = low ? L.n_d - 1 : 0;
          frac = donor_fraction(vof, &L, f, frow + (size_t)(donor * L.f_sd), a);
        } else {
          frac = inflow_fraction(low ? L.bc_low : L.bc_high, f[frow + donor * L.f_sd]);
        }
      } else { /* an interior donor, or the ghost of a halo side */
        frac = donor_fraction(vof, &L, f, (size_t)((ptrdiff_t)frow + donor * L.f_sd), a);
      }
      G[p * L.face_sd] = a * frac;
    }
    /* Periodic: the first face is the last one; its flux is the same number. */
    if (periodic) G[0] = G[L.n_d * L.face_sd];
  }
#pragma omp parallel for schedule(static) if (parallel) num_threads(vof->threads)
  for (int q = 0; q < L.n_lines; q++) {
    const int q1 = q % L.n_t1, q2 = q / L.n_t1;
    const ptrdiff_t face0 = q1 * L.face_st1 + q2 * L.face_st2;
    const sf_real *vrow = vel + face0, *G = flux + face0;
    sf_real *frow = f + vof->f0 + q1 * L.f_st1 + q2 * L.f_st2;
    const ptrdiff_t crow = q1 * L.c_st1 + q2 * L.c_st2;
    sf_real dil = 0.0;
    for (int p = 0; p < L.n_d; p++) {
      sf_real a_in = vrow[p * L.face_sd] * k, a_out = vrow[(p + 1) * L.face_sd] * k;
      sf_real div = c[crow + p * L.c_sd] ? a_out - a_in : 0.0;
      frow[p * L.f_sd] += -(G[(p + 1) * L.face_sd] - G[p * L.face_sd]) + div;
      dil += div;
    }
    vof->line_dilation[q] = dil;
    L.out_low[q] = -G[0] * cell_volume;
    L.out_high[q] = G[L.n_d * L.face_sd] * cell_volume;
  }
}

/* Largest |vel| over n values, NaN if any is not finite. (A maximum is exact in any order, so
 * the threaded reduction is deterministic.) */
static sf_real max_abs(const sf_real *vel, size_t n, int threads) {
  sf_real m = 0.0;
  int bad = 0;
  const bool parallel = n >= SF_VOF_PARALLEL_CELLS;
#pragma omp parallel for schedule(static) reduction(max                                 \
                                                    : m) reduction(|                    \
                                                                   : bad) if (parallel) \
    num_threads(threads)
  for (size_t i = 0; i < n; i++) {
    sf_real a = fabs(vel[i]);
    if (!isfinite(a)) { /* (no comparison with a NaN: it would trap in Debug builds) */
      bad = 1;
      continue;
    }
    if (a > m) m = a;
  }
  return bad ? NAN : m;
}

sf_real sf_vof_max_dt_nd(const sf_vof *vof, const sf_real *const vel[]) {
  sf_real umax = 0.0;
  for (int d = 0; d < vof->dim; d++) {
    const size_t n = sf_vof_face_count(vof, d);
    for (size_t i = 0; i < n; i++) umax = fmax(umax, fabs(vel[d][i]));
  }
  return umax > 0 ? vof->def.max_cfl * vof->def.h / umax : INFINITY;
}

sf_real sf_vof_max_dt(const sf_vof *vof, const sf_real *uf, const sf_real *vf) {
  SF_ASSERT(vof->dim == 2);
  const sf_real *const vel[2] = {uf, vf};
  return sf_vof_max_dt_nd(vof, vel);
}

int sf_vof_sweep_direction(const sf_vof *vof, long step_index, int s) {
  SF_ASSERT(s >= 0 && s < vof->dim);
  long r = step_index % vof->dim;
  if (r < 0) r += vof->dim;
  /* 2D: parity 0 -> x y, 1 -> y x. 3D: rotation x y z, y z x, z x y. */
  if (vof->dim == 2) return r == 0 ? s : 1 - s;
  return (int)((r + s) % 3);
}

sf_status sf_vof_step_begin(sf_vof *vof, const sf_real *f, const sf_real *const vel[], sf_real dt,
                            long step_index, sf_error *err) {
  SF_ASSERT(vof != NULL && f != NULL && vel != NULL);
  const sf_real h = vof->def.h;
  /* (fmax would drop a NaN: test each maximum.) */
  sf_real umax = 0.0;
  bool finite = isfinite(dt) && dt >= 0;
  for (int d = 0; d < vof->dim; d++) {
    SF_ASSERT(vel[d] != NULL);
    sf_real m = max_abs(vel[d], sf_vof_face_count(vof, d), vof->threads);
    if (isnan(m))
      finite = false;
    else if (m > umax)
      umax = m;
  }
  if (!finite)
    return sf_error_set(err, SF_ERR_NUMERIC,
                        "VOF advection: non-finite face velocity or time step (dt = %g)", dt);
  sf_real cfl = umax * dt / h;
  if (cfl > vof->def.max_cfl * (1.0 + 1e-12))
    return sf_error_set(err, SF_ERR_NUMERIC,
                        "VOF advection: CFL number %g exceeds %g (max |u| = %g, dt = %g, h = %g); "
                        "reduce the time step to at most %g",
                        cfl, vof->def.max_cfl, umax, dt, h, vof->def.max_cfl * h / umax);

  /* Weymouth & Yue's indicator, frozen over all sweeps. */
  const int nx = vof->n[0], nrows = vof->n[1] * vof->n[2];
  const bool parallel = (long)vof->cells >= SF_VOF_PARALLEL_CELLS;
#pragma omp parallel for schedule(static) if (parallel) num_threads(vof->threads)
  for (int row = 0; row < nrows; row++) {
    const sf_real *fr = f + sf_vof_cell(vof, 0, row % vof->n[1], row / vof->n[1]);
    unsigned char *cr = vof->c + (size_t)row * (size_t)nx;
    for (int i = 0; i < nx; i++) cr[i] = fr[i] > 0.5;
  }
  for (int d = 0; d < SF_VOF_MAX_DIM; d++) vof->vel[d] = d < vof->dim ? vel[d] : NULL;
  vof->dt = dt;
  vof->step_index = step_index;
  vof->dilation = 0.0;
  vof->sweeps_done = 0;
  return SF_OK;
}

void sf_vof_sweep(sf_vof *vof, sf_real *f, int s) {
  SF_ASSERT(vof->sweeps_done == s && s < vof->dim);
  const int d = sf_vof_sweep_direction(vof, vof->step_index, s);
  sweep_direction(vof, f, vof->vel[d], vof->dt, d);
  const int n_lines = (int)lines_of(vof, d);
  sf_real sum = 0.0;
  for (int q = 0; q < n_lines; q++) sum += vof->line_dilation[q];
  for (int e = 0; e < vof->dim; e++) sum *= vof->def.h; /* (sum h) h in 2D, as always */
  vof->dilation += sum;
  vof->sweeps_done++;
}

void sf_vof_step_end(sf_vof *vof, sf_vof_fluxes *fluxes) {
  SF_ASSERT(vof->sweeps_done == vof->dim);
  vof->sweeps_done = -1;
  for (int d = 0; d < SF_VOF_MAX_DIM; d++) vof->vel[d] = NULL;
  if (fluxes == NULL) return;
  sf_real out = 0.0;
  for (int d = 0; d < vof->dim; d++) {
    const size_t n = lines_of(vof, d);
    for (size_t q = 0; q < n; q++) out += vof->out[2 * d][q] + vof->out[2 * d + 1][q];
  }
  fluxes->left = vof->out[SF_VOF_LEFT];
  fluxes->right = vof->out[SF_VOF_RIGHT];
  fluxes->bottom = vof->out[SF_VOF_BOTTOM];
  fluxes->top = vof->out[SF_VOF_TOP];
  fluxes->front = vof->dim == 3 ? vof->out[SF_VOF_FRONT] : NULL;
  fluxes->back = vof->dim == 3 ? vof->out[SF_VOF_BACK] : NULL;
  fluxes->outflow = out;
  fluxes->dilation = vof->dilation;
}

sf_status sf_vof_advect_nd(sf_vof *vof, sf_real *f, const sf_real *const vel[], sf_real dt,
                           long step_index, sf_vof_fluxes *fluxes, sf_error *err) {
  sf_status st = sf_vof_step_begin(vof, f, vel, dt, step_index, err);
  if (st != SF_OK) return st;
  for (int s = 0; s < vof->dim; s++) {
    sf_vof_fill_ghosts(vof, f);
    sf_vof_sweep(vof, f, s);
  }
  sf_vof_fill_ghosts(vof, f);
  sf_vof_step_end(vof, fluxes);
  return SF_OK;
}

sf_status sf_vof_advect(sf_vof *vof, sf_real *f, const sf_real *uf, const sf_real *vf, sf_real dt,
                        long step_index, sf_vof_fluxes *fluxes, sf_error *err) {
  SF_ASSERT(vof != NULL && vof->dim == 2 && uf != NULL && vf != NULL);
  const sf_real *const vel[2] = {uf, vf};
  return sf_vof_advect_nd(vof, f, vel, dt, step_index, fluxes, err);
}
