#pragma once
/// \file
/// What `fstack info` prints: a stack's header, provenance and every frame, verified.

#include <string>

#include "stack/frame_stack.h"

namespace shellspline::stack {

/// Reads every frame of `reader` (verifying it) and describes the stack, as text for a person
/// or as one JSON object.
std::string describe(Reader& reader, bool json);

}  // namespace shellspline::stack
