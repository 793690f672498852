#pragma once
// MultiscalePyramid: alternative (b) of bench_e2e (issue 11), what a Neuroglancer-style viewer
// fetches instead of a foveal stream. Kept apart from the benchmark so the tests can check the
// downsampling and the order it is fetched in.
//
//   level 0      the volume itself, n₀ voxels a side (referenced, not copied)
//   level k + 1  the 2× mean of level k: n_{k+1} = ⌈n_k / 2⌉, each voxel the mean of the
//                (up to) 2 × 2 × 2 voxels of level k it covers, rounded half up for integers
//   …            until the largest side fits in one chunk
//
// Each level is cut into chunk_side³ chunks from its origin (the last along an axis shorter),
// samples x fastest within a chunk. A chunk (k, c) covers level-0 voxels
// [c · chunk_side · 2^k, (c + 1) · chunk_side · 2^k) clipped to the volume: its footprint.
//
// Fetch order: the coarsest level first, then each finer level in turn; within a level, by
// the Euclidean distance from the fovea to the chunk's footprint (0 for every chunk whose
// footprint holds it), ties z, y, x. Because whole levels arrive coarse to fine, painting the
// chunks in that order into a level-0 grid, each sample replicated over the 2^k-voxel cube it
// stands for, leaves every voxel from the finest level whose chunk covering it has arrived.

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <span>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "common/util/parallel.hpp"
#include "common/volume/volume.hpp"

namespace fovea::bench {

/// One chunk: the level (0 finest) and its chunk coordinates within that level.
struct ChunkId {
    int level = 0;
    std::array<std::int64_t, 3> index{0, 0, 0};
    bool operator==(const ChunkId&) const = default;
};

/// A half-open box of voxels [lo, hi) on each axis.
struct VoxelBox {
    std::array<std::int64_t, 3> lo{0, 0, 0}, hi{0, 0, 0};
    bool operator==(const VoxelBox&) const = default;
};

/// The 2× mean-downsampled volume: ⌈n / 2⌉ a side, each voxel the mean of the voxels of `v`
/// in its 2 × 2 × 2 block that exist (fewer at an odd edge), rounded half up for the integer
/// types; same type, spacing doubled. Uses all cores.
inline common::Volume downsample_mean(const common::Volume& v) {
    const common::Dims3 in = v.dims();
    const common::Dims3 out_dims{(in[0] + 1) / 2, (in[1] + 1) / 2, (in[2] + 1) / 2};
    const common::Vec3 s = v.spacing();
    common::Volume out(out_dims, v.type(), {2 * s[0], 2 * s[1], 2 * s[2]});
    common::visit_samples(v, [&](const auto& src) {
        using T = typename std::decay_t<decltype(src)>::value_type;
        auto dst = out.samples<T>();
        common::parallel_for(0, out_dims[2], [&](std::int64_t z0, std::int64_t z1) {
            for (std::int64_t z = z0; z < z1; ++z) {
                for (std::int64_t y = 0; y < out_dims[1]; ++y) {
                    for (std::int64_t x = 0; x < out_dims[0]; ++x) {
                        double sum = 0;
                        int count = 0;
                        for (std::int64_t k = 2 * z; k < std::min(2 * z + 2, in[2]); ++k) {
                            for (std::int64_t j = 2 * y; j < std::min(2 * y + 2, in[1]); ++j) {
                                for (std::int64_t i = 2 * x; i < std::min(2 * x + 2, in[0]); ++i) {
                                    sum += double(src[std::size_t(v.index(i, j, k))]);
                                    ++count;
                                }
                            }
                        }
                        const double mean = sum / count;
                        dst[std::size_t(out.index(x, y, z))] =
                            std::is_integral_v<T> ? T(std::floor(mean + 0.5)) : T(mean);
                    }
                }
            }
        });
    });
    return out;
}

/// The pyramid of one volume, its chunks and their fetch order. The volume must outlive it.
/// Thread safety: const members are safe from many threads.
class MultiscalePyramid {
  public:
    /// Builds levels 1, 2, … from `volume` until the largest side is ≤ `chunk_side` (≥ 1).
    MultiscalePyramid(const common::Volume& volume, std::int64_t chunk_side)
        : m_volume(&volume), m_chunk_side(chunk_side) {
        if (chunk_side < 1) throw std::invalid_argument("MultiscalePyramid: chunk_side < 1");
        const common::Volume* last = &volume;
        while (std::max({last->dims()[0], last->dims()[1], last->dims()[2]}) > chunk_side) {
            m_coarser.push_back(downsample_mean(*last));
            last = &m_coarser.back();
        }
    }
    MultiscalePyramid(const MultiscalePyramid&) = delete;
    MultiscalePyramid& operator=(const MultiscalePyramid&) = delete;

