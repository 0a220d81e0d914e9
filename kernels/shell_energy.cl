/* Discrete-shells energy W[s, t]: one work item per element of one colour (elements of a
 * colour share no vertex, so their scatters never meet). With want == SS_WANT_VALUE nothing is
 * scattered and a launch may cover every element. */
#include "element_shell_energy.h"

__kernel void shell_edge_terms(__global const double* s, __global const double* t,
                               __global const uint* stencils, __global const uint* order,
                               uint begin, uint count, double mu, uint want,
                               __global const uint* rank_lower, __global const uint* rank_full,
                               __global const uint* outer_lower, __global const uint* outer_full,
                               __global double* gradient_1, __global double* gradient_2,
                               __global double* hessian_11, __global double* hessian_22,
                               __global double* hessian_12, __global double* element_values,
                               uint value_offset, double eta) {
  const uint item = (uint)get_global_id(0);
  if (item >= count) return;
  const uint edge = order[begin + item];
  element_values[value_offset + edge] = ss_shell_edge_element(
      edge, s, t, stencils, mu, eta, want, rank_lower, rank_full, outer_lower, outer_full,
      gradient_1, gradient_2, hessian_11, hessian_22, hessian_12);
}

__kernel void shell_face_terms(__global const double* s, __global const double* t,
                               __global const uint* faces, __global const uint* order,
                               uint begin, uint count, double lambda, uint want,
                               __global const uint* rank_lower, __global const uint* rank_full,
                               __global const uint* outer_lower, __global const uint* outer_full,
                               __global double* gradient_1, __global double* gradient_2,
                               __global double* hessian_11, __global double* hessian_22,
                               __global double* hessian_12, __global double* element_values,
                               uint value_offset, double unused) {
  (void)unused;
  const uint item = (uint)get_global_id(0);
  if (item >= count) return;
  const uint face = order[begin + item];
  element_values[value_offset + face] = ss_shell_face_element(
      face, s, t, faces, lambda, want, rank_lower, rank_full, outer_lower, outer_full, gradient_1,
      gradient_2, hessian_11, hessian_22, hessian_12);
}
