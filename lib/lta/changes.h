#pragma once
/// \file
/// How far apart two stacks of one mesh are, block by block (`lta-diff`): the changes the
/// fixpoint iteration of section 9 reports (Fig. 9: max over frames of the l2 norm of the
/// change in positions, lengths, angles, areas), and faces that flip or degenerate between
/// the frames of an animation.

#include <string>
#include <vector>

#include "stack/frame_stack.h"

namespace shellspline::lta {

/// Options of measure_changes().
struct ChangeOptions {
  std::int64_t offset = 0;  ///< compare a's frame at time t with b's frame at time t + offset
};

/// The difference of one block between two stacks, over all frames.
struct BlockChange {
  stack::Tag tag{};
  double max_l2 = 0.0;        ///< max over frames of |a_k - b_k|_2
  double max_abs = 0.0;       ///< max over frames and values of |a - b|
  double max_relative = 0.0;  ///< max over frames of |a_k - b_k|_2 / |b_k|_2
  std::size_t frames = 0;     ///< frames where both stacks have the block
  /// Positions only: most faces in one of b's frames whose normal points against the matched
  /// frame of a (a flip), and most degenerate faces in one of b's frames.
  std::size_t max_flipped_faces = 0;
  std::size_t max_degenerate_faces = 0;
};

/// Compares the POSI, LENG, ANGL and AREA blocks of two stacks frame by frame (frames matched
/// by time; frames only one stack has are skipped).
/// \throw Error (exit 3) when the stacks describe different meshes or share no frame time.
std::vector<BlockChange> measure_changes(stack::Reader& a, stack::Reader& b,
                                         const ChangeOptions& options = {});

}  // namespace shellspline::lta
