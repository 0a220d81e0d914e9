#pragma once
/// \file
/// Garland-Heckbert error quadrics per vertex and shell (kernels/element_quadric.h), computed
/// by the OpenCL kernel of kernels/quadrics.cl or by the same element functions on the CPU.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cl/runtime.h"
#include "mesh/topology.h"

namespace shellspline::multires {

/// Values per quadric (the upper triangle of a symmetric 4x4 matrix).
inline constexpr std::size_t quadric_size = 10;

/// The faces around every vertex, in increasing face order (compressed rows).
struct VertexFaces {
  std::vector<std::uint32_t> offsets;  ///< #V+1
  std::vector<std::uint32_t> faces;    ///< #F*3 face indices
};

/// \param topology a validated topology
VertexFaces vertex_face_adjacency(const mesh::Topology& topology);

/// Per side of every face, whether it is a boundary side: bit s of entry f for side (s, s+1).
std::vector<std::uint32_t> boundary_side_masks(const mesh::Topology& topology);

/// The quadric of every vertex in every shell: the area-weighted plane quadrics of its faces
/// plus, at boundary sides, planes perpendicular to the face weighted by boundary_weight times
/// the squared side length.
/// \param poses      S shells, each #V*3 positions without degenerate triangles
/// \param use_opencl run the kernel (needs runtime.uses_opencl()) or the CPU path
/// \return S*#V*10 values, shell-major: the quadric of vertex v in shell s starts at
///         (s * #V + v) * 10. Both paths give the same bits.
/// \throw Error (exit 5) on OpenCL failures.
std::vector<double> vertex_quadrics(const mesh::Topology& topology,
                                    const std::vector<std::vector<double>>& poses,
                                    double boundary_weight, opencl::Runtime& runtime,
                                    bool use_opencl);

}  // namespace shellspline::multires
