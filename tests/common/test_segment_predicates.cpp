// The shared exact segment predicates (common/geo/segment_predicates.hpp, issue 13) against an
// independent reference: exact big-integer and rational arithmetic (Boost.Multiprecision)
// with a different method — the parametric solution of a + t(b − a) = c + u(d − c) — on
// random, nearly collinear and degenerate cases (collinear, touching end points, overlapping,
// zero-length segments), for 64-bit integer points up to the documented bound and for
// doubles.

#include <gtest/gtest.h>

#include <boost/multiprecision/cpp_int.hpp>
#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "common/geo/segment_predicates.hpp"
#include "common/geo/tile_pyramid.hpp"
#include "common/util/errors.hpp"

namespace fovea::common::geo {
namespace {

struct IntPoint {
    std::int64_t x = 0, y = 0;
};
struct RealPoint {
    double x = 0, y = 0;
};

using Rational = boost::multiprecision::cpp_rational;

// Exact coordinates: every int64 and every finite double is a rational.
struct Exact {
    Rational x, y;
};
template <class P>
Exact exact(const P& p) {
    return {Rational(p.x), Rational(p.y)};
}
Exact operator-(const Exact& a, const Exact& b) { return {a.x - b.x, a.y - b.y}; }
Rational cross(const Exact& a, const Exact& b) { return a.x * b.y - a.y * b.x; }
Rational dot(const Exact& a, const Exact& b) { return a.x * b.x + a.y * b.y; }
bool same(const Exact& a, const Exact& b) { return a.x == b.x && a.y == b.y; }
int sign(const Rational& v) { return v > 0 ? 1 : (v < 0 ? -1 : 0); }

// Whether point p lies on the closed segment [a, b] (a may equal b).
bool on_segment(const Exact& p, const Exact& a, const Exact& b) {
    if (same(a, b)) return same(p, a);
    return cross(b - a, p - a) == 0 && dot(p - a, p - b) <= 0;
}

struct Reference {
    bool intersect = false;
    bool proper = false;
};

// The parametric solution, with the parallel and degenerate cases apart.
Reference reference(const Exact& a, const Exact& b, const Exact& c, const Exact& d) {
    const Exact r = b - a, s = d - c, q = c - a;
    const Rational denom = cross(r, s);
    if (denom != 0) {
        const Rational t = cross(q, s) / denom;
        const Rational u = cross(q, r) / denom;
        return {t >= 0 && t <= 1 && u >= 0 && u <= 1, t > 0 && t < 1 && u > 0 && u < 1};
    }
    // Parallel or degenerate: they meet only if an end point of one lies on the other.
    const bool meet =
        on_segment(a, c, d) || on_segment(b, c, d) || on_segment(c, a, b) || on_segment(d, a, b);
    return {meet, false};
}

template <class P>
void expect_agrees(const P& a, const P& b, const P& c, const P& d) {
    const Exact ea = exact(a), eb = exact(b), ec = exact(c), ed = exact(d);
    ASSERT_EQ(orientation(a, b, c), sign(cross(eb - ea, ec - ea)))
        << a.x << "," << a.y << " " << b.x << "," << b.y << " " << c.x << "," << c.y;
    const Reference ref = reference(ea, eb, ec, ed);
    ASSERT_EQ(segments_intersect(a, b, c, d), ref.intersect)
        << a.x << "," << a.y << " " << b.x << "," << b.y << " " << c.x << "," << c.y << " " << d.x
        << "," << d.y;
    ASSERT_EQ(segments_cross_properly(a, b, c, d), ref.proper)
        << a.x << "," << a.y << " " << b.x << "," << b.y << " " << c.x << "," << c.y << " " << d.x
        << "," << d.y;
    // [a, b] and [a, c] share a: do they share more?
    const bool overlap = cross(eb - ea, ec - ea) == 0 && dot(eb - ea, ec - ea) > 0;
    ASSERT_EQ(adjacent_segments_overlap(a, b, c), overlap)
        << a.x << "," << a.y << " " << b.x << "," << b.y << " " << c.x << "," << c.y;
}

TEST(SegmentPredicates, IntegerGridCasesEqualTheRationalReference) {
    // Every configuration of four points on a 4 × 3 grid would be 12^4 = 20736 cases: all
    // the collinear, touching, overlapping and zero-length ones such a grid holds.
    std::vector<IntPoint> grid;
    for (std::int64_t x = -1; x <= 2; ++x)
        for (std::int64_t y = -1; y <= 1; ++y) grid.push_back({x, y});
    for (const auto& a : grid)
        for (const auto& b : grid)
            for (const auto& c : grid)
                for (const auto& d : grid) expect_agrees(a, b, c, d);
}

TEST(SegmentPredicates, IntegerCasesUpToTheBoundEqualTheRationalReference) {
    std::mt19937_64 rng(13);
    const std::int64_t m = max_exact_integer;
    std::uniform_int_distribution<std::int64_t> any(-m, m);
    std::uniform_int_distribution<std::int64_t> quarter(-m / 4, m / 4);
    std::uniform_int_distribution<std::int64_t> small(-3, 3);
    for (int i = 0; i < 4000; ++i) {
        // Random points anywhere in range, and their extremes.
        IntPoint a{any(rng), any(rng)}, b{any(rng), any(rng)}, c{any(rng), any(rng)},
            d{any(rng), any(rng)};
        expect_agrees(a, b, c, d);
        expect_agrees(IntPoint{m, -m}, IntPoint{-m, m}, c, IntPoint{-m, -m});
        // Nearly collinear: c and d near points of the line through a and b, a step of
        // (b − a) / 2^k apart (from a quarter of the range, so that four steps stay in it),
        // and exactly collinear ones.
        a = {quarter(rng), quarter(rng)};
        b = {quarter(rng), quarter(rng)};
        const int k = static_cast<int>(rng() % 8) + 1;
        const std::int64_t sx = (b.x / 2 - a.x / 2) >> k, sy = (b.y / 2 - a.y / 2) >> k;
        const std::int64_t j = small(rng);
        IntPoint cn{a.x + j * sx + small(rng), a.y + j * sy + small(rng)};
        IntPoint dn{a.x + (j + 1) * sx, a.y + (j + 1) * sy};
        IntPoint bn{a.x + 2 * sx, a.y + 2 * sy};
        expect_agrees(a, bn, cn, dn);
        expect_agrees(a, bn, dn, IntPoint{a.x + 3 * sx, a.y + 3 * sy});
        expect_agrees(a, bn, bn, dn);
    }
}

TEST(SegmentPredicates, DoubleCasesEqualTheRationalReference) {
    std::mt19937_64 rng(7);
    std::uniform_real_distribution<double> px(-600, 600);
    std::uniform_int_distribution<int> small(-2, 2);
    for (int i = 0; i < 4000; ++i) {
        const RealPoint a{px(rng), px(rng)}, b{px(rng), px(rng)}, c{px(rng), px(rng)},
            d{px(rng), px(rng)};
        expect_agrees(a, b, c, d);
        // Points on the line through a and b, rounded: collinear to within an ulp, so the
        // filter falls through to the exact expansion.
        auto on_line = [&](double t) {
            return RealPoint{a.x + t * (b.x - a.x), a.y + t * (b.y - a.y)};
        };
        const RealPoint c1 = on_line(0.3), d1 = on_line(0.7), e1 = on_line(1.5);
        expect_agrees(a, b, c1, d1);
        expect_agrees(a, b, d1, e1);
        expect_agrees(a, c1, b, e1);
        // A point nudged by one ulp either side of a segment through it.
        const RealPoint m1 = on_line(0.5);
        const RealPoint up{m1.x, std::nextafter(m1.y, 1e300)};
        const RealPoint down{m1.x, std::nextafter(m1.y, -1e300)};
        expect_agrees(a, b, up, down);
        expect_agrees(up, down, a, b);
        // Touching end points and small-grid degeneracies, scaled and shifted.
        const double s = px(rng);
        auto g = [&]() { return RealPoint{s + small(rng) * 0.5, s + small(rng) * 0.25}; };
        expect_agrees(g(), g(), g(), g());
        expect_agrees(a, b, b, g());
    }
}

TEST(SegmentPredicates, DoubleOrientationIsExactWhereThePlainDeterminantIsNot) {
    // Shewchuk's classic: points of y = x near (0.5, 0.5), a lattice of ulps apart; the
    // plain determinant gets many signs wrong here.
    const RealPoint b{12, 12}, c{24, 24};
    const double u = std::ldexp(1.0, -53);
    int naive_wrong = 0;
    for (int i = 0; i < 64; ++i)
        for (int j = 0; j < 64; ++j) {
            const RealPoint a{0.5 + i * u, 0.5 + j * u};
            const Exact ea = exact(a), eb = exact(b), ec = exact(c);
            const int truth = sign(cross(eb - ea, ec - ea));
            ASSERT_EQ(orientation(a, b, c), truth) << i << " " << j;
            const double naive = (a.x - c.x) * (b.y - c.y) - (a.y - c.y) * (b.x - c.x);
            naive_wrong += (naive > 0) - (naive < 0) != truth;
        }
    EXPECT_GT(naive_wrong, 0) << "the case must be one the plain determinant fails";
}

TEST(SegmentPredicates, TilePyramidRefusesAGridBeyondTheExactBound) {
    MapData map;
    map.arcs.push_back({{0, 0}, {1, 1}, {2, 0}});
    PyramidOptions ok;
    ok.zooms = 16;
    ok.units_per_tile = max_exact_integer >> 15;  // the largest extent the predicates allow
    EXPECT_NO_THROW(TilePyramid::build(map, ok));
    PyramidOptions too_wide = ok;
    too_wide.units_per_tile += 1;
    EXPECT_THROW(TilePyramid::build(map, too_wide), UsageError);
}

}  // namespace
}  // namespace fovea::common::geo
