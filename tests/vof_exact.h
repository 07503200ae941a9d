/* vof_exact.h — exact reference geometry for the VOF tests, computed independently of the
 * module's PLIC code. */
#ifndef SILOFLOW_TESTS_VOF_EXACT_H
#define SILOFLOW_TESTS_VOF_EXACT_H

/* Area of the disk (cx, cy, r) inside the rectangle [x0, x1] x [y0, y1], exact to round-off
 * (integral of the chord length between break points, antiderivative of sqrt(r^2 - x^2)). */
double disk_rect_area(double cx, double cy, double r, double x0, double x1, double y0, double y1);

/* Volume of the ball (c, r) inside the box [lo, hi] (3 coordinates each): the integral over x of
 * the exact disk-rectangle area of the cross-section, by 16-point Gauss-Legendre on each piece
 * between the break points of the integrand (where the cross-section's circle meets an edge or a
 * corner of the rectangle), each half piece mapped by x = end + L t^2 so that the square-root
 * behaviour at the break points becomes smooth: relative error ~1e-13. */
double ball_box_volume(const double c[3], double r, const double lo[3], const double hi[3]);

/* Volume of {m . X <= alpha} in the unit cube by inclusion-exclusion over the cube's corners,
 * sum over corners v of (-1)^|v| (alpha - m . v)_+^3 / (6 m0 m1 m2), for m0, m1, m2 > 0 (in
 * long double: the sum cancels when a component is small). */
double cube_plane_volume(const double m[3], double alpha);

#endif
