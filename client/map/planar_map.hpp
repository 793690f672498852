#pragma once
// PlanarMap: a map after the fisheye, in pixel coordinates (origin top-left, y down) — what
// the line smoothing works on and the drawing draws (issue 5).
//
// Each shared border is one line, stored once; regions are cycles of line references. Line
// end points are where borders meet: the smoothing never moves them.

#include <cstdint>
#include <string>
#include <vector>

namespace fovea::client::map {

struct Point2 {
    double x = 0;
    double y = 0;
    bool operator==(const Point2&) const = default;
};

using Polyline = std::vector<Point2>;

struct LineRef {
    std::uint32_t line = 0;
    bool reversed = false;
};

/// A closed region: line references walked in order, ending where they start.
struct Region {
    std::string name;  ///< the feature's id or name, for reports
    std::vector<LineRef> boundary;
    /// Index of its feature in the MapData it was made from (fills and names read its
    /// properties); rings of one feature share it.
    std::uint32_t feature = 0;
};

struct PlanarMap {
    std::vector<Polyline> lines;
    std::vector<Region> regions;
    /// Layer of each line (parallel to lines), for drawing styles.
    std::vector<std::string> line_layers;
};

/// Signed area (shoelace ½ Σ x_i y_{i+1} − x_{i+1} y_i over the walk, pixels²) of a region's
/// boundary: positive when the walk turns from +x towards +y, which on screen (y down) looks
/// clockwise; only its sign relative to the same region matters. A gap between consecutive
/// lines is closed by a straight segment.
double region_area(const PlanarMap& map, const Region& region);

}  // namespace fovea::client::map
