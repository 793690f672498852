#pragma once
// Bytes written by hand from PROTOCOL.md, for hostile-input tests: little-endian fields,
// LEB128 varints, zigzag and whole frames with their CRC-32, none of it through proto/'s
// encoders, so a test can hold what those encoders never produce (a delta of 2^64 − 1, a
// length that overflows, a count past every limit).

#include <bit>
#include <cstdint>
#include <string_view>
#include <vector>

namespace fovea::test {

/// A growing byte string with the field writers of PROTOCOL.md §1.2–1.3.
class HandBytes {
  public:
    HandBytes& u8(std::uint8_t v) {
        m_bytes.push_back(v);
        return *this;
    }
    HandBytes& u16(std::uint16_t v) { return le(v, 2); }
    HandBytes& u32(std::uint32_t v) { return le(v, 4); }
    HandBytes& u64(std::uint64_t v) { return le(v, 8); }
    HandBytes& f64(double v) { return u64(std::bit_cast<std::uint64_t>(v)); }
    /// Unsigned LEB128, shortest form (§1.3).
    HandBytes& varint(std::uint64_t v) {
        while (v >= 0x80) {
            m_bytes.push_back(static_cast<std::uint8_t>(v | 0x80));
            v >>= 7;
        }
        m_bytes.push_back(static_cast<std::uint8_t>(v));
        return *this;
    }
    /// A map text of §4.4: varint length, then the bytes.
    HandBytes& text(std::string_view s) {
        varint(s.size());
        m_bytes.insert(m_bytes.end(), s.begin(), s.end());
        return *this;
    }
    /// A `str` of §1.2: u16 length, then the bytes.
    HandBytes& str(std::string_view s) {
        u16(static_cast<std::uint16_t>(s.size()));
        m_bytes.insert(m_bytes.end(), s.begin(), s.end());
        return *this;
    }
    HandBytes& bytes(const std::vector<std::uint8_t>& b) {
        m_bytes.insert(m_bytes.end(), b.begin(), b.end());
        return *this;
    }

    const std::vector<std::uint8_t>& data() const { return m_bytes; }
    std::size_t size() const { return m_bytes.size(); }

  private:
    HandBytes& le(std::uint64_t v, int n) {
        for (int i = 0; i < n; ++i) m_bytes.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
        return *this;
    }

    std::vector<std::uint8_t> m_bytes;
};

/// Zigzag of a signed 64-bit step (§1.3 and §4.5).
constexpr std::uint64_t zigzag(std::int64_t v) {
    return (static_cast<std::uint64_t>(v) << 1) ^ static_cast<std::uint64_t>(v >> 63);
}

/// CRC-32 of §2, bit by bit (reflected 0xEDB88320, initial and final XOR 0xFFFFFFFF).
inline std::uint32_t spec_crc32(const std::vector<std::uint8_t>& bytes) {
    std::uint32_t crc = 0xffffffffu;
    for (std::uint8_t b : bytes) {
        crc ^= b;
        for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xedb88320u & (0u - (crc & 1u)));
    }
    return crc ^ 0xffffffffu;
}

/// One frame of §2 around `payload`: magic, version 1, type, length, CRC-32.
inline std::vector<std::uint8_t> hand_frame(std::uint16_t type,
                                            const std::vector<std::uint8_t>& payload) {
    HandBytes f;
    f.u8('F').u8('V').u8('E').u8('A').u16(1).u16(type);
    f.u32(static_cast<std::uint32_t>(payload.size())).u32(spec_crc32(payload)).bytes(payload);
    return f.data();
}

}  // namespace fovea::test
