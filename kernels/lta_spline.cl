/* LThetaA spline systems: one work item per descriptor (kernels/lta_spline.h). */
#include "lta_spline.h"

__kernel void lta_spline_solve(uint count, uint frames, uint periodic, __global const uint* is_key,
                               __global const double* weights, __global double* values,
                               __global double* scratch) {
  const uint d = (uint)get_global_id(0);
  if (d < count) ss_lta_spline_solve(d, count, frames, periodic, is_key, weights, values, scratch);
}
