// The thread settings of common/parallel.h and solve/library_threads.h.

#include <dlfcn.h>
#include <omp.h>

#include <algorithm>
#include <catch2/catch.hpp>
#include <cstdlib>
#include <thread>
#include <vector>

#include "common/parallel.h"
#include "solve/library_threads.h"

using namespace shellspline;

namespace {

/// The team size of a region that asks for two threads, as CHOLMOD's regions do, started on a
/// new std::thread after `prepare`.
int team_size_on_new_thread(void (*prepare)()) {
  int size = 0;
  std::thread thread([&] {
    prepare();
#pragma omp parallel num_threads(2)
    {
#pragma omp single
      size = omp_get_num_threads();
    }
  });
  thread.join();
  return size;
}

}  // namespace

TEST_CASE(
    "run_parallel_for_serially makes the regions of the calling thread serial, even those "
    "that ask for a thread count",
    "[parallel]") {
  // A new thread starts from the process defaults, whatever this thread has set.
  const int saved_levels = omp_get_max_active_levels();
  omp_set_max_active_levels(0);
  CHECK(team_size_on_new_thread([] {}) == 2);
  omp_set_max_active_levels(saved_levels);
  CHECK(team_size_on_new_thread(run_parallel_for_serially) == 1);
}

TEST_CASE("parallel_for_ranges covers the range once, in contiguous pieces", "[parallel]") {
  for (const std::size_t count : {0, 1, 63, 64, 1001}) {
    std::vector<int> visits(count, 0);
    parallel_for_ranges(count, [&](std::size_t begin, std::size_t end) {
      for (std::size_t i = begin; i < end; ++i) ++visits[i];
    });
    CHECK(std::count(visits.begin(), visits.end(), 1) == static_cast<long>(count));
  }
}

TEST_CASE("use_serial_blas_unless_asked stops OpenBLAS's idle workers", "[parallel][blas]") {
  // blas_server_avail is OpenBLAS's flag for a running worker pool; other BLAS have none.
  const auto* pool_running = static_cast<const int*>(dlsym(RTLD_DEFAULT, "blas_server_avail"));
  if (!pool_running || std::getenv("OPENBLAS_NUM_THREADS")) {
    WARN("not OpenBLAS, or OPENBLAS_NUM_THREADS is set: nothing to stop");
    return;
  }
  solve::use_serial_blas_unless_asked();
  CHECK(*pool_running == 0);
  CHECK(solve::blas_threads() == 1);
  // Setting the count it already has must not start the pool again (OpenBLAS would).
  { const solve::ScopedSingleThreadedLibraries serial; }
  solve::set_blas_threads(1);
  CHECK(*pool_running == 0);
}
