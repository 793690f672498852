#include "client/io/recording_file.hpp"

#include "common/util/errors.hpp"
#include "proto/recording.hpp"

namespace fovea::client {

RecordingFile::RecordingFile(const std::filesystem::path& path, std::uint64_t start_unix_us)
    : m_path(path), m_out(path, std::ios::binary | std::ios::trunc) {
    if (!m_out) throw common::FormatError(path.string() + ": cannot create the recording");
    proto::append_recording_header(m_buffer, start_unix_us);
    m_out.write(reinterpret_cast<const char*>(m_buffer.data()),
                static_cast<std::streamsize>(m_buffer.size()));
    m_out.flush();
    if (!m_out) throw common::FormatError(path.string() + ": cannot write the recording");
}

void RecordingFile::append(std::uint64_t time_us, bool sent, std::span<const std::uint8_t> frame) {
    m_buffer.clear();
    proto::append_recording_record(m_buffer, time_us | (sent ? recording_sent_flag : 0), frame);
    m_out.write(reinterpret_cast<const char*>(m_buffer.data()),
                static_cast<std::streamsize>(m_buffer.size()));
    m_out.flush();
    if (!m_out) throw common::FormatError(m_path.string() + ": cannot write the recording");
}

void RecordingFile::append_cut(std::uint64_t time_us, std::uint64_t frame_records) {
    m_buffer.clear();
    proto::append_recording_cut(m_buffer, time_us, frame_records);
    m_out.write(reinterpret_cast<const char*>(m_buffer.data()),
                static_cast<std::streamsize>(m_buffer.size()));
    m_out.flush();
    if (!m_out) throw common::FormatError(m_path.string() + ": cannot write the recording");
}

std::vector<std::uint8_t> read_recording_file(const std::filesystem::path& path) {
    std::error_code ec;
    const auto size = std::filesystem::file_size(path, ec);
    if (ec)
        throw common::FormatError(path.string() + ": cannot read the recording: " + ec.message());
    if (size > (std::uint64_t{4} << 30)) {
        throw common::FormatError(path.string() + ": larger than 4 GiB, not a recording to replay");
    }
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(size));
    std::ifstream in(path, std::ios::binary);
    in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(size));
    if (!in) throw common::FormatError(path.string() + ": cannot read the recording");
    return bytes;
}

}  // namespace fovea::client
