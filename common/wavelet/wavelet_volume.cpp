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
void move_level(std::vector<C>& grid, const WaveletLayout& layout, int level,
                std::conditional_t<Pack, C*, const C*> details, int threads) {
    const Dims3 P = layout.padded();
    const Dims3 n = layout.nodes(level);
    const std::int64_t h = layout.block_side(level) / 2;
    const std::int64_t row = P[0], plane = P[0] * P[1];
    std::int64_t offsets[details_per_node];
    for (int code = 1; code < 8; ++code) {
        offsets[code - 1] = ((code & 1) ? h : 0) + ((code & 2) ? h * row : 0) +
                            ((code & 4) ? h * plane : 0);
    }
    parallel_for(0, n[2], [&](std::int64_t z0, std::int64_t z1) {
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
    }, threads);
}

template <Coefficient C, bool Pack>
void move_approximation(std::vector<C>& grid, const WaveletLayout& layout,
                        std::conditional_t<Pack, C*, const C*> approximation) {
    const Dims3 P = layout.padded();
    const Dims3 n = layout.approximation_dims();
    const std::int64_t b = layout.block_side(0);
    for (std::int64_t z = 0; z < n[2]; ++z) {
        for (std::int64_t y = 0; y < n[1]; ++y) {
            for (std::int64_t x = 0; x < n[0]; ++x) {
                C& g = grid[b * (x + P[0] * (y + P[1] * z))];
                const std::int64_t i = x + n[0] * (y + n[1] * z);
                if constexpr (Pack) approximation[i] = g; else g = approximation[i];
            }
        }
    }
}

}  // namespace

template <Coefficient C>
std::vector<C> padded_grid(const Volume& volume, const WaveletLayout& layout, int threads) {
    const Dims3 d = volume.dims();
    const Dims3 P = layout.padded();
    FOVEA_CHECK(d == layout.dims());
    std::vector<C> grid(static_cast<std::size_t>(voxel_count(P)));
    visit_samples(volume, [&](const auto& samples) {
        parallel_for(0, P[2], [&](std::int64_t z0, std::int64_t z1) {
            for (std::int64_t z = z0; z < z1; ++z) {
                const std::int64_t sz = std::min(z, d[2] - 1);
                for (std::int64_t y = 0; y < P[1]; ++y) {
                    const std::int64_t sy = std::min(y, d[1] - 1);
                    const auto* src = samples.data() + d[0] * (sy + d[1] * sz);
                    C* dst = grid.data() + P[0] * (y + P[1] * z);
                    for (std::int64_t x = 0; x < d[0]; ++x) dst[x] = static_cast<C>(src[x]);
                    for (std::int64_t x = d[0]; x < P[0]; ++x) dst[x] = static_cast<C>(src[d[0] - 1]);
                }
            }
        }, threads);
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
        parallel_for(0, d[2], [&](std::int64_t z0, std::int64_t z1) {
            for (std::int64_t z = z0; z < z1; ++z) {
                for (std::int64_t y = 0; y < d[1]; ++y) {
                    const C* src = grid.data() + P[0] * (y + P[1] * z);
                    T* dst = samples.data() + d[0] * (y + d[1] * z);
                    for (std::int64_t x = 0; x < d[0]; ++x) dst[x] = sample_from_coefficient<T>(src[x]);
                }
            }
        }, threads);
    });
    return out;
}

template <Coefficient C>
WaveletVolume<C>::WaveletVolume(const WaveletHeader& header) : m_header(header) {
    const WaveletLayout& layout = m_header.layout;
    m_approximation.assign(static_cast<std::size_t>(voxel_count(layout.approximation_dims())), C{});
    m_details.resize(static_cast<std::size_t>(layout.levels()));
    for (int level = 0; level < layout.levels(); ++level) {
        m_details[level].assign(
            static_cast<std::size_t>(voxel_count(layout.nodes(level)) * details_per_node), C{});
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
    WaveletHeader header{WaveletLayout(volume.dims(), L), volume.type(),
                         volume.spacing(), volume.affine()};
    WaveletVolume result(header);
    std::vector<C> grid = padded_grid<C>(volume, header.layout, threads);
    forward_s_transform<C>(grid, header.layout.padded(), L, threads);
    for (int level = 0; level < L; ++level) {
        move_level<C, true>(grid, header.layout, level, result.m_details[level].data(), threads);
    }
    move_approximation<C, true>(grid, header.layout, result.m_approximation.data());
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
    std::vector<C> grid(static_cast<std::size_t>(voxel_count(layout.padded())), C{});
    for (int level = 0; level < layout.levels(); ++level) {
        move_level<C, false>(grid, layout, level, m_details[level].data(), threads);
    }
    move_approximation<C, false>(grid, layout, m_approximation.data());
    inverse_s_transform<C>(grid, layout.padded(), layout.levels(), threads);
    return crop_grid<C>(grid, m_header, threads);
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
    std::vector<C> grid(static_cast<std::size_t>(voxel_count(P)), C{});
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
template std::vector<std::int32_t> padded_grid(const Volume&, const WaveletLayout&, int);
template std::vector<float> padded_grid(const Volume&, const WaveletLayout&, int);
template Volume crop_grid(std::span<const std::int32_t>, const WaveletHeader&, int);
template Volume crop_grid(std::span<const float>, const WaveletHeader&, int);

}  // namespace fovea::common
