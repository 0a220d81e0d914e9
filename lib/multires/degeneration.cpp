#include "multires/degeneration.h"

#include <Eigen/SparseCholesky>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "cl/element_shim.h"
#include "multires/triangle_quality.h"
#include "shells/descriptors.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_geometry.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::multires {
namespace {

using element::double3;
constexpr double two_pi = 2.0 * M_PI;

double3 point(const std::vector<double>& x, std::uint32_t v) {
  return element::vload3(v, x.data());
}

/// `angle` moved by a multiple of 2 pi to the value nearest `near`.
double unwrapped(double angle, double near) {
  return angle + two_pi * std::round((near - angle) / two_pi);
}

double face_quality(const mesh::Topology& topology, const std::vector<double>& x, std::size_t f) {
  const std::uint32_t* v = &topology.faces[3 * f];
  return triangle_quality(point(x, v[0]), point(x, v[1]), point(x, v[2]));
}

double face_area(const mesh::Topology& topology, const std::vector<double>& x, std::size_t f) {
  const std::uint32_t* v = &topology.faces[3 * f];
  return element::ss_triangle_area(point(x, v[0]), point(x, v[1]), point(x, v[2]));
}

double edge_angle(const mesh::Topology& topology, const std::vector<double>& x, std::size_t e) {
  const std::uint32_t* s = &topology.bending_stencils[4 * e];
  return element::ss_dihedral_angle(point(x, s[0]), point(x, s[1]), point(x, s[2]), point(x, s[3]));
}

/// Marks the degenerate faces among `faces`, and both faces of every fold among `edges`.
void mark_degenerate(const mesh::Topology& topology, const std::vector<double>& x,
                     const ShellShape& expected, const KeyframeShapes& keyframes,
                     const DegenerationOptions& options, const std::vector<std::uint32_t>& edges,
                     const std::vector<std::uint32_t>& faces, std::vector<char>& marked) {
  for (const std::uint32_t e : edges) {
    if (topology.is_boundary_edge(e)) continue;
    const double target = expected.angles[e];
    if (!(std::abs(unwrapped(edge_angle(topology, x, e), target) - target) <= options.fold_angle)) {
      marked[topology.edge_faces[2 * e]] = 1;
      marked[topology.edge_faces[2 * e + 1]] = 1;
    }
  }
  for (const std::uint32_t f : faces)
    if (!(face_area(topology, x, f) > options.area_ratio * keyframes.smallest_area()[f]) ||
        !(face_quality(topology, x, f) >= options.needle_ratio * keyframes.worst_quality()[f]))
      marked[f] = 1;
}

std::vector<std::uint32_t> all_indices(std::size_t count) {
  std::vector<std::uint32_t> indices(count);
  std::iota(indices.begin(), indices.end(), 0u);
  return indices;
}

/// The local problem of one repair: the free vertices, the descriptors that depend on them
/// and their LΘA weights, and the faces whose degeneration status they can change.
struct RepairRegion {
  std::vector<std::uint32_t> free;     ///< movable vertices of the region
  std::vector<std::int32_t> index;     ///< #V: position in `free`, or -1
  std::vector<std::uint32_t> faces;    ///< faces with a free corner (area terms)
  std::vector<std::uint32_t> edges;    ///< edges of those faces (length and angle terms)
  std::vector<std::uint32_t> watched;  ///< faces next to those edges (degeneration checks)
  std::vector<double> length_weights, angle_weights, area_weights;  ///< per entry of edges/faces
};

RepairRegion make_region(const mesh::Topology& topology, const VertexFaces& adjacency,
                         const std::vector<std::uint32_t>& degenerate,
                         const std::vector<char>& movable, const ShellShape& reference, int rings) {
  RepairRegion region;
  // Step 1: the corners of the degenerate faces, grown by `rings` rings; keep the movable ones.
  std::vector<char> in_region(topology.vertex_count, 0);
  std::vector<std::uint32_t> layer;
  for (const std::uint32_t f : degenerate)
    for (int c = 0; c < 3; ++c) {
      const std::uint32_t v = topology.faces[3 * f + c];
      if (!in_region[v]) layer.push_back(v);
      in_region[v] = 1;
    }
  for (int ring = 0; ring < rings; ++ring) {
    std::vector<std::uint32_t> next;
    for (const std::uint32_t v : layer)
      for (std::uint32_t p = adjacency.offsets[v]; p < adjacency.offsets[v + 1]; ++p)
        for (int c = 0; c < 3; ++c) {
          const std::uint32_t w = topology.faces[3 * adjacency.faces[p] + c];
          if (!in_region[w]) next.push_back(w);
          in_region[w] = 1;
        }
    layer.swap(next);
  }
  region.index.assign(topology.vertex_count, -1);
  for (std::uint32_t v = 0; v < topology.vertex_count; ++v)
    if (in_region[v] && movable[v]) {
      region.index[v] = std::int32_t(region.free.size());
      region.free.push_back(v);
    }

  // Step 2: the faces and edges whose descriptors move with the free vertices.
  std::vector<char> face_seen(topology.face_count(), 0), edge_seen(topology.edge_count(), 0);
  for (const std::uint32_t v : region.free)
    for (std::uint32_t p = adjacency.offsets[v]; p < adjacency.offsets[v + 1]; ++p) {
      const std::uint32_t f = adjacency.faces[p];
      if (face_seen[f]) continue;
      face_seen[f] = 1;
      region.faces.push_back(f);
    }
  std::sort(region.faces.begin(), region.faces.end());
  for (const std::uint32_t f : region.faces)
    for (int s = 0; s < 3; ++s) {
      const std::uint32_t e = topology.face_edges[3 * f + s];
      if (!edge_seen[e]) region.edges.push_back(e);
      edge_seen[e] = 1;
    }
  std::sort(region.edges.begin(), region.edges.end());
  std::vector<char> watched(topology.face_count(), 0);
  for (const std::uint32_t e : region.edges) {
    watched[topology.edge_faces[2 * e]] = 1;
    if (!topology.is_boundary_edge(e)) watched[topology.edge_faces[2 * e + 1]] = 1;
  }
  for (std::uint32_t f = 0; f < topology.face_count(); ++f)
    if (watched[f]) region.watched.push_back(f);

  // Step 3: LΘA weights of the reference shell; the bending weight is the region's mean
  // reference face area, which balances bending against membrane terms at any scale.
  double mean_area = 0;
  for (const std::uint32_t f : region.faces) mean_area += reference.areas[f];
  mean_area /= double(std::max<std::size_t>(region.faces.size(), 1));
  for (const std::uint32_t e : region.edges) {
    const std::uint32_t f1 = topology.edge_faces[2 * e];
    const std::uint32_t f2 = topology.edge_faces[2 * e + 1];
    const double area_measure =
        (reference.areas[f1] + (topology.is_boundary_edge(e) ? 0.0 : reference.areas[f2])) / 3.0;
    const double length = reference.lengths[e];
    region.length_weights.push_back(area_measure / (length * length));
    region.angle_weights.push_back(
        topology.is_boundary_edge(e) ? 0.0 : mean_area * length * length / area_measure);
  }
  for (const std::uint32_t f : region.faces)
    region.area_weights.push_back(1.0 / reference.areas[f]);
  return region;
}

/// Gauss-Newton on the local LΘA energy of a region.
class RegionSolver {
 public:
  RegionSolver(const mesh::Topology& topology, const RepairRegion& region,
               const ShellShape& expected)
      : topology_(topology), region_(region), expected_(expected) {}

