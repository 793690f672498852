// The area-preserving Bézier fit of the line smoothing (client/map/smoothing/bezier_fit.hpp,
// thesis §4.3.3), on its own: the sampled curve keeps the target area (checked by a shoelace
// of our own, about another origin), it is the cubic with the promised end points and end
// tangents (checked by de Casteljau, independent of the Bernstein sampling), its densely
// sampled area stays within the sampling error of the target, no segment exceeds
// max_segment_px, and an impossible target is refused.

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <numbers>
#include <random>
#include <vector>

#include "client/map/smoothing/bezier_fit.hpp"
#include "tests/client/segment_index_checks.hpp"

namespace fovea::client::map::smoothing {
namespace {

using checks::shoelace;

Point2 lerp(Point2 a, Point2 b, double t) { return {a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)}; }

// de Casteljau's construction of the cubic with control points p0..p3 at parameter t.
Point2 de_casteljau(Point2 p0, Point2 p1, Point2 p2, Point2 p3, double t) {
    const Point2 a = lerp(p0, p1, t), b = lerp(p1, p2, t), c = lerp(p2, p3, t);
    const Point2 d = lerp(a, b, t), e = lerp(b, c, t);
    return lerp(d, e, t);
}

struct FitCase {
    Point2 c, in, out, t0, t1;
    double target;
};

// A disc of radius r about c, two points on its circle, tangents turned from the chord by up
// to ±60°, and a target area that a curve between them can reach: the area cut off by an old
// piece of line that bulges up to a third of the radius from the chord.
FitCase random_setup(std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(0, 1);
    FitCase s;
    const double r = 2 + 10 * u(rng);
    s.c = {100 * u(rng), 100 * u(rng)};
    const double a0 = 2 * std::numbers::pi * u(rng);
    const double a1 = a0 + std::numbers::pi * (0.5 + u(rng));
    s.in = {s.c.x + r * std::cos(a0), s.c.y + r * std::sin(a0)};
    s.out = {s.c.x + r * std::cos(a1), s.c.y + r * std::sin(a1)};
    const double chord_angle = std::atan2(s.out.y - s.in.y, s.out.x - s.in.x);
    const double g0 = chord_angle + (u(rng) - 0.5) * 2 * std::numbers::pi / 3;
    const double g1 = chord_angle + (u(rng) - 0.5) * 2 * std::numbers::pi / 3;
    s.t0 = {std::cos(g0), std::sin(g0)};
    s.t1 = {std::cos(g1), std::sin(g1)};
    const double chord = std::hypot(s.out.x - s.in.x, s.out.y - s.in.y);
    const double bulge = (u(rng) - 0.5) * 2 * r / 3;
    const Point2 mid = lerp(s.in, s.out, 0.5);
    const Point2 n{-(s.out.y - s.in.y) / chord, (s.out.x - s.in.x) / chord};
    const std::vector<Point2> old{s.in, {mid.x + bulge * n.x, mid.y + bulge * n.y}, s.out};
    s.target = closed_area(old, s.c);
    return s;
}

TEST(BezierFit, SampledCurveKeepsTheTargetAreaEndPointsAndTangents) {
    std::mt19937_64 rng(4);
    int fitted = 0;
    for (int trial = 0; trial < 300; ++trial) {
        const FitCase s = random_setup(rng);
        for (int mode = first_handle_mode; mode < handle_mode_end; ++mode) {
            std::vector<Point2> pts;
            BezierHandles h;
            if (!fit_bezier(s.in, s.out, s.t0, s.t1, mode, s.target, s.c, pts, &h)) continue;
            ++fitted;
            const double chord = std::hypot(s.out.x - s.in.x, s.out.y - s.in.y);
            ASSERT_GE(pts.size(), 2u);
            EXPECT_EQ(pts.front(), s.in);
            EXPECT_EQ(pts.back(), s.out);
            // The area, by our own shoelace about the origin (not about c).
            EXPECT_NEAR(shoelace(pts), s.target, 1e-7 * (1 + chord * chord)) << trial;
            // Handles within their range; the tangents are those of the control polygon.
            EXPECT_GE(h.alpha, 0);
            EXPECT_GE(h.beta, 0);
            EXPECT_LE(h.alpha, max_handle_fraction * chord * (1 + 1e-12));
            EXPECT_LE(h.beta, max_handle_fraction * chord * (1 + 1e-12));
            if (mode < 0) {
                EXPECT_EQ(h.alpha, h.beta);
            }
            const Point2 p1{s.in.x + h.alpha * s.t0.x, s.in.y + h.alpha * s.t0.y};
            const Point2 p2{s.out.x - h.beta * s.t1.x, s.out.y - h.beta * s.t1.y};
            // Every sample is the curve at a uniform parameter.
            const int n = static_cast<int>(pts.size()) - 1;
            for (int k = 0; k <= n; ++k) {
                const Point2 q = de_casteljau(s.in, p1, p2, s.out, static_cast<double>(k) / n);
                ASSERT_NEAR(pts[k].x, q.x, 1e-9 * (1 + chord)) << k;
                ASSERT_NEAR(pts[k].y, q.y, 1e-9 * (1 + chord)) << k;
            }
            // Leaving along t0, arriving along t1: the derivative at the ends, numerically.
            const double e = 1e-7;
            const Point2 d0 = de_casteljau(s.in, p1, p2, s.out, e);
            const Point2 d1 = de_casteljau(s.in, p1, p2, s.out, 1 - e);
            if (h.alpha > 1e-2 * chord) {
                const double l0 = std::hypot(d0.x - s.in.x, d0.y - s.in.y);
                EXPECT_GT(((d0.x - s.in.x) * s.t0.x + (d0.y - s.in.y) * s.t0.y) / l0, 1 - 1e-6);
            }
            if (h.beta > 1e-2 * chord) {
                const double l1 = std::hypot(s.out.x - d1.x, s.out.y - d1.y);
                EXPECT_GT(((s.out.x - d1.x) * s.t1.x + (s.out.y - d1.y) * s.t1.y) / l1, 1 - 1e-6);
            }
            // The curve itself, densely sampled: its area differs from the sampled polygon's
            // only by the slivers between the curve and segments of at most 1 px.
            std::vector<Point2> dense;
            const int m = 64 * n;
            for (int k = 0; k <= m; ++k)
                dense.push_back(de_casteljau(s.in, p1, p2, s.out, static_cast<double>(k) / m));
            EXPECT_NEAR(shoelace(dense), s.target, 0.05 * chord * max_segment_px) << trial;
        }
    }
    EXPECT_GT(fitted, 300) << "a good part of the 900 trials is fitted";
}

TEST(BezierFit, NoSegmentIsLongerThanTheBound) {
    // A long chord and a large bulge need many samples and refinements.
    const Point2 c{0, 0}, in{-40, 0}, out{40, 0};
    const Point2 t0{0, 1}, t1{0, -1};
    for (double bulge : {-30.0, -5.0, 0.0, 5.0, 30.0}) {
        const std::vector<Point2> old{in, {0, bulge}, out};
        for (int mode = first_handle_mode; mode < handle_mode_end; ++mode) {
            std::vector<Point2> pts;
            if (!fit_bezier(in, out, t0, t1, mode, closed_area(old, c), c, pts)) continue;
            for (std::size_t i = 0; i + 1 < pts.size(); ++i)
                ASSERT_LE(std::hypot(pts[i + 1].x - pts[i].x, pts[i + 1].y - pts[i].y),
                          max_segment_px)
                    << bulge << " " << mode << " " << i;
            EXPECT_EQ(max_segment(pts) <= max_segment_px, true);
        }
    }
}

TEST(BezierFit, RefusesATargetNoHandleWithinRangeReaches) {
    const Point2 c{0, 0}, in{-5, 0}, out{5, 0};
    const Point2 t0{1, 0}, t1{1, 0};
    std::vector<Point2> pts;
    for (int mode = first_handle_mode; mode < handle_mode_end; ++mode) {
        // Tangents along the chord cut no area whatever the handles: only 0 is reachable.
        EXPECT_FALSE(fit_bezier(in, out, t0, t1, mode, 30, c, pts)) << mode;
        // Far beyond what handles of at most twice the chord can enclose.
        EXPECT_FALSE(fit_bezier(in, out, {0, 1}, {0, -1}, mode, 1e6, c, pts)) << mode;
    }
}

TEST(BezierFit, ClosedAreaIsTheShoelaceOfTheClosedPolygon) {
    const std::vector<Point2> square{{0, 0}, {2, 0}, {2, 2}, {0, 2}};
    EXPECT_DOUBLE_EQ(closed_area(square, {1, 1}), 4);
    EXPECT_DOUBLE_EQ(closed_area(square, {-7, 3}), 4);
    EXPECT_DOUBLE_EQ(closed_area({{0, 0}, {2, 2}, {2, 0}}, {0, 0}), -2);
}

}  // namespace
}  // namespace fovea::client::map::smoothing
