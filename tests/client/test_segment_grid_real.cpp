// The smoothing's segment indexes on real borders: us-atlas counties-10m through the fisheye
// (fovea in Hartford, d = 3; Connecticut at 80 km and all US counties at 5000 km, as the map
// pipeline test), every query the smoother makes — segments within a disc, segments meeting
// a segment, the nearest segment of a line, end points near a disc — equal to a brute-force
// scan over all segments.

#include <gtest/gtest.h>

#include <random>

#include "client/map/map_view.hpp"
#include "common/geo/map_data.hpp"
#include "tests/client/segment_index_checks.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::client::map::smoothing {
namespace {

using namespace checks;

PlanarMap fisheye_counties(const std::string& where, double extent_km) {
    static const common::geo::MapData counties =
        common::geo::read_map(test::require_dataset("counties-10m.json"));
    const Fisheye fisheye({-72.6851, 41.7637}, 3, extent_km, 512);
    return fisheye_view(counties, FeatureFilter::parse("counties,states", where), fisheye);
}

void expect_every_query_exact(const PlanarMap& map, int stride) {
    ASSERT_FALSE(map.lines.empty());
    const std::vector<Seg> segs = all_segments(map);
    std::mt19937_64 rng(15);
    std::uniform_real_distribution<double> jitter(-4, 4);
    // The smoother's grid: cells of the disc radius over the map widened by two radii.
    for (double r : {6.0, 3.0, 1.5}) {
        const SegmentGrid grid = grid_of(segs, bounds_of(map, 2 * 6.0), 6.0);
        for (std::size_t i = 0; i < segs.size(); i += stride) {
            const Point2 c{segs[i].a.x + jitter(rng), segs[i].a.y + jitter(rng)};
            expect_disc_query_exact(grid, segs, c, r);
            expect_segment_query_exact(grid, segs, c, {c.x + jitter(rng), c.y + jitter(rng)});
        }
    }
    const OriginalIndex index(map, 6.0);
    for (std::uint32_t l = 0; l < map.lines.size(); ++l) {
        const Polyline& line = map.lines[l];
        for (std::size_t i = 0; i < line.size(); i += stride)
            expect_nearest_exact(index, map, l, {line[i].x + jitter(rng), line[i].y + jitter(rng)});
    }
    const LineNetwork net(map, index, 6.0);
    for (std::size_t i = 0; i < segs.size(); i += stride)
        expect_end_point_query_exact(net, map, segs[i].a, 6.01);
}

TEST(SegmentGridReal, ConnecticutQueriesEqualABruteForceScan) {
    expect_every_query_exact(fisheye_counties("id^=09", 80), 7);
}

TEST(SegmentGridReal, AllUsCountiesQueriesEqualABruteForceScan) {
    expect_every_query_exact(fisheye_counties("", 5000), 251);
}

}  // namespace
}  // namespace fovea::client::map::smoothing
