/* Garland-Heckbert error quadrics of one shell, for the simultaneous decimation (lib/multires).
 * Shared by the OpenCL kernels (kernels/quadrics.cl) and the C++ CPU path.
 *
 * A quadric is the symmetric 4x4 matrix Q = w [n n^T, d n; d n^T, d^2] of a plane n.x + d = 0
 * (unit n) with weight w, stored as its upper triangle in 10 values
 *   (q00 q01 q02 q03 q11 q12 q13 q22 q23 q33);
 * its error at a point p is w (n.p + d)^2 = [p 1] Q [p 1]^T. Sums of quadrics are quadrics. */
#ifndef SHELLSPLINE_ELEMENT_QUADRIC_H
#define SHELLSPLINE_ELEMENT_QUADRIC_H

#include "element_common.h"

#define SS_QUADRIC_SIZE 10

/* Adds w times the quadric of the plane through `point` with unit normal `normal` to q. */
SS_FN void ss_quadric_add_plane(double3 normal, double3 point, double w, double* q) {
  const double d = -dot(normal, point);
  q[0] += w * normal.x * normal.x;
  q[1] += w * normal.x * normal.y;
  q[2] += w * normal.x * normal.z;
  q[3] += w * normal.x * d;
  q[4] += w * normal.y * normal.y;
  q[5] += w * normal.y * normal.z;
  q[6] += w * normal.y * d;
  q[7] += w * normal.z * normal.z;
  q[8] += w * normal.z * d;
  q[9] += w * d * d;
}

/* Error [p 1] Q [p 1]^T of quadric q at point p. */
SS_FN double ss_quadric_error(const double* q, double3 p) {
  return p.x * (q[0] * p.x + 2.0 * (q[1] * p.y + q[2] * p.z + q[3])) +
         p.y * (q[4] * p.y + 2.0 * (q[5] * p.z + q[6])) + p.z * (q[7] * p.z + 2.0 * q[8]) + q[9];
}

/* Adds the area-weighted plane quadric of triangle (a, b, c) to q. \pre nonzero area */
SS_FN void ss_quadric_add_triangle(double3 a, double3 b, double3 c, double* q) {
  const double3 normal = cross(b - a, c - a);
  const double twice_area = length(normal);
  ss_quadric_add_plane(normal / twice_area, a, 0.5 * twice_area, q);
}

/* Adds the boundary quadric of the boundary side a -> b of triangle (a, b, c) to q: the plane
 * through the side, perpendicular to the triangle, weighted by `weight` times the squared side
 * length (so that it scales like the area-weighted face quadrics). */
SS_FN void ss_quadric_add_boundary_side(double3 a, double3 b, double3 c, double weight, double* q) {
  const double3 side = b - a;
  const double3 face_normal = cross(side, c - a);
  const double3 plane_normal = cross(side, face_normal);
  ss_quadric_add_plane(plane_normal / length(plane_normal), a, weight * dot(side, side), q);
}

/* The quadric of vertex `vertex` in one shell: the sum of the quadrics of its faces
 * (vertex_faces[offsets[v] .. offsets[v+1]), in that order) and of the boundary sides at it.
 * boundary_sides[f] has bit s set when side (s, s+1) of face f is on the boundary.
 * x: #V*3 positions; faces: #F*3; out: 10 values per vertex. */
SS_ENTRY_FN void ss_vertex_quadric(uint vertex, SS_GLOBAL const double* x,
                                   SS_GLOBAL const uint* faces, SS_GLOBAL const uint* offsets,
                                   SS_GLOBAL const uint* vertex_faces,
                                   SS_GLOBAL const uint* boundary_sides, double boundary_weight,
                                   SS_GLOBAL double* out) {
  double q[SS_QUADRIC_SIZE];
  for (int i = 0; i < SS_QUADRIC_SIZE; ++i) q[i] = 0.0;
  for (uint p = offsets[vertex]; p < offsets[vertex + 1]; ++p) {
    const uint f = vertex_faces[p];
    const uint corner[3] = {faces[3 * f], faces[3 * f + 1], faces[3 * f + 2]};
    const double3 xa = vload3(corner[0], x);
    const double3 xb = vload3(corner[1], x);
    const double3 xc = vload3(corner[2], x);
    ss_quadric_add_triangle(xa, xb, xc, q);
    const uint sides = boundary_sides[f];
    for (uint s = 0; s < 3; ++s) {
      const uint from = corner[s];
      const uint to = corner[(s + 1) % 3];
      if (((sides >> s) & 1u) && (from == vertex || to == vertex))
        ss_quadric_add_boundary_side(vload3(from, x), vload3(to, x), vload3(corner[(s + 2) % 3], x),
                                     boundary_weight, q);
    }
  }
  for (int i = 0; i < SS_QUADRIC_SIZE; ++i) out[SS_QUADRIC_SIZE * vertex + i] = q[i];
}

#endif
