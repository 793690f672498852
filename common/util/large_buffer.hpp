#pragma once
// An allocator for the big flat arrays (volumes, coefficient grids) that asks the kernel to
// fill the pages up front.
//
// Why: a fresh 512 MiB array costs one page fault per 4 KiB page on first touch. On the virtual
// machines fovea runs on (a firecracker VM here) that is ~1.2 s for 512 MiB, more than the
// whole 512³ transform, and a first frame's 17 MiB of columns took 74 ms. Mapped in 2 MiB
// pages (transparent huge pages, where the kernel allows) and faulted in with one madvise
// call, the same 17 MiB take ~4 ms. Small requests go to operator new as usual.
//
// Memory comes back zeroed (mmap's pages are, small blocks are cleared), so the allocator
// default-initialises instead of value-initialising: `LargeVector<int> v(n)` is n zeros without a
// single-threaded zeroing pass, and the first real writes — which cost the most here — happen
// in whatever parallel loop fills the array.

#include <cstddef>
#include <new>
#include <utility>
#include <vector>

namespace fovea::common {

/// Allocations of at least this many bytes (one huge page) are mmap'ed and populated.
constexpr std::size_t large_buffer_threshold = std::size_t{2} << 20;

/// `bytes` of zeroed memory; throws std::bad_alloc.
void* allocate_large(std::size_t bytes);
void deallocate_large(void* p, std::size_t bytes);

/// std::allocator-compatible; stateless, so containers using it swap and move freely.
template <class T>
struct LargeBufferAllocator {
    using value_type = T;
    LargeBufferAllocator() = default;
    template <class U>
    LargeBufferAllocator(const LargeBufferAllocator<U>&) {}

    T* allocate(std::size_t n) {
        if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_alloc();
        return static_cast<T*>(allocate_large(n * sizeof(T)));
    }
    void deallocate(T* p, std::size_t n) { deallocate_large(p, n * sizeof(T)); }
    /// Default-initialises (the memory is already zero); other constructions as usual.
    template <class U, class... Args>
    void construct(U* p, Args&&... args) {
        if constexpr (sizeof...(Args) == 0) {
            ::new (static_cast<void*>(p)) U;
        } else {
            ::new (static_cast<void*>(p)) U(std::forward<Args>(args)...);
        }
    }
    template <class U>
    bool operator==(const LargeBufferAllocator<U>&) const {
        return true;
    }
};

/// A std::vector whose big buffers are populated up front.
template <class T>
using LargeVector = std::vector<T, LargeBufferAllocator<T>>;

}  // namespace fovea::common