  double energy(const std::vector<double>& x) const {
    double total = 0;
    for (std::size_t k = 0; k < region_.edges.size(); ++k) {
      const std::uint32_t e = region_.edges[k];
      const std::uint32_t* ij = &topology_.edge_vertices[2 * e];
      const double dl =
          element::ss_edge_length(point(x, ij[0]), point(x, ij[1])) - expected_.lengths[e];
      total += region_.length_weights[k] * dl * dl;
      if (region_.angle_weights[k] == 0) continue;
      const double target = expected_.angles[e];
      const double da = unwrapped(edge_angle(topology_, x, e), target) - target;
      total += region_.angle_weights[k] * da * da;
    }
    for (std::size_t k = 0; k < region_.faces.size(); ++k) {
      const double da =
          face_area(topology_, x, region_.faces[k]) - expected_.areas[region_.faces[k]];
      total += region_.area_weights[k] * da * da;
    }
    return total;
  }

  /// The Gauss-Newton system J^T J and J^T r of the energy at x.
  void linearize(const std::vector<double>& x, Eigen::SparseMatrix<double>& normal,
                 Eigen::VectorXd& gradient) const {
    const auto size = Eigen::Index(3 * region_.free.size());
    std::vector<Eigen::Triplet<double>> entries;
    entries.reserve(180 * region_.edges.size() + 81 * region_.faces.size());
    gradient = Eigen::VectorXd::Zero(size);
    const auto add = [&](double weight, double residual, const std::uint32_t* vertices,
                         const double3* gradients, int count) {
      for (int a = 0; a < count; ++a) {
        const std::int32_t ia = region_.index[vertices[a]];
        if (ia < 0) continue;
        const double ga[3] = {gradients[a].x, gradients[a].y, gradients[a].z};
        for (int r = 0; r < 3; ++r) gradient[3 * ia + r] += weight * residual * ga[r];
        for (int b = 0; b < count; ++b) {
          const std::int32_t ib = region_.index[vertices[b]];
          if (ib < 0) continue;
          const double gb[3] = {gradients[b].x, gradients[b].y, gradients[b].z};
          for (int r = 0; r < 3; ++r)
            for (int c = 0; c < 3; ++c)
              entries.emplace_back(3 * ia + r, 3 * ib + c, weight * ga[r] * gb[c]);
        }
      }
    };
    for (std::size_t k = 0; k < region_.edges.size(); ++k) {
      const std::uint32_t e = region_.edges[k];
      const std::uint32_t* s = &topology_.bending_stencils[4 * e];
      double3 g[4];
      const double3 xi = point(x, s[0]), xj = point(x, s[1]);
      element::ss_edge_length_gradient(xi, xj, &g[0], &g[1]);
      add(region_.length_weights[k], element::ss_edge_length(xi, xj) - expected_.lengths[e], s, g,
          2);
      if (region_.angle_weights[k] == 0) continue;
      const double3 xk = point(x, s[2]), xl = point(x, s[3]);
      element::ss_dihedral_angle_gradient(xi, xj, xk, xl, &g[0], &g[1], &g[2], &g[3]);
      const double target = expected_.angles[e];
      add(region_.angle_weights[k],
          unwrapped(element::ss_dihedral_angle(xi, xj, xk, xl), target) - target, s, g, 4);
    }
    for (std::size_t k = 0; k < region_.faces.size(); ++k) {
      const std::uint32_t f = region_.faces[k];
      const std::uint32_t* v = &topology_.faces[3 * f];
      double3 g[3];
      const double3 a = point(x, v[0]), b = point(x, v[1]), c = point(x, v[2]);
      element::ss_triangle_area_gradient(a, b, c, &g[0], &g[1], &g[2]);
      add(region_.area_weights[k], element::ss_triangle_area(a, b, c) - expected_.areas[f], v, g,
          3);
    }
    normal.resize(size, size);
    normal.setFromTriplets(entries.begin(), entries.end());
  }

