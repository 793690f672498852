#pragma once
// WaveletVolume: a volume's complete L-level S-transform, packed per node (DESIGN.md §2).
//
// Memory layout, one flat array per part:
//
//   approximation   cells of the level-0 grid (padded / 2^L), x fastest
//   details[ℓ]      nodes of level ℓ's padded node grid (padded / 2^(L−ℓ)), x fastest,
//                   7 coefficients a node, contiguous: [node][code − 1]
//
// Node-major details make "send node (ℓ, p)" one 7-coefficient read; that is what the
// server's cache stores and serves.

#include <algorithm>
#include <limits>
#include <span>
#include <variant>
#include <vector>

#include "common/volume/volume.hpp"
#include "common/wavelet/node_set.hpp"
#include "common/wavelet/s_transform.hpp"
#include "common/wavelet/wavelet_layout.hpp"

namespace fovea::common {

/// What a receiver needs besides the coefficients: the layout and how to turn values back
/// into the source's samples and world coordinates.
struct WaveletHeader {
    WaveletLayout layout;
    ScalarType type = ScalarType::u8;  ///< scalar type of the source samples
    Vec3 spacing{1, 1, 1};             ///< voxel spacing, mm
    Affine affine;                     ///< voxel index → world mm
    bool operator==(const WaveletHeader&) const = default;
};

/// The coefficient type a source type transforms into: int32 for integers, float for f32.
template <ScalarType T>
using coefficient_for = std::conditional_t<T == ScalarType::f32, float, std::int32_t>;

/// A coefficient-domain value as a sample of type T. Reconstructions of a foveal set stay
/// inside the source's range (every value is a lifting average of source samples); a set that
/// lacks some node's ancestors can leave it, and integer types then clamp to T's range.
template <class T, Coefficient C>
T sample_from_coefficient(C value) {
    if constexpr (std::is_floating_point_v<T>) {
        return static_cast<T>(value);
    } else {
        const C lo = static_cast<C>(std::numeric_limits<T>::min());
        const C hi = static_cast<C>(std::numeric_limits<T>::max());
        return static_cast<T>(std::clamp(value, lo, hi));
    }
}

template <Coefficient C>
class WaveletVolume {
  public:
    using Details = std::array<C, details_per_node>;

    /// Pads `volume` (edge replication), transforms it with `levels` levels (−1 = the default
    /// L) on `threads` threads, and packs the result. The volume's type must map to C.
    static WaveletVolume forward(const Volume& volume, int levels = -1, int threads = 0);

    const WaveletHeader& header() const { return m_header; }
    const WaveletLayout& layout() const { return m_header.layout; }
    std::span<const C> approximation() const { return m_approximation; }
    std::span<const C> details(int level) const { return m_details.at(level); }
    std::span<C> approximation() { return m_approximation; }
    std::span<C> details(int level) { return m_details.at(level); }
    /// The 7 details of node (ℓ, p) in the padded node grid.
    Details node(const NodeKey& key) const;

    /// The full inverse transform, cropped to the original dims, in the source's type.
    Volume inverse(int threads = 0) const;

    /// An all-zero transform of the given header, for filling from a stream.
    explicit WaveletVolume(const WaveletHeader& header);
    WaveletVolume() = default;

  private:
    WaveletHeader m_header;
    LargeVector<C> m_approximation;
    std::vector<LargeVector<C>> m_details;
};

/// Either coefficient type, chosen by the source's scalar type.
using AnyWaveletVolume = std::variant<WaveletVolume<std::int32_t>, WaveletVolume<float>>;

/// Forward transform with the coefficient type the volume's type asks for.
AnyWaveletVolume forward_transform(const Volume& volume, int levels = -1, int threads = 0);

/// The full-grid reconstruction of DESIGN.md §4 (a): the level-0 approximation plus the given
/// nodes, every other detail zero, inverse-transformed over the whole padded grid and cropped
/// to the original dims. Cost O(n³) whatever the set: this is the straightforward reference.
template <Coefficient C>
Volume reconstruct_volume(const WaveletHeader& header, std::span<const C> approximation,
                          const NodeSet<C>& nodes, int threads = 0);

/// Interleaved-grid helpers shared by the transform and reconstruction: pad a volume into a
/// grid of the layout's padded dims, and crop a grid back into a volume of the header's type.
template <Coefficient C>
LargeVector<C> padded_grid(const Volume& volume, const WaveletLayout& layout, int threads = 0);
template <Coefficient C>
Volume crop_grid(std::span<const C> grid, const WaveletHeader& header, int threads = 0);

}  // namespace fovea::common
