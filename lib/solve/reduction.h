#pragma once
/// \file
/// Sums whose bits do not depend on the thread count: fixed-size chunks summed in parallel,
/// then the chunk sums in order.

#include <cstddef>

namespace shellspline::solve {

/// Sum of values[0 .. count), the same bits for any number of OpenMP threads.
double deterministic_sum(const double* values, std::size_t count);

}  // namespace shellspline::solve
