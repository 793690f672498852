#include "proto/payload_reader.hpp"

#include <algorithm>
#include <charconv>

namespace fovea::proto {

std::string number_text(double v) {
    char buf[64];
    const auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v);
    return ec == std::errc() ? std::string(buf, end) : std::string("?");
}

std::string bytes_text(std::size_t n) { return std::to_string(n) + (n == 1 ? " byte" : " bytes"); }

std::size_t valid_utf8_prefix(std::string_view s) {
    const auto* p = reinterpret_cast<const unsigned char*>(s.data());
    const std::size_t n = s.size();
    std::size_t i = 0;
    while (i < n) {
        const unsigned char c = p[i];
        if (c < 0x80) {
            ++i;
            continue;
        }
        std::size_t len = 0;
        unsigned lo = 0x80, hi = 0xbf;  // allowed range of the second byte
        if (c >= 0xc2 && c <= 0xdf) {
            len = 2;
        } else if (c >= 0xe0 && c <= 0xef) {
            len = 3;
            if (c == 0xe0) lo = 0xa0;
            if (c == 0xed) hi = 0x9f;
        } else if (c >= 0xf0 && c <= 0xf4) {
            len = 4;
            if (c == 0xf0) lo = 0x90;
            if (c == 0xf4) hi = 0x8f;
        } else {
            return i;
        }
        if (n - i < len) return i;
        if (p[i + 1] < lo || p[i + 1] > hi) return i;
        for (std::size_t k = 2; k < len; ++k) {
            if ((p[i + k] & 0xc0) != 0x80) return i;
        }
        i += len;
    }
    return n;
}

bool FieldReader::fail(std::string_view field, const std::string& reason) {
    if (m_failed) return false;
    m_failed = true;
    if (!m_why) return false;
    std::string& why = *m_why;
    why = m_context;
    if (m_naming == Naming::member_path) {
        if (!field.empty()) {
            why += '.';
            why += m_prefix;
            why += field;
        }
        why += ": ";
        why += reason;
    } else {
        why += ": ";
        if (!field.empty()) {
            why += m_prefix;
            why += field;
            why += ": ";
        }
        why += reason;
        why += " (at byte " + std::to_string(m_in.offset()) + ")";
    }
    return false;
}

bool FieldReader::count(std::string_view field, std::uint64_t& n, std::uint64_t min_bytes,
                        std::uint64_t limit) {
    if (!varint(field, n)) return false;
    if (n > limit) {
        return fail(field,
                    std::to_string(n) + " is over the limit of " + std::to_string(limit));
    }
    if (n > m_in.remaining() / std::max<std::uint64_t>(1, min_bytes)) {
        return fail(field, std::to_string(n) + " is more than the rest holds");
    }
    return true;
}

bool FieldReader::take(std::string_view field, std::size_t n, std::span<const std::uint8_t>& out) {
    if (m_failed) return false;
    if (!m_in.bytes(n, out)) return short_of(field, n);
    return true;
}

bool FieldReader::finish() {
    if (m_failed) return false;
    if (m_in.remaining() != 0) return fail("", bytes_text(m_in.remaining()) + " left after the last field");
    return true;
}

bool FieldReader::short_of(std::string_view field, std::size_t need) {
    return fail(field, "payload ends early: " + bytes_text(need) + " needed at byte " +
                           std::to_string(m_in.offset()) + ", " +
                           std::to_string(m_in.remaining()) + " left");
}

}  // namespace fovea::proto
