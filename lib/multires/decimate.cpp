#include "multires/decimate.h"

#include <algorithm>
#include <cmath>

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

/// A binary min-heap of vertices keyed by (cost, vertex), one entry per vertex, with updates
/// in place. Each entry carries the collapse target and whether it was checked for legality:
/// an unchecked entry holds the cheapest collapse by cost alone, a lower bound of the cheapest
/// legal one, which is looked for only when the entry comes to the top.
class CollapseHeap {
 public:
  explicit CollapseHeap(std::size_t vertex_count)
      : position_(vertex_count, mesh::no_index), entry_(vertex_count), checked_(vertex_count, 0) {}

  bool empty() const { return heap_.empty(); }
  std::uint32_t top() const { return heap_.front().vertex; }
  const Candidate& entry(std::uint32_t v) const { return entry_[v]; }
  bool checked(std::uint32_t v) const { return checked_[v] != 0; }

  /// Inserts v or changes its entry; a candidate without target removes it.
  void set(std::uint32_t v, const Candidate& candidate, bool checked) {
    if (candidate.target == mesh::no_index) {
      remove(v);
      return;
    }
    entry_[v] = candidate;
    checked_[v] = checked;
    if (position_[v] == mesh::no_index) {
      position_[v] = static_cast<std::uint32_t>(heap_.size());
      heap_.push_back({candidate.cost, v});
    }
    heap_[position_[v]].cost = candidate.cost;
    sift_up(position_[v]);
    sift_down(position_[v]);
  }

  void remove(std::uint32_t v) {
    const std::uint32_t at = position_[v];
    if (at == mesh::no_index) return;
    position_[v] = mesh::no_index;
    const Key last = heap_.back();
    heap_.pop_back();
    if (last.vertex == v) return;
    heap_[at] = last;
    position_[last.vertex] = at;
    sift_up(at);
    sift_down(position_[last.vertex]);
  }

 private:
  /// The ordering key, kept in the heap array itself so that sifting reads no other memory.
  struct Key {
    double cost;
    std::uint32_t vertex;
    bool operator<(const Key& other) const {
      return cost != other.cost ? cost < other.cost : vertex < other.vertex;
    }
  };

  void swap_at(std::uint32_t i, std::uint32_t j) {
    std::swap(heap_[i], heap_[j]);
    position_[heap_[i].vertex] = i;
    position_[heap_[j].vertex] = j;
  }
  void sift_up(std::uint32_t i) {
    while (i > 0 && heap_[i] < heap_[(i - 1) / 2]) {
      swap_at(i, (i - 1) / 2);
      i = (i - 1) / 2;
    }
  }
  void sift_down(std::uint32_t i) {
    for (;;) {
      const std::size_t left = 2 * std::size_t(i) + 1, right = left + 1;
      std::uint32_t smallest = i;
      if (left < heap_.size() && heap_[left] < heap_[smallest]) smallest = std::uint32_t(left);
      if (right < heap_.size() && heap_[right] < heap_[smallest]) smallest = std::uint32_t(right);
      if (smallest == i) return;
      swap_at(i, smallest);
      i = smallest;
    }
  }

  std::vector<Key> heap_;                ///< heap order
  std::vector<std::uint32_t> position_;  ///< #V: index in heap_, or no_index
  std::vector<Candidate> entry_;         ///< #V
  std::vector<char> checked_;            ///< #V
};

/// The fine mesh renumbered for memory locality: vertices in breadth-first order, faces in the
/// order their first vertex is reached, positions and quadrics of one vertex contiguous. The
/// collapse loop touches neighbourhoods all over the mesh; this keeps them in few cache lines.
struct LocalMesh {
  std::vector<std::uint32_t> vertex_of;  ///< local vertex -> fine vertex
  std::vector<std::uint32_t> face_of;    ///< local face -> fine face
  std::vector<std::uint32_t> faces;      ///< local faces, local vertex indices
  std::vector<char> boundary, fixed;     ///< per local vertex
  std::vector<double> positions;         ///< [v][shell][3]
  std::vector<double> quadrics;          ///< [v][shell][10]
};

