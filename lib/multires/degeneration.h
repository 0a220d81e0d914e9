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
  /// At most this many Gauss-Newton steps per repair.
  int iterations = 20;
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

/// Repairs the degenerate triangles of `x` locally: the movable vertices within options.rings
/// rings of them first have their details (x - base) shrunk until the region is free of
/// degenerations (or to the base), then a few Gauss-Newton steps move them towards the
/// expected shape under the LΘA energy (weights from `reference`), never accepting a step that
/// adds a degeneration. Vertices outside the region and unmovable ones are not touched.
/// \param x         #V*3, repaired in place
/// \param base      #V*3 smooth base surface of x
/// \param movable   #V flags: 0 for vertices that must keep their positions
/// \param reference shape of the keyframe whose weights the energy uses
/// \return the number of degenerate triangles found before the repair and left after it.
struct RepairCount {
  std::size_t found = 0;
  std::size_t remaining = 0;
};
RepairCount repair_degenerate_faces(const mesh::Topology& topology, const VertexFaces& adjacency,
                                    std::vector<double>& x, const std::vector<double>& base,
                                    const std::vector<char>& movable, const ShellShape& expected,
                                    const ShellShape& reference, const KeyframeShapes& keyframes,
                                    const DegenerationOptions& options);

}  // namespace shellspline::multires
