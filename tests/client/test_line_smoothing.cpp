// Topology-preserving line smoothing (issue 5, DESIGN.md §5, thesis §4.3) and its exact
// predicates. Crossings and areas are judged by GEOS, independently of the code under test.

#include <geos_c.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <numbers>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "client/map/geometry.hpp"
#include "client/map/line_smoothing.hpp"
#include "client/map/planar_map.hpp"
#include "common/util/errors.hpp"
#include "tests/support/geos_judge.hpp"

namespace fovea::client::map {
namespace {

using test::judge;
using test::ring_of;
using test::Topology;
using test::worst_area_change_by_geos;

// --- synthetic maps -----------------------------------------------------------------------

// A deterministic generator (splitmix64), the same on every platform.
class Noise {
  public:
    explicit Noise(std::uint64_t seed) : m_state(seed) {}
    double uniform(double lo, double hi) {
        std::uint64_t z = (m_state += 0x9e3779b97f4a7c15ULL);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
        z ^= z >> 31;
        return lo + (hi - lo) * static_cast<double>(z >> 11) / 9007199254740992.0;
    }

  private:
    std::uint64_t m_state;
};

// From a to b, vertices `step` px apart, alternately `amplitude` px to either side; the end
// points exact.
Polyline zigzag(Point2 a, Point2 b, double step, double amplitude) {
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const Point2 u{(b.x - a.x) / len, (b.y - a.y) / len};
    const Point2 n{-u.y, u.x};
    const int count = static_cast<int>(std::round(len / step));
    Polyline line;
    for (int i = 0; i <= count; ++i) {
        const double t = len * i / count;
        double off = 0;
        if (i > 0 && i < count) off = amplitude * ((i % 2 == 0) ? 1 : -1);
        line.push_back({a.x + t * u.x + off * n.x, a.y + t * u.y + off * n.y});
    }
    line.front() = a;
    line.back() = b;
    return line;
}

// From a to b: a jagged line whose corners, about 3 px apart, are offset sideways by noise
// that fades at both ends, densified so that no segment is longer than 1 px (as the fisheye
// densifies).
Polyline noisy(Point2 a, Point2 b, double amplitude, Noise& noise) {
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const Point2 u{(b.x - a.x) / len, (b.y - a.y) / len};
    const Point2 n{-u.y, u.x};
    const int corners = std::max(2, static_cast<int>(std::round(len / 3)));
    Polyline coarse;
    for (int i = 0; i <= corners; ++i) {
        const double t = static_cast<double>(i) / corners;
        const double fade = std::sin(std::numbers::pi * t);
        const double off = (i == 0 || i == corners) ? 0 : amplitude * fade * noise.uniform(-1, 1);
        coarse.push_back({a.x + t * len * u.x + off * n.x, a.y + t * len * u.y + off * n.y});
    }
    coarse.front() = a;
    coarse.back() = b;
    Polyline line{coarse.front()};
    for (std::size_t i = 0; i + 1 < coarse.size(); ++i) {
        const Point2 p = coarse[i], q = coarse[i + 1];
        const int k = static_cast<int>(std::ceil(std::hypot(q.x - p.x, q.y - p.y) / 0.95));
        for (int s = 1; s <= k; ++s)
            line.push_back({p.x + (q.x - p.x) * s / k, p.y + (q.y - p.y) * s / k});
        line.back() = q;
    }
    return line;
}

// A closed square as one line starting and ending at its top-left corner.
Polyline square(double x0, double y0, double side) {
    return {{x0, y0}, {x0 + side, y0}, {x0 + side, y0 + side}, {x0, y0 + side}, {x0, y0}};
}

// A grid of cols × rows cells `cell` px wide, nodes jittered, each border a noisy line. With
// strip > 0 every odd row is a strip `strip` px tall whose two banks are the same noisy line
// shifted, so their teeth interlock: straightening one bank alone would cut the other.
PlanarMap noisy_grid(int cols, int rows, double cell, double amplitude, std::uint64_t seed,
                     double strip = 0) {
    Noise noise(seed);
    std::vector<Point2> nodes((cols + 1) * (rows + 1));
    auto node = [&](int i, int j) -> Point2& { return nodes[j * (cols + 1) + i]; };
    auto is_strip = [&](int j) { return strip > 0 && j % 2 == 1; };  // row j, between lines
    double y = 10;
    for (int j = 0; j <= rows; ++j) {
        for (int i = 0; i <= cols; ++i) {
            if (j > 0 && is_strip(j - 1)) {
                node(i, j) = {node(i, j - 1).x, node(i, j - 1).y + strip};
                continue;
            }
            const bool border = i == 0 || j == 0 || i == cols || j == rows;
            const double jx = border ? 0 : noise.uniform(-0.15, 0.15) * cell;
            const double jy = border || is_strip(j) ? 0 : noise.uniform(-0.15, 0.15) * cell;
            node(i, j) = {10 + i * cell + jx, y + jy};
        }
        if (j < rows) y += is_strip(j) ? strip : cell;
    }
    PlanarMap map;
    std::map<std::pair<int, int>, std::uint32_t> horizontal, vertical;  // (i, j) → line
    for (int j = 0; j <= rows; ++j)
        for (int i = 0; i < cols; ++i) {
            horizontal[{i, j}] = static_cast<std::uint32_t>(map.lines.size());
            if (j > 0 && is_strip(j - 1)) {
                Polyline bank = map.lines[horizontal[{i, j - 1}]];
                for (Point2& p : bank) p.y += strip;
                map.lines.push_back(bank);
            } else {
                map.lines.push_back(noisy(node(i, j), node(i + 1, j), amplitude, noise));
            }
        }
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i <= cols; ++i) {
            vertical[{i, j}] = static_cast<std::uint32_t>(map.lines.size());
            map.lines.push_back(
                noisy(node(i, j), node(i, j + 1), is_strip(j) ? 0 : amplitude, noise));
        }
    map.line_layers.assign(map.lines.size(), "border");
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < cols; ++i) {
            Region r;
            r.name = std::to_string(i) + "," + std::to_string(j);
            r.boundary = {{horizontal[{i, j}], false},
                          {vertical[{i + 1, j}], false},
                          {horizontal[{i, j + 1}], true},
                          {vertical[{i, j}], true}};
            map.regions.push_back(r);
        }
    return map;
}

