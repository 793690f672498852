// VolPack's .den density file (../shared/DATA.md; VolPack's examples/denfile.c), all int16
// fields in the writer's byte order:
//
//     offset  size    field
//     0       2       map_version: 1 (read as 0x0100, the file has the other byte order)
//     2       9 x 2   orig_min[3], orig_max[3], orig_len[3]
//     20      9 x 2   extr_min[3], extr_max[3], extr_len[3]
//     38      6 x 2   map_min[3], map_max[3]
//     50      3 x 2   map_len[3]: the grid size, x y z
//     56      2       map_warps
//     58      4       map_length: int32, must equal the product of map_len
//     62      ...     map_length u8 densities, x fastest
#include <array>
#include <cstdint>
#include <fstream>

#include "common/util/errors.hpp"
#include "common/volume/volume_io.hpp"

namespace fovea::common {
namespace {

constexpr std::size_t den_header_fields = 29;
constexpr std::size_t den_header_bytes = den_header_fields * 2 + 4;
constexpr std::size_t den_map_len_field = 25;

std::uint16_t load_u16(const unsigned char* p, bool swapped) {
    // Fields are decoded little-endian; `swapped` (the file is big-endian) comes from the value
    // of map_version, never from the host's byte order.
    const auto le = static_cast<std::uint16_t>(p[0] | (p[1] << 8));
    return swapped ? static_cast<std::uint16_t>((le >> 8) | (le << 8)) : le;
}

std::uint32_t load_u32(const unsigned char* p, bool swapped) {
    const std::uint32_t le = std::uint32_t{p[0]} | (std::uint32_t{p[1]} << 8) |
                             (std::uint32_t{p[2]} << 16) | (std::uint32_t{p[3]} << 24);
    if (!swapped) return le;
    return (le >> 24) | ((le >> 8) & 0xff00u) | ((le << 8) & 0xff0000u) | (le << 24);
}

}  // namespace

Volume read_den(const std::filesystem::path& path) {
    const std::string name = path.string();
    std::error_code ec;
    const auto file_size = std::filesystem::file_size(path, ec);
    if (ec) throw FormatError(name + ": cannot read the file (" + ec.message() + ")");
    if (file_size < den_header_bytes) {
        throw FormatError(name + ": truncated: " + std::to_string(file_size) +
                          " bytes is shorter than the 62-byte .den header (header)");
    }
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FormatError(name + ": cannot open the file");
    std::array<unsigned char, den_header_bytes> header{};
    if (!in.read(reinterpret_cast<char*>(header.data()), header.size())) {
        throw FormatError(name + ": cannot read the 62-byte header (header)");
    }

    // map_version is 1 in the writer's byte order; reading it little-endian gives 1 for a
    // little-endian file and 0x0100 for a big-endian one.
    const std::uint16_t version = load_u16(header.data(), false);
    bool swapped = false;
    if (version == 0x0100) {
        swapped = true;
    } else if (version != 1) {
        throw FormatError(name + ": not a VolPack .den file: map_version is " +
                          std::to_string(version) + ", expected 1 (map_version)");
    }

    Dims3 dims{};
    for (int i = 0; i < 3; ++i) {
        const auto raw = load_u16(header.data() + 2 * (den_map_len_field + i), swapped);
        dims[i] = static_cast<std::int16_t>(raw);
    }
    check_dims(dims, name + " (map_len)");
    const auto map_length = static_cast<std::int32_t>(load_u32(header.data() + 58, swapped));
    if (map_length != voxel_count(dims)) {
        throw FormatError(name + ": map_length " + std::to_string(map_length) +
                          " is not the product of map_len " + std::to_string(dims[0]) + "x" +
                          std::to_string(dims[1]) + "x" + std::to_string(dims[2]) +
                          " (map_length)");
    }
    const auto needed = static_cast<std::uintmax_t>(map_length);
    if (file_size - den_header_bytes < needed) {
        throw FormatError(name + ": truncated: " + std::to_string(file_size - den_header_bytes) +
                          " bytes of densities, the header claims " + std::to_string(needed) +
                          " (map_length)");
    }

    Volume volume(dims, ScalarType::u8);
    auto bytes = volume.bytes();
    if (!in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(needed))) {
        throw FormatError(name + ": truncated while reading the densities (map_length)");
    }
    volume.set_source(name);
    return volume;
}

}  // namespace fovea::common
