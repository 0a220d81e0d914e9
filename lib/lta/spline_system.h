#pragma once
/// \file
/// The LΘA spline as one small linear system per descriptor (paper, eq. 11; the derivation is
/// in docs/method-choices.md): the time grid with its keyframes and boundary condition, the
/// batched per-descriptor solve (OpenCL kernel kernels/lta_spline.cl or the CPU path running
/// the same element function), and the interpolation matrix of a constant reference.

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "cl/runtime.h"

namespace shellspline::lta {

/// Boundary conditions of section 8.
enum class BoundaryCondition {
  natural,   ///< no condition at the ends (the time-discrete natural spline)
  periodic,  ///< frames 0..P-1, frame P is frame 0
  hermite,   ///< the shells at the first two and the last two frames are given
};

/// "natural", "periodic", "hermite".
std::string to_string(BoundaryCondition boundary);
/// \throw Error (exit 2) for another word.
BoundaryCondition parse_boundary_condition(const std::string& word);

/// The output time grid of a spline and where its keyframes sit on it.
struct SplineGrid {
  BoundaryCondition boundary = BoundaryCondition::natural;
  std::int64_t first_time = 0;          ///< time of grid frame 0
  std::size_t frame_count = 0;          ///< K + 1 frames, or the period P
  std::vector<std::uint32_t> is_key;    ///< #frames: 1 at keyframes, else 0
  std::vector<std::size_t> key_frames;  ///< grid index of each keyframe, increasing

  bool periodic() const { return boundary == BoundaryCondition::periodic; }
  std::int64_t time(std::size_t frame) const {
    return first_time + static_cast<std::int64_t>(frame);
  }
};

/// The grid for keyframes at `key_times`: every integer time from the first to the last
/// keyframe, or 0..P-1 for a periodic spline.
/// \param period required for (and only used by) the periodic condition
/// \throw Error (exit 3) for no keyframes, times not strictly increasing, times outside
///        0..P-1, a Hermite spline without keyframes at first, first+1, last-1 and last, or a
///        grid too large to hold; (exit 2) for a periodic spline without a positive period.
SplineGrid make_spline_grid(const std::vector<std::int64_t>& key_times, BoundaryCondition boundary,
                            std::optional<std::int64_t> period);

/// Solves the spline systems of many descriptors that share one grid, each with its own
/// reference weights: one work item per descriptor (OpenCL), or parallel_for on the CPU.
class DescriptorSplineSolver {
 public:
  /// \param use_opencl run kernels/lta_spline.cl (needs runtime.uses_opencl()) or the CPU path
  DescriptorSplineSolver(const SplineGrid& grid, opencl::Runtime& runtime, bool use_opencl);
  ~DescriptorSplineSolver();
  DescriptorSplineSolver(const DescriptorSplineSolver&) = delete;
  DescriptorSplineSolver& operator=(const DescriptorSplineSolver&) = delete;

  /// \param count    number of descriptors
  /// \param weights  #frames by count, frame-major (weights[k * count + d]): the reference
  ///                 weight w_k > 0 of descriptor d on frame k
  /// \param values   #frames by count, frame-major; in: the keyframe values; out: the spline
  ///                 (keyframe values untouched)
  void solve(std::size_t count, const std::vector<double>& weights, std::vector<double>& values);

 private:
  struct Device;
  const SplineGrid& grid_;
  std::unique_ptr<Device> device_;
};

/// With one constant reference every descriptor has the same system, so its spline is a fixed
/// linear combination of its keyframe values: z_k = sum_j G(k, j) z_(key j).
/// \return G, #frames by #keyframes, row-major
std::vector<double> constant_reference_interpolation(const SplineGrid& grid);

}  // namespace shellspline::lta
