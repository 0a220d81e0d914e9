#include "multires/keyframe_blend.h"

#include <Eigen/Dense>

#include <algorithm>

namespace shellspline::multires {

KeyframeBlend::KeyframeBlend(std::vector<std::int64_t> key_times, BlendKind kind,
                             std::optional<std::int64_t> period)
    : times_(std::move(key_times)), kind_(kind), period_(period) {
  const std::size_t count = times_.size();
  if (count == 0) throw_bad_input("keyframes", "there are no keyframes to blend");
  for (std::size_t j = 1; j < count; ++j)
    if (times_[j] <= times_[j - 1]) throw_bad_input("keyframes", "times are not increasing");
  if (period_ && (*period_ <= 0 || times_.back() - times_.front() >= *period_))
    throw_bad_input("keyframes",
                    "the keyframe times do not fit the period " + std::to_string(*period_));
  if (kind_ != BlendKind::spline || count < 2 || (count < 3 && !period_)) return;

  // Second derivatives m of the cubic spline through values y at the keyframes solve
  //   h[i-1] m[i-1] + 2 (h[i-1] + h[i]) m[i] + h[i] m[i+1]
  //     = 6 ((y[i+1] - y[i]) / h[i] - (y[i] - y[i-1]) / h[i-1]),
  // for the inner keyframes with m = 0 at the ends (natural), or for all of them cyclically
  // (periodic). Solving for the identity gives the matrix taking y to m.
  const auto n = static_cast<Eigen::Index>(count);
  const auto interval = [&](Eigen::Index i) -> double {
    const auto j = static_cast<std::size_t>(i);
    return j + 1 < count ? double(times_[j + 1] - times_[j])
                         : double(times_.front() + *period_ - times_.back());
  };
  Eigen::MatrixXd system = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXd differences = Eigen::MatrixXd::Zero(n, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!period_ && (i == 0 || i == n - 1)) {
      system(i, i) = 1.0;
      continue;
    }
    const Eigen::Index previous = (i + n - 1) % n;
    const Eigen::Index next = (i + 1) % n;
    const double h_previous = interval(previous);
    const double h_next = interval(i);
    system(i, previous) += h_previous;
    system(i, i) += 2.0 * (h_previous + h_next);
    system(i, next) += h_next;
    differences(i, next) += 6.0 / h_next;
    differences(i, i) -= 6.0 / h_next + 6.0 / h_previous;
    differences(i, previous) += 6.0 / h_previous;
  }
  const Eigen::MatrixXd curvature = system.partialPivLu().solve(differences);
  curvature_.resize(count * count);
  for (Eigen::Index i = 0; i < n; ++i)
    for (Eigen::Index j = 0; j < n; ++j) curvature_[std::size_t(i * n + j)] = curvature(i, j);
}

std::vector<double> KeyframeBlend::weights(std::int64_t time) const {
  const std::size_t count = times_.size();
  std::vector<double> w(count, 0.0);
  // Step 1: the interval [times_[i], times_[i] + h] holding the time.
  if (period_) {
    const std::int64_t offset = ((time - times_.front()) % *period_ + *period_) % *period_;
    time = times_.front() + offset;
  } else if (time <= times_.front() || time >= times_.back()) {
    w[time <= times_.front() ? 0 : count - 1] = 1.0;
    return w;
  }
  const std::size_t i = static_cast<std::size_t>(
      std::upper_bound(times_.begin(), times_.end(), time) - times_.begin() - 1);
  if (time == times_[i]) {
    w[i] = 1.0;
    return w;
  }
  const std::size_t next = (i + 1) % count;
  const double h = double((i + 1 < count ? times_[i + 1] : times_.front() + *period_) - times_[i]);
  const double b = double(time - times_[i]) / h;
  const double a = 1.0 - b;
  // Step 2: linear weights, plus the cubic terms of the spline.
  w[i] += a;
  w[next] += b;
  if (curvature_.empty()) return w;
  const double ca = (a * a * a - a) * h * h / 6.0;
  const double cb = (b * b * b - b) * h * h / 6.0;
  for (std::size_t j = 0; j < count; ++j)
    w[j] += ca * curvature_[i * count + j] + cb * curvature_[next * count + j];
  return w;
}

}  // namespace shellspline::multires
