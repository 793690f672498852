// fovea-view's layouts (client/app/layout.hpp): the panes tile the canvas without overlap,
// Slicer's four-up order, the L cycle, and a fit whose pixels map back to the picture pixel
// they were painted from.

#include <gtest/gtest.h>

#include <set>

#include "client/app/layout.hpp"

namespace fovea::client::view {
namespace {

TEST(ViewLayout, NamesRoundTripAndLCyclesThroughAll) {
    std::set<std::string> seen;
    Layout l = Layout::volume;
    for (int i = 0; i < 5; ++i) {
        EXPECT_EQ(parse_layout(to_string(l)), l);
        seen.insert(to_string(l));
        l = next_layout(l);
    }
    EXPECT_EQ(l, Layout::volume) << "five presses come back";
    EXPECT_EQ(seen.size(), 5u);
    EXPECT_EQ(parse_layout("four-up"), Layout::four_up);
    EXPECT_FALSE(parse_layout("quad"));
    EXPECT_FALSE(parse_layout(""));
}

TEST(ViewLayout, PanesTileTheCanvasWithoutOverlap) {
    for (const Layout l :
         {Layout::volume, Layout::four_up, Layout::axial, Layout::coronal, Layout::sagittal}) {
        for (const int side : {1, 2, 255, 256, 513}) {
            const auto panes = layout_panes(l, side);
            ASSERT_FALSE(panes.empty());
            std::vector<int> covered(std::size_t(side) * side, 0);
            for (const Pane& p : panes)
                for (int y = p.rect.y; y < p.rect.y + p.rect.h; ++y)
                    for (int x = p.rect.x; x < p.rect.x + p.rect.w; ++x) {
                        ASSERT_TRUE(x >= 0 && y >= 0 && x < side && y < side);
                        ++covered[std::size_t(y) * side + x];
                    }
            if (side == 1 && l == Layout::four_up) continue;  // no room for four panes
            for (const int c : covered) EXPECT_EQ(c, 1) << to_string(l) << " at " << side;
        }
    }
}

TEST(ViewLayout, FourUpIsSlicersOrder) {
    const auto p = layout_panes(Layout::four_up, 512);
    ASSERT_EQ(p.size(), 4u);
    EXPECT_TRUE(p[0].volume);
    EXPECT_EQ(p[0].rect, (Rect{256, 0, 256, 256}));
    EXPECT_FALSE(p[1].volume);
    EXPECT_EQ(p[1].plane, SlicePlane::axial);
    EXPECT_EQ(p[1].rect, (Rect{0, 0, 256, 256}));
    EXPECT_EQ(p[2].plane, SlicePlane::sagittal);
    EXPECT_EQ(p[2].rect, (Rect{0, 256, 256, 256}));
    EXPECT_EQ(p[3].plane, SlicePlane::coronal);
    EXPECT_EQ(p[3].rect, (Rect{256, 256, 256, 256}));
}

TEST(ViewLayout, AFitIsCentredWholeAndMapsBackToItsPixels) {
    // A 181 × 217 slice in a 128² pane: the height fills it, the width is centred.
    const Fit f = fit_in({0, 0, 128, 128}, 181, 217, true);
    EXPECT_DOUBLE_EQ(f.scale, 128.0 / 217);
    EXPECT_EQ(f.shown_height, 128);
    EXPECT_EQ(f.shown_width, 107) << "106.8 rounded up: the last column shows";
    EXPECT_EQ(f.x, 10);
    EXPECT_EQ(f.y, 0);
    EXPECT_FALSE(f.source(9, 5));
    EXPECT_FALSE(f.source(10 + 107, 5));
    EXPECT_EQ(f.source(10, 0), (std::pair{0, 0}));
    EXPECT_EQ(f.source(10 + 106, 127), (std::pair{180, 216}));
    // A 3-D picture is never scaled up: 100 × 50 sits at 1:1 in the middle of 128².
    const Fit g = fit_in({128, 0, 128, 128}, 100, 50, false);
    EXPECT_EQ(g.scale, 1);
    EXPECT_EQ(g.x, 128 + 14);
    EXPECT_EQ(g.y, 39);
    EXPECT_EQ(g.source(128 + 14 + 7, 39 + 3), (std::pair{7, 3}));
    // to_canvas of a source pixel's centre lands in a canvas pixel that shows that pixel.
    for (int py = 0; py < 217; ++py)
        for (int px = 0; px < 181; ++px) {
            const auto [cx, cy] = f.to_canvas(px + 0.5, py + 0.5);
            const auto back = f.source(int(cx), int(cy));
            ASSERT_TRUE(back);
            // Scaled down, a canvas pixel shows one of the picture pixels it covers.
            EXPECT_LE(std::abs(back->first - px), 1);
            EXPECT_LE(std::abs(back->second - py), 1);
        }
}

TEST(ViewLayout, NiceLengthsAreOneTwoOrFiveTimesAPowerOfTen) {
    EXPECT_EQ(nice_length(1), 1);
    EXPECT_EQ(nice_length(1.99), 1);
    EXPECT_EQ(nice_length(2), 2);
    EXPECT_EQ(nice_length(4.9), 2);
    EXPECT_EQ(nice_length(5), 5);
    EXPECT_EQ(nice_length(9.99), 5);
    EXPECT_EQ(nice_length(10), 10);
    EXPECT_EQ(nice_length(73), 50);
    EXPECT_EQ(nice_length(1000), 1000);
    EXPECT_DOUBLE_EQ(nice_length(0.3), 0.2);
    EXPECT_DOUBLE_EQ(nice_length(0.05), 0.05);
    for (double x = 0.01; x < 1e4; x *= 1.07) {
        const double n = nice_length(x);
        EXPECT_LE(n, x);
        EXPECT_GT(n, x / 2.5 - 1e-12) << "the next nice length would fit: " << x;
    }
}

TEST(ViewLayout, PaintCopiesNearestAndLeavesTheMarginAlone) {
    SliceImage slice{2, 1, {10, 200}};
    Canvas canvas(8, 8);
    const Fit f = fit_in({0, 0, 8, 8}, 2, 1, true);  // scale 4: 8 × 4 pixels at rows 2..5
    paint(canvas, f, slice);
    for (int y = 0; y < 8; ++y)
        for (int x = 0; x < 8; ++x) {
            const int expected = (y < 2 || y >= 6) ? 0 : (x < 4 ? 10 : 200);
            EXPECT_EQ(canvas.rgb[3 * (y * 8 + x)], expected) << x << "," << y;
            EXPECT_EQ(canvas.rgb[3 * (y * 8 + x) + 2], expected);
        }
}

}  // namespace
}  // namespace fovea::client::view
