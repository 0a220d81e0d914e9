#include "solve/reduction.h"

#include <vector>

#include "common/parallel.h"

namespace shellspline::solve {

double deterministic_sum(const double* values, std::size_t count) {
  constexpr std::size_t chunk = 4096;
  const std::size_t chunk_count = (count + chunk - 1) / chunk;
  if (chunk_count <= 1) {
    double sum = 0.0;
    for (std::size_t i = 0; i < count; ++i) sum += values[i];
    return sum;
  }
  std::vector<double> partial(chunk_count, 0.0);
  parallel_for(chunk_count, [&](std::size_t c) {
    const std::size_t end = c + 1 == chunk_count ? count : (c + 1) * chunk;
    double sum = 0.0;
    for (std::size_t i = c * chunk; i < end; ++i) sum += values[i];
    partial[c] = sum;
  });
  double sum = 0.0;
  for (const double value : partial) sum += value;
  return sum;
}

}  // namespace shellspline::solve
