#pragma once
/// \file
/// `lta-reconstruct` on stacks: every frame of an lta stack reconstructed as a shell (paper,
/// eq. 12), frames in parallel threads with results independent of the thread count.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "common/byte_stream.h"
#include "lta/reconstruction.h"
#include "stack/frame_stack.h"

namespace shellspline::lta {

/// Options of reconstruct_lta_stack().
struct ReconstructStackOptions {
  ReconstructionOptions solver;
  /// Reference shells: empty for what the stack's `lta-reference` record says (the constant
  /// first keyframe when it has none), else the positions stack spline-solve was given.
  std::string reference;
  /// Initial guesses: empty to march from the nearest keyframe (each frame starts from the
  /// results nearest to it, extrapolated), else a positions stack with one shell per frame; then,
  /// unless init_as_candidate, each frame is solved on its own (its own factorizations), so
  /// that a frame's result does not depend on the other frames in the run.
  std::string init;
  /// With `init`: false, every frame starts from its init shell as a problem of its own; true,
  /// the frames march from the keyframes as without `init`, and a frame's init shell is one more
  /// candidate initial guess beside the extrapolations (the lowest energy wins). A marched
  /// frame depends on the frames of its keyframe solved before it, so a piece of a split run
  /// must then hold whole keyframe cells (every frame together with its nearest keyframe) to
  /// give the same bits.
  bool init_as_candidate = false;
  /// Highest order of the polynomial through the nearest solved shells of the frame's keyframe
  /// (the keyframe among them) that gives a marched frame's initial guess: 0 (the nearest
  /// shell itself) up to 3 (cubic, the spline's own degree in time); of these, the initial
  /// guess with the lowest energy is taken.
  std::size_t extrapolation = 3;
  /// Frames solved at once (at most the OpenMP thread count, the default when 0). The cores
  /// left over, and those of threads that wait or have run out of frames, split the other
  /// threads' preconditioner solves in two: fewer frames at once hold fewer factors.
  std::size_t frames_at_once = 0;
  /// Called after every tried Gauss-Newton step with the frame's index, from the thread that
  /// solves it (diagnostics: lta-reconstruct --trace); empty: not.
  std::function<void(std::size_t frame, const ReconstructionStep&)> on_step;
};

/// Where a frame's initial guess came from.
enum class StartShell {
  init,            ///< its --init shell
  corrected_init,  ///< that shell plus the nearest solved frame's result minus its init shell
  nearest,         ///< the nearest solved shell of its keyframe (at first, the keyframe)
  linear,          ///< the line through the two nearest, at the frame's time
  quadratic,       ///< the parabola through the three nearest
  cubic,           ///< the cubic through the four nearest
};

/// What happened to one frame.
struct FrameOutcome {
  std::int64_t time = 0;
  bool key = false;
  bool copied = false;                  ///< a keyframe whose positions were returned as given
  StartShell start = StartShell::init;  ///< of a frame that was solved
  FrameSolveReport report;
  std::size_t degenerate_faces = 0;  ///< faces of (relative) zero area in the result
  std::size_t flipped_faces = 0;     ///< faces whose normal turned against the initial guess's
};

/// What reconstruct_lta_stack() did.
struct ReconstructStackSummary {
  std::vector<FrameOutcome> frames;
  std::size_t threads = 1;
  /// Factorizations made at keyframes before their frames (one per keyframe that marches),
  /// beside those the frames' reports count.
  std::size_t keyframe_factorizations = 0;
  double seconds = 0.0;  ///< everything, reading and writing included
};

/// Reconstructs every frame of `spline` (kind lta) and writes a positions stack with the same
/// frames, keyframes flagged. Keyframes that carry positions are returned exactly; the other
/// frames start from their neighbour towards the nearest such keyframe, from their init shell,
/// or from the better of the two (options.init_as_candidate).
/// \throw Error (exit 3) for a stack that is not lta, a reference or init stack that does not
///        fit, no positions to start from; (exit 2) for a missing --reference the stack needs.
ReconstructStackSummary reconstruct_lta_stack(stack::Reader& spline,
                                              const ReconstructStackOptions& options,
                                              OutputStream& output);

}  // namespace shellspline::lta
