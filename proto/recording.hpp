#pragma once
// The stream recording format `.fvs` (PROTOCOL.md §6): the frames one client received, each
// with its arrival time, so a replay renders the same images with no server. Bytes only; the
// client does the file I/O.
//
//   header (16 bytes): magic "FVSR", u16 version (2; 1 is read too), u16 reserved (0),
//                      u64 wall-clock start, microseconds since the Unix epoch
//   records:           u64 arrival time, microseconds since the start (bit 63 set: a frame
//                      the client sent, such as SetFovea), then one complete frame exactly as
//                      received or sent (its header gives its length)
//   markers (v2):      u64 time with bit 62 set, u16 kind, u16 length, `length` bytes; kind 1,
//                      a frame cut: u64 K, the client drew a frame holding the first K frame
//                      records. Unknown kinds are skipped.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "proto/wire.hpp"

namespace fovea::proto {

/// The first four bytes of a recording, "FVSR".
constexpr std::array<std::uint8_t, 4> recording_magic{'F', 'V', 'S', 'R'};
/// The recording version this build writes; it reads this one and version 1 (no markers).
constexpr std::uint16_t recording_version = 2;
/// Bit 62 of a version-2 record's time field: a marker record, not a frame.
constexpr std::uint64_t recording_marker_flag = std::uint64_t{1} << 62;
/// The marker kind of a frame cut.
constexpr std::uint16_t recording_marker_cut = 1;
/// Bytes of the recording header.
constexpr std::size_t recording_header_bytes = 16;

/// Appends the 16-byte header; `start_unix_us` is the wall-clock start, µs since the epoch.
void append_recording_header(std::vector<std::uint8_t>& out, std::uint64_t start_unix_us);
/// Appends one record; `frame` is a complete frame (header + payload; its length is checked).
void append_recording_record(std::vector<std::uint8_t>& out, std::uint64_t arrival_us,
                             std::span<const std::uint8_t> frame);

/// Appends a frame-cut marker: at `cut_us` (µs after the start) the client drew a frame
/// holding the first `frame_records` frame records (>= 1). Written after those records.
void append_recording_cut(std::vector<std::uint8_t>& out, std::uint64_t cut_us,
                          std::uint64_t frame_records);

/// What a record is: a frame, or a marker saying where the client cut a frame.
enum class RecordKind : std::uint8_t { frame, cut };

/// One record: a frame and when it arrived, µs after the recording's start; or a cut.
struct RecordedFrame {
    RecordKind kind = RecordKind::frame;
    /// A frame's time field as written (bit 63: sent); a cut's time, µs after the start.
    std::uint64_t arrival_us = 0;
    Frame frame;  ///< empty for a cut
    /// A cut: the frame it drew holds the first `cut_frame_records` frame records.
    std::uint64_t cut_frame_records = 0;
};

/// Reads a recording from its bytes, record by record.
class RecordingReader {
  public:
    /// Checks the header; on failure status() says why and next() returns false.
    explicit RecordingReader(std::span<const std::uint8_t> bytes,
                             std::uint32_t max_payload = max_payload_bytes);
    /// ok after a good header; bad_magic / bad_version / need_more (shorter than a header).
    DecodeStatus status() const { return m_status; }
    /// The header's version, 1 or 2.
    std::uint16_t version() const { return m_version; }
    /// The header's wall-clock start, µs since the Unix epoch.
    std::uint64_t start_unix_us() const { return m_start_us; }
    /// The next record, or false at the end or on damage: then status() is ok at a clean end,
    /// need_more for a truncated last record, the frame's failure, or malformed for a cut
    /// that is not 8 bytes, names no frame record, one not yet read, or one not after the
    /// previous cut's; offset() tells where.
    bool next(RecordedFrame& record);
    /// Byte offset of the first byte not yet consumed.
    std::size_t offset() const { return m_offset; }
    /// One-line description of where and why reading stopped ("" at a clean end).
    std::string stop_reason() const;

  private:
    std::span<const std::uint8_t> m_bytes;
    std::uint32_t m_max_payload;
    DecodeStatus m_status = DecodeStatus::ok;
    std::uint64_t m_start_us = 0;
    std::size_t m_offset = 0;
    std::size_t m_records = 0;
    std::uint16_t m_version = 0;
    std::uint64_t m_frame_records = 0;
    std::uint64_t m_last_cut = 0;
    std::string m_why;  ///< what is wrong with a malformed marker
};

}  // namespace fovea::proto
