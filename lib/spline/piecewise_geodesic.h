#pragma once
/// \file
/// The piecewise discrete geodesic through the held shells of a spline's frames: the comparison
/// curve of the paper's figures and the default initial guess of the nonlinear spline.

#include <Eigen/Core>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "mesh/topology.h"
#include "shells/deformation_energy.h"
#include "solve/newton.h"
#include "spline/spline_energy.h"

namespace shellspline::spline {

/// One segment of a piecewise geodesic.
struct GeodesicSegment {
  std::size_t first = 0, last = 0;  ///< held frames at its ends (periodic: last may wrap to first)
  solve::NewtonReport report;
  double path_energy = 0.0;  ///< E of the segment with its own step count
};

/// Called when a segment is done.
using SegmentMonitor = std::function<void(const GeodesicSegment&)>;

/// Replaces the free shells between consecutive held frames (for a periodic spline also from the
/// last held frame across the period to the first) by the discrete geodesic between them
/// (geodesic/discrete_geodesic.h), started from the rotation-interpolating warm start, or from
/// the straight line when `topology` is null. Segments run one after the other (each Newton
/// solve is parallel inside).
/// \return the segments, in frame order
/// \throw Error (exit 3) for fewer than two held frames (one, periodic) or fixed vertices on a
/// line.
std::vector<GeodesicSegment> piecewise_geodesic(const shells::DeformationEnergy& energy,
                                                const mesh::Topology* topology,
                                                const SplineFrames& frames,
                                                std::vector<Eigen::VectorXd>& shells,
                                                const std::vector<std::uint32_t>& fixed_vertices,
                                                const solve::NewtonOptions& options = {},
                                                const SegmentMonitor& monitor = {});

}  // namespace shellspline::spline
