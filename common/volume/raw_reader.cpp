// Raw samples described by a JSON sidecar (the keys are listed in volume_io.hpp).
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <nlohmann/json.hpp>

#include "common/util/errors.hpp"
#include "common/volume/volume_io.hpp"

namespace fovea::common {
namespace {

using nlohmann::json;

/// NAME.raw.json, else NAME.json, beside NAME.raw.
std::filesystem::path find_sidecar(const std::filesystem::path& raw) {
    std::filesystem::path first = raw;
    first += ".json";
    if (std::filesystem::is_regular_file(first)) return first;
    std::filesystem::path second = raw;
    second.replace_extension(".json");
    if (std::filesystem::is_regular_file(second)) return second;
    throw FormatError(raw.string() + ": no JSON sidecar (looked for " + first.string() + " and " +
                      second.string() + ")");
}

[[noreturn]] void bad_key(const std::string& sidecar, const char* key, const std::string& what) {
    throw FormatError(sidecar + ": " + what + " (" + key + ")");
}

/// A JSON integer that fits int64 (unsigned values above it are refused).
std::int64_t as_int(const json& v, const std::string& sidecar, const char* key) {
    if (v.is_number_unsigned()) {
        const auto u = v.get<std::uint64_t>();
        if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
            bad_key(sidecar, key, "value is too large");
        return static_cast<std::int64_t>(u);
    }
    if (v.is_number_integer()) return v.get<std::int64_t>();
    bad_key(sidecar, key, "expected an integer, got " + v.dump());
}

Vec3 read_vec3(const json& v, const std::string& sidecar, const char* key) {
    if (!v.is_array() || v.size() != 3 ||
        !std::all_of(v.begin(), v.end(), [](const json& e) { return e.is_number(); })) {
        bad_key(sidecar, key, "expected an array of 3 numbers, got " + v.dump());
    }
    return {v[0].get<double>(), v[1].get<double>(), v[2].get<double>()};
}

}  // namespace

Volume read_raw(const std::filesystem::path& path) {
    const std::string name = path.string();
    std::error_code ec;
    const auto file_size = std::filesystem::file_size(path, ec);
    if (ec) throw FormatError(name + ": cannot read the file (" + ec.message() + ")");

    // Step 1: the sidecar, every key checked before anything is allocated.
    const auto sidecar_path = find_sidecar(path);
    const std::string sidecar = sidecar_path.string();
    json meta;
    {
        std::ifstream in(sidecar_path);
        if (!in) throw FormatError(sidecar + ": cannot open the sidecar");
        try {
            meta = json::parse(in);
        } catch (const json::exception& e) {
            throw FormatError(sidecar + ": not valid JSON: " + e.what());
        }
    }
    if (!meta.is_object()) throw FormatError(sidecar + ": expected a JSON object at the top");

    if (!meta.contains("dims")) bad_key(sidecar, "dims", "missing required key");
    const json& jdims = meta["dims"];
    if (!jdims.is_array() || jdims.size() != 3) {
        bad_key(sidecar, "dims", "expected an array [nx, ny, nz], got " + jdims.dump());
    }
    Dims3 dims{};
    for (int i = 0; i < 3; ++i) dims[i] = as_int(jdims[i], sidecar, "dims");
    check_dims(dims, sidecar + " (dims)");

    if (!meta.contains("type")) bad_key(sidecar, "type", "missing required key");
    if (!meta["type"].is_string()) {
        bad_key(sidecar, "type", "expected a string, got " + meta["type"].dump());
    }
    const auto type_name = meta["type"].get<std::string>();
    const auto type = parse_scalar_type(type_name);
    if (!type) {
        bad_key(sidecar, "type",
                "unsupported sample type '" + type_name + "', expected u8, u16, i16 or f32");
    }

    Vec3 spacing{1, 1, 1};
    if (meta.contains("spacing")) {
        spacing = read_vec3(meta["spacing"], sidecar, "spacing");
        for (double s : spacing) {
            if (!(s > 0) || !std::isfinite(s)) {
                bad_key(sidecar, "spacing", "each spacing must be finite and > 0");
            }
        }
    }

    bool big_endian = false;
    if (meta.contains("endianness")) {
        const json& e = meta["endianness"];
        if (!e.is_string() || (e != "little" && e != "big")) {
            bad_key(sidecar, "endianness", "expected \"little\" or \"big\", got " + e.dump());
        }
        big_endian = e == "big";
    }

    std::int64_t offset = 0;
    if (meta.contains("offset")) {
        offset = as_int(meta["offset"], sidecar, "offset");
        if (offset < 0) bad_key(sidecar, "offset", "must be >= 0");
    }

    // Step 2: the raw file must hold offset + every sample; a shorter file is truncated.
    const auto bytes = static_cast<std::uintmax_t>(voxel_count(dims)) * bytes_per_sample(*type);
    if (static_cast<std::uintmax_t>(offset) > file_size ||
        file_size - static_cast<std::uintmax_t>(offset) < bytes) {
        throw FormatError(name + ": truncated: " + std::to_string(file_size) +
                          " bytes, the sidecar needs offset " + std::to_string(offset) + " + " +
                          std::to_string(bytes) + " bytes of samples (dims)");
    }

    // Step 3: the samples.
    Volume volume(dims, *type, spacing);
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FormatError(name + ": cannot open the file");
    in.seekg(offset);
    auto out = volume.bytes();
    if (!in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(out.size()))) {
        throw FormatError(name + ": truncated while reading the samples");
    }
    const std::size_t width = bytes_per_sample(*type);
    if (width > 1 && big_endian != (std::endian::native == std::endian::big)) {
        for (std::size_t i = 0; i < out.size(); i += width) {
            std::reverse(out.begin() + static_cast<std::ptrdiff_t>(i),
                         out.begin() + static_cast<std::ptrdiff_t>(i + width));
        }
    }
    volume.set_source(name);
    return volume;
}

}  // namespace fovea::common
