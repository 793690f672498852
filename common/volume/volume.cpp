#include "common/volume/volume.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/util/errors.hpp"

namespace fovea::common {

std::string_view to_string(ScalarType type) {
    switch (type) {
        case ScalarType::u8:
            return "u8";
        case ScalarType::u16:
            return "u16";
        case ScalarType::i16:
            return "i16";
        case ScalarType::f32:
            return "f32";
    }
    return "unknown";
}

std::optional<ScalarType> parse_scalar_type(std::string_view name) {
    if (name == "u8" || name == "uint8") return ScalarType::u8;
    if (name == "u16" || name == "uint16") return ScalarType::u16;
    if (name == "i16" || name == "int16") return ScalarType::i16;
    if (name == "f32" || name == "float32" || name == "float") return ScalarType::f32;
    return std::nullopt;
}

std::size_t bytes_per_sample(ScalarType type) {
    switch (type) {
        case ScalarType::u8:
            return 1;
        case ScalarType::u16:
        case ScalarType::i16:
            return 2;
        case ScalarType::f32:
            return 4;
    }
    return 0;
}

bool is_integer(ScalarType type) { return type != ScalarType::f32; }

void check_dims(const Dims3& dims, const std::string& what) {
    static constexpr const char* axis[3] = {"x", "y", "z"};
    for (int i = 0; i < 3; ++i) {
        if (dims[i] < 1 || dims[i] > volume_limits::max_side) {
            throw FormatError(what + ": dimension " + axis[i] + " = " + std::to_string(dims[i]) +
                              " is outside [1, " + std::to_string(volume_limits::max_side) + "]");
        }
    }
    // Sides are each <= 2^14, so the product fits in 64 bits.
    if (voxel_count(dims) > volume_limits::max_voxels) {
        throw FormatError(what + ": " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) +
                          "x" + std::to_string(dims[2]) + " voxels exceed the limit of " +
                          std::to_string(volume_limits::max_voxels));
    }
}

Affine Affine::from_spacing(const Vec3& s) {
    return Affine{{s[0], 0, 0, 0, 0, s[1], 0, 0, 0, 0, s[2], 0}};
}

Vec3 Affine::apply(const Vec3& p) const {
    Vec3 out{};
    for (int r = 0; r < 3; ++r) {
        out[r] = m[r * 4 + 0] * p[0] + m[r * 4 + 1] * p[1] + m[r * 4 + 2] * p[2] + m[r * 4 + 3];
    }
    return out;
}

std::optional<Vec3> Affine::apply_inverse(const Vec3& w) const {
    // Solve A·p = w − t by Cramer's rule: a 3×3 system, no library needed.
    const double a = m[0], b = m[1], c = m[2], d = m[4], e = m[5], f = m[6], g = m[8], h = m[9],
                 i = m[10];
    const double det = a * (e * i - f * h) - b * (d * i - f * g) + c * (d * h - e * g);
    const double scale = std::max({std::abs(a), std::abs(b), std::abs(c), std::abs(d), std::abs(e),
                                   std::abs(f), std::abs(g), std::abs(h), std::abs(i)});
    if (scale == 0 || std::abs(det) <= 1e-12 * scale * scale * scale) return std::nullopt;
    const double x = w[0] - m[3], y = w[1] - m[7], z = w[2] - m[11];
    return Vec3{(x * (e * i - f * h) - b * (y * i - f * z) + c * (y * h - e * z)) / det,
                (a * (y * i - f * z) - x * (d * i - f * g) + c * (d * z - y * g)) / det,
                (a * (e * z - y * h) - b * (d * z - y * g) + x * (d * h - e * g)) / det};
}

Volume::Volume(const Dims3& dims, ScalarType type, const Vec3& spacing_mm)
    : m_dims(dims), m_type(type) {
    check_dims(dims, "volume");
    set_spacing(spacing_mm);
    m_affine = Affine::from_spacing(spacing_mm);
    const auto n = static_cast<std::size_t>(fovea::common::voxel_count(dims));
    switch (type) {
        case ScalarType::u8:
            m_samples = LargeVector<std::uint8_t>(n);
            break;
        case ScalarType::u16:
            m_samples = LargeVector<std::uint16_t>(n);
            break;
        case ScalarType::i16:
            m_samples = LargeVector<std::int16_t>(n);
            break;
        case ScalarType::f32:
            m_samples = LargeVector<float>(n);
            break;
    }
}

void Volume::set_spacing(const Vec3& s) {
    for (double v : s) {
        if (!(v > 0) || !std::isfinite(v)) {
            throw FormatError("volume spacing must be finite and > 0, got " + std::to_string(v));
        }
    }
    m_spacing = s;
}

std::span<const std::byte> Volume::bytes() const {
    return visit_samples(*this, [](const auto& v) { return std::as_bytes(std::span(v)); });
}

std::span<std::byte> Volume::bytes() {
    return visit_samples(*this, [](auto& v) { return std::as_writable_bytes(std::span(v)); });
}

double Volume::value_at(std::int64_t x, std::int64_t y, std::int64_t z) const {
    const auto i = static_cast<std::size_t>(index(x, y, z));
    return visit_samples(*this, [i](const auto& v) { return static_cast<double>(v[i]); });
}

std::pair<double, double> Volume::value_range() const {
    return visit_samples(*this, [](const auto& v) -> std::pair<double, double> {
        if (v.empty()) return {0.0, 0.0};
        const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
        return {static_cast<double>(*lo), static_cast<double>(*hi)};
    });
}

bool Volume::operator==(const Volume& o) const {
    return m_dims == o.m_dims && m_type == o.m_type && m_samples == o.m_samples;
}

}  // namespace fovea::common
