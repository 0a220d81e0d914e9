#pragma once
/// \file
/// The paper's synthetic keyframe sets, built in code (`fstack generate`): three ellipsoids
/// (Fig. 3), a flat hexagon with isometric folds (Fig. 10) and a bending bar (like the
/// cactus of Fig. 4).

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace shellspline::mesh {

/// Keyframes with one connectivity.
struct KeyframeSet {
  std::vector<std::uint32_t> faces;        ///< #F*3
  std::vector<std::vector<double>> poses;  ///< each #V*3
  std::vector<std::int64_t> times;         ///< one per pose, increasing
  std::vector<std::uint32_t> fixed;        ///< fixed vertices (may be empty)
  std::optional<std::int64_t> period;      ///< for periodic sets
};

/// Fig. 3: ellipsoids with half axes (2, 1, 1), (1, 1, 1), (1, 2, 1) at times 0, 6, 12, from an
/// octahedral sphere with `subdivision` segments per octant edge (4 n^2 + 2 vertices;
/// n = 11 gives 486). \pre subdivision >= 1
KeyframeSet ellipsoid_keyframes(int subdivision = 11);

/// Fig. 10: a regular hexagon of circumradius 1 cut into a triangular lattice with `rings`
/// rings of triangles around the centre (3 r^2 + 3 r + 1 vertices), folded isometrically by
/// `fold_angle` along its three main diagonals (D, E, F at times 0, 4, 8; period 12).
/// \pre rings >= 1
KeyframeSet hexagon_keyframes(int rings = 6, double fold_angle = 1.5);

/// A tube of height 1 and radius 0.1, `segments` vertices around and `rings` rings along, bent
/// by `bend_angle` towards +x at time 0, straight at time 10, bent towards +y at time 20; the
/// bottom ring is fixed. \pre segments >= 3, rings >= 2
KeyframeSet bar_keyframes(int segments = 16, int rings = 41, double bend_angle = 1.2);

/// The set named "ellipsoids", "hexagon" or "bar" with default parameters.
/// \throw Error (exit 2) for another name.
KeyframeSet synthetic_keyframes(const std::string& name);

}  // namespace shellspline::mesh
