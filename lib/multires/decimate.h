#pragma once
/// \file
/// Simultaneous decimation of shells with one connectivity (paper, section 8): one sequence of
/// halfedge collapses applied to every shell, prioritised by the sum over the shells of the
/// Garland-Heckbert quadric error. A halfedge collapse u -> v removes u and keeps v where it
/// is, so the coarse vertices are a subset of the fine ones and their positions are copies.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "cl/runtime.h"
#include "mesh/topology.h"

namespace shellspline::multires {

/// Options of decimate().
struct DecimationOptions {
  /// Stop when this many vertices are left (or earlier, when no collapse is legal).
  std::size_t target_vertices = 1000;
  /// Refuse a collapse that turns the normal of a remaining face by more than this angle
  /// (radians) in any shell.
  double max_normal_change = 1.0471975511965976;  // 60 degrees
  /// Refuse a collapse that leaves a face whose quality 4 sqrt(3) area / (sum of squared sides)
  /// (1 equilateral, 0 degenerate) is below this in any shell, unless the face was worse before.
  double min_quality = 0.3;
  /// Weight of the boundary planes relative to the area-weighted face quadrics.
  double boundary_weight = 10.0;
  /// Never remove a fixed vertex. Otherwise a fixed vertex may only collapse into a fixed
  /// neighbour, so the fixed region is decimated within itself and stays fixed.
  bool keep_fixed = false;
  /// Compute the quadrics with the OpenCL kernel (else on the CPU); the result is the same.
  bool use_opencl = false;
};

/// The coarse mesh of decimate().
struct Decimation {
  std::vector<std::uint32_t> kept;  ///< #Vc: coarse vertex c is fine vertex kept[c] (increasing)
  std::vector<std::uint32_t>
      faces;  ///< #Fc*3 coarse vertex indices, same orientation as the fine faces
  std::vector<std::uint32_t> fixed;  ///< coarse indices of the kept fixed vertices (increasing)
  std::size_t collapses = 0;         ///< halfedge collapses performed
  double error = 0;                  ///< the largest summed quadric error of a performed collapse
};

/// Decimates `poses` simultaneously.
/// \param topology validated fine connectivity
/// \param poses    S >= 1 shells, each #V*3 positions without degenerate triangles
/// \param fixed    fine fixed vertex indices, increasing
/// \pre options.target_vertices >= 1
/// \return the coarse mesh; it has target_vertices vertices unless no further collapse was
///         legal (then more). Deterministic: ties are broken by vertex index, and the result
///         does not depend on the thread count or on use_opencl.
/// \throw Error (exit 5) on OpenCL failures.
Decimation decimate(const mesh::Topology& topology, const std::vector<std::vector<double>>& poses,
                    const std::vector<std::uint32_t>& fixed, const DecimationOptions& options,
                    opencl::Runtime& runtime);

/// The positions of the kept vertices: #kept*3 copies out of `positions` (#V*3).
std::vector<double> restrict_positions(const std::vector<double>& positions,
                                       const std::vector<std::uint32_t>& kept);

}  // namespace shellspline::multires
