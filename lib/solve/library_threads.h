#pragma once
/// \file
/// The threads of the numerical libraries underneath (OpenBLAS, and OpenMP regions inside
/// CHOLMOD, which asks for a fixed number of threads). Code that runs many single-threaded
/// factorizations in its own parallel threads turns both off, so that nothing oversubscribes
/// the cores and every result is independent of the thread count.

namespace shellspline::solve {

/// The BLAS thread count, or 1 when the BLAS cannot say (a reference BLAS is serial).
int blas_threads();
/// Sets the BLAS thread count where the BLAS allows it (OpenBLAS); otherwise does nothing.
void set_blas_threads(int threads);

/// The process-wide default of the tools: the BLAS on one thread, and OpenBLAS's idle worker
/// threads stopped, unless OPENBLAS_NUM_THREADS asks otherwise.
/// The parallelism is the tools' own, over frames, terms and elements; an idle OpenBLAS
/// worker spins (sched_yield) for a while after every multithreaded call and takes the core an
/// OpenMP thread needs: on 2 cores the ellipsoid spline took 7.2 s with it, 2.8 s without, and
/// the cactus geodesic the same time either way.
/// \pre no other thread is in a BLAS call (tools call it first thing)
void use_serial_blas_unless_asked();

/// For a scope: the BLAS on one thread (process-wide) and every OpenMP parallel region that the
/// calling thread starts serial (OpenMP's max-active-levels 0, a setting of the calling
/// thread); both restored afterwards. Threads the caller starts itself (std::thread) run in
/// parallel and begin with the process defaults: each calls run_parallel_for_serially()
/// (common/parallel.h), or CHOLMOD opens a team of all cores inside every one of them.
class ScopedSingleThreadedLibraries {
 public:
  ScopedSingleThreadedLibraries();
  ~ScopedSingleThreadedLibraries();
  ScopedSingleThreadedLibraries(const ScopedSingleThreadedLibraries&) = delete;
  ScopedSingleThreadedLibraries& operator=(const ScopedSingleThreadedLibraries&) = delete;

 private:
  int saved_blas_threads_;
  int saved_active_levels_;
};

}  // namespace shellspline::solve
