// Oblique views (issue 9): the exact leaf caster against the straightforward method (full
// inverse, voxel-by-voxel DDA) at many angles and rates; the adaptive lattice against the exact
// caster with the floors of the issue (PSNR ≥ 40 dB in the fovea window, ≥ 30 dB over the
// image, 8-bit) at every angle from 0 to 90° in 15° steps; emphasis and the post filter at
// every angle; the walker alone.

#include <gtest/gtest.h>

#include "client/render/oblique_renderer.hpp"
#include "client/render/picking.hpp"
#include "common/volume/phantom.hpp"
#include "tests/client/oblique_fixtures.hpp"

namespace fovea::client {
namespace {

using common::Volume;
using test::psnr_8bit;
using test::psnr_fovea_window;
using test::render_held;

std::vector<std::string> sweep_views() {
    std::vector<std::string> views;
    for (int a = 0; a <= 90; a += 15) views.push_back("az=" + std::to_string(a) + ",el=0");
    for (int e = 15; e <= 90; e += 15) views.push_back("az=0,el=" + std::to_string(e));
    views.push_back("az=-120,el=-35,roll=10");
    return views;
}

TEST(WalkCells, CutsChordsAtEveryFaceAndSumsToTheBoxChord) {
    const common::Dims3 dims{5, 4, 3};
    const common::Vec3 g0{-1.0, 0.3, 0.2};
    const common::Vec3 e{0.8, 0.45, 0.31};
    double t0 = 0, t1 = 0;
    ASSERT_TRUE(clip_ray_to_box(g0, e, 100, dims, t0, t1));
    double total = 0;
    int steps = 0;
    common::Position3 last{-1, -1, -1};
    walk_cells(
        g0, e, t0, t1, dims,
        [](const common::Position3& p) {
            return std::pair<common::Position3, std::int64_t>{p, 1};
        },
        [&](const common::Position3& o, std::int64_t, double chord) {
            // Every step moves to a face neighbour and lies on the ray.
            if (last[0] >= 0) {
                EXPECT_EQ(
                    std::abs(o[0] - last[0]) + std::abs(o[1] - last[1]) + std::abs(o[2] - last[2]),
                    1);
            }
            last = o;
            total += chord;
            ++steps;
        });
    EXPECT_NEAR(total, t1 - t0, 1e-12);
    EXPECT_GE(steps, 3);
}

TEST(ExactRenderer, EqualsTheStraightforwardMethodAtManyAnglesAndRates) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:40"));
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto tf = test::baked_preset(v);
    const common::Position3 fovea{14, 22, 19};
    const auto gamma = common::fovea_from_voxel(fovea);
    for (double rate : {1.0, 3.0, 8.0, double(INFINITY)}) {
        const auto held = test::hold_rate_set(wv, fovea, rate);
        for (const auto& view : sweep_views()) {
            for (bool emphasis : {false, true}) {
                RenderSettings s;
                s.view = parse_world_view(view);
                s.size = 48;
                if (emphasis) s.emphasis = parse_emphasis("gain=4,radius=8,translucent,cutaway=6");
                const Image exact = render_held(held, tf, s, RendererKind::exact, gamma);
                const Image straight =
                    render_held(held, tf, s, RendererKind::straightforward, gamma);
                double worst = 0;
                for (std::size_t i = 0; i < exact.rgb.size(); ++i) {
                    worst = std::max(worst, double(std::abs(exact.rgb[i] - straight.rgb[i])));
                }
                EXPECT_LE(worst, 2.5e-7) << view << " rate " << rate << " emphasis " << emphasis;
                EXPECT_GT(test::max_value(exact), 0.05) << view << ": blank";
            }
        }
    }
}

TEST(ExactRenderer, VisitsFewerLeavesThanTheStraightforwardMethodVisitsVoxels) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:64"));
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto held = test::hold_rate_set(wv, {30, 30, 30}, 4);
    RenderSettings s;
    s.view = parse_world_view("az=30,el=20");
    s.size = 64;
    RenderStats exact, straight;
    const auto gamma = common::fovea_from_voxel({30, 30, 30});
    render_held(held, test::baked_preset(v), s, RendererKind::exact, gamma, &exact);
    render_held(held, test::baked_preset(v), s, RendererKind::straightforward, gamma, &straight);
    EXPECT_TRUE(exact.oblique);
    EXPECT_LT(exact.visits * 3, straight.visits);
}

