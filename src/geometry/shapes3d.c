/* shapes3d.c — the walls of a 3D silo: plates with a window, the inside of a cylinder with a
 * window, horizontal disks, their signed distances and normals (shapes3d.h, docs/discrete-3d.md
 * "Walls"). */
#include "siloflow/shapes3d.h"

#include <math.h>
#include <string.h>

static const double sf_pi = 3.14159265358979323846;

static double dot3(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

sf_status sf_shape3_plate(const double o[3], const double n[3], const double e1[3], double u0,
                          double u1, double v0, double v1, double rho, sf_shape3 *out,
                          sf_error *err) {
  const double tol = 1e-12;
  if (!(fabs(dot3(n, n) - 1.0) <= tol) || !(fabs(dot3(e1, e1) - 1.0) <= tol) ||
      !(fabs(dot3(n, e1)) <= tol) || !(u1 > u0) || !(v1 > v0) || !(rho >= 0.0))
    return sf_error_set(err, SF_ERR_INPUT,
                        "plate: the normal and the first axis must be orthogonal unit vectors "
                        "(|n| = %g, |e1| = %g, n.e1 = %g), the extent non-empty ([%g, %g] x "
                        "[%g, %g] m) and the edge radius >= 0 (%g m)",
                        sqrt(dot3(n, n)), sqrt(dot3(e1, e1)), dot3(n, e1), u0, u1, v0, v1, rho);
  memset(out, 0, sizeof *out);
  out->kind = SF_SHAPE3_PLATE;
  sf_plate3 *p = &out->plate;
  for (int a = 0; a < 3; a++) {
    p->o[a] = o[a];
    p->n[a] = n[a];
    p->e1[a] = e1[a];
  }
  p->e2[0] = n[1] * e1[2] - n[2] * e1[1];
  p->e2[1] = n[2] * e1[0] - n[0] * e1[2];
  p->e2[2] = n[0] * e1[1] - n[1] * e1[0];
  p->u0 = u0;
  p->u1 = u1;
  p->v0 = v0;
  p->v1 = v1;
  p->rho = rho;
  return SF_OK;
}

sf_status sf_shape3_cut_window(sf_shape3 *s, double wu0, double wu1, double wv0, double wv1,
                               sf_error *err) {
  sf_plate3 *p = &s->plate;
  const double r = p->rho;
  if (s->kind != SF_SHAPE3_PLATE || !(wu1 > wu0) || !(wv1 > wv0) || !(wu0 - r >= p->u0) ||
      !(wu1 + r <= p->u1) || !(wv0 - r >= p->v0) || !(wv1 + r <= p->v1))
    return sf_error_set(err, SF_ERR_INPUT,
                        "plate window [%g, %g] x [%g, %g] m: it must be non-empty and, widened "
                        "by the edge radius %g m, inside the plate's extent [%g, %g] x [%g, %g] m",
                        wu0, wu1, wv0, wv1, r, p->u0, p->u1, p->v0, p->v1);
  p->window = true;
  p->wu0 = wu0;
  p->wu1 = wu1;
  p->wv0 = wv0;
  p->wv1 = wv1;
  return SF_OK;
}

sf_status sf_shape3_cylinder(double cx, double cz, double R, double y0, double y1, double rho,
                             double phi_c, double arc_length, double wy0, double wy1,
                             sf_shape3 *out, sf_error *err) {
  const bool window = arc_length > 0.0 && wy1 > wy0;
  if (!(R > 0.0) || !(y1 > y0) || !(rho >= 0.0) || !(arc_length < 2.0 * sf_pi * R) ||
      (window && !(wy0 - rho >= y0 && wy1 + rho <= y1)))
    return sf_error_set(err, SF_ERR_INPUT,
                        "cylinder: radius %g m must be > 0, heights [%g, %g] m non-empty, edge "
                        "radius %g m >= 0, the window's arc %g m below the circumference and its "
                        "heights [%g, %g] m, widened by the edge radius, inside the tube",
                        R, y0, y1, rho, arc_length, wy0, wy1);
  memset(out, 0, sizeof *out);
  out->kind = SF_SHAPE3_CYLINDER;
  sf_cylinder3 *c = &out->cylinder;
  c->cx = cx;
  c->cz = cz;
  c->R = R;
  c->y0 = y0;
  c->y1 = y1;
  c->rho = rho;
  c->window = window;
  c->phi_c = phi_c;
  c->half_angle = window ? 0.5 * arc_length / R : 0.0;
  c->wy0 = wy0;
  c->wy1 = wy1;
  return SF_OK;
}

sf_status sf_shape3_disk(double cx, double cz, double y, double R, double rho, sf_shape3 *out,
                         sf_error *err) {
  if (!(R > 0.0) || !(rho >= 0.0))
    return sf_error_set(err, SF_ERR_INPUT,
                        "disk: radius %g m must be > 0 and edge radius %g m >= 0", R, rho);
  memset(out, 0, sizeof *out);
  out->kind = SF_SHAPE3_DISK;
  out->disk = (sf_disk3){.cx = cx, .cz = cz, .y = y, .R = R, .rho = rho};
  return SF_OK;
}

static double clampd(double x, double lo, double hi) {
  return x < lo ? lo : (x > hi ? hi : x);
}

/* Distance from p to the point q, normal (p - q)/|p - q| (fallback when p = q), minus rho. */
static double finish(const double p[3], const double q[3], const double fallback[3], double rho,
                     double normal[3]) {
  double d[3] = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
  double len = sqrt(dot3(d, d));
  for (int a = 0; a < 3; a++) normal[a] = len > 0.0 ? d[a] / len : fallback[a];
  return len - rho;
}

static double plate_distance(const sf_plate3 *s, const double p[3], double normal[3]) {
  const double rel[3] = {p[0] - s->o[0], p[1] - s->o[1], p[2] - s->o[2]};
  const double u = dot3(rel, s->e1), v = dot3(rel, s->e2);
  double qu, qv;
  const double r = s->rho;
  const double a0 = s->wu0 - r, a1 = s->wu1 + r, b0 = s->wv0 - r, b1 = s->wv1 + r;
  if (s->window && u > a0 && u < a1 && v > b0 && v < b1) {
    /* inside the (widened) opening: the closest skeleton point is on its nearest side */
    const double du0 = u - a0, du1 = a1 - u, dv0 = v - b0, dv1 = b1 - v;
    double m = du0;
    qu = a0;
    qv = v;
    if (du1 < m) {
      m = du1;
      qu = a1;
    }
    if (dv0 < m) {
      m = dv0;
      qu = u;
      qv = b0;
    }
    if (dv1 < m) {
      qu = u;
      qv = b1;
    }
  } else {
    qu = clampd(u, s->u0, s->u1);
    qv = clampd(v, s->v0, s->v1);
  }
  /* the in-plane offsets exactly: p - q = (u - qu) e1 + (v - qv) e2 + (rel.n + r) n */
  const double w = dot3(rel, s->n) + r, du = u - qu, dv = v - qv;
  const double len = sqrt(du * du + dv * dv + w * w);
  if (len > 0.0)
    for (int a = 0; a < 3; a++) normal[a] = (du * s->e1[a] + dv * s->e2[a] + w * s->n[a]) / len;
  else
    for (int a = 0; a < 3; a++) normal[a] = s->n[a];
  return len - r;
}

static double cylinder_distance(const sf_cylinder3 *c, const double p[3], double normal[3]) {
  const double dx = p[0] - c->cx, dz = p[2] - c->cz;
  const double s = sqrt(dx * dx + dz * dz);
  const double Rs = c->R + c->rho;
  const double ex = s > 0.0 ? dx / s : cos(c->phi_c), ez = s > 0.0 ? dz / s : sin(c->phi_c);
  /* inward fallback normal (towards the axis) */
  const double inward[3] = {-ex, 0.0, -ez};
  bool in_window = false;
  if (c->window && p[1] > c->wy0 - c->rho && p[1] < c->wy1 + c->rho) {
    double dphi = remainder(atan2(dz, dx) - c->phi_c, 2.0 * sf_pi);
    in_window = fabs(dphi) < c->half_angle;
  }
  if (!in_window) {
    const double q[3] = {c->cx + Rs * ex, clampd(p[1], c->y0, c->y1), c->cz + Rs * ez};
    return finish(p, q, inward, c->rho, normal);
  }
  /* the window's edges: two vertical lines (at the grain's height) and two arcs (at its angle) */
  double best = INFINITY, qb[3] = {0.0, 0.0, 0.0};
  for (int side = -1; side <= 1; side += 2) {
    const double a = c->phi_c + side * c->half_angle;
    const double q[3] = {c->cx + Rs * cos(a), p[1], c->cz + Rs * sin(a)};
    const double d2 = (p[0] - q[0]) * (p[0] - q[0]) + (p[2] - q[2]) * (p[2] - q[2]);
    if (d2 < best) {
      best = d2;
      memcpy(qb, q, sizeof qb);
    }
  }
  const double ye[2] = {c->wy0 - c->rho, c->wy1 + c->rho};
  for (int e = 0; e < 2; e++) {
    const double d2 = (s - Rs) * (s - Rs) + (p[1] - ye[e]) * (p[1] - ye[e]);
    if (d2 < best) {
      best = d2;
      qb[0] = c->cx + Rs * ex;
      qb[1] = ye[e];
      qb[2] = c->cz + Rs * ez;
    }
  }
  return finish(p, qb, inward, c->rho, normal);
}

/* The skeleton point: the foot on the disk at y - rho, clamped to its radius. */
static double disk_distance(const sf_disk3 *c, const double p[3], double normal[3]) {
  const double dx = p[0] - c->cx, dz = p[2] - c->cz, s = sqrt(dx * dx + dz * dz);
  const double f = s > c->R ? c->R / s : 1.0;
  const double q[3] = {c->cx + f * dx, c->y - c->rho, c->cz + f * dz}, up[3] = {0.0, 1.0, 0.0};
  return finish(p, q, up, c->rho, normal);
}

double sf_shape3_distance(const sf_shape3 *s, const double p[3], double normal[3]) {
  switch (s->kind) {
    case SF_SHAPE3_PLATE:
      return plate_distance(&s->plate, p, normal);
    case SF_SHAPE3_CYLINDER:
      return cylinder_distance(&s->cylinder, p, normal);
    default:
      return disk_distance(&s->disk, p, normal);
  }
}

/* min / max of t e over t in [t0, t1] (0 when e = 0, also for infinite t). */
static void span(double t0, double t1, double e, double *lo, double *hi) {
  if (e == 0.0) {
    *lo = *hi = 0.0;
    return;
  }
  double a = t0 * e, b = t1 * e;
  *lo = fmin(a, b);
  *hi = fmax(a, b);
}

void sf_shape3_bounds(const sf_shape3 *s, double lo[3], double hi[3]) {
  if (s->kind == SF_SHAPE3_PLATE) {
    const sf_plate3 *p = &s->plate;
    for (int a = 0; a < 3; a++) {
      double ul, uh, vl, vh;
      span(p->u0, p->u1, p->e1[a], &ul, &uh);
      span(p->v0, p->v1, p->e2[a], &vl, &vh);
      const double base = p->o[a] - p->rho * p->n[a];
      lo[a] = base + ul + vl - p->rho;
      hi[a] = base + uh + vh + p->rho;
    }
  } else if (s->kind == SF_SHAPE3_DISK) {
    const sf_disk3 *c = &s->disk;
    const double Rout = c->R + c->rho;
    lo[0] = c->cx - Rout;
    hi[0] = c->cx + Rout;
    lo[1] = c->y - 2.0 * c->rho;
    hi[1] = c->y;
    lo[2] = c->cz - Rout;
    hi[2] = c->cz + Rout;
  } else {
    const sf_cylinder3 *c = &s->cylinder;
    const double Rout = c->R + 2.0 * c->rho;
    lo[0] = c->cx - Rout;
    hi[0] = c->cx + Rout;
    lo[1] = c->y0 - c->rho;
    hi[1] = c->y1 + c->rho;
    lo[2] = c->cz - Rout;
    hi[2] = c->cz + Rout;
  }
}

sf_status sf_shape3_thin_silo(const sf_geometry *g, double rho, sf_shape3 *walls, int max,
                              sf_error *err) {
  if (g->shape != SF_SILO_RECT || g->dimension != SF_DIM_3D || !(g->W > 0.0) || max < 5)
    return sf_error_set(err, SF_ERR_INPUT,
                        "thin silo walls: a 3D rectangular silo with thickness W > 0 is needed "
                        "(W = %g m) and room for 5 walls (%d)",
                        g->W, max);
  const double L = g->L, W = g->W, H = g->H, t = 2.0 * rho;
  const double X[3] = {1, 0, 0}, Y[3] = {0, 1, 0}, Z[3] = {0, 0, 1};
  const double mX[3] = {-1, 0, 0}, mZ[3] = {0, 0, -1};
  const double o0[3] = {0, 0, 0}, oL[3] = {L, 0, 0}, oW[3] = {0, 0, W};
  sf_status s;
  /* floor y = 0, normal +y, e1 = z, e2 = y x z = x */
  if ((s = sf_shape3_plate(o0, Y, Z, -t, W + t, -t, L, rho, &walls[0], err)) != SF_OK) return s;
  /* left x = 0, normal +x, e1 = y, e2 = x x y = z */
  if ((s = sf_shape3_plate(o0, X, Y, -t, H, -t, W + t, rho, &walls[1], err)) != SF_OK) return s;
  /* right x = L, normal -x, e1 = z, e2 = (-x) x z = y; the orifice as a window */
  if ((s = sf_shape3_plate(oL, mX, Z, -t, W + t, -t, H, rho, &walls[2], err)) != SF_OK) return s;
  if (g->orifice.D > 0.0 && (s = sf_shape3_cut_window(&walls[2], 0.0, W, g->orifice.y0,
                                                      g->orifice.y0 + g->orifice.D, err)) != SF_OK)
    return s;
  /* front z = 0, normal +z, e1 = x, e2 = z x x = y */
  if ((s = sf_shape3_plate(o0, Z, X, -t, L + t, -t, H, rho, &walls[3], err)) != SF_OK) return s;
  /* back z = W, normal -z, e1 = y, e2 = (-z) x y = x */
  if ((s = sf_shape3_plate(oW, mZ, Y, -t, H, -t, L + t, rho, &walls[4], err)) != SF_OK) return s;
  return SF_OK;
}

sf_status sf_shape3_cylinder_silo(const sf_geometry *g, double rho, sf_shape3 *walls, int max,
                                  sf_error *err) {
  if (g->shape != SF_SILO_CYL || g->dimension != SF_DIM_3D || !(g->L > 0.0) || max < 2)
    return sf_error_set(err, SF_ERR_INPUT,
                        "cylindrical silo walls: a 3D cylindrical silo of diameter L > 0 is "
                        "needed (L = %g m) and room for 2 walls (%d)",
                        g->L, max);
  const double R = 0.5 * g->L, y0 = g->orifice.y0, D = g->orifice.D;
  sf_status s = sf_shape3_cylinder(R, R, R, -2.0 * rho, g->H, rho, 0.0, D > 0.0 ? g->W : 0.0, y0,
                                   y0 + D, &walls[0], err);
  if (s != SF_OK) return s;
  /* the floor's rounded edge under the middle of the shell (shapes3d.h) */
  return sf_shape3_disk(R, R, 0.0, R + rho, rho, &walls[1], err);
}
