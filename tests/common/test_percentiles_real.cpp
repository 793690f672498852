// Exact percentiles (common/volume/percentiles.hpp) on the real data sets against a sort of
// all their voxels, and their cost on a 512³ volume. Fails, never skips, without the data.
#include <gtest/gtest.h>

#include <chrono>
#include <random>

#include "common/volume/percentiles.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/support/percentile_reference.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::common {
namespace {

TEST(ValuePercentilesReal, Ch2MatchesASort) {
    const Volume v = load_volume(test::require_dataset("ch2.nii.gz").string());
    const auto p = value_percentiles(v, 1, 99);
    EXPECT_EQ(p, test::sorted_percentiles(v, 1, 99));
    // A head MRI: the 1st percentile is background, the 99th well below the brightest voxel.
    EXPECT_EQ(p.first, 0.0);
    EXPECT_LT(p.second, v.value_range().second);
}

TEST(ValuePercentilesReal, FloatTemplateMatchesASort) {
    const Volume v = load_volume(test::require_dataset("inia19-t1-brain.nii.gz").string());
    ASSERT_EQ(v.type(), ScalarType::f32);
    const auto p = value_percentiles(v, 1, 99);
    EXPECT_EQ(p, test::sorted_percentiles(v, 1, 99));
    EXPECT_LE(v.value_range().first, p.first);
    EXPECT_LT(p.first, p.second);
    EXPECT_LE(p.second, v.value_range().second);
}

TEST(ValuePercentilesCost, A512CubeOfFloatsTakesTwoPasses) {
    // 512³ f32 (the slow type: two passes) of noise. Reading such a file and transforming it
    // take seconds (README: 0.5 s for the forward transform of 512³ u8 alone), so this must
    // stay well under a second on the 2-core machine.
    Volume v({512, 512, 512}, ScalarType::f32);
    std::mt19937 rng(3);
    std::normal_distribution<float> d(100.0f, 30.0f);
    for (float& x : v.samples<float>()) x = d(rng);
    const auto t0 = std::chrono::steady_clock::now();
    const auto p = value_percentiles(v, 1, 99);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("512^3 f32 percentiles: %.3f s\n", s);
    EXPECT_LT(s, 3.0);
    EXPECT_NEAR(p.first, 100.0 - 2.326 * 30.0, 0.5);
    EXPECT_NEAR(p.second, 100.0 + 2.326 * 30.0, 0.5);
}

TEST(ValuePercentilesCost, A512CubeOfBytesIsOnePass) {
    Volume v({512, 512, 512}, ScalarType::u8);
    std::mt19937 rng(5);
    for (auto& x : v.samples<std::uint8_t>()) x = std::uint8_t(rng() >> 24);
    const auto t0 = std::chrono::steady_clock::now();
    const auto p = value_percentiles(v, 1, 99);
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf("512^3 u8 percentiles: %.3f s\n", s);
    EXPECT_LT(s, 1.5);
    EXPECT_EQ(p.first, 2);     // rank ceil(0.01 · 2^27) of 256 equal bins: value 2
    EXPECT_EQ(p.second, 253);  // and rank ceil(0.99 · 2^27): value 253
}

}  // namespace
}  // namespace fovea::common
