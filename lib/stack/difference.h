#pragma once
/// \file
/// How far apart two stacks of one mesh are, block by block (`stack-diff`): for the fixpoint
/// iteration of section 9 and for checks.

#include <string>
#include <vector>

#include "stack/frame_stack.h"

namespace shellspline::stack {

/// The difference of one block between two stacks, over all frames.
struct BlockDifference {
  Tag tag{};
  double max_l2 = 0.0;        ///< max over frames of |a_k - b_k|_2
  double max_abs = 0.0;       ///< max over frames and values of |a - b|
  double max_relative = 0.0;  ///< max over frames of |a_k - b_k|_2 / |b_k|_2
  std::size_t frames = 0;     ///< frames where both stacks have the block
};

/// Compares the POSI, LENG, ANGL and AREA blocks of two stacks frame by frame (frames matched
/// by time; frames only one stack has are skipped).
/// \throw Error (exit 3) when the stacks describe different meshes or share no frame time.
std::vector<BlockDifference> compare_stacks(Reader& a, Reader& b);

}  // namespace shellspline::stack
