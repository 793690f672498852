// View geometry (issue 4, normative), emphasis parsing and the post filter.

#include <gtest/gtest.h>

#include <cmath>

#include "client/render/thick_ray_renderer.hpp"
#include "common/util/errors.hpp"
#include "tests/client/render_fixtures.hpp"

namespace fovea::client {
namespace {

using common::Vec3;

TEST(View, RightIsViewCrossUp) {
    for (ViewAxis v : {ViewAxis::pos_x, ViewAxis::neg_x, ViewAxis::pos_y, ViewAxis::neg_y,
                       ViewAxis::pos_z, ViewAxis::neg_z}) {
        const ViewFrame f = view_frame(v);
        Vec3 view{}, up{}, right{};
        view[f.axis] = f.sign;
        up[f.up_axis] = 1;
        right[f.right_axis] = f.right_sign;
        const Vec3 cross{view[1] * up[2] - view[2] * up[1], view[2] * up[0] - view[0] * up[2],
                         view[0] * up[1] - view[1] * up[0]};
        EXPECT_EQ(cross, right) << to_string(v);
        EXPECT_EQ(f.up_axis, f.axis == 2 ? 1 : 2) << to_string(v);
        EXPECT_EQ(parse_view(to_string(v)), v);
    }
    EXPECT_THROW(parse_view("x+"), common::UsageError);
}

TEST(View, ImageKeepsThePhysicalAspectRatio) {
    const ViewGeometry g({100, 50, 40}, {1, 2, 1}, ViewAxis::pos_x, 0);  // right y, up z
    EXPECT_EQ(g.width(), 50);   // 50 columns × 2 mm = 100 mm, the longer side
    EXPECT_EQ(g.height(), 20);  // 40 mm
    const ViewGeometry sized({100, 50, 40}, {1, 2, 1}, ViewAxis::pos_x, 512);
    EXPECT_EQ(sized.width(), 512);
    EXPECT_EQ(sized.height(), 205);
    const ViewGeometry z({64, 32, 16}, {1, 1, 1}, ViewAxis::neg_z, 0);  // right +x, up +y
    EXPECT_EQ(z.width(), 64);
    EXPECT_EQ(z.height(), 32);
}

TEST(View, RowZeroIsTheTopAndRightFollowsTheView) {
    // +x: right = −y, so pixel column 0 is the largest y; row 0 is the largest z.
    const ViewGeometry g({10, 20, 30}, {1, 1, 1}, ViewAxis::pos_x, 0);
    EXPECT_EQ(g.column_of_pixel(0, 0), (std::pair<std::int64_t, std::int64_t>{19, 29}));
    EXPECT_EQ(g.column_of_pixel(19, 29), (std::pair<std::int64_t, std::int64_t>{0, 0}));
    // −x: right = +y.
    const ViewGeometry n({10, 20, 30}, {1, 1, 1}, ViewAxis::neg_x, 0);
    EXPECT_EQ(n.column_of_pixel(0, 0), (std::pair<std::int64_t, std::int64_t>{0, 29}));
}

TEST(View, ABrightCornerShowsWhereTheGeometrySays) {
    // One bright 4³ block at high x, low y, high z of a dark 16³ volume.
    common::Volume v({16, 16, 16}, common::ScalarType::u8);
    for (int z = 12; z < 16; ++z)
        for (int y = 0; y < 4; ++y)
            for (int x = 12; x < 16; ++x) v.samples<std::uint8_t>()[v.index(x, y, z)] = 255;
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v, 2);
    const auto held = test::hold_rate_set(wv, {8, 8, 8}, INFINITY);
    const BakedTransferFunction tf(
        TransferFunction("white", {{0, 1, 1, 1}, {255, 1, 1, 1}}, {{0, 0}, {255, 0.9}}, 1), 0, 255,
        true);
    auto bright = [&](ViewAxis view, int x, int y) {
        RenderSettings s;
        s.index_view = view;
        const Image img =
            render_thick_rays(held.octree, tf, s, common::fovea_from_voxel({8, 8, 8}));
        return img.pixel(x, y)[0] > 0.5f;
    };
    // +x: right = −y, so low y is on the right; high z at the top.
    EXPECT_TRUE(bright(ViewAxis::pos_x, 14, 1));
    EXPECT_FALSE(bright(ViewAxis::pos_x, 1, 1));
    // −x: right = +y: low y on the left.
    EXPECT_TRUE(bright(ViewAxis::neg_x, 1, 1));
    // +z (up +y, right −x): high x on the left, low y at the bottom.
    EXPECT_TRUE(bright(ViewAxis::pos_z, 1, 14));
    EXPECT_FALSE(bright(ViewAxis::pos_z, 14, 1));
    // +y (up +z, right +x): high x on the right, high z at the top.
    EXPECT_TRUE(bright(ViewAxis::pos_y, 14, 1));
}

TEST(Emphasis, ParsesItemsAndRefusesNonsense) {
    const Emphasis e = parse_emphasis("gain=3,radius=15,translucent=0.2,cutaway=10");
    EXPECT_TRUE(e.enabled);
    EXPECT_EQ(e.gain, 3);
    EXPECT_EQ(e.radius_mm, 15);
    EXPECT_TRUE(e.translucent);
    EXPECT_EQ(e.occluder_factor, 0.2);
    EXPECT_TRUE(e.cutaway);
    EXPECT_EQ(e.cutaway_radius_mm, 10);
    EXPECT_FALSE(parse_emphasis("off").any());
    EXPECT_TRUE(parse_emphasis("on").enabled);
    EXPECT_THROW(parse_emphasis("gain=-1"), common::UsageError);
    EXPECT_THROW(parse_emphasis("radius=0"), common::UsageError);
    EXPECT_THROW(parse_emphasis("sparkle"), common::UsageError);
    EXPECT_THROW(parse_emphasis("gain=x"), common::UsageError);
}

TEST(Emphasis, WeightIsGainAtTheFoveaAndOneFarAway) {
    Emphasis e;
    e.enabled = true;
    e.gain = 5;
    e.radius_mm = 2;
    const ViewFrame f = view_frame(ViewAxis::pos_x);
    const common::FoveaPoint<3> g{10.5, 10.5, 10.5};
    EXPECT_NEAR(emphasis_weight(e, f, {1, 1, 1}, g, {10, 10, 10}, 1), 5.0, 1e-12);
    EXPECT_NEAR(emphasis_weight(e, f, {1, 1, 1}, g, {40, 10, 10}, 1), 1.0, 1e-12);
    Emphasis cut;
    cut.cutaway = true;
    cut.cutaway_radius_mm = 3;
    EXPECT_EQ(emphasis_weight(cut, f, {1, 1, 1}, g, {2, 10, 10}, 1), 0.0);   // in front, on axis
    EXPECT_EQ(emphasis_weight(cut, f, {1, 1, 1}, g, {20, 10, 10}, 1), 1.0);  // behind
    EXPECT_EQ(emphasis_weight(cut, f, {1, 1, 1}, g, {2, 20, 10}, 1), 1.0);   // off axis
}

TEST(PostFilter, LeavesFineColumnsAloneAndSmoothsCoarseOnes) {
    ColumnImage c(8, 8);
    for (std::int64_t u = 0; u < 8; ++u)
        for (std::int64_t r = 0; r < 8; ++r) {
            c.near[c.index(r, u)] = {r % 2 ? 1.0 : 0.0, 0, 0, 0};
            c.finest[c.index(r, u)] = u < 4 ? 1 : 4;
        }
    const ViewGeometry g({8, 8, 8}, {1, 1, 1}, ViewAxis::neg_z, 0);  // right +x, up +y
    RenderSettings s;
    s.index_view = ViewAxis::neg_z;
    s.post_filter = true;
    const Image filtered = finish_image(c, g, s);
    s.post_filter = false;
    const Image plain = finish_image(c, g, s);
    // Rows with up index < 4 (bottom half of the image) are untouched; the top half is blurred.
    for (int x = 0; x < 8; ++x) {
        EXPECT_EQ(filtered.pixel(x, 7)[0], plain.pixel(x, 7)[0]);
        EXPECT_GT(filtered.pixel(x, 1)[0], 0.2f);
        EXPECT_LT(filtered.pixel(x, 1)[0], 0.8f);
    }
}

}  // namespace
}  // namespace fovea::client
