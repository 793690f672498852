// Volume, check_dims and Affine (common/volume/volume.hpp).
#include <gtest/gtest.h>

#include <cmath>

#include "common/util/errors.hpp"
#include "common/volume/volume.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::common {
namespace {

/// The FormatError message `f` throws, or "" when it throws nothing.
template <class F>
std::string format_error_of(F&& f) {
    try {
        f();
    } catch (const FormatError& e) {
        return e.what();
    }
    return "";
}

TEST(ScalarType, NamesRoundTripAndSizesAreRight) {
    for (auto t : {ScalarType::u8, ScalarType::u16, ScalarType::i16, ScalarType::f32}) {
        EXPECT_EQ(parse_scalar_type(to_string(t)), t);
    }
    EXPECT_EQ(parse_scalar_type("uint16"), ScalarType::u16);
    EXPECT_EQ(parse_scalar_type("float"), ScalarType::f32);
    EXPECT_EQ(parse_scalar_type("f64"), std::nullopt);
    EXPECT_EQ(bytes_per_sample(ScalarType::u8), 1u);
    EXPECT_EQ(bytes_per_sample(ScalarType::i16), 2u);
    EXPECT_EQ(bytes_per_sample(ScalarType::f32), 4u);
    EXPECT_TRUE(is_integer(ScalarType::u16));
    EXPECT_FALSE(is_integer(ScalarType::f32));
}

TEST(Volume, IndexIsXFastestThenYThenZ) {
    Volume v({7, 5, 3}, ScalarType::u16);
    EXPECT_EQ(v.voxel_count(), 105);
    EXPECT_EQ(v.index(0, 0, 0), 0);
    EXPECT_EQ(v.index(1, 0, 0), 1);
    EXPECT_EQ(v.index(0, 1, 0), 7);
    EXPECT_EQ(v.index(0, 0, 1), 35);
    EXPECT_EQ(v.index(6, 4, 2), 104);
    v.samples<std::uint16_t>()[static_cast<std::size_t>(v.index(3, 2, 1))] = 4242;
    EXPECT_EQ(v.value_at(3, 2, 1), 4242.0);
    EXPECT_EQ(v.bytes().size(), 210u);
}

TEST(Volume, StartsZeroedWithSpacingAndMatchingAffine) {
    Volume v({4, 3, 2}, ScalarType::f32, {0.5, 2, 3});
    EXPECT_EQ(v.value_range(), (std::pair<double, double>{0.0, 0.0}));
    EXPECT_EQ(v.spacing(), (Vec3{0.5, 2, 3}));
    EXPECT_EQ(v.affine(), Affine::from_spacing({0.5, 2, 3}));
}

TEST(Volume, EqualityComparesDimsTypeAndSamplesOnly) {
    const auto a = test::random_volume({5, 4, 3}, ScalarType::i16, 7);
    auto b = test::random_volume({5, 4, 3}, ScalarType::i16, 7);
    b.set_spacing({2, 2, 2});
    EXPECT_EQ(a, b);
    b.samples<std::int16_t>()[0] ^= 1;
    EXPECT_NE(a, b);
    EXPECT_NE(a, test::random_volume({5, 4, 3}, ScalarType::u16, 7));
}

TEST(Volume, ValueRangeFindsSmallestAndLargest) {
    Volume v({3, 1, 1}, ScalarType::i16);
    auto s = v.samples<std::int16_t>();
    s[0] = -5;
    s[1] = 300;
    s[2] = 7;
    EXPECT_EQ(v.value_range(), (std::pair<double, double>{-5.0, 300.0}));
}

TEST(Volume, RejectsNonPositiveOrNonFiniteSpacing) {
    Volume v({2, 2, 2}, ScalarType::u8);
    EXPECT_THROW(v.set_spacing({1, 0, 1}), FormatError);
    EXPECT_THROW(v.set_spacing({1, -1, 1}), FormatError);
    EXPECT_THROW(v.set_spacing({1, 1, std::nan("")}), FormatError);
    EXPECT_THROW(v.set_spacing({INFINITY, 1, 1}), FormatError);
}

TEST(CheckDims, AcceptsTheLimitsThemselves) {
    EXPECT_NO_THROW(check_dims({1, 1, 1}, "t"));
    EXPECT_NO_THROW(check_dims({volume_limits::max_side, 1, 1}, "t"));
    // 2^31 voxels exactly: 2048 x 1024 x 1024.
    EXPECT_NO_THROW(check_dims({2048, 1024, 1024}, "t"));
}

TEST(CheckDims, RejectsZeroNegativeAndTooLongSidesNamingTheAxis) {
    EXPECT_EQ(format_error_of([] {
                  check_dims({0, 5, 5}, "f.nii");
              }),
              "f.nii: dimension x = 0 is outside [1, 16384]");
    EXPECT_EQ(format_error_of([] {
                  check_dims({5, -3, 5}, "f.nii");
              }),
              "f.nii: dimension y = -3 is outside [1, 16384]");
    EXPECT_EQ(format_error_of([] {
                  check_dims({5, 5, std::int64_t{1} << 30}, "f.nii");
              }),
              "f.nii: dimension z = 1073741824 is outside [1, 16384]");
}

TEST(CheckDims, RejectsTooManyVoxelsInAll) {
    const auto message = format_error_of([] { check_dims({2048, 1024, 1025}, "big"); });
    EXPECT_EQ(message, "big: 2048x1024x1025 voxels exceed the limit of 2147483648");
}

TEST(Volume, ConstructorChecksDims) {
    EXPECT_THROW(Volume({0, 1, 1}, ScalarType::u8), FormatError);
    EXPECT_THROW(Volume({16385, 1, 1}, ScalarType::u8), FormatError);
}

TEST(Affine, AppliesRowMajorMatrixWithTranslation) {
    Affine a{{0, -2, 0, 10, 3, 0, 0, -4, 0, 0, 0.5, 1}};
    const Vec3 w = a.apply({1, 2, 3});
    EXPECT_DOUBLE_EQ(w[0], 6);
    EXPECT_DOUBLE_EQ(w[1], -1);
    EXPECT_DOUBLE_EQ(w[2], 2.5);
}

TEST(Affine, InverseUndoesApply) {
    const Affine a{{0.9, -0.2, 0.1, 12, 0.3, 1.1, -0.4, -7, 0.05, 0.2, 2.5, 3}};
    for (const Vec3& p : {Vec3{0, 0, 0}, Vec3{1, 2, 3}, Vec3{-40.5, 17.25, 100}}) {
        const auto back = a.apply_inverse(a.apply(p));
        ASSERT_TRUE(back.has_value());
        for (int i = 0; i < 3; ++i) EXPECT_NEAR((*back)[i], p[i], 1e-9);
    }
    const auto s = Affine::from_spacing({2, 4, 0.5}).apply_inverse({2, 4, 0.5});
    ASSERT_TRUE(s.has_value());
    EXPECT_NEAR((*s)[0], 1, 1e-12);
    EXPECT_NEAR((*s)[1], 1, 1e-12);
    EXPECT_NEAR((*s)[2], 1, 1e-12);
}

TEST(Affine, InverseOfSingularMatrixIsEmpty) {
    const Affine flat{{1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0, 0}};
    EXPECT_FALSE(flat.apply_inverse({1, 1, 1}).has_value());
    const Affine rank2{{1, 2, 3, 0, 2, 4, 6, 0, 0, 0, 1, 0}};
    EXPECT_FALSE(rank2.apply_inverse({0, 0, 0}).has_value());
}

}  // namespace
}  // namespace fovea::common
