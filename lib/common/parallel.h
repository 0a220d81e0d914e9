#pragma once
/// \file
/// Parallel loops for the CPU path. Every iteration writes only its own outputs, so results
/// do not depend on the thread count.

#include <omp.h>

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

/// As parallel_for, calling body(begin, end) once per thread on contiguous ranges that cover
/// [0, count): for loops the compiler should vectorise.
template <typename Body>
void parallel_for_ranges(std::size_t count, const Body& body) {
  const auto n = static_cast<std::int64_t>(count);
#pragma omp parallel if (n >= parallel_for_minimum)
  {
    const std::int64_t threads = omp_get_num_threads();
    const std::int64_t thread = omp_get_thread_num();
    body(static_cast<std::size_t>(n * thread / threads),
         static_cast<std::size_t>(n * (thread + 1) / threads));
  }
}

/// As parallel_for, with dynamic scheduling for iterations of uneven cost (e.g. whole frames).
template <typename Body>
void parallel_for_dynamic(std::size_t count, const Body& body) {
  const auto n = static_cast<std::int64_t>(count);
#pragma omp parallel for schedule(dynamic, 1)
  for (std::int64_t i = 0; i < n; ++i) body(static_cast<std::size_t>(i));
}

/// Threads available to parallel_for (OMP_NUM_THREADS, else the processor count).
inline std::size_t parallel_thread_count() {
  return static_cast<std::size_t>(omp_get_max_threads());
}

/// Makes every OpenMP parallel region started on the calling thread run on that thread alone:
/// parallel_for, and the regions inside libraries such as CHOLMOD, which ask for a fixed
/// number of threads (only max-active-levels 0 stops those). For threads that are themselves
/// one of several working in parallel (e.g. on different frames). Both settings belong to the
/// calling thread: a thread started with std::thread begins with the process defaults, so
/// each must call this itself.
inline void run_parallel_for_serially() {
  omp_set_num_threads(1);
  omp_set_max_active_levels(0);
}

}  // namespace shellspline
