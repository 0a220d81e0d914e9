#pragma once
/// \file
/// Loops over elements that the compiler should vectorise (GCC on x86-64; elsewhere both
/// macros are empty and the loops stay scalar):
/// - SHELLSPLINE_VECTOR_CLONES before the function: GCC compiles it twice, for AVX2 (4 doubles
///   per instruction) and for the baseline x86-64 (2), and picks one when the program starts.
///   Not FMA, which would round differently: both clones give the same bits.
/// - SHELLSPLINE_VECTOR_LOOP before the loop: vectorise despite the gathers (GCC's cost model
///   declines them otherwise). Clang reports the same request as a failed transformation.

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define SHELLSPLINE_VECTOR_CLONES __attribute__((target_clones("avx2", "default")))
#define SHELLSPLINE_VECTOR_LOOP _Pragma("omp simd")
#else
#define SHELLSPLINE_VECTOR_CLONES
#define SHELLSPLINE_VECTOR_LOOP
#endif
