// The session's limits without sockets (issue 10): every clock is passed in, nothing sleeps.

#include <gtest/gtest.h>

#include "server/session_policy.hpp"

namespace fovea::server {
namespace {

using namespace std::chrono_literals;

const Clock::time_point t0 = Clock::time_point{} + 1000s;

TEST(Pacer, UnpacedNeverWaits) {
    Pacer p(0, t0);
    EXPECT_EQ(p.delay(1 << 20, t0), Clock::duration::zero());
}

TEST(Pacer, HoldsTheAskedRateOverManyFrames) {
    // 80 kbit/s = 10 000 bytes/s: 100 frames of 1000 bytes take 10 s of simulated time.
    Pacer p(80'000, t0);
    Clock::time_point now = t0;
    for (int i = 0; i < 100; ++i) {
        now += p.delay(1000, now);
        EXPECT_EQ(p.delay(1000, now), Clock::duration::zero());
        p.consume(1000, now);
    }
    const double seconds = std::chrono::duration<double>(now - t0).count();
    EXPECT_NEAR(seconds, 10.0, 0.01);
}

TEST(Pacer, AnIdleBucketHoldsOnlyItsBurst) {
    Pacer p(80'000, t0);
    // An hour idle earns 50 ms of pace (500 bytes) at most, not an hour's worth.
    EXPECT_EQ(p.delay(500, t0 + 3600s), Clock::duration::zero());
    p.consume(500, t0 + 3600s);
    EXPECT_GT(p.delay(500, t0 + 3600s), Clock::duration::zero());
}

TEST(Pacer, ARateChangeAppliesToTheNextFrame) {
    Pacer p(80'000, t0);
    p.consume(10'000, t0);  // one second in debt at 10 kB/s
    p.set_rate(800'000, t0);
    EXPECT_NEAR(std::chrono::duration<double>(p.delay(0, t0)).count(), 0.1, 1e-6);
}

TEST(SessionPace, RefusesAPaceBelowTheMinimumAndTakesTheSmallerCap) {
    EXPECT_EQ(session_pace(0, 1, 64'000), std::nullopt);
    EXPECT_EQ(session_pace(1'000'000, 63'999, 64'000), std::nullopt);
    EXPECT_EQ(session_pace(0, 0, 64'000), 0u);
    EXPECT_EQ(session_pace(1'000'000, 0, 64'000), 1'000'000u);
    EXPECT_EQ(session_pace(1'000'000, 100'000, 64'000), 100'000u);
    EXPECT_EQ(session_pace(100'000, 1'000'000, 64'000), 100'000u);
}

TEST(BatchNodes, AboutTwentyMillisecondsOfStreamWithinBounds) {
    EXPECT_EQ(batch_nodes_for(0, 4096), 4096u);
    EXPECT_EQ(batch_nodes_for(64'000, 4096), 32u);
    EXPECT_EQ(batch_nodes_for(48'000'000, 4096), 4096u);
    EXPECT_EQ(batch_nodes_for(4'800'000, 4096), 1000u);
}

std::vector<std::uint8_t> bytes(std::size_t n) { return std::vector<std::uint8_t>(n, 7); }

TEST(ControlQueue, SignalsBackPressureAboveTheSoftCapAndRefusesPastTheHardCap) {
    SessionLimits limits;
    limits.control_soft_bytes = 1000;
    limits.control_hard_bytes = 3000;
    ControlQueue q(limits);
    EXPECT_TRUE(q.push(bytes(600)));
    EXPECT_FALSE(q.over_soft());
    EXPECT_TRUE(q.push(bytes(600)));
    EXPECT_TRUE(q.over_soft());
    EXPECT_TRUE(q.push(bytes(1800)));
    EXPECT_EQ(q.bytes(), 3000u);
    EXPECT_FALSE(q.push(bytes(1)));
    EXPECT_EQ(q.bytes(), 3000u);
    q.push_final(bytes(40));  // the Error always gets in
    EXPECT_EQ(q.bytes(), 3040u);
    EXPECT_EQ(q.pop().size(), 600u);
    EXPECT_EQ(q.pop().size(), 600u);
    EXPECT_EQ(q.bytes(), 1840u);
    EXPECT_EQ(q.peak_bytes(), 3040u);
    q.release();
    EXPECT_TRUE(q.empty());
    EXPECT_EQ(q.bytes(), 0u);
}

TEST(Coalesced, AFloodAppliesOnceWithTheLatestValue) {
    Coalesced<int> c;
    EXPECT_EQ(c.take(), std::nullopt);
    for (int i = 0; i < 1000; ++i) c.offer(i);
    EXPECT_TRUE(c.pending());
    EXPECT_EQ(c.take(), 999);
    EXPECT_EQ(c.take(), std::nullopt);
    EXPECT_EQ(c.received(), 1000u);
    EXPECT_EQ(c.applied(), 1u);
}

SessionLimits short_limits() {
    SessionLimits l;
    l.hello_timeout = 1s;
    l.idle_timeout = 2s;
    l.stall_timeout = 3s;
    l.frame_timeout = 4s;
    return l;
}

TEST(SessionClock, NoHelloInTimeIsAHelloDeadline) {
    SessionClock c(short_limits(), t0);
    EXPECT_EQ(c.check(t0 + 900ms, false), Deadline::none);
    EXPECT_EQ(c.check(t0 + 1100ms, false), Deadline::hello);
}

TEST(SessionClock, ADribbledFrameMissesTheFrameDeadlineAndIsNotActivity) {
    SessionClock c(short_limits(), t0);
    c.on_frame(t0);
    c.on_hello();
    // One byte a second: the bytes arrive, but no frame ends.
    for (int s = 1; s <= 5; ++s) c.on_bytes(t0 + std::chrono::seconds(s), true);
    // Idle counts from the last whole frame, so it passes first, at 2 s.
    EXPECT_EQ(c.check(t0 + 1500ms, false), Deadline::none);
    EXPECT_EQ(c.check(t0 + 2500ms, false), Deadline::idle);
    // While streaming (busy, bytes flowing) the idle deadline does not apply; the frame one does.
    SessionClock d(short_limits(), t0);
    d.on_hello();
    d.on_bytes(t0 + 1s, true);
    for (int s = 1; s <= 6; ++s) d.on_written(t0 + std::chrono::seconds(s));
    EXPECT_EQ(d.check(t0 + 4500ms, true), Deadline::none);
    EXPECT_EQ(d.check(t0 + 5500ms, true), Deadline::frame);
}

TEST(SessionClock, AWholeFrameClearsTheFrameDeadline) {
    SessionClock c(short_limits(), t0);
    c.on_hello();
    c.on_bytes(t0 + 1s, true);
    c.on_frame(t0 + 2s);
    c.on_bytes(t0 + 2s, false);
    EXPECT_EQ(c.check(t0 + 3900ms, true), Deadline::none);
}

TEST(SessionClock, SomethingToSendAndNothingWrittenIsAStallPacingIncluded) {
    SessionClock c(short_limits(), t0);
    c.on_hello();
    // Busy from 10 s (waiting in the pacing timer, say), with no byte written since.
    EXPECT_EQ(c.check(t0 + 10s, true), Deadline::none);
    EXPECT_EQ(c.check(t0 + 12s, true), Deadline::none);
    EXPECT_EQ(c.check(t0 + 13100ms, true), Deadline::stall);
    // Writes keep it alive.
    SessionClock d(short_limits(), t0);
    d.on_hello();
    for (int s = 1; s <= 20; ++s) {
        d.on_written(t0 + std::chrono::seconds(s));
        d.on_frame(t0 + std::chrono::seconds(s));
        EXPECT_EQ(d.check(t0 + std::chrono::seconds(s) + 500ms, true), Deadline::none);
    }
}

TEST(AcceptBackoff, DoublesUpToOneSecondAndResetsOnSuccess) {
    AcceptBackoff b;
    std::vector<long> waits;
    for (int i = 0; i < 10; ++i) waits.push_back(b.on_error().count());
    EXPECT_EQ(waits, (std::vector<long>{10, 20, 40, 80, 160, 320, 640, 1000, 1000, 1000}));
    b.on_success();
    EXPECT_EQ(b.on_error().count(), 10);
}

TEST(AddressCounter, CountsPerAddressAndForgetsAtZero) {
    AddressCounter a;
    EXPECT_EQ(a.add("10.0.0.1"), 1);
    EXPECT_EQ(a.add("10.0.0.1"), 2);
    EXPECT_EQ(a.add("10.0.0.2"), 1);
    a.remove("10.0.0.1");
    EXPECT_EQ(a.count("10.0.0.1"), 1);
    a.remove("10.0.0.1");
    a.remove("10.0.0.1");  // one too many changes nothing
    EXPECT_EQ(a.count("10.0.0.1"), 0);
    EXPECT_EQ(a.count("10.0.0.2"), 1);
}

}  // namespace
}  // namespace fovea::server
