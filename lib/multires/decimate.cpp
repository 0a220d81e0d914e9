#include "multires/decimate.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <queue>

#include "cl/element_shim.h"
#include "common/parallel.h"
#include "multires/quadrics.h"
#include "multires/triangle_quality.h"
SHELLSPLINE_ELEMENT_HEADER_BEGIN
#include "element_quadric.h"
SHELLSPLINE_ELEMENT_HEADER_END

namespace shellspline::multires {
namespace {

using element::double3;

/// The best legal collapse of a vertex: remove it, keep `target`.
struct Candidate {
  double cost = 0;
  std::uint32_t target = mesh::no_index;
};

/// A heap entry; `stamp` invalidates entries of a vertex whose candidate was recomputed.
/// An unchecked entry holds the cheapest collapse by cost alone, a lower bound of the
/// cheapest legal one, which is looked for only when the entry comes to the top.
struct Entry {
  double cost;
  std::uint32_t vertex;
  std::uint32_t target;
  std::uint32_t stamp;
  bool checked;
  bool operator>(const Entry& other) const {
    return cost != other.cost ? cost > other.cost : vertex > other.vertex;
  }
};

/// Reorders shell-major quadrics (vertex_quadrics()) so that those of one vertex are contiguous.
std::vector<double> vertex_major(const std::vector<double>& quadrics, std::size_t vertex_count,
                                 std::size_t shell_count) {
  std::vector<double> out(quadrics.size());
  for (std::size_t s = 0; s < shell_count; ++s)
    for (std::size_t v = 0; v < vertex_count; ++v)
      std::copy_n(&quadrics[(s * vertex_count + v) * quadric_size], quadric_size,
                  &out[(v * shell_count + s) * quadric_size]);
  return out;
}

/// The evolving coarse mesh: flat face array, faces around each vertex, summed quadrics.
class Collapser {
 public:
  Collapser(const mesh::Topology& topology, const std::vector<std::vector<double>>& poses,
            const std::vector<std::uint32_t>& fixed, const DecimationOptions& options,
            std::vector<double> quadrics)
      : poses_(poses),
        options_(options),
        cos_max_normal_change_(std::cos(options.max_normal_change)),
        faces_(topology.faces),
        face_alive_(topology.face_count(), 1),
        around_(topology.vertex_count),
        alive_(topology.vertex_count, 1),
        boundary_(topology.vertex_count, 0),
        fixed_(topology.vertex_count, 0),
        shell_count_(poses.size()),
        quadrics_(vertex_major(quadrics, topology.vertex_count, poses.size())) {
    for (std::size_t f = 0; f < topology.face_count(); ++f)
      for (int c = 0; c < 3; ++c)
        around_[faces_[3 * f + c]].push_back(static_cast<std::uint32_t>(f));
    for (std::size_t e = 0; e < topology.edge_count(); ++e)
      if (topology.is_boundary_edge(e)) {
        boundary_[topology.edge_vertices[2 * e]] = 1;
        boundary_[topology.edge_vertices[2 * e + 1]] = 1;
      }
    for (const std::uint32_t v : fixed) fixed_[v] = 1;
  }

  /// The cheapest collapse of `u` by cost alone, legal or not (a lower bound of candidate()),
  /// or none (target no_index).
  Candidate cheapest(std::uint32_t u) const {
    Candidate best;
    if (!alive_[u] || (fixed_[u] && options_.keep_fixed)) return best;
    thread_local std::vector<std::uint32_t> neighbours;
    ring(u, neighbours);
    for (const std::uint32_t v : neighbours) {
      if (fixed_[u] && !fixed_[v]) continue;
      const double c = cost(u, v);
      if (best.target == mesh::no_index || c < best.cost) best = {c, v};
    }
    return best;
  }

  /// The cheapest legal collapse of `u`, or none (target no_index).
  Candidate candidate(std::uint32_t u) const {
    if (!alive_[u] || (fixed_[u] && options_.keep_fixed)) return {};
    thread_local std::vector<std::uint32_t> neighbours;
    thread_local std::vector<Candidate> options;
    ring(u, neighbours);
    options.clear();
    for (const std::uint32_t v : neighbours)
      if (!fixed_[u] || fixed_[v]) options.push_back({cost(u, v), v});
    std::sort(options.begin(), options.end(), [](const Candidate& a, const Candidate& b) {
      return a.cost != b.cost ? a.cost < b.cost : a.target < b.target;
    });
    for (const Candidate& option : options)
      if (legal(u, option.target)) return option;
    return {};
  }

  /// Whether u -> v is still a legal collapse (topology and geometry in every shell).
  bool legal(std::uint32_t u, std::uint32_t v) const {
    return alive_[u] && alive_[v] && topologically_legal(u, v) && geometrically_valid(u, v);
  }

