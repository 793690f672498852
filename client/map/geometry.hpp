#pragma once
// Exact planar predicates for the line smoothing (thesis §4.3.2: a replacement is kept only if
// it creates no intersection): the topology test must not be fooled by rounding, so every
// yes/no answer here is exact for finite double coordinates. They are the shared templates of
// common/geo/segment_predicates.hpp (which the tile pyramid uses for its integer grid) taken
// at Point2; that header says how they stay exact.

#include "client/map/planar_map.hpp"

namespace fovea::client::map {

/// Sign of the turn a → b → c: +1 when c lies to the left of the directed line a→b in (x, y)
/// axes (counter-clockwise if y points up), −1 to the right, 0 exactly collinear. Exact.
int orientation(Point2 a, Point2 b, Point2 c);

/// Whether the closed segments [a, b] and [c, d] share at least one point (a crossing, a
/// touch, a shared end point or a collinear overlap). Exact.
bool segments_intersect(Point2 a, Point2 b, Point2 c, Point2 d);

/// Whether [a, b] and [c, d] cross at a single point interior to both (no end point lies on
/// the other segment). Exact.
bool segments_cross_properly(Point2 a, Point2 b, Point2 c, Point2 d);

/// For two segments [s, p] and [s, q] that share the end point s: whether they share any
/// other point, i.e. they are collinear and leave s on the same side. Exact.
bool adjacent_segments_overlap(Point2 s, Point2 p, Point2 q);

/// Squared Euclidean distance (pixels²) from p to the closed segment [a, b].
double distance2_to_segment(Point2 p, Point2 a, Point2 b);

}  // namespace fovea::client::map
