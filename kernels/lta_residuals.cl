/* Residuals and Jacobian blocks of the LThetaA reconstruction: one work item per edge or face
 * (kernels/lta_residuals.h). */
#include "lta_residuals.h"

__kernel void lta_residuals(__global const double* x, __global const uint* stencils,
                            __global const uint* faces, __global const double* targets,
                            __global const double* sqrt_weights, uint edge_count, uint face_count,
                            uint with_jacobian, __global double* residuals,
                            __global double* jacobian) {
  const uint item = (uint)get_global_id(0);
  ss_lta_residual_item(item, edge_count, face_count, x, stencils, faces, targets, sqrt_weights,
                       with_jacobian, residuals, jacobian);
}