    /// Number of levels, ≥ 1 (level 0 is the volume).
    int levels() const { return 1 + static_cast<int>(m_coarser.size()); }
    /// Level k in [0, levels()).
    const common::Volume& level(int k) const { return k == 0 ? *m_volume : m_coarser[k - 1]; }
    std::int64_t chunk_side() const { return m_chunk_side; }

    /// Chunks per axis at level k.
    std::array<std::int64_t, 3> chunk_counts(int k) const {
        const auto& d = level(k).dims();
        std::array<std::int64_t, 3> n{};
        for (int a = 0; a < 3; ++a) n[a] = (d[a] + m_chunk_side - 1) / m_chunk_side;
        return n;
    }
    /// The chunk's voxels in its own level's grid.
    VoxelBox chunk_box(const ChunkId& c) const {
        const auto& d = level(c.level).dims();
        VoxelBox b;
        for (int a = 0; a < 3; ++a) {
            b.lo[a] = c.index[a] * m_chunk_side;
            b.hi[a] = std::min(b.lo[a] + m_chunk_side, d[a]);
        }
        return b;
    }
    /// The level-0 voxels the chunk stands for, clipped to the volume.
    VoxelBox footprint(const ChunkId& c) const {
        const VoxelBox b = chunk_box(c);
        const auto& d = m_volume->dims();
        VoxelBox f;
        for (int a = 0; a < 3; ++a) {
            f.lo[a] = std::min(b.lo[a] << c.level, d[a]);
            f.hi[a] = std::min(b.hi[a] << c.level, d[a]);
        }
        return f;
    }

    /// Every chunk, coarsest level first, then by distance from `fovea` (continuous level-0
    /// voxel coordinates, voxel i spanning [i, i + 1)) to its footprint, ties z, y, x.
    std::vector<ChunkId> fetch_order(const common::Vec3& fovea) const {
        std::vector<ChunkId> order;
        for (int k = levels() - 1; k >= 0; --k) {
            const auto n = chunk_counts(k);
            std::vector<std::pair<double, ChunkId>> level_chunks;
            for (std::int64_t z = 0; z < n[2]; ++z) {
                for (std::int64_t y = 0; y < n[1]; ++y) {
                    for (std::int64_t x = 0; x < n[0]; ++x) {
                        const ChunkId c{k, {x, y, z}};
                        level_chunks.push_back({distance_to(footprint(c), fovea), c});
                    }
                }
            }
            // Stable: the z, y, x generation order breaks ties.
            std::stable_sort(level_chunks.begin(), level_chunks.end(),
                             [](const auto& a, const auto& b) { return a.first < b.first; });
            for (const auto& [d, c] : level_chunks) order.push_back(c);
        }
        return order;
    }

    /// The level-k chunks whose footprint meets `box` (level-0 voxels), z, y, x order.
    std::vector<ChunkId> chunks_meeting(int k, const VoxelBox& box) const {
        const auto n = chunk_counts(k);
        const std::int64_t side = m_chunk_side << k;
        std::array<std::int64_t, 3> lo{}, hi{};
        for (int a = 0; a < 3; ++a) {
            if (box.hi[a] <= box.lo[a]) return {};
            lo[a] = std::clamp<std::int64_t>(box.lo[a] / side, 0, n[a]);
            hi[a] = std::clamp<std::int64_t>((box.hi[a] - 1) / side + 1, 0, n[a]);
        }
        std::vector<ChunkId> out;
        for (std::int64_t z = lo[2]; z < hi[2]; ++z) {
            for (std::int64_t y = lo[1]; y < hi[1]; ++y) {
                for (std::int64_t x = lo[0]; x < hi[0]; ++x) out.push_back({k, {x, y, z}});
            }
        }
        return out;
    }

