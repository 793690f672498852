// The thick-ray renderer against the straightforward method and the leaf caster (DESIGN.md §4,
// issue 4): equal to float rounding for every axis view, rate and emphasis; visits equal the
// super-voxels for a complete rate-r set.

#include <gtest/gtest.h>

#include "client/render/transfer_function.hpp"
#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/client/render_fixtures.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client {
namespace {

using common::Position3;
using common::Volume;
using test::hold_rate_set;
using test::max_column_error;

constexpr ViewAxis all_views[] = {ViewAxis::pos_x, ViewAxis::neg_x, ViewAxis::pos_y,
                                  ViewAxis::neg_y, ViewAxis::pos_z, ViewAxis::neg_z};

BakedTransferFunction baked(const Volume& v, const std::string& preset = "mri-brain") {
    const auto [lo, hi] = v.value_range();
    const double unit = std::min({v.spacing()[0], v.spacing()[1], v.spacing()[2]});
    return BakedTransferFunction(TransferFunction::preset(preset, lo, hi, unit), lo, hi,
                                 common::is_integer(v.type()));
}

void expect_thick_equals_references(const Volume& v, const Position3& fovea,
                                    const std::vector<double>& rates, const Emphasis& emphasis,
                                    const std::string& what) {
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto tf = baked(v);
    const auto gamma = common::fovea_from_voxel(fovea);
    for (double rate : rates) {
        const auto held = hold_rate_set(wv, fovea, rate);
        for (ViewAxis view : all_views) {
            RenderSettings settings;
            settings.index_view = view;
            settings.emphasis = emphasis;
            const auto thick = trace_thick_rays(held.octree, tf, settings, gamma);
            const auto straight = trace_straightforward<std::int32_t>(
                held.header, held.approximation, held.nodes, held.octree, tf, settings, gamma);
            const auto leaves = trace_leaves(held.octree, tf, settings, gamma);
            const std::string where =
                what + " rate " + std::to_string(rate) + " view " + to_string(view);
            EXPECT_LE(max_column_error(thick, straight), 1e-12) << where;
            EXPECT_LE(max_column_error(leaves, straight), 1e-12) << where;
            EXPECT_GT(test::max_column_value(straight), 0.05) << where << ": blank image";
        }
    }
}

TEST(ThickRays, EqualTheStraightforwardMethodOnAPhantomForEveryViewAndRate) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:48"));
    expect_thick_equals_references(v, {20, 30, 25}, {1, 2, 4, 8, INFINITY}, {}, "shepp-logan 48");
}

TEST(ThickRays, EqualTheStraightforwardMethodOnOddDimsAndAnisotropicSpacing) {
    Volume v = common::make_phantom(common::parse_phantom_spec("phantom:marschner-lobb:37x29x21"));
    v.set_spacing({0.8, 1.3, 2.5});
    expect_thick_equals_references(v, {5, 27, 10}, {1, 2, 4, INFINITY}, {}, "marschner-lobb odd");
}

TEST(ThickRays, EqualTheStraightforwardMethodWithEmphasis) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:40"));
    Emphasis e;
    e.enabled = true;
    e.gain = 6;
    e.radius_mm = 8;
    e.translucent = true;
    e.occluder_factor = 0.3;
    expect_thick_equals_references(v, {20, 20, 20}, {1, 4, INFINITY}, e, "emphasis");
    Emphasis cut;
    cut.cutaway = true;
    cut.cutaway_radius_mm = 6;
    expect_thick_equals_references(v, {12, 25, 18}, {2, 8}, cut, "cutaway");
}

TEST(ThickRays, EqualTheStraightforwardMethodOnFloatData) {
    Volume v(common::Dims3{24, 20, 18}, common::ScalarType::f32);
    auto s = v.samples<float>();
    for (std::int64_t z = 0; z < 18; ++z)
        for (std::int64_t y = 0; y < 20; ++y)
            for (std::int64_t x = 0; x < 24; ++x)
                s[v.index(x, y, z)] = float(std::sin(0.3 * x) * std::cos(0.2 * y) + 0.05 * z);
    const auto wv = common::WaveletVolume<float>::forward(v);
    const auto tf = baked(v, "grayscale");
    const auto gamma = common::fovea_from_voxel({10, 10, 10});
    for (double rate : {1.0, 3.0, double(INFINITY)}) {
        const auto held = hold_rate_set(wv, {10, 10, 10}, rate);
        for (ViewAxis view : all_views) {
            RenderSettings settings;
            settings.index_view = view;
            const auto thick = trace_thick_rays(held.octree, tf, settings, gamma);
            const auto straight = trace_straightforward<float>(
                held.header, held.approximation, held.nodes, held.octree, tf, settings, gamma);
            EXPECT_LE(max_column_error(thick, straight), 1e-12) << rate << " " << to_string(view);
        }
    }
}

TEST(ThickRays, VisitEverySuperVoxelExactlyOnceForACompleteRateSet) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:64"));
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto tf = baked(v);
    for (const Position3 fovea :
         {Position3{32, 32, 32}, Position3{5, 50, 20}, Position3{63, 0, 63}}) {
        for (double rate : {1.0, 2.0, 4.0, 8.0}) {
            const auto held = hold_rate_set(wv, fovea, rate);
            std::uint64_t leaves = 0;
            held.octree.for_each_leaf(
                [&](int, const Position3&, std::int64_t, std::int32_t) { ++leaves; });
            for (ViewAxis view : all_views) {
                RenderSettings settings;
                settings.index_view = view;
                RenderStats stats;
                trace_thick_rays(held.octree, tf, settings, common::fovea_from_voxel(fovea),
                                 &stats);
                EXPECT_EQ(stats.visits, leaves)
                    << "rate " << rate << " view " << to_string(view) << " fovea " << fovea[0]
                    << "," << fovea[1] << "," << fovea[2];
            }
        }
    }
}

