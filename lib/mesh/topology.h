#pragma once
/// \file
/// Connectivity of a triangle mesh: edges in canonical order, edge-face adjacency and the
/// bending stencils of interior edges (docs/frame-stack.md, "Edge order").

#include <cstddef>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

namespace shellspline::mesh {

/// Marks an absent index (the second face or opposite vertex of a boundary edge).
inline constexpr std::uint32_t no_index = std::numeric_limits<std::uint32_t>::max();

/// Flat, immutable adjacency of a consistently oriented manifold triangle mesh.
struct Topology {
  std::size_t vertex_count = 0;
  std::vector<std::uint32_t> faces;          ///< #F*3 vertex indices
  std::vector<std::uint32_t> edge_vertices;  ///< #E*2: (i, j) as in the edge's first face
  std::vector<std::uint32_t> edge_faces;     ///< #E*2: (f1, f2); f2 = no_index on the boundary
  std::vector<std::uint32_t>
      bending_stencils;                   ///< #E*4: (i, j, k, l); l = no_index on the boundary
  std::vector<std::uint32_t> face_edges;  ///< #F*3: edge of side (c, c+1) of each face

  std::size_t face_count() const { return faces.size() / 3; }
  std::size_t edge_count() const { return edge_vertices.size() / 2; }
  bool is_boundary_edge(std::size_t edge) const { return edge_faces[2 * edge + 1] == no_index; }
  std::size_t interior_edge_count() const;
};

/// Builds the topology of `faces` over `vertex_count` vertices and validates it.
/// \param faces  #F*3 vertex indices
/// \throw Error (exit 3), naming `where` and the first offending face, when an index is out of
///        range, a face repeats a vertex, an edge has more than two faces, two faces are
///        oriented inconsistently, a vertex is in no face, or the faces around a vertex do
///        not form a single fan (non-manifold vertex).
Topology build_topology(std::size_t vertex_count, std::vector<std::uint32_t> faces,
                        const std::string& where);

/// Checks that two meshes share their faces, vertex for vertex and in order.
/// \param faces            #F*3 vertex indices of the mesh `name`
/// \param reference_faces  those of the mesh `reference_name`
/// \throw Error (exit 3), naming `name` and the first face that differs, or the face counts.
void require_same_faces(const std::vector<std::uint32_t>& faces, const std::string& name,
                        const std::vector<std::uint32_t>& reference_faces,
                        const std::string& reference_name);

}  // namespace shellspline::mesh
