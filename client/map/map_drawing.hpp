#pragma once
// Drawing a PlanarMap (issue 5, the map command's outputs): PNG and SVG pictures through Cairo,
// the same raster as RGBA bytes for a window, and the lines as GeoJSON in pixel coordinates.
//
// Cairo is used here and for the text of the picture annotations (render/annotations.cpp)
// only, and no Cairo type shows in this header. Map coordinates are Cairo's user space on a
// square canvas: (0, 0) is the top-left corner of the top-left pixel, y grows downwards, and
// the centre of pixel (i, j) is (i + 0.5, j + 0.5).

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "client/map/map_labels.hpp"
#include "client/map/planar_map.hpp"

namespace fovea::client::map {

/// How a map is drawn. Colours are linear RGB triples in [0, 1] (Cairo clamps outside).
struct DrawStyle {
    int size_px = 512;                                ///< side of the square canvas, pixels, >= 1
    double line_width_px = 1.0;                       ///< default stroke width, pixels, > 0
    std::array<double, 3> background{1, 1, 1};        ///< canvas colour
    std::array<double, 3> line_color{0.1, 0.1, 0.1};  ///< default stroke colour
    /// Stroke width per layer name (PlanarMap::line_layers), pixels; others use line_width_px.
    std::map<std::string, double> layer_width;
    /// Stroke colour per layer name; others use line_color.
    std::map<std::string, std::array<double, 3>> layer_color;
    /// Draw the fisheye's boundary: the inscribed circle of radius size_px / 2.
    bool draw_circle = true;
    /// Fill each region with region_fill_color(its index) under the lines.
    bool fill_regions = false;
    /// A fill per region (parallel to map.regions when not empty; an empty entry stays
    /// unfilled), e.g. fills_by_value of a property; takes the place of fill_regions.
    std::vector<std::optional<std::array<double, 3>>> region_colors;
    /// Names drawn over everything, each centred on its anchor, dark on a light outline.
    std::vector<MapLabel> labels;
    double label_font_px = 12;  ///< > 0
    /// A crosshair here: the fovea (the fisheye's centre).
    std::optional<Point2> fovea_marker;
    /// A legend at the bottom left: a bar of bar_px pixels with these lines above it.
    struct Legend {
        double bar_px = 40;
        std::vector<std::string> lines;
    };
    std::optional<Legend> legend;
};

/// Where style.legend's box goes (bottom left) and the box the fovea marker covers: what
/// labels must leave free. None where the style has no legend or marker.
std::vector<LabelBox> context_boxes(const DrawStyle& style);

/// Width and height in pixels of `text` as labels are drawn at `font_px` (Cairo's sans face).
std::array<double, 2> label_extent(const std::string& text, double font_px);

/// The light fill colour of region `index` when DrawStyle::fill_regions is on: neighbouring
/// indices get well-separated hues, all pale enough that dark lines stay readable.
std::array<double, 3> region_fill_color(std::size_t index);

/// Draws `map` and writes it as an 8-bit RGBA PNG of style.size_px² pixels, anti-aliased.
/// Throws common::FormatError naming `file` when it cannot be written, common::InvariantError
/// when a region refers to a line that does not exist.
void write_png(const PlanarMap& map, const DrawStyle& style, const std::filesystem::path& file);

/// The same drawing as write_png as an SVG document (one user unit per pixel). Throws as
/// write_png does.
void write_svg(const PlanarMap& map, const DrawStyle& style, const std::filesystem::path& file);

/// Writes the lines as a GeoJSON FeatureCollection of LineStrings in pixel coordinates (origin
/// top-left, y down), one feature per line so that each shared border appears once, with
/// properties {"line": index, "layer": name, "regions": [names of the regions using it]}.
/// Coordinates are rounded to 3 decimals. Throws common::FormatError naming `file` when it
/// cannot be written.
void write_lines_geojson(const PlanarMap& map, const std::filesystem::path& file);

/// The raster write_png writes, as RGBA8 bytes (not premultiplied), row 0 at the top, rows of
/// 4 * size_px bytes without padding: for a window's texture and for tests.
std::vector<std::uint8_t> render_rgba(const PlanarMap& map, const DrawStyle& style);

}  // namespace fovea::client::map
