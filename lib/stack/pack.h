#pragma once
/// \file
/// Meshes to a stack (`fstack pack`) and a stack's shells to mesh files (`fstack unpack`).

#include <cstdint>
#include <string>
#include <vector>

#include "common/byte_stream.h"

namespace shellspline::stack {

/// Options of pack().
struct PackOptions {
  std::vector<std::int64_t> times;  ///< keyframe times; empty means 0, 1, 2, ...
  std::string fixed_mask;           ///< path of a vertex index list, or empty for none
  bool keyframes = true;            ///< flag every packed frame as a keyframe
};

/// Reads the meshes, checks they share one valid connectivity and writes them as a positions
/// stack, one frame each.
/// \throw Error (exit 3) naming the mesh and its first differing face when connectivities differ,
///        and for invalid meshes; (exit 2) when the times do not match the meshes.
void pack(const std::vector<std::string>& mesh_paths, const PackOptions& options,
          OutputStream& output);

/// Expands a printf-style pattern with one integer conversion (%d, %04d, ...) for `value`.
/// \throw Error (exit 2) when the pattern has no or several conversions.
std::string expand_frame_pattern(const std::string& pattern, std::int64_t value);

/// Writes every frame with positions (all frames of a positions stack, the keyframes of an lta
/// stack) to a mesh file named by `pattern` expanded with the frame's time; the format comes
/// from the extension; missing folders are created. The files appear together once the whole
/// stack has been verified: a corrupted or truncated stack leaves none. Returns the paths
/// written.
std::vector<std::string> unpack(const std::string& stack_path, const std::string& pattern);

}  // namespace shellspline::stack
