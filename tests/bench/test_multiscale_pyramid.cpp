// The multiscale pyramid of bench_e2e's alternative (b) (tests/bench/multiscale_pyramid.hpp):
// mean-downsampling against a brute-force loop, the chunking, the fetch order and the
// painted best-available volume.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <map>
#include <set>

#include "tests/bench/multiscale_pyramid.hpp"

namespace fovea::bench {
namespace {

using common::Dims3;
using common::ScalarType;
using common::Volume;

/// A volume whose samples are a fixed scramble of their index, so no two blocks agree.
Volume scrambled(const Dims3& dims, ScalarType type) {
    Volume v(dims, type);
    common::visit_samples(v, [&](auto& s) {
        using T = typename std::decay_t<decltype(s)>::value_type;
        for (std::size_t i = 0; i < s.size(); ++i) {
            const std::uint64_t h = (i * 2654435761u) ^ (i >> 3);
            s[i] = std::is_integral_v<T> ? T(h % (type == ScalarType::u8 ? 256 : 60000))
                                         : T(double(h % 10007) / 7.0);
        }
    });
    return v;
}

/// The 2× mean of `v` at output voxel (x, y, z), written as plainly as possible.
double brute_mean(const Volume& v, std::int64_t x, std::int64_t y, std::int64_t z) {
    double sum = 0;
    int count = 0;
    for (std::int64_t k = 2 * z; k <= 2 * z + 1; ++k) {
        for (std::int64_t j = 2 * y; j <= 2 * y + 1; ++j) {
            for (std::int64_t i = 2 * x; i <= 2 * x + 1; ++i) {
                if (i < v.dims()[0] && j < v.dims()[1] && k < v.dims()[2]) {
                    sum += v.value_at(i, j, k);
                    ++count;
                }
            }
        }
    }
    return sum / count;
}

TEST(DownsampleMean, MatchesABruteForceLoopOnOddAndEvenSides) {
    for (const ScalarType type : {ScalarType::u8, ScalarType::u16, ScalarType::f32}) {
        const Volume v = scrambled({7, 6, 5}, type);
        const Volume d = downsample_mean(v);
        ASSERT_EQ(d.dims(), (Dims3{4, 3, 3}));
        EXPECT_EQ(d.type(), type);
        EXPECT_EQ(d.spacing(), (common::Vec3{2, 2, 2}));
        for (std::int64_t z = 0; z < 3; ++z) {
            for (std::int64_t y = 0; y < 3; ++y) {
                for (std::int64_t x = 0; x < 4; ++x) {
                    const double mean = brute_mean(v, x, y, z);
                    if (type == ScalarType::f32) {
                        EXPECT_FLOAT_EQ(d.value_at(x, y, z), mean);
                    } else {
                        EXPECT_EQ(d.value_at(x, y, z), std::floor(mean + 0.5))
                            << x << "," << y << "," << z;
                    }
                }
            }
        }
    }
}

TEST(DownsampleMean, RoundsHalfUp) {
    Volume v({2, 1, 1}, ScalarType::u8);
    v.samples<std::uint8_t>()[0] = 1;
    v.samples<std::uint8_t>()[1] = 2;
    EXPECT_EQ(downsample_mean(v).value_at(0, 0, 0), 2.0);
}

TEST(MultiscalePyramid, HalvesUntilOneChunkHoldsTheCoarsestLevel) {
    const Volume v = scrambled({40, 17, 9}, ScalarType::u8);
    const MultiscalePyramid p(v, 8);
    ASSERT_EQ(p.levels(), 4);  // 40 → 20 → 10 → 5
    EXPECT_EQ(&p.level(0), &v);
    EXPECT_EQ(p.level(1).dims(), (Dims3{20, 9, 5}));
    EXPECT_EQ(p.level(3).dims(), (Dims3{5, 3, 2}));
    EXPECT_EQ(p.level(2), downsample_mean(p.level(1)));
    EXPECT_EQ(p.chunk_counts(0), (std::array<std::int64_t, 3>{5, 3, 2}));
    EXPECT_EQ(p.chunk_counts(3), (std::array<std::int64_t, 3>{1, 1, 1}));
    // The last chunk along an axis is shorter; the footprint is clipped to the volume.
    EXPECT_EQ(p.chunk_box({0, {4, 2, 1}}), (VoxelBox{{32, 16, 8}, {40, 17, 9}}));
    EXPECT_EQ(p.footprint({1, {2, 1, 0}}), (VoxelBox{{32, 16, 0}, {40, 17, 9}}));
    EXPECT_EQ(p.footprint({3, {0, 0, 0}}), (VoxelBox{{0, 0, 0}, {40, 17, 9}}));
}

TEST(MultiscalePyramid, ChunkBytesAreTheBoxOfItsLevelXFastest) {
    const Volume v = scrambled({10, 9, 7}, ScalarType::u16);
    const MultiscalePyramid p(v, 4);
    const ChunkId c{0, {2, 1, 1}};
    const auto bytes = p.chunk_bytes(c);
    const VoxelBox b = p.chunk_box(c);  // [8, 10) × [4, 8) × [4, 7)
    ASSERT_EQ(bytes.size(), 2u * 4 * 3 * sizeof(std::uint16_t));
    std::size_t i = 0;
    for (std::int64_t z = b.lo[2]; z < b.hi[2]; ++z) {
        for (std::int64_t y = b.lo[1]; y < b.hi[1]; ++y) {
            for (std::int64_t x = b.lo[0]; x < b.hi[0]; ++x, ++i) {
                std::uint16_t s;
                std::memcpy(&s, bytes.data() + i * sizeof s, sizeof s);
                EXPECT_EQ(s, v.value_at(x, y, z));
            }
        }
    }
}

TEST(MultiscalePyramid, FetchesCoarseFirstThenNearestTheFovea) {
    const Volume v = scrambled({64, 48, 40}, ScalarType::u8);
    const MultiscalePyramid p(v, 8);
    const common::Vec3 fovea{20.5, 30.5, 11.5};
    const auto order = p.fetch_order(fovea);

    // Every chunk once.
    std::size_t total = 0;
    for (int k = 0; k < p.levels(); ++k) {
        const auto n = p.chunk_counts(k);
        total += std::size_t(n[0] * n[1] * n[2]);
    }
    ASSERT_EQ(order.size(), total);
    std::set<std::tuple<int, std::int64_t, std::int64_t, std::int64_t>> seen;
    for (const auto& c : order) seen.insert({c.level, c.index[0], c.index[1], c.index[2]});
    EXPECT_EQ(seen.size(), total);

    // Levels never get coarser along the order, and start at the coarsest.
    EXPECT_EQ(order.front().level, p.levels() - 1);
    for (std::size_t i = 1; i < order.size(); ++i) EXPECT_LE(order[i].level, order[i - 1].level);

    // Within a level the distance to the footprint never decreases, computed here by brute
    // force over the footprint's voxels (nearest point of a voxel [i, i+1) to the fovea).
    auto brute_distance = [&](const ChunkId& c) {
        const VoxelBox f = p.footprint(c);
        double best = 1e300;
        for (std::int64_t z = f.lo[2]; z < f.hi[2]; ++z) {
            for (std::int64_t y = f.lo[1]; y < f.hi[1]; ++y) {
                for (std::int64_t x = f.lo[0]; x < f.hi[0]; ++x) {
                    const std::array<std::int64_t, 3> at{x, y, z};
                    double sum = 0;
                    for (int a = 0; a < 3; ++a) {
                        const double q = std::clamp(fovea[a], double(at[a]), double(at[a] + 1));
                        sum += (q - fovea[a]) * (q - fovea[a]);
                    }
                    best = std::min(best, std::sqrt(sum));
                }
            }
        }
        return best;
    };
    for (std::size_t i = 1; i < order.size(); ++i) {
        if (order[i].level != order[i - 1].level) continue;
        EXPECT_LE(brute_distance(order[i - 1]), brute_distance(order[i]) + 1e-12) << i;
    }
    // The first level-0 chunk holds the fovea.
    const auto first0 =
        std::find_if(order.begin(), order.end(), [](const ChunkId& c) { return c.level == 0; });
    ASSERT_NE(first0, order.end());
    EXPECT_EQ(first0->index, (std::array<std::int64_t, 3>{2, 3, 1}));
}

TEST(MultiscalePyramid, ChunksMeetingABoxAreThoseWhoseFootprintMeetsIt) {
    const Volume v = scrambled({64, 48, 40}, ScalarType::u8);
    const MultiscalePyramid p(v, 8);
    const VoxelBox window{{4, 15, 0}, {20, 17, 3}};
    for (int k = 0; k < p.levels(); ++k) {
        std::set<std::array<std::int64_t, 3>> expected;
        const auto n = p.chunk_counts(k);
        for (std::int64_t z = 0; z < n[2]; ++z) {
            for (std::int64_t y = 0; y < n[1]; ++y) {
                for (std::int64_t x = 0; x < n[0]; ++x) {
                    const VoxelBox f = p.footprint({k, {x, y, z}});
                    bool meets = true;
                    for (int a = 0; a < 3; ++a) {
                        meets = meets && f.lo[a] < window.hi[a] && window.lo[a] < f.hi[a];
                    }
                    if (meets) expected.insert({x, y, z});
                }
            }
        }
        std::set<std::array<std::int64_t, 3>> got;
        for (const auto& c : p.chunks_meeting(k, window)) got.insert(c.index);
        EXPECT_EQ(got, expected) << "level " << k;
    }
}

TEST(MultiscalePyramid, PaintingInFetchOrderKeepsTheFinestArrivedLevel) {
    const Volume v = scrambled({19, 13, 11}, ScalarType::u16);
    const MultiscalePyramid p(v, 4);
    const auto order = p.fetch_order({3.5, 9.5, 5.5});
    for (const std::size_t arrived :
         {std::size_t(1), order.size() / 3, order.size() - 5, order.size()}) {
        Volume best(v.dims(), v.type());
        std::map<std::tuple<int, std::int64_t, std::int64_t, std::int64_t>, bool> have;
        for (std::size_t i = 0; i < arrived; ++i) {
            p.paint(best, order[i], p.chunk_bytes(order[i]));
            have[{order[i].level, order[i].index[0], order[i].index[1], order[i].index[2]}] = true;
        }
        // Brute force: each voxel from the finest level whose chunk covering it has arrived.
        for (std::int64_t z = 0; z < 11; ++z) {
            for (std::int64_t y = 0; y < 13; ++y) {
                for (std::int64_t x = 0; x < 19; ++x) {
                    double expected = 0;  // nothing arrived: the zero-filled grid
                    for (int k = p.levels() - 1; k >= 0; --k) {
                        const std::int64_t lx = x >> k, ly = y >> k, lz = z >> k;
                        if (have.count({k, lx / 4, ly / 4, lz / 4})) {
                            expected = p.level(k).value_at(lx, ly, lz);
                        }
                    }
                    ASSERT_EQ(best.value_at(x, y, z), expected) << x << "," << y << "," << z;
                }
            }
        }
        if (arrived == order.size()) {
            EXPECT_EQ(best, v);
        }
    }
}

}  // namespace
}  // namespace fovea::bench
