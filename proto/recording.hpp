#pragma once
// The stream recording format `.fvs` (PROTOCOL.md §6): the frames one client received, each
// with its arrival time, so a replay renders the same images with no server. Bytes only; the
// client does the file I/O.
//
//   header (16 bytes): magic "FVSR", u16 version (1), u16 reserved (0),
//                      u64 wall-clock start, microseconds since the Unix epoch
//   records:           u64 arrival time, microseconds since the start (bit 63 set: a frame
//                      the client sent, such as SetFovea), then one complete frame exactly as
//                      received or sent (its header gives its length)

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "proto/wire.hpp"

namespace fovea::proto {

/// The first four bytes of a recording, "FVSR".
constexpr std::array<std::uint8_t, 4> recording_magic{'F', 'V', 'S', 'R'};
/// The recording version this build writes and reads.
constexpr std::uint16_t recording_version = 1;
/// Bytes of the recording header.
constexpr std::size_t recording_header_bytes = 16;

/// Appends the 16-byte header; `start_unix_us` is the wall-clock start, µs since the epoch.
void append_recording_header(std::vector<std::uint8_t>& out, std::uint64_t start_unix_us);
/// Appends one record; `frame` is a complete frame (header + payload; its length is checked).
void append_recording_record(std::vector<std::uint8_t>& out, std::uint64_t arrival_us,
                             std::span<const std::uint8_t> frame);

/// One record: a frame and when it arrived, µs after the recording's start.
struct RecordedFrame {
    std::uint64_t arrival_us = 0;
    Frame frame;
};

/// Reads a recording from its bytes, record by record.
class RecordingReader {
  public:
    /// Checks the header; on failure status() says why and next() returns false.
    explicit RecordingReader(std::span<const std::uint8_t> bytes,
                             std::uint32_t max_payload = max_payload_bytes);
    /// ok after a good header; bad_magic / bad_version / need_more (shorter than a header).
    DecodeStatus status() const { return m_status; }
    /// The header's wall-clock start, µs since the Unix epoch.
    std::uint64_t start_unix_us() const { return m_start_us; }
    /// The next record, or false at the end or on damage: then status() is ok at a clean end,
    /// need_more for a truncated last record, or the frame's failure; offset() tells where.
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
};

}  // namespace fovea::proto
