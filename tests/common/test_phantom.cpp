// Built-in phantoms and their specs (common/volume/phantom.hpp).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include "common/util/errors.hpp"
#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"

namespace fovea::common {
namespace {

/// The UsageError message parsing `spec` throws, or "" when it parses.
std::string usage_error_of(const std::string& spec) {
    try {
        parse_phantom_spec(spec);
    } catch (const UsageError& e) {
        return e.what();
    }
    return "";
}

TEST(PhantomSpec, RecognisesThePrefixOnly) {
    EXPECT_TRUE(is_phantom_spec("phantom:shepp-logan:64"));
    EXPECT_TRUE(is_phantom_spec("phantom:"));
    EXPECT_FALSE(is_phantom_spec("shepp-logan:64"));
    EXPECT_FALSE(is_phantom_spec("datasets/ch2.nii.gz"));
}

TEST(PhantomSpec, ParsesACubeSize) {
    const auto spec = parse_phantom_spec("phantom:shepp-logan:64");
    EXPECT_EQ(spec.kind, PhantomKind::shepp_logan);
    EXPECT_EQ(spec.dims, (Dims3{64, 64, 64}));
}

TEST(PhantomSpec, ParsesThreeSidesInXYZOrder) {
    const auto spec = parse_phantom_spec("phantom:marschner-lobb:7x5x3");
    EXPECT_EQ(spec.kind, PhantomKind::marschner_lobb);
    EXPECT_EQ(spec.dims, (Dims3{7, 5, 3}));
    EXPECT_EQ(parse_phantom_spec("phantom:shepp-logan:1").dims, (Dims3{1, 1, 1}));
    EXPECT_EQ(parse_phantom_spec("phantom:shepp-logan:2048x1024x1024").dims,
              (Dims3{2048, 1024, 1024}));
}

TEST(PhantomSpec, RejectsBadSpecsNamingTheSpecAndThePart) {
    EXPECT_EQ(usage_error_of("shepp-logan:64"),
              "shepp-logan:64: a phantom spec starts with 'phantom:'");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan"),
              "phantom:shepp-logan: expected phantom:NAME:SIZE, e.g. phantom:shepp-logan:128");
    EXPECT_EQ(usage_error_of("phantom:foo:64"),
              "phantom:foo:64: unknown phantom 'foo', expected shepp-logan or marschner-lobb "
              "(NAME)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:0"),
              "phantom:shepp-logan:0: size 0 is outside [1, 2048] (SIZE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:2049"),
              "phantom:shepp-logan:2049: size 2049 is outside [1, 2048] (SIZE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:99999999999999999999"),
              "phantom:shepp-logan:99999999999999999999: size 99999999999999999999 is outside "
              "[1, 2048] (SIZE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:abc"),
              "phantom:shepp-logan:abc: size 'abc' is not a whole number (SIZE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:-4"),
              "phantom:shepp-logan:-4: size '-4' is not a whole number (SIZE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:+4"),
              "phantom:shepp-logan:+4: size '+4' is not a whole number (SIZE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:64q"),
              "phantom:shepp-logan:64q: size '64q' is not a whole number (SIZE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:"),
              "phantom:shepp-logan:: size '' is not a whole number (SIZE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:64x"),
              "phantom:shepp-logan:64x: size '64x' is neither N nor NxMxK (SIZE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:64x64x"),
              "phantom:shepp-logan:64x64x: size '' is not a whole number (SIZE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:4x4x4x4"),
              "phantom:shepp-logan:4x4x4x4: size '4x4x4x4' is neither N nor NxMxK (SIZE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:2048"),
              "phantom:shepp-logan:2048: size 2048 has more than 2147483648 voxels (SIZE)");
}

