#include "proto/recording.hpp"

#include <algorithm>

#include "common/util/errors.hpp"
#include "proto/byte_io.hpp"

namespace fovea::proto {

namespace {

/// Bytes of a record before its frame: the arrival time.
constexpr std::size_t record_time_bytes = 8;
/// Bytes of a marker after its time: kind and length.
constexpr std::size_t marker_head_bytes = 4;
/// Bytes of a cut marker's body: the frame-record count.
constexpr std::size_t cut_body_bytes = 8;

}  // namespace

void append_recording_header(std::vector<std::uint8_t>& out, std::uint64_t start_unix_us) {
    ByteWriter w(out);
    w.bytes(recording_magic);
    w.u16(recording_version);
    w.u16(0);  // reserved
    w.u64(start_unix_us);
}

void append_recording_record(std::vector<std::uint8_t>& out, std::uint64_t arrival_us,
                             std::span<const std::uint8_t> frame) {
    // The frame's own length field is what a reader trusts; it must match what is written.
    FOVEA_CHECK(frame.size() >= frame_header_bytes);
    ByteReader header(frame.subspan(8, 4));
    std::uint32_t length = 0;
    header.u32(length);
    FOVEA_CHECK(frame.size() == frame_header_bytes + length);
    ByteWriter w(out);
    w.u64(arrival_us);
    w.bytes(frame);
}

void append_recording_cut(std::vector<std::uint8_t>& out, std::uint64_t cut_us,
                          std::uint64_t frame_records) {
    FOVEA_CHECK(frame_records >= 1);
    FOVEA_CHECK(cut_us < recording_marker_flag);
    ByteWriter w(out);
    w.u64(cut_us | recording_marker_flag);
    w.u16(recording_marker_cut);
    w.u16(static_cast<std::uint16_t>(cut_body_bytes));
    w.u64(frame_records);
}

RecordingReader::RecordingReader(std::span<const std::uint8_t> bytes, std::uint32_t max_payload)
    : m_bytes(bytes), m_max_payload(std::min(max_payload, max_payload_bytes)) {
    for (std::size_t i = 0; i < std::min<std::size_t>(bytes.size(), 4); ++i) {
        if (bytes[i] != recording_magic[i]) {
            m_status = DecodeStatus::bad_magic;
            return;
        }
    }
    if (bytes.size() < recording_header_bytes) {
        m_status = DecodeStatus::need_more;
        return;
    }
    ByteReader r(bytes.subspan(4));
    std::uint16_t version = 0, reserved = 0;
    r.u16(version);
    r.u16(reserved);
    r.u64(m_start_us);
    if (version != 1 && version != recording_version) {
        m_status = DecodeStatus::bad_version;
        return;
    }
    m_version = version;
    // Reserved for a later version's flags: a version-1 file has 0 there (as zstd's reserved
    // bits), so anything else is damage.
    if (reserved != 0) {
        m_status = DecodeStatus::malformed;
        return;
    }
    m_offset = recording_header_bytes;
}

bool RecordingReader::next(RecordedFrame& record) {
    while (m_status == DecodeStatus::ok && m_offset != m_bytes.size()) {
        const auto rest = m_bytes.subspan(m_offset);
        if (rest.size() < record_time_bytes) {
            m_status = DecodeStatus::need_more;
            return false;
        }
        ByteReader r(rest);
        std::uint64_t arrival = 0;
        r.u64(arrival);
        if (m_version >= 2 && (arrival & recording_marker_flag) != 0) {
            // m_offset stays at the start of a bad marker, as it does for a bad frame.
            std::uint16_t kind = 0, length = 0;
            if (!r.u16(kind) || !r.u16(length) || r.remaining() < length) {
                m_status = DecodeStatus::need_more;
                return false;
            }
            const std::size_t size = record_time_bytes + marker_head_bytes + length;
            if (kind != recording_marker_cut) {
                // A later writer's marker: this reader has no use for it.
                m_offset += size;
                ++m_records;
                continue;
            }
            std::uint64_t frames = 0;
            if (length != cut_body_bytes) {
                m_why = "a cut record has " + std::to_string(length) + " bytes, not " +
                        std::to_string(cut_body_bytes);
            } else {
                r.u64(frames);
                if (frames == 0) {
                    m_why = "a cut record names no frame record (0)";
                } else if (frames > m_frame_records) {
                    m_why = "a cut record names frame record " + std::to_string(frames) +
                            ", but only " + std::to_string(m_frame_records) + " come before it";
                } else if (frames <= m_last_cut) {
                    m_why = "a cut record names frame record " + std::to_string(frames) +
                            ", not after the previous cut's " + std::to_string(m_last_cut);
                }
            }
            if (!m_why.empty()) {
                m_status = DecodeStatus::malformed;
                return false;
            }
            record.kind = RecordKind::cut;
            record.arrival_us = arrival & (recording_marker_flag - 1);  // bits 0-61
            record.frame = {};
            record.cut_frame_records = frames;
            m_last_cut = frames;
            m_offset += size;
            ++m_records;
            return true;
        }
        std::size_t consumed = 0;
        const DecodeStatus status =
            decode_frame(rest.subspan(record_time_bytes), m_max_payload, record.frame, consumed);
        if (status != DecodeStatus::ok) {
            // m_offset stays at the start of the damaged record, which is where a repair
            // would cut.
            m_status = status;
            return false;
        }
        record.kind = RecordKind::frame;
        record.arrival_us = arrival;
        record.cut_frame_records = 0;
        m_offset += record_time_bytes + consumed;
        ++m_records;
        ++m_frame_records;
        return true;
    }
    return false;
}

std::string RecordingReader::stop_reason() const {
    const std::string at = " at byte " + std::to_string(m_offset);
    const std::string record = "record " + std::to_string(m_records + 1) + at;
    switch (m_status) {
        case DecodeStatus::ok:
            return "";
        case DecodeStatus::need_more:
            if (m_offset == 0) {
                return "recording is " + std::to_string(m_bytes.size()) +
                       " bytes, shorter than its " + std::to_string(recording_header_bytes) +
                       "-byte header (truncated)";
            }
            return "recording ends inside " + record + " (truncated)";
        case DecodeStatus::bad_magic:
            if (m_offset == 0) return "not a recording: the file does not start with \"FVSR\"";
            return record + ": the frame does not start with \"FVEA\" (bad_magic)";
        case DecodeStatus::bad_version:
            if (m_offset == 0) {
                const unsigned version = unsigned(m_bytes[4]) | unsigned(m_bytes[5]) << 8;
                return "recording version " + std::to_string(version) +
                       " is not supported (this reader knows 1 and " +
                       std::to_string(recording_version) + ")";
            }
            return record + ": the frame's version is not " + std::to_string(frame_version) +
                   " (bad_version)";
        case DecodeStatus::malformed:
            if (m_offset == 0) return "recording header: the reserved field is not 0 (malformed)";
            if (!m_why.empty()) return record + ": " + m_why + " (malformed)";
            break;
        default:
            break;
    }
    return record + ": " + to_string(m_status);
}

}  // namespace fovea::proto
