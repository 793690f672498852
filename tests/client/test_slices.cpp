// Slices through the fovea (client/render/slices.hpp): the world-frame orientation table, a
// file stored flipped shows its twin's slices, square millimetres, and the octree's slice is
// the straightforward one — the foveated volume rasterized, then sampled — byte for byte.

#include <gtest/gtest.h>

#include "client/render/slices.hpp"
#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/phantom.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client {
namespace {

using common::Affine;

TEST(Slices, TheOrientationTableUnderTheIdentityAffine) {
    const Affine identity;
    // Radiological: screen right is the patient's left, −x.
    EXPECT_EQ(slice_axes(identity, SlicePlane::axial, SliceConvention::radiological),
              (SliceAxes{0, true, 1, false, 2}));
    EXPECT_EQ(slice_axes(identity, SlicePlane::axial, SliceConvention::neurological),
              (SliceAxes{0, false, 1, false, 2}));
    EXPECT_EQ(slice_axes(identity, SlicePlane::coronal, SliceConvention::radiological),
              (SliceAxes{0, true, 2, false, 1}));
    // Sagittal: anterior on the left, so right is posterior (−y), whatever the convention.
    EXPECT_EQ(slice_axes(identity, SlicePlane::sagittal, SliceConvention::neurological),
              (SliceAxes{1, true, 2, false, 0}));
}

TEST(Slices, APermutedAffinePicksTheAxisThatPointsThatWay) {
    // Index x runs superior, y anterior, z left (−x world): a sagittally stored file.
    Affine a;
    a.m = {0, 0, -1, 0, 0, 1, 0, 0, 1, 0, 0, 0};
    const SliceAxes axial = slice_axes(a, SlicePlane::axial, SliceConvention::radiological);
    EXPECT_EQ(axial, (SliceAxes{2, false, 1, false, 0}));  // right = −x world = +z index
}

/// A volume with distinct values along every axis, and its twin stored with x reversed.
struct Twins {
    common::Volume plain, flipped;
    Affine plain_affine, flipped_affine;
};

Twins twins() {
    const common::Dims3 d{9, 7, 5};
    Twins t{common::Volume(d, common::ScalarType::u8), common::Volume(d, common::ScalarType::u8),
            {}, {}};
    for (std::int64_t z = 0; z < d[2]; ++z) {
        for (std::int64_t y = 0; y < d[1]; ++y) {
            for (std::int64_t x = 0; x < d[0]; ++x) {
                const auto v = static_cast<std::uint8_t>(x * 20 + y * 3 + z * 50 % 7);
                t.plain.samples<std::uint8_t>()[t.plain.index(x, y, z)] = v;
                t.flipped.samples<std::uint8_t>()[t.flipped.index(d[0] - 1 - x, y, z)] = v;
            }
        }
    }
    t.flipped_affine.m = {-1, 0, 0, double(d[0] - 1), 0, 1, 0, 0, 0, 0, 1, 0};
    return t;
}

TEST(Slices, AFileStoredFlippedShowsItsTwinsSlices) {
    const Twins t = twins();
    const TfRange range{0, 255};
    for (const SlicePlane plane : {SlicePlane::axial, SlicePlane::coronal, SlicePlane::sagittal}) {
        for (const auto convention : {SliceConvention::radiological, SliceConvention::neurological}) {
            // The same world point: voxel (2, 3, 1) of the plain file is (6, 3, 1) of the twin.
            const auto a = slice_sampling(t.plain.dims(), {1, 1, 1}, t.plain_affine, plane,
                                          convention, {2, 3, 1});
            const auto b = slice_sampling(t.flipped.dims(), {1, 1, 1}, t.flipped_affine, plane,
                                          convention, {6, 3, 1});
            EXPECT_EQ(slice_of_volume(t.plain, a, range), slice_of_volume(t.flipped, b, range))
                << to_string(plane);
        }
    }
    // And radiological is neurological mirrored left to right.
    const auto r = slice_of_volume(
        t.plain,
        slice_sampling(t.plain.dims(), {1, 1, 1}, {}, SlicePlane::axial,
                       SliceConvention::radiological, {2, 3, 1}),
        range);
    const auto n = slice_of_volume(
        t.plain,
        slice_sampling(t.plain.dims(), {1, 1, 1}, {}, SlicePlane::axial,
                       SliceConvention::neurological, {2, 3, 1}),
        range);
    ASSERT_EQ(r.width, 9);
    for (int row = 0; row < r.height; ++row) {
        for (int c = 0; c < r.width; ++c) {
            EXPECT_EQ(r.gray[row * r.width + c], n.gray[row * n.width + (r.width - 1 - c)]);
        }
    }
    // Row 0 is the top: anterior (the highest y) in an axial slice.
    EXPECT_EQ(n.gray[0], slice_gray(t.plain.value_at(0, 6, 1), range));
}

TEST(Slices, PixelsAreSquareInMillimetres) {
    const auto s = slice_sampling({10, 20, 5}, {1, 1, 3}, Affine::from_spacing({1, 1, 3}),
                                  SlicePlane::coronal, SliceConvention::radiological, {0, 4, 0});
    EXPECT_EQ(s.width, 10);
    EXPECT_EQ(s.height, 15);
    EXPECT_EQ(s.voxel(0, 0), (common::Position3{9, 4, 4}));  // right reversed, top = highest z
    EXPECT_EQ(s.voxel(9, 14), (common::Position3{0, 4, 0}));
}

// pixel_of is voxel()'s inverse: every voxel of every plane, under a flipped and permuted
// affine and a stretched axis, lands in a pixel that shows it.
TEST(Slices, PixelOfFindsThePixelThatShowsTheVoxel) {
    Affine a;
    a.m = {0, 0, -3, 10, -1, 0, 0, 5, 0, 1, 0, -2};  // i → −y, j → +z, k → −x (3 mm)
    const common::Dims3 dims{6, 7, 5};
    for (const auto plane : {SlicePlane::axial, SlicePlane::coronal, SlicePlane::sagittal}) {
        for (const auto conv : {SliceConvention::radiological, SliceConvention::neurological}) {
            const auto s = slice_sampling(dims, {1, 1, 3}, a, plane, conv, {2, 3, 1});
            for (std::int64_t i = 0; i < dims[0]; ++i)
                for (std::int64_t j = 0; j < dims[1]; ++j)
                    for (std::int64_t k = 0; k < dims[2]; ++k) {
                        common::Position3 v{i, j, k};
                        v[s.axes.normal_axis] = s.through;
                        const auto p = s.pixel_of(v);
                        ASSERT_GE(p[0], 0);
                        ASSERT_LT(p[0], s.width);
                        ASSERT_GE(p[1], 0);
                        ASSERT_LT(p[1], s.height);
                        EXPECT_EQ(s.voxel(int(p[0]), int(p[1])), v) << to_string(plane);
                    }
        }
    }
}

TEST(Slices, WindowLevelGrayIsRoundedAndClamped) {
    EXPECT_EQ(slice_gray(-5, {0, 100}), 0);
    EXPECT_EQ(slice_gray(50, {0, 100}), 128);  // 127.5 rounds up
    EXPECT_EQ(slice_gray(100, {0, 100}), 255);
    EXPECT_EQ(slice_gray(1e9, {0, 100}), 255);
    EXPECT_EQ(slice_gray(std::nan(""), {0, 100}), 0);
}

TEST(Slices, TheOctreesSliceIsTheRasterizedVolumesSliceByteForByte) {
    const common::Volume v =
        common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:48"));
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const std::vector<std::int32_t> approximation(wv.approximation().begin(),
                                                  wv.approximation().end());
    SuperVoxelOctree<std::int32_t> octree(wv.header(), approximation);
    const common::Position3 fovea{30, 20, 25};
    common::FovealScheduler<3> s(common::volume_level_grid(wv.layout()),
                                 common::fovea_from_voxel(fovea), 6);  // a foveated rate-6 set
    std::vector<common::ScheduledNode<3>> order;
    while (s.next(order, 1 << 16) > 0) {
    }
    for (const auto& n : order) octree.apply({n.level, n.position}, wv.node({n.level, n.position}));
    const common::Volume held = octree.rasterize();
    ASSERT_NE(held, v);  // foveated: coarse away from the fovea
    for (const SlicePlane plane : {SlicePlane::axial, SlicePlane::coronal, SlicePlane::sagittal}) {
        const auto sampling = slice_sampling(v.dims(), v.spacing(), wv.header().affine, plane,
                                             SliceConvention::radiological, fovea);
        for (const TfRange range : {TfRange{0, 255}, TfRange{40, 120}}) {
            EXPECT_EQ(render_slice(octree, sampling, range), slice_of_volume(held, sampling, range))
                << to_string(plane);
        }
    }
}

}  // namespace
}  // namespace fovea::client
