#pragma once
/// \file
/// `spline-solve` on descriptor stacks: the LΘA spline (paper, section 7, eq. 11) through the
/// keyframes of an lta stack, every frame of the grid written as an lta stack.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "common/byte_stream.h"
#include "lta/parameters.h"
#include "lta/spline_system.h"
#include "stack/frame_stack.h"

namespace shellspline::lta {

/// Options of solve_lta_spline().
struct SplineSolveOptions {
  /// Default: periodic when the stack records a period, else natural.
  std::optional<BoundaryCondition> boundary;
  /// Period of a periodic spline; default: the stack's.
  std::optional<std::int64_t> period;
  /// "first" (a constant reference: the first keyframe) or the path of a positions stack with
  /// one reference shell per output frame.
  std::string reference = "first";
  /// Recorded for lta-reconstruct. They do not change the spline: each descriptor's system
  /// scales with one parameter as a whole (docs/method-choices.md).
  EnergyParameters parameters;
};

/// What solve_lta_spline() did.
struct SplineSolveSummary {
  BoundaryCondition boundary = BoundaryCondition::natural;
  std::size_t frames = 0;               ///< frames written
  std::size_t keyframes = 0;            ///< of which keyframes
  std::size_t skipped_frames = 0;       ///< non-key input frames ignored
  std::size_t nonpositive_lengths = 0;  ///< spline lengths <= 0 (no target downstream)
  std::size_t nonpositive_areas = 0;    ///< spline areas <= 0
  std::vector<std::int64_t> frames_with_nonpositive;  ///< times of the frames that have them
};

/// Reads the keyframes of `keys` (an lta stack; non-key frames are ignored), solves the spline
/// and writes every frame of the grid: keyframes flagged and copied unchanged (positions
/// included), the others with the spline's descriptors. Lengths and areas that come out <= 0
/// are written as they are: the format's "no target" mark. Per-frame references run the
/// per-descriptor solves where opencl::Runtime says (OpenCL kernels or the CPU); a constant
/// reference needs no device at all.
/// \throw Error (exit 3) for a stack that is not lta, bad keyframe times, a reference stack that
///        does not fit; (exit 2) for a periodic spline without a period.
SplineSolveSummary solve_lta_spline(stack::Reader& keys, const SplineSolveOptions& options,
                                    OutputStream& output);

}  // namespace shellspline::lta
