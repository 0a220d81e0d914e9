#pragma once
/// \file
/// The relation between a coarse mesh and the fine mesh it was decimated from, as one text
/// line (docs/multires.md, "The hierarchy line"):
///
///     hierarchy fine-vertices N fine-connectivity H coarse-vertices n coarse-connectivity h kept K
///
/// H and h are XXH3-64 checksums (16 hex digits) of the fine and coarse face arrays, K encodes
/// the increasing list of fine vertices that the coarse vertices are. shell-decimate appends
/// the line to the coarse stack's header (where every tool passes it through) and, with
/// --hierarchy, writes it to a file; prolongate reads it from either.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace shellspline::multires {

/// Coarse-to-fine vertex relation of one decimation.
struct Hierarchy {
  std::uint64_t fine_vertex_count = 0;
  std::uint64_t fine_connectivity = 0;    ///< connectivity_checksum of the fine faces
  std::uint64_t coarse_connectivity = 0;  ///< connectivity_checksum of the coarse faces
  std::vector<std::uint32_t> kept;        ///< coarse vertex c is fine vertex kept[c], increasing
};

/// XXH3-64 of a face array as little-endian u32 values (as in the stack's CONN section).
std::uint64_t connectivity_checksum(const std::vector<std::uint32_t>& faces);

/// The header line of `hierarchy` (no newline). \pre hierarchy.kept is not empty
std::string hierarchy_line(const Hierarchy& hierarchy);

/// True when a header line is a hierarchy line (starts with the word "hierarchy").
bool is_hierarchy_line(const std::string& line);

/// Parses a hierarchy line. \throw Error (exit 3) naming `where` for anything malformed.
Hierarchy parse_hierarchy_line(const std::string& line, const std::string& where);

/// The index of the last hierarchy line among a header's metadata lines (the relation to the
/// next finer level when a stack was decimated more than once), if there is one.
std::optional<std::size_t> last_hierarchy_line(const std::vector<std::string>& metadata);

/// Writes the hierarchy file `path`: a comment line and the hierarchy line.
/// \throw Error (exit 1) when it cannot be written.
void write_hierarchy_file(const std::string& path, const Hierarchy& hierarchy);

/// Reads a hierarchy file ('#' comment lines and one hierarchy line).
/// \throw Error (exit 1) when it cannot be read, (exit 3) when it is malformed.
Hierarchy read_hierarchy_file(const std::string& path);

/// Checks that `hierarchy` relates a fine mesh (`fine_vertex_count`, `fine_faces`) to a coarse
/// mesh (`coarse_vertex_count`, `coarse_faces`).
/// \throw Error (exit 3) naming `where` and what differs.
void check_hierarchy(const Hierarchy& hierarchy, std::size_t fine_vertex_count,
                     const std::vector<std::uint32_t>& fine_faces, std::size_t coarse_vertex_count,
                     const std::vector<std::uint32_t>& coarse_faces, const std::string& where);

}  // namespace shellspline::multires
