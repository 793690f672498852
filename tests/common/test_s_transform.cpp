// The S-transform against the independent test vectors of ../shared/vectors (copied into
// tests/data/), and its round-trip and node properties (DESIGN.md §2).

#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/util/errors.hpp"
#include "common/wavelet/super_voxel_leaves.hpp"
#include "common/wavelet/s_transform.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::common {
namespace {

using nlohmann::json;

json load_vectors() {
    std::ifstream in(test::test_data_dir() / "s-transform-small.json");
    EXPECT_TRUE(in) << "tests/data/s-transform-small.json is missing";
    return json::parse(in);
}

// Arrays in the vectors are nested lists indexed [x][y][z].
Volume volume_from_nested(const json& nested, ScalarType type) {
    const Dims3 dims{static_cast<std::int64_t>(nested.size()),
                     static_cast<std::int64_t>(nested[0].size()),
                     static_cast<std::int64_t>(nested[0][0].size())};
    Volume v(dims, type);
    visit_samples(v, [&](auto& samples) {
        for (std::int64_t x = 0; x < dims[0]; ++x)
            for (std::int64_t y = 0; y < dims[1]; ++y)
                for (std::int64_t z = 0; z < dims[2]; ++z)
                    samples[v.index(x, y, z)] = nested[x][y][z].get<int>();
    });
    return v;
}

int subband_code(const std::string& key) {
    int code = 0;
    for (int axis = 0; axis < 3; ++axis) code |= (key[axis] == 'd' ? 1 : 0) << axis;
    return code;
}

TEST(STransform, ForwardMatchesIndependentVectorsForEverySubband) {
    const json vectors = load_vectors();
    const Volume source = volume_from_nested(vectors["volume"], ScalarType::u8);
    ASSERT_EQ(source.dims(), (Dims3{9, 6, 5}));
    for (const auto& c : vectors["cases"]) {
        const int L = c["levels"];
        const auto wv = WaveletVolume<std::int32_t>::forward(source, L);
        const WaveletLayout& layout = wv.layout();
        ASSERT_EQ(layout.padded(),
                  (Dims3{c["padded_dims"][0], c["padded_dims"][1], c["padded_dims"][2]}));
        const Dims3 n0 = layout.approximation_dims();
        for (std::int64_t x = 0; x < n0[0]; ++x)
            for (std::int64_t y = 0; y < n0[1]; ++y)
                for (std::int64_t z = 0; z < n0[2]; ++z)
                    ASSERT_EQ(wv.approximation()[x + n0[0] * (y + n0[1] * z)],
                              c["approximation"][x][y][z].get<int>())
                        << "L=" << L << " approximation at " << x << "," << y << "," << z;
        int subbands_checked = 0;
        for (const auto& step : c["details"]) {
            const int level = L - step["step"].get<int>();
            const Dims3 n = layout.nodes(level);
            for (const auto& [key, band] : step["subbands"].items()) {
                const int code = subband_code(key);
                ASSERT_EQ(static_cast<std::int64_t>(band.size()), n[0]);
                for (std::int64_t x = 0; x < n[0]; ++x)
                    for (std::int64_t y = 0; y < n[1]; ++y)
                        for (std::int64_t z = 0; z < n[2]; ++z)
                            ASSERT_EQ(wv.node({level, {x, y, z}})[code - 1],
                                      band[x][y][z].get<int>())
                                << "L=" << L << " level " << level << " subband " << key << " at "
                                << x << "," << y << "," << z;
                ++subbands_checked;
            }
        }
        EXPECT_EQ(subbands_checked, 7 * L);
        EXPECT_EQ(wv.inverse(), source) << "L=" << L;
    }
}

TEST(STransform, FoveatedReconstructionsMatchIndependentVectors) {
    const json vectors = load_vectors();
    const Volume source = volume_from_nested(vectors["volume"], ScalarType::u8);
    int cases = 0;
    for (const auto& c : vectors["cases"]) {
        const auto wv = WaveletVolume<std::int32_t>::forward(source, c["levels"]);
        for (const auto& f : c["foveated"]) {
            const Position3 voxel{f["fovea_voxel"][0], f["fovea_voxel"][1], f["fovea_voxel"][2]};
            const auto gamma = fovea_from_voxel(voxel);
            for (int i = 0; i < 3; ++i) ASSERT_DOUBLE_EQ(gamma[i], f["gamma"][i].get<double>());
            FovealScheduler<3> scheduler(volume_level_grid(wv.layout()), gamma, f["rate"]);
            std::vector<ScheduledNode<3>> order;
            while (scheduler.next(order, 1000) > 0) {
            }
            NodeSet<std::int32_t> held;
            for (const auto& n : order)
                held.insert({n.level, n.position}, wv.node({n.level, n.position}));
            const Volume expected = volume_from_nested(f["volume"], ScalarType::u8);
            EXPECT_EQ(reconstruct_volume<std::int32_t>(wv.header(), wv.approximation(), held),
                      expected)
                << "full grid, L=" << c["levels"] << " rate " << f["rate"];
            EXPECT_EQ(SuperVoxelLeaves<std::int32_t>::build(wv.header(), wv.approximation(), held)
                          .rasterize(),
                      expected)
                << "octree, L=" << c["levels"] << " rate " << f["rate"];
            ++cases;
        }
    }
    EXPECT_EQ(cases, 6);
}

TEST(STransform, ZeroDetailsGiveEightChildrenEqualToTheParent) {
    for (std::int32_t parent : {0, 1, -7, 255, 65535, -32768}) {
        const auto children = inverse_node<std::int32_t>(parent, {});
        for (auto c : children) EXPECT_EQ(c, parent);
    }
    for (float parent : {0.f, 1.5f, -3.25f}) {
        for (auto c : inverse_node<float>(parent, {})) EXPECT_EQ(c, parent);
    }
}

TEST(STransform, NodeTransformRoundTripsAndAgreesWithTheGridTransform) {
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> dist(-32768, 65535);
    for (int trial = 0; trial < 200; ++trial) {
        std::array<std::int32_t, 8> block;
        for (auto& v : block) v = dist(rng);
        const auto t = forward_node<std::int32_t>(block);
        std::array<std::int32_t, 7> details;
        std::copy(t.begin() + 1, t.end(), details.begin());
        EXPECT_EQ(inverse_node<std::int32_t>(t[0], details), block);
        // The same block through the grid transform (2×2×2, one level, interleaved layout).
        std::vector<std::int32_t> grid(block.begin(), block.end());
        forward_s_transform<std::int32_t>(grid, {2, 2, 2}, 1, 1);
        for (int o = 0; o < 8; ++o) EXPECT_EQ(grid[o], t[o]);
    }
}

class RoundTrip : public ::testing::TestWithParam<std::tuple<ScalarType, Dims3, int>> {};

TEST_P(RoundTrip, IsLosslessForIntegersAndWithin1e6OfTheRangeForFloats) {
    const auto [type, dims, levels] = GetParam();
    const Volume source = test::random_volume(dims, type, 42);
    const AnyWaveletVolume any = forward_transform(source, levels);
    std::visit(
        [&](const auto& wv) {
            const Volume back = wv.inverse();
            if (type != ScalarType::f32) {
                EXPECT_EQ(back, source);
            } else {
                const auto [lo, hi] = source.value_range();
                const auto a = source.samples<float>();
                const auto b = back.samples<float>();
                double worst = 0;
                for (std::size_t i = 0; i < a.size(); ++i)
                    worst = std::max(worst, double(std::abs(a[i] - b[i])));
                EXPECT_LE(worst, 1e-6 * (hi - lo));
            }
        },
        any);
}

INSTANTIATE_TEST_SUITE_P(TypesAndOddDims, RoundTrip,
                         ::testing::Combine(::testing::Values(ScalarType::u8, ScalarType::u16,
                                                              ScalarType::i16, ScalarType::f32),
                                            ::testing::Values(Dims3{7, 5, 3}, Dims3{33, 17, 9},
                                                              Dims3{16, 16, 16}, Dims3{1, 1, 1},
                                                              Dims3{65, 2, 31}),
                                            ::testing::Values(-1, 0, 1, 3, 6)));

TEST(STransform, BlockwiseTransformAgreesWithTheAxisByAxisReference) {
    for (const Dims3 dims : {Dims3{19, 12, 7}, Dims3{32, 32, 32}, Dims3{5, 40, 3}}) {
        for (int levels : {1, 2, 4}) {
            const Volume source = test::random_volume(dims, ScalarType::i16, 8);
            const auto fast = WaveletVolume<std::int32_t>::forward(source, levels);
            auto grid = padded_grid<std::int32_t>(source, fast.layout());
            forward_s_transform<std::int32_t>(grid, fast.layout().padded(), levels);
            const Dims3 P = fast.layout().padded();
            auto at = [&](std::int64_t x, std::int64_t y, std::int64_t z) {
                return grid[x + P[0] * (y + P[1] * z)];
            };
            for (int level = 0; level < levels; ++level) {
                const Dims3 n = fast.layout().nodes(level);
                const std::int64_t h = fast.layout().block_side(level) / 2;
                for (std::int64_t z = 0; z < n[2]; ++z)
                    for (std::int64_t y = 0; y < n[1]; ++y)
                        for (std::int64_t x = 0; x < n[0]; ++x)
                            for (int code = 1; code < 8; ++code)
                                ASSERT_EQ(
                                    fast.node({level, {x, y, z}})[code - 1],
                                    at((2 * x + (code & 1)) * h, (2 * y + (code >> 1 & 1)) * h,
                                       (2 * z + (code >> 2 & 1)) * h))
                                    << "level " << level << " code " << code;
            }
            const Dims3 n0 = fast.layout().approximation_dims();
            const std::int64_t b = fast.layout().block_side(0);
            for (std::int64_t z = 0; z < n0[2]; ++z)
                for (std::int64_t y = 0; y < n0[1]; ++y)
                    for (std::int64_t x = 0; x < n0[0]; ++x)
                        ASSERT_EQ(fast.approximation()[x + n0[0] * (y + n0[1] * z)],
                                  at(x * b, y * b, z * b));
            // And the reference inverse undoes it.
            inverse_s_transform<std::int32_t>(grid, P, levels);
            EXPECT_EQ(grid, padded_grid<std::int32_t>(source, fast.layout()));
        }
    }
}

TEST(STransform, OneThreadEqualsManyThreads) {
    const Volume source = test::random_volume({67, 45, 38}, ScalarType::i16, 3);
    const auto one = WaveletVolume<std::int32_t>::forward(source, 3, 1);
    for (int threads : {2, 3, 8}) {
        const auto many = WaveletVolume<std::int32_t>::forward(source, 3, threads);
        ASSERT_TRUE(std::equal(one.approximation().begin(), one.approximation().end(),
                               many.approximation().begin()));
        for (int level = 0; level < 3; ++level) {
            ASSERT_TRUE(std::equal(one.details(level).begin(), one.details(level).end(),
                                   many.details(level).begin()))
                << threads << " threads, level " << level;
        }
    }
}

TEST(WaveletLayout, DefaultLevelsIsTheSmallestWithAtMost16CoarseCells) {
    EXPECT_EQ(WaveletLayout::default_levels({16, 3, 1}), 0);
    EXPECT_EQ(WaveletLayout::default_levels({17, 3, 1}), 1);
    EXPECT_EQ(WaveletLayout::default_levels({181, 217, 181}), 4);  // ⌈217/16⌉ = 14
    EXPECT_EQ(WaveletLayout::default_levels({128, 128, 84}), 3);
    EXPECT_EQ(WaveletLayout::default_levels({512, 512, 512}), 5);
    const WaveletLayout layout({181, 217, 181}, 4);
    EXPECT_EQ(layout.padded(), (Dims3{192, 224, 192}));
    EXPECT_EQ(layout.approximation_dims(), (Dims3{12, 14, 12}));
    EXPECT_EQ(layout.visible_nodes(3), (Dims3{91, 109, 91}));
    EXPECT_EQ(layout.nodes(3), (Dims3{96, 112, 96}));
}

TEST(WaveletLayout, RefusesLevelsOutsideTheRange) {
    EXPECT_THROW(WaveletLayout({8, 8, 8}, -1), UsageError);
    EXPECT_THROW(WaveletLayout({8, 8, 8}, max_levels + 1), UsageError);
}

}  // namespace
}  // namespace fovea::common