// Two regions in a 100 px square split by a jagged border from (0, 50) to (100, 50).
PlanarMap split_square() {
    PlanarMap map;
    map.lines.push_back({{0, 50}, {0, 0}, {100, 0}, {100, 50}});      // top
    map.lines.push_back(zigzag({0, 50}, {100, 50}, 2, 1.5));          // shared border
    map.lines.push_back({{100, 50}, {100, 100}, {0, 100}, {0, 50}});  // bottom
    map.line_layers.assign(3, "border");
    map.regions.push_back({"top", {{0, false}, {1, true}}});
    map.regions.push_back({"bottom", {{1, false}, {2, false}}});
    return map;
}

double line_energy(const Polyline& line, const Polyline& original, const SmoothingParams& p) {
    PlanarMap a, b;
    a.lines = {line};
    b.lines = {original};
    return smoothing_energy(a, b, p);
}

double max_segment_length(const PlanarMap& map) {
    double m = 0;
    for (const Polyline& line : map.lines)
        for (std::size_t i = 0; i + 1 < line.size(); ++i)
            m = std::max(m, std::hypot(line[i + 1].x - line[i].x, line[i + 1].y - line[i].y));
    return m;
}

void expect_end_points_kept(const PlanarMap& in, const PlanarMap& out) {
    ASSERT_EQ(in.lines.size(), out.lines.size());
    for (std::size_t l = 0; l < in.lines.size(); ++l) {
        ASSERT_FALSE(out.lines[l].empty());
        EXPECT_EQ(in.lines[l].front(), out.lines[l].front()) << "line " << l;
        EXPECT_EQ(in.lines[l].back(), out.lines[l].back()) << "line " << l;
    }
}

// --- exact predicates ---------------------------------------------------------------------

__extension__ typedef __int128 Int128;  // GCC's 128-bit integer, for exact determinants

