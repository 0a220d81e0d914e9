#pragma once
/// \file
/// Weights that blend per-keyframe quantities (prolongate's details) over time: at time t the
/// blended value is sum_j w_j(t) y_j. At a keyframe time the weights are exactly that
/// keyframe's unit vector, so keyframe quantities come back bit for bit.

#include <cstdint>
#include <optional>
#include <vector>

#include "common/error.h"

namespace shellspline::multires {

/// How keyframe quantities are blended between keyframes.
enum class BlendKind {
  spline,  ///< natural (or periodic) cubic spline through the keyframes: C2 in time
  linear,  ///< piecewise linear between neighbouring keyframes: C0 in time
};

/// Blending weights for a fixed set of keyframe times.
class KeyframeBlend {
 public:
  /// \param key_times keyframe times, strictly increasing, at least one
  /// \param period    for periodic stacks: times are taken modulo the period, and the last
  ///                  keyframe blends into the first one period later
  /// \throw Error (exit 3) when the times are not increasing or do not fit the period.
  KeyframeBlend(std::vector<std::int64_t> key_times, BlendKind kind,
                std::optional<std::int64_t> period);

  /// The J weights at `time`. They sum to 1 (up to rounding). Outside the keyframe range of a
  /// non-periodic stack they are those of the nearest end keyframe.
  std::vector<double> weights(std::int64_t time) const;

  std::size_t keyframe_count() const { return times_.size(); }

 private:
  std::vector<std::int64_t> times_;
  BlendKind kind_;
  std::optional<std::int64_t> period_;
  /// Row-major J x J: the spline's second derivatives at the keyframes are curvature_ * y.
  std::vector<double> curvature_;
};

}  // namespace shellspline::multires
