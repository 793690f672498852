#include "common/util/large_buffer.hpp"

#include "common/util/huge_pages.hpp"

#include <sys/mman.h>

#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstring>

namespace fovea::common {

namespace {

constexpr std::size_t huge_page = huge_page_bytes;

std::size_t mapped_bytes(std::size_t bytes) { return (bytes + huge_page - 1) / huge_page * huge_page; }

}  // namespace

std::byte* map_huge_aligned(std::size_t bytes, int prot) {
    void* raw = mmap(nullptr, bytes + huge_page, prot, MAP_PRIVATE | MAP_ANONYMOUS | MAP_NORESERVE,
                     -1, 0);
    if (raw == MAP_FAILED) throw std::bad_alloc();
    auto* base = static_cast<std::byte*>(raw);
    auto* aligned = reinterpret_cast<std::byte*>(
        (reinterpret_cast<std::uintptr_t>(base) + huge_page - 1) & ~(huge_page - 1));
    // Hand back the slack on both sides, so the mapping is exactly [aligned, aligned + bytes).
    const auto head = static_cast<std::size_t>(aligned - base);
    if (head > 0) munmap(base, head);
    munmap(aligned + bytes, huge_page - head);
    return aligned;
}

void* allocate_large(std::size_t bytes) {
    if (bytes < large_buffer_threshold) return std::memset(::operator new(bytes), 0, bytes);
    // 2 MiB-aligned and in 2 MiB pages where the kernel allows (transparent huge pages in
    // madvise mode), then faulted in with one call: on a VM each fresh 4 KiB page is an exit to
    // the hypervisor, and 17 MiB took 74 ms touched page by page, 40 ms with MAP_POPULATE and
    // 4 ms this way.
    const std::size_t length = mapped_bytes(bytes);
    std::byte* aligned = map_huge_aligned(length, PROT_READ | PROT_WRITE);
#ifdef MADV_HUGEPAGE
    (void)madvise(aligned, length, MADV_HUGEPAGE);
#endif
#ifdef MADV_POPULATE_WRITE
    if (madvise(aligned, length, MADV_POPULATE_WRITE) != 0) {
        // Before Linux 5.14, or out of memory: an out-of-memory would only show at first touch.
        if (errno == ENOMEM) {
            munmap(aligned, length);
            throw std::bad_alloc();
        }
    }
#endif
    return aligned;
}

void deallocate_large(void* p, std::size_t bytes) {
    if (!p) return;
    if (bytes < large_buffer_threshold) {
        ::operator delete(p);
    } else {
        munmap(p, mapped_bytes(bytes));
    }
}

}  // namespace fovea::common