 private:
  const mesh::Topology& topology_;
  const RepairRegion& region_;
  const ShellShape& expected_;
};

}  // namespace

void shell_shape(const mesh::Topology& topology, const std::vector<double>& x, ShellShape& out) {
  out.lengths.resize(topology.edge_count());
  out.angles.resize(topology.edge_count());
  out.areas.resize(topology.face_count());
  for (std::size_t e = 0; e < topology.edge_count(); ++e)
    element::ss_edge_descriptors(static_cast<element::uint>(e), x.data(),
                                 topology.bending_stencils.data(), out.lengths.data(),
                                 out.angles.data());
  for (std::size_t f = 0; f < topology.face_count(); ++f)
    element::ss_face_area(static_cast<element::uint>(f), x.data(), topology.faces.data(),
                          out.areas.data());
}

KeyframeShapes::KeyframeShapes(const mesh::Topology& topology,
                               const std::vector<std::vector<double>>& key_poses)
    : keyframes_(key_poses.size()),
      worst_quality_(topology.face_count(), 1.0),
      smallest_area_(topology.face_count(), 0.0) {
  for (std::size_t j = 0; j < key_poses.size(); ++j) {
    shell_shape(topology, key_poses[j], keyframes_[j]);
    if (j > 0) shells::unwrap_angles(keyframes_[j].angles, keyframes_[j - 1].angles);
    for (std::size_t f = 0; f < topology.face_count(); ++f) {
      worst_quality_[f] = std::min(worst_quality_[f], face_quality(topology, key_poses[j], f));
      smallest_area_[f] =
          j == 0 ? keyframes_[j].areas[f] : std::min(smallest_area_[f], keyframes_[j].areas[f]);
    }
  }
}

void KeyframeShapes::blend(const std::vector<double>& weights, ShellShape& out) const {
  const ShellShape& first = keyframes_.front();
  out.lengths.assign(first.lengths.size(), 0.0);
  out.angles.assign(first.angles.size(), 0.0);
  out.areas.assign(first.areas.size(), 0.0);
  for (std::size_t j = 0; j < keyframes_.size(); ++j) {
    const double w = weights[j];
    if (w == 0) continue;
    for (std::size_t e = 0; e < out.lengths.size(); ++e) {
      out.lengths[e] += w * keyframes_[j].lengths[e];
      out.angles[e] += w * keyframes_[j].angles[e];
    }
    for (std::size_t f = 0; f < out.areas.size(); ++f) out.areas[f] += w * keyframes_[j].areas[f];
  }
}