TEST(Geometry, OrientationIsExactOnNearlyCollinearPoints) {
    // Points a ulp-sized step from the line through b and c, where the plain determinant is
    // mostly noise: compare with the exact determinant in 128-bit integers (all coordinates
    // are multiples of 2^-53).
    const double u = std::ldexp(1.0, -53);
    const Point2 b{12, 12}, c{24, 24};
    int wrong_naive = 0;
    for (int i = 0; i < 64; ++i)
        for (int j = 0; j < 64; ++j) {
            const Point2 a{0.5 + i * u, 0.5 + j * u};
            auto scaled = [&](double v) { return static_cast<Int128>(std::ldexp(v, 53)); };
            const Int128 det = (scaled(a.x) - scaled(c.x)) * (scaled(b.y) - scaled(c.y)) -
                               (scaled(a.y) - scaled(c.y)) * (scaled(b.x) - scaled(c.x));
            const int exact = (det > 0) - (det < 0);
            EXPECT_EQ(orientation(a, b, c), exact) << i << "," << j;
            const double naive = (a.x - c.x) * (b.y - c.y) - (a.y - c.y) * (b.x - c.x);
            if (((naive > 0) - (naive < 0)) != exact) ++wrong_naive;
        }
    EXPECT_GT(wrong_naive, 0) << "the configuration no longer tests the exact fallback";
}

TEST(Geometry, SegmentTestsSeeCrossingsTouchesAndOverlaps) {
    EXPECT_TRUE(segments_intersect({0, 0}, {2, 2}, {0, 2}, {2, 0}));
    EXPECT_TRUE(segments_cross_properly({0, 0}, {2, 2}, {0, 2}, {2, 0}));
    EXPECT_TRUE(segments_intersect({0, 0}, {2, 0}, {1, 0}, {1, 5}));  // T touch
    EXPECT_FALSE(segments_cross_properly({0, 0}, {2, 0}, {1, 0}, {1, 5}));
    EXPECT_TRUE(segments_intersect({0, 0}, {2, 0}, {2, 0}, {3, 1}));   // shared end point
    EXPECT_TRUE(segments_intersect({0, 0}, {2, 0}, {1, 0}, {3, 0}));   // collinear overlap
    EXPECT_FALSE(segments_intersect({0, 0}, {1, 0}, {2, 0}, {3, 0}));  // collinear apart
    EXPECT_FALSE(segments_intersect({0, 0}, {2, 0}, {0, 1}, {2, 1}));  // parallel
    EXPECT_FALSE(segments_intersect({0, 0}, {2, 2}, {3, 0}, {2, 0.9}));
    EXPECT_TRUE(adjacent_segments_overlap({0, 0}, {2, 0}, {1, 0}));
    EXPECT_FALSE(adjacent_segments_overlap({0, 0}, {2, 0}, {-1, 0}));
    EXPECT_FALSE(adjacent_segments_overlap({0, 0}, {2, 0}, {1, 1e-300}));
    EXPECT_TRUE(adjacent_segments_overlap({0, 0}, {0, 2}, {0, 1}));
    EXPECT_DOUBLE_EQ(distance2_to_segment({1, 1}, {0, 0}, {2, 0}), 1);
    EXPECT_DOUBLE_EQ(distance2_to_segment({3, 0}, {0, 0}, {2, 0}), 1);
}

TEST(RegionArea, ShoelaceOverTheWalkWithReversedLines) {
    PlanarMap map = split_square();
    map.lines[1] = {{0, 50}, {100, 50}};
    const double top = region_area(map, map.regions[0]);
    const double bottom = region_area(map, map.regions[1]);
    EXPECT_NEAR(std::abs(top), 5000, 1e-9);
    EXPECT_NEAR(std::abs(bottom), 5000, 1e-9);
    EXPECT_GT(top * bottom, 0) << "both walks turn the same way";
    Region reversed = map.regions[0];
    std::reverse(reversed.boundary.begin(), reversed.boundary.end());
    for (LineRef& ref : reversed.boundary) ref.reversed = !ref.reversed;
    EXPECT_NEAR(region_area(map, reversed), -top, 1e-9);
}

// --- smoothing ----------------------------------------------------------------------------

