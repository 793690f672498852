// SuperVoxelLeaves (the super-voxels of a node set) against the straightforward full-grid reconstruction (DESIGN.md §2).

#include <gtest/gtest.h>

#include <random>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/wavelet/super_voxel_leaves.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::common {
namespace {

using test::rate_set;

template <Coefficient C>
void expect_octree_equals_full_grid(const WaveletVolume<C>& wv, const NodeSet<C>& set,
                                    const std::string& what) {
    const auto octree = SuperVoxelLeaves<C>::build(wv.header(), wv.approximation(), set);
    const Volume full = reconstruct_volume<C>(wv.header(), wv.approximation(), set);
    EXPECT_EQ(octree.rasterize(), full) << what;
    // The leaves tile the visible volume exactly once.
    std::int64_t covered = 0;
    const Dims3& d = wv.layout().dims();
    for (const auto& leaf : octree.leaves()) {
        std::int64_t v = 1;
        for (int i = 0; i < 3; ++i) {
            const std::int64_t s = octree.side(leaf);
            v *= std::min(leaf.cell[i] * s + s, d[i]) - leaf.cell[i] * s;
        }
        covered += v;
    }
    EXPECT_EQ(covered, voxel_count(d)) << what;
}

TEST(SuperVoxelLeaves, AgreesWithFullGridReconstructionAtEveryRate) {
    for (ScalarType type : {ScalarType::u8, ScalarType::i16, ScalarType::f32}) {
        const Volume source = test::random_volume({45, 38, 27}, type, 11);
        std::visit(
            [&](const auto& wv) {
                using C = std::decay_t<decltype(wv.approximation()[0])>;
                for (double rate : {0.5, 1.0, 2.0, 3.0, 4.0, 8.0}) {
                    expect_octree_equals_full_grid<C>(
                        wv, rate_set(wv, {30, 4, 20}, rate),
                        std::string(to_string(type)) + " rate " + std::to_string(rate));
                }
            },
            forward_transform(source, 3));
    }
}

TEST(SuperVoxelLeaves, AgreesWithFullGridForArbitraryNodeSetsWithoutAncestors) {
    const Volume source = test::random_volume({32, 24, 20}, ScalarType::u16, 5);
    const auto wv = WaveletVolume<std::int32_t>::forward(source, 3);
    std::mt19937 rng(9);
    for (int trial = 0; trial < 20; ++trial) {
        NodeSet<std::int32_t> set;
        for (int k = 0; k < 40; ++k) {
            const int level = std::uniform_int_distribution<int>(0, 2)(rng);
            const Dims3 n = wv.layout().nodes(level);
            const Position3 p{std::uniform_int_distribution<std::int64_t>(0, n[0] - 1)(rng),
                              std::uniform_int_distribution<std::int64_t>(0, n[1] - 1)(rng),
                              std::uniform_int_distribution<std::int64_t>(0, n[2] - 1)(rng)};
            set.insert({level, p}, wv.node({level, p}));
        }
        expect_octree_equals_full_grid<std::int32_t>(wv, set, "trial " + std::to_string(trial));
    }
}

TEST(SuperVoxelLeaves, RateInfinityReconstructsTheOriginalExactly) {
    const Volume source = test::random_volume({40, 33, 17}, ScalarType::u8, 21);
    const auto wv = WaveletVolume<std::int32_t>::forward(source, 3);
    const auto all = rate_set(wv, {1, 2, 3}, INFINITY);
    EXPECT_EQ(SuperVoxelLeaves<std::int32_t>::build(wv.header(), wv.approximation(), all).rasterize(),
              source);
    EXPECT_EQ(reconstruct_volume<std::int32_t>(wv.header(), wv.approximation(), all), source);
}

TEST(SuperVoxelLeaves, EachNodeAddsSevenLeaves) {
    // No padding (dims a multiple of 2^L), so no leaf is dropped: leaves = cells + 7 m.
    const Volume source = test::random_volume({32, 32, 16}, ScalarType::u8, 2);
    const auto wv = WaveletVolume<std::int32_t>::forward(source, 3);
    for (double rate : {1.0, 2.0, 5.0}) {
        const auto set = rate_set(wv, {16, 16, 8}, rate);
        const auto octree =
            SuperVoxelLeaves<std::int32_t>::build(wv.header(), wv.approximation(), set);
        EXPECT_EQ(octree.leaves().size(),
                  voxel_count(wv.layout().approximation_dims()) + 7 * set.size());
    }
}

TEST(SuperVoxelLeaves, EmptySetIsTheApproximationBlownUp) {
    const Volume source = test::random_volume({20, 20, 20}, ScalarType::u8, 4);
    const auto wv = WaveletVolume<std::int32_t>::forward(source, 2);
    const auto octree = SuperVoxelLeaves<std::int32_t>::build(wv.header(), wv.approximation(),
                                                            NodeSet<std::int32_t>{});
    const Volume v = octree.rasterize();
    for (std::int64_t z = 0; z < 20; ++z)
        for (std::int64_t y = 0; y < 20; ++y)
            for (std::int64_t x = 0; x < 20; ++x)
                ASSERT_EQ(v.value_at(x, y, z),
                          wv.approximation()[x / 4 + 5 * (y / 4 + 5 * (z / 4))]);
}

}  // namespace
}  // namespace fovea::common
