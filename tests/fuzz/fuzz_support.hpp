#pragma once
// Shared by the libFuzzer targets: a little-endian reader over the fuzz input, and a private
// temporary file for the readers that only take paths.

#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <span>
#include <string>

namespace fovea::fuzz {

/// Reads fixed-size little-endian fields off the front of the input; past the end, zeros.
class InputReader {
  public:
    InputReader(const std::uint8_t* data, std::size_t size) : m_data(data), m_size(size) {}
    template <class T>
    T take() {
        T v{};
        const std::size_t n = std::min(sizeof(T), m_size - m_at);
        std::memcpy(&v, m_data + m_at, n);
        m_at += n;
        return v;
    }
    /// Up to `n` bytes (fewer at the end).
    std::span<const std::uint8_t> bytes(std::size_t n) {
        n = std::min(n, m_size - m_at);
        const std::span<const std::uint8_t> s(m_data + m_at, n);
        m_at += n;
        return s;
    }
    std::span<const std::uint8_t> rest() { return bytes(m_size - m_at); }
    bool done() const { return m_at >= m_size; }

  private:
    const std::uint8_t* m_data;
    std::size_t m_size;
    std::size_t m_at = 0;
};

/// A file of this process's own under the temporary folder, rewritten per input.
inline std::filesystem::path write_temp(std::span<const std::uint8_t> bytes,
                                        const std::string& extension) {
    const auto path = std::filesystem::temp_directory_path() /
                      ("fovea-fuzz-" + std::to_string(::getpid()) + extension);
    std::ofstream(path, std::ios::binary | std::ios::trunc)
        .write(reinterpret_cast<const char*>(bytes.data()), std::streamsize(bytes.size()));
    return path;
}

}  // namespace fovea::fuzz
