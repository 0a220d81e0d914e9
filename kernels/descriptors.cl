/* LThetaA descriptors of one shell: one work item per edge or per face. */
#include "element_geometry.h"

__kernel void edge_descriptors(__global const double* x, __global const uint* stencils,
                               __global double* lengths, __global double* angles, uint edge_count) {
  const uint edge = (uint)get_global_id(0);
  if (edge < edge_count) ss_edge_descriptors(edge, x, stencils, lengths, angles);
}

__kernel void face_areas(__global const double* x, __global const uint* faces,
                         __global double* areas, uint face_count) {
  const uint face = (uint)get_global_id(0);
  if (face < face_count) ss_face_area(face, x, faces, areas);
}
