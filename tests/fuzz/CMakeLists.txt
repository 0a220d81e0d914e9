# libFuzzer targets (configure with -DSHELLSPLINE_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++
# -DCMAKE_C_COMPILER=clang; tests/fuzz/run.sh does it all).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SHELLSPLINE_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
endif()
# The reader and what it calls, compiled on their own: the whole library under clang with the
# sanitizers and coverage took most of CI's fuzzing step (about 8 of its 10 minutes on a slow
# machine), for code the fuzzer never reaches.
add_executable(fuzz_stack_reader fuzz_stack_reader.cpp
  ${PROJECT_SOURCE_DIR}/lib/stack/frame_stack.cpp
  ${PROJECT_SOURCE_DIR}/lib/common/byte_stream.cpp
  ${PROJECT_SOURCE_DIR}/lib/common/error.cpp
  ${PROJECT_SOURCE_DIR}/lib/common/invocation.cpp
  ${PROJECT_SOURCE_DIR}/lib/mesh/topology.cpp)
target_include_directories(fuzz_stack_reader PRIVATE
  ${PROJECT_SOURCE_DIR}/lib ${PROJECT_BINARY_DIR}/generated)
target_include_directories(fuzz_stack_reader SYSTEM PRIVATE ${XXHASH_INCLUDE_DIR})
target_compile_options(fuzz_stack_reader PRIVATE ${SHELLSPLINE_WARNINGS} -fsanitize=fuzzer)
target_link_options(fuzz_stack_reader PRIVATE -fsanitize=fuzzer)
target_link_libraries(fuzz_stack_reader PRIVATE ${XXHASH_LIBRARY})