TEST(PhantomSpec, TakesAnOptionalU8OrU16Type) {
    EXPECT_EQ(parse_phantom_spec("phantom:shepp-logan:64").type, ScalarType::u8);
    EXPECT_EQ(parse_phantom_spec("phantom:shepp-logan:64:u8").type, ScalarType::u8);
    const auto spec = parse_phantom_spec("phantom:marschner-lobb:7x5x3:u16");
    EXPECT_EQ(spec.type, ScalarType::u16);
    EXPECT_EQ(spec.dims, (Dims3{7, 5, 3}));
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:64:f32"),
              "phantom:shepp-logan:64:f32: type 'f32' is neither u8 nor u16 (TYPE)");
    EXPECT_EQ(usage_error_of("phantom:shepp-logan:64:"),
              "phantom:shepp-logan:64:: type '' is neither u8 nor u16 (TYPE)");
}

TEST(SheppLogan, DensitiesAtKnownPoints) {
    // Brain (a + b), skull (a only), outside, and the centres of ellipsoids c, e and j.
    EXPECT_DOUBLE_EQ(shepp_logan_density(0, 0, 0), 1.02);
    EXPECT_DOUBLE_EQ(shepp_logan_density(0, 0, 0.89), 2.0);
    EXPECT_DOUBLE_EQ(shepp_logan_density(0.95, 0, 0), 0.0);
    EXPECT_DOUBLE_EQ(shepp_logan_density(0, 0, -0.95), 0.0);
    EXPECT_DOUBLE_EQ(shepp_logan_density(-0.22, 0, -0.25), 2.0 - 0.98 - 0.02);
    EXPECT_DOUBLE_EQ(shepp_logan_density(0, 0.35, -0.25), 2.0 - 0.98 + 0.02);
    EXPECT_DOUBLE_EQ(shepp_logan_density(0, 0.1, 0.625), 2.0 - 0.98 - 0.02);
}

TEST(SheppLogan, RotationTurnsEllipsoidCAboutZ) {
    // Ellipsoid c (semi-axes 0.41 x 0.16, turned 108 degrees) reaches far along its long
    // axis, direction (cos 108, sin 108), but not along the x axis.
    const double cx = -0.22, cz = -0.25, r = 0.35;
    const double c108 = std::cos(108.0 * std::numbers::pi / 180.0),
                 s108 = std::sin(108.0 * std::numbers::pi / 180.0);
    EXPECT_DOUBLE_EQ(shepp_logan_density(cx + r * c108, r * s108, cz), 1.0);
    EXPECT_DOUBLE_EQ(shepp_logan_density(cx - 0.2, 0, cz), 1.02);
}

TEST(MarschnerLobb, DensitiesAtKnownPoints) {
    // r = 0 and r = 1 both give rho_r = 1; z = -1, 0, 1 give sin = -1, 0, 1.
    EXPECT_NEAR(marschner_lobb_density(0, 0, 0), 0.6, 1e-12);
    EXPECT_NEAR(marschner_lobb_density(0, 0, 1), 0.2, 1e-12);
    EXPECT_NEAR(marschner_lobb_density(0, 0, -1), 1.0, 1e-12);
    EXPECT_NEAR(marschner_lobb_density(1, 0, 0), 0.6, 1e-12);
    EXPECT_NEAR(marschner_lobb_density(0, -1, 0), 0.6, 1e-12);
    // cos(pi r / 2) = 1/12 makes rho_r = cos(pi) = -1.
    const double r = 2.0 / std::numbers::pi * std::acos(1.0 / 12.0);
    EXPECT_NEAR(marschner_lobb_density(r, 0, 0), 0.4, 1e-12);
}

TEST(MakePhantom, HasTheSpecsDimsAndU8Type) {
    const auto v = make_phantom(parse_phantom_spec("phantom:marschner-lobb:7x5x3"));
    EXPECT_EQ(v.dims(), (Dims3{7, 5, 3}));
    EXPECT_EQ(v.type(), ScalarType::u8);
    EXPECT_EQ(v.spacing(), (Vec3{1, 1, 1}));
    EXPECT_EQ(v.source(), "phantom:marschner-lobb:7x5x3");
}

