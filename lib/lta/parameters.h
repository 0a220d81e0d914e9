#pragma once
/// \file
/// The physical parameters of the LΘA energy (paper, eq. 10): mu, lambda, eta as the tools
/// take them (an option, else the input stack's value, else the default) and record them.

#include <optional>

#include "stack/frame_stack.h"

namespace shellspline::lta {

/// Weights of the length, area and bending terms.
struct EnergyParameters {
  double mu = 1.0;      ///< lengths
  double lambda = 1.0;  ///< areas
  double eta = 1e-3;    ///< dihedral angles (bending; eta = thickness^2)
};

/// Each parameter from its option when given, else from `header`, else the default.
/// \throw Error (exit 2) for a negative or non-finite value, or when all three are 0.
EnergyParameters resolve_parameters(const stack::Header& header, std::optional<double> mu,
                                    std::optional<double> lambda, std::optional<double> eta);

/// Writes the parameters into `header` (`param mu ...` lines).
void record_parameters(stack::Header& header, const EnergyParameters& parameters);

}  // namespace shellspline::lta
