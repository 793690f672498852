// The smoothing's predicates at Point2: see geometry.hpp.

#include "client/map/geometry.hpp"

#include <algorithm>

#include "common/geo/segment_predicates.hpp"

namespace fovea::client::map {

int orientation(Point2 a, Point2 b, Point2 c) { return common::geo::orientation(a, b, c); }

bool segments_intersect(Point2 a, Point2 b, Point2 c, Point2 d) {
    return common::geo::segments_intersect(a, b, c, d);
}

bool segments_cross_properly(Point2 a, Point2 b, Point2 c, Point2 d) {
    return common::geo::segments_cross_properly(a, b, c, d);
}

bool adjacent_segments_overlap(Point2 s, Point2 p, Point2 q) {
    return common::geo::adjacent_segments_overlap(s, p, q);
}

double distance2_to_segment(Point2 p, Point2 a, Point2 b) {
    const double dx = b.x - a.x;
    const double dy = b.y - a.y;
    const double len2 = dx * dx + dy * dy;
    double t = 0;
    if (len2 > 0) t = std::clamp(((p.x - a.x) * dx + (p.y - a.y) * dy) / len2, 0.0, 1.0);
    const double ex = a.x + t * dx - p.x;
    const double ey = a.y + t * dy - p.y;
    return ex * ex + ey * ey;
}

}  // namespace fovea::client::map