std::vector<std::uint32_t> find_degenerate_faces(const mesh::Topology& topology,
                                                 const std::vector<double>& x,
                                                 const ShellShape& expected,
                                                 const KeyframeShapes& keyframes,
                                                 const DegenerationOptions& options) {
  std::vector<char> marked(topology.face_count(), 0);
  mark_degenerate(topology, x, expected, keyframes, options, all_indices(topology.edge_count()),
                  all_indices(topology.face_count()), marked);
  std::vector<std::uint32_t> faces;
  for (std::uint32_t f = 0; f < topology.face_count(); ++f)
    if (marked[f]) faces.push_back(f);
  return faces;
}

namespace {

/// Moves the free vertices of the region to the average of their neighbours (solving the
/// uniform graph Laplacian with the other vertices held). False when the system is singular
/// (a region without held neighbours).
bool relax_region(const mesh::Topology& topology, const VertexFaces& adjacency,
                  const RepairRegion& region, std::vector<double>& x) {
  const auto n = Eigen::Index(region.free.size());
  std::vector<Eigen::Triplet<double>> entries;
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(n, 3);
  std::vector<std::uint32_t> neighbours;
  for (std::size_t k = 0; k < region.free.size(); ++k) {
    const std::uint32_t v = region.free[k];
    neighbours.clear();
    for (std::uint32_t p = adjacency.offsets[v]; p < adjacency.offsets[v + 1]; ++p)
      for (int c = 0; c < 3; ++c) {
        const std::uint32_t w = topology.faces[3 * adjacency.faces[p] + c];
        if (w != v) neighbours.push_back(w);
      }
    std::sort(neighbours.begin(), neighbours.end());
    neighbours.erase(std::unique(neighbours.begin(), neighbours.end()), neighbours.end());
    const auto row = Eigen::Index(k);
    entries.emplace_back(row, row, double(neighbours.size()));
    for (const std::uint32_t w : neighbours) {
      if (region.index[w] >= 0) {
        entries.emplace_back(row, region.index[w], -1.0);
      } else {
        for (int a = 0; a < 3; ++a) rhs(row, a) += x[3 * w + a];
      }
    }
  }
  Eigen::SparseMatrix<double> laplacian(n, n);
  laplacian.setFromTriplets(entries.begin(), entries.end());
  const Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> factor(laplacian);
  if (factor.info() != Eigen::Success) return false;
  const Eigen::MatrixXd relaxed = factor.solve(rhs);
  if (!relaxed.allFinite()) return false;
  for (std::size_t k = 0; k < region.free.size(); ++k)
    for (int a = 0; a < 3; ++a) x[3 * region.free[k] + a] = relaxed(Eigen::Index(k), a);
  return true;
}

/// One repair attempt on a region: start from whichever of x, x with the free vertices' details
/// shrunk towards the base (1/2, 1/4, 0) or relaxed (relax_region) leaves the fewest degenerate
/// faces (the first on ties),
/// then Levenberg-Marquardt-damped Gauss-Newton steps that lower the local LΘA energy towards
/// the expected shape. Folded states are often on the way out of a fold, so steps are not
/// required to reduce the degenerate faces; the state with the fewest of them (then the lowest
/// energy) is kept. Returns that number within the region.
std::size_t repair_region(const mesh::Topology& topology, const VertexFaces& adjacency,
                          const RepairRegion& region, std::vector<double>& x,
                          const std::vector<double>& base, const ShellShape& expected,
                          const KeyframeShapes& keyframes, const DegenerationOptions& options) {
  std::vector<char> marked(topology.face_count(), 0);
  const auto degenerate_in_region = [&](const std::vector<double>& y) {
    for (const std::uint32_t f : region.watched) marked[f] = 0;
    mark_degenerate(topology, y, expected, keyframes, options, region.edges, region.watched,
                    marked);
    std::size_t n = 0;
    for (const std::uint32_t f : region.watched) n += marked[f] ? 1 : 0;
    return n;
  };
  const RegionSolver solver(topology, region, expected);

  // Step 1: the starting point: x, its details shrunk towards the base, or the region
  // relaxed to a membrane (uniform Laplacian, held vertices fixed), which is rarely folded.
  std::vector<double> trial = x, best = x;
  std::size_t best_count = degenerate_in_region(x);
  const auto consider = [&]() {
    const std::size_t count = degenerate_in_region(trial);
    if (count < best_count) {
      best_count = count;
      best = trial;
    }
  };
  for (const double shrink : {0.5, 0.25, 0.0}) {
    for (const std::uint32_t v : region.free)
      for (int a = 0; a < 3; ++a)
        trial[3 * v + a] = base[3 * v + a] + shrink * (x[3 * v + a] - base[3 * v + a]);
    consider();
  }
  if (relax_region(topology, adjacency, region, trial)) consider();
  x = best;
  trial = best;
  double energy = solver.energy(x);
  double best_energy = energy;

  // Step 2: damped Gauss-Newton on the region's free vertices.
  double damping = 1e-4;
  Eigen::SparseMatrix<double> normal;
  Eigen::VectorXd gradient;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> factor;  // one symbolic analysis per region
  for (int iteration = 0; iteration < options.iterations && std::isfinite(energy); ++iteration) {
    solver.linearize(x, normal, gradient);
    if (!gradient.allFinite()) break;
    if (iteration == 0) factor.analyzePattern(normal);
    double largest_diagonal = 0;
    for (Eigen::Index i = 0; i < normal.rows(); ++i)
      largest_diagonal = std::max(largest_diagonal, normal.coeff(i, i));
    bool stepped = false;
    while (!stepped && damping < 1e8) {
      Eigen::SparseMatrix<double> damped = normal;
      for (Eigen::Index i = 0; i < damped.rows(); ++i)
        damped.coeffRef(i, i) += damping * normal.coeff(i, i) + 1e-12 * largest_diagonal;
      factor.factorize(damped);
      if (factor.info() == Eigen::Success) {
        const Eigen::VectorXd step = factor.solve(-gradient);
        for (std::size_t k = 0; k < region.free.size(); ++k)
          for (int a = 0; a < 3; ++a)
            trial[3 * region.free[k] + a] =
                x[3 * region.free[k] + a] + step[Eigen::Index(3 * k) + a];
        const double trial_energy = solver.energy(trial);
        if (trial_energy < energy) {
          stepped = true;
          const bool converged = energy - trial_energy <= 1e-10 * energy;
          x.swap(trial);
          for (const std::uint32_t v : region.free)
            for (int a = 0; a < 3; ++a) trial[3 * v + a] = x[3 * v + a];
          energy = trial_energy;
          damping = std::max(damping * 0.1, 1e-10);
          const std::size_t count = degenerate_in_region(x);
          if (count < best_count || (count == best_count && energy < best_energy)) {
            best_count = count;
            best_energy = energy;
            for (const std::uint32_t v : region.free)
              for (int a = 0; a < 3; ++a) best[3 * v + a] = x[3 * v + a];
          }
          if (converged) iteration = options.iterations;
          continue;
        }
      }
      damping *= 10.0;
    }
    if (!stepped) break;
  }
  x.swap(best);
  return best_count;
}

}  // namespace

