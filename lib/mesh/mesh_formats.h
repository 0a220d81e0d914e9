#pragma once
/// \file
/// Readers and writers of the text and binary mesh formats that keep doubles exact: OBJ and OFF
/// (written with the shortest decimal form that reads back to the same double) and PLY (written
/// as binary little-endian with double coordinates; read in any PLY encoding and scalar type).
/// mesh_io.h dispatches to these by extension; use that interface.

#include <string>

#include "mesh/mesh_io.h"

namespace shellspline::mesh {

/// \throw Error (exit 3) naming the file and line (or PLY element) for malformed content.
MeshData read_obj(const std::string& path, const std::string& content);
MeshData read_off(const std::string& path, const std::string& content);
MeshData read_ply(const std::string& path, const std::string& content);

/// The whole file for `positions` (#V*3) and `faces` (#F*3).
std::string obj_text(const std::vector<double>& positions, const std::vector<std::uint32_t>& faces);
std::string off_text(const std::vector<double>& positions, const std::vector<std::uint32_t>& faces);
std::string ply_bytes(const std::vector<double>& positions,
                      const std::vector<std::uint32_t>& faces);

}  // namespace shellspline::mesh
