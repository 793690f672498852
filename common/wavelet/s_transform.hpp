#pragma once
// The S-transform: the integer lifting form of the Haar wavelet (DESIGN.md §2).
//
// Per axis and pair (a, b), a the even-indexed sample:
//
//     forward:  d = a − b,            s = b + ⌊d / 2⌋
//     inverse:  b = s − ⌊d / 2⌋,      a = d + b
//
// Integer data round-trips exactly; float data uses s = b + d/2 with no floor. With d = 0 the
// inverse gives a = b = s, which is what makes a foveated volume piecewise constant.
//
// 3-D, non-standard decomposition: at forward step j = 1..L the current approximation (the
// samples at multiples of h = 2^(j−1)) is lifted along x, then y, then z; the next step works
// on the low-low-low part. The transform runs in place in the *interleaved* layout: after step
// j the low-pass sits at the even multiple 2k·h of each pair and the high-pass at (2k+1)·h,
// so the node (ℓ = L − j, p) owns the 2×2×2 block at (2p + o)·h, o ∈ {0,1}³: o = (0,0,0) holds
// the approximation and o = bits(code) holds detail subband `code`.

#include <array>
#include <cstdint>
#include <span>

#include "common/volume/volume.hpp"

namespace fovea::common {

/// The coefficient types: int32 for u8/u16/i16 sources (each detail grows by at most one bit
/// per axis, so 16 + 3 bits fit), float for f32 sources.
template <class C>
concept Coefficient = std::same_as<C, std::int32_t> || std::same_as<C, float>;

/// ⌊d / 2⌋ for integers (arithmetic shift, defined in C++20), d / 2 for floats.
template <Coefficient C>
constexpr C lifting_half(C d) {
    if constexpr (std::is_integral_v<C>) {
        return d >> 1;
    } else {
        return d * 0.5f;
    }
}

/// One forward lifting step on the pair (a, b): a becomes s, b becomes d.
template <Coefficient C>
constexpr void lift_forward(C& a, C& b) {
    const C d = a - b;
    a = b + lifting_half(d);
    b = d;
}

/// The inverse of lift_forward: (s, d) back to (a, b).
template <Coefficient C>
constexpr void lift_inverse(C& s, C& d) {
    const C b = s - lifting_half(d);
    s = d + b;
    d = b;
}

/// The eight children of a node, indexed by offset o = ox | oy<<1 | oz<<2, from the parent's
/// approximation value and the node's 7 details (index code − 1). All-zero details give eight
/// copies of the parent.
template <Coefficient C>
constexpr std::array<C, 8> inverse_node(C parent, const std::array<C, 7>& details) {
    std::array<C, 8> v{};
    v[0] = parent;
    for (int code = 1; code < 8; ++code) v[code] = details[code - 1];
    for (int axis_bit : {4, 2, 1}) {
        for (int c = 0; c < 8; ++c) {
            if (!(c & axis_bit)) lift_inverse(v[c], v[c | axis_bit]);
        }
    }
    return v;
}

/// The forward transform of one 2×2×2 block, children by offset as above: returns the parent's
/// approximation in [0] and detail `code` in [code], in place of the children.
template <Coefficient C>
constexpr std::array<C, 8> forward_node(std::array<C, 8> v) {
    for (int axis_bit : {1, 2, 4}) {
        for (int c = 0; c < 8; ++c) {
            if (!(c & axis_bit)) lift_forward(v[c], v[c | axis_bit]);
        }
    }
    return v;
}

/// Forward L-level transform of a padded grid (x fastest) in place, interleaved layout: the
/// plain axis-by-axis form of DESIGN.md §2, kept as the reference for the block-wise transform
/// of WaveletVolume (the tests check that they agree) and used by the full-grid reconstruction.
/// Each padded side must be a multiple of 2^L (checked). Runs on `threads` threads (0 = all cores).
template <Coefficient C>
void forward_s_transform(std::span<C> grid, const Dims3& padded, int levels, int threads = 0);

/// Inverse of forward_s_transform, in place.
template <Coefficient C>
void inverse_s_transform(std::span<C> grid, const Dims3& padded, int levels, int threads = 0);

}  // namespace fovea::common
