#pragma once
/// \file
/// Wall-clock intervals for the tools' timing reports.

#include <chrono>

namespace shellspline {

/// Seconds elapsed since `start` (a steady clock: unaffected by changes of the system time).
inline double seconds_since(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

}  // namespace shellspline