  /// Removes u, replacing it by v in its faces; v absorbs u's quadrics.
  void collapse(std::uint32_t u, std::uint32_t v) {
    for (const std::uint32_t f : around_[u]) {
      std::uint32_t* corner = &faces_[3 * f];
      if (corner[0] == v || corner[1] == v || corner[2] == v) {
        face_alive_[f] = 0;
        for (int c = 0; c < 3; ++c)
          if (corner[c] != u) {
            std::vector<std::uint32_t>& list = around_[corner[c]];
            list.erase(std::find(list.begin(), list.end(), f));
          }
      } else {
        for (int c = 0; c < 3; ++c)
          if (corner[c] == u) corner[c] = v;
        around_[v].push_back(f);
      }
    }
    around_[u].clear();
    alive_[u] = 0;
    for (std::size_t s = 0; s < poses_.size(); ++s) {
      const double* from = &quadrics_[(u * shell_count_ + s) * quadric_size];
      double* to = &quadrics_[(v * shell_count_ + s) * quadric_size];
      for (std::size_t i = 0; i < quadric_size; ++i) to[i] += from[i];
    }
  }

  /// The distinct neighbours of u, increasing.
  void ring(std::uint32_t u, std::vector<std::uint32_t>& out) const {
    out.clear();
    for (const std::uint32_t f : around_[u])
      for (int c = 0; c < 3; ++c)
        if (faces_[3 * f + c] != u) out.push_back(faces_[3 * f + c]);
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
  }

  bool alive(std::uint32_t v) const { return alive_[v] != 0; }
  bool face_alive(std::size_t f) const { return face_alive_[f] != 0; }
  const std::vector<std::uint32_t>& faces() const { return faces_; }

 private:
  double3 position(std::size_t shell, std::uint32_t v) const {
    return element::vload3(v, poses_[shell].data());
  }

  /// Summed quadric error of moving u onto v in every shell.
  double cost(std::uint32_t u, std::uint32_t v) const {
    double total = 0;
    for (std::size_t s = 0; s < poses_.size(); ++s) {
      const double* qu = &quadrics_[(u * shell_count_ + s) * quadric_size];
      const double* qv = &quadrics_[(v * shell_count_ + s) * quadric_size];
      double q[quadric_size];
      for (std::size_t i = 0; i < quadric_size; ++i) q[i] = qu[i] + qv[i];
      total += element::ss_quadric_error(q, position(s, v));
    }
    return total;
  }

  /// Manifoldness: boundary rules, the link condition and the valences left behind.
  bool topologically_legal(std::uint32_t u, std::uint32_t v) const {
    if (fixed_[u] && (options_.keep_fixed || !fixed_[v])) return false;
    // Step 1: the faces on the edge (one on the boundary, two inside) and their third vertices.
    std::uint32_t opposite[2];
    std::size_t shared = 0;
    for (const std::uint32_t f : around_[u]) {
      const std::uint32_t* corner = &faces_[3 * f];
      if (corner[0] != v && corner[1] != v && corner[2] != v) continue;
      if (shared == 2) return false;
      for (int c = 0; c < 3; ++c)
        if (corner[c] != u && corner[c] != v) opposite[shared] = corner[c];
      ++shared;
    }
    if (shared == 0) return false;
    // Step 2: a boundary vertex only moves along a boundary edge (no pinching).
    if (boundary_[u] && shared != 1) return false;
    // Step 3: link condition: u and v have no common neighbours but the opposite vertices.
    thread_local std::vector<std::uint32_t> ring_u, ring_v, other;
    ring(u, ring_u);
    ring(v, ring_v);
    std::size_t common = 0;
    for (std::size_t a = 0, b = 0; a < ring_u.size() && b < ring_v.size();) {
      if (ring_u[a] < ring_v[b]) {
        ++a;
      } else if (ring_v[b] < ring_u[a]) {
        ++b;
      } else {
        ++common;
        ++a;
        ++b;
      }
    }
    if (common != shared) return false;
    // Step 4: no vertex may drop below three neighbours inside (two on the boundary).
    for (std::size_t i = 0; i < shared; ++i) {
      ring(opposite[i], other);
      if (other.size() < (boundary_[opposite[i]] ? 3u : 4u)) return false;
    }
    const std::size_t valence_after = ring_u.size() + ring_v.size() - common - 2;
    return valence_after >= (boundary_[v] ? 2u : 3u);
  }

  /// Every face that moves keeps its orientation within max_normal_change and does not become
  /// a needle, in every shell.
  bool geometrically_valid(std::uint32_t u, std::uint32_t v) const {
    for (const std::uint32_t f : around_[u]) {
      const std::uint32_t* corner = &faces_[3 * f];
      if (corner[0] == v || corner[1] == v || corner[2] == v) continue;
      const int moved = corner[0] == u ? 0 : corner[1] == u ? 1 : 2;
      for (std::size_t s = 0; s < poses_.size(); ++s) {
        double3 p[3] = {position(s, corner[0]), position(s, corner[1]), position(s, corner[2])};
        const double3 before = element::cross(p[1] - p[0], p[2] - p[0]);
        const double3 kept_position = p[moved];
        p[moved] = position(s, v);
        const double3 after = element::cross(p[1] - p[0], p[2] - p[0]);
        const double length_after = element::length(after);
        if (!(length_after > 0)) return false;
        if (element::dot(before, after) <
            cos_max_normal_change_ * element::length(before) * length_after)
          return false;
        const double quality_after = triangle_quality(p[0], p[1], p[2]);
        if (quality_after < options_.min_quality) {
          p[moved] = kept_position;
          if (quality_after < triangle_quality(p[0], p[1], p[2])) return false;
        }
      }
    }
    return true;
  }

