#pragma once
/// \file
/// The OpenCL programs of kernels/*.cl, embedded at build time (cmake/EmbedKernels.cmake).

#include <vector>

namespace shellspline::opencl {

struct EmbeddedProgram {
  const char* name;    ///< file name without ".cl"
  const char* source;  ///< the program with its headers inlined
};

const std::vector<EmbeddedProgram>& embedded_programs();

}  // namespace shellspline::opencl
