#pragma once
// Little-endian byte writing and bounds-checked reading (PROTOCOL.md §1.2), shared by the frame,
// message, codec and recording code. Byte order is explicit (shifts, not memcpy of host
// integers), so the format does not depend on the machine; compilers turn the shifts into
// plain loads and stores on little-endian hosts.

#include <bit>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

namespace fovea::proto {

/// Appends little-endian fields to a byte vector.
class ByteWriter {
  public:
    explicit ByteWriter(std::vector<std::uint8_t>& out) : m_out(out) {}

    /// Appends one byte.
    void u8(std::uint8_t v) { m_out.push_back(v); }
    /// Appends a u16, least significant byte first.
    void u16(std::uint16_t v) { put(v, 2); }
    /// Appends a u32, least significant byte first.
    void u32(std::uint32_t v) { put(v, 4); }
    /// Appends a u64, least significant byte first.
    void u64(std::uint64_t v) { put(v, 8); }
    /// Appends an IEEE-754 binary64 as its bit pattern (u64).
    void f64(double v) { u64(std::bit_cast<std::uint64_t>(v)); }
    /// Appends raw bytes.
    void bytes(std::span<const std::uint8_t> b) { m_out.insert(m_out.end(), b.begin(), b.end()); }
    /// Appends a string as u16 length + bytes; the caller keeps it within the u16 range.
    void str(std::string_view s) {
        u16(static_cast<std::uint16_t>(s.size()));
        m_out.insert(m_out.end(), s.begin(), s.end());
    }

  private:
    void put(std::uint64_t v, int n) {
        for (int i = 0; i < n; ++i) m_out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
    }

    std::vector<std::uint8_t>& m_out;
};

/// Reads little-endian fields from a span; every read checks the remaining length first and
/// returns false (consuming nothing) when the bytes run out. Never reads past the end.
class ByteReader {
  public:
    explicit ByteReader(std::span<const std::uint8_t> bytes) : m_bytes(bytes) {}

    /// Reads one byte.
    bool u8(std::uint8_t& v) {
        if (remaining() < 1) return false;
        v = m_bytes[m_pos++];
        return true;
    }
    /// Reads a little-endian u16.
    bool u16(std::uint16_t& v) { return get(v, 2); }
    /// Reads a little-endian u32.
    bool u32(std::uint32_t& v) { return get(v, 4); }
    /// Reads a little-endian u64.
    bool u64(std::uint64_t& v) { return get(v, 8); }
    /// Reads an IEEE-754 binary64 bit pattern.
    bool f64(double& v) {
        std::uint64_t bits = 0;
        if (!u64(bits)) return false;
        v = std::bit_cast<double>(bits);
        return true;
    }
    /// Takes the next `n` bytes as a view into the input.
    bool bytes(std::size_t n, std::span<const std::uint8_t>& out) {
        if (remaining() < n) return false;
        out = m_bytes.subspan(m_pos, n);
        m_pos += n;
        return true;
    }
    /// Reads an unsigned LEB128 varint of at most 10 bytes whose value fits 64 bits.
    bool varint(std::uint64_t& v) {
        std::uint64_t value = 0;
        for (int i = 0; i < 10; ++i) {
            if (m_pos + static_cast<std::size_t>(i) >= m_bytes.size()) return false;
            const std::uint8_t b = m_bytes[m_pos + i];
            // The tenth byte carries bit 63 only; anything above would not fit.
            if (i == 9 && b > 1) return false;
            value |= std::uint64_t(b & 0x7f) << (7 * i);
            if ((b & 0x80) == 0) {
                m_pos += static_cast<std::size_t>(i) + 1;
                v = value;
                return true;
            }
        }
        return false;
    }

    /// Bytes not yet read.
    std::size_t remaining() const { return m_bytes.size() - m_pos; }
    /// Offset of the next byte to read.
    std::size_t offset() const { return m_pos; }

  private:
    template <class T>
    bool get(T& v, int n) {
        if (remaining() < static_cast<std::size_t>(n)) return false;
        std::uint64_t value = 0;
        for (int i = 0; i < n; ++i) value |= std::uint64_t(m_bytes[m_pos + i]) << (8 * i);
        m_pos += static_cast<std::size_t>(n);
        v = static_cast<T>(value);
        return true;
    }

    std::span<const std::uint8_t> m_bytes;
    std::size_t m_pos = 0;
};

/// Bytes the LEB128 form of `v` takes: 1..10.
constexpr std::size_t varint_size(std::uint64_t v) {
    std::size_t n = 1;
    while (v >= 0x80) {
        v >>= 7;
        ++n;
    }
    return n;
}

/// Writes the shortest LEB128 form of `v` at `p` (room for 10 bytes); returns the bytes written.
inline std::size_t write_varint(std::uint8_t* p, std::uint64_t v) {
    std::size_t n = 0;
    while (v >= 0x80) {
        p[n++] = static_cast<std::uint8_t>(v | 0x80);
        v >>= 7;
    }
    p[n++] = static_cast<std::uint8_t>(v);
    return n;
}

/// Appends the shortest LEB128 form of `v`.
inline void append_varint(std::vector<std::uint8_t>& out, std::uint64_t v) {
    std::uint8_t tmp[10];
    const std::size_t n = write_varint(tmp, v);
    out.insert(out.end(), tmp, tmp + n);
}

}  // namespace fovea::proto
