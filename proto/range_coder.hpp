#pragma once
// The binary range coder of the modelled node encoding (PROTOCOL.md §4.6.2): LZMA's carry-less
// range coder with 15-bit adaptive probabilities. Written out in full in PROTOCOL.md, so a peer
// can be written from the text; these two classes are that text in C++.
//
// Why a binary coder with adaptive probabilities and not zstd: zstd's Huffman literals cost at
// least one bit a byte, and most fine-level wavelet coefficients of an MRI are 0 or ±1 in a
// context where that is nearly certain; an adaptive binary model pays a fraction of a bit there.

#include <cstddef>
#include <cstdint>
#include <span>
#include <vector>

namespace fovea::proto {

/// Probability that the next bit is 0, in 1/32768 units; starts at one half.
struct BitModel {
    static constexpr int bits = 15;
    static constexpr std::uint32_t one = 1u << bits;
    static constexpr int adapt_shift = 5;
    std::uint16_t p = one / 2;

    void update(int bit) {
        if (bit) {
            p = static_cast<std::uint16_t>(p - (p >> adapt_shift));
        } else {
            p = static_cast<std::uint16_t>(p + ((one - p) >> adapt_shift));
        }
    }
};

/// Encodes bits into `out`; finish() writes the last bytes (5 in all beyond the coded ones).
class RangeEncoder {
  public:
    explicit RangeEncoder(std::vector<std::uint8_t>& out) : m_out(out) {}

    void bit(BitModel& m, int bit) {
        const std::uint32_t bound = (m_range >> BitModel::bits) * m.p;
        if (bit) {
            m_low += bound;
            m_range -= bound;
        } else {
            m_range = bound;
        }
        m.update(bit);
        normalize();
    }

    /// `count` <= 32 bits of `value`, most significant first, each with probability one half.
    void direct_bits(std::uint32_t value, int count) {
        for (int i = count - 1; i >= 0; --i) {
            m_range >>= 1;
            if ((value >> i) & 1u) m_low += m_range;
            normalize();
        }
    }

    void finish() {
        for (int i = 0; i < 5; ++i) shift_low();
    }

  private:
    static constexpr std::uint32_t top = 1u << 24;

    void normalize() {
        while (m_range < top) {
            m_range <<= 8;
            shift_low();
        }
    }

    // Holds back a byte that a later carry could still change, with the 0xFF bytes behind it.
    void shift_low() {
        if (static_cast<std::uint32_t>(m_low) < 0xFF000000u || (m_low >> 32) != 0) {
            const auto carry = static_cast<std::uint8_t>(m_low >> 32);
            std::uint8_t held = m_cache;
            do {
                m_out.push_back(static_cast<std::uint8_t>(held + carry));
                held = 0xFF;
            } while (--m_cache_size != 0);
            m_cache = static_cast<std::uint8_t>(m_low >> 24);
        }
        ++m_cache_size;
        m_low = (m_low & 0x00FFFFFFu) << 8;
    }

    std::vector<std::uint8_t>& m_out;
    std::uint64_t m_low = 0;
    std::uint32_t m_range = 0xFFFFFFFFu;
    std::uint8_t m_cache = 0;
    std::uint64_t m_cache_size = 1;
};

/// Decodes what RangeEncoder wrote. Reading past the end yields zero bytes and marks the input
/// overrun (a truncated or hostile payload), which the caller turns into an error; it never
/// reads outside the span.
class RangeDecoder {
  public:
    explicit RangeDecoder(std::span<const std::uint8_t> in) : m_in(in) {
        m_first = next_byte();
        for (int i = 0; i < 4; ++i) m_code = m_code << 8 | next_byte();
    }

    int bit(BitModel& m) {
        const std::uint32_t bound = (m_range >> BitModel::bits) * m.p;
        int bit = 0;
        if (m_code < bound) {
            m_range = bound;
        } else {
            m_code -= bound;
            m_range -= bound;
            bit = 1;
        }
        m.update(bit);
        normalize();
        return bit;
    }

    std::uint32_t direct_bits(int count) {
        std::uint32_t value = 0;
        for (int i = 0; i < count; ++i) {
            m_range >>= 1;
            const std::uint32_t b = m_code >= m_range ? 1u : 0u;
            m_code -= m_range & (0u - b);
            value = value << 1 | b;
            normalize();
        }
        return value;
    }

    /// The encoder's first byte is always 0 and its code never reaches the range: a payload
    /// that breaks either is not range-coded data.
    bool well_formed() const { return m_first == 0 && m_code < m_range; }
    bool overrun() const { return m_overrun; }
    std::size_t consumed() const { return m_pos; }

  private:
    static constexpr std::uint32_t top = 1u << 24;

    void normalize() {
        while (m_range < top) {
            m_range <<= 8;
            m_code = m_code << 8 | next_byte();
        }
    }

    std::uint32_t next_byte() {
        if (m_pos < m_in.size()) return m_in[m_pos++];
        m_overrun = true;
        return 0;
    }

    std::span<const std::uint8_t> m_in;
    std::size_t m_pos = 0;
    std::uint32_t m_code = 0;
    std::uint32_t m_range = 0xFFFFFFFFu;
    std::uint32_t m_first = 0;
    bool m_overrun = false;
};

}  // namespace fovea::proto
