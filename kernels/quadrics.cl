/* Per-vertex error quadrics of every shell of a stack, for the simultaneous decimation: one
 * work item per (shell, vertex). Contraction into fused multiply-adds is off so that the
 * results are bit-identical to the CPU path, which runs the same element functions. */
#pragma OPENCL FP_CONTRACT OFF
#include "element_quadric.h"

__kernel void vertex_quadrics(__global const double* x, __global const uint* faces,
                              __global const uint* offsets, __global const uint* vertex_faces,
                              __global const uint* boundary_sides, double boundary_weight,
                              uint vertex_count, uint shell_count, __global double* quadrics) {
  const uint item = (uint)get_global_id(0);
  if (item >= vertex_count * shell_count) return;
  const uint shell = item / vertex_count;
  const uint vertex = item % vertex_count;
  ss_vertex_quadric(vertex, x + (size_t)shell * 3 * vertex_count, faces, offsets, vertex_faces,
                    boundary_sides, boundary_weight,
                    quadrics + (size_t)shell * SS_QUADRIC_SIZE * vertex_count);
}
