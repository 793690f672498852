// Naming a fovea: voxel indices, world millimetres, and refusals (DESIGN.md §3).

#include <gtest/gtest.h>

#include "common/foveal/fovea.hpp"
#include "common/util/errors.hpp"

namespace fovea::common {
namespace {

std::string usage_error(auto&& f) {
    try {
        f();
    } catch (const UsageError& e) {
        return e.what();
    }
    return "no error";
}

TEST(Fovea, VoxelCentreIsIndexPlusHalf) {
    EXPECT_EQ(fovea_from_voxel({2, 3, 1}), (FoveaPoint<3>{2.5, 3.5, 1.5}));
}

TEST(Fovea, ParsesVoxelsAndVectors) {
    EXPECT_EQ(parse_voxel("90,108,90", "--fovea"), (Position3{90, 108, 90}));
    EXPECT_EQ(parse_vec3("-1.5,2,3e1", "--fovea-mm"), (Vec3{-1.5, 2, 30}));
}

TEST(Fovea, RefusesMalformedText) {
    EXPECT_EQ(usage_error([] { parse_voxel("1,2", "--fovea"); }),
              "--fovea '1,2': expected three voxel indices i,j,k");
    EXPECT_EQ(usage_error([] { parse_voxel("1,x,2", "--fovea"); }),
              "--fovea '1,x,2': 'x' is not an integer voxel index");
    EXPECT_EQ(usage_error([] { parse_voxel("1,2.5,2", "--fovea"); }),
              "--fovea '1,2.5,2': '2.5' is not an integer voxel index");
    EXPECT_EQ(usage_error([] { parse_vec3("1,2,nan", "--fovea-mm"); }),
              "--fovea-mm '1,2,nan': 'nan' is not a number");
}

TEST(Fovea, RefusesAFoveaOutsideTheVolume) {
    EXPECT_EQ(usage_error([] {
                  checked_voxel({181, 0, 0}, {181, 217, 181}, "--fovea");
              }),
              "--fovea 181,0,0 is outside the volume (dims 181x217x181)");
    EXPECT_NO_THROW(checked_voxel({180, 216, 180}, {181, 217, 181}, "--fovea"));
    EXPECT_THROW(checked_voxel({-1, 0, 0}, {4, 4, 4}, "--fovea"), UsageError);
}

TEST(Fovea, WorldMillimetresMapThroughTheAffineToTheNearestVoxel) {
    // ch2's affine: 1 mm voxels, origin at (-90, -126, -72).
    Affine a{{1, 0, 0, -90, 0, 1, 0, -126, 0, 0, 1, -72}};
    EXPECT_EQ(voxel_from_world({0, 0, 0}, a, {181, 217, 181}, "--fovea-mm"),
              (Position3{90, 126, 72}));
    EXPECT_EQ(voxel_from_world({0.4, -0.4, 10.6}, a, {181, 217, 181}, "--fovea-mm"),
              (Position3{90, 126, 83}));
    EXPECT_THROW(voxel_from_world({100, 0, 0}, a, {181, 217, 181}, "--fovea-mm"), UsageError);
    try {
        voxel_from_world({100, 0.5, 0}, a, {181, 217, 181}, "--fovea-mm");
    } catch (const UsageError& e) {
        // Numbers as a user writes them, and the dims beside them.
        EXPECT_STREQ(e.what(),
                     "--fovea-mm 100,0.5,0 mm maps to voxel index 190.00,126.50,72.00, outside "
                     "the volume (dims 181x217x181)");
    }
    // An oblique affine round-trips through apply / apply_inverse.
    Affine oblique{{0, 2, 0, 5, -1.5, 0, 0, 7, 0, 0.5, 3, -2}};
    const Vec3 w = oblique.apply({3, 4, 5});
    EXPECT_EQ(voxel_from_world(w, oblique, {10, 10, 10}, "--fovea-mm"), (Position3{3, 4, 5}));
}

TEST(Fovea, LevelGridOfAVolumeUsesVisibleNodesAndBlockSides) {
    const auto grid = volume_level_grid(WaveletLayout({181, 217, 181}, 4));
    ASSERT_EQ(grid.levels(), 4);
    EXPECT_EQ(grid.counts[0], (Dims3{12, 14, 12}));
    EXPECT_EQ(grid.counts[3], (Dims3{91, 109, 91}));
    EXPECT_EQ(grid.block_side[0], 16.0);
    EXPECT_EQ(grid.block_side[3], 2.0);
}

}  // namespace
}  // namespace fovea::common
