// One disc sub-problem of the line smoothing (client/map/smoothing/disc_problem.hpp, thesis
// §4.3.2–4.3.3), on its own: discs that are no sub-problem are refused (three pieces, a line
// ending inside, two pieces meeting twice or touching), and on jagged corridors and a jagged
// ring every combination the problem calls valid, spliced in, keeps the map's topology —
// judged by a brute-force O(n²) scan over all pairs of segments — keeps the area each piece
// cuts from the disc, and keeps every region within γ. Some combinations it refuses do cross,
// so the checks have teeth.

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "client/map/geometry.hpp"
#include "client/map/smoothing/disc_problem.hpp"
#include "tests/client/segment_index_checks.hpp"

namespace fovea::client::map::smoothing {
namespace {

// From a to b, densified to segments under 1 px, each interior vertex pushed sideways by up
// to `amplitude` px (0: straight), fading towards the ends so that lines joined at a corner
// do not cross there.
Polyline jagged(Point2 a, Point2 b, double amplitude, std::mt19937_64& rng) {
    std::uniform_real_distribution<double> u(-1, 1);
    const double len = std::hypot(b.x - a.x, b.y - a.y);
    const int n = static_cast<int>(std::ceil(len / 0.9));
    const Point2 normal{-(b.y - a.y) / len, (b.x - a.x) / len};
    Polyline line;
    for (int i = 0; i <= n; ++i) {
        const double t = static_cast<double>(i) / n;
        const double off =
            (i == 0 || i == n) ? 0 : amplitude * std::sin(std::numbers::pi * t) * u(rng);
        line.push_back(
            {a.x + t * (b.x - a.x) + off * normal.x, a.y + t * (b.y - a.y) + off * normal.y});
    }
    line.front() = a;
    line.back() = b;
    return line;
}

Polyline shifted(const Polyline& line, double dx, double dy) {
    Polyline out;
    for (const Point2& p : line) out.push_back({p.x + dx, p.y + dy});
    return out;
}

// Contacts between every pair of segments of the map, by line pair (a line with itself
// included), by a scan over all pairs: consecutive segments of a line (also the last and the
// first of a closed line) count only when they overlap beyond their shared vertex.
std::map<std::pair<std::uint32_t, std::uint32_t>, int> contacts(const PlanarMap& map) {
    struct Seg {
        std::uint32_t line;
        std::size_t index, count;
        Point2 a, b;
    };
    std::vector<Seg> segs;
    for (std::uint32_t l = 0; l < map.lines.size(); ++l) {
        const Polyline& line = map.lines[l];
        for (std::size_t i = 0; i + 1 < line.size(); ++i)
            segs.push_back({l, i, line.size() - 1, line[i], line[i + 1]});
    }
    std::map<std::pair<std::uint32_t, std::uint32_t>, int> out;
    for (std::size_t i = 0; i < segs.size(); ++i)
        for (std::size_t j = i + 1; j < segs.size(); ++j) {
            const Seg& s = segs[i];
            const Seg& t = segs[j];
            bool touch = false;
            const bool closed = map.lines[s.line].front() == map.lines[s.line].back();
            if (s.line == t.line && t.index == s.index + 1)
                touch = adjacent_segments_overlap(s.b, s.a, t.b);
            else if (s.line == t.line && closed && s.index == 0 && t.index + 1 == t.count)
                touch = adjacent_segments_overlap(s.a, s.b, t.a);
            else
                touch = segments_intersect(s.a, s.b, t.a, t.b);
            if (touch) ++out[{s.line, t.line}];
        }
    return out;
}

using checks::shoelace;

TEST(DiscProblem, RefusesThreePiecesThroughTheDisc) {
    std::mt19937_64 rng(1);
    PlanarMap map;
    for (double y : {-2.0, 0.0, 2.0}) map.lines.push_back(jagged({0, y}, {40, y}, 0.3, rng));
    const SmoothingParams params;
    const OriginalIndex index(map, 6);
    const LineNetwork net(map, index, 6);
    DiscProblem disc(net, index, params, {20, 0}, 6);
    EXPECT_FALSE(disc.find_pieces());
    DiscProblem small(net, index, params, {20, 1}, 1.5);
    EXPECT_TRUE(small.find_pieces()) << "a disc that holds two of them is one";
    EXPECT_EQ(small.pieces().size(), 2u);
}

TEST(DiscProblem, RefusesALineThatEndsInside) {
    std::mt19937_64 rng(2);
    PlanarMap map;
    map.lines.push_back(jagged({20, 0}, {40, 0}, 0.3, rng));
    const SmoothingParams params;
    const OriginalIndex index(map, 6);
    const LineNetwork net(map, index, 6);
    DiscProblem disc(net, index, params, {23, 0}, 6);
    EXPECT_FALSE(disc.find_pieces());
}

TEST(DiscProblem, RefusesPiecesThatMeetTwiceOrTouch) {
    std::mt19937_64 rng(3);
    const SmoothingParams params;
    // B dips through A twice inside the disc.
    {
        PlanarMap map;
        map.lines.push_back(jagged({0, 0}, {40, 0}, 0.2, rng));
        Polyline b = jagged({16, -12}, {18, 2}, 0, rng);
        const Polyline mid = jagged({18, 2}, {22, 2}, 0, rng);
        const Polyline up = jagged({22, 2}, {24, -12}, 0, rng);
        b.insert(b.end(), mid.begin() + 1, mid.end());
        b.insert(b.end(), up.begin() + 1, up.end());
        map.lines.push_back(b);
        const OriginalIndex index(map, 6);
        const LineNetwork net(map, index, 6);
        DiscProblem disc(net, index, params, {20, 0}, 6);
        ASSERT_TRUE(disc.find_pieces());
        ASSERT_EQ(disc.pieces().size(), 2u);
        EXPECT_FALSE(disc.contacts_allowed());
    }
    // B touches A at one of A's vertices: one contact, not a proper crossing.
    {
        PlanarMap map;
        map.lines.push_back(jagged({0, 0}, {40, 0}, 0, rng));
        const Point2 v = map.lines[0][map.lines[0].size() / 2];
        Polyline b = jagged({v.x - 8, v.y - 10}, v, 0, rng);
        const Polyline back = jagged(v, {v.x + 8, v.y - 10}, 0, rng);
        b.insert(b.end(), back.begin() + 1, back.end());
        map.lines.push_back(b);
        const OriginalIndex index(map, 6);
        const LineNetwork net(map, index, 6);
        DiscProblem disc(net, index, params, {v.x, v.y}, 6);
        ASSERT_TRUE(disc.find_pieces());
        ASSERT_EQ(disc.pieces().size(), 2u);
        EXPECT_FALSE(disc.contacts_allowed());
    }
    // B crosses A once, properly: a sub-problem.
    {
        PlanarMap map;
        map.lines.push_back(jagged({0, 0}, {40, 0}, 0.3, rng));
        map.lines.push_back(jagged({19.7, -12}, {20.3, 12}, 0.3, rng));
        const OriginalIndex index(map, 6);
        const LineNetwork net(map, index, 6);
        DiscProblem disc(net, index, params, {20, 0}, 6);
        ASSERT_TRUE(disc.find_pieces());
        EXPECT_TRUE(disc.contacts_allowed());
    }
}

// Jagged corridors (a line and its copy shifted by less than its own amplitude, so their
// teeth interlock), a line crossing them, and a jagged ring that bounds a region.
PlanarMap corridor_map(std::uint64_t seed) {
    std::mt19937_64 rng(seed);
    PlanarMap map;
    const Polyline a = jagged({0, 0}, {36, 0}, 1.2, rng);
    map.lines.push_back(a);
    map.lines.push_back(shifted(a, 0, 0.6));
    map.lines.push_back(jagged({18.3, -14}, {17.7, 16}, 1.0, rng));
    Polyline ring;
    const Point2 corners[] = {{50, -6}, {62, -6}, {62, 6}, {50, 6}, {50, -6}};
    for (int k = 0; k < 4; ++k) {
        const Polyline side = jagged(corners[k], corners[k + 1], 1.5, rng);
        ring.insert(ring.end(), ring.empty() ? side.begin() : side.begin() + 1, side.end());
    }
    map.lines.push_back(ring);
    map.regions.push_back({"ring", {{3, false}}, 0});
    return map;
}

TEST(DiscProblem, ValidReplacementsKeepTopologyAndAreasByBruteForce) {
    int valid = 0, refused_crossing = 0;
    for (std::uint64_t seed = 1; seed <= 3; ++seed) {
        const PlanarMap map = corridor_map(seed);
        const auto contacts_before = contacts(map);
        // The premise: no line touches itself (a self-crossing inside one piece is not among
        // the constraints: the smoother may straighten it away).
        for (const auto& [pair, n] : contacts_before) ASSERT_NE(pair.first, pair.second) << n;
        SmoothingParams params;
        params.gamma = 0.01;
        const OriginalIndex index(map, 6);
        const LineNetwork net(map, index, 6);
        for (double r : {6.0, 3.0}) {
            for (std::uint32_t l = 0; l < map.lines.size(); ++l) {
                for (std::uint32_t v = net.first(l); v != none; v = net.vertex(v).next) {
                    if (v % 3 != 0) continue;
                    const Point2 c = net.vertex(v).p;
                    if (net.end_point_near(c, r + 1e-2)) continue;
                    DiscProblem disc(net, index, params, c, r);
                    if (!disc.find_pieces() || !disc.has_moving_piece() ||
                        !disc.pieces_compatible() || !disc.contacts_allowed())
                        continue;
                    disc.make_candidates();
                    for (const Combination& combo : disc.combinations()) {
                        LineNetwork after = net;
                        const int chosen[2] = {combo.a, combo.b};
                        for (std::size_t i = 0; i < disc.pieces().size(); ++i) {
                            if (chosen[i] < 0) continue;
                            const Candidate& cand = disc.candidates(i)[chosen[i]];
                            // The piece cuts the same area from the disc.
                            const double old_area = shoelace(disc.pieces()[i].inner_old);
                            ASSERT_NEAR(shoelace(cand.inner), old_area, 1e-6 * (1 + r * r));
                            apply_replacement(after, c, disc.pieces()[i], cand, 1);
                        }
                        const PlanarMap out = after.to_map();
                        const bool kept = contacts(out) == contacts_before;
                        const double a0 = region_area(map, map.regions[0]);
                        const double a1 = region_area(out, map.regions[0]);
                        if (disc.valid(combo)) {
                            ++valid;
                            ASSERT_TRUE(kept) << "seed " << seed << " disc " << c.x << "," << c.y;
                            ASSERT_LE(std::abs(a1 - a0), params.gamma * std::abs(a0));
                        } else if (!kept) {
                            ++refused_crossing;
                        }
                    }
                }
            }
        }
    }
    EXPECT_GT(valid, 20);
    EXPECT_GT(refused_crossing, 0) << "some refused replacements would have crossed";
}

}  // namespace
}  // namespace fovea::client::map::smoothing
