#pragma once
/// \file
/// `spline-solve` on position stacks: the nonlinear spline (paper, sections 5-6) through given
/// keyframes on a time grid, started from the piecewise geodesic or from a given path, written
/// as a positions stack with every grid frame.

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "common/byte_stream.h"
#include "mesh/topology.h"
#include "shells/deformation_energy.h"
#include "spline/piecewise_geodesic.h"
#include "spline/spline_solver.h"
#include "stack/frame_stack.h"

namespace shellspline::spline {

/// The keyframes on their time grid.
struct PositionsSplineInput {
  stack::Header header;         ///< the keyframe stack's (mesh, fixed vertices, params, stages)
  std::int64_t first_time = 0;  ///< time of grid frame 0
  SplineFrames frames;          ///< the grid; held = the keyframes (Hermite: also first+1, last-1)
  std::vector<Eigen::VectorXd> keys;  ///< one shell per held frame, in frame order
};

/// Options of solve_positions_spline, with the defaults of spline-solve.
struct PositionsSplineOptions {
  SplineOptions spline;
  /// The initial guess: a positions stack with a frame at every grid time that is not a
  /// keyframe (e.g. an LΘA spline from lta-reconstruct); empty: the piecewise geodesic.
  std::string init;
  solve::NewtonOptions geodesic;   ///< the piecewise geodesic's Newton solves
  SplineMonitor monitor;           ///< after every accepted step
  SegmentMonitor segment_monitor;  ///< after every segment of the piecewise geodesic
};

/// What solve_positions_spline did.
struct PositionsSplineSummary {
  SplineReport report;
  std::vector<GeodesicSegment> segments;  ///< of the piecewise geodesic (none with an init)
  bool converged = false;                 ///< the spline reached its tolerance
  std::string failure;                    ///< why not, in words (empty when converged)
};

/// Minimises F_K (+ sigma E_K, sigma from options) from the initial guess and writes every grid
/// frame to `output`: keyframes flagged and bit-identical to the input, `sigma` recorded among the
/// header's params (mu, lambda, eta as the caller recorded them), the period for a periodic grid.
/// The result is written also when the spline did not converge (then converged is false).
/// \throw Error (exit 3) for an init stack that does not fit (other mesh, missing times),
///        fixed vertices on a line, or a piecewise geodesic whose solve failed to start.
PositionsSplineSummary solve_positions_spline(const shells::DeformationEnergy& energy,
                                              const mesh::Topology& topology,
                                              const PositionsSplineInput& input,
                                              const PositionsSplineOptions& options,
                                              OutputStream& output);

}  // namespace shellspline::spline
