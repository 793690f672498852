// fovea-view's screenshot wait (client/app/view/screenshot_wait.hpp), fed the counters the UI
// reads from Shared: a screenshot is written only once the picture holds what had arrived when
// it was asked for and the settings asked for by then — later arrivals do not hold it up, a
// click in flight joins what it waits for — and it is taken as it is once the stream ended,
// the window quits, or it waited screenshot_patience.

#include <gtest/gtest.h>

#include "client/app/view/screenshot_wait.hpp"

namespace fovea::client::view::detail {
namespace {

using namespace std::chrono_literals;

const Clock::time_point t0{};

TEST(ViewScreenshotWait, WaitsForWhatHadArrivedWhenAskedAndNoMore) {
    ScreenshotWait w;
    ShotProgress s;
    s.arrived = 10;
    s.applied = 6;
    w.ask("a.png", t0);
    ASSERT_TRUE(w.waiting());
    EXPECT_FALSE(w.poll(s, t0).write);
    EXPECT_EQ(w.target(), 10u);
    // More arrives meanwhile (a slow link never pauses); applying the first 10 is enough.
    s.arrived = 25;
    s.applied = 9;
    EXPECT_FALSE(w.poll(s, t0 + 1s).write);
    s.applied = 10;
    const auto p = w.poll(s, t0 + 2s);
    ASSERT_TRUE(p.write);
    EXPECT_EQ(*p.write, "a.png");
    ASSERT_TRUE(p.log);
    EXPECT_EQ(*p.log, "screenshot a.png after 2 UI frames, showing 10 messages");
    EXPECT_FALSE(w.waiting());
    EXPECT_FALSE(w.poll(s, t0 + 3s).write) << "written once";
}

TEST(ViewScreenshotWait, WaitsForTheSettingsAskedForBeforeIt) {
    ScreenshotWait w;
    ShotProgress s;
    s.arrived = s.applied = 4;
    s.desired_generation = 3;
    s.rendered_generation = 2;  // the render thread has not applied the last key yet
    w.ask("b.png", t0);
    EXPECT_FALSE(w.poll(s, t0).write);
    // A setting changed after the ask is not waited for.
    s.desired_generation = 5;
    s.rendered_generation = 3;
    EXPECT_TRUE(w.poll(s, t0).write);
}

TEST(ViewScreenshotWait, AClickInFlightJoinsWhatItWaitsFor) {
    ScreenshotWait w;
    ShotProgress s;
    s.arrived = s.applied = 8;
    s.click_waiting = true;  // the render thread has not taken the click
    w.ask("c.png", t0);
    EXPECT_FALSE(w.poll(s, t0).write);
    EXPECT_FALSE(w.target()) << "not fixed while the click is on its way";
    s.click_waiting = false;
    s.click_picking = true;  // picked, its SetFovea not queued yet
    EXPECT_FALSE(w.poll(s, t0).write);
    EXPECT_FALSE(w.target());
    s.click_picking = false;
    s.sends_waiting = true;  // queued, not yet sent (the receiver queues it as an arrival)
    EXPECT_FALSE(w.poll(s, t0).write);
    EXPECT_FALSE(w.target());
    s.sends_waiting = false;
    s.arrived = 9;  // the SetFovea, now an arrival
    EXPECT_FALSE(w.poll(s, t0).write);
    EXPECT_EQ(w.target(), 9u);
    s.applied = 9;
    const auto p = w.poll(s, t0);
    ASSERT_TRUE(p.write);
    EXPECT_EQ(*p.log, "screenshot c.png after 4 UI frames, showing 9 messages");
}

TEST(ViewScreenshotWait, AClickAfterTheTargetIsFixedHoldsItUntilTaken) {
    ScreenshotWait w;
    ShotProgress s;
    s.arrived = s.applied = 3;
    w.ask("d.png", t0);
    s.click_waiting = true;
    // The target was fixed at the ask... except that the first poll runs at once: ask then
    // poll with the click already there holds it.
    EXPECT_FALSE(w.poll(s, t0).write);
    s.click_waiting = false;
    EXPECT_TRUE(w.poll(s, t0).write);
}

TEST(ViewScreenshotWait, AnEndedStreamOrAQuitTakesItAsItIs) {
    {
        ScreenshotWait w;
        ShotProgress s;
        s.arrived = 5;
        s.applied = 4;
        s.ended = true;
        s.click_waiting = true;  // no target can be fixed, and none is needed
        w.ask("e.png", t0);
        EXPECT_FALSE(w.poll(s, t0).write) << "the last arrival is not applied yet";
        s.applied = 5;
        const auto p = w.poll(s, t0);
        EXPECT_TRUE(p.write);
        EXPECT_FALSE(p.log) << "no target: no line";
    }
    {
        ScreenshotWait w;
        ShotProgress s;
        s.arrived = 5;
        s.quit = true;
        w.ask("f.png", t0);
        EXPECT_TRUE(w.poll(s, t0).write);
    }
}

TEST(ViewScreenshotWait, AfterItsPatienceItIsTakenAsItIs) {
    ScreenshotWait w;
    ShotProgress s;
    s.arrived = 5;
    w.ask("g.png", t0);
    EXPECT_FALSE(w.poll(s, t0 + screenshot_patience - 1ms).write);
    const auto p = w.poll(s, t0 + screenshot_patience);
    ASSERT_TRUE(p.write);
    EXPECT_EQ(*p.write, "g.png");
    EXPECT_FALSE(p.log);
}

TEST(ViewScreenshotWait, ANewAskReplacesTheWaitingOne) {
    ScreenshotWait w;
    ShotProgress s;
    s.arrived = 5;
    w.ask("h.png", t0);
    EXPECT_FALSE(w.poll(s, t0).write);
    s.arrived = 7;
    w.ask("i.png", t0 + 1s);
    EXPECT_FALSE(w.poll(s, t0 + 1s).write);
    EXPECT_EQ(w.target(), 7u);
    s.applied = 7;
    const auto p = w.poll(s, t0 + 2s);
    ASSERT_TRUE(p.write);
    EXPECT_EQ(*p.write, "i.png");
}

}  // namespace
}  // namespace fovea::client::view::detail
