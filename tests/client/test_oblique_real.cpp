// World views on real data (issue 9): Colin27 (ch2) and its flipped-storage twin give the same
// pictures; the adaptive lattice meets the floors against the exact caster on ch2 at every
// sweep angle, at r0 = 8 and for the complete stream; and the work of an oblique frame grows
// with the held set, not with n³ (64³ → 512³ at r0 = 8: visits grow at most 3×).

#include <gtest/gtest.h>

#include "common/volume/phantom.hpp"
#include "common/volume/volume_io.hpp"
#include "tests/client/oblique_fixtures.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client {
namespace {

using common::Volume;

TEST(WorldViewRealData, Ch2AndItsFlippedStorageTwinGiveTheSamePictures) {
    const Volume ch2 = common::load_volume(test::require_dataset("ch2.nii.gz").string());
    const Volume twin = test::flipped_x_twin(ch2);
    const common::Position3 fovea{60, 120, 90};
    const common::Position3 twin_fovea{ch2.dims()[0] - 1 - fovea[0], fovea[1], fovea[2]};
    const auto tf = test::baked_preset(ch2);
    const auto held =
        test::hold_rate_set(common::WaveletVolume<std::int32_t>::forward(ch2), fovea, INFINITY);
    const auto held_twin = test::hold_rate_set(common::WaveletVolume<std::int32_t>::forward(twin),
                                               twin_fovea, INFINITY);
    for (const char* view : {"left", "right", "anterior", "superior", "az=30,el=20"}) {
        for (RendererKind kind : {RendererKind::thick, RendererKind::exact}) {
            RenderSettings s;
            s.view = parse_world_view(view);
            s.size = 128;
            const Image a = test::render_held(held, tf, s, kind, common::fovea_from_voxel(fovea));
            const Image b =
                test::render_held(held_twin, tf, s, kind, common::fovea_from_voxel(twin_fovea));
            ASSERT_EQ(a.width, b.width);
            double worst = 0;
            for (std::size_t i = 0; i < a.rgb.size(); ++i) {
                worst = std::max(worst, double(std::abs(a.rgb[i] - b.rgb[i])));
            }
            EXPECT_LE(worst, 2.5e-7) << view << " " << to_string(kind);
            EXPECT_GT(test::max_value(a), 0.1) << view << ": blank";
        }
    }
}

TEST(AdaptiveRendererRealData, MeetsTheFloorsOnCh2AtEveryAngle) {
    const Volume ch2 = common::load_volume(test::require_dataset("ch2.nii.gz").string());
    const auto wv = common::WaveletVolume<std::int32_t>::forward(ch2);
    const auto tf = test::baked_preset(ch2);
    const common::Position3 fovea{60, 120, 90};
    const auto gamma = common::fovea_from_voxel(fovea);
    double worst_image = INFINITY, worst_fovea = INFINITY;
    for (double rate : {8.0, double(INFINITY)}) {
        const auto held = test::hold_rate_set(wv, fovea, rate);
        for (int step = 0; step <= 12; ++step) {
            const int angle = 15 * (step % 7);
            const std::string view = step < 7 ? "az=" + std::to_string(angle) + ",el=0"
                                              : "az=0,el=" + std::to_string(angle + 15);
            if (step == 12) continue;
            RenderSettings s;
            s.view = parse_world_view(view);
            s.size = 256;
            const Image fast = test::render_held(held, tf, s, RendererKind::thick, gamma);
            const Image exact = test::render_held(held, tf, s, RendererKind::exact, gamma);
            const Camera camera = make_camera(held.header, s);
            const std::string where = view + " rate " + std::to_string(rate);
            const double image_db = test::psnr_8bit(fast, exact);
            const double fovea_db = test::psnr_fovea_window(fast, exact, camera, gamma);
            EXPECT_GE(image_db, 30) << where;
            EXPECT_GE(fovea_db, 40) << where;
            worst_image = std::min(worst_image, image_db);
            worst_fovea = std::min(worst_fovea, fovea_db);
        }
    }
    std::cout << "ch2: worst PSNR " << worst_image << " dB (image), " << worst_fovea
              << " dB (fovea window)\n";
}

TEST(AdaptiveRendererWork, GrowsWithTheHeldSetNotTheVolume) {
    RenderSettings s;
    s.view = parse_world_view("az=30,el=20");
    s.size = 512;
    std::vector<std::uint64_t> visits;
    for (int n : {64, 512}) {
        const Volume v = common::make_phantom(
            common::parse_phantom_spec("phantom:shepp-logan:" + std::to_string(n)));
        const common::Position3 fovea{n / 2 + n / 8, n / 2, n / 2 - n / 16};
        const auto held =
            test::hold_rate_set(common::WaveletVolume<std::int32_t>::forward(v), fovea, 8);
        RenderStats stats;
        test::render_held(held, test::baked_preset(v), s, RendererKind::thick,
                          common::fovea_from_voxel(fovea), &stats);
        EXPECT_TRUE(stats.oblique);
        visits.push_back(stats.visits);
        std::cout << n << "^3: " << held.octree.node_count() << " nodes, " << stats.rays
                  << " rays, " << stats.visits << " visits, " << stats.splits << " splits, "
                  << stats.warp_pixels << " warp pixels\n";
    }
    EXPECT_LE(double(visits[1]), 3.0 * double(visits[0]));
}

}  // namespace
}  // namespace fovea::client
