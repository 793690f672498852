#pragma once
// ReservedArray: a growing array of trivially copyable elements that never moves. It reserves
// address space for the most elements its owner can ever hold (no memory behind it yet) and
// commits and pre-faults pages in steps as it grows.
//
// Why: a std::vector that doubles holds up to twice what it needs and copies everything at each
// doubling (three times the size, briefly), and every fresh page is a fault on first touch —
// about 2.3 µs each on the VMs fovea runs on, so a cold frame pays a storm of them. Here the
// elements stay where they are, the slack is at most one step (8 MiB at most), and each step's
// pages are faulted in one madvise call. The reservation is PROT_NONE, so it is not charged as
// committed memory even under strict overcommit, and a read past the committed end faults.

#include <cstddef>
#include <cstring>
#include <new>
#include <type_traits>

namespace fovea::common {

/// The untyped part: one reservation, committed from its start.
class ReservedBytes {
  public:
    ReservedBytes() = default;
    /// Reserves `max_bytes` of address space (rounded up to pages); throws std::bad_alloc.
    explicit ReservedBytes(std::size_t max_bytes);
    ~ReservedBytes();
    ReservedBytes(ReservedBytes&& other) noexcept;
    ReservedBytes& operator=(ReservedBytes&& other) noexcept;
    ReservedBytes(const ReservedBytes&) = delete;
    ReservedBytes& operator=(const ReservedBytes&) = delete;

    std::byte* data() const { return m_base; }
    std::size_t reserved() const { return m_reserved; }
    std::size_t committed() const { return m_committed; }
    /// Makes at least the first `bytes` writable and faulted in (growing by steps); throws
    /// std::bad_alloc when `bytes` exceeds the reservation or the kernel refuses.
    void commit(std::size_t bytes) {
        if (bytes > m_committed) grow(bytes);
    }

  private:
    void grow(std::size_t bytes);
    void release() noexcept;

    std::byte* m_base = nullptr;
    std::size_t m_reserved = 0;
    std::size_t m_committed = 0;
};

template <class T>
class ReservedArray {
    static_assert(std::is_trivially_copyable_v<T>);

  public:
    ReservedArray() = default;
    /// Room for at most `max_elements`; nothing is committed yet.
    explicit ReservedArray(std::size_t max_elements)
        : m_bytes(checked_bytes(max_elements)), m_max(max_elements) {}
    ReservedArray(ReservedArray&&) noexcept = default;
    ReservedArray& operator=(ReservedArray&&) noexcept = default;
    ReservedArray(const ReservedArray& other) : ReservedArray(other.m_max) {
        m_bytes.commit(other.m_size * sizeof(T));
        if (other.m_size > 0) std::memcpy(m_bytes.data(), other.data(), other.m_size * sizeof(T));
        m_size = other.m_size;
    }
    ReservedArray& operator=(const ReservedArray& other) {
        if (this != &other) *this = ReservedArray(other);
        return *this;
    }

    T* data() { return reinterpret_cast<T*>(m_bytes.data()); }
    const T* data() const { return reinterpret_cast<const T*>(m_bytes.data()); }
    T& operator[](std::size_t i) { return data()[i]; }
    const T& operator[](std::size_t i) const { return data()[i]; }
    std::size_t size() const { return m_size; }
    std::size_t max_size() const { return m_max; }
    /// Bytes of memory behind the array (committed pages), for memory reports.
    std::size_t memory_bytes() const { return m_bytes.committed(); }

    /// Appends a value-initialised element and returns it; throws std::bad_alloc past max_size.
    T& emplace_back() {
        if (m_size == m_max) throw std::bad_alloc();
        m_bytes.commit((m_size + 1) * sizeof(T));
        T* slot = data() + m_size;
        ::new (static_cast<void*>(slot)) T{};
        ++m_size;
        return *slot;
    }

  private:
    static std::size_t checked_bytes(std::size_t n) {
        if (n > static_cast<std::size_t>(-1) / sizeof(T)) throw std::bad_alloc();
        return n * sizeof(T);
    }

    ReservedBytes m_bytes;
    std::size_t m_size = 0;
    std::size_t m_max = 0;
};

}  // namespace fovea::common
