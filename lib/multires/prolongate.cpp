#include "multires/prolongate.h"

#include <algorithm>
#include <cmath>

#include "cl/element_shim.h"
#include "common/error.h"
#include "common/parallel.h"

namespace shellspline::multires {
namespace {

using element::double3;

/// K M^-1 K: the thin-plate (bi-Laplacian) energy of the averaged cotangent Laplacian.
Eigen::SparseMatrix<double> thin_plate_matrix(const CotangentLaplacian& laplacian) {
  Eigen::VectorXd inverse_area(Eigen::Index(laplacian.vertex_areas.size()));
  for (std::size_t v = 0; v < laplacian.vertex_areas.size(); ++v)
    inverse_area[Eigen::Index(v)] = 1.0 / laplacian.vertex_areas[v];
  return laplacian.stiffness * inverse_area.asDiagonal() * laplacian.stiffness;
}

/// The constrained vertices of the base surface: the kept ones and the fixed ones, increasing.
std::vector<std::uint32_t> constrained_vertices(const std::vector<std::uint32_t>& kept,
                                                const std::vector<std::uint32_t>& fixed) {
  std::vector<std::uint32_t> all;
  std::set_union(kept.begin(), kept.end(), fixed.begin(), fixed.end(), std::back_inserter(all));
  return all;
}

/// The frame [e1 e2 n] of triangle (a, b, c) as a row-major 3x3 matrix with the columns
/// e1 = b - a, e2 = c - a and the normal scaled to the square root of twice the area (so that
/// it scales like the sides).
void triangle_frame(double3 a, double3 b, double3 c, double* m) {
  const double3 e1 = b - a, e2 = c - a;
  const double3 cross = element::cross(e1, e2);
  const double norm = element::length(cross);
  const double3 n = norm > 0 ? cross / std::sqrt(norm) : element::make_double3(0, 0, 0);
  const double columns[3][3] = {{e1.x, e1.y, e1.z}, {e2.x, e2.y, e2.z}, {n.x, n.y, n.z}};
  for (int r = 0; r < 3; ++r)
    for (int col = 0; col < 3; ++col) m[3 * r + col] = columns[col][r];
}

/// Inverse of the row-major 3x3 matrix m into `inverse`; false (and zeros) when m is singular
/// relative to the size of its columns.
bool invert(const double* m, double* inverse) {
  const double c00 = m[4] * m[8] - m[5] * m[7];
  const double c01 = m[5] * m[6] - m[3] * m[8];
  const double c02 = m[3] * m[7] - m[4] * m[6];
  const double det = m[0] * c00 + m[1] * c01 + m[2] * c02;
  double scale = 1.0;
  for (int col = 0; col < 3; ++col)
    scale *= std::sqrt(m[col] * m[col] + m[3 + col] * m[3 + col] + m[6 + col] * m[6 + col]);
  if (!(std::abs(det) > 1e-12 * scale)) {
    std::fill(inverse, inverse + 9, 0.0);
    return false;
  }
  const double adjugate[9] = {c00, m[2] * m[7] - m[1] * m[8], m[1] * m[5] - m[2] * m[4],
                              c01, m[0] * m[8] - m[2] * m[6], m[2] * m[3] - m[0] * m[5],
                              c02, m[1] * m[6] - m[0] * m[7], m[0] * m[4] - m[1] * m[3]};
  for (int i = 0; i < 9; ++i) inverse[i] = adjugate[i] / det;
  return true;
}

}  // namespace

Prolongation::Prolongation(const mesh::Topology& fine, const std::vector<std::uint32_t>& fixed,
                           std::vector<std::int64_t> key_times,
                           std::vector<std::vector<double>> key_poses,
                           const std::vector<std::uint32_t>& kept,
                           std::optional<std::int64_t> period, const ProlongationOptions& options)
    : topology_(fine),
      options_(options),
      adjacency_(vertex_face_adjacency(fine)),
      coarse_of_(fine.vertex_count, mesh::no_index),
      movable_(fine.vertex_count, 1),
      unfixed_(fine.vertex_count, 1),
      laplacian_(cotangent_laplacian(fine, key_poses)),
      thin_plate_(fine, thin_plate_matrix(laplacian_), constrained_vertices(kept, fixed)),
      poisson_(fine, laplacian_.stiffness, thin_plate_.constrained()),
      key_times_(std::move(key_times)),
      key_poses_(std::move(key_poses)),
      blend_(key_times_, options.blend, period),
      shapes_(fine, key_poses_) {
  const std::size_t key_count = key_poses_.size();
  const std::vector<std::uint32_t>& constrained = thin_plate_.constrained();
  // Step 1: who is held where.
  for (std::size_t c = 0; c < kept.size(); ++c) coarse_of_[kept[c]] = static_cast<std::uint32_t>(c);
  for (const std::uint32_t v : constrained) movable_[v] = 0;
  for (const std::uint32_t v : fixed) unfixed_[v] = 0;

  // Step 2: the base surface of every keyframe through its own constrained vertices, and the
  // keyframe's fine triangle sides in the frames of its base triangles.
  std::vector<std::vector<double>> values(key_count);
  key_sides_.assign(key_count, std::vector<double>(9 * fine.face_count()));
  key_side_transported_.assign(key_count, std::vector<char>(fine.face_count()));
  parallel_for(key_count, [&](std::size_t j) {
    values[j].resize(3 * constrained.size());
    for (std::size_t k = 0; k < constrained.size(); ++k)
      for (int a = 0; a < 3; ++a) values[j][3 * k + a] = key_poses_[j][3 * constrained[k] + a];
    std::vector<double> base;
    thin_plate_.solve(values[j], {}, base);
    const double* x = key_poses_[j].data();
    for (std::size_t f = 0; f < fine.face_count(); ++f) {
      const std::uint32_t* v = &fine.faces[3 * f];
      double frame[9], inverse[9];
      triangle_frame(element::vload3(v[0], base.data()), element::vload3(v[1], base.data()),
                     element::vload3(v[2], base.data()), frame);
      const bool transported = invert(frame, inverse);
      key_side_transported_[j][f] = transported;
      double* sides = &key_sides_[j][9 * f];  // row-major, column c = side c
      for (int c = 0; c < 3; ++c) {
        const double3 side =
            element::vload3(v[(c + 2) % 3], x) - element::vload3(v[(c + 1) % 3], x);
        const double s[3] = {side.x, side.y, side.z};
        for (int r = 0; r < 3; ++r)
          sides[3 * r + c] = transported ? inverse[3 * r] * s[0] + inverse[3 * r + 1] * s[1] +
                                               inverse[3 * r + 2] * s[2]
                                         : s[r];
      }
    }
  });

  // Step 3: each keyframe rebuilt from its details by the very computation prolongate() does,
  // so that a keyframe's own coarse shell reproduces it exactly.
  key_rebuilt_.resize(key_count);
  parallel_for(key_count, [&](std::size_t j) {
    std::vector<double> weights(key_count, 0.0), base;
    weights[j] = 1.0;
    detail_surface(values[j], weights, base, key_rebuilt_[j]);
  });
}

void Prolongation::detail_surface(const std::vector<double>& constrained_values,
                                  const std::vector<double>& weights, std::vector<double>& base,
                                  std::vector<double>& detailed) const {
  // Step 1: the base surface through the constrained positions.
  thin_plate_.solve(constrained_values, {}, base);

  // Step 2: target side vectors: every keyframe's fine triangle deformed by the deformation
  // gradient F F_j^-1 of its base triangle (F the frame on the current base, F_j on the
  // keyframe's), blended with the keyframe weights. With the sides stored in base-frame
  // coordinates F_j^-1 S_j, that is F times their blend; their cotangent-weighted divergence is
  // the load of the Poisson reconstruction.
  std::vector<double> load(3 * topology_.vertex_count, 0.0);
  for (std::size_t f = 0; f < topology_.face_count(); ++f) {
    const std::uint32_t* v = &topology_.faces[3 * f];
    double relative[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0}, absolute[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
    for (std::size_t j = 0; j < weights.size(); ++j) {
      if (weights[j] == 0) continue;
      double* sum = key_side_transported_[j][f] ? relative : absolute;
      const double* sides = &key_sides_[j][9 * f];
      for (int i = 0; i < 9; ++i) sum[i] += weights[j] * sides[i];
    }
    double frame[9];
    triangle_frame(element::vload3(v[0], base.data()), element::vload3(v[1], base.data()),
                   element::vload3(v[2], base.data()), frame);
    for (int c = 0; c < 3; ++c) {
      // Column c of frame * relative + absolute: the target for side (c+1) -> (c+2).
      double side[3];
      for (int r = 0; r < 3; ++r)
        side[r] = frame[3 * r] * relative[c] + frame[3 * r + 1] * relative[3 + c] +
                  frame[3 * r + 2] * relative[6 + c] + absolute[3 * r + c];
      const double w = laplacian_.corner_weights[3 * f + c];
      const std::uint32_t from = v[(c + 1) % 3], to = v[(c + 2) % 3];
      for (int r = 0; r < 3; ++r) {
        load[3 * to + r] += w * side[r];
        load[3 * from + r] -= w * side[r];
      }
    }
  }

  // Step 3: the fine shell whose sides best match the targets, constrained vertices held.
  poisson_.solve(constrained_values, load, detailed);
}

ProlongationReport Prolongation::prolongate(std::int64_t time, const std::vector<double>& coarse,
                                            std::vector<double>& fine) const {
  const std::size_t n = topology_.vertex_count;
  const std::vector<std::uint32_t>& constrained = thin_plate_.constrained();
  // Step 1: keyframe weights; the anchor is the keyframe of largest weight.
  const std::vector<double> weights = blend_.weights(time);
  const std::size_t anchor =
      static_cast<std::size_t>(std::max_element(weights.begin(), weights.end()) - weights.begin());
  const std::vector<double>& anchor_pose = key_poses_[anchor];
  const std::vector<double>& anchor_rebuilt = key_rebuilt_[anchor];

  // Step 2: the constrained positions: coarse vertices from the coarse shell, fixed vertices
  // that the decimation removed from the anchor keyframe.
  std::vector<double> values(3 * constrained.size());
  for (std::size_t k = 0; k < constrained.size(); ++k) {
    const std::uint32_t v = constrained[k];
    const bool is_coarse = coarse_of_[v] != mesh::no_index;
    for (int a = 0; a < 3; ++a)
      values[3 * k + a] = is_coarse ? coarse[3 * coarse_of_[v] + a] : anchor_pose[3 * v + a];
  }

  // Step 3: the detail surface, written relative to the anchor keyframe: the anchor pose plus
  // how far the detail surface is from the anchor's own rebuilt detail surface (plus the
  // blended rebuild residuals of the other keyframes). Where that correction is zero, as at
  // the anchor's own time and coarse shell, the keyframe comes back bit for bit.
  std::vector<double> base, detailed;
  detail_surface(values, weights, base, detailed);
  fine.resize(3 * n);
  for (std::size_t v = 0; v < n; ++v)
    for (int a = 0; a < 3; ++a) {
      const std::size_t i = 3 * v + a;
      if (!movable_[v]) {
        fine[i] = detailed[i];
        continue;
      }
      double correction = detailed[i] - anchor_rebuilt[i];
      for (std::size_t j = 0; j < weights.size(); ++j)
        if (j != anchor && weights[j] != 0)
          correction += weights[j] * ((key_poses_[j][i] - key_rebuilt_[j][i]) -
                                      (anchor_pose[i] - anchor_rebuilt[i]));
      fine[i] = correction == 0 ? anchor_pose[i] : anchor_pose[i] + correction;
    }

  // Step 4: degenerate triangles against the blended keyframe shapes, repaired locally.
  ShellShape expected;
  shapes_.blend(weights, expected);
  ProlongationReport report;
  if (options_.repair) {
    const RepairCount count =
        repair_degenerate_faces(topology_, adjacency_, fine, base, movable_, unfixed_, expected,
                                shapes_.keyframe(anchor), shapes_, options_.degeneration);
    report.degenerate = count.found;
    report.remaining = count.remaining;
  } else {
    report.degenerate = report.remaining =
        find_degenerate_faces(topology_, fine, expected, shapes_, options_.degeneration).size();
  }
  return report;
}

}  // namespace shellspline::multires