TEST(MakePhantom, ScalesTheLargestSampleTo255) {
    for (const char* spec : {"phantom:shepp-logan:33", "phantom:marschner-lobb:24x20x16"}) {
        const auto v = make_phantom(parse_phantom_spec(spec));
        EXPECT_EQ(v.value_range().second, 255.0) << spec;
    }
}

TEST(MakePhantom, U16ScalesTheSameDensitiesTo65535) {
    const auto narrow = make_phantom(parse_phantom_spec("phantom:marschner-lobb:9x8x10"));
    const auto wide = make_phantom(parse_phantom_spec("phantom:marschner-lobb:9x8x10:u16"));
    ASSERT_EQ(wide.type(), ScalarType::u16);
    EXPECT_EQ(wide.source(), "phantom:marschner-lobb:9x8x10:u16");
    EXPECT_EQ(wide.value_range().second, 65535.0);
    // Both round the same v / max v, so the u16 sample over 257 is within half a u8 step.
    for (std::int64_t z = 0; z < 10; ++z) {
        for (std::int64_t y = 0; y < 8; ++y) {
            for (std::int64_t x = 0; x < 9; ++x) {
                EXPECT_NEAR(wide.value_at(x, y, z) / 257.0, narrow.value_at(x, y, z), 0.5 + 1e-9);
            }
        }
    }
}

TEST(MakePhantom, SheppLoganIsZeroOutsideTheHeadAndBrainAtTheCentre) {
    const auto v = make_phantom(parse_phantom_spec("phantom:shepp-logan:65"));
    // Corners and face centres lie outside the outer ellipsoid.
    for (std::int64_t z : {0, 64}) {
        for (std::int64_t y : {0, 64}) {
            for (std::int64_t x : {0, 64}) EXPECT_EQ(v.value_at(x, y, z), 0.0);
        }
    }
    EXPECT_EQ(v.value_at(0, 32, 32), 0.0);
    EXPECT_EQ(v.value_at(32, 32, 0), 0.0);
    // Voxel 32 of 65 is the centre, brain 1.02 against the skull's 2.0.
    EXPECT_EQ(v.value_at(32, 32, 32), std::round(255 * 1.02 / 2.0));
}

TEST(MakePhantom, SamplesAtVoxelCentresOverMinusOneToOne) {
    const auto v = make_phantom(parse_phantom_spec("phantom:marschner-lobb:9x8x10"));
    double max_v = 0;
    for (std::int64_t z = 0; z < 10; ++z) {
        for (std::int64_t y = 0; y < 8; ++y) {
            for (std::int64_t x = 0; x < 9; ++x) {
                max_v = std::max(
                    max_v, marschner_lobb_density(-1 + (x + 0.5) * 2 / 9, -1 + (y + 0.5) * 2 / 8,
                                                  -1 + (z + 0.5) * 2 / 10));
            }
        }
    }
    const double expected = std::round(
        255 * marschner_lobb_density(-1 + 2.5 * 2 / 9, -1 + 5.5 * 2 / 8, -1 + 7.5 * 2 / 10) /
        max_v);
    EXPECT_EQ(v.value_at(2, 5, 7), expected);
}

TEST(MakePhantom, OneThreadGivesTheSameVolumeAsMany) {
    const auto spec = parse_phantom_spec("phantom:shepp-logan:40x36x30");
    const auto many = make_phantom(spec);
    ::setenv("FOVEA_THREADS", "1", 1);
    const auto one = make_phantom(spec);
    ::unsetenv("FOVEA_THREADS");
    EXPECT_EQ(one, many);
}

TEST(MakePhantom, LoadVolumeAcceptsPhantomSpecs) {
    const auto v = load_volume("phantom:shepp-logan:16x8x4");
    EXPECT_EQ(v.dims(), (Dims3{16, 8, 4}));
    EXPECT_THROW(load_volume("phantom:nothing:16"), UsageError);
}

}  // namespace
}  // namespace fovea::common
