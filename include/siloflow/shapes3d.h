/* shapes3d.h — the surfaces of a 3D silo that grains touch: plates (floor, front, back and side
 * walls, optionally with a rectangular window whose edges are rounded), the inside of a
 * vertical cylinder (optionally with a window of given height and arc length) and horizontal
 * disks (the cylinder's floor). The geometry
 * layer describes the shapes and answers the one question contact detection asks: the signed
 * distance from a point to the surface and the unit normal there (docs/discrete-3d.md,
 * "Walls").
 *
 * Frame of geometry.h: x across the silo (the orifice wall at x = L), y up (floor y = 0), z
 * across the thickness (front z = 0, back z = W). Lengths in metres.
 *
 * Plate. A solid slab of thickness 2 rho behind its face: the set of points within rho of its
 * *skeleton*, the plane region S = {o - rho n + u e1 + v e2 : u0 <= u <= u1, v0 <= v <= v1}
 * minus, when there is a window, the open rectangle (wu0 - rho, wu1 + rho) x (wv0 - rho,
 * wv1 + rho). The face is then the plane through o with normal n on [u0, u1] x [v0, v1], and
 * a window [wu0, wu1] x [wv0, wv1] is an opening whose edges are half-cylinders of radius rho
 * (rounded segments; the plate's outer corners are rounded too): the aperture measured at the plane
 * of the edges' axes (o - rho n) is exactly wu1 - wu0 by wv1 - wv0, as the 2D silo's rounded
 * segment ends give the aperture D (docs/discrete.md, "The silo"). Extents may be infinite.
 * rho = 0 is a thin plate (two-sided, sharp window edges).
 *
 * Cylinder. The inside of a vertical tube of inner radius R about the axis (x, z) = (cx, cz)
 * for y0 <= y <= y1, a shell of thickness 2 rho outside R: the points within rho of the
 * skeleton cylinder of radius R + rho, minus, when there is a window, the open region of
 * angles |phi - phi_c| < half_angle (phi = atan2(z - cz, x - cx)) and heights
 * (wy0 - rho, wy1 + rho). The window's vertical edges are lines of radius rho at radius
 * R + rho and angles phi_c +- half_angle (their innermost points lie on the inner face, so
 * the window's arc length on the inner face is 2 R half_angle); its horizontal edges are
 * arcs (tori) at heights wy0 - rho and wy1 + rho, whose inner tops are at wy0 and wy1.
 *
 * Disk. A horizontal slab of thickness 2 rho below its face: the points within rho of the
 * skeleton disk of radius R about (cx, cz) at height y - rho. Its face is the plane y over
 * the radius R; beyond R its edge is rounded (a torus of radius rho), so the solid ends at
 * radius R + rho.
 *
 * Signed distance: the distance from p to the solid, negative inside it (a grain of radius r
 * touches the shape when the distance of its centre is r). The normal points from the
 * closest point of the skeleton to p (the direction in which the surface pushes the grain). */
#ifndef SILOFLOW_SHAPES3D_H
#define SILOFLOW_SHAPES3D_H

#include <stdbool.h>

#include "siloflow/geometry.h"
#include "siloflow/status.h"

typedef enum { SF_SHAPE3_PLATE, SF_SHAPE3_CYLINDER, SF_SHAPE3_DISK } sf_shape3_kind;

typedef struct sf_plate3 {
  double o[3];               /* a point of the face, m */
  double n[3];               /* unit normal of the face, towards the grains */
  double e1[3], e2[3];       /* unit in-plane axes, orthogonal to n and to each other */
  double u0, u1, v0, v1;     /* extent of the face in (e1, e2) from o, m (may be +-INFINITY) */
  bool window;               /* a rectangular opening [wu0, wu1] x [wv0, wv1] */
  double wu0, wu1, wv0, wv1; /* the opening in (e1, e2) from o, m, inside the extent */
  double rho;                /* edge radius = half the plate's thickness, m (>= 0) */
} sf_plate3;

typedef struct sf_cylinder3 {
  double cx, cz;     /* axis, m */
  double R;          /* inner radius, m */
  double y0, y1;     /* heights of the tube, m */
  bool window;       /* an opening of angles |phi - phi_c| < half_angle, heights [wy0, wy1] */
  double phi_c;      /* angle of the window's centre line, rad (0: towards +x) */
  double half_angle; /* rad, in (0, pi): arc length on the inner face 2 R half_angle */
  double wy0, wy1;   /* heights of the opening, m */
  double rho;        /* edge radius = half the shell's thickness, m (>= 0) */
} sf_cylinder3;

