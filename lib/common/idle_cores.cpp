#include "common/idle_cores.h"

#include <algorithm>
#include <atomic>

namespace shellspline {
namespace {

std::atomic<int> idle_cores{0};

}  // namespace

bool borrow_idle_core() {
  int idle = idle_cores.load(std::memory_order_relaxed);
  while (idle > 0)
    if (idle_cores.compare_exchange_weak(idle, idle - 1, std::memory_order_acquire)) return true;
  return false;
}

void lend_cores(int count) {
  idle_cores.fetch_add(count, std::memory_order_release);
}

void withdraw_cores(int count) {
  idle_cores.fetch_sub(count, std::memory_order_release);
}

ScopedIdleCores::ScopedIdleCores(int count) : count_(std::max(count, 0)) {
  lend_cores(count_);
}

ScopedIdleCores::~ScopedIdleCores() {
  withdraw_cores(count_);
}

}  // namespace shellspline
