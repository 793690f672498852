#pragma once
// `.fvs` recordings on disk (the format is proto/recording.hpp, PROTOCOL.md §6). The client
// records every frame it receives and every frame it sends that a replay needs (Open,
// SetFovea), the latter marked with bit 63 of the time field.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <span>
#include <vector>

namespace fovea::client {

/// Bit 63 of a record's time: the client sent this frame (the rest is the time in µs).
constexpr std::uint64_t recording_sent_flag = std::uint64_t{1} << 63;

/// Appends records to a new recording file. Thread safety: one writer at a time (the
/// headless client's threads take turns under their channel's lock).
class RecordingFile {
  public:
    /// Creates (truncates) the file and writes the header; throws common::FormatError naming it.
    RecordingFile(const std::filesystem::path& path, std::uint64_t start_unix_us);
    /// Appends one record and flushes, so a crash loses at most the record being written.
    void append(std::uint64_t time_us, bool sent, std::span<const std::uint8_t> frame);
    /// Appends a frame-cut marker: at `time_us` a frame was drawn holding the first
    /// `frame_records` frame records (all already appended). Flushes like append.
    void append_cut(std::uint64_t time_us, std::uint64_t frame_records);
    const std::filesystem::path& path() const { return m_path; }

  private:
    std::filesystem::path m_path;
    std::ofstream m_out;
    std::vector<std::uint8_t> m_buffer;
};

/// The whole file's bytes (at most 4 GiB); throws common::FormatError naming the file.
std::vector<std::uint8_t> read_recording_file(const std::filesystem::path& path);

}  // namespace fovea::client