// A subtree that is all transparent, or all one transfer-function entry, is walked as one
// leaf: on a volume that is constant on every level-0 block, the complete stream costs what
// the approximation alone does, and pictures stay equal to the straightforward method's.
TEST(ExactRenderer, WalksUniformAndTransparentSubtreesAsOneLeaf) {
    Volume v({32, 32, 32}, common::ScalarType::u8);
    const auto wv0 = common::WaveletVolume<std::int32_t>::forward(v);
    const std::int64_t b = wv0.layout().block_side(0);
    ASSERT_LE(2 * b, 32);
    for (std::int64_t z = b; z < 2 * b; ++z)
        for (std::int64_t y = b; y < 2 * b; ++y)
            for (std::int64_t x = 0; x < 2 * b; ++x)
                v.samples<std::uint8_t>()[v.index(x, y, z)] = 180;
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto tf = test::baked_preset(v);
    ASSERT_EQ(tf.lookup(0).sigma, 0);
    ASSERT_GT(tf.lookup(180).sigma, 0);
    const common::Position3 fovea{b, b, b};
    const auto gamma = common::fovea_from_voxel(fovea);
    test::Held<std::int32_t> coarse;
    coarse.header = wv.header();
    coarse.approximation.assign(wv.approximation().begin(), wv.approximation().end());
    coarse.octree = SuperVoxelOctree<std::int32_t>(coarse.header, coarse.approximation);
    const auto full = test::hold_rate_set(wv, fovea, INFINITY);
    ASSERT_EQ(coarse.octree.node_count(), 0u);
    ASSERT_GT(full.octree.node_count(), 100u);
    RenderSettings s;
    s.view = parse_world_view("az=30,el=20");
    s.size = 48;
    RenderStats at_coarse, at_full, straight;
    const Image a = render_held(coarse, tf, s, RendererKind::exact, gamma, &at_coarse);
    const Image f = render_held(full, tf, s, RendererKind::exact, gamma, &at_full);
    render_held(full, tf, s, RendererKind::straightforward, gamma, &straight);
    EXPECT_EQ(at_full.visits, at_coarse.visits);
    EXPECT_LT(at_full.visits, straight.visits);
    double worst = 0;
    for (std::size_t i = 0; i < a.rgb.size(); ++i)
        worst = std::max(worst, double(std::abs(a.rgb[i] - f.rgb[i])));
    EXPECT_LE(worst, 1e-12);
    EXPECT_GT(test::max_value(f), 0.05);
    // Emphasis weighs each super-voxel on its own: the opaque block's leaves are walked one by
    // one, the transparent ones still as one.
    s.emphasis = parse_emphasis("gain=4,radius=8");
    RenderStats emphasised;
    render_held(full, tf, s, RendererKind::exact, gamma, &emphasised);
    EXPECT_GT(emphasised.visits, at_full.visits);
}

void expect_adaptive_meets_the_floors(const Volume& v, const common::Position3& fovea, int size,
                                      const std::vector<double>& rates, const std::string& what) {
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto tf = test::baked_preset(v);
    const auto gamma = common::fovea_from_voxel(fovea);
    double worst_image = INFINITY, worst_fovea = INFINITY;
    for (double rate : rates) {
        const auto held = test::hold_rate_set(wv, fovea, rate);
        for (const auto& view : sweep_views()) {
            RenderSettings s;
            s.view = parse_world_view(view);
            s.size = size;
            RenderStats stats;
            const Image fast = render_held(held, tf, s, RendererKind::thick, gamma, &stats);
            const Image exact = render_held(held, tf, s, RendererKind::exact, gamma);
            const Camera camera = make_camera(held.header, s);
            const std::string where = what + " " + view + " rate " + std::to_string(rate);
            const double image_db = psnr_8bit(fast, exact);
            const double fovea_db = psnr_fovea_window(fast, exact, camera, gamma);
            EXPECT_GE(image_db, 30) << where;
            EXPECT_GE(fovea_db, 40) << where;
            worst_image = std::min(worst_image, image_db);
            worst_fovea = std::min(worst_fovea, fovea_db);
            if (stats.oblique) {
                // Interpolation does part of the work: fewer rays than pixels.
                EXPECT_GT(stats.warp_pixels, 0u) << where;
                EXPECT_LT(stats.rays, std::uint64_t(fast.width) * fast.height) << where;
            }
        }
    }
    std::cout << what << ": worst PSNR " << worst_image << " dB (image), " << worst_fovea
              << " dB (fovea window)\n";
}

