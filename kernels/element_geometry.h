/* Per-element geometry: edge lengths, triangle areas, signed dihedral angles.
 * Shared by the OpenCL kernels and the C++ CPU path; see docs/frame-stack.md for the
 * edge order and the sign of the dihedral angle. */
#ifndef SHELLSPLINE_ELEMENT_GEOMETRY_H
#define SHELLSPLINE_ELEMENT_GEOMETRY_H

#include "element_common.h"

/* Length of the edge from a to b. */
SS_FN double ss_edge_length(double3 a, double3 b) { return length(b - a); }

/* Area of the triangle (a, b, c). */
SS_FN double ss_triangle_area(double3 a, double3 b, double3 c) {
  return 0.5 * length(cross(b - a, c - a));
}

/* atan2(y, x) for finite arguments, within 2 ulp of the exact value, with one division and no
 * library call: lta-encode spends most of its time in atan2, which is slow both in glibc and in
 * PoCL. The quotient of the smaller and larger magnitude is reduced to |u| <= tan(pi/8), where
 * atan(u) = u + u^3 P(u^2) with P a near-minimax (Chebyshev) fit of degree 10. atan2(0, 0) = 0,
 * and the signs of zeros are treated as in C's atan2. Selects, no branches, so that loops over
 * edges vectorise (lib/shells/descriptors.cpp). */
SS_FN double ss_atan2(double y, double x) {
  const double ax = fabs(x);
  const double ay = fabs(y);
  const int swap = ay > ax;
  const double num = swap ? ax : ay;
  const double den = swap ? ay : ax;
  /* atan(num/den) = pi/4 + atan(u) with u = (num - den)/(num + den) when num/den > tan(pi/8).
   * den = 0 means num = 0 and u = 0. */
  const int shifted = num > 0.41421356237309503 * den;
  const double top = shifted ? num - den : num;
  const double bottom = shifted ? num + den : den;
  const double u = top / (bottom == 0.0 ? 1.0 : bottom);
  const double z = u * u;
  double p = -0.01917688711906226;
  p = p * z + 0.03923165829558719;
  p = p * z - 0.0508544973794026;
  p = p * z + 0.0585814891280221;
  p = p * z - 0.06664511447381948;
  p = p * z + 0.07692183190826087;
  p = p * z - 0.09090904578123903;
  p = p * z + 0.11111111015256361;
  p = p * z - 0.14285714284666542;
  p = p * z + 0.1999999999999552;
  p = p * z - 0.3333333333333333;
  double r = u + u * z * p;
  r = shifted ? r + 0.78539816339744831 : r;
  r = swap ? 1.5707963267948966 - r : r;
  /* x < 0, or x = -0 with |y| <= |x| (that is y = +-0): the left half-plane. The sign bit of x
   * through copysign, which vectorises where signbit does not. */
  r = copysign(1.0, x) < 0.0 && (x != 0.0 || !swap) ? 3.1415926535897931 - r : r;
  return copysign(r, y); /* r >= 0 */
}

/* The sine and cosine of ss_dihedral_angle, both times |n1||n2||e|: its atan2 arguments. */
SS_FN void ss_dihedral_angle_arguments(double3 xi, double3 xj, double3 xk, double3 xl,
                                       double* sine, double* cosine) {
  const double3 e = xj - xi;
  const double3 n1 = cross(e, xk - xi);
  const double3 n2 = cross(xl - xi, e);
  /* n1 x n2 is parallel to e: no division. */
  *sine = dot(cross(n1, n2), e);
  *cosine = dot(n1, n2) * length(e);
}

/* Signed dihedral angle at the edge i -> j between face (i, j, k) and face (j, i, l):
 * the angle between the two face normals, positive where the surface is convex. */
SS_FN double ss_dihedral_angle(double3 xi, double3 xj, double3 xk, double3 xl) {
  double sine, cosine;
  ss_dihedral_angle_arguments(xi, xj, xk, xl, &sine, &cosine);
  return ss_atan2(sine, cosine);
}

