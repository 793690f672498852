// PlanarMap helpers: see planar_map.hpp.

#include "client/map/planar_map.hpp"

#include <cstddef>

#include "common/util/errors.hpp"

namespace fovea::client::map {

double region_area(const PlanarMap& map, const Region& region) {
    // Shoelace over the walk of the boundary. The sum of cross products is taken relative to
    // the walk's first point, which keeps the terms small (pixel coordinates far from the
    // origin would otherwise cancel catastrophically); a closed walk's area does not depend on
    // that choice. A gap between consecutive lines is closed by its straight segment.
    bool have_origin = false;
    Point2 origin{};
    Point2 last{};
    double twice = 0;
    auto add = [&](const Point2& p) {
        if (!have_origin) {
            origin = p;
            last = p;
            have_origin = true;
            return;
        }
        const double ax = last.x - origin.x;
        const double ay = last.y - origin.y;
        const double bx = p.x - origin.x;
        const double by = p.y - origin.y;
        twice += ax * by - ay * bx;
        last = p;
    };
    for (const LineRef& ref : region.boundary) {
        FOVEA_CHECK(ref.line < map.lines.size());
        const Polyline& line = map.lines[ref.line];
        const std::size_t n = line.size();
        for (std::size_t i = 0; i < n; ++i) add(line[ref.reversed ? n - 1 - i : i]);
    }
    if (have_origin) add(origin);
    return twice / 2;
}

}  // namespace fovea::client::map