    /// The chunk's samples as stored and sent: its box of its level, x fastest, native bytes.
    std::vector<std::byte> chunk_bytes(const ChunkId& c) const {
        const common::Volume& v = level(c.level);
        const VoxelBox b = chunk_box(c);
        const std::size_t sample = common::bytes_per_sample(v.type());
        const std::size_t row = std::size_t(b.hi[0] - b.lo[0]) * sample;
        std::vector<std::byte> out;
        out.reserve(row * std::size_t((b.hi[1] - b.lo[1]) * (b.hi[2] - b.lo[2])));
        const auto all = v.bytes();
        for (std::int64_t z = b.lo[2]; z < b.hi[2]; ++z) {
            for (std::int64_t y = b.lo[1]; y < b.hi[1]; ++y) {
                const auto* first = all.data() + std::size_t(v.index(b.lo[0], y, z)) * sample;
                out.insert(out.end(), first, first + row);
            }
        }
        return out;
    }

    /// Writes chunk `c`'s samples (`raw`, as chunk_bytes gives them) over its footprint in
    /// `best` (level 0's dims and type), each sample replicated over its 2^k-voxel cube.
    void paint(common::Volume& best, const ChunkId& c, std::span<const std::byte> raw) const {
        if (best.dims() != m_volume->dims() || best.type() != m_volume->type()) {
            throw std::invalid_argument("MultiscalePyramid::paint: not a level-0 grid");
        }
        const VoxelBox b = chunk_box(c);
        const VoxelBox f = footprint(c);
        const std::int64_t nx = b.hi[0] - b.lo[0], ny = b.hi[1] - b.lo[1];
        const int k = c.level;
        common::visit_samples(best, [&](auto& dst) {
            using T = typename std::decay_t<decltype(dst)>::value_type;
            if (raw.size() != std::size_t(nx * ny * (b.hi[2] - b.lo[2])) * sizeof(T)) {
                throw std::invalid_argument("MultiscalePyramid::paint: wrong chunk size");
            }
            // A coarse chunk covers up to the whole grid (2 GiB at 1024³ u16): rows and planes
            // that repeat the one before are copied, and each sample fills its run of 2^k.
            const std::size_t run = std::size_t(f.hi[0] - f.lo[0]);
            common::parallel_for(f.lo[2], f.hi[2], [&](std::int64_t z0, std::int64_t z1) {
                for (std::int64_t z = z0; z < z1; ++z) {
                    for (std::int64_t y = f.lo[1]; y < f.hi[1]; ++y) {
                        T* out = dst.data() + best.index(f.lo[0], y, z);
                        if (y > f.lo[1] && (y >> k) == ((y - 1) >> k)) {
                            std::memcpy(out, out - best.dims()[0], run * sizeof(T));
                            continue;
                        }
                        if (z > z0 && (z >> k) == ((z - 1) >> k)) {
                            std::memcpy(out, out - best.dims()[0] * best.dims()[1],
                                        run * sizeof(T));
                            continue;
                        }
                        const std::int64_t row = ((z >> k) - b.lo[2]) * ny + ((y >> k) - b.lo[1]);
                        for (std::int64_t x = f.lo[0]; x < f.hi[0];) {
                            const std::int64_t end = std::min(((x >> k) + 1) << k, f.hi[0]);
                            T value;
                            std::memcpy(
                                &value,
                                raw.data() + std::size_t(row * nx + (x >> k) - b.lo[0]) * sizeof(T),
                                sizeof(T));
                            std::fill(out + (x - f.lo[0]), out + (end - f.lo[0]), value);
                            x = end;
                        }
                    }
                }
            });
        });
    }

  private:
    static double distance_to(const VoxelBox& box, const common::Vec3& p) {
        double sum = 0;
        for (int a = 0; a < 3; ++a) {
            const double d = std::max({double(box.lo[a]) - p[a], 0.0, p[a] - double(box.hi[a])});
            sum += d * d;
        }
        return std::sqrt(sum);
    }

    const common::Volume* m_volume;
    std::int64_t m_chunk_side;
    std::vector<common::Volume> m_coarser;  // levels 1, 2, …
};

}  // namespace fovea::bench