TEST(LineSmoothing, ZigZagInASquareLosesMostOfItsEnergy) {
    PlanarMap map;
    map.lines = {square(0, 0, 100), zigzag({10, 50}, {90, 50}, 2, 1.5)};
    map.line_layers = {"border", "river"};
    map.regions = {{"square", {{0, false}}}};
    const SmoothingParams params;
    SmoothingReport report;
    const PlanarMap out = smooth_lines(map, params, &report);
    const double before = line_energy(map.lines[1], map.lines[1], params);
    const double after = line_energy(out.lines[1], map.lines[1], params);
    EXPECT_LT(after, 0.5 * before) << before << " -> " << after;
    // The clutter itself, the curvature part, is nearly gone.
    SmoothingParams curvature_only = params;
    curvature_only.distortion_weight = 0;
    EXPECT_LT(line_energy(out.lines[1], map.lines[1], curvature_only),
              0.1 * line_energy(map.lines[1], map.lines[1], curvature_only));
    EXPECT_GT(report.accepted, 10u);
    EXPECT_LE(worst_area_change_by_geos(map, out), params.gamma);
    expect_end_points_kept(map, out);
    EXPECT_EQ(judge(out), judge(map));
}

TEST(LineSmoothing, OpenCurveKeepsTheAreaBetweenItAndItsChord) {
    // §4.3.4: every replacement keeps the area between its piece and the disc's chord, so the
    // area the whole open curve encloses with its own chord stays (a rounding error's worth).
    PlanarMap map;
    Polyline river = zigzag({0, 0}, {120, 0}, 2, 1.5);
    for (Point2& p : river) p.y += 8 * std::sin(p.x / 40);  // a meander to one side
    map.lines = {river};
    const PlanarMap out = smooth_lines(map, SmoothingParams{});
    const Region whole{"river", {{0, false}}};  // the line closed by its chord
    const double before = region_area(map, whole);
    ASSERT_GT(std::abs(before), 300.0) << "the test needs a real area";
    EXPECT_NEAR(region_area(out, whole), before, 1e-9 * std::abs(before));
    EXPECT_NE(out.lines[0], map.lines[0]);
}

TEST(LineSmoothing, SharedJaggedBorderKeepsBothAreasAndStaysOneLine) {
    const PlanarMap map = split_square();
    SmoothingParams params;
    SmoothingReport report;
    const PlanarMap out = smooth_lines(map, params, &report);
    ASSERT_EQ(out.lines.size(), 3u);
    ASSERT_EQ(out.regions.size(), 2u);
    expect_end_points_kept(map, out);
    EXPECT_LE(worst_area_change_by_geos(map, out), params.gamma);
    EXPECT_LE(report.worst_area_change, params.gamma);
    // The two regions still tile the square: their common border is the same line.
    EXPECT_NEAR(test::geos_ring_area(ring_of(out, out.regions[0])) +
                    test::geos_ring_area(ring_of(out, out.regions[1])),
                10000, 1e-6);
    EXPECT_LT(line_energy(out.lines[1], map.lines[1], params),
              0.5 * line_energy(map.lines[1], map.lines[1], params));
    EXPECT_EQ(judge(out), judge(map));
}

TEST(LineSmoothing, LinesThatCrossOnceStillCrossExactlyOnce) {
    PlanarMap map;
    map.lines = {zigzag({0, 50}, {100, 50}, 2, 1.5), zigzag({51, 0}, {51, 100}, 2.5, 1.2)};
    const Topology before = judge(map);
    ASSERT_EQ(before.crossings.size(), 1u);
    ASSERT_EQ(before.crossings.begin()->second, 1);
    SmoothingReport report;
    const PlanarMap out = smooth_lines(map, SmoothingParams{}, &report);
    EXPECT_EQ(judge(out), before);
    EXPECT_LT(report.energy.back(), 0.8 * report.energy.front());
    expect_end_points_kept(map, out);
}

