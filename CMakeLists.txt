cmake_minimum_required(VERSION 3.20)
project(shellspline VERSION 0.1.0 DESCRIPTION "Splines in the space of discrete shells" LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(SHELLSPLINE_WERROR "Treat compiler warnings as errors" OFF)
option(SHELLSPLINE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(SHELLSPLINE_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(SHELLSPLINE_BENCHMARKS "Build the benchmark programs of bench/" ON)
set(SHELLSPLINE_FRAME_STACK_VERSION_MAJOR 1)
set(SHELLSPLINE_FRAME_STACK_VERSION_MINOR 0)

find_package(Eigen3 REQUIRED NO_MODULE)
find_package(OpenMesh REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Catch2 REQUIRED)
find_package(OpenCL REQUIRED)
find_package(OpenMP REQUIRED)
find_package(Threads REQUIRED)

# CHOLMOD (SuiteSparse 5 ships no CMake config on Debian 12).
find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(CHOLMOD_LIBRARY cholmod REQUIRED)
find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig REQUIRED)
# xxHash for frame checksums.
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)

set(SHELLSPLINE_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(SHELLSPLINE_WERROR)
  list(APPEND SHELLSPLINE_WARNINGS -Werror)
endif()
set(SHELLSPLINE_UNDEFINED_BEHAVIOR_SANITIZER -fsanitize=undefined -fno-sanitize-recover=undefined)
if(SHELLSPLINE_SANITIZE OR SHELLSPLINE_FUZZ)
  # -O1: the solvers' Eigen code unoptimised makes the sanitized tests many times slower
  # (minutes per nonlinear spline), and ASan's usual level keeps its reports exact.
  add_compile_options(-fsanitize=address -fno-omit-frame-pointer -O1)
  add_link_options(-fsanitize=address,undefined)
endif()
if(SHELLSPLINE_FUZZ)
  # Coverage for libFuzzer in everything; only tests/fuzz links its driver.
  add_compile_options(${SHELLSPLINE_UNDEFINED_BEHAVIOR_SANITIZER} -fsanitize=fuzzer-no-link)
endif()

# OpenCL programs: kernels/*.cl with their #include'd headers inlined, embedded as strings.
file(GLOB SHELLSPLINE_KERNEL_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/kernels/*.cl)
file(GLOB SHELLSPLINE_KERNEL_HEADERS CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/kernels/*.h)
set(SHELLSPLINE_EMBEDDED_KERNELS ${PROJECT_BINARY_DIR}/generated/embedded_kernels.cpp)
add_custom_command(
  OUTPUT ${SHELLSPLINE_EMBEDDED_KERNELS}
  COMMAND ${CMAKE_COMMAND} -DKERNEL_DIR=${PROJECT_SOURCE_DIR}/kernels -DOUTPUT=${SHELLSPLINE_EMBEDDED_KERNELS}
          -P ${PROJECT_SOURCE_DIR}/cmake/EmbedKernels.cmake
  DEPENDS ${SHELLSPLINE_KERNEL_FILES} ${SHELLSPLINE_KERNEL_HEADERS} ${PROJECT_SOURCE_DIR}/cmake/EmbedKernels.cmake
  COMMENT "Embedding OpenCL kernels")

configure_file(${PROJECT_SOURCE_DIR}/cmake/version.h.in ${PROJECT_BINARY_DIR}/generated/shellspline/version.h @ONLY)

file(GLOB_RECURSE SHELLSPLINE_LIB_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/lib/*.cpp)
add_library(shellspline STATIC ${SHELLSPLINE_LIB_SOURCES} ${SHELLSPLINE_EMBEDDED_KERNELS})
target_include_directories(shellspline PUBLIC
  ${PROJECT_SOURCE_DIR}/lib ${PROJECT_SOURCE_DIR}/kernels ${PROJECT_BINARY_DIR}/generated)
target_include_directories(shellspline SYSTEM PUBLIC ${CHOLMOD_INCLUDE_DIR} ${XXHASH_INCLUDE_DIR})
target_compile_definitions(shellspline PUBLIC
  CL_HPP_TARGET_OPENCL_VERSION=120 CL_HPP_MINIMUM_OPENCL_VERSION=120 CL_HPP_ENABLE_EXCEPTIONS
  _USE_MATH_DEFINES)
target_compile_options(shellspline PRIVATE ${SHELLSPLINE_WARNINGS})
if(SHELLSPLINE_SANITIZE)
  # UBSan in the library, ASan everywhere: the tools' and tests' own files are mostly CLI11's
  # and Catch2's header code, and UBSan's checks there cost much compile time
  # (tools/spline-solve.cpp: 42 s against 25 s with ASan alone; the whole build 716 s against
  # 593 s on a slow 2-core machine), while every call they make into the library is checked.
  target_compile_options(shellspline PRIVATE ${SHELLSPLINE_UNDEFINED_BEHAVIOR_SANITIZER})
endif()
# Math functions need not set errno: sqrt becomes one instruction (and equal square roots are
# computed once) in the element formulas that every target inlines. Nothing traps on
# floating-point exceptions: both sides of a select may be computed, so that loops over elements
# with selects vectorise (lib/shells/descriptors.cpp). No value changes.
target_compile_options(shellspline PUBLIC -fno-math-errno -fno-trapping-math)
# GCC 12 reports a false maybe-uninitialized inside OpenMesh's property containers.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(${PROJECT_SOURCE_DIR}/lib/mesh/mesh_io.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()
target_link_libraries(shellspline PUBLIC
  Eigen3::Eigen OpenMeshCore OpenCL::OpenCL OpenMP::OpenMP_CXX Threads::Threads CLI11::CLI11
  ${CHOLMOD_LIBRARY} ${SUITESPARSECONFIG_LIBRARY} ${XXHASH_LIBRARY})

# One executable per tools/*.cpp, all in build/bin.
file(GLOB SHELLSPLINE_TOOL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/tools/*.cpp)
foreach(tool_source ${SHELLSPLINE_TOOL_SOURCES})
  get_filename_component(tool_name ${tool_source} NAME_WE)
  add_executable(${tool_name} ${tool_source})
  target_link_libraries(${tool_name} PRIVATE shellspline)
  target_compile_options(${tool_name} PRIVATE ${SHELLSPLINE_WARNINGS})
  set_target_properties(${tool_name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)
  list(APPEND SHELLSPLINE_TOOLS ${tool_name})
endforeach()

if(SHELLSPLINE_BENCHMARKS)
  file(GLOB SHELLSPLINE_BENCH_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/*.cpp)
  foreach(bench_source ${SHELLSPLINE_BENCH_SOURCES})
    get_filename_component(bench_name ${bench_source} NAME_WE)
    add_executable(${bench_name} ${bench_source})
    target_link_libraries(${bench_name} PRIVATE shellspline)
    target_compile_options(${bench_name} PRIVATE ${SHELLSPLINE_WARNINGS})
    set_target_properties(${bench_name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
  endforeach()
endif()

enable_testing()
add_subdirectory(tests)