  const std::vector<std::vector<double>>& poses_;
  const DecimationOptions& options_;
  double cos_max_normal_change_;
  std::vector<std::uint32_t> faces_;
  std::vector<char> face_alive_;
  std::vector<std::vector<std::uint32_t>> around_;
  std::vector<char> alive_, boundary_, fixed_;
  std::size_t shell_count_;
  std::vector<double> quadrics_;  ///< vertex-major: the S quadrics of a vertex are contiguous
};

}  // namespace

Decimation decimate(const mesh::Topology& topology, const std::vector<std::vector<double>>& poses,
                    const std::vector<std::uint32_t>& fixed, const DecimationOptions& options,
                    opencl::Runtime& runtime) {
  const std::size_t vertex_count = topology.vertex_count;
  // Step 1: per-shell quadrics of every vertex.
  Collapser mesh(
      topology, poses, fixed, options,
      vertex_quadrics(topology, poses, options.boundary_weight, runtime, options.use_opencl));

  // Step 2: the cheapest collapse of every vertex (independent, so in parallel) into one heap.
  std::vector<Candidate> initial(vertex_count);
  parallel_for(vertex_count,
               [&](std::size_t v) { initial[v] = mesh.cheapest(static_cast<std::uint32_t>(v)); });
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> heap;
  std::vector<std::uint32_t> stamps(vertex_count, 0);
  for (std::size_t v = 0; v < vertex_count; ++v)
    if (initial[v].target != mesh::no_index)
      heap.push({initial[v].cost, static_cast<std::uint32_t>(v), initial[v].target, 0, false});
  const auto refresh = [&](std::uint32_t v) {
    const Candidate best = mesh.cheapest(v);
    ++stamps[v];
    if (best.target != mesh::no_index) heap.push({best.cost, v, best.target, stamps[v], false});
  };

  // Step 3: collapse the cheapest legal halfedge until the target is reached. Legality is
  // checked when an entry comes to the top: an unchecked entry is replaced by the vertex's
  // cheapest legal collapse (performed at once when that is the entry itself), a checked one
  // is checked again, since its neighbourhood may have changed since.
  Decimation result;
  std::size_t alive_count = vertex_count;
  std::vector<std::uint32_t> neighbours;
  while (alive_count > options.target_vertices && !heap.empty()) {
    const Entry entry = heap.top();
    heap.pop();
    if (!mesh.alive(entry.vertex) || entry.stamp != stamps[entry.vertex]) continue;
    bool collapse_now = entry.checked && mesh.legal(entry.vertex, entry.target);
    if (!collapse_now) {
      const Candidate best = mesh.candidate(entry.vertex);
      ++stamps[entry.vertex];
      if (best.target == mesh::no_index) continue;
      if (best.target != entry.target || best.cost != entry.cost) {
        heap.push({best.cost, entry.vertex, best.target, stamps[entry.vertex], true});
        continue;
      }
    }
    mesh.collapse(entry.vertex, entry.target);
    --alive_count;
    ++result.collapses;
    result.error = std::max(result.error, entry.cost);
    refresh(entry.target);
    mesh.ring(entry.target, neighbours);
    for (const std::uint32_t w : neighbours) refresh(w);
  }

  // Step 4: renumber the kept vertices in their fine order.
  std::vector<std::uint32_t> coarse_index(vertex_count, mesh::no_index);
  for (std::uint32_t v = 0; v < vertex_count; ++v)
    if (mesh.alive(v)) {
      coarse_index[v] = static_cast<std::uint32_t>(result.kept.size());
      result.kept.push_back(v);
    }
  for (std::size_t f = 0; f < topology.face_count(); ++f)
    if (mesh.face_alive(f))
      for (int c = 0; c < 3; ++c) result.faces.push_back(coarse_index[mesh.faces()[3 * f + c]]);
  for (const std::uint32_t v : fixed)
    if (mesh.alive(v)) result.fixed.push_back(coarse_index[v]);
  return result;
}

std::vector<double> restrict_positions(const std::vector<double>& positions,
                                       const std::vector<std::uint32_t>& kept) {
  std::vector<double> coarse(3 * kept.size());
  for (std::size_t c = 0; c < kept.size(); ++c)
    for (int a = 0; a < 3; ++a) coarse[3 * c + a] = positions[3 * kept[c] + a];
  return coarse;
}

}  // namespace shellspline::multires
