// Label volumes through every renderer: full-resolution leaves in their label's colour, never
// blended; coarse super-voxels (the mean of the labels beneath) grey, the same in the octree
// renderers and the references that invert the transform.

#include <gtest/gtest.h>

#include <cmath>
#include <set>
#include <tuple>

#include "common/volume/volume.hpp"
#include "tests/client/oblique_fixtures.hpp"
#include "tests/client/render_fixtures.hpp"

namespace fovea::client {
namespace {

using common::Position3;
using common::Volume;

/// 40³ u8: a ball of 4-voxel label blocks (values 1 … 60) in background 0.
Volume label_ball() {
    Volume v({40, 40, 40}, common::ScalarType::u8);
    auto s = v.samples<std::uint8_t>();
    for (std::int64_t z = 0; z < 40; ++z)
        for (std::int64_t y = 0; y < 40; ++y)
            for (std::int64_t x = 0; x < 40; ++x) {
                const double r = std::hypot(x - 19.5, y - 19.5, z - 19.5);
                if (r > 17) continue;
                s[v.index(x, y, z)] = std::uint8_t(1 + (x / 4 + 3 * (y / 4) + 7 * (z / 4)) % 60);
            }
    return v;
}

BakedTransferFunction label_tf() {
    return BakedTransferFunction(TransferFunction::from_spec("labels:distinct", 0, 60, 1), 0, 60,
                                 true);
}

constexpr ViewAxis views[] = {ViewAxis::pos_x, ViewAxis::neg_y, ViewAxis::pos_z};

TEST(LabelRender, OctreeRenderersAndReferencesAgreeAtEveryRate) {
    const Volume v = label_ball();
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto tf = label_tf();
    const Position3 fovea{10, 20, 20};
    const auto gamma = common::fovea_from_voxel(fovea);
    for (double rate : {1.0, 2.0, 4.0, double(INFINITY)}) {
        const auto held = test::hold_rate_set(wv, fovea, rate);
        for (ViewAxis view : views) {
            RenderSettings settings;
            settings.index_view = view;
            const auto thick = trace_thick_rays(held.octree, tf, settings, gamma);
            const auto straight = trace_straightforward<std::int32_t>(
                held.header, held.approximation, held.nodes, held.octree, tf, settings, gamma);
            const auto leaves = trace_leaves(held.octree, tf, settings, gamma);
            EXPECT_LE(test::max_column_error(thick, straight), 1e-12) << rate;
            EXPECT_LE(test::max_column_error(leaves, straight), 1e-12) << rate;
        }
        RenderSettings s;
        s.view = parse_world_view("az=30,el=20");
        s.size = 48;
        const Image exact = test::render_held(held, tf, s, RendererKind::exact, gamma);
        const Image straight = test::render_held(held, tf, s, RendererKind::straightforward, gamma);
        double worst = 0;
        for (std::size_t i = 0; i < exact.rgb.size(); ++i)
            worst = std::max(worst, double(std::abs(exact.rgb[i] - straight.rgb[i])));
        EXPECT_LE(worst, 2.5e-7) << "oblique, rate " << rate;
    }
}

/// Pixels of an 8-bit picture: how many are grey (r = g = b > 0), and whether every other
/// one is black or a label's colour.
std::tuple<std::size_t, bool> grey_pixels(const Image& image, const BakedTransferFunction& tf) {
    std::set<std::tuple<int, int, int>> labels = {{0, 0, 0}};
    for (int v = 1; v <= 60; ++v) {
        const TfSample& s = tf.lookup(v);
        labels.insert({int(std::lround(s.r * 255)), int(std::lround(s.g * 255)),
                       int(std::lround(s.b * 255))});
    }
    const auto rgb = to_rgb8(image);
    std::size_t grey = 0;
    bool only_labels = true;
    for (std::size_t i = 0; i + 2 < rgb.size(); i += 3) {
        if (rgb[i] == rgb[i + 1] && rgb[i] == rgb[i + 2] && rgb[i] > 0) ++grey;
        only_labels = only_labels && labels.count({rgb[i], rgb[i + 1], rgb[i + 2]}) > 0;
    }
    return {grey, only_labels};
}

TEST(LabelRender, CoarseSuperVoxelsAreGreyAndTheCompleteVolumeOnlyLabelColours) {
    const Volume v = label_ball();
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto tf = label_tf();
    const Position3 fovea{10, 20, 20};
    RenderSettings s;
    s.size = 40;  // +x: one pixel per voxel column
    const auto coarse = test::hold_rate_set(wv, fovea, 2);
    const auto [grey_coarse, only_coarse] = grey_pixels(
        test::render_held(coarse, tf, s, RendererKind::thick, common::fovea_from_voxel(fovea)), tf);
    EXPECT_GT(grey_coarse, 200u) << "the unresolved periphery is grey";
    EXPECT_FALSE(only_coarse);
    const auto full = test::hold_rate_set(wv, fovea, INFINITY);
    const auto [grey_full, only_full] = grey_pixels(
        test::render_held(full, tf, s, RendererKind::thick, common::fovea_from_voxel(fovea)), tf);
    EXPECT_EQ(grey_full, 0u);
    EXPECT_TRUE(only_full) << "complete: each pixel its first label's colour, no blend";
}

TEST(LabelRender, OtherFunctionsIgnoreTheLeafSide) {
    const BakedTransferFunction tf(TransferFunction::preset("hot", 0, 60, 1), 0, 60, true);
    EXPECT_FALSE(tf.draws_coarse_apart());
    EXPECT_EQ(tf.index(30, 8), tf.index(30));
    EXPECT_EQ(tf.size(), 61u);
    const auto labels = label_tf();
    EXPECT_TRUE(labels.draws_coarse_apart());
    EXPECT_EQ(labels.size(), 62u);  // the values and the coarse entry
    EXPECT_EQ(labels.index(30, 1), labels.index(30));
    EXPECT_EQ(labels.lookup(30, 4).r, float(LabelTable::coarse_color[0]));
    EXPECT_EQ(labels.lookup(0, 4), TfSample{});  // transparent stays transparent
}

}  // namespace
}  // namespace fovea::client
