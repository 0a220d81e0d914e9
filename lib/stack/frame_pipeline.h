#pragma once
/// \file
/// Frame-by-frame tools with reading, computing and writing overlapped: while frames are
/// transformed, the next ones are read (and verified) and the previous ones written (and
/// checksummed), each on its own thread.

#include <cstddef>
#include <functional>

#include "stack/frame_stack.h"

namespace shellspline::stack {

/// Turns input frame `in` (frame `index` of the stack) into output frame `out`. `out` is a
/// recycled frame: its blocks hold an earlier frame's values (or are empty) and must all be set
/// or cleared. `in` may be taken apart (e.g. its positions swapped into `out`).
using FrameTransform = std::function<void(std::size_t index, Frame& in, Frame& out)>;

/// A last step on output frame `index`, called in stack order just before it is written (for
/// work that depends on the previous frame, such as unwrapping angles).
using OrderedStep = std::function<void(std::size_t index, Frame& out)>;

/// How transform_frames() runs.
struct PipelineOptions {
  /// Threads that call the transform, each on whole frames, concurrently and in any order (with
  /// more than one, the transform must be safe to call from several threads at once). Each runs
  /// parallel_for serially: the parallelism is over frames, and idle OpenMP threads would spin
  /// on the cores that reading and writing need.
  std::size_t workers = 1;
  OrderedStep ordered;  ///< optional, on the writing thread
};

/// Streams every frame of `reader` through `transform` (and `options.ordered`) into `writer`.
/// Frames are written in stack order; at most 2 * workers + 6 frames are in memory at once,
/// whatever the stack's length. Does not call writer.finish(); when this returns, the reader
/// has verified the end of its stream.
/// \throw the first exception of any thread, once all have stopped.
void transform_frames(Reader& reader, Writer& writer, const FrameTransform& transform,
                      const PipelineOptions& options = {});

}  // namespace shellspline::stack