TEST(ThickRays, VisitsGrowSlowlyWithTheDataWidthAtAFixedRate) {
    std::uint64_t previous = 0;
    for (std::int64_t n : {64, 128, 256}) {
        const Volume v = common::make_phantom({common::PhantomKind::shepp_logan, {n, n, n}});
        const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
        const auto held = hold_rate_set(wv, {n / 2, n / 3, n / 2}, 4);
        RenderSettings settings;
        RenderStats stats;
        trace_thick_rays(held.octree, baked(v), settings,
                         common::fovea_from_voxel({n / 2, n / 3, n / 2}), &stats);
        if (previous > 0) {
            EXPECT_LE(double(stats.visits), 1.5 * double(previous)) << n;
        }
        previous = stats.visits;
    }
}

TEST(ThickRays, AfterAFoveaMoveTheRenderStillMatches) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:48"));
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    auto held = hold_rate_set(wv, {5, 5, 5}, 3);
    // Add the rate-3 set of a second fovea: a union of two sets, parents first.
    common::FovealScheduler<3> s(common::volume_level_grid(wv.layout()),
                                 common::fovea_from_voxel({40, 40, 40}), 3);
    std::vector<common::ScheduledNode<3>> order;
    while (s.next(order, 4096) > 0) {
    }
    for (const auto& n : order) {
        if (held.nodes.contains({n.level, n.position})) continue;
        const auto d = wv.node({n.level, n.position});
        held.octree.apply({n.level, n.position}, d);
        held.nodes.insert({n.level, n.position}, d);
    }
    const auto tf = baked(v);
    const auto gamma = common::fovea_from_voxel({40, 40, 40});
    for (ViewAxis view : all_views) {
        RenderSettings settings;
        settings.index_view = view;
        RenderStats stats;
        const auto thick = trace_thick_rays(held.octree, tf, settings, gamma, &stats);
        const auto straight = trace_straightforward<std::int32_t>(
            held.header, held.approximation, held.nodes, held.octree, tf, settings, gamma);
        EXPECT_LE(max_column_error(thick, straight), 1e-12) << to_string(view);
        EXPECT_GE(stats.visits, held.octree.leaf_count() / 2);
    }
}

TEST(ThickRays, OneThreadEqualsManyThreads) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:64"));
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto held = hold_rate_set(wv, {20, 40, 30}, 3);
    const auto tf = baked(v);
    RenderSettings one;
    one.threads = 1;
    RenderSettings many;
    many.threads = 4;
    const auto gamma = common::fovea_from_voxel({20, 40, 30});
    EXPECT_EQ(render_thick_rays(held.octree, tf, one, gamma),
              render_thick_rays(held.octree, tf, many, gamma));
}

// The frame loop composites straight from the rays (no column image); the floats must be the
// ones compositing the column image gives, so the 1e-12 agreement above carries over.
TEST(ThickRays, CompositingWithoutTheColumnImageGivesTheSameFloats) {
    Volume v = common::make_phantom(common::parse_phantom_spec("phantom:marschner-lobb:37x29x21"));
    v.set_spacing({0.8, 1.3, 2.5});
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto tf = baked(v);
    const Position3 fovea{5, 27, 10};
    const auto gamma = common::fovea_from_voxel(fovea);
    Emphasis e;
    e.enabled = true;
    e.translucent = true;
    e.radius_mm = 6;
    common::LargeVector<float> direct;  // reused across calls, as the frame loop does
    std::uint64_t compared = 0;
    for (double rate : {1.0, 3.0, double(INFINITY)}) {
        const auto held = hold_rate_set(wv, fovea, rate);
        for (ViewAxis view : all_views) {
            for (const Emphasis& emphasis : {Emphasis{}, e}) {
                RenderSettings settings;
                settings.index_view = view;
                settings.emphasis = emphasis;
                settings.background = {0.25f, 0.5f, 0.75f};
                RenderStats via_columns_stats, direct_stats;
                const auto columns =
                    trace_thick_rays(held.octree, tf, settings, gamma, &via_columns_stats);
                const auto via_columns = composite_columns(columns, settings);
                std::int64_t right = 0, up = 0;
                composite_thick_rays(held.octree, tf, settings, gamma, &direct_stats, right, up,
                                     direct);
                const std::string where = std::to_string(rate) + " " + to_string(view);
                EXPECT_EQ(right, columns.right) << where;
                EXPECT_EQ(up, columns.up) << where;
                ASSERT_EQ(direct.size(), via_columns.size()) << where;
                EXPECT_TRUE(std::equal(direct.begin(), direct.end(), via_columns.begin())) << where;
                EXPECT_EQ(direct_stats.visits, via_columns_stats.visits) << where;
                EXPECT_EQ(direct_stats.splits, via_columns_stats.splits) << where;
                // render_thick_rays takes the direct path too.
                settings.size = 50;
                const ViewGeometry geometry(held.header.layout.dims(), held.header.spacing, view,
                                            settings.size);
                EXPECT_EQ(render_thick_rays(held.octree, tf, settings, gamma),
                          finish_image(columns, geometry, settings))
                    << where;
                compared += direct.size();
            }
        }
    }
    EXPECT_GT(compared, 0u);
}

}  // namespace
}  // namespace fovea::client
