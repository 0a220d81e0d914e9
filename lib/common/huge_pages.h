#pragma once
/// \file
/// Large buffers on transparent huge pages where the kernel grants them on request
/// (transparent_hugepage=madvise, as on the development VMs). A fresh 1.3 GB elephant factor
/// otherwise faults in 330k pages of 4 KB, which took 1.7 s of a 6.5 s factorization there.

#include <cstddef>

namespace shellspline {

/// Blocks of at least this many bytes go on huge pages.
inline constexpr std::size_t huge_page_threshold = std::size_t{32} << 20;

/// Like std::malloc (free the block with std::free); a block of at least huge_page_threshold
/// bytes starts on a 2 MB boundary and is advised as huge pages (a hint: without them it is an
/// ordinary block). Null when memory is exhausted.
void* allocate_large(std::size_t bytes) noexcept;

/// Like std::calloc, with allocate_large's pages.
void* allocate_large_zeroed(std::size_t count, std::size_t size) noexcept;

}  // namespace shellspline
