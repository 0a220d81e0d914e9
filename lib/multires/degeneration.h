#pragma once
/// \file
/// Local degenerations of a prolongated shell (flipped or folded triangles, needles, collapsed
/// triangles), measured against the keyframes, and their local repair: the paper removes
/// such artefacts in a post-process too (section 8).

#include <cstdint>
#include <vector>

#include "mesh/topology.h"
#include "multires/quadrics.h"

namespace shellspline::multires {

/// Thresholds and effort of the degeneration check and repair.
struct DegenerationOptions {
  /// An interior edge whose dihedral angle differs from its expected (keyframe-blended) value
  /// by more than this (radians) is a fold; both its triangles count as degenerate.
  double fold_angle = 1.5707963267948966;  // 90 degrees
  /// A triangle whose quality (4 sqrt(3) area / sum of squared sides) is below this fraction of
  /// its worst keyframe quality is a needle.
  double needle_ratio = 0.1;
  /// A triangle whose area is below this fraction of its smallest keyframe area has collapsed.
  double area_ratio = 0.01;
  /// The repair moves the vertices within this many rings around the degenerate triangles.
  int rings = 2;
  /// At most this many Gauss-Newton steps per repair attempt.
  int iterations = 10;
};

/// Edge lengths, dihedral angles (0 on boundary edges) and areas of one shell.
struct ShellShape {
  std::vector<double> lengths;  ///< #E
  std::vector<double> angles;   ///< #E
  std::vector<double> areas;    ///< #F
};

/// The keyframes' shapes: what prolongated shells are measured against.
class KeyframeShapes {
 public:
  /// \param key_poses J >= 1 shells (#V*3 each) without degenerate triangles
  KeyframeShapes(const mesh::Topology& topology, const std::vector<std::vector<double>>& key_poses);

  /// The keyframe shapes blended with weights (J values): the expected shape of a shell.
  /// Angles are unwrapped over the keyframes first, so they blend without 2 pi jumps.
  void blend(const std::vector<double>& weights, ShellShape& out) const;

  const ShellShape& keyframe(std::size_t j) const { return keyframes_[j]; }
  const std::vector<double>& worst_quality() const { return worst_quality_; }  ///< #F
  const std::vector<double>& smallest_area() const { return smallest_area_; }  ///< #F

 private:
  std::vector<ShellShape> keyframes_;
  std::vector<double> worst_quality_, smallest_area_;
};

/// The shape of shell `x` (#V*3), angles in (-pi, pi].
void shell_shape(const mesh::Topology& topology, const std::vector<double>& x, ShellShape& out);

/// The degenerate triangles of shell `x` (#V*3) compared with `expected` (increasing).
std::vector<std::uint32_t> find_degenerate_faces(const mesh::Topology& topology,
                                                 const std::vector<double>& x,
                                                 const ShellShape& expected,
                                                 const KeyframeShapes& keyframes,
                                                 const DegenerationOptions& options);

/// Number of degenerate triangles before and after a repair.
struct RepairCount {
  std::size_t found = 0;
  std::size_t remaining = 0;
};

/// Repairs the degenerate triangles of `x` locally. A repair attempt moves the movable vertices
/// within a few rings of what is degenerate: from the best of a few starting points (x, its
/// details x - base shrunk, a relaxed region) by Gauss-Newton steps towards the expected shape
/// under the LΘA energy (weights from `reference`). Up to three attempts with `movable`, the
/// region two rings wider each time while that helps; if degenerations are left (a coarse shell
/// that is itself folded there), up to two more with `last_resort` (e.g. also the coarse
/// vertices). An attempt that leaves more degenerate triangles is undone. Vertices outside the
/// regions are not touched.
/// \param x           #V*3, repaired in place
/// \param base        #V*3 smooth base surface of x
/// \param movable     #V flags: vertices the first attempts may move
/// \param last_resort #V flags: vertices the last attempts may move (a superset of movable)
/// \param reference   shape of the keyframe whose weights the energy uses
RepairCount repair_degenerate_faces(const mesh::Topology& topology, const VertexFaces& adjacency,
                                    std::vector<double>& x, const std::vector<double>& base,
                                    const std::vector<char>& movable,
                                    const std::vector<char>& last_resort,
                                    const ShellShape& expected, const ShellShape& reference,
                                    const KeyframeShapes& keyframes,
                                    const DegenerationOptions& options);

}  // namespace shellspline::multires
