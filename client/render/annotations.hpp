#pragma once
// Context drawn over a finished picture (`--annotate`): a colour bar of the transfer function
// over its range, a scale bar in mm, the orientation letters at the edges, the fovea
// crosshair and a line of stream figures. Drawn after rendering, onto the Image, never inside a
// renderer, so no renderer's output changes; a picture without annotations is untouched.
//
// Layout in a width × height picture (font_px grows with the picture's smaller side):
//   top left       the figures line, white on a dark box
//   edge middles   the letters (the top one below the figures line), outlined
//   bottom left    the scale bar: white, outlined in black, its length above it
//   bottom right   the colour bar, the range's hi at the top and lo at the bottom, labelled on
//                  its left (and the window/level when given)
// The bars and the crosshair are written pixel by pixel (exact colours, no antialiasing, so
// the tests can read them back); text goes through Cairo.

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "client/render/image.hpp"
#include "client/render/orientation.hpp"
#include "client/render/transfer_function.hpp"

namespace fovea::client {

/// A rectangle of whole pixels.
struct PixelRect {
    int x = 0, y = 0, width = 0, height = 0;
    bool operator==(const PixelRect&) const = default;
};

/// Where the annotations of a width × height picture go.
struct AnnotationLayout {
    int font_px = 12;
    int margin = 6;
    PixelRect colour_bar;  ///< the coloured pixels (the black frame lies just outside)
    PixelRect scale_bar;   ///< the white bar at its longest allowed length; x, y, thickness
};
AnnotationLayout annotation_layout(int width, int height);

/// The value row `row` (0 at the top of the bar) of the colour bar stands for: the row's centre
/// on a linear scale from range.hi at the bar's top edge to range.lo at its bottom edge.
double colour_bar_value(const PixelRect& bar, int row, const TfRange& range);

/// A round scale-bar length: the largest of 1, 2 or 5 × 10^k mm whose bar fits in `max_px`
/// pixels of `pixel_mm` each, and its length in whole pixels, round(mm / pixel_mm).
struct ScaleBar {
    double mm = 0;
    int px = 0;
};
/// Throws common::UsageError unless pixel_mm is positive and finite and max_px >= 1.
ScaleBar scale_bar(double pixel_mm, int max_px);

/// What to draw; each part is optional.
struct Annotations {
    struct ColourBar {
        const BakedTransferFunction* tf = nullptr;  ///< colours looked up per row
        TfRange range;                              ///< the values the bar spans
        std::optional<double> window, level;        ///< labelled when given
    };
    std::optional<ColourBar> colour_bar;
    double pixel_mm = 0;  ///< horizontal side of a pixel in mm; 0: no scale bar
    std::optional<EdgeLetters> letters;
    /// The fovea's pixel-space position (pixel (c, r) spans [c, c + 1) × [r, r + 1)); the
    /// crosshair centres on the pixel that holds it; none or outside the picture: not drawn.
    std::optional<std::array<double, 2>> crosshair;
    std::string text;  ///< the figures line; empty: none
};

/// The crosshair's colour, linear RGB (its outline is black).
constexpr std::array<float, 3> crosshair_colour{0.3f, 1.0f, 1.0f};
/// Arms of the crosshair: from `crosshair_gap` to `crosshair_arm` pixels off its centre.
constexpr int crosshair_gap = 3;
int crosshair_arm(const AnnotationLayout& layout);

/// Draws the annotations onto `image` (any size >= 1 × 1 up to max_image_side per side).
void annotate(Image& image, const Annotations& annotations);

/// The figures line: "rate R · N / T nodes · X received · Y held" (bytes as B, kB, MB, GB).
std::string stream_figures_text(std::uint32_t complete_rate, std::uint64_t nodes,
                                std::uint64_t total_nodes, std::uint64_t received_bytes,
                                std::uint64_t held_bytes, bool done);

}  // namespace fovea::client
