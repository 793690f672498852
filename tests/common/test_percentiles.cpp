// Exact percentiles (common/volume/percentiles.hpp) against a brute-force sort, synthetic
// data of every scalar type.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>

#include "common/util/errors.hpp"
#include "common/volume/percentiles.hpp"
#include "tests/support/percentile_reference.hpp"

namespace fovea::common {
namespace {

template <class T, class Gen>
Volume filled(const Dims3& dims, ScalarType type, Gen gen) {
    Volume v(dims, type);
    for (T& s : v.samples<T>()) s = gen();
    return v;
}

TEST(NearestRank, FollowsTheDefinition) {
    EXPECT_EQ(nearest_rank(1, 100), 1);
    EXPECT_EQ(nearest_rank(1, 101), 2);  // ceil(1.01)
    EXPECT_EQ(nearest_rank(99, 100), 99);
    EXPECT_EQ(nearest_rank(99, 101), 100);  // ceil(99.99)
    EXPECT_EQ(nearest_rank(0, 7), 1);
    EXPECT_EQ(nearest_rank(100, 7), 7);
    EXPECT_EQ(nearest_rank(50, 1), 1);
    EXPECT_EQ(nearest_rank(12.5, 8), 1);
    EXPECT_EQ(nearest_rank(12.5, 9), 2);  // ceil(1.125)
}

TEST(ValuePercentiles, IntegerTypesMatchASort) {
    std::mt19937 rng(7);
    const Dims3 dims{37, 23, 19};
    {
        std::uniform_int_distribution<int> d(0, 255);
        const Volume v = filled<std::uint8_t>(dims, ScalarType::u8, [&] { return d(rng); });
        EXPECT_EQ(value_percentiles(v, 1, 99), test::sorted_percentiles(v, 1, 99));
        EXPECT_EQ(value_percentiles(v, 0, 100), v.value_range());
    }
    {
        // Skewed: most voxels dark, as in a head MRI.
        std::geometric_distribution<int> d(0.01);
        const Volume v =
            filled<std::uint16_t>(dims, ScalarType::u16, [&] { return std::min(d(rng), 65535); });
        EXPECT_EQ(value_percentiles(v, 1, 99), test::sorted_percentiles(v, 1, 99));
        EXPECT_EQ(value_percentiles(v, 2.5, 97.5), test::sorted_percentiles(v, 2.5, 97.5));
    }
    {
        std::uniform_int_distribution<int> d(-32768, 32767);
        const Volume v = filled<std::int16_t>(dims, ScalarType::i16, [&] { return d(rng); });
        const auto p = value_percentiles(v, 1, 99);
        EXPECT_EQ(p, test::sorted_percentiles(v, 1, 99));
        EXPECT_LT(p.first, -30000);  // the i16 offset is undone
        EXPECT_EQ(value_percentiles(v, 0, 100), v.value_range());
    }
}

TEST(ValuePercentiles, FloatsMatchASortExactly) {
    std::mt19937 rng(11);
    const Dims3 dims{41, 29, 17};
    // Values that share their key's high 16 bits (the first pass's bucket), negative and
    // positive, and ± zero: the second pass must order them exactly.
    std::normal_distribution<float> wide(0.0f, 1000.0f);
    std::uniform_real_distribution<float> narrow(1.0f, 1.0001f);
    std::uniform_int_distribution<int> pick(0, 3);
    const Volume v = filled<float>(dims, ScalarType::f32, [&] {
        switch (pick(rng)) {
            case 0:
                return wide(rng);
            case 1:
                return narrow(rng);
            case 2:
                return -narrow(rng);
            default:
                return pick(rng) < 2 ? 0.0f : -0.0f;
        }
    });
    for (const auto& [lo, hi] :
         {std::pair{1.0, 99.0}, {0.0, 100.0}, {25.0, 75.0}, {50.0, 50.0}, {0.3, 99.7}}) {
        EXPECT_EQ(value_percentiles(v, lo, hi), test::sorted_percentiles(v, lo, hi))
            << lo << " " << hi;
    }
    // One thread and many give the same answer.
    EXPECT_EQ(value_percentiles(v, 1, 99, 1), value_percentiles(v, 1, 99, 8));
}

TEST(ValuePercentiles, NonFiniteFloatsAreNotCounted) {
    Volume v({10, 10, 1}, ScalarType::f32);
    auto s = v.samples<float>();
    for (int i = 0; i < 100; ++i) s[i] = float(i);  // 0 … 99
    s[3] = std::numeric_limits<float>::quiet_NaN();
    s[50] = std::numeric_limits<float>::infinity();
    s[60] = -std::numeric_limits<float>::infinity();
    // 97 finite values 0..99 without 3, 50, 60: rank ceil(0.97) = 1 → 0, rank ceil(96.03) = 97
    // → the largest, 99.
    EXPECT_EQ(value_percentiles(v, 1, 99), (std::pair{0.0, 99.0}));
    EXPECT_EQ(value_percentiles(v, 1, 99), test::sorted_percentiles(v, 1, 99));
    for (float& x : s) x = std::numeric_limits<float>::quiet_NaN();
    EXPECT_EQ(value_percentiles(v, 1, 99), (std::pair{0.0, 0.0}));
}

TEST(ValuePercentiles, AConstantVolumeGivesItsValueTwice) {
    Volume v({5, 4, 3}, ScalarType::i16);
    for (auto& x : v.samples<std::int16_t>()) x = -7;
    EXPECT_EQ(value_percentiles(v, 1, 99), (std::pair{-7.0, -7.0}));
}

TEST(ValuePercentiles, RefusesPercentilesOutOfOrder) {
    const Volume v({2, 2, 2}, ScalarType::u8);
    EXPECT_THROW(value_percentiles(v, 99, 1), UsageError);
    EXPECT_THROW(value_percentiles(v, -1, 99), UsageError);
    EXPECT_THROW(value_percentiles(v, 1, 101), UsageError);
}

}  // namespace
}  // namespace fovea::common
