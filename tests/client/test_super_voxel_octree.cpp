// The client's incremental octree against the foundation's SuperVoxelLeaves.

#include <gtest/gtest.h>

#include <random>

#include "common/foveal/foveal_scheduler.hpp"
#include "common/util/errors.hpp"
#include "common/wavelet/super_voxel_leaves.hpp"
#include "tests/client/render_fixtures.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client {
namespace {

TEST(SuperVoxelOctree, MatchesTheLeafListAtEveryRate) {
    const auto v = test::random_volume({45, 30, 22}, common::ScalarType::u16, 3);
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    for (double rate : {0.5, 1.0, 2.0, 5.0, double(INFINITY)}) {
        const auto held = test::hold_rate_set(wv, {40, 3, 11}, rate);
        const auto reference = common::SuperVoxelLeaves<std::int32_t>::build(
            held.header, held.approximation, held.nodes);
        EXPECT_EQ(held.octree.rasterize(), reference.rasterize()) << rate;
        std::size_t leaves = 0;
        held.octree.for_each_leaf(
            [&](int, const common::Position3&, std::int64_t, std::int32_t) { ++leaves; });
        EXPECT_EQ(leaves, reference.leaves().size()) << rate;
        EXPECT_EQ(held.octree.node_count(), held.nodes.size());
    }
    EXPECT_EQ(test::hold_rate_set(wv, {0, 0, 0}, INFINITY).octree.rasterize(), v);
}

TEST(SuperVoxelOctree, MatchesTheLeafListOnFloatCoefficients) {
    const auto v = test::random_volume({33, 20, 27}, common::ScalarType::f32, 5);
    const auto wv = common::WaveletVolume<float>::forward(v);
    for (double rate : {1.0, 3.0, double(INFINITY)}) {
        const auto held = test::hold_rate_set(wv, {3, 19, 26}, rate);
        const auto reference = common::SuperVoxelLeaves<float>::build(held.header,
                                                                    held.approximation, held.nodes);
        EXPECT_EQ(held.octree.rasterize(), reference.rasterize()) << rate;
    }
}

TEST(SuperVoxelOctree, ASplitCellKeepsTheValueItHadAsALeaf) {
    // The coarse lookups (thick rays) read a split cell's value: the approximation of its
    // block, which is what the leaf held before its node arrived.
    const auto v = test::random_volume({40, 24, 17}, common::ScalarType::i16, 9);
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v, 3);
    const auto header = wv.header();
    const std::vector<std::int32_t> approximation(wv.approximation().begin(),
                                                  wv.approximation().end());
    SuperVoxelOctree<std::int32_t> octree(header, approximation);
    common::FovealScheduler<3> s(common::volume_level_grid(wv.layout()),
                                 common::fovea_from_voxel({20, 2, 16}), INFINITY);
    std::vector<common::ScheduledNode<3>> order;
    while (s.next(order, 1 << 16) > 0) {
    }
    std::vector<std::pair<std::uint32_t, std::int32_t>> was;
    for (const auto& n : order) {
        const std::int64_t side = header.layout.block_side(n.level);
        const auto found =
            octree.find(n.position[0] * side, n.position[1] * side, n.position[2] * side, side);
        ASSERT_FALSE(found.split);
        was.emplace_back(found.cell, octree.cell(found.cell).value);
        octree.apply({n.level, n.position}, wv.node({n.level, n.position}));
    }
    for (const auto& [cell, value] : was) {
        ASSERT_TRUE(octree.is_split(cell));
        ASSERT_EQ(octree.cell(cell).value, value);
        ASSERT_EQ(octree.cell(cell).children, octree.children(cell));
    }
    EXPECT_EQ(octree.rasterize(), v);
}

