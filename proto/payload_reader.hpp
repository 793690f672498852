#pragma once
// The one checked reader every decoder of a payload builds on: the messages (wire.cpp) and the
// map blocks (map_codec.cpp). It reads fields in order over a ByteReader, keeps the first
// failure as the sentence the peer's log or the user sees, and fails every later read too, so
// a decoder can chain reads and test once. Counts are judged against the bytes left before
// anything is sized by them.
//
// A failure names what went wrong in one of two ways, because the payloads differ:
//   member path     a message's fields are members:   "Open.fovea.kind: 7 is not a known fovea kind"
//   part and byte   a compressed block's parts repeat, so the byte it stopped at tells which:
//                   "TileBatch.payload: run vertices: 0 is over the limit of 5 (at byte 17)"

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <string_view>
#include <type_traits>

#include "proto/byte_io.hpp"

namespace fovea::proto {

/// A number as a short text for a refusal: "-1", "0.5", "nan", "inf". The shortest form that
/// reads back exactly, so a refusal never shows 360.0000004 as "360".
std::string number_text(double v);

/// "1 byte", "5 bytes".
std::string bytes_text(std::size_t n);

/// Length of the valid UTF-8 prefix of `s` (RFC 3629: no overlongs, no surrogates, <= U+10FFFF).
std::size_t valid_utf8_prefix(std::string_view s);

class FieldReader {
  public:
    enum class Naming { member_path, part_and_byte };

    /// `context` is the message ("Open") or the block ("MapOpened.topology") being read;
    /// `why` (may be null) receives the first failure.
    FieldReader(std::span<const std::uint8_t> bytes, std::string context, std::string* why,
                Naming naming)
        : m_in(bytes), m_context(std::move(context)), m_why(why), m_naming(naming) {}

    /// Prefix put before field names, e.g. "datasets[3]." inside a list.
    void set_prefix(std::string prefix) { m_prefix = std::move(prefix); }

    /// Records the first failure: `field` (may be empty) and why it is refused. Returns false.
    bool fail(std::string_view field, const std::string& reason);
    bool failed() const { return m_failed; }

    /// A little-endian u8, u16, u32, u64 or f64.
    template <class T>
    bool read(std::string_view field, T& v) {
        if (m_failed) return false;
        bool got = false;
        if constexpr (std::is_same_v<T, std::uint8_t>) {
            got = m_in.u8(v);
        } else if constexpr (std::is_same_v<T, std::uint16_t>) {
            got = m_in.u16(v);
        } else if constexpr (std::is_same_v<T, std::uint32_t>) {
            got = m_in.u32(v);
        } else if constexpr (std::is_same_v<T, std::uint64_t>) {
            got = m_in.u64(v);
        } else {
            static_assert(std::is_same_v<T, double>);
            got = m_in.f64(v);
        }
        if (!got) return short_of(field, sizeof(T));
        return true;
    }

    /// An unsigned LEB128 varint (at most 10 bytes, fitting 64 bits). Inline: a tile block
    /// reads three a vertex.
    bool varint(std::string_view field, std::uint64_t& v) {
        if (m_failed) return false;
        if (!m_in.varint(v)) return fail(field, "truncated varint");
        return true;
    }

    /// A varint count of items each taking at least `min_bytes`, at most `limit` of them: a
    /// count the rest of the payload cannot hold is refused before it sizes anything.
    bool count(std::string_view field, std::uint64_t& n, std::uint64_t min_bytes = 1,
               std::uint64_t limit = std::numeric_limits<std::uint64_t>::max());

    /// The next `n` bytes, as a view into the payload.
    bool take(std::string_view field, std::size_t n, std::span<const std::uint8_t>& out);

    /// Succeeds when every byte was consumed and no read failed.
    bool finish();

    std::size_t remaining() const { return m_in.remaining(); }
    std::size_t offset() const { return m_in.offset(); }

  private:
    bool short_of(std::string_view field, std::size_t need);

    ByteReader m_in;
    std::string m_context;
    std::string* m_why;
    Naming m_naming;
    std::string m_prefix;
    bool m_failed = false;
};

}  // namespace fovea::proto
