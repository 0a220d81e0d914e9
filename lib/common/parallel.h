#pragma once
/// \file
/// Parallel loops for the CPU path. Every iteration writes only its own outputs, so results
/// do not depend on the thread count.

#include <cstddef>
#include <cstdint>

namespace shellspline {

/// Loops shorter than this run on the calling thread: for them a parallel region (and on a
/// loaded machine its barrier, which waits for a descheduled thread) costs more than the work.
inline constexpr std::int64_t parallel_for_minimum = 64;

/// Calls body(i) for i in [0, count), in parallel over the OpenMP threads.
template <typename Body>
void parallel_for(std::size_t count, const Body& body) {
  const auto n = static_cast<std::int64_t>(count);
#pragma omp parallel for schedule(static) if (n >= parallel_for_minimum)
  for (std::int64_t i = 0; i < n; ++i) body(static_cast<std::size_t>(i));
}

/// As parallel_for, with dynamic scheduling for iterations of uneven cost (e.g. whole frames).
template <typename Body>
void parallel_for_dynamic(std::size_t count, const Body& body) {
  const auto n = static_cast<std::int64_t>(count);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t i = 0; i < n; ++i) body(static_cast<std::size_t>(i));
}

}  // namespace shellspline