typedef struct sf_disk3 {
  double cx, cz; /* centre, m */
  double y;      /* height of the face (the solid is below it), m */
  double R;      /* radius of the face, m */
  double rho;    /* edge radius = half the slab's thickness, m (>= 0) */
} sf_disk3;

typedef struct sf_shape3 {
  sf_shape3_kind kind;
  sf_plate3 plate;       /* kind == SF_SHAPE3_PLATE */
  sf_cylinder3 cylinder; /* kind == SF_SHAPE3_CYLINDER */
  sf_disk3 disk;         /* kind == SF_SHAPE3_DISK */
} sf_shape3;

/* A plate whose face is the plane through o with normal n, axes e1 (unit, orthogonal to n)
 * and e2 = n x e1, extent [u0, u1] x [v0, v1] along (e1, e2), edge radius rho, no window.
 * SF_ERR_INPUT when n or e1 is not a unit vector, they are not orthogonal, an extent is
 * empty or rho < 0. */
sf_status sf_shape3_plate(const double o[3], const double n[3], const double e1[3], double u0,
                          double u1, double v0, double v1, double rho, sf_shape3 *out,
                          sf_error *err);
/* Cuts the window [wu0, wu1] x [wv0, wv1] (in the plate's (e1, e2) from o) in a plate;
 * SF_ERR_INPUT when it is empty or not inside the extent. */
sf_status sf_shape3_cut_window(sf_shape3 *plate, double wu0, double wu1, double wv0, double wv1,
                               sf_error *err);
/* The inside of a vertical cylinder (no window when arc_length <= 0 or wy1 <= wy0): the
 * window spans arc_length on the inner face (half_angle = arc_length / (2 R)) around the
 * angle phi_c. SF_ERR_INPUT when R <= 0, y1 <= y0, rho < 0 or the arc is not below the
 * circumference. */
sf_status sf_shape3_cylinder(double cx, double cz, double R, double y0, double y1, double rho,
                             double phi_c, double arc_length, double wy0, double wy1,
                             sf_shape3 *out, sf_error *err);

/* A horizontal disk facing up: face y over the radius R about (cx, cz), slab of thickness
 * 2 rho below it, rounded edge. SF_ERR_INPUT when R <= 0 or rho < 0. */
sf_status sf_shape3_disk(double cx, double cz, double y, double R, double rho, sf_shape3 *out,
                         sf_error *err);

/* Signed distance from p to the shape (top of this file), m; normal[3] receives the unit
 * normal from the shape towards p. */
double sf_shape3_distance(const sf_shape3 *s, const double p[3], double normal[3]);

/* An axis-aligned box holding the shape's solid (lo <= hi per axis; may be infinite). */
void sf_shape3_bounds(const sf_shape3 *s, double lo[3], double hi[3]);

/* The walls of the thin rectangular silo of g (SF_SILO_RECT with W > 0): floor y = 0 over
 * x in [-2 rho, L], left wall x = 0, right wall x = L with the orifice of g as a window of
 * height D over the whole thickness (the window spans z in [0, W]; its horizontal edges are
 * rounded with radius rho), front z = 0 and back z = W; all up to the height H of g. Writes
 * them in that order (floor, left, right, front, back: the sf_wall order of geometry.h) and
 * returns SF_OK, or SF_ERR_INPUT when g is not a 3D rectangular silo or max < 5. */
sf_status sf_shape3_thin_silo(const sf_geometry *g, double rho, sf_shape3 *walls, int max,
                              sf_error *err);

/* The walls of the cylindrical silo of g (SF_SILO_CYL, dimension 3D): the inside of the tube
 * of diameter L about the vertical axis (x, z) = (L/2, L/2), up to the height H of g, with the
 * orifice of g as a window of heights [y0, y0 + D] and arc length W on the inner face around
 * the direction +x (phi_c = 0: the window faces x = L), and a floor disk of face y = 0 and
 * radius L/2 + rho, whose rounded edge lies under the tube's shell (its solid ends at radius
 * L/2 + 2 rho, the tube's outer face: nothing of the floor is outside the tube, so a grain
 * that left through the window, centre beyond L/2 + 2 rho, touches no wall of the silo;
 * a square floor would extend under the window by L/2 (1/cos(phi) - 1) at angle phi). The
 * tube goes down to y = -2 rho, the floor's underside, so that the inner corner is closed.
 * Writes them in that order (tube, floor) and returns
 * SF_OK, or SF_ERR_INPUT when g is not a 3D cylindrical silo, the window does not fit or
 * max < 2. */
sf_status sf_shape3_cylinder_silo(const sf_geometry *g, double rho, sf_shape3 *walls, int max,
                                  sf_error *err);

#endif