TEST(LineSmoothing, NarrowCorridorLinesNeverTouch) {
    // Two jagged lines whose teeth interlock: straightening either one alone would cut through
    // the other, so only replacements that keep them apart may be kept.
    PlanarMap map;
    map.lines = {zigzag({0, 0}, {100, 0}, 2, 1.6), zigzag({0, 1}, {100, 1}, 2, 1.6)};
    const Topology before = judge(map);
    ASSERT_TRUE(before.crossings.empty()) << "the fixture must start apart";
    SmoothingReport report;
    const PlanarMap out = smooth_lines(map, SmoothingParams{}, &report);
    EXPECT_EQ(judge(out), before);
    EXPECT_GT(report.accepted, 0u);
    EXPECT_LT(report.energy.back(), report.energy.front());
}

TEST(LineSmoothing, VeryJaggedLinesNeverCrossThemselves) {
    // Lines whose vertices, 0.7 px apart, jump up to ±1.9 px: a disc near its rim sees such a
    // line leave and come back, and a curve that replaces one piece can then cut the short
    // stretch outside the disc between the pieces. Only the exact test against all segments
    // (not just those of the disc's pieces) keeps every line simple. The seeds are ones whose
    // line crossed itself when that test was switched off.
    PlanarMap map;
    for (const std::uint64_t seed : {2082u, 2125u, 2367u, 3576u, 4289u}) {
        Noise noise(seed);
        Polyline line;
        for (int i = 0; i <= 40; ++i) {
            const double y = (i == 0 || i == 40) ? 0 : noise.uniform(-1.9, 1.9);
            line.push_back({i * 0.7, 20.0 * static_cast<double>(map.lines.size()) + y});
        }
        map.lines.push_back(line);
    }
    const Topology before = judge(map);
    ASSERT_EQ(before.non_simple, 0);
    ASSERT_TRUE(before.crossings.empty());
    SmoothingReport report;
    const PlanarMap out = smooth_lines(map, SmoothingParams{}, &report);
    EXPECT_EQ(judge(out), before);
    EXPECT_LT(report.energy.back(), 0.5 * report.energy.front());
}

TEST(LineSmoothing, NoisyGridGainsNoCrossingAndKeepsEveryArea) {
    // 10 × 10 regions: tall rows of 40 px and strips 1.5 px tall with interlocking banks.
    const PlanarMap map = noisy_grid(10, 10, 40, 2, 7, 0.8);
    const Topology before = judge(map);
    ASSERT_TRUE(before.crossings.empty());
    ASSERT_EQ(before.non_simple, 0);
    const SmoothingParams params;
    SmoothingReport report;
    const auto t0 = std::chrono::steady_clock::now();
    const PlanarMap out = smooth_lines(map, params, &report);
    const double seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::printf(
        "10x10 grid: %zu -> %zu vertices, %d passes, %llu/%llu kept, energy %.1f -> %.1f,"
        " %.3f s\n",
        report.vertices_before, report.vertices_after, report.iterations,
        static_cast<unsigned long long>(report.accepted),
        static_cast<unsigned long long>(report.attempted), report.energy.front(),
        report.energy.back(), seconds);
    EXPECT_EQ(judge(out), before);
    EXPECT_LE(worst_area_change_by_geos(map, out), params.gamma);
    EXPECT_LE(report.worst_area_change, params.gamma);
    EXPECT_LT(report.energy.back(), 0.7 * report.energy.front());
    for (std::size_t i = 0; i + 1 < report.energy.size(); ++i)
        EXPECT_LE(report.energy[i + 1], report.energy[i] * (1 + 1e-12)) << "pass " << i + 1;
    EXPECT_LE(max_segment_length(out), 1.0 + 1e-9) << "samples are at most a pixel apart";
    expect_end_points_kept(map, out);
}

TEST(LineSmoothing, TinyGammaIsNeverExceeded) {
    const PlanarMap map = noisy_grid(4, 4, 30, 1.5, 11);
    SmoothingParams params;
    params.gamma = 1e-9;
    SmoothingReport report;
    const PlanarMap out = smooth_lines(map, params, &report);
    EXPECT_LE(report.worst_area_change, params.gamma);
    for (const Region& region : map.regions) {
        const double a0 = region_area(map, region);
        EXPECT_LE(std::abs(region_area(out, region) - a0), params.gamma * std::abs(a0))
            << region.name;
    }
}

