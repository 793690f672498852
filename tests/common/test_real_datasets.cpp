// The transform, the octree and the foveal order on the real data sets (fetched by
// scripts/fetch-datasets.sh; these tests fail, never skip, when the data is missing) and on the
// built-in phantoms.

#include <gtest/gtest.h>

#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"
#include "common/wavelet/super_voxel_leaves.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::common {
namespace {

using test::rate_set;

// Round trip, then octree == full grid at rates 1, 2, 4, 8 and exactness at rate ∞.
void check_volume(const Volume& v, const Position3& fovea, int levels = -1) {
    const auto wv = WaveletVolume<std::int32_t>::forward(v, levels);
    EXPECT_EQ(wv.inverse(), v) << v.source() << ": lossless round trip";
    for (double rate : {1.0, 2.0, 4.0, 8.0}) {
        const auto set = rate_set(wv, fovea, rate);
        const Volume octree =
            SuperVoxelLeaves<std::int32_t>::build(wv.header(), wv.approximation(), set).rasterize();
        const Volume full = reconstruct_volume<std::int32_t>(wv.header(), wv.approximation(), set);
        EXPECT_EQ(octree, full) << v.source() << " rate " << rate;
        // The fovea's own voxel is exact once the finest nodes around it are in.
        EXPECT_EQ(octree.value_at(fovea[0], fovea[1], fovea[2]),
                  v.value_at(fovea[0], fovea[1], fovea[2]))
            << v.source() << " rate " << rate;
    }
    const auto all = rate_set(wv, fovea, INFINITY);
    EXPECT_EQ(all.size(), volume_level_grid(wv.layout()).total_nodes());
    EXPECT_EQ(SuperVoxelLeaves<std::int32_t>::build(wv.header(), wv.approximation(), all).rasterize(),
              v)
        << v.source() << " rate infinity";
}

TEST(RealDatasets, Ch2IsTheColin27BrainAndRoundTripsLosslessly) {
    const Volume ch2 = load_volume(test::require_dataset("ch2.nii.gz").string());
    ASSERT_EQ(ch2.dims(), (Dims3{181, 217, 181}));
    EXPECT_EQ(ch2.type(), ScalarType::u8);
    EXPECT_EQ(ch2.spacing(), (Vec3{1, 1, 1}));
    EXPECT_EQ(ch2.value_range(), (std::pair<double, double>{0, 254}));
    check_volume(ch2, {90, 108, 90});
    // Odd levels too: L = 2 and L = 6.
    for (int levels : {2, 6}) {
        EXPECT_EQ(WaveletVolume<std::int32_t>::forward(ch2, levels).inverse(), ch2) << levels;
    }
}

TEST(RealDatasets, Ch2RoundTripsLosslesslyInEveryScalarType) {
    const Volume ch2 = load_volume(test::require_dataset("ch2.nii.gz").string());
    ASSERT_EQ(ch2.type(), ScalarType::u8);
    for (ScalarType type : {ScalarType::u16, ScalarType::i16, ScalarType::f32}) {
        Volume v(ch2.dims(), type, ch2.spacing());
        const auto src = ch2.samples<std::uint8_t>();
        visit_samples(v, [&](auto& dst) {
            using T = typename std::decay_t<decltype(dst)>::value_type;
            for (std::size_t i = 0; i < src.size(); ++i) {
                if constexpr (std::is_same_v<T, std::int16_t>) {
                    dst[i] = static_cast<T>(src[i] * 257 - 32768);
                } else if constexpr (std::is_same_v<T, float>) {
                    dst[i] = static_cast<T>(src[i]) * 0.37f - 11.0f;
                } else {
                    dst[i] = static_cast<T>(src[i] * 257);
                }
            }
        });
        const Volume back =
            std::visit([](const auto& wv) { return wv.inverse(); }, forward_transform(v));
        if (type == ScalarType::f32) {
            const auto [lo, hi] = v.value_range();
            const auto a = v.samples<float>();
            const auto b = back.samples<float>();
            double worst = 0;
            for (std::size_t i = 0; i < a.size(); ++i)
                worst = std::max(worst, double(std::abs(a[i] - b[i])));
            EXPECT_LE(worst, 1e-6 * (hi - lo));
        } else {
            EXPECT_EQ(back, v) << to_string(type);
        }
    }
}

TEST(RealDatasets, BrainsmallIsVolPacksSampleAndRoundTripsLosslessly) {
    const Volume brain = load_volume(test::require_dataset("brainsmall.den").string());
    ASSERT_EQ(brain.dims(), (Dims3{128, 128, 84}));
    EXPECT_EQ(brain.type(), ScalarType::u8);
    check_volume(brain, {64, 70, 40});
}

TEST(RealDatasets, PhantomsRoundTripLosslessly) {
    check_volume(make_phantom(parse_phantom_spec("phantom:shepp-logan:64")), {32, 40, 20});
    check_volume(make_phantom(parse_phantom_spec("phantom:marschner-lobb:41x37x29")), {0, 36, 14});
}

}  // namespace
}  // namespace fovea::common
