#pragma once
// An independent judge of map topology for the tests: GEOS (libgeos-dev) counts the contacts
// between lines and finds the lines that cross themselves, and measures region areas, with
// none of fovea's own geometry code.

#include <map>
#include <ostream>
#include <utility>

#include "client/map/planar_map.hpp"

namespace fovea::test {

using client::map::PlanarMap;
using client::map::Polyline;
using client::map::Region;

/// Contacts between different lines (not counting end points they share) and lines that are
/// not simple.
struct Topology {
    std::map<std::pair<std::size_t, std::size_t>, int> crossings;  ///< line pair → contacts
    int non_simple = 0;                                            ///< lines crossing themselves
    bool operator==(const Topology&) const = default;
};
void PrintTo(const Topology& t, std::ostream* os);

/// Judges a map with GEOS.
Topology judge(const PlanarMap& map);
/// A region's boundary as one closed ring.
Polyline ring_of(const PlanarMap& map, const Region& region);
/// The worst |ΔA| / A over the regions of `before` (same regions in `after`), GEOS areas;
/// regions of less than `min_area` px² are skipped.
double worst_area_change_by_geos(const PlanarMap& before, const PlanarMap& after,
                                 double min_area = 0);
/// GEOS's area of a closed ring.
double geos_ring_area(const Polyline& ring);
/// Whether GEOS finds `p` strictly inside the polygon of a closed ring.
bool geos_ring_contains(const Polyline& ring, const client::map::Point2& p);

}  // namespace fovea::test
