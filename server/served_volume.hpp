#pragma once
// ServedVolume: one data set's complete transform as the server streams it, read-only, and
// the preprocessing cache that makes it (issue 3).
//
// Cache file `<name>.<key>.fvc`, machine-native little-endian, every array 64-byte aligned:
//
//   offset  size   field
//   0       8      magic "FVCACHE\0"
//   8       4      format version (cache_format_version)
//   12      4      header bytes (512)
//   16      16     key: XXH3-128 of the source's bytes and the parameters
//   32      12     dims (3 × u32)
//   44      1      levels L
//   45      1      source scalar type (common::ScalarType)
//   46      1      coefficient type (proto::CoefficientType)
//   47      1      reserved (0)
//   48      24     spacing (3 × f64, mm)
//   72      96     affine (12 × f64)
//   168     16     value range (2 × f64)
//   184     16     display range (2 × f64): the samples' 1st and 99th percentiles
//                  (common/volume/percentiles.hpp), finite, inside the value range (version 2)
//   512     …      approximation (padded / 2^L cells, 4 bytes each), then details of levels
//                  0 … L−1 (nodes(ℓ) × 7 × 4 bytes), each starting on a 64-byte boundary
//
// The key names the file, so a changed source simply misses; files are written under a
// temporary name and renamed, so a reader never sees half a file; a version or size that does
// not match is rebuilt. Several servers may share one read-only cache folder.

#include <array>
#include <filesystem>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>

#include "common/util/errors.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "proto/wire.hpp"
#include "server/catalog.hpp"

namespace fovea::server {

/// 2 adds the display range. The version is part of every key, so a version-1 file is never
/// looked up again (and is removed as stale when its data set's new file is written).
constexpr std::uint32_t cache_format_version = 2;
/// The percentiles a served volume's display range spans (the MR viewers' default).
constexpr double display_lo_percent = 1;
constexpr double display_hi_percent = 99;
constexpr std::size_t cache_header_bytes = 512;

/// A 128-bit content key, printed as 32 hex digits.
struct CacheKey {
    std::array<std::uint64_t, 2> words{0, 0};
    std::string hex() const;
    bool operator==(const CacheKey&) const = default;
};

/// Read-only transform of one data set. Thread safety: immutable after construction; share it
/// across sessions through shared_ptr<const ServedVolume>.
class ServedVolume {
  public:
    /// Serialises a transform into the cache layout, in memory. `display`: the display range
    /// (inside `range`); nullopt takes `range` itself.
    static std::shared_ptr<const ServedVolume> from_transform(
        const common::AnyWaveletVolume& wv, std::pair<double, double> range, const CacheKey& key,
        std::optional<std::pair<double, double>> display = std::nullopt);
    /// Maps a cache file; nullopt-like nullptr with `why` when it is not a valid cache file of
    /// `expected_key`.
    static std::shared_ptr<const ServedVolume> map_file(const std::filesystem::path& path,
                                                        const CacheKey& expected_key,
                                                        std::string* why);
    ~ServedVolume();
    ServedVolume(const ServedVolume&) = delete;
    ServedVolume& operator=(const ServedVolume&) = delete;

    const common::WaveletHeader& header() const { return m_header; }
    proto::CoefficientType coefficient_type() const { return m_coefficients; }
    double value_min() const { return m_range.first; }
    double value_max() const { return m_range.second; }
    /// The display range: the samples' display_lo_percent and display_hi_percent percentiles.
    double display_lo() const { return m_display.first; }
    double display_hi() const { return m_display.second; }
    const CacheKey& key() const { return m_key; }
    /// Nodes a full stream holds (the visible nodes of every level).
    std::uint64_t total_nodes() const { return m_total_nodes; }
    /// The whole serialised image (header + arrays), for writing a cache file.
    std::span<const std::byte> bytes() const { return {m_data, m_size}; }

    template <common::Coefficient C>
    std::span<const C> approximation() const {
        return typed<C>(m_approximation_offset,
                        common::voxel_count(m_header.layout.approximation_dims()));
    }
    /// Level ℓ's details: 7 per node of the padded node grid, x fastest.
    template <common::Coefficient C>
    std::span<const C> details(int level) const {
        return typed<C>(m_level_offsets.at(level),
                        common::voxel_count(m_header.layout.nodes(level)) * 7);
    }

  private:
    ServedVolume() = default;
    template <common::Coefficient C>
    std::span<const C> typed(std::size_t offset, std::int64_t count) const {
        FOVEA_CHECK(((m_coefficients == proto::CoefficientType::f32) == std::is_same_v<C, float>));
        return {reinterpret_cast<const C*>(m_data + offset), static_cast<std::size_t>(count)};
    }
    bool parse(std::string* why);

    common::WaveletHeader m_header;
    proto::CoefficientType m_coefficients = proto::CoefficientType::i32;
    std::pair<double, double> m_range{0, 0};
    std::pair<double, double> m_display{0, 0};
    CacheKey m_key;
    std::uint64_t m_total_nodes = 0;
    std::size_t m_approximation_offset = 0;
    std::vector<std::size_t> m_level_offsets;
    // Either a memory mapping (m_mapped) or an owned buffer.
    const std::byte* m_data = nullptr;
    std::size_t m_size = 0;
    bool m_mapped = false;
    common::LargeVector<std::byte> m_owned;
};

/// Finds or builds the transforms of catalog entries.
class TransformCache {
  public:
    using Log = std::function<void(const std::string&)>;
    /// `folder` empty: no cache, every start transforms anew in memory.
    TransformCache(std::filesystem::path folder, Log log);

    /// The transform of `entry` with `levels` levels (−1: the default L). Reads the source to
    /// compute its key, maps a matching cache file or builds (and, when the folder is writable,
    /// writes) one. Throws common::FormatError for an unreadable source.
    std::shared_ptr<const ServedVolume> load(const CatalogEntry& entry, int levels);

    /// The content key of a source (file bytes, slice folder, or phantom spec) and parameters.
    static CacheKey key_for(const std::string& source, int levels);
    /// The same with any parameter text (maps use their pyramid options).
    static CacheKey key_for(const std::string& source, const std::string& parameters);

  private:
    std::filesystem::path m_folder;
    Log m_log;
};

}  // namespace fovea::server
