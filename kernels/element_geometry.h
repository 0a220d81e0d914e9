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

/* Signed dihedral angle at the edge i -> j between face (i, j, k) and face (j, i, l):
 * the angle between the two face normals, positive where the surface is convex. */
SS_FN double ss_dihedral_angle(double3 xi, double3 xj, double3 xk, double3 xl) {
  const double3 e = xj - xi;
  const double3 n1 = cross(e, xk - xi);
  const double3 n2 = cross(xl - xi, e);
  const double3 n1_cross_n2 = cross(n1, n2);
  const double sine_scaled = dot(n1_cross_n2, e) / length(e);
  return atan2(sine_scaled, dot(n1, n2));
}

/* Length and dihedral angle of edge `edge` from its bending stencil (i, j, k, l); the angle
 * of a boundary edge (l = SS_NO_INDEX) is 0. */
SS_FN void ss_edge_descriptors(uint edge, SS_GLOBAL const double* x,
                               SS_GLOBAL const uint* stencils, SS_GLOBAL double* lengths,
                               SS_GLOBAL double* angles) {
  const uint i = stencils[4 * edge];
  const uint j = stencils[4 * edge + 1];
  const uint k = stencils[4 * edge + 2];
  const uint l = stencils[4 * edge + 3];
  const double3 xi = vload3(i, x);
  const double3 xj = vload3(j, x);
  lengths[edge] = ss_edge_length(xi, xj);
  angles[edge] = l == SS_NO_INDEX ? 0.0 : ss_dihedral_angle(xi, xj, vload3(k, x), vload3(l, x));
}

/* Area of face `face`. */
SS_FN void ss_face_area(uint face, SS_GLOBAL const double* x, SS_GLOBAL const uint* faces,
                        SS_GLOBAL double* areas) {
  areas[face] = ss_triangle_area(vload3(faces[3 * face], x), vload3(faces[3 * face + 1], x),
                                 vload3(faces[3 * face + 2], x));
}

#endif