TEST(AdaptiveRenderer, MeetsTheFloorsAgainstTheExactCasterOnSheppLogan) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:64"));
    expect_adaptive_meets_the_floors(v, {40, 24, 30}, 192, {8, INFINITY}, "shepp-logan 64");
}

TEST(AdaptiveRenderer, MeetsTheFloorsAgainstTheExactCasterOnMarschnerLobb) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:marschner-lobb:48"));
    expect_adaptive_meets_the_floors(v, {20, 30, 24}, 160, {8}, "marschner-lobb 48");
}

TEST(AdaptiveRenderer, EmphasisAndThePostFilterWorkAtEveryAngle) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:48"));
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto tf = test::baked_preset(v);
    const common::Position3 fovea{24, 30, 24};
    const auto gamma = common::fovea_from_voxel(fovea);
    const auto held = test::hold_rate_set(wv, fovea, 4);
    for (const auto& view : sweep_views()) {
        RenderSettings plain;
        plain.view = parse_world_view(view);
        plain.size = 96;
        const Image base = render_held(held, tf, plain, RendererKind::thick, gamma);
        RenderSettings cut = plain;
        cut.emphasis = parse_emphasis("gain=4,radius=10,cutaway=8");
        const Image emphasised = render_held(held, tf, cut, RendererKind::thick, gamma);
        const Image emphasised_exact = render_held(held, tf, cut, RendererKind::exact, gamma);
        EXPECT_LT(psnr_8bit(base, emphasised), 40) << view << ": emphasis changed nothing";
        EXPECT_GE(psnr_8bit(emphasised, emphasised_exact), 30) << view;
        RenderSettings filtered = plain;
        filtered.post_filter = true;
        const Image blurred = render_held(held, tf, filtered, RendererKind::thick, gamma);
        EXPECT_LT(psnr_8bit(base, blurred), 60) << view << ": the post filter changed nothing";
        EXPECT_GE(psnr_8bit(base, blurred), 20) << view;
    }
}

TEST(AdaptiveRenderer, OneThreadEqualsMany) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:48"));
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto held = test::hold_rate_set(wv, {20, 20, 20}, 4);
    RenderSettings one;
    one.view = parse_world_view("az=30,el=20");
    one.size = 100;
    one.threads = 1;
    RenderSettings many = one;
    many.threads = 4;
    const auto gamma = common::fovea_from_voxel({20, 20, 20});
    EXPECT_EQ(render_held(held, test::baked_preset(v), one, RendererKind::thick, gamma),
              render_held(held, test::baked_preset(v), many, RendererKind::thick, gamma));
}

// The distance from a grid point to the centre ray of pixel (px, py).
double distance_to_ray(const Camera& camera, int px, int py, const common::Vec3& point) {
    const common::Vec3 o = camera.ray_origin(px + 0.5, py + 0.5);
    const common::Vec3& e = camera.ray_direction();
    const common::Vec3 d{point[0] - o[0], point[1] - o[1], point[2] - o[2]};
    const double ee = e[0] * e[0] + e[1] * e[1] + e[2] * e[2];
    const double t = (d[0] * e[0] + d[1] * e[1] + d[2] * e[2]) / ee;
    const common::Vec3 q{d[0] - t * e[0], d[1] - t * e[1], d[2] - t * e[2]};
    return std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2]);
}

TEST(Picking, ThePickedVoxelLiesOnTheClickedPixelsRayAtEveryAngle) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:48"));
    const auto wv = common::WaveletVolume<std::int32_t>::forward(v);
    const auto tf = test::baked_preset(v);
    const auto held = test::hold_rate_set(wv, {24, 24, 24}, INFINITY);
    const auto gamma = common::fovea_from_voxel({24, 24, 24});
    int picked = 0;
    for (const auto& view : sweep_views()) {
        RenderSettings s;
        s.view = parse_world_view(view);
        s.size = 64;
        const Camera camera = make_camera(held.header, s);
        for (int py = 4; py < camera.height(); py += 9) {
            for (int px = 4; px < camera.width(); px += 9) {
                const auto voxel = pick_voxel(held.octree, tf, s, gamma, px, py);
                if (!voxel) continue;
                ++picked;
                // The voxel's cube meets the ray: its centre is within √3/2 of it.
                const common::Vec3 centre{(*voxel)[0] + 0.5, (*voxel)[1] + 0.5, (*voxel)[2] + 0.5};
                EXPECT_LE(distance_to_ray(camera, px, py, centre), std::sqrt(3.0) / 2 + 1e-9)
                    << view << " pixel " << px << "," << py;
            }
        }
        // A pixel off the picture picks nothing.
        EXPECT_FALSE(pick_voxel(held.octree, tf, s, gamma, camera.width(), 0));
    }
    EXPECT_GT(picked, 100);
}

