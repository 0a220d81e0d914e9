# Unit tests (Catch2) and pipeline tests (shell), all run by ctest.
file(GLOB SHELLSPLINE_UNIT_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/*.cpp)
add_executable(unit_tests ${SHELLSPLINE_UNIT_TEST_SOURCES})
target_link_libraries(unit_tests PRIVATE shellspline Catch2::Catch2)
target_compile_options(unit_tests PRIVATE ${SHELLSPLINE_WARNINGS})
if(SHELLSPLINE_SANITIZE)
  # GCC 12 at -O1 with ASan warns of uninitialised members inside libstdc++'s <regex>, which
  # Catch2 uses: a known false positive in a system header.
  target_compile_options(unit_tests PRIVATE -Wno-maybe-uninitialized)
endif()
target_compile_definitions(unit_tests PRIVATE SHELLSPLINE_SHARED_DATA="${PROJECT_SOURCE_DIR}/../shared/data")
# GCC 12 reports a false maybe-uninitialized inside OpenMesh's property containers.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(${CMAKE_CURRENT_SOURCE_DIR}/unit/test_mesh_io.cpp PROPERTIES COMPILE_OPTIONS -Wno-maybe-uninitialized)
endif()

set(SHELLSPLINE_TEST_ENVIRONMENT
  "POCL_CACHE_DIR=${PROJECT_BINARY_DIR}/pocl-cache"
  "SHELLSPLINE_BIN=${PROJECT_BINARY_DIR}/bin"
  "SHELLSPLINE_SHARED_DATA=${PROJECT_SOURCE_DIR}/../shared/data"
  "OMP_NUM_THREADS=2")

include(Catch)
catch_discover_tests(unit_tests TEST_PREFIX "unit." PROPERTIES ENVIRONMENT "${SHELLSPLINE_TEST_ENVIRONMENT}")

file(GLOB SHELLSPLINE_PIPELINE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/pipeline/*.sh)
list(FILTER SHELLSPLINE_PIPELINE_TESTS EXCLUDE REGEX "/lib\\.sh$")  # helpers, not a test
foreach(script ${SHELLSPLINE_PIPELINE_TESTS})
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME pipeline.${name} COMMAND bash ${script})
  set_tests_properties(pipeline.${name} PROPERTIES ENVIRONMENT "${SHELLSPLINE_TEST_ENVIRONMENT}")
endforeach()

if(SHELLSPLINE_FUZZ)
  add_subdirectory(fuzz)
endif()
