#pragma once
// For large_buffer.cpp and reserved_array.cpp only: the 2 MiB-aligned anonymous mapping both
// build on (transparent huge pages need 2 MiB-aligned ranges).

#include <cstddef>

namespace fovea::common {

constexpr std::size_t huge_page_bytes = std::size_t{2} << 20;

/// `bytes` of anonymous memory with protection `prot`, starting on a 2 MiB boundary (nothing
/// faulted in yet; MAP_NORESERVE). Throws std::bad_alloc.
std::byte* map_huge_aligned(std::size_t bytes, int prot);

}  // namespace fovea::common
