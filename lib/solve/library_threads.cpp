#include "solve/library_threads.h"

#include <dlfcn.h>
#include <omp.h>

#include <cstdlib>

namespace shellspline::solve {
namespace {

// OpenBLAS exports these; looked up at run time so that any BLAS can be linked.
using GetThreads = int (*)();
using SetThreads = void (*)(int);
using Shutdown = int (*)();

GetThreads get_function() {
  static const auto function =
      reinterpret_cast<GetThreads>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  return function;
}

SetThreads set_function() {
  static const auto function =
      reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  return function;
}

/// OpenBLAS's blas_thread_shutdown_: joins its worker threads (a later multithreaded call
/// starts them again).
Shutdown shutdown_function() {
  static const auto function =
      reinterpret_cast<Shutdown>(dlsym(RTLD_DEFAULT, "blas_thread_shutdown_"));
  return function;
}

}  // namespace

int blas_threads() {
  const GetThreads get = get_function();
  return get ? get() : 1;
}

void set_blas_threads(int threads) {
  const int count = threads < 1 ? 1 : threads;
  // openblas_set_num_threads starts a stopped worker pool again, even for the count it has.
  if (count == blas_threads()) return;
  if (const SetThreads set = set_function()) set(count);
}

void use_serial_blas_unless_asked() {
  const char* asked = std::getenv("OPENBLAS_NUM_THREADS");
  if (asked && *asked) return;
  set_blas_threads(1);
  // OpenBLAS starts its worker threads as it loads, and each spins (sched_yield) for 2^28
  // cycles, about 0.1 s, before it sleeps: every tool paid 0.06 s of CPU for them, and on 2
  // cores a third of the runs of a 10 ms spline-solve took 0.1 s, its OpenMP threads waiting
  // behind the spinning one.
  if (const Shutdown shutdown = shutdown_function()) shutdown();
}

ScopedSingleThreadedLibraries::ScopedSingleThreadedLibraries()
    : saved_blas_threads_(blas_threads()), saved_active_levels_(omp_get_max_active_levels()) {
  set_blas_threads(1);
  omp_set_max_active_levels(0);
}

ScopedSingleThreadedLibraries::~ScopedSingleThreadedLibraries() {
  omp_set_max_active_levels(saved_active_levels_);
  set_blas_threads(saved_blas_threads_);
}

}  // namespace shellspline::solve
