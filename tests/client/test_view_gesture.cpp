// fovea-view's mouse gestures (client/app/view/gesture.hpp) fed synthetic events: a press and
// release inside the click slop do nothing (the click is the window's), a drag past it turns
// or pans by exactly the pointer's travel, a gesture begun in a slice moves the fovea at every
// event with no slop, and the arithmetic of a turn, a pan, a wheel notch and a slice step.

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "client/app/view/gesture.hpp"
#include "client/app/view/window.hpp"

namespace fovea::client::view::detail {
namespace {

using Kind = GestureStep::Kind;

TEST(ViewGesture, APressAndReleaseInsideTheSlopIsAClickNotADrag) {
    Gesture g;
    g.press(100, 100, 0, false, false);
    EXPECT_TRUE(g.active());
    for (const auto& [x, y] : {std::pair{101.0, 100.0}, {102.5, 101.5}, {100.0, 103.9}}) {
        const GestureStep s = g.move(x, y);
        EXPECT_EQ(s.kind, Kind::none) << x << "," << y;
        EXPECT_FALSE(s.drag_began);
    }
    EXPECT_FALSE(g.dragging());
    const GestureStep end = g.release(100, 103.9);
    EXPECT_EQ(end.kind, Kind::none);
    EXPECT_FALSE(end.drag_ended);
    EXPECT_FALSE(g.active());
}

TEST(ViewGesture, ADragPastTheSlopTurnsByThePointersWholeTravel) {
    Gesture g;
    g.press(50, 60, 0, false, false);
    // The first step past the slop counts from the press, not from the slop's edge.
    const GestureStep first = g.move(50 + click_slop_px, 60);
    ASSERT_EQ(first.kind, Kind::turn);
    EXPECT_TRUE(first.drag_began);
    EXPECT_EQ(first.dx, click_slop_px);
    EXPECT_EQ(first.dy, 0);
    EXPECT_TRUE(g.dragging());
    double sum_x = first.dx, sum_y = first.dy;
    for (const auto& [x, y] : {std::pair{60.0, 70.0}, {60.0, 70.0}, {41.0, 75.5}}) {
        const GestureStep s = g.move(x, y);
        EXPECT_FALSE(s.drag_began);
        if (x == 60 && s.kind == Kind::none) continue;  // no travel: no step
        ASSERT_EQ(s.kind, Kind::turn);
        sum_x += s.dx;
        sum_y += s.dy;
    }
    const GestureStep end = g.release(30, 90);
    EXPECT_TRUE(end.drag_ended);
    ASSERT_EQ(end.kind, Kind::turn);
    sum_x += end.dx;
    sum_y += end.dy;
    EXPECT_EQ(sum_x, 30 - 50);
    EXPECT_EQ(sum_y, 90 - 60);
    EXPECT_FALSE(g.active());
    EXPECT_FALSE(g.dragging());
}

TEST(ViewGesture, AMoveWithoutTravelOrWithoutAPressDoesNothing) {
    Gesture g;
    EXPECT_EQ(g.move(10, 10).kind, Kind::none);
    EXPECT_EQ(g.release(10, 10).kind, Kind::none);
    g.press(0, 0, 0, false, false);
    ASSERT_EQ(g.move(10, 0).kind, Kind::turn);
    EXPECT_EQ(g.move(10, 0).kind, Kind::none);
    // A release where the last move was: the drag ends with no step.
    const GestureStep end = g.release(10, 0);
    EXPECT_EQ(end.kind, Kind::none);
    EXPECT_TRUE(end.drag_ended);
}

TEST(ViewGesture, TheRightButtonOrShiftPans) {
    for (const auto& [button, shift] : {std::pair{1, false}, {0, true}, {1, true}}) {
        Gesture g;
        g.press(0, 0, button, shift, false);
        EXPECT_TRUE(g.panning());
        const GestureStep s = g.move(-7, 3);
        ASSERT_EQ(s.kind, Kind::pan);
        EXPECT_EQ(s.dx, -7);
        EXPECT_EQ(s.dy, 3);
    }
    Gesture g;
    g.press(0, 0, 0, false, false);
    EXPECT_FALSE(g.panning());
}

TEST(ViewGesture, AGestureBegunInASliceMovesTheFoveaAtEveryEventWithNoSlop) {
    Gesture g;
    g.press(20, 20, 0, false, true);
    EXPECT_TRUE(g.in_slice());
    for (const auto& [x, y] : {std::pair{20.5, 20.0}, {21.0, 20.0}, {90.0, 5.0}}) {
        const GestureStep s = g.move(x, y);
        ASSERT_EQ(s.kind, Kind::slice_pick);
        EXPECT_EQ(s.x, x);
        EXPECT_EQ(s.y, y);
    }
    EXPECT_FALSE(g.dragging()) << "a slice gesture never turns or pans";
    const GestureStep end = g.release(91, 6);
    ASSERT_EQ(end.kind, Kind::slice_pick);
    EXPECT_EQ(end.x, 91);
    EXPECT_FALSE(end.drag_ended);
    // A press elsewhere starts afresh.
    g.press(0, 0, 0, false, false);
    EXPECT_FALSE(g.in_slice());
}

double dot(const common::Vec3& a, const common::Vec3& b) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

TEST(ViewGesture, ADragAcrossTurnsHalfADegreeAPixelAboutTheUpAxis) {
    const WorldView start = parse_world_view("anterior");
    // 180 pixels across: a quarter turn about up; the new direction is ±right of the old.
    const WorldView across = turned_by_drag(start, 180, 0);
    EXPECT_NEAR(std::abs(dot(across.direction, start.right())), 1, 1e-12);
    EXPECT_NEAR(dot(across.up, start.up), 1, 1e-12);
    // 36 pixels: 18°.
    const WorldView small = turned_by_drag(start, 36, 0);
    EXPECT_NEAR(std::acos(std::clamp(dot(small.direction, start.direction), -1.0, 1.0)),
                18 * std::numbers::pi / 180, 1e-12);
    // Along: about right, which stays.
    const WorldView along = turned_by_drag(start, 0, 90);
    EXPECT_NEAR(dot(along.right(), start.right()), 1, 1e-12);
    EXPECT_NEAR(std::acos(std::clamp(dot(along.direction, start.direction), -1.0, 1.0)),
                45 * std::numbers::pi / 180, 1e-12);
    EXPECT_EQ(across.zoom, start.zoom);
}

TEST(ViewGesture, APanMovesThePictureWithThePointer) {
    WorldView v = parse_world_view("left");
    v.pan_right_mm = 1;
    v.pan_up_mm = -2;
    // 10 window pixels right and 4 down, shown at 2 window pixels a picture pixel of
    // 0.5 × 0.25 mm: the window centre moves 2.5 mm left and 0.5 mm up.
    const WorldView p = panned_by_drag(v, 10, 4, 2, 0.5, 0.25);
    EXPECT_DOUBLE_EQ(p.pan_right_mm, 1 - 2.5);
    EXPECT_DOUBLE_EQ(p.pan_up_mm, -2 + 0.5);
    EXPECT_EQ(p.direction, v.direction);
    EXPECT_EQ(p.zoom, v.zoom);
}

TEST(ViewGesture, TheWheelZoomsTenPercentANotchWithinBounds) {
    EXPECT_DOUBLE_EQ(zoomed_by_wheel(1, 1), 1.1);
    EXPECT_DOUBLE_EQ(zoomed_by_wheel(1, -1), 1 / 1.1);
    EXPECT_DOUBLE_EQ(zoomed_by_wheel(2, 3), 2 * 1.1 * 1.1 * 1.1);
    EXPECT_EQ(zoomed_by_wheel(60, 5), zoom_max);
    EXPECT_EQ(zoomed_by_wheel(0.3, -5), zoom_min);
    EXPECT_EQ(zoomed_by_wheel(1.5, 0), 1.5);
}

TEST(ViewGesture, TheWheelOverASliceStepsOneVoxelAlongItsNormalInsideTheVolume) {
    const common::Dims3 dims{4, 5, 6};
    EXPECT_EQ(stepped_through_slice({1, 2, 3}, 2, 1, dims), (common::Position3{1, 2, 4}));
    EXPECT_EQ(stepped_through_slice({1, 2, 3}, 0, -2.5, dims), (common::Position3{0, 2, 3}));
    EXPECT_EQ(stepped_through_slice({1, 4, 3}, 1, 3, dims), (common::Position3{1, 4, 3}));
    EXPECT_EQ(stepped_through_slice({0, 2, 3}, 0, -1, dims), (common::Position3{0, 2, 3}));
    // One notch or many: one voxel (the next slice).
    EXPECT_EQ(stepped_through_slice({1, 2, 3}, 1, 7, dims), (common::Position3{1, 3, 3}));
}

}  // namespace
}  // namespace fovea::client::view::detail
