/* Residuals and Jacobian blocks of the LThetaA reconstruction (paper, eq. 12), for OpenCL C
 * and C++: the energy W^[z[x], z~] = |r(x)|^2 with
 *   r_e       = sqrt(w_e) (l_e(x) - L_e)                 e < E         (edge lengths)
 *   r_{E+e}   = sqrt(w_{E+e}) wrap(theta_e(x) - Theta_e)  interior e    (dihedral angles)
 *   r_{2E+t}  = sqrt(w_{2E+t}) (a_t(x) - A_t)             t < F         (triangle areas)
 * where the weights already hold mu, eta, lambda and the reference factors, and a weight of 0
 * (no target, boundary angles) makes residual and gradient exactly 0.
 * Jacobian layout: the 3-gradients of a residual with respect to its vertices, in stencil
 * order: lengths (i, j) at 6 e, angles (i, j, k, l) at 6 E + 12 e, areas (a, b, c) at
 * 18 E + 9 t. */
#ifndef SHELLSPLINE_LTA_RESIDUALS_H
#define SHELLSPLINE_LTA_RESIDUALS_H

#include "element_geometry.h"

/* theta - target moved by a multiple of 2 pi into [-pi, pi): targets are unwrapped over the
 * frames, the angle of a shell lies in (-pi, pi]. */
SS_FN double ss_angle_minus_unwrapped_target(double theta, double target) {
  const double two_pi = 6.283185307179586476925286766559;
  const double difference = theta - target;
  return difference - two_pi * floor(difference / two_pi + 0.5);
}

SS_FN void ss_store_gradient(SS_GLOBAL double* jacobian, ulong offset, double scale, double3 g) {
  jacobian[offset] = scale * g.x;
  jacobian[offset + 1] = scale * g.y;
  jacobian[offset + 2] = scale * g.z;
}

SS_FN void ss_clear_gradients(SS_GLOBAL double* jacobian, ulong offset, uint values) {
  for (uint v = 0; v < values; ++v) jacobian[offset + v] = 0.0;
}

/* Length and angle residuals of edge `edge` (and their Jacobian blocks when with_jacobian). */
SS_FN void ss_lta_edge_residuals(uint edge, uint edge_count, SS_GLOBAL const double* x,
                                 SS_GLOBAL const uint* stencils, SS_GLOBAL const double* targets,
                                 SS_GLOBAL const double* sqrt_weights, uint with_jacobian,
                                 SS_GLOBAL double* residuals, SS_GLOBAL double* jacobian) {
  const uint i = stencils[4 * edge];
  const uint j = stencils[4 * edge + 1];
  const double3 xi = vload3(i, x);
  const double3 xj = vload3(j, x);

  const double length_weight = sqrt_weights[edge];
  const ulong length_offset = 6 * (ulong)edge;
  if (length_weight == 0.0) {
    residuals[edge] = 0.0;
    if (with_jacobian) ss_clear_gradients(jacobian, length_offset, 6);
  } else {
    residuals[edge] = length_weight * (ss_edge_length(xi, xj) - targets[edge]);
    if (with_jacobian) {
      double3 gi, gj;
      ss_edge_length_gradient(xi, xj, &gi, &gj);
      ss_store_gradient(jacobian, length_offset, length_weight, gi);
      ss_store_gradient(jacobian, length_offset + 3, length_weight, gj);
    }
  }

  const uint slot = edge_count + edge;
  const double angle_weight = sqrt_weights[slot];
  const ulong angle_offset = 6 * (ulong)edge_count + 12 * (ulong)edge;
  const uint l = stencils[4 * edge + 3];
  if (angle_weight == 0.0 || l == SS_NO_INDEX) {
    residuals[slot] = 0.0;
    if (with_jacobian) ss_clear_gradients(jacobian, angle_offset, 12);
    return;
  }
  const double3 xk = vload3(stencils[4 * edge + 2], x);
  const double3 xl = vload3(l, x);
  residuals[slot] = angle_weight * ss_angle_minus_unwrapped_target(
                                       ss_dihedral_angle(xi, xj, xk, xl), targets[slot]);
  if (with_jacobian) {
    double3 gi, gj, gk, gl;
    ss_dihedral_angle_gradient(xi, xj, xk, xl, &gi, &gj, &gk, &gl);
    ss_store_gradient(jacobian, angle_offset, angle_weight, gi);
    ss_store_gradient(jacobian, angle_offset + 3, angle_weight, gj);
    ss_store_gradient(jacobian, angle_offset + 6, angle_weight, gk);
    ss_store_gradient(jacobian, angle_offset + 9, angle_weight, gl);
  }
}

/* Area residual of face `face` (and its Jacobian block when with_jacobian). */
SS_FN void ss_lta_face_residual(uint face, uint edge_count, SS_GLOBAL const double* x,
                                SS_GLOBAL const uint* faces, SS_GLOBAL const double* targets,
                                SS_GLOBAL const double* sqrt_weights, uint with_jacobian,
                                SS_GLOBAL double* residuals, SS_GLOBAL double* jacobian) {
  const uint slot = 2 * edge_count + face;
  const double weight = sqrt_weights[slot];
  const ulong offset = 18 * (ulong)edge_count + 9 * (ulong)face;
  if (weight == 0.0) {
    residuals[slot] = 0.0;
    if (with_jacobian) ss_clear_gradients(jacobian, offset, 9);
    return;
  }
  const double3 a = vload3(faces[3 * face], x);
  const double3 b = vload3(faces[3 * face + 1], x);
  const double3 c = vload3(faces[3 * face + 2], x);
  residuals[slot] = weight * (ss_triangle_area(a, b, c) - targets[slot]);
  if (with_jacobian) {
    double3 ga, gb, gc;
    ss_triangle_area_gradient(a, b, c, &ga, &gb, &gc);
    ss_store_gradient(jacobian, offset, weight, ga);
    ss_store_gradient(jacobian, offset + 3, weight, gb);
    ss_store_gradient(jacobian, offset + 6, weight, gc);
  }
}

/* Work item `item` of a residual pass: edges first, then faces. */
SS_ENTRY_FN void ss_lta_residual_item(uint item, uint edge_count, uint face_count,
                                SS_GLOBAL const double* x, SS_GLOBAL const uint* stencils,
                                SS_GLOBAL const uint* faces, SS_GLOBAL const double* targets,
                                SS_GLOBAL const double* sqrt_weights, uint with_jacobian,
                                SS_GLOBAL double* residuals, SS_GLOBAL double* jacobian) {
  if (item < edge_count)
    ss_lta_edge_residuals(item, edge_count, x, stencils, targets, sqrt_weights, with_jacobian,
                          residuals, jacobian);
  else if (item < edge_count + face_count)
    ss_lta_face_residual(item - edge_count, edge_count, x, faces, targets, sqrt_weights,
                         with_jacobian, residuals, jacobian);
}

#endif