LocalMesh local_mesh(const mesh::Topology& topology, const std::vector<std::vector<double>>& poses,
                     const std::vector<std::uint32_t>& fixed, const std::vector<double>& quadrics) {
  const std::size_t n = topology.vertex_count, shells = poses.size();
  const VertexFaces adjacency = vertex_face_adjacency(topology);
  LocalMesh mesh;
  // Step 1: breadth-first vertex order, each component from its lowest vertex.
  std::vector<std::uint32_t> local_of(n, mesh::no_index);
  for (std::uint32_t start = 0; start < n; ++start) {
    if (local_of[start] != mesh::no_index) continue;
    local_of[start] = static_cast<std::uint32_t>(mesh.vertex_of.size());
    mesh.vertex_of.push_back(start);
    for (std::size_t next = local_of[start]; next < mesh.vertex_of.size(); ++next) {
      const std::uint32_t v = mesh.vertex_of[next];
      for (std::uint32_t p = adjacency.offsets[v]; p < adjacency.offsets[v + 1]; ++p)
        for (int c = 0; c < 3; ++c) {
          const std::uint32_t w = topology.faces[3 * adjacency.faces[p] + c];
          if (local_of[w] != mesh::no_index) continue;
          local_of[w] = static_cast<std::uint32_t>(mesh.vertex_of.size());
          mesh.vertex_of.push_back(w);
        }
    }
  }
  // Step 2: faces in the order of their first local vertex.
  std::vector<char> placed(topology.face_count(), 0);
  for (const std::uint32_t v : mesh.vertex_of)
    for (std::uint32_t p = adjacency.offsets[v]; p < adjacency.offsets[v + 1]; ++p) {
      const std::uint32_t f = adjacency.faces[p];
      if (placed[f]) continue;
      placed[f] = 1;
      mesh.face_of.push_back(f);
      for (int c = 0; c < 3; ++c) mesh.faces.push_back(local_of[topology.faces[3 * f + c]]);
    }
  // Step 3: per-vertex data in local order.
  mesh.boundary.assign(n, 0);
  for (std::size_t e = 0; e < topology.edge_count(); ++e)
    if (topology.is_boundary_edge(e))
      for (int end = 0; end < 2; ++end)
        mesh.boundary[local_of[topology.edge_vertices[2 * e + end]]] = 1;
  mesh.fixed.assign(n, 0);
  for (const std::uint32_t v : fixed) mesh.fixed[local_of[v]] = 1;
  mesh.positions.resize(3 * shells * n);
  mesh.quadrics.resize(quadric_size * shells * n);
  for (std::size_t local = 0; local < n; ++local)
    for (std::size_t s = 0; s < shells; ++s) {
      const std::size_t v = mesh.vertex_of[local];
      std::copy_n(&poses[s][3 * v], 3, &mesh.positions[3 * (local * shells + s)]);
      std::copy_n(&quadrics[(s * n + v) * quadric_size], quadric_size,
                  &mesh.quadrics[(local * shells + s) * quadric_size]);
    }
  return mesh;
}

/// The evolving coarse mesh: flat face array, faces around each vertex, summed quadrics.
class Collapser {
 public:
  Collapser(LocalMesh mesh, std::size_t shell_count, const DecimationOptions& options)
      : vertex_count_(mesh.vertex_of.size()),
        options_(options),
        cos_max_normal_change_(std::cos(options.max_normal_change)),
        faces_(std::move(mesh.faces)),
        face_alive_(faces_.size() / 3, 1),
        around_(vertex_count_),
        alive_(vertex_count_, 1),
        boundary_(std::move(mesh.boundary)),
        fixed_(std::move(mesh.fixed)),
        shell_count_(shell_count),
        positions_(std::move(mesh.positions)),
        quadrics_(std::move(mesh.quadrics)),
        self_error_(vertex_count_) {
    for (std::size_t f = 0; f < faces_.size() / 3; ++f)
      for (int c = 0; c < 3; ++c)
        around_[faces_[3 * f + c]].push_back(static_cast<std::uint32_t>(f));
    for (std::uint32_t v = 0; v < vertex_count_; ++v) self_error_[v] = own_error(v);
  }

