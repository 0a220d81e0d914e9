#include "common/huge_pages.h"

#include <sys/mman.h>

#include <cstdlib>
#include <cstring>

namespace shellspline {

void* allocate_large(std::size_t bytes) noexcept {
  if (bytes < huge_page_threshold) return std::malloc(bytes);
  constexpr std::size_t huge_page = std::size_t{2} << 20;
  void* block = nullptr;
  if (posix_memalign(&block, huge_page, bytes) != 0) return nullptr;
  // Advice only: where huge pages are off, the block is an ordinary one.
  madvise(block, bytes, MADV_HUGEPAGE);
  return block;
}

void* allocate_large_zeroed(std::size_t count, std::size_t size) noexcept {
  if (size != 0 && count > static_cast<std::size_t>(-1) / size) return nullptr;
  const std::size_t bytes = count * size;
  if (bytes < huge_page_threshold) return std::calloc(count, size);
  void* block = allocate_large(bytes);
  if (block) std::memset(block, 0, bytes);
  return block;
}

}  // namespace shellspline
