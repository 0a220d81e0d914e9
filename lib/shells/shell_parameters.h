#pragma once
/// \file
/// The physical parameters of the discrete-shells energy, and how a tool chooses them: a
/// command-line value, else the input stack's `param`, else the paper's default.

#include <optional>

#include "stack/frame_stack.h"

namespace shellspline::shells {

/// mu, lambda, eta of eq. 9 (defaults as in the paper's experiments).
struct ShellParameters {
  double mu = 1.0;      ///< membrane (edge length) weight
  double lambda = 1.0;  ///< area weight
  double eta = 1e-3;    ///< bending weight, the squared thickness
};

/// Values given on the command line (empty when not given).
struct ParameterOverrides {
  std::optional<double> mu, lambda, eta;
};

/// Overrides, else the header's params, else the defaults; writes the result into `header`.
/// \throw Error (exit 2) for a negative or non-finite value.
ShellParameters resolve_parameters(const ParameterOverrides& overrides, stack::Header& header);

}  // namespace shellspline::shells