TEST(LineSmoothing, SameInputGivesTheSameOutput) {
    const PlanarMap map = noisy_grid(5, 5, 30, 1.5, 3);
    SmoothingReport r1, r2;
    const PlanarMap a = smooth_lines(map, SmoothingParams{}, &r1);
    const PlanarMap b = smooth_lines(map, SmoothingParams{}, &r2);
    EXPECT_EQ(a.lines, b.lines);
    EXPECT_EQ(r1.energy, r2.energy);
    EXPECT_EQ(r1.accepted, r2.accepted);
    EXPECT_EQ(r1.attempted, r2.attempted);
}

TEST(LineSmoothing, ReportAgreesWithTheOutput) {
    const PlanarMap map = noisy_grid(5, 5, 30, 1.5, 5);
    const SmoothingParams params;
    SmoothingReport report;
    const PlanarMap out = smooth_lines(map, params, &report);
    ASSERT_GE(report.iterations, 1);
    EXPECT_LE(report.iterations, params.max_iterations);
    ASSERT_EQ(report.energy.size(), static_cast<std::size_t>(report.iterations) + 1);
    EXPECT_DOUBLE_EQ(report.energy.front(), smoothing_energy(map, map, params));
    EXPECT_NEAR(report.energy.back(), smoothing_energy(out, map, params),
                1e-9 * report.energy.front());
    EXPECT_LE(report.accepted, report.attempted);
    EXPECT_GT(report.accepted, 0u);
    std::size_t before = 0, after = 0;
    for (const Polyline& l : map.lines) before += l.size();
    for (const Polyline& l : out.lines) after += l.size();
    EXPECT_EQ(report.vertices_before, before);
    EXPECT_EQ(report.vertices_after, after);
    double worst = 0;
    for (const Region& region : map.regions) {
        const double a0 = region_area(map, region);
        worst = std::max(worst, std::abs(region_area(out, region) - a0) / std::abs(a0));
    }
    EXPECT_DOUBLE_EQ(report.worst_area_change, worst);
    // It stopped because a pass fell below the relative drop, or at the pass limit.
    if (report.iterations < params.max_iterations) {
        const double last = report.energy[report.energy.size() - 2];
        EXPECT_LE(last - report.energy.back(), params.min_relative_drop * last);
    }
    EXPECT_EQ(out.regions.size(), map.regions.size());
    EXPECT_EQ(out.line_layers, map.line_layers);
}

TEST(LineSmoothing, RejectsParametersOutOfRange) {
    const PlanarMap map = split_square();
    auto with = [](auto change) {
        SmoothingParams p;
        change(p);
        return p;
    };
    EXPECT_THROW(smooth_lines(map, with([](SmoothingParams& p) { p.gamma = 0; })),
                 common::UsageError);
    EXPECT_THROW(smooth_lines(map, with([](SmoothingParams& p) { p.gamma = 1; })),
                 common::UsageError);
    EXPECT_THROW(smooth_lines(map, with([](SmoothingParams& p) { p.disc_radius_px = 0; })),
                 common::UsageError);
    EXPECT_THROW(smooth_lines(map, with([](SmoothingParams& p) { p.curvature_weight = -1; })),
                 common::UsageError);
    EXPECT_THROW(smooth_lines(map, with([](SmoothingParams& p) { p.max_iterations = 0; })),
                 common::UsageError);
}

TEST(LineSmoothing, EnergyCountsCurvatureAndDistortion) {
    // A right angle with unit segments: θ = π/2 over a mean length of 1.
    SmoothingParams params;
    params.distortion_weight = 0;
    const Polyline corner{{0, 0}, {1, 0}, {1, 1}};
    EXPECT_NEAR(line_energy(corner, corner, params), std::pow(std::numbers::pi / 2, 2), 1e-12);
    // A straight line 1 px off its original: d² = 1 times the mean length 1 per vertex.
    params.distortion_weight = 1;
    params.curvature_weight = 0;
    const Polyline shifted{{0, 1}, {1, 1}, {2, 1}, {3, 1}};
    const Polyline original{{0, 0}, {1, 0}, {2, 0}, {3, 0}};
    EXPECT_NEAR(line_energy(shifted, original, params), 2, 1e-12);
}

}  // namespace
}  // namespace fovea::client::map
