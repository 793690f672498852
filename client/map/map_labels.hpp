#pragma once
// What a map picture says besides its lines (`fovea-client map --fill/--names/--annotate`):
// region fills from a feature property, names placed after the fisheye without overlaps, and
// the fisheye's varying scale. Pure geometry; map_drawing draws the result.

#include <array>
#include <cstddef>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "client/map/fisheye.hpp"
#include "client/map/planar_map.hpp"

namespace fovea::client::map {

/// An axis-aligned box in pixels, x0 <= x1, y0 <= y1.
struct LabelBox {
    double x0 = 0, y0 = 0, x1 = 0, y1 = 0;
    bool overlaps(const LabelBox& o) const {
        return x0 < o.x1 && o.x0 < x1 && y0 < o.y1 && o.y0 < y1;
    }
};

/// A placed name: its text centred on `anchor`, inside `box` (the text's extent plus a margin).
struct MapLabel {
    std::string text;
    Point2 anchor;
    LabelBox box;
    std::size_t region = 0;  ///< the region it names
};

/// Width and height (pixels) of a text as drawn.
using MeasureText = std::function<std::array<double, 2>(const std::string&)>;

/// Points inside `region` (even-odd over its boundary walk), best first: on each of 31
/// horizontal scan lines the middle of its widest inside span, the widest (favouring the
/// middle height) first; empty for a region too thin to hold one.
std::vector<Point2> interior_points(const PlanarMap& map, const Region& region);
/// The first of interior_points, if any.
std::optional<Point2> interior_point(const PlanarMap& map, const Region& region);

/// Names for regions (`texts` parallel to map.regions; empty text: unnamed), placed greedily by
/// region area, largest first: one label per distinct (feature, text), on its largest ring,
/// centred on the first of its interior_points whose box stays inside the size_px² picture
/// and meets no box already placed and no `reserved` box (a legend, a marker); a name with no
/// such point is skipped.
std::vector<MapLabel> place_labels(const PlanarMap& map, const std::vector<std::string>& texts,
                                   const MeasureText& measure, int size_px,
                                   const std::vector<LabelBox>& reserved = {},
                                   double margin_px = 2);

/// The light fill of the `index`-th colour of the fixed palette (12 colours, repeating).
std::array<double, 3> palette_color(std::size_t index);

/// Fills for regions by a property's value (`values` parallel to map.regions; none: the feature
/// lacks it, unfilled). Each distinct value one palette colour, chosen value by value in sorted
/// order: a colour no value of a bordering region (one sharing a line) has yet, the least used
/// so far among those (ties: the first). So neighbours differ wherever 12 colours allow (always
/// when no value borders 12 others), values spread over the palette, and the same data give
/// the same colours whatever order the regions came in.
std::vector<std::optional<std::array<double, 3>>> fills_by_value(
    const PlanarMap& map, const std::vector<std::optional<std::string>>& values);

/// The fisheye's scale at a few image radii: how many km a bar of `bar_px` pixels laid along a
/// radius covers from there (exact: through the inverse distortion and the azimuthal
/// projection's true distances from the fovea).
struct ScaleTick {
    double radius_px = 0;  ///< from the centre, where the bar starts
    double km = 0;         ///< ground covered by the bar
};
std::vector<ScaleTick> fisheye_scale(const Fisheye& fisheye, double bar_px,
                                     const std::vector<double>& radii_px);

}  // namespace fovea::client::map
