#include "spline/piecewise_geodesic.h"

#include "common/error.h"
#include "geodesic/discrete_geodesic.h"
#include "geodesic/warm_start.h"

namespace shellspline::spline {

std::vector<GeodesicSegment> piecewise_geodesic(const shells::DeformationEnergy& energy,
                                                const mesh::Topology* topology,
                                                const SplineFrames& frames,
                                                std::vector<Eigen::VectorXd>& shells,
                                                const std::vector<std::uint32_t>& fixed_vertices,
                                                const solve::NewtonOptions& options,
                                                const SegmentMonitor& monitor) {
  std::vector<std::size_t> held;
  for (std::size_t k = 0; k < frames.count; ++k)
    if (frames.held[k]) held.push_back(k);
  if (held.size() < (frames.periodic ? 1u : 2u))
    throw_bad_input("piecewise geodesic", frames.periodic
                                              ? "a periodic spline needs at least one keyframe"
                                              : "a spline needs at least two keyframes");
  // Step 1: the segments between consecutive held frames (periodic: one more across the end).
  std::vector<GeodesicSegment> segments;
  for (std::size_t j = 0; j + 1 < held.size(); ++j)
    segments.push_back({held[j], held[j + 1], {}, 0.0});
  if (frames.periodic) segments.push_back({held.back(), held.front(), {}, 0.0});
  // Step 2: a discrete geodesic in every segment with frames between its ends.
  std::vector<GeodesicSegment> solved;
  for (GeodesicSegment& segment : segments) {
    const std::size_t steps = (segment.last + frames.count - segment.first - 1) % frames.count + 1;
    if (steps < 2) continue;
    const Eigen::VectorXd& a = shells[segment.first];
    const Eigen::VectorXd& b = shells[segment.last];
    const int step_count = static_cast<int>(steps);
    std::vector<Eigen::VectorXd> guess =
        topology ? geodesic::rotation_interpolated_path(*topology, a, b, step_count, fixed_vertices)
                 : geodesic::linear_path(a, b, step_count);
    const geodesic::GeodesicSolution solution =
        geodesic::discrete_geodesic(energy, a, b, std::move(guess), fixed_vertices, options);
    for (std::size_t i = 1; i < steps; ++i)
      shells[(segment.first + i) % frames.count] = solution.shells[i];
    segment.report = solution.report;
    segment.path_energy = solution.path_energy;
    if (monitor) monitor(segment);
    solved.push_back(segment);
  }
  return solved;
}

}  // namespace shellspline::spline
