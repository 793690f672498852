#include "common/volume/phantom.hpp"

#include <algorithm>
#include <array>
#include <charconv>
#include <cmath>
#include <limits>
#include <mutex>
#include <numbers>
#include <vector>

#include "common/util/errors.hpp"
#include "common/util/parallel.hpp"

namespace fovea::common {
namespace {

constexpr std::string_view phantom_prefix = "phantom:";
constexpr std::int64_t max_phantom_side = 2048;

/// One ellipsoid of the 3-D Shepp–Logan head: centre, semi-axes, rotation about z, and the
/// density it adds inside.
struct Ellipsoid {
    double x0, y0, z0;
    double a, b, c;
    double phi_deg;
    double density;
};

// Kak & Slaney, Table 3.2 (3-D version of the Shepp–Logan head). Densities are additive, so
// the skull (a minus b) is 2.0 and the brain 1.02.
constexpr std::array<Ellipsoid, 10> shepp_logan_table{{
    {0, 0, 0, 0.69, 0.92, 0.9, 0, 2.0},
    {0, 0, 0, 0.6624, 0.874, 0.88, 0, -0.98},
    {-0.22, 0, -0.25, 0.41, 0.16, 0.21, 108, -0.02},
    {0.22, 0, -0.25, 0.31, 0.11, 0.22, 72, -0.02},
    {0, 0.35, -0.25, 0.21, 0.25, 0.5, 0, 0.02},
    {0, 0.1, -0.25, 0.046, 0.046, 0.046, 0, 0.02},
    {-0.08, -0.65, -0.25, 0.046, 0.023, 0.02, 0, 0.01},
    {0.06, -0.65, -0.25, 0.046, 0.023, 0.02, 90, 0.01},
    {0.06, -0.105, 0.625, 0.056, 0.04, 0.1, 90, 0.02},
    {0, 0.1, 0.625, 0.056, 0.056, 0.1, 0, -0.02},
}};

/// The table with each angle's cosine and sine computed once.
struct PreparedEllipsoid {
    Ellipsoid e;
    double cos_phi, sin_phi;
};

const std::array<PreparedEllipsoid, 10>& prepared_shepp_logan() {
    static const auto table = [] {
        std::array<PreparedEllipsoid, 10> out{};
        for (std::size_t i = 0; i < shepp_logan_table.size(); ++i) {
            const double phi = shepp_logan_table[i].phi_deg * std::numbers::pi / 180.0;
            out[i] = {shepp_logan_table[i], std::cos(phi), std::sin(phi)};
        }
        return out;
    }();
    return table;
}

[[noreturn]] void bad_spec(std::string_view spec, const std::string& what) {
    throw UsageError(std::string(spec) + ": " + what);
}

/// Parses one side length: decimal digits only, in [1, max_phantom_side].
std::int64_t parse_side(std::string_view text, std::string_view spec) {
    std::int64_t value = 0;
    const char* end = text.data() + text.size();
    const auto [ptr, ec] = std::from_chars(text.data(), end, value);
    if (text.empty() || text.front() == '-' || ec == std::errc::invalid_argument || ptr != end) {
        bad_spec(spec, "size '" + std::string(text) + "' is not a whole number (SIZE)");
    }
    if (ec == std::errc::result_out_of_range || value < 1 || value > max_phantom_side) {
        bad_spec(spec, "size " + std::string(text) + " is outside [1, " +
                           std::to_string(max_phantom_side) + "] (SIZE)");
    }
    return value;
}

/// Voxel centre i of n on [-1, 1].
double voxel_centre(std::int64_t i, std::int64_t n) {
    return -1.0 + (static_cast<double>(i) + 0.5) * 2.0 / static_cast<double>(n);
}

}  // namespace

bool is_phantom_spec(std::string_view spec) { return spec.starts_with(phantom_prefix); }

PhantomSpec parse_phantom_spec(std::string_view spec) {
    if (!is_phantom_spec(spec)) bad_spec(spec, "a phantom spec starts with 'phantom:'");
    const std::string_view rest = spec.substr(phantom_prefix.size());
    const auto colon = rest.find(':');
    if (colon == std::string_view::npos) {
        bad_spec(spec, "expected phantom:NAME:SIZE, e.g. phantom:shepp-logan:128");
    }
    const std::string_view name = rest.substr(0, colon);
    std::string_view size = rest.substr(colon + 1);

    PhantomSpec out;
    if (const auto type_colon = size.find(':'); type_colon != std::string_view::npos) {
        const std::string_view type = size.substr(type_colon + 1);
        size = size.substr(0, type_colon);
        // Only the unsigned integer types: a phantom's density is ≥ 0 and the stream of an
        // integer type is lossless, which a float phantom would not add to.
        if (type == "u8") {
            out.type = ScalarType::u8;
        } else if (type == "u16") {
            out.type = ScalarType::u16;
        } else {
            bad_spec(spec, "type '" + std::string(type) + "' is neither u8 nor u16 (TYPE)");
        }
    }
    if (name == "shepp-logan") {
        out.kind = PhantomKind::shepp_logan;
    } else if (name == "marschner-lobb") {
        out.kind = PhantomKind::marschner_lobb;
    } else {
        bad_spec(spec, "unknown phantom '" + std::string(name) +
                           "', expected shepp-logan or marschner-lobb (NAME)");
    }

    // SIZE is N (a cube) or NxMxK.
    std::vector<std::string_view> parts;
    std::size_t start = 0;
    while (true) {
        const auto x = size.find('x', start);
        parts.push_back(size.substr(start, x == std::string_view::npos ? x : x - start));
        if (x == std::string_view::npos) break;
        start = x + 1;
    }
    if (parts.size() == 1) {
        const std::int64_t n = parse_side(parts[0], spec);
        out.dims = {n, n, n};
    } else if (parts.size() == 3) {
        for (int i = 0; i < 3; ++i) out.dims[i] = parse_side(parts[i], spec);
    } else {
        bad_spec(spec, "size '" + std::string(size) + "' is neither N nor NxMxK (SIZE)");
    }
    if (voxel_count(out.dims) > volume_limits::max_voxels) {
        bad_spec(spec, "size " + std::string(size) + " has more than " +
                           std::to_string(volume_limits::max_voxels) + " voxels (SIZE)");
    }
    return out;
}

double shepp_logan_density(double x, double y, double z) {
    double v = 0;
    for (const auto& [e, c, s] : prepared_shepp_logan()) {
        // Rotate the offset into the ellipsoid's own frame (rotation phi about z).
        const double dx = x - e.x0, dy = y - e.y0, dz = z - e.z0;
        const double u = (dx * c + dy * s) / e.a;
        const double w = (-dx * s + dy * c) / e.b;
        const double t = dz / e.c;
        if (u * u + w * w + t * t <= 1.0) v += e.density;
    }
    return v;
}

double marschner_lobb_density(double x, double y, double z) {
    // Marschner & Lobb 1994, eq. 3, with f_M = 6 and alpha = 0.25.
    constexpr double f_m = 6.0;
    constexpr double alpha = 0.25;
    constexpr double pi = std::numbers::pi;
    const double r = std::sqrt(x * x + y * y);
    const double rho_r = std::cos(2.0 * pi * f_m * std::cos(pi * r / 2.0));
    return (1.0 - std::sin(pi * z / 2.0) + alpha * (1.0 + rho_r)) / (2.0 * (1.0 + alpha));
}

namespace {

/// Writes round(v · scale) clamped to T's range at every voxel (the second pass of
/// make_phantom).
template <class T>
void sample_phantom(Volume& volume, double (*density)(double, double, double), double max_v) {
    const std::int64_t nx = volume.dims()[0], ny = volume.dims()[1], nz = volume.dims()[2];
    constexpr double top = std::numeric_limits<T>::max();
    const double scale = max_v > 0 ? top / max_v : 0.0;
    auto samples = volume.samples<T>();
    parallel_for(0, nz, [&](std::int64_t z0, std::int64_t z1) {
        for (std::int64_t z = z0; z < z1; ++z) {
            for (std::int64_t y = 0; y < ny; ++y) {
                for (std::int64_t x = 0; x < nx; ++x) {
                    const double v =
                        density(voxel_centre(x, nx), voxel_centre(y, ny), voxel_centre(z, nz));
                    const double q = std::clamp(std::round(v * scale), 0.0, top);
                    samples[static_cast<std::size_t>(volume.index(x, y, z))] = static_cast<T>(q);
                }
            }
        }
    });
}

}  // namespace

Volume make_phantom(const PhantomSpec& spec) {
    Volume volume(spec.dims, spec.type);
    // Plain names, not a structured binding: the lambdas below capture them (clang 14).
    const std::int64_t nx = spec.dims[0], ny = spec.dims[1], nz = spec.dims[2];
    double (*density)(double, double, double) =
        spec.kind == PhantomKind::shepp_logan ? &shepp_logan_density : &marschner_lobb_density;

    // Two passes over z: the first finds the largest sampled density, the second scales to it.
    // Recomputing is cheaper than holding a double per voxel.
    double max_v = 0;
    std::mutex max_mutex;
    parallel_for(0, nz, [&](std::int64_t z0, std::int64_t z1) {
        double local = 0;
        for (std::int64_t z = z0; z < z1; ++z) {
            for (std::int64_t y = 0; y < ny; ++y) {
                for (std::int64_t x = 0; x < nx; ++x) {
                    local = std::max(local, density(voxel_centre(x, nx), voxel_centre(y, ny),
                                                    voxel_centre(z, nz)));
                }
            }
        }
        std::lock_guard lock(max_mutex);
        max_v = std::max(max_v, local);
    });

    if (spec.type == ScalarType::u16) {
        sample_phantom<std::uint16_t>(volume, density, max_v);
    } else {
        sample_phantom<std::uint8_t>(volume, density, max_v);
    }

    std::string source =
        std::string(phantom_prefix) +
        (spec.kind == PhantomKind::shepp_logan ? "shepp-logan:" : "marschner-lobb:") +
        std::to_string(nx) + "x" + std::to_string(ny) + "x" + std::to_string(nz);
    if (spec.type != ScalarType::u8) {
        source += ':';
        source += to_string(spec.type);
    }
    volume.set_source(std::move(source));
    return volume;
}

}  // namespace fovea::common