RepairCount repair_degenerate_faces(const mesh::Topology& topology, const VertexFaces& adjacency,
                                    std::vector<double>& x, const std::vector<double>& base,
                                    const std::vector<char>& movable,
                                    const std::vector<char>& last_resort,
                                    const ShellShape& expected, const ShellShape& reference,
                                    const KeyframeShapes& keyframes,
                                    const DegenerationOptions& options) {
  RepairCount count;
  std::vector<std::uint32_t> degenerate =
      find_degenerate_faces(topology, x, expected, keyframes, options);
  count.found = count.remaining = degenerate.size();
  // Up to three attempts, each on a region two rings wider around what is left (while they
  // make progress), then up to two that may also move the last-resort vertices; an attempt
  // that leaves more degenerate faces than before it is undone.
  for (int attempt = 0; attempt < 5 && !degenerate.empty(); ++attempt) {
    const bool last = attempt >= 3;
    const RepairRegion region =
        make_region(topology, adjacency, degenerate, last ? last_resort : movable, reference,
                    options.rings + 2 * (last ? attempt - 3 : attempt));
    if (region.free.empty()) {
      attempt = std::max(attempt, 2);
      continue;
    }
    const std::vector<double> before = x;
    repair_region(topology, adjacency, region, x, base, expected, keyframes, options);
    std::vector<std::uint32_t> left =
        find_degenerate_faces(topology, x, expected, keyframes, options);
    const bool progress = left.size() < degenerate.size();
    if (left.size() > degenerate.size()) {
      x = before;
    } else {
      degenerate.swap(left);
    }
    if (!progress && !last) attempt = 2;  // a wider region did not help: the last resort
  }
  count.remaining = degenerate.size();
  return count;
}

}  // namespace shellspline::multires
