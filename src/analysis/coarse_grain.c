/* coarse_grain.c — cell averages of a disk packing: exact disk–cell areas, branch vectors
 * split by length, the fields and the free surface (coarse_grain.h).
 *
 * Disk–rectangle area. With the disk centred at the origin, G(a, b) = area of the disk in the
 * quadrant {x <= a, y <= b}; the area in [xa, xb] x [ya, yb] is
 * G(xb, yb) - G(xa, yb) - G(xb, ya) + G(xa, ya). G integrates the vertical extent of the disk
 * below y = b over x <= a with the primitive P(x) = (x s + R^2 asin(x / R)) / 2 of
 * s(x) = sqrt(R^2 - x^2): for b >= 0 the extent is s + min(b, s) (min = b for |x| < c,
 * c = sqrt(R^2 - b^2)), for b < 0 it is s + b on |x| < c and 0 outside. Summed over the cells
 * that cover a disk the four-term differences telescope to G(R, R) = pi R^2, so the disk's
 * area is conserved to round-off.
 *
 * Branch vectors are walked through the cells they cross (Amanatides–Woo traversal): each
 * cell receives the fraction of the segment's parameter interval inside it. */
#include "siloflow/coarse_grain.h"

#include <math.h>
#include <stdbool.h>
#include <string.h>

static const double cg_pi = 3.14159265358979323846;

/* sqrt(R^2 - x^2) for |x| <= R, without the cancellation of R^2 - x^2 near |x| = R (R - |x|
 * is exact there): a disk that touches a cell face to a few ulps otherwise loses ~1e-9 of its
 * area. */
static double half_chord(double x, double R) {
  const double ax = fabs(x);
  return ax >= R ? 0.0 : sqrt((R - ax) * (R + ax));
}

/* P(x) = int_0^x sqrt(R^2 - t^2) dt = (x s + R^2 asin(x / R)) / 2 for x in [-R, R], the angle
 * as atan2(x, s) (asin(x / R) loses half its digits near |x| = R). */
static double prim(double x, double R) {
  const double s = half_chord(x, R);
  return 0.5 * (x * s + R * R * atan2(x, s));
}

/* G(a, b): area of the disk of radius R centred at 0 with x <= a and y <= b. */
static double quadrant_area(double a, double b, double R) {
  if (a <= -R || b <= -R) return 0.0;
  if (a > R) a = R;
  const double p_lo = prim(-R, R);
  if (b >= R) return 2.0 * (prim(a, R) - p_lo);
  const double c = half_chord(b, R);
  if (b >= 0.0) {
    /* s over [-R, a], plus min(b, s): s outside [-c, c], b inside */
    double area = prim(a, R) - p_lo;
    area += prim(fmin(a, -c), R) - p_lo;
    if (a > -c) area += b * (fmin(a, c) + c);
    if (a > c) area += prim(a, R) - prim(c, R);
    return area;
  }
  if (a <= -c) return 0.0;
  const double e = fmin(a, c);
  return prim(e, R) - prim(-c, R) + b * (e + c);
}

double sf_cg_disk_rect_area(double xc, double yc, double r, double xa, double xb, double ya,
                            double yb) {
  if (!(r > 0.0) || xb <= xa || yb <= ya) return 0.0;
  /* relative to the centre, clipped to the disk's box (infinite bounds become +-r) */
  double a0 = fmax(xa - xc, -r), a1 = fmin(xb - xc, r);
  double b0 = fmax(ya - yc, -r), b1 = fmin(yb - yc, r);
  if (a1 <= a0 || b1 <= b0) return 0.0;
  double area = quadrant_area(a1, b1, r) - quadrant_area(a0, b1, r) - quadrant_area(a1, b0, r) +
                quadrant_area(a0, b0, r);
  return area > 0.0 ? area : 0.0;
}

static int cell_floor(double x, double x0, double h) {
  double q = floor((x - x0) / h);
  return q < -1e9 ? -1000000000 : q > 1e9 ? 1000000000 : (int)q;
}

enum { NODES_MAX = 12 }; /* a disk spanning up to 11 x 11 cells uses a table of corners */

/* Adds one disk's share of its area, momentum and second moments to cell (i, j). */
static void add_share(const sf_cg_grid *g, int i, int j, double area, double disk, double m,
                      double vx, double vy, double *out) {
  if (area <= 0.0) return;
  const double wm = m * (area / disk);
  double *o = out + (size_t)SF_CG_WIDTH * ((size_t)j * g->nx + i);
  o[0] += area;
  o[1] += wm * vx;
  o[2] += wm * vy;
  o[3] += wm * vx * vx;
  o[4] += wm * vx * vy;
  o[5] += wm * vy * vy;
}