  /// The cheapest collapse of `u` by cost alone, legal or not (a lower bound of candidate()),
  /// or none (target no_index).
  Candidate cheapest(std::uint32_t u) const {
    Candidate best;
    if (!alive_[u] || (fixed_[u] && options_.keep_fixed)) return best;
    // In consistently oriented faces every neighbour follows u in one face around it, except,
    // at the boundary, the one across the boundary edge that ends at u: it only precedes u.
    for (const std::uint32_t f : around_[u]) {
      const std::uint32_t* corner = &faces_[3 * f];
      const int at = corner[0] == u ? 0 : corner[1] == u ? 1 : 2;
      for (int step = 1; step <= (boundary_[u] ? 2 : 1); ++step) {
        const std::uint32_t v = corner[(at + step) % 3];
        if (fixed_[u] && !fixed_[v]) continue;
        const double cost_uv = cost(u, v);
        if (best.target == mesh::no_index || cost_uv < best.cost ||
            (cost_uv == best.cost && v < best.target))
          best = {cost_uv, v};
      }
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
    for (std::size_t s = 0; s < shell_count_; ++s) {
      const double* from = &quadrics_[(u * shell_count_ + s) * quadric_size];
      double* to = &quadrics_[(v * shell_count_ + s) * quadric_size];
      for (std::size_t i = 0; i < quadric_size; ++i) to[i] += from[i];
    }
    self_error_[v] = own_error(v);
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
    return element::vload3(v * shell_count_ + shell, positions_.data());
  }

  /// Summed quadric error of v at its own positions.
  double own_error(std::uint32_t v) const {
    double total = 0;
    for (std::size_t s = 0; s < shell_count_; ++s)
      total += element::ss_quadric_error(&quadrics_[(v * shell_count_ + s) * quadric_size],
                                         position(s, v));
    return total;
  }

  /// Summed quadric error of moving u onto v in every shell: (Q_u + Q_v)(p_v), with the Q_v
  /// part cached per vertex.
  double cost(std::uint32_t u, std::uint32_t v) const {
    double total = self_error_[v];
    for (std::size_t s = 0; s < shell_count_; ++s)
      total += element::ss_quadric_error(&quadrics_[(u * shell_count_ + s) * quadric_size],
                                         position(s, v));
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
    thread_local std::vector<std::uint32_t> ring_u, ring_v;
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
    // Step 4: no vertex may drop below three neighbours inside (two on the boundary); a
    // manifold vertex has as many neighbours as faces, one more on the boundary.
    for (std::size_t i = 0; i < shared; ++i)
      if (around_[opposite[i]].size() < (boundary_[opposite[i]] ? 2u : 4u)) return false;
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
      for (std::size_t s = 0; s < shell_count_; ++s) {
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

  std::size_t vertex_count_;
  const DecimationOptions& options_;
  double cos_max_normal_change_;
  std::vector<std::uint32_t> faces_;
  std::vector<char> face_alive_;
  std::vector<std::vector<std::uint32_t>> around_;
  std::vector<char> alive_, boundary_, fixed_;
  std::size_t shell_count_;
  std::vector<double> positions_;   ///< vertex-major: the S positions of a vertex are contiguous
  std::vector<double> quadrics_;    ///< vertex-major: the S quadrics of a vertex are contiguous
  std::vector<double> self_error_;  ///< #V: own_error() of each vertex
};

}  // namespace

Decimation decimate(const mesh::Topology& topology, const std::vector<std::vector<double>>& poses,
                    const std::vector<std::uint32_t>& fixed, const DecimationOptions& options,
                    opencl::Runtime& runtime) {
  const std::size_t vertex_count = topology.vertex_count;
  // Step 1: per-shell quadrics of every vertex, and the mesh in local numbering.
  LocalMesh local = local_mesh(
      topology, poses, fixed,
      vertex_quadrics(topology, poses, options.boundary_weight, runtime, options.use_opencl));
  const std::vector<std::uint32_t> vertex_of = local.vertex_of;
  const std::vector<std::uint32_t> face_of = local.face_of;
  Collapser mesh(std::move(local), poses.size(), options);

  // Step 2: the cheapest collapse of every vertex (independent, so in parallel) into one heap.
  std::vector<Candidate> initial(vertex_count);
  parallel_for(vertex_count,
               [&](std::size_t v) { initial[v] = mesh.cheapest(static_cast<std::uint32_t>(v)); });
  CollapseHeap heap(vertex_count);
  for (std::uint32_t v = 0; v < vertex_count; ++v) heap.set(v, initial[v], false);
  const auto refresh = [&](std::uint32_t v) { heap.set(v, mesh.cheapest(v), false); };

  // Step 3: collapse the cheapest legal halfedge until the target is reached. Legality is
  // checked when an entry comes to the top: an unchecked entry is replaced by the vertex's
  // cheapest legal collapse (performed at once when that is the entry itself), a checked one
  // is checked again, since its neighbourhood may have changed since.
  Decimation result;
  std::size_t alive_count = vertex_count;
  std::vector<std::uint32_t> neighbours;
  while (alive_count > options.target_vertices && !heap.empty()) {
    const std::uint32_t u = heap.top();
    const Candidate entry = heap.entry(u);
    if (!(heap.checked(u) && mesh.legal(u, entry.target))) {
      const Candidate best = mesh.candidate(u);
      if (best.target != entry.target || best.cost != entry.cost) {
        heap.set(u, best, true);
        continue;
      }
    }
    heap.remove(u);
    mesh.collapse(u, entry.target);
    --alive_count;
    ++result.collapses;
    result.error = std::max(result.error, entry.cost);
    refresh(entry.target);
    mesh.ring(entry.target, neighbours);
    for (const std::uint32_t w : neighbours) refresh(w);
  }

  // Step 4: back to fine numbering: kept vertices and surviving faces in their fine order.
  std::vector<std::uint32_t> coarse_index(vertex_count, mesh::no_index);
  for (std::uint32_t v = 0; v < vertex_count; ++v)
    if (mesh.alive(v)) coarse_index[vertex_of[v]] = 0;
  for (std::uint32_t v = 0; v < vertex_count; ++v)
    if (coarse_index[v] != mesh::no_index) {
      coarse_index[v] = static_cast<std::uint32_t>(result.kept.size());
      result.kept.push_back(v);
    }
  std::vector<std::uint32_t> surviving;
  for (std::uint32_t f = 0; f < face_of.size(); ++f)
    if (mesh.face_alive(f)) surviving.push_back(f);
  std::sort(surviving.begin(), surviving.end(),
            [&](std::uint32_t a, std::uint32_t b) { return face_of[a] < face_of[b]; });
  for (const std::uint32_t f : surviving)
    for (int c = 0; c < 3; ++c)
      result.faces.push_back(coarse_index[vertex_of[mesh.faces()[3 * f + c]]]);
  for (const std::uint32_t v : fixed)
    if (coarse_index[v] != mesh::no_index) result.fixed.push_back(coarse_index[v]);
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
