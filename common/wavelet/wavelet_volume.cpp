#include "common/wavelet/wavelet_volume.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "common/util/errors.hpp"
#include "common/util/parallel.hpp"

namespace fovea::common {
namespace {

// Moves coefficients between the interleaved grid and the packed per-node arrays. Forward
// step j = L − ℓ has sample stride h = 2^(j−1); node p's block starts at 2p·h.
template <Coefficient C, bool Pack>
void move_level(LargeVector<C>& grid, const WaveletLayout& layout, int level,
                std::conditional_t<Pack, C*, const C*> details, int threads) {
    const Dims3 P = layout.padded();
    const Dims3 n = layout.nodes(level);
    const std::int64_t h = layout.block_side(level) / 2;
    const std::int64_t row = P[0], plane = P[0] * P[1];
    std::int64_t offsets[details_per_node];
    for (int code = 1; code < 8; ++code) {
        offsets[code - 1] =
            ((code & 1) ? h : 0) + ((code & 2) ? h * row : 0) + ((code & 4) ? h * plane : 0);
    }
    parallel_for(
        0, n[2],
        [&](std::int64_t z0, std::int64_t z1) {
            for (std::int64_t z = z0; z < z1; ++z) {
                for (std::int64_t y = 0; y < n[1]; ++y) {
                    for (std::int64_t x = 0; x < n[0]; ++x) {
                        const std::int64_t base = 2 * h * (x + y * row + z * plane);
                        auto* node = details + details_per_node * (x + n[0] * (y + n[1] * z));
                        for (int k = 0; k < details_per_node; ++k) {
                            if constexpr (Pack) {
                                node[k] = grid[base + offsets[k]];
                            } else {
                                grid[base + offsets[k]] = node[k];
                            }
                        }
                    }
                }
            }
        },
        threads);
}

template <Coefficient C, bool Pack>
void move_approximation(LargeVector<C>& grid, const WaveletLayout& layout,
                        std::conditional_t<Pack, C*, const C*> approximation) {
    const Dims3 P = layout.padded();
    const Dims3 n = layout.approximation_dims();
    const std::int64_t b = layout.block_side(0);
    for (std::int64_t z = 0; z < n[2]; ++z) {
        for (std::int64_t y = 0; y < n[1]; ++y) {
            for (std::int64_t x = 0; x < n[0]; ++x) {
                C& g = grid[b * (x + P[0] * (y + P[1] * z))];
                const std::int64_t i = x + n[0] * (y + n[1] * z);
                if constexpr (Pack)
                    approximation[i] = g;
                else
                    g = approximation[i];
            }
        }
    }
}

// Block-wise steps: the fast path of the transform. Haar's lifting pairs never cross a
// 2×2×2 block, so one forward step is forward_node on every block of the current
// approximation, writing the level's packed details and the next, 8× smaller approximation
// in one streaming pass; the inverse runs it backwards. Same arithmetic as the axis-by-axis
// reference (forward_s_transform), which the tests hold it to.
//
// Rows of a block: r[oy | oz<<1] is the source row at (y0 + oy, z0 + oz).
template <Coefficient C, class Row>
inline void forward_block_row(const std::array<const Row*, 4>& r, std::int64_t blocks,
                              std::int64_t last_x, C* approx, C* details) {
    // Blocks whose two x samples both lie inside the source need no clamping.
    const std::int64_t interior = std::min(blocks, (last_x + 1) / 2);
    auto block = [&](std::int64_t bx, std::int64_t x0, std::int64_t x1) {
        const std::array<C, 8> t = forward_node<C>(
            {static_cast<C>(r[0][x0]), static_cast<C>(r[0][x1]), static_cast<C>(r[1][x0]),
             static_cast<C>(r[1][x1]), static_cast<C>(r[2][x0]), static_cast<C>(r[2][x1]),
             static_cast<C>(r[3][x0]), static_cast<C>(r[3][x1])});
        approx[bx] = t[0];
        C* d = details + details_per_node * bx;
        for (int k = 0; k < details_per_node; ++k) d[k] = t[k + 1];
    };
    for (std::int64_t bx = 0; bx < interior; ++bx) block(bx, 2 * bx, 2 * bx + 1);
    for (std::int64_t bx = interior; bx < blocks; ++bx) {
        block(bx, std::min(2 * bx, last_x), std::min(2 * bx + 1, last_x));
    }
}

// One forward step from a source grid of dims `src` (edge-replicated beyond it) to `out` blocks.
template <Coefficient C, class T>
void forward_step(const T* source, const Dims3& src, const Dims3& out, C* approx, C* details,
                  int threads) {
    parallel_for(
        0, out[2],
        [&](std::int64_t z0, std::int64_t z1) {
            for (std::int64_t bz = z0; bz < z1; ++bz) {
                for (std::int64_t by = 0; by < out[1]; ++by) {
                    std::array<const T*, 4> rows;
                    for (int o = 0; o < 4; ++o) {
                        const std::int64_t y = std::min(2 * by + (o & 1), src[1] - 1);
                        const std::int64_t z = std::min(2 * bz + (o >> 1), src[2] - 1);
                        rows[o] = source + src[0] * (y + src[1] * z);
                    }
                    const std::int64_t row = out[0] * (by + out[1] * bz);
                    forward_block_row<C>(rows, out[0], src[0] - 1, approx + row,
                                         details + details_per_node * row);
                }
            }
        },
        threads);
}

// One inverse step from `in` blocks to a grid of dims `dst` (children beyond it are dropped:
// padding is never shown). Writes samples of type T.
template <Coefficient C, class T>
void inverse_step(const C* approx, const C* details, const Dims3& in, T* target, const Dims3& dst,
                  int threads) {
    parallel_for(
        0, in[2],
        [&](std::int64_t z0, std::int64_t z1) {
            for (std::int64_t bz = z0; bz < z1; ++bz) {
                if (2 * bz >= dst[2]) continue;
                for (std::int64_t by = 0; by < in[1]; ++by) {
                    if (2 * by >= dst[1]) continue;
                    std::array<T*, 4> rows{};
                    std::array<bool, 4> present{};
                    for (int o = 0; o < 4; ++o) {
                        const std::int64_t y = 2 * by + (o & 1), z = 2 * bz + (o >> 1);
                        present[o] = y < dst[1] && z < dst[2];
                        rows[o] = target + dst[0] * (present[o] ? y + dst[1] * z : 0);
                    }
                    const std::int64_t row = in[0] * (by + in[1] * bz);
                    for (std::int64_t bx = 0; bx < in[0] && 2 * bx < dst[0]; ++bx) {
                        std::array<C, details_per_node> d;
                        const C* src = details + details_per_node * (row + bx);
                        for (int k = 0; k < details_per_node; ++k) d[k] = src[k];
                        const std::array<C, 8> v = inverse_node<C>(approx[row + bx], d);
                        const bool second_x = 2 * bx + 1 < dst[0];
                        for (int o = 0; o < 4; ++o) {
                            if (!present[o]) continue;
                            rows[o][2 * bx] = sample_from_coefficient<T>(v[2 * o]);
                            if (second_x)
                                rows[o][2 * bx + 1] = sample_from_coefficient<T>(v[2 * o + 1]);
                        }
                    }
                }
            }
        },
        threads);
}

}  // namespace

template <Coefficient C>
LargeVector<C> padded_grid(const Volume& volume, const WaveletLayout& layout, int threads) {
    const Dims3 d = volume.dims();
    const Dims3 P = layout.padded();
    FOVEA_CHECK(d == layout.dims());
    LargeVector<C> grid(static_cast<std::size_t>(voxel_count(P)));
    visit_samples(volume, [&](const auto& samples) {
        parallel_for(
            0, P[2],
            [&](std::int64_t z0, std::int64_t z1) {
                for (std::int64_t z = z0; z < z1; ++z) {
                    const std::int64_t sz = std::min(z, d[2] - 1);
                    for (std::int64_t y = 0; y < P[1]; ++y) {
                        const std::int64_t sy = std::min(y, d[1] - 1);
                        const auto* src = samples.data() + d[0] * (sy + d[1] * sz);
                        C* dst = grid.data() + P[0] * (y + P[1] * z);
                        for (std::int64_t x = 0; x < d[0]; ++x) dst[x] = static_cast<C>(src[x]);
                        for (std::int64_t x = d[0]; x < P[0]; ++x)
                            dst[x] = static_cast<C>(src[d[0] - 1]);
                    }
                }
            },
            threads);
    });
    return grid;
}

template <Coefficient C>
Volume crop_grid(std::span<const C> grid, const WaveletHeader& header, int threads) {
    const Dims3 d = header.layout.dims();
    const Dims3 P = header.layout.padded();
    Volume out(d, header.type, header.spacing);
    out.set_affine(header.affine);
    visit_samples(out, [&](auto& samples) {
        using T = typename std::decay_t<decltype(samples)>::value_type;
        parallel_for(
            0, d[2],
            [&](std::int64_t z0, std::int64_t z1) {
                for (std::int64_t z = z0; z < z1; ++z) {
                    for (std::int64_t y = 0; y < d[1]; ++y) {
                        const C* src = grid.data() + P[0] * (y + P[1] * z);
                        T* dst = samples.data() + d[0] * (y + d[1] * z);
                        for (std::int64_t x = 0; x < d[0]; ++x)
                            dst[x] = sample_from_coefficient<T>(src[x]);
                    }
                }
            },
            threads);
    });
    return out;
}

template <Coefficient C>
WaveletVolume<C>::WaveletVolume(const WaveletHeader& header) : m_header(header) {
    const WaveletLayout& layout = m_header.layout;
    // LargeVector(n) is n zeros; the first writes land in the transform's parallel loops.
    m_approximation =
        LargeVector<C>(static_cast<std::size_t>(voxel_count(layout.approximation_dims())));
    m_details.resize(static_cast<std::size_t>(layout.levels()));
    for (int level = 0; level < layout.levels(); ++level) {
        m_details[level] = LargeVector<C>(
            static_cast<std::size_t>(voxel_count(layout.nodes(level)) * details_per_node));
    }
}

template <Coefficient C>
WaveletVolume<C> WaveletVolume<C>::forward(const Volume& volume, int levels, int threads) {
    const bool float_source = volume.type() == ScalarType::f32;
    if (float_source != std::is_floating_point_v<C>) {
        throw UsageError(std::string("a ") + std::string(to_string(volume.type())) +
                         " volume does not transform into this coefficient type");
    }
    const int L = levels < 0 ? WaveletLayout::default_levels(volume.dims()) : levels;
    WaveletHeader header{WaveletLayout(volume.dims(), L), volume.type(), volume.spacing(),
                         volume.affine()};
    WaveletVolume result(header);
    const WaveletLayout& layout = header.layout;
    if (L == 0) {
        // No detail level: the approximation is the volume itself.
        visit_samples(volume, [&](const auto& v) {
            std::transform(v.begin(), v.end(), result.m_approximation.begin(),
                           [](auto x) { return static_cast<C>(x); });
        });
        return result;
    }
    // Step j = L − ℓ reads the previous approximation (the source for j = 1) and writes level
    // ℓ's details; intermediate approximations are 1/8, 1/64, … of the volume.
    LargeVector<C> current, next;
    for (int level = L - 1; level >= 0; --level) {
        const Dims3 out = layout.nodes(level);
        C* approx_out;
        if (level == 0) {
            approx_out = result.m_approximation.data();
        } else {
            next = LargeVector<C>(static_cast<std::size_t>(voxel_count(out)));
            approx_out = next.data();
        }
        C* details_out = result.m_details[level].data();
        if (level == L - 1) {
            visit_samples(volume, [&](const auto& v) {
                forward_step<C>(v.data(), volume.dims(), out, approx_out, details_out, threads);
            });
        } else {
            forward_step<C>(current.data(), layout.nodes(level + 1), out, approx_out, details_out,
                            threads);
        }
        current.swap(next);
    }
    return result;
}

template <Coefficient C>
typename WaveletVolume<C>::Details WaveletVolume<C>::node(const NodeKey& key) const {
    const Dims3 n = layout().nodes(key.level);
    for (int i = 0; i < 3; ++i) FOVEA_CHECK(key.position[i] >= 0 && key.position[i] < n[i]);
    const C* src = m_details.at(key.level).data() +
                   details_per_node * layout().node_index(key.level, key.position);
    Details out;
    std::copy(src, src + details_per_node, out.begin());
    return out;
}

template <Coefficient C>
Volume WaveletVolume<C>::inverse(int threads) const {
    const WaveletLayout& layout = m_header.layout;
    const int L = layout.levels();
    Volume out(layout.dims(), m_header.type, m_header.spacing);
    out.set_affine(m_header.affine);
    if (L == 0) {
        visit_samples(out, [&](auto& v) {
            using T = typename std::decay_t<decltype(v)>::value_type;
            std::transform(m_approximation.begin(), m_approximation.end(), v.begin(),
                           [](C x) { return sample_from_coefficient<T>(x); });
        });
        return out;
    }
    LargeVector<C> current(m_approximation.begin(), m_approximation.end()), next;
    for (int level = 0; level < L; ++level) {
        const Dims3 in = layout.nodes(level);
        if (level == L - 1) {
            visit_samples(out, [&](auto& v) {
                inverse_step<C>(current.data(), m_details[level].data(), in, v.data(),
                                layout.dims(), threads);
            });
        } else {
            const Dims3 finer = layout.nodes(level + 1);
            next = LargeVector<C>(static_cast<std::size_t>(voxel_count(finer)));
            inverse_step<C>(current.data(), m_details[level].data(), in, next.data(), finer,
                            threads);
            current.swap(next);
        }
    }
    return out;
}

AnyWaveletVolume forward_transform(const Volume& volume, int levels, int threads) {
    if (volume.type() == ScalarType::f32) {
        return WaveletVolume<float>::forward(volume, levels, threads);
    }
    return WaveletVolume<std::int32_t>::forward(volume, levels, threads);
}

template <Coefficient C>
Volume reconstruct_volume(const WaveletHeader& header, std::span<const C> approximation,
                          const NodeSet<C>& nodes, int threads) {
    const WaveletLayout& layout = header.layout;
    FOVEA_CHECK(static_cast<std::int64_t>(approximation.size()) ==
                voxel_count(layout.approximation_dims()));
    const Dims3 P = layout.padded();
    LargeVector<C> grid(static_cast<std::size_t>(voxel_count(P)), C{});
    move_approximation<C, false>(grid, layout, approximation.data());
    nodes.for_each([&](const NodeKey& key, const auto& details) {
        const Dims3 n = layout.nodes(key.level);
        for (int i = 0; i < 3; ++i) FOVEA_CHECK(key.position[i] < n[i]);
        const std::int64_t h = layout.block_side(key.level) / 2;
        const auto& p = key.position;
        for (int code = 1; code < 8; ++code) {
            const std::int64_t x = (2 * p[0] + (code & 1)) * h;
            const std::int64_t y = (2 * p[1] + ((code >> 1) & 1)) * h;
            const std::int64_t z = (2 * p[2] + ((code >> 2) & 1)) * h;
            grid[x + P[0] * (y + P[1] * z)] = details[code - 1];
        }
    });
    inverse_s_transform<C>(grid, P, layout.levels(), threads);
    return crop_grid<C>(grid, header, threads);
}

template class WaveletVolume<std::int32_t>;
template class WaveletVolume<float>;
template Volume reconstruct_volume(const WaveletHeader&, std::span<const std::int32_t>,
                                   const NodeSet<std::int32_t>&, int);
template Volume reconstruct_volume(const WaveletHeader&, std::span<const float>,
                                   const NodeSet<float>&, int);
template LargeVector<std::int32_t> padded_grid(const Volume&, const WaveletLayout&, int);
template LargeVector<float> padded_grid(const Volume&, const WaveletLayout&, int);
template Volume crop_grid(std::span<const std::int32_t>, const WaveletHeader&, int);
template Volume crop_grid(std::span<const float>, const WaveletHeader&, int);

}  // namespace fovea::common
