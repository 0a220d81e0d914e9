#pragma once
/// \file
/// Frame-by-frame tools with reading, computing and writing overlapped: while one frame is
/// transformed, others are read (and verified) or written (and checksummed). Every thread
/// takes a frame through all three steps, so that there are no more threads than frames in
/// work: with a reading and a writing thread beside two transforming ones on two cores, the
/// scheduler left a core idle for up to 12 ms at a time while two threads shared the other.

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
  /// Frames transformed at once, each by its own thread, in any order (with more than one, the
  /// transform must be safe to call from several threads at once). max(2, workers) threads
  /// run; each runs parallel_for serially: the parallelism is over frames, and idle OpenMP
  /// threads would spin on the cores that reading and writing need.
  std::size_t workers = 1;
  OrderedStep ordered;  ///< optional, on the thread that writes the frame
};

/// Streams every frame of `reader` through `transform` (and `options.ordered`) into `writer`.
/// Frames are written in stack order; at most 2 * max(2, workers) frames are in memory at
/// once, whatever the stack's length. Does not call writer.finish(); when this returns, the reader
/// has verified the end of its stream.
/// \throw the first exception of any thread, once all have stopped.
void transform_frames(Reader& reader, Writer& writer, const FrameTransform& transform,
                      const PipelineOptions& options = {});

}  // namespace shellspline::stack
