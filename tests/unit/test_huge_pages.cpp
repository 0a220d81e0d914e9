// Large blocks of common/huge_pages.h, and CHOLMOD's allocations routed through them.

#include <SuiteSparse_config.h>

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstdlib>
#include <limits>

#include "common/huge_pages.h"
#include "solve/shared_cholesky.h"

using namespace shellspline;

namespace {

constexpr std::uintptr_t huge_page = std::uintptr_t{2} << 20;

bool on_huge_page_boundary(const void* block) {
  return reinterpret_cast<std::uintptr_t>(block) % huge_page == 0;
}

}  // namespace

TEST_CASE("large blocks start on 2 MB boundaries and small ones are ordinary", "[huge-pages]") {
  void* small = allocate_large(1000);
  REQUIRE(small != nullptr);
  static_cast<char*>(small)[999] = 1;
  std::free(small);

  const std::size_t bytes = huge_page_threshold + 12345;
  char* large = static_cast<char*>(allocate_large(bytes));
  REQUIRE(large != nullptr);
  CHECK(on_huge_page_boundary(large));
  large[0] = 1;
  large[bytes - 1] = 2;
  CHECK(large[0] + large[bytes - 1] == 3);
  std::free(large);
}

TEST_CASE("zeroed large blocks are zero, and overflowing sizes are refused", "[huge-pages]") {
  const std::size_t count = huge_page_threshold / sizeof(double) + 7;
  auto* zeroed = static_cast<double*>(allocate_large_zeroed(count, sizeof(double)));
  REQUIRE(zeroed != nullptr);
  CHECK(on_huge_page_boundary(zeroed));
  bool all_zero = true;
  for (std::size_t i = 0; i < count; i += 4099) all_zero = all_zero && zeroed[i] == 0.0;
  CHECK(all_zero);
  CHECK(zeroed[count - 1] == 0.0);
  std::free(zeroed);

  CHECK(allocate_large_zeroed(std::numeric_limits<std::size_t>::max() / 2, 4) == nullptr);
  void* small = allocate_large_zeroed(3, 5);
  REQUIRE(small != nullptr);
  CHECK(static_cast<unsigned char*>(small)[14] == 0);
  std::free(small);
}

TEST_CASE("CHOLMOD allocates through allocate_large once a workspace exists", "[huge-pages]") {
  const solve::CholmodWorkspace workspace;
  CHECK(SuiteSparse_config.malloc_func == &allocate_large);
  CHECK(SuiteSparse_config.calloc_func == &allocate_large_zeroed);
  void* block = SuiteSparse_malloc(huge_page_threshold / 8, 8);
  REQUIRE(block != nullptr);
  CHECK(on_huge_page_boundary(block));
  SuiteSparse_free(block);
}
