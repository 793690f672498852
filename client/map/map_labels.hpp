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

/// A point inside `region` (even-odd over its boundary walk), as far as a few horizontal scan
/// lines can tell from its edges: the middle of the widest inside span; none for a region too
/// thin to hold one.
std::optional<Point2> interior_point(const PlanarMap& map, const Region& region);

/// Names for regions (`texts` parallel to map.regions; empty text: unnamed), placed greedily by
/// region area, largest first: one label per distinct (feature, text), on its largest ring,
/// centred on interior_point; a label whose box leaves the size_px² picture or meets a box
/// already placed or a `reserved` box (a legend, a marker) is skipped.
std::vector<MapLabel> place_labels(const PlanarMap& map, const std::vector<std::string>& texts,
                                   const MeasureText& measure, int size_px,
                                   const std::vector<LabelBox>& reserved = {},
                                   double margin_px = 2);

/// The light fill of the `index`-th colour of the fixed palette (12 colours, repeating).
std::array<double, 3> palette_color(std::size_t index);

/// Fills for regions by a property's value (`values` parallel to map.regions; none: the feature
/// lacks it, unfilled): the distinct values sorted, the k-th gets palette_color(k), so the same
/// data give the same colours whatever order they streamed in.
std::vector<std::optional<std::array<double, 3>>> fills_by_value(
    const std::vector<std::optional<std::string>>& values);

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
