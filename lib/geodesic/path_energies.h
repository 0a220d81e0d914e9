#pragma once
/// \file
/// The energies along a discrete path that the paper plots (Figs. 11, 12): per frame the step
/// energy W[s_{k-1}, s_k] and the spline term W[s_k, s~_k] with s~_k the geodesic midpoint of
/// its neighbours, and the totals E_K = K sum W[s_{k-1}, s_k] and F_K = 4 K^3 sum W[s_k, s~_k].

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "shells/deformation_energy.h"
#include "shells/lta_energy.h"
#include "solve/newton.h"

namespace shellspline::geodesic {

/// Energies of frames 0 .. M-1; entries that do not exist (the step into frame 0, the midpoint
/// terms of the end frames of an open path) are NaN.
struct PathEnergies {
  std::vector<double> step;              ///< W[s_{k-1}, s_k]
  std::vector<double> midpoint;          ///< W[s_k, s~_k]
  double path_energy = 0.0;              ///< E_K
  double spline_energy = 0.0;            ///< F_K
  int steps = 0;                         ///< K (M - 1 for an open path, M for a periodic one)
  bool converged = true;                 ///< every midpoint solve converged
  double worst_relative_gradient = 0.0;  ///< largest final/initial gradient norm of the midpoints
};

/// For a path of shells (consecutive frames; periodic: frame M follows frame M - 1 by frame 0).
/// Midpoints are solved by Newton from s_k, holding `fixed_vertices`.
PathEnergies shell_path_energies(const shells::DeformationEnergy& energy,
                                 const std::vector<Eigen::VectorXd>& shells, bool periodic,
                                 const std::vector<std::uint32_t>& fixed_vertices,
                                 const solve::NewtonOptions& options);

/// The same for LΘA descriptors with the quadratic energy W^ of one reference; the midpoint of
/// z_{k-1} and z_{k+1} is their average (constant reference).
PathEnergies lta_path_energies(const shells::LtaWeights& weights,
                               const std::vector<shells::Descriptors>& frames, bool periodic);

}  // namespace shellspline::geodesic
