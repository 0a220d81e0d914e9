#pragma once
/// \file
/// `fstack diff`: frame-by-frame differences of two stacks of one mesh.

#include <cstdint>
#include <string>
#include <vector>

namespace shellspline::stack {

/// Options of compare_stacks().
struct CompareOptions {
  double tolerance = 0;  ///< the stacks match when no difference exceeds this (default: exact)
  bool rigid = false;    ///< align each frame of B to A (Kabsch) before comparing positions
};

/// Max and RMS difference of one block of one frame.
struct BlockDifference {
  std::string block;  ///< POSI: Euclidean vertex distances; LENG, ANGL, AREA: absolute differences
  double max = 0;
  double rms = 0;
};

/// Differences of frame `index` (the frames are paired by their place in the stacks).
struct FrameDifference {
  std::size_t index = 0;
  std::int64_t time_a = 0;
  std::int64_t time_b = 0;
  std::vector<BlockDifference> blocks;
};

/// The whole comparison.
struct Comparison {
  std::vector<FrameDifference> frames;  ///< the first min(#A, #B) frames
  std::size_t frame_count_a = 0;
  std::size_t frame_count_b = 0;
  /// True when the frame counts and times agree and no block difference exceeds the tolerance.
  bool within_tolerance = true;
};

/// Reads both stacks in lockstep (one frame of each in memory) and measures their differences:
/// for positions stacks the distance of every vertex from its counterpart (after aligning B to
/// A when `rigid`), for lta stacks the differences of lengths, angles and areas.
/// \throw Error (exit 3) when the kinds or the connectivities differ (naming the first differing
///        face), and for any malformed input.
Comparison compare_stacks(const std::string& path_a, const std::string& path_b,
                          const CompareOptions& options);

/// The comparison as a table for a person and a script: a '#' header line, one line per frame
/// (index, times, then max and RMS of each block), and a final '#' summary line.
std::string format_comparison(const Comparison& comparison, const CompareOptions& options);

}  // namespace shellspline::stack