/* Adds the disks' areas and momenta. The quadrant areas G are evaluated once per cell corner
 * of a disk (16 for a disk inside 3 x 3 cells) and combined per cell; a disk wider than the
 * table (cells much smaller than the disks) is done cell by cell. */
static void add_disks(const sf_cg_grid *g, const sf_dem_bodies *b, double *out) {
  double G[NODES_MAX][NODES_MAX];
  for (int k = 0; k < b->n; k++) {
    const double r = b->r[k], xc = b->x[k], yc = b->y[k];
    int i0 = cell_floor(xc - r, g->x0, g->dx), i1 = cell_floor(xc + r, g->x0, g->dx);
    int j0 = cell_floor(yc - r, g->y0, g->dy), j1 = cell_floor(yc + r, g->y0, g->dy);
    if (i1 < 0 || j1 < 0 || i0 >= g->nx || j0 >= g->ny) continue;
    i0 = i0 < 0 ? 0 : i0;
    j0 = j0 < 0 ? 0 : j0;
    i1 = i1 >= g->nx ? g->nx - 1 : i1;
    j1 = j1 >= g->ny ? g->ny - 1 : j1;
    const double disk = cg_pi * r * r, m = b->m[k], vx = b->vx[k], vy = b->vy[k];
    if (i1 - i0 + 2 > NODES_MAX || j1 - j0 + 2 > NODES_MAX) {
      for (int j = j0; j <= j1; j++) {
        const double ya = g->y0 + j * g->dy;
        for (int i = i0; i <= i1; i++) {
          const double xa = g->x0 + i * g->dx;
          add_share(g, i, j, sf_cg_disk_rect_area(xc, yc, r, xa, xa + g->dx, ya, ya + g->dy), disk,
                    m, vx, vy, out);
        }
      }
      continue;
    }
    /* corners relative to the centre, clipped to the disk's box as sf_cg_disk_rect_area does */
    for (int j = j0; j <= j1 + 1; j++) {
      const double bq = fmin(fmax(g->y0 + j * g->dy - yc, -r), r);
      for (int i = i0; i <= i1 + 1; i++) {
        const double aq = fmin(fmax(g->x0 + i * g->dx - xc, -r), r);
        G[j - j0][i - i0] = quadrant_area(aq, bq, r);
      }
    }
    for (int j = j0; j <= j1; j++)
      for (int i = i0; i <= i1; i++) {
        const int p = i - i0, q = j - j0;
        const double area = G[q + 1][p + 1] - G[q + 1][p] - G[q][p + 1] + G[q][p];
        add_share(g, i, j, area, disk, m, vx, vy, out);
      }
  }
}

/* Adds the moment (mxx, mxy, myy) of one contact along the segment P -> Q, each cell the
 * fraction of the segment inside it. */
static void add_segment(const sf_cg_grid *g, double px, double py, double qx, double qy,
                        const double m[3], double *out) {
  const double ex = qx - px, ey = qy - py;
  int i = cell_floor(px, g->x0, g->dx), j = cell_floor(py, g->y0, g->dy);
  const int i_end = cell_floor(qx, g->x0, g->dx), j_end = cell_floor(qy, g->y0, g->dy);
  const int si = ex > 0.0 ? 1 : -1, sj = ey > 0.0 ? 1 : -1;
  /* parameter s in [0, 1] of the next vertical and horizontal cell faces */
  double tx = INFINITY, ty = INFINITY, dtx = INFINITY, dty = INFINITY;
  if (ex != 0.0) {
    double face = g->x0 + (i + (ex > 0.0 ? 1 : 0)) * g->dx;
    tx = (face - px) / ex;
    dtx = g->dx / fabs(ex);
  }
  if (ey != 0.0) {
    double face = g->y0 + (j + (ey > 0.0 ? 1 : 0)) * g->dy;
    ty = (face - py) / ey;
    dty = g->dy / fabs(ey);
  }
  double s0 = 0.0;
  const int steps = (i_end > i ? i_end - i : i - i_end) + (j_end > j ? j_end - j : j - j_end);
  for (int n = 0; n <= steps; n++) {
    const bool last = n == steps;
    const double s1 = last ? 1.0 : fmin(fmin(tx, ty), 1.0);
    const double w = s1 - s0;
    if (w > 0.0 && i >= 0 && j >= 0 && i < g->nx && j < g->ny) {
      double *o = out + (size_t)SF_CG_WIDTH * ((size_t)j * g->nx + i);
      o[6] += w * m[0];
      o[7] += w * m[1];
      o[8] += w * m[2];
    }
    if (last) break;
    s0 = s1;
    if (tx <= ty) {
      i += si;
      tx += dtx;
    } else {
      j += sj;
      ty += dty;
    }
  }
}

