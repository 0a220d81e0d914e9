#pragma once
/// \file
/// Prolongation of coarse shells to the fine mesh by detail transfer (Fröhlich & Botsch 2011,
/// Fig. 11): a smooth fine base surface through the coarse vertices (thin-plate interpolation),
/// and the fine keyframes' details carried by per-face deformation gradients of that base: each
/// keyframe's fine triangles are deformed by how its own base surface deforms into the current
/// one, the results are blended over time between the keyframes, and a Poisson solve with the
/// coarse vertices held integrates them into the fine shell (deformation transfer, Sumner &
/// Popović 2004; Botsch et al. 2006). At a keyframe time, a coarse shell equal to the
/// keyframe's coarse vertices gives back the fine keyframe bit for bit.

#include <cstdint>
#include <optional>
#include <vector>

#include "mesh/topology.h"
#include "multires/constrained_system.h"
#include "multires/degeneration.h"
#include "multires/keyframe_blend.h"
#include "multires/quadrics.h"

namespace shellspline::multires {

/// Options of Prolongation.
struct ProlongationOptions {
  BlendKind blend = BlendKind::spline;  ///< how details are blended between keyframes
  bool repair = true;                   ///< repair degenerate triangles (else only count them)
  DegenerationOptions degeneration;
};

/// Degenerate triangles of one prolongated shell.
struct ProlongationReport {
  std::size_t degenerate = 0;  ///< found after the detail transfer
  std::size_t remaining = 0;   ///< left after the repair
};

/// Prolongates coarse shells of one hierarchy; set up once, then any number of shells.
class Prolongation {
 public:
  /// \param fine      fine connectivity
  /// \param fixed     fine fixed vertices (increasing); those not kept by the decimation are
  ///                  held at their position in the keyframe nearest in blend weight
  /// \param key_times fine keyframe times, strictly increasing
  /// \param key_poses fine keyframe shells, #V*3 each, without degenerate triangles
  /// \param kept      the hierarchy: coarse vertex c is fine vertex kept[c]
  /// \param period    the period of the coarse path's times, if it is periodic
  /// \throw Error (exit 3) for inconsistent keyframes or a mesh part without coarse vertices.
  Prolongation(const mesh::Topology& fine, const std::vector<std::uint32_t>& fixed,
               std::vector<std::int64_t> key_times, std::vector<std::vector<double>> key_poses,
               const std::vector<std::uint32_t>& kept, std::optional<std::int64_t> period,
               const ProlongationOptions& options);

  /// The fine shell at `time` for the coarse shell `coarse` (#kept*3), written to `fine`
  /// (#V*3). Kept vertices take the coarse positions. Thread-safe; the result depends only on
  /// the arguments and the setup, not on other calls.
  ProlongationReport prolongate(std::int64_t time, const std::vector<double>& coarse,
                                std::vector<double>& fine) const;

 private:
  /// Base surface and detail surface for constrained positions and keyframe weights.
  void detail_surface(const std::vector<double>& constrained_values,
                      const std::vector<double>& weights, std::vector<double>& base,
                      std::vector<double>& detailed) const;

  const mesh::Topology& topology_;
  ProlongationOptions options_;
  VertexFaces adjacency_;
  std::vector<std::uint32_t> coarse_of_;  ///< #V: coarse index, or no_index
  std::vector<char> movable_;             ///< #V: 0 for constrained vertices
  std::vector<char> unfixed_;             ///< #V: 0 for fixed vertices (a repair's last resort)
  CotangentLaplacian laplacian_;
  ConstrainedSystem thin_plate_;  ///< base surface: K M^-1 K
  ConstrainedSystem poisson_;     ///< reconstruction from target edge vectors: K
  std::vector<std::int64_t> key_times_;
  std::vector<std::vector<double>> key_poses_;
  /// Per keyframe, per face: the fine triangle's three sides (columns of a row-major 3x3) in
  /// the coordinates of the frame [e1 e2 n] of the face on the keyframe's base, or as they are
  /// where that base triangle is degenerate (key_side_transported_ 0: not turned with the base).
  std::vector<std::vector<double>> key_sides_;
  std::vector<std::vector<char>> key_side_transported_;
  std::vector<std::vector<double>> key_rebuilt_;  ///< detail_surface of each keyframe (#V*3)
  KeyframeBlend blend_;
  KeyframeShapes shapes_;
};

}  // namespace shellspline::multires
