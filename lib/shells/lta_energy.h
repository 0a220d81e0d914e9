#pragma once
/// \file
/// The quadratic LΘA energy (paper eq. 10) with the weights of one reference shell:
///   W^[z, z~] = mu sum_e d^_e (l_e - l~_e)^2 / l^_e^2 + lambda sum_t (a_t - a~_t)^2 / a^_t
///             + eta sum_e l^_e^2 (theta_e - theta~_e)^2 / d^_e   (interior edges only).
/// Angles are compared as they are (LΘA stacks carry unwrapped angles).

#include <vector>

#include "mesh/topology.h"
#include "shells/descriptors.h"
#include "shells/shell_parameters.h"

namespace shellspline::shells {

/// Per-descriptor weights of W^ from the reference's lengths and areas.
struct LtaWeights {
  std::vector<double> length;  ///< #E: mu d^_e / l^_e^2
  std::vector<double> angle;   ///< #E: eta l^_e^2 / d^_e (0 on boundary edges)
  std::vector<double> area;    ///< #F: lambda / a^_t
};

/// \throw Error (exit 3) when a reference length or area is not positive.
LtaWeights lta_weights(const mesh::Topology& topology, const Descriptors& reference,
                       const ShellParameters& parameters);

/// W^[z, z~]. \pre the descriptors match the weights' sizes
double lta_energy(const LtaWeights& weights, const Descriptors& z, const Descriptors& z_tilde);

}  // namespace shellspline::shells