/* Gradient of the edge length |b - a| with respect to a and b. */
SS_FN void ss_edge_length_gradient(double3 a, double3 b, double3* grad_a, double3* grad_b) {
  const double3 unit = (b - a) / length(b - a);
  *grad_a = -unit;
  *grad_b = unit;
}

/* Gradient of the area of the triangle (a, b, c): each vertex moves the area by half the
 * unit normal crossed with its opposite side. */
SS_FN void ss_triangle_area_gradient(double3 a, double3 b, double3 c, double3* grad_a,
                                     double3* grad_b, double3* grad_c) {
  const double3 normal = cross(b - a, c - a);
  const double3 unit = normal / length(normal);
  *grad_a = 0.5 * cross(unit, c - b);
  *grad_b = 0.5 * cross(unit, a - c);
  *grad_c = 0.5 * cross(unit, b - a);
}

/* Gradient of ss_dihedral_angle: the opposite vertices k, l move the angle along their face
 * normals, inversely to their heights over the edge; i and j take the lever-weighted rest,
 * so that the four gradients sum to zero (translation invariance). */
SS_FN void ss_dihedral_angle_gradient(double3 xi, double3 xj, double3 xk, double3 xl,
                                      double3* grad_i, double3* grad_j, double3* grad_k,
                                      double3* grad_l) {
  const double3 e = xj - xi;
  const double e_length_sq = dot(e, e);
  const double e_length = sqrt(e_length_sq);
  const double3 n1 = cross(e, xk - xi);
  const double3 n2 = cross(xl - xi, e);
  const double3 gk = (-e_length / dot(n1, n1)) * n1;
  const double3 gl = (-e_length / dot(n2, n2)) * n2;
  const double tk = dot(xk - xi, e) / e_length_sq;
  const double tl = dot(xl - xi, e) / e_length_sq;
  *grad_k = gk;
  *grad_l = gl;
  *grad_i = -((1.0 - tk) * gk + (1.0 - tl) * gl);
  *grad_j = -(tk * gk + tl * gl);
}

/* Length and the dihedral angle's atan2 arguments of the edge with bending stencil
 * (i, j, k, l). On a boundary edge (l = SS_NO_INDEX) the arguments are computed with l = k, to
 * be dropped: no branch, no load out of range. */
SS_FN void ss_edge_geometry(SS_GLOBAL const uint* stencil, SS_GLOBAL const double* x,
                            double* length, double* sine, double* cosine) {
  const uint k = stencil[2];
  const uint l = stencil[3] == SS_NO_INDEX ? k : stencil[3];
  const double3 xi = vload3(stencil[0], x);
  const double3 xj = vload3(stencil[1], x);
  ss_dihedral_angle_arguments(xi, xj, vload3(k, x), vload3(l, x), sine, cosine);
  *length = ss_edge_length(xi, xj);
}

/* Length and dihedral angle of edge `edge` from its bending stencil (i, j, k, l); the angle
 * of a boundary edge (l = SS_NO_INDEX) is 0. */
SS_ENTRY_FN void ss_edge_descriptors(uint edge, SS_GLOBAL const double* x,
                               SS_GLOBAL const uint* stencils, SS_GLOBAL double* lengths,
                               SS_GLOBAL double* angles) {
  double length, sine, cosine;
  ss_edge_geometry(stencils + 4 * edge, x, &length, &sine, &cosine);
  lengths[edge] = length;
  angles[edge] = stencils[4 * edge + 3] == SS_NO_INDEX ? 0.0 : ss_atan2(sine, cosine);
}

/* Area of face `face`. */
SS_ENTRY_FN void ss_face_area(uint face, SS_GLOBAL const double* x, SS_GLOBAL const uint* faces,
                        SS_GLOBAL double* areas) {
  areas[face] = ss_triangle_area(vload3(faces[3 * face], x), vload3(faces[3 * face + 1], x),
                                 vload3(faces[3 * face + 2], x));
}

#endif
