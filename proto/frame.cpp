#include <zlib.h>

#include <algorithm>

#include "common/util/errors.hpp"
#include "proto/byte_io.hpp"
#include "proto/wire.hpp"

// Frames (PROTOCOL.md §2): the 16-byte header, its checks in the order a stream reveals them,
// and the incremental decoder a socket feeds.

namespace fovea::proto {

namespace {

std::uint32_t crc32_of(std::span<const std::uint8_t> bytes) {
    // zlib takes uInt lengths; payloads are <= 16 MiB, so one call always suffices.
    return static_cast<std::uint32_t>(
        ::crc32(::crc32(0L, Z_NULL, 0), bytes.data(), static_cast<uInt>(bytes.size())));
}

std::uint32_t load_u32(const std::uint8_t* p) {
    return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
           std::uint32_t(p[3]) << 24;
}
std::uint16_t load_u16(const std::uint8_t* p) {
    return static_cast<std::uint16_t>(p[0] | p[1] << 8);
}
void store_u32(std::uint8_t* p, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace

const char* to_string(DecodeStatus status) {
    switch (status) {
        case DecodeStatus::ok:
            return "ok";
        case DecodeStatus::need_more:
            return "need_more";
        case DecodeStatus::bad_magic:
            return "bad_magic";
        case DecodeStatus::bad_version:
            return "bad_version";
        case DecodeStatus::too_large:
            return "too_large";
        case DecodeStatus::bad_checksum:
            return "bad_checksum";
        case DecodeStatus::unknown_type:
            return "unknown_type";
        case DecodeStatus::malformed:
            return "malformed";
    }
    return "unknown";
}

ErrorCode error_code_for(DecodeStatus status) {
    switch (status) {
        case DecodeStatus::bad_version:
            return ErrorCode::unsupported_version;
        case DecodeStatus::too_large:
            return ErrorCode::frame_too_large;
        case DecodeStatus::bad_checksum:
            return ErrorCode::bad_checksum;
        case DecodeStatus::unknown_type:
            return ErrorCode::unknown_message;
        case DecodeStatus::need_more:  // a peer that stops mid-frame sent a broken frame
        case DecodeStatus::bad_magic:
        case DecodeStatus::malformed:
            return ErrorCode::malformed_frame;
        case DecodeStatus::ok:
            break;
    }
    return ErrorCode::internal;
}

void append_frame(std::vector<std::uint8_t>& out, MessageType type,
                  std::span<const std::uint8_t> payload) {
    FOVEA_CHECK(payload.size() <= max_payload_bytes);
    const std::size_t header_at = out.size();
    out.resize(header_at + frame_header_bytes);
    out.insert(out.end(), payload.begin(), payload.end());
    seal_frame(out, header_at, type);
}

DecodeStatus decode_frame(std::span<const std::uint8_t> bytes, std::uint32_t max_payload,
                          Frame& frame, std::size_t& consumed) {
    const std::size_t have = bytes.size();
    // Judge each header field as soon as its bytes are in: garbage is refused at its first
    // byte and an oversized length before any payload is buffered.
    for (std::size_t i = 0; i < std::min<std::size_t>(have, 4); ++i) {
        if (bytes[i] != frame_magic[i]) return DecodeStatus::bad_magic;
    }
    if (have < 6) return DecodeStatus::need_more;
    if (load_u16(&bytes[4]) != frame_version) return DecodeStatus::bad_version;
    if (have < 8) return DecodeStatus::need_more;
    const std::uint16_t type = load_u16(&bytes[6]);
    if (have < 12) return DecodeStatus::need_more;
    const std::uint32_t length = load_u32(&bytes[8]);
    if (length > max_payload) return DecodeStatus::too_large;
    if (!is_known_message_type(type)) return DecodeStatus::unknown_type;
    if (have < frame_header_bytes + length) return DecodeStatus::need_more;
    const auto payload = bytes.subspan(frame_header_bytes, length);
    if (crc32_of(payload) != load_u32(&bytes[12])) return DecodeStatus::bad_checksum;
    frame.type = static_cast<MessageType>(type);
    frame.payload.assign(payload.begin(), payload.end());
    consumed = frame_header_bytes + length;
    return DecodeStatus::ok;
}

FrameDecoder::FrameDecoder(std::uint32_t max_payload)
    : m_max_payload(std::min(max_payload, max_payload_bytes)) {}

void FrameDecoder::feed(std::span<const std::uint8_t> bytes) {
    // A failed decoder keeps nothing more: the session is ending.
    if (m_failure) return;
    // Drop what next() has consumed. The unread tail is at most a part of one frame, and each
    // byte is moved at most once, so compaction costs O(bytes fed).
    if (m_start > 0) {
        m_buffer.erase(m_buffer.begin(), m_buffer.begin() + static_cast<std::ptrdiff_t>(m_start));
        m_start = 0;
    }
    m_buffer.insert(m_buffer.end(), bytes.begin(), bytes.end());
}

DecodeStatus FrameDecoder::next(Frame& frame) {
    if (m_failure) return *m_failure;
    std::size_t consumed = 0;
    const auto unread = std::span<const std::uint8_t>(m_buffer).subspan(m_start);
    const DecodeStatus status = decode_frame(unread, m_max_payload, frame, consumed);
    if (status == DecodeStatus::ok) {
        m_start += consumed;
        if (m_start == m_buffer.size()) {
            m_buffer.clear();
            m_start = 0;
        }
    } else if (status != DecodeStatus::need_more) {
        m_failure = status;
    }
    return status;
}

void seal_frame(std::vector<std::uint8_t>& out, std::size_t header_at, MessageType type) {
    FOVEA_CHECK(out.size() >= header_at + frame_header_bytes);
    const std::size_t length = out.size() - header_at - frame_header_bytes;
    FOVEA_CHECK(length <= max_payload_bytes);
    std::uint8_t* h = out.data() + header_at;
    std::copy(frame_magic.begin(), frame_magic.end(), h);
    h[4] = static_cast<std::uint8_t>(frame_version);
    h[5] = static_cast<std::uint8_t>(frame_version >> 8);
    const auto t = static_cast<std::uint16_t>(type);
    h[6] = static_cast<std::uint8_t>(t);
    h[7] = static_cast<std::uint8_t>(t >> 8);
    store_u32(h + 8, static_cast<std::uint32_t>(length));
    store_u32(h + 12, crc32_of(std::span<const std::uint8_t>(h + frame_header_bytes, length)));
}

}  // namespace fovea::proto
