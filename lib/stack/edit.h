#pragma once
/// \file
/// Stack editing without touching frame contents: concatenation and selection.

#include <cstdint>
#include <string>
#include <vector>

#include "common/byte_stream.h"

namespace shellspline::stack {

/// Writes the frames of every input, in order, as one stack.
/// \throw Error (exit 3) when kinds, connectivity, fixed vertices, parameters or periods differ,
///        or when the joined frame times are not strictly increasing.
void concatenate(const std::vector<std::string>& input_paths, OutputStream& output);

/// A frame selection: inclusive ranges of frame indices (or of times).
struct Selection {
  struct Range {
    std::int64_t first;
    std::int64_t last;
  };
  std::vector<Range> ranges;
  bool by_time = false;    ///< ranges are frame times, not indices
  bool keys_only = false;  ///< keep only keyframes

  bool contains(std::size_t index, std::int64_t time, bool key) const;
};

/// Parses "3:7", "5", ":4", "10:" and comma lists of these; ranges are inclusive.
/// \throw Error (exit 2) for anything else.
Selection parse_selection(const std::string& text);

/// Writes the selected frames of the input, in order.
void select(const std::string& input_path, const Selection& selection, OutputStream& output);

}  // namespace shellspline::stack
