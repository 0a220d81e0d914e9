#include "mesh/topology.h"

#include <algorithm>

#include "common/error.h"

namespace shellspline::mesh {
namespace {

std::string face_name(std::size_t face) {
  return "face " + std::to_string(face);
}

/// Checks that the corners around every vertex form one fan, walking across interior edges.
/// `opposite_side[3f+c]` is the side of the neighbouring face that shares side c of face f.
void check_vertex_fans(const Topology& topology, const std::vector<std::uint32_t>& opposite_side,
                       const std::string& where) {
  const std::size_t face_count = topology.face_count();
  std::vector<std::uint32_t> corner_count(topology.vertex_count, 0);
  for (const std::uint32_t v : topology.faces) ++corner_count[v];
  for (std::size_t v = 0; v < topology.vertex_count; ++v)
    if (corner_count[v] == 0)
      throw_bad_input(where, "vertex " + std::to_string(v) + " is in no face");

  // The corner after `corner` around its vertex, across the side entering the vertex
  // (direction 0) or leaving it (direction 1); no_index at the boundary.
  const auto step = [&](std::size_t corner, int direction) -> std::size_t {
    const std::size_t face = corner / 3;
    const std::size_t c = corner % 3;
    const std::uint32_t across = opposite_side[direction == 0 ? 3 * face + (c + 2) % 3 : corner];
    if (across == no_index) return no_index;
    const std::size_t neighbour = across / 3;
    const std::size_t side = across % 3;
    return direction == 0 ? 3 * neighbour + side : 3 * neighbour + (side + 1) % 3;
  };
  std::vector<char> vertex_done(topology.vertex_count, 0);
  for (std::size_t start = 0; start < 3 * face_count; ++start) {
    const std::uint32_t v = topology.faces[start];
    if (vertex_done[v]) continue;
    vertex_done[v] = 1;
    std::uint32_t visited = 1;
    bool closed = false;
    for (std::size_t corner = step(start, 0); corner != no_index; corner = step(corner, 0)) {
      if (corner == start) {
        closed = true;
        break;
      }
      if (++visited > corner_count[v]) break;
    }
    if (!closed)
      for (std::size_t corner = step(start, 1); corner != no_index && corner != start;
           corner = step(corner, 1))
        if (++visited > corner_count[v]) break;
    if (visited != corner_count[v])
      throw_bad_input(
          where, "vertex " + std::to_string(v) + " is non-manifold: its faces do not form one fan");
  }
}

std::string face_text(const std::vector<std::uint32_t>& faces, std::size_t face) {
  return "(" + std::to_string(faces[3 * face]) + " " + std::to_string(faces[3 * face + 1]) + " " +
         std::to_string(faces[3 * face + 2]) + ")";
}

}  // namespace

std::size_t Topology::interior_edge_count() const {
  std::size_t count = 0;
  for (std::size_t e = 0; e < edge_count(); ++e) count += is_boundary_edge(e) ? 0 : 1;
  return count;
}

Topology build_topology(std::size_t vertex_count, std::vector<std::uint32_t> faces,
                        const std::string& where) {
  if (faces.size() % 3 != 0) throw_bad_input(where, "face index count is not a multiple of 3");
  // Sides are numbered with u32, and a vertex in no face is an error anyway: checking both
  // here bounds every allocation below by the size of `faces`.
  if (faces.size() >= no_index) throw_bad_input(where, "too many faces");
  if (vertex_count > faces.size())
    throw_bad_input(where, std::to_string(vertex_count) + " vertices cannot all be in " +
                               std::to_string(faces.size() / 3) + " faces");
  Topology topology;
  topology.vertex_count = vertex_count;
  topology.faces = std::move(faces);
  const std::size_t face_count = topology.face_count();

  // Step 1: every face has three distinct vertices in range.
  for (std::size_t f = 0; f < face_count; ++f) {
    const std::uint32_t* corner = &topology.faces[3 * f];
    for (int c = 0; c < 3; ++c)
      if (corner[c] >= vertex_count)
        throw_bad_input(where, face_name(f) + " has vertex index " + std::to_string(corner[c]) +
                                   " but the mesh has " + std::to_string(vertex_count) +
                                   " vertices");
    if (corner[0] == corner[1] || corner[1] == corner[2] || corner[2] == corner[0])
      throw_bad_input(where, face_name(f) + " is degenerate: it repeats a vertex");
  }

  // Step 2: group the 3F sides by undirected edge (lower vertex, higher vertex). A counting
  // sort by the lower vertex, then insertion sorts by the higher one within each (short)
  // bucket: linear time, and both passes are stable, so equal edges stay in side order. The
  // higher vertices move with the sides, so that the passes after the scatter read them in
  // order (not one cache miss per side); the lower vertex is the bucket's.
  const std::size_t side_count = 3 * face_count;
  const std::uint32_t* const corners = topology.faces.data();
  const auto for_each_side = [&](const auto& visit) {
    for (std::size_t f = 0; f < face_count; ++f) {
      const std::uint32_t a = corners[3 * f], b = corners[3 * f + 1], c = corners[3 * f + 2];
      visit(3 * f, std::min(a, b), std::max(a, b));
      visit(3 * f + 1, std::min(b, c), std::max(b, c));
      visit(3 * f + 2, std::min(c, a), std::max(c, a));
    }
  };
  std::vector<std::uint32_t> bucket_begin(vertex_count + 1, 0);
  for_each_side([&](std::size_t, std::uint32_t low, std::uint32_t) { ++bucket_begin[low + 1]; });
  for (std::size_t v = 0; v < vertex_count; ++v) bucket_begin[v + 1] += bucket_begin[v];
  std::vector<std::uint32_t> order(side_count);
  std::vector<std::uint32_t> sorted_high(side_count);
  {
    std::vector<std::uint32_t> next(bucket_begin.begin(), bucket_begin.end() - 1);
    for_each_side([&](std::size_t side, std::uint32_t low, std::uint32_t high) {
      const std::uint32_t position = next[low]++;
      order[position] = static_cast<std::uint32_t>(side);
      sorted_high[position] = high;
    });
  }
  for (std::size_t v = 0; v < vertex_count; ++v)
    for (std::uint32_t i = bucket_begin[v] + 1; i < bucket_begin[v + 1]; ++i) {
      const std::uint32_t side = order[i];
      const std::uint32_t high = sorted_high[i];
      std::uint32_t j = i;
      for (; j > bucket_begin[v] && sorted_high[j - 1] > high; --j) {
        order[j] = order[j - 1];
        sorted_high[j] = sorted_high[j - 1];
      }
      order[j] = side;
      sorted_high[j] = high;
    }

  // Step 3: pair sides into edges; an edge has one side (boundary) or two opposite sides. Runs
  // of equal higher vertices within a bucket are the sides of one edge.
  std::vector<std::uint32_t> opposite_side(side_count, no_index);
  for (std::size_t v = 0; v < vertex_count; ++v)
    for (std::uint32_t begin = bucket_begin[v]; begin < bucket_begin[v + 1];) {
      std::uint32_t end = begin + 1;
      while (end < bucket_begin[v + 1] && sorted_high[end] == sorted_high[begin]) ++end;
      if (end - begin > 2)
        throw_bad_input(where, face_name(order[begin + 2] / 3) +
                                   " makes an edge non-manifold: three or more faces share it");
      if (end - begin == 2) {
        const std::uint32_t first = order[begin];
        const std::uint32_t second = order[begin + 1];
        if (corners[first] == corners[second])
          throw_bad_input(where, face_name(second / 3) + " is oriented inconsistently with " +
                                     face_name(first / 3));
        opposite_side[first] = second;
        opposite_side[second] = first;
      }
      begin = end;
    }

  // Step 4: number edges by their first side in side order (a side whose opposite comes later,
  // or none), and fill the adjacency arrays, sized once and written in place (growing them by
  // insert was a third of the time of this function).
  const auto is_first_side = [&](std::size_t s) { return opposite_side[s] > s; };
  std::size_t edge_count = 0;
  for (std::size_t s = 0; s < side_count; ++s) edge_count += is_first_side(s) ? 1 : 0;
  topology.edge_vertices.resize(2 * edge_count);
  topology.edge_faces.resize(2 * edge_count);
  topology.bending_stencils.resize(4 * edge_count);
  topology.face_edges.resize(side_count);
  std::uint32_t edge = 0;
  for (std::size_t f1 = 0; f1 < face_count; ++f1)
    for (std::size_t c = 0; c < 3; ++c) {
      const std::size_t s = 3 * f1 + c;
      if (!is_first_side(s)) continue;
      const std::uint32_t i = corners[s];
      const std::uint32_t j = corners[3 * f1 + (c + 1) % 3];
      const std::uint32_t k = corners[3 * f1 + (c + 2) % 3];
      const std::uint32_t across = opposite_side[s];
      std::uint32_t f2 = no_index;
      std::uint32_t l = no_index;
      topology.face_edges[s] = edge;
      if (across != no_index) {
        f2 = across / 3;
        l = corners[3 * f2 + (across % 3 + 2) % 3];
        topology.face_edges[across] = edge;
      }
      std::uint32_t* vertices = &topology.edge_vertices[2 * edge];
      vertices[0] = i;
      vertices[1] = j;
      std::uint32_t* adjacent = &topology.edge_faces[2 * edge];
      adjacent[0] = static_cast<std::uint32_t>(f1);
      adjacent[1] = f2;
      std::uint32_t* stencil = &topology.bending_stencils[4 * edge];
      stencil[0] = i;
      stencil[1] = j;
      stencil[2] = k;
      stencil[3] = l;
      ++edge;
    }

  // Step 5: every vertex is used and has a single fan of faces.
  check_vertex_fans(topology, opposite_side, where);
  return topology;
}

void require_same_faces(const std::vector<std::uint32_t>& faces, const std::string& name,
                        const std::vector<std::uint32_t>& reference_faces,
                        const std::string& reference_name) {
  const std::size_t face_count = faces.size() / 3;
  const std::size_t reference_face_count = reference_faces.size() / 3;
  for (std::size_t f = 0; f < std::min(face_count, reference_face_count); ++f)
    if (!std::equal(&faces[3 * f], &faces[3 * f] + 3, &reference_faces[3 * f]))
      throw_bad_input(name, "face " + std::to_string(f) + " is " + face_text(faces, f) +
                                " but in " + reference_name + " it is " +
                                face_text(reference_faces, f));
  if (face_count != reference_face_count)
    throw_bad_input(name, "has " + std::to_string(face_count) + " faces but " + reference_name +
                              " has " + std::to_string(reference_face_count));
}

}  // namespace shellspline::mesh
