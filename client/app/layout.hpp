#pragma once
// Layouts of a volume picture, fovea-view's image area and fovea-client --layout alike: the
// 3-D view alone, 3D Slicer's "four-up" (axial top
// left, 3-D top right, sagittal bottom left, coronal bottom right), or one slice filling the
// area. The window shows one picture, the canvas: the render thread paints each pane's picture
// into it, and a click is mapped back through the same rectangles, so what is drawn and what
// is picked cannot disagree. Pure arithmetic on pixels: no window, no OpenGL.

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "client/render/slices.hpp"

namespace fovea::client {

enum class Layout { volume, four_up, axial, coronal, sagittal };

/// "3d", "four-up", "axial", "coronal", "sagittal"; nullopt for anything else.
std::optional<Layout> parse_layout(std::string_view name);
/// parse_layout for a command line: throws common::UsageError naming --layout and the names.
Layout parse_layout_option(const std::string& name);
std::string to_string(Layout layout);
/// The next layout in the order above (the L key), wrapping round.
Layout next_layout(Layout layout);

/// A rectangle of canvas pixels: [x, x + w) × [y, y + h).
struct Rect {
    int x = 0, y = 0, w = 0, h = 0;
    bool contains(double px, double py) const {
        return px >= x && py >= y && px < x + w && py < y + h;
    }
    bool operator==(const Rect&) const = default;
};

/// One pane: the 3-D view or a slice, and where it lies on the canvas.
struct Pane {
    bool volume = true;
    SlicePlane plane = SlicePlane::axial;  ///< when !volume
    Rect rect;
    bool operator==(const Pane&) const = default;
};

/// The panes of `layout` on a square canvas of `side` pixels: disjoint, inside it, the 3-D pane
/// first when there is one. Four-up panes are side/2 square (the odd pixel goes to the right
/// and bottom ones).
std::vector<Pane> layout_panes(Layout layout, int side);

/// Where a picture of `width` × `height` is drawn in a pane: centred, scaled by `scale` with
/// nearest sampling (slices are scaled up to fill the pane; a 3-D picture is rendered at the
/// pane's size, so its scale is 1), its top-left corner at canvas (x, y) in whole pixels.
struct Fit {
    int x = 0, y = 0;
    double scale = 1;
    int width = 0, height = 0;              ///< the picture's own size
    int shown_width = 0, shown_height = 0;  ///< canvas pixels it covers (rounded up)
    /// The picture pixel a canvas pixel (cx, cy) shows; nullopt outside the picture.
    std::optional<std::pair<int, int>> source(int cx, int cy) const;
    /// The continuous canvas position of continuous picture position (px, py).
    std::pair<double, double> to_canvas(double px, double py) const {
        return {x + px * scale, y + py * scale};
    }
};

/// The fit of a `width` × `height` picture in `pane`: the largest scale that shows it whole
/// (never above 1 unless `upscale`), centred.
Fit fit_in(const Rect& pane, int width, int height, bool upscale);

/// A scale bar's length: the largest 1, 2 or 5 × 10^k (k any integer) that is at most
/// `longest` (> 0, finite).
double nice_length(double longest);

/// An 8-bit RGB canvas, row 0 on top.
struct Canvas {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgb;
    Canvas() = default;
    Canvas(int w, int h) : width(w), height(h), rgb(std::size_t(3) * w * h, 0) {}
};

/// Paints an RGB8 picture (row 0 on top) into `canvas` at `fit`, nearest.
void paint(Canvas& canvas, const Fit& fit, const std::vector<std::uint8_t>& rgb);
/// Paints a gray slice into `canvas` at `fit`, nearest.
void paint(Canvas& canvas, const Fit& fit, const SliceImage& slice);

}  // namespace fovea::client
