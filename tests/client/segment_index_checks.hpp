#pragma once
// Straightforward references for the smoothing's tests: the shoelace area (test_bezier_fit,
// test_disc_problem), and for the segment indexes (test_segment_grid*.cpp) each query the
// smoother makes, answered by a scan over every segment and compared with the index's answer,
// shared by the synthetic (unit) and the us-atlas (integration) tests.

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "client/map/geometry.hpp"
#include "client/map/planar_map.hpp"
#include "client/map/smoothing/line_network.hpp"
#include "client/map/smoothing/original_index.hpp"
#include "client/map/smoothing/segment_grid.hpp"

namespace fovea::client::map::smoothing::checks {

/// Signed area of the polygon closed from the last point to the first (shoelace about the
/// origin): counter-clockwise in (x, y) axes is positive.
inline double shoelace(const std::vector<Point2>& pts) {
    double twice = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        const Point2 p = pts[i], q = pts[(i + 1) % pts.size()];
        twice += p.x * q.y - q.x * p.y;
    }
    return twice / 2;
}

struct Seg {
    std::uint32_t id;
    Point2 a, b;
};

/// Every segment of `map`, numbered line by line in order.
inline std::vector<Seg> all_segments(const PlanarMap& map) {
    std::vector<Seg> out;
    for (const Polyline& line : map.lines)
        for (std::size_t i = 0; i + 1 < line.size(); ++i)
            out.push_back({static_cast<std::uint32_t>(out.size()), line[i], line[i + 1]});
    return out;
}

/// A grid holding `segs` under their ids.
inline SegmentGrid grid_of(const std::vector<Seg>& segs, Box bounds, double cell) {
    SegmentGrid grid(bounds, cell);
    for (const Seg& s : segs) grid.insert(s.id, s.a, s.b);
    return grid;
}

/// The disc query of the smoother's find_pieces: ids within distance r of c, through the grid
/// (ids_in_box, then the exact distance filter) and by a scan; they must be equal.
inline void expect_disc_query_exact(const SegmentGrid& grid, const std::vector<Seg>& segs, Point2 c,
                                    double r) {
    std::vector<std::uint32_t> from_grid;
    for (std::uint32_t id : grid.ids_in_box(c.x - r, c.y - r, c.x + r, c.y + r))
        if (distance2_to_segment(c, segs[id].a, segs[id].b) <= r * r) from_grid.push_back(id);
    std::vector<std::uint32_t> scan;
    for (const Seg& s : segs)
        if (distance2_to_segment(c, s.a, s.b) <= r * r) scan.push_back(s.id);
    ASSERT_EQ(from_grid, scan) << "disc at " << c.x << "," << c.y << " r " << r;
}

/// The crossing query of the smoother's clear_of_others: ids of segments meeting [a, b],
/// through for_each_near_segment and by a scan.
inline void expect_segment_query_exact(const SegmentGrid& grid, const std::vector<Seg>& segs,
                                       Point2 a, Point2 b) {
    std::vector<std::uint32_t> from_grid;
    grid.for_each_near_segment(a, b, [&](std::uint32_t id) {
        if (segments_intersect(a, b, segs[id].a, segs[id].b)) from_grid.push_back(id);
    });
    std::sort(from_grid.begin(), from_grid.end());
    from_grid.erase(std::unique(from_grid.begin(), from_grid.end()), from_grid.end());
    std::vector<std::uint32_t> scan;
    for (const Seg& s : segs)
        if (segments_intersect(a, b, s.a, s.b)) scan.push_back(s.id);
    ASSERT_EQ(from_grid, scan) << "segment " << a.x << "," << a.y << " " << b.x << "," << b.y;
}

/// The distortion query: the distance from p to line l of `map`, through the index and as
/// the minimum over the line's segments; equal to the last bit (the same values, minimised).
inline void expect_nearest_exact(const OriginalIndex& index, const PlanarMap& map, std::uint32_t l,
                                 Point2 p) {
    const Polyline& line = map.lines[l];
    double best = std::numeric_limits<double>::infinity();
    if (line.empty()) best = 0;
    if (line.size() == 1)
        best = (p.x - line[0].x) * (p.x - line[0].x) + (p.y - line[0].y) * (p.y - line[0].y);
    for (std::size_t i = 0; i + 1 < line.size(); ++i)
        best = std::min(best, distance2_to_segment(p, line[i], line[i + 1]));
    ASSERT_EQ(index.distance2(l, p), best) << "line " << l << " at " << p.x << "," << p.y;
}

/// The end-point query of the smoother's try_disc, through the network and by a scan.
inline void expect_end_point_query_exact(const LineNetwork& net, const PlanarMap& map, Point2 c,
                                         double reach) {
    bool scan = false;
    for (const Polyline& line : map.lines) {
        if (line.empty()) continue;
        for (const Point2& e : {line.front(), line.back()})
            if ((e.x - c.x) * (e.x - c.x) + (e.y - c.y) * (e.y - c.y) <= reach * reach) scan = true;
    }
    ASSERT_EQ(net.end_point_near(c, reach), scan) << c.x << "," << c.y << " reach " << reach;
}

}  // namespace fovea::client::map::smoothing::checks
