// The smoothing's segment indexes (client/map/smoothing/segment_grid.hpp, original_index.hpp,
// and the end points of line_network.hpp) on random geometry: every query the smoother makes
// gives the same answer as a brute-force scan over all segments, also for segments outside
// the grid's box (they fall into the border cells) and after segments are erased.

#include <gtest/gtest.h>

#include <random>

#include "tests/client/segment_index_checks.hpp"

namespace fovea::client::map::smoothing {
namespace {

using namespace checks;

// `lines` random walks of `steps` steps of up to `step` px, starting anywhere in
// [lo, hi]², so some leave it.
PlanarMap random_lines(std::mt19937_64& rng, int lines, int steps, double step, double lo,
                       double hi) {
    std::uniform_real_distribution<double> pos(lo, hi), d(-step, step);
    PlanarMap map;
    for (int l = 0; l < lines; ++l) {
        Polyline line{{pos(rng), pos(rng)}};
        for (int s = 0; s < steps; ++s)
            line.push_back({line.back().x + d(rng), line.back().y + d(rng)});
        map.lines.push_back(line);
    }
    return map;
}

TEST(SegmentGrid, DiscAndSegmentQueriesEqualABruteForceScan) {
    std::mt19937_64 rng(11);
    const PlanarMap map = random_lines(rng, 40, 60, 3, 0, 200);
    const std::vector<Seg> segs = all_segments(map);
    std::uniform_real_distribution<double> pos(-20, 220), radius(0.5, 12), d(-8, 8);
    // A grid over the map itself, and one over a smaller box: outside, the border cells.
    for (const Box box : {bounds_of(map, 12), Box{50, 50, 150, 150}}) {
        for (double cell : {1.0, 6.0, 25.0}) {
            const SegmentGrid grid = grid_of(segs, box, cell);
            for (int q = 0; q < 300; ++q) {
                const Point2 c{pos(rng), pos(rng)};
                expect_disc_query_exact(grid, segs, c, radius(rng));
                expect_segment_query_exact(grid, segs, c, {c.x + d(rng), c.y + d(rng)});
            }
        }
    }
}

TEST(SegmentGrid, QueriesStayExactAfterErasingSegments) {
    std::mt19937_64 rng(12);
    const PlanarMap map = random_lines(rng, 20, 50, 3, 0, 100);
    std::vector<Seg> segs = all_segments(map);
    SegmentGrid grid = grid_of(segs, bounds_of(map, 6), 6);
    // Erase every third segment; the scan then skips them too.
    std::vector<Seg> kept;
    for (const Seg& s : segs) {
        if (s.id % 3 == 0)
            grid.erase(s.id, s.a, s.b);
        else
            kept.push_back(s);
    }
    std::uniform_real_distribution<double> pos(0, 100), radius(0.5, 10);
    for (int q = 0; q < 300; ++q) {
        const Point2 c{pos(rng), pos(rng)};
        const double r = radius(rng);
        std::vector<std::uint32_t> from_grid;
        for (std::uint32_t id : grid.ids_in_box(c.x - r, c.y - r, c.x + r, c.y + r)) {
            ASSERT_NE(id % 3, 0u) << "an erased segment is still listed";
            if (distance2_to_segment(c, segs[id].a, segs[id].b) <= r * r) from_grid.push_back(id);
        }
        std::vector<std::uint32_t> scan;
        for (const Seg& s : kept)
            if (distance2_to_segment(c, s.a, s.b) <= r * r) scan.push_back(s.id);
        ASSERT_EQ(from_grid, scan);
    }
}

TEST(OriginalIndex, NearestSegmentOfALineEqualsABruteForceScan) {
    std::mt19937_64 rng(13);
    PlanarMap map = random_lines(rng, 30, 80, 2, 0, 300);
    map.lines.push_back({});            // an empty line: distance 0
    map.lines.push_back({{150, 150}});  // a single point
    std::uniform_real_distribution<double> near(-3, 3), far(-400, 700);
    for (double cell : {1.0, 6.0}) {
        const OriginalIndex index(map, cell);
        for (std::uint32_t l = 0; l < map.lines.size(); ++l) {
            for (int q = 0; q < 40; ++q) {
                // Near a vertex of the line (the rings) and anywhere (the whole-line scan).
                Point2 p{far(rng), far(rng)};
                if (q % 2 == 0 && !map.lines[l].empty()) {
                    const Polyline& line = map.lines[l];
                    const Point2 v = line[rng() % line.size()];
                    p = {v.x + near(rng), v.y + near(rng)};
                }
                expect_nearest_exact(index, map, l, p);
            }
        }
    }
}

TEST(LineNetwork, EndPointQueryEqualsABruteForceScan) {
    std::mt19937_64 rng(14);
    const PlanarMap map = random_lines(rng, 60, 10, 3, 0, 150);
    const OriginalIndex index(map, 6);
    const LineNetwork net(map, index, 6);
    std::uniform_real_distribution<double> pos(-10, 160), reach(0.1, 12);
    for (int q = 0; q < 2000; ++q)
        expect_end_point_query_exact(net, map, {pos(rng), pos(rng)}, reach(rng));
}

}  // namespace
}  // namespace fovea::client::map::smoothing