TEST(Picking, FollowsZoomAndPan) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:48"));
    const auto held =
        test::hold_rate_set(common::WaveletVolume<std::int32_t>::forward(v), {24, 24, 24}, 4);
    RenderSettings s;
    s.view = parse_world_view("az=40,el=25");
    s.view.zoom = 2.5;
    s.view.pan_right_mm = 6;
    s.view.pan_up_mm = -4;
    s.size = 64;
    const Camera camera = make_camera(held.header, s);
    const auto voxel = pick_voxel(held.octree, test::baked_preset(v), s,
                                  common::fovea_from_voxel({24, 24, 24}), 32, 30);
    ASSERT_TRUE(voxel);
    const common::Vec3 centre{(*voxel)[0] + 0.5, (*voxel)[1] + 0.5, (*voxel)[2] + 0.5};
    EXPECT_LE(distance_to_ray(camera, 32, 30, centre), std::sqrt(3.0) / 2 + 1e-9);
    // The zoomed camera's pixel is smaller than the plain one's by the zoom.
    RenderSettings plain = s;
    plain.view.zoom = 1;
    EXPECT_NEAR(make_camera(held.header, plain).pixel_mm_x() / camera.pixel_mm_x(), 2.5, 1e-12);
}

TEST(AdaptiveRenderer, KeepsTheOutlineOfAThinSlabThatSlipsBetweenLatticeRays) {
    // A slab 4 voxels thick seen almost edge-on: its outline is a long rhombus whose tapered
    // ends lie between two rows of the first lattice (16 px apart here), where every corner
    // ray misses the volume.
    common::Volume v({256, 256, 4}, common::ScalarType::u8, {1, 1, 1});
    for (auto& x : v.samples<std::uint8_t>()) x = 200;
    const auto held =
        test::hold_rate_set(common::WaveletVolume<std::int32_t>::forward(v), {128, 128, 1}, 2);
    const BakedTransferFunction tf(TransferFunction::preset("grayscale", 0, 255, 1), 0, 255, true);
    const auto gamma = common::fovea_from_voxel({128, 128, 1});
    for (const char* view : {"az=45,el=3", "az=10,el=-2"}) {
        RenderSettings s;
        s.view = parse_world_view(view);
        const Image fast = render_held(held, tf, s, RendererKind::thick, gamma);
        const Image exact = render_held(held, tf, s, RendererKind::exact, gamma);
        std::size_t lit_fast = 0, lit_exact = 0;
        for (std::size_t i = 0; i < fast.rgb.size(); i += 3) {
            lit_fast += fast.rgb[i] > 0.01f;
            lit_exact += exact.rgb[i] > 0.01f;
        }
        ASSERT_GT(lit_exact, 500u) << view;
        EXPECT_NEAR(double(lit_fast), double(lit_exact), 0.005 * double(lit_exact)) << view;
    }
}

TEST(AdaptiveRenderer, ThePostFilterLeavesTheBackgroundAlone) {
    const Volume v = common::make_phantom(common::parse_phantom_spec("phantom:shepp-logan:48"));
    const auto held =
        test::hold_rate_set(common::WaveletVolume<std::int32_t>::forward(v), {24, 24, 24}, 2);
    const auto gamma = common::fovea_from_voxel({24, 24, 24});
    for (RendererKind kind : {RendererKind::thick, RendererKind::exact}) {
        RenderSettings s;
        s.view = parse_world_view("az=30,el=25");
        s.size = 96;
        s.post_filter = true;
        s.background = {0.2f, 0.3f, 0.4f};
        const Image image = render_held(held, test::baked_preset(v), s, kind, gamma);
        // The top-left corner lies outside the tilted box's outline: background, unblurred.
        const float* corner = image.pixel(0, 0);
        EXPECT_EQ(corner[0], 0.2f) << to_string(kind);
        EXPECT_EQ(corner[1], 0.3f);
        EXPECT_EQ(corner[2], 0.4f);
    }
}

}  // namespace
}  // namespace fovea::client
