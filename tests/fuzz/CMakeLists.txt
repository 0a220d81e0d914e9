# libFuzzer targets (configure with -DSHELLSPLINE_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++
# -DCMAKE_C_COMPILER=clang; tests/fuzz/run.sh does it all).
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SHELLSPLINE_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++ -DCMAKE_C_COMPILER=clang")
endif()
add_executable(fuzz_stack_reader fuzz_stack_reader.cpp)
target_link_libraries(fuzz_stack_reader PRIVATE shellspline)
target_compile_options(fuzz_stack_reader PRIVATE -fsanitize=fuzzer)
target_link_options(fuzz_stack_reader PRIVATE -fsanitize=fuzzer)
