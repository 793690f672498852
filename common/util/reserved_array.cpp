#include "common/util/reserved_array.hpp"

#include "common/util/huge_pages.hpp"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <new>
#include <utility>

namespace fovea::common {

namespace {

std::size_t page_bytes() {
    static const std::size_t page = static_cast<std::size_t>(sysconf(_SC_PAGESIZE));
    return page;
}

std::size_t round_up(std::size_t n, std::size_t unit) { return (n + unit - 1) / unit * unit; }

// Steps grow with the array (so a small stream commits little) up to a cap (so a big one holds
// little beyond its size).
constexpr std::size_t first_step = std::size_t{64} << 10;
constexpr std::size_t largest_step = std::size_t{8} << 20;
constexpr std::size_t huge_page = huge_page_bytes;

}  // namespace

ReservedBytes::ReservedBytes(std::size_t max_bytes) {
    if (max_bytes == 0) return;
    if (max_bytes > static_cast<std::size_t>(-1) - page_bytes()) throw std::bad_alloc();
    const std::size_t bytes = round_up(max_bytes, page_bytes());
    // 2 MiB-aligned, so whole huge pages fit (see grow()).
    m_base = map_huge_aligned(bytes, PROT_NONE);
    m_reserved = bytes;
}

ReservedBytes::~ReservedBytes() { release(); }

ReservedBytes::ReservedBytes(ReservedBytes&& other) noexcept
    : m_base(std::exchange(other.m_base, nullptr)),
      m_reserved(std::exchange(other.m_reserved, 0)),
      m_committed(std::exchange(other.m_committed, 0)) {}

ReservedBytes& ReservedBytes::operator=(ReservedBytes&& other) noexcept {
    if (this != &other) {
        release();
        m_base = std::exchange(other.m_base, nullptr);
        m_reserved = std::exchange(other.m_reserved, 0);
        m_committed = std::exchange(other.m_committed, 0);
    }
    return *this;
}

void ReservedBytes::release() noexcept {
    if (m_base != nullptr) munmap(m_base, m_reserved);
    m_base = nullptr;
    m_reserved = m_committed = 0;
}

void ReservedBytes::grow(std::size_t bytes) {
    if (bytes > m_reserved) throw std::bad_alloc();
    const std::size_t step = std::clamp(m_committed, first_step, largest_step);
    // Past the first huge page, steps end on huge-page boundaries so whole 2 MiB pages fit.
    const std::size_t unit = m_committed + step >= huge_page ? huge_page : page_bytes();
    const std::size_t target =
        std::min(m_reserved, round_up(std::max(bytes, m_committed + step), unit));
    std::byte* from = m_base + m_committed;
    const std::size_t length = target - m_committed;
    if (mprotect(from, length, PROT_READ | PROT_WRITE) != 0) throw std::bad_alloc();
    // In 2 MiB pages where the kernel allows, and one call faults the whole step in (kernels
    // before 5.14 lack it and fault page by page): on a VM each fresh 4 KiB page is an exit to
    // the hypervisor (see large_buffer.hpp).
#ifdef MADV_HUGEPAGE
    (void)madvise(from, length, MADV_HUGEPAGE);
#endif
#ifdef MADV_POPULATE_WRITE
    (void)madvise(from, length, MADV_POPULATE_WRITE);
#endif
    m_committed = target;
}

}  // namespace fovea::common
