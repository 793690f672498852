#pragma once
// Volume: a dense 3-D scalar grid as read from a file or made by a phantom (DESIGN.md §2).
//
// Memory layout: one flat array, x fastest, then y, then z:
//
//     index(x, y, z) = x + nx * (y + ny * z)
//
// which is the order NIfTI, NRRD, VolPack and raw files store their samples in, so readers
// copy slabs as they are. Samples keep the source's scalar type (u8, u16, i16, f32); the
// voxel spacing and the index-to-world affine travel with them.

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <variant>
#include <vector>

#include "common/util/large_buffer.hpp"

namespace fovea::common {

/// The scalar types fovea stores and streams.
enum class ScalarType : std::uint8_t { u8 = 0, u16 = 1, i16 = 2, f32 = 3 };

/// "u8", "u16", "i16" or "f32".
std::string_view to_string(ScalarType type);
/// Parses "u8", "u16", "i16", "f32" (also "uint8", "uint16", "int16", "float32", "float");
/// nullopt for anything else.
std::optional<ScalarType> parse_scalar_type(std::string_view name);
/// Bytes one sample of `type` occupies on disk and in memory.
std::size_t bytes_per_sample(ScalarType type);
/// True for the integer types, which the S-transform round-trips losslessly.
bool is_integer(ScalarType type);

/// Grid sizes in voxels, (nx, ny, nz).
using Dims3 = std::array<std::int64_t, 3>;
/// A 3-vector of doubles: a position, a spacing in mm (or any one unit), a direction.
using Vec3 = std::array<double, 3>;

/// Bounds on what a reader accepts before it allocates anything: each side at most
/// `max_side` voxels and at most `max_voxels` voxels in all (8 GiB once transformed to
/// 4-byte coefficients, a third of this machine class's memory).
namespace volume_limits {
constexpr std::int64_t max_side = 16384;
constexpr std::int64_t max_voxels = std::int64_t{1} << 31;
}  // namespace volume_limits

/// Checks dims against volume_limits; throws FormatError naming `what` (a file or a spec)
/// when a side is < 1 or too large, or the product is too large.
void check_dims(const Dims3& dims, const std::string& what);

/// Product of the three sides.
constexpr std::int64_t voxel_count(const Dims3& d) { return d[0] * d[1] * d[2]; }

/// The map from continuous voxel index (i, j, k) to world coordinates in mm: world = M·(i,j,k,1)
/// with M a 3×4 row-major matrix. Voxel centres sit at integer indices, as in NIfTI and NRRD.
struct Affine {
    std::array<double, 12> m{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0};

    /// Axis-aligned grid with the given spacing (mm) and the origin at voxel (0, 0, 0).
    static Affine from_spacing(const Vec3& spacing_mm);
    /// World position of a continuous voxel index.
    Vec3 apply(const Vec3& index) const;
    /// Continuous voxel index of a world position; nullopt when the matrix is singular.
    std::optional<Vec3> apply_inverse(const Vec3& world) const;
    bool operator==(const Affine&) const = default;
};

/// A dense scalar volume. Thread safety: const access is safe from many threads.
class Volume {
  public:
    using Samples = std::variant<LargeVector<std::uint8_t>, LargeVector<std::uint16_t>,
                                 LargeVector<std::int16_t>, LargeVector<float>>;

    Volume() = default;
    /// A zero-filled volume; dims are checked with check_dims ("volume" names it).
    Volume(const Dims3& dims, ScalarType type, const Vec3& spacing_mm = {1, 1, 1});

    const Dims3& dims() const { return m_dims; }
    ScalarType type() const { return m_type; }
    /// Voxel spacing in mm (or the file's unit), each > 0.
    const Vec3& spacing() const { return m_spacing; }
    void set_spacing(const Vec3& spacing_mm);
    const Affine& affine() const { return m_affine; }
    void set_affine(const Affine& affine) { m_affine = affine; }
    /// Where the volume came from (a path or a phantom spec), for messages.
    const std::string& source() const { return m_source; }
    void set_source(std::string source) { m_source = std::move(source); }

    std::int64_t voxel_count() const { return fovea::common::voxel_count(m_dims); }
    std::int64_t index(std::int64_t x, std::int64_t y, std::int64_t z) const {
        return x + m_dims[0] * (y + m_dims[1] * z);
    }

    /// The samples as type T; T must match type() (checked).
    template <class T>
    std::span<T> samples() {
        return std::span<T>(std::get<LargeVector<T>>(m_samples));
    }
    template <class T>
    std::span<const T> samples() const {
        return std::span<const T>(std::get<LargeVector<T>>(m_samples));
    }
    const Samples& sample_storage() const { return m_samples; }
    Samples& sample_storage() { return m_samples; }
    /// The raw bytes of the samples, native byte order.
    std::span<const std::byte> bytes() const;
    std::span<std::byte> bytes();

    /// One sample as a double, for tests and slow paths.
    double value_at(std::int64_t x, std::int64_t y, std::int64_t z) const;
    /// Smallest and largest sample; (0, 0) for an empty volume.
    std::pair<double, double> value_range() const;

    bool operator==(const Volume& other) const;

  private:
    Dims3 m_dims{0, 0, 0};
    ScalarType m_type = ScalarType::u8;
    Vec3 m_spacing{1, 1, 1};
    Affine m_affine;
    std::string m_source;
    Samples m_samples;
};

/// Calls f(LargeVector<T>&) or f(const LargeVector<T>&) on the volume's typed samples.
template <class F>
decltype(auto) visit_samples(Volume& v, F&& f) {
    return std::visit(std::forward<F>(f), v.sample_storage());
}
template <class F>
decltype(auto) visit_samples(const Volume& v, F&& f) {
    return std::visit(std::forward<F>(f), v.sample_storage());
}

}  // namespace fovea::common
