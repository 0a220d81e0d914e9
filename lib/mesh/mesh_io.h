#pragma once
/// \file
/// Mesh files through OpenMesh (OBJ, PLY, OFF, STL; the format from the extension), and
/// vertex index lists (fixed-vertex masks).

#include <cstdint>
#include <string>
#include <vector>

namespace shellspline::mesh {

/// A triangle mesh as flat arrays.
struct MeshData {
  std::vector<double> positions;     ///< #V*3
  std::vector<std::uint32_t> faces;  ///< #F*3
};

/// Reads a triangle mesh exactly as the file lists it (no vertex merging or face dropping).
/// \throw Error (exit 3) for unreadable files, polygons that are not triangles, or files
///        without faces; the connectivity itself is validated by build_topology.
MeshData read_mesh(const std::string& path);

/// Writes a triangle mesh; the format comes from the extension. Written to a temporary file
/// and renamed, so a failed write leaves nothing.
/// \param positions #V*3;  \param faces #F*3
/// \throw Error (exit 2) for an unknown extension, (exit 1) when writing fails.
void write_mesh(const std::string& path, const std::vector<double>& positions,
                const std::vector<std::uint32_t>& faces);

/// As write_mesh, but writes `path` itself: for callers that stage several files and rename
/// them together (`fstack unpack`). The extension of `path` picks the format.
void write_mesh_unstaged(const std::string& path, const std::vector<double>& positions,
                         const std::vector<std::uint32_t>& faces);

/// True when OpenMesh can read or write files with this path's extension.
bool is_mesh_path(const std::string& path);

/// Reads whitespace-separated vertex indices; '#' starts a comment. Returned sorted and unique.
/// \throw Error (exit 3) naming the line of anything that is not an index below vertex_count.
std::vector<std::uint32_t> read_index_list(const std::string& path, std::size_t vertex_count);

}  // namespace shellspline::mesh