void sf_cg_sample(const sf_cg_grid *g, const sf_dem_bodies *b, const sf_dem_contacts *c, double dt,
                  double *out) {
  memset(out, 0, (size_t)SF_CG_WIDTH * (size_t)g->nx * (size_t)g->ny * sizeof(double));
  add_disks(g, b, out);
  if (!c) return;
  for (int q = 0; q < c->n; q++) {
    if (c->rn[q] == 0.0) continue;
    const int i = c->body_i[q], j = c->body_j[q];
    const double nx = c->nx[q], ny = c->ny[q];
    /* the force on i and the branch vector l = x_i - x_j (a wall: x_i minus its contact point) */
    const double fx = (c->rn[q] * nx - c->rt[q] * ny) / dt,
                 fy = (c->rn[q] * ny + c->rt[q] * nx) / dt;
    double xj, yj;
    if (j >= 0) {
      xj = b->x[j];
      yj = b->y[j];
    } else {
      const double lever = b->r[i] + c->gap[q];
      xj = b->x[i] - lever * nx;
      yj = b->y[i] - lever * ny;
    }
    const double lx = b->x[i] - xj, ly = b->y[i] - yj;
    const double m[3] = {fx * lx, 0.5 * (fx * ly + fy * lx), fy * ly};
    add_segment(g, xj, yj, b->x[i], b->y[i], m, out);
  }
}

void sf_cg_fields_from_sums(const sf_cg_grid *g, double rho_p, const double *sums,
                            const sf_cg_fields *f) {
  const size_t nc = (size_t)g->nx * (size_t)g->ny;
  const double A = g->dx * g->dy;
  for (size_t k = 0; k < nc; k++) {
    const double *o = sums + SF_CG_WIDTH * k;
    const double M = rho_p * o[0];
    const double u = M > 0.0 ? o[1] / M : 0.0, v = M > 0.0 ? o[2] / M : 0.0;
    f->phi[k] = o[0] / A;
    f->u[k] = u;
    f->v[k] = v;
    f->speed[k] = hypot(u, v);
    /* sum w m (v - u) (v - u) = sum w m v v - M u u; tension positive */
    const double kxx = M > 0.0 ? -(o[3] - M * u * u) / A : 0.0,
                 kxy = M > 0.0 ? -(o[4] - M * u * v) / A : 0.0,
                 kyy = M > 0.0 ? -(o[5] - M * v * v) / A : 0.0;
    const double cxx = -o[6] / A, cxy = -o[7] / A, cyy = -o[8] / A;
    f->kin_xx[k] = kxx;
    f->kin_xy[k] = kxy;
    f->kin_yy[k] = kyy;
    f->con_xx[k] = cxx;
    f->con_xy[k] = cxy;
    f->con_yy[k] = cyy;
    f->stress_xx[k] = kxx + cxx;
    f->stress_xy[k] = kxy + cxy;
    f->stress_yy[k] = kyy + cyy;
    f->p[k] = -0.5 * (f->stress_xx[k] + f->stress_yy[k]);
  }
}

void sf_cg_surface(const sf_dem_bodies *b, const sf_dem_contacts *c, int nx, double x0, double dx,
                   double phi_b, double *top, double *fill) {
  for (int i = 0; i < nx; i++) top[i] = fill[i] = 0.0;
  for (int k = 0; k < b->n; k++) {
    const double r = b->r[k];
    int i0 = cell_floor(b->x[k] - r, x0, dx), i1 = cell_floor(b->x[k] + r, x0, dx);
    i0 = i0 < 0 ? 0 : i0;
    i1 = i1 >= nx ? nx - 1 : i1;
    for (int i = i0; i <= i1; i++) {
      const double xa = x0 + i * dx;
      fill[i] += sf_cg_disk_rect_area(b->x[k], b->y[k], r, xa, xa + dx, -INFINITY, INFINITY);
    }
  }
  for (int i = 0; i < nx; i++) fill[i] /= phi_b * dx;
  if (!c) return;
  for (int q = 0; q < c->n; q++) {
    if (!(c->rn[q] > 0.0)) continue;
    for (int e = 0; e < 2; e++) {
      const int k = e == 0 ? c->body_i[q] : c->body_j[q];
      if (k < 0) continue;
      const int i = cell_floor(b->x[k], x0, dx);
      if (i < 0 || i >= nx) continue;
      top[i] = fmax(top[i], b->y[k] + b->r[k]);
    }
  }
}
