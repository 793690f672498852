#include "common/foveal/fovea.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "common/util/errors.hpp"

namespace fovea::common {
namespace {

std::vector<std::string_view> split_commas(std::string_view text) {
    std::vector<std::string_view> parts;
    std::size_t start = 0;
    while (true) {
        const std::size_t comma = text.find(',', start);
        parts.push_back(
            text.substr(start, comma == std::string_view::npos ? text.npos : comma - start));
        if (comma == std::string_view::npos) break;
        start = comma + 1;
    }
    return parts;
}

std::string quoted(std::string_view what, std::string_view text) {
    return std::string(what) + " '" + std::string(text) + "'";
}

}  // namespace

Vec3 parse_vec3(std::string_view text, std::string_view what) {
    const auto parts = split_commas(text);
    if (parts.size() != 3) throw UsageError(quoted(what, text) + ": expected three numbers x,y,z");
    Vec3 out{};
    for (int i = 0; i < 3; ++i) {
        const std::string part(parts[i]);
        std::size_t used = 0;
        try {
            out[i] = std::stod(part, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used == 0 || used != part.size() || !std::isfinite(out[i])) {
            throw UsageError(quoted(what, text) + ": '" + part + "' is not a number");
        }
    }
    return out;
}

Position3 parse_voxel(std::string_view text, std::string_view what) {
    const auto parts = split_commas(text);
    if (parts.size() != 3) {
        throw UsageError(quoted(what, text) + ": expected three voxel indices i,j,k");
    }
    Position3 out{};
    for (int i = 0; i < 3; ++i) {
        const auto part = parts[i];
        const auto [end, ec] = std::from_chars(part.data(), part.data() + part.size(), out[i]);
        if (ec != std::errc() || end != part.data() + part.size() || part.empty()) {
            throw UsageError(quoted(what, text) + ": '" + std::string(part) +
                             "' is not an integer voxel index");
        }
    }
    return out;
}

Position3 checked_voxel(const Position3& v, const Dims3& dims, std::string_view what) {
    for (int i = 0; i < 3; ++i) {
        if (v[i] < 0 || v[i] >= dims[i]) {
            throw UsageError(std::string(what) + " " + std::to_string(v[0]) + "," +
                             std::to_string(v[1]) + "," + std::to_string(v[2]) +
                             " is outside the volume (dims " + std::to_string(dims[0]) + "x" +
                             std::to_string(dims[1]) + "x" + std::to_string(dims[2]) + ")");
        }
    }
    return v;
}

Position3 voxel_from_world(const Vec3& world_mm, const Affine& affine, const Dims3& dims,
                           std::string_view what) {
    const auto index = affine.apply_inverse(world_mm);
    if (!index) throw UsageError(std::string(what) + ": the volume's affine is singular");
    Position3 v{};
    for (int i = 0; i < 3; ++i) {
        const double r = std::round((*index)[i]);
        if (!(r >= 0 && r < static_cast<double>(dims[i]))) {
            // %g: "500,1,1 mm", not std::to_string's "500.000000,1.000000,1.000000 mm".
            char text[160];
            std::snprintf(text, sizeof text, " %g,%g,%g mm maps to voxel index %.2f,%.2f,%.2f",
                          world_mm[0], world_mm[1], world_mm[2], (*index)[0], (*index)[1],
                          (*index)[2]);
            throw UsageError(std::string(what) + text + ", outside the volume (dims " +
                             std::to_string(dims[0]) + "x" + std::to_string(dims[1]) + "x" +
                             std::to_string(dims[2]) + ")");
        }
        v[i] = static_cast<std::int64_t>(r);
    }
    return v;
}

LevelGrid<3> volume_level_grid(const WaveletLayout& layout) {
    LevelGrid<3> grid;
    for (int level = 0; level < layout.levels(); ++level) {
        grid.counts.push_back(layout.visible_nodes(level));
        grid.block_side.push_back(static_cast<double>(layout.block_side(level)));
    }
    return grid;
}

}  // namespace fovea::common
