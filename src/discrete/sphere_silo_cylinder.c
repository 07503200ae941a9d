/* sphere_silo_cylinder.c — the cylindrical silo of spheres: walls, door, the deposition
 * lattice inside the circle, the outlet radius and the re-insertion draw
 * (sphere_silo_cylinder.h, docs/discrete-3d.md "The cylindrical silo"). */
#include "sphere_silo_cylinder.h"

#include <math.h>
#include <stdlib.h>

sf_status sf_silo_cylinder_init(const sf_geometry *g, double rho, double pitch, double jitter,
                                sf_silo_cylinder *c, sf_shape3 walls[3], sf_error *err) {
  *c = (sf_silo_cylinder){0};
  sf_status st = sf_shape3_cylinder_silo(g, rho, walls, SF_SILO_CYLINDER_WALLS, err);
  if (st != SF_OK) return st;
  const double L = g->L, R = 0.5 * L, y0 = g->orifice.y0, D = g->orifice.D;
  c->cx = c->cz = c->R = R;
  c->r_out = R + 2.0 * rho;
  /* The door: a tube without a window over the window's heights widened by rho, i.e. the
   * whole gap of the tube's skeleton, so that the inner face is a plain cylinder there. */
  if (D > 0.0 && (st = sf_shape3_cylinder(R, R, R, y0 - rho, y0 + D + rho, rho, 0.0, 0.0, 0.0, 0.0,
                                          &walls[SF_SILO_CYLINDER_WALLS], err)) != SF_OK)
    return st;
  /* Square lattice of n x n columns over [0, L]^2 (the thin silo's), kept where a sphere of
   * radius rho displaced by up to jitter in x and in z stays inside the radius R. */
  const int n = (int)floor(L / pitch);
  const double reach = R - rho - sqrt(2.0) * jitter;
  if (n > 0) c->site = malloc(2 * (size_t)n * (size_t)n * sizeof *c->site);
  if (n > 0 && !c->site) return sf_error_set(err, SF_ERR_NOMEM, "cylindrical silo: out of memory");
  for (int j = 0; j < n; j++)
    for (int i = 0; i < n; i++) {
      const double x = (i + 0.5) * L / n, z = (j + 0.5) * L / n;
      if (hypot(x - c->cx, z - c->cz) > reach) continue;
      c->site[2 * c->sites] = x;
      c->site[2 * c->sites + 1] = z;
      c->sites++;
    }
  if (c->sites == 0) {
    sf_silo_cylinder_free(c);
    return sf_error_set(err, SF_ERR_INPUT,
                        "cylindrical silo: no sphere of d_M = %g m fits on the deposition "
                        "lattice (pitch %g m) of the diameter L = %g m",
                        2.0 * rho, pitch, L);
  }
  return SF_OK;
}

void sf_silo_cylinder_free(sf_silo_cylinder *c) {
  free(c->site);
  c->site = NULL;
  c->sites = 0;
}

bool sf_silo_cylinder_is_out(const sf_silo_cylinder *c, const double x[3]) {
  return hypot(x[0] - c->cx, x[2] - c->cz) > c->r_out;
}

void sf_silo_cylinder_draw_xz(const sf_silo_cylinder *c, double r, sf_rng *rng, double *x,
                              double *z) {
  double u, v;
  do {
    u = sf_rng_uniform_range(rng, -1.0, 1.0);
    v = sf_rng_uniform_range(rng, -1.0, 1.0);
  } while (u * u + v * v > 1.0);
  *x = c->cx + (c->R - r) * u;
  *z = c->cz + (c->R - r) * v;
}