TEST(SuperVoxelOctree, HoldsFortyBytesANodeAndAtMostOneGrowthStep) {
    const auto v = test::random_volume({64, 64, 64}, common::ScalarType::u8, 2);
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v, 3);
    const auto held = test::hold_rate_set(wv, {0, 0, 0}, INFINITY);
    const std::size_t groups = (8 * 8 * 8 + 7) / 8 + held.octree.node_count();
    EXPECT_EQ(held.octree.cell_count(), 8 * groups);
    EXPECT_GE(held.octree.memory_bytes(), 40 * groups);
    EXPECT_LE(held.octree.memory_bytes(), 40 * groups + (std::size_t{8} << 20));
}

TEST(SuperVoxelOctree, ALeafCursorFindsWhatFindFindsAlongAnyPath) {
    const auto v = test::random_volume({37, 29, 21}, common::ScalarType::u8, 7);
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v, 3);
    const auto held = test::hold_rate_set(wv, {10, 20, 5}, 2);
    SuperVoxelOctree<std::int32_t>::LeafCursor cursor(held.octree);
    std::mt19937 rng(3);
    std::int64_t x = 0, y = 0, z = 0;
    for (int i = 0; i < 20000; ++i) {
        // Mostly neighbour steps (a DDA), sometimes a jump anywhere.
        if (i % 50 == 0) {
            x = rng() % 37;
            y = rng() % 29;
            z = rng() % 21;
        } else {
            const int axis = int(rng() % 3), step = rng() % 2 ? 1 : -1;
            std::int64_t* c[] = {&x, &y, &z};
            const std::int64_t n[] = {37, 29, 21};
            *c[axis] = std::clamp<std::int64_t>(*c[axis] + step, 0, n[axis] - 1);
        }
        const auto a = cursor.find(x, y, z);
        const auto b = held.octree.find(x, y, z);
        ASSERT_EQ(a.cell, b.cell) << x << "," << y << "," << z;
        ASSERT_EQ(a.level, b.level);
        ASSERT_EQ(a.origin, b.origin);
    }
}

TEST(SuperVoxelOctree, RefusesANodeBeforeItsParentTwiceOrOutside) {
    const auto v = test::random_volume({16, 16, 16}, common::ScalarType::u8, 1);
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v, 2);
    SuperVoxelOctree<std::int32_t> o(wv.header(), wv.approximation());
    auto message = [&](const common::NodeKey& k) {
        try {
            o.apply(k, k.level < 2 ? wv.node(k) : std::array<std::int32_t, 7>{});
        } catch (const common::FormatError& e) {
            return std::string(e.what());
        }
        return std::string("accepted");
    };
    EXPECT_EQ(message({1, {3, 3, 3}}), "node (1; 3,3,3): its parent has not arrived");
    EXPECT_EQ(message({0, {1, 1, 1}}), "accepted");
    EXPECT_EQ(message({0, {1, 1, 1}}), "node (0; 1,1,1): received twice");
    EXPECT_EQ(message({1, {3, 3, 3}}), "accepted");
    EXPECT_EQ(message({2, {0, 0, 0}}), "node (2; 0,0,0): level outside [0, 2)");
    EXPECT_EQ(o.leaf_count(), 64u + 7 * 2);  // 4³ level-0 cells, two nodes
}

TEST(SuperVoxelOctree, FindStopsAtTheRequestedSide) {
    const auto v = test::random_volume({16, 16, 16}, common::ScalarType::u8, 1);
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v, 2);
    const auto held = test::hold_rate_set(wv, {0, 0, 0}, INFINITY);
    const auto leaf = held.octree.find(5, 6, 7);
    EXPECT_EQ(leaf.level, 2);
    EXPECT_EQ(leaf.origin, (common::Position3{5, 6, 7}));
    EXPECT_FALSE(leaf.split);
    EXPECT_EQ(held.octree.cell(leaf.cell).value, v.value_at(5, 6, 7));
    const auto coarse = held.octree.find(5, 6, 7, 4);
    EXPECT_EQ(coarse.level, 0);
    EXPECT_EQ(coarse.origin, (common::Position3{4, 4, 4}));
    EXPECT_TRUE(coarse.split);
}

}  // namespace
}  // namespace fovea::client
