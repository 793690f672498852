#pragma once
// Composition of a layout's picture, for fovea-view's window and fovea-client --layout alike:
// one finished picture — the 3-D pane rendered at its pane's size and the slices through the
// fovea scaled up to fill theirs, painted into one canvas — with what made it and where each
// pane lies, so that what is drawn and what a click picks (view/picking.hpp) come from the same
// rectangles. No window: fovea-view's render thread composes and its UI only shows and reads;
// fovea-client writes the canvas.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "client/app/player.hpp"
#include "client/app/layout.hpp"
#include "client/render/image.hpp"
#include "client/render/slices.hpp"
#include "client/render/view.hpp"

namespace fovea::client {

/// Colours in a ComposedFrame's colour bar: the TF sampled evenly over its range.
inline constexpr int colour_bar_samples = 256;

/// A slice pane of a finished picture: where its slice sits on the canvas and what each of its
/// pixels samples, for clicks and the crosshair.
struct SlicePane {
    Pane pane;
    Fit fit;
    SliceSampling sampling;
};

/// One finished picture and what made it.
struct ComposedFrame {
    Image image;    ///< the 3-D picture (empty in a slice-only layout)
    Canvas canvas;  ///< what the window shows: the panes painted in
    Layout layout = Layout::volume;
    std::optional<Pane> volume_pane;  ///< where the 3-D picture is, and its fit
    Fit volume_fit;
    std::vector<SlicePane> slices;
    common::Position3 fovea{};  ///< the fovea the slices were cut through
    /// The colour bar: the TF's colours at colour_bar_samples values evenly over its range.
    std::vector<std::array<std::uint8_t, 3>> bar;
    TfRange tf_range;
    std::string tf_name;
    RenderSettings render;  ///< the view and size it was rendered with (for picking)
    RenderStats stats;
};

/// Renders the panes of `layout` (on a square canvas of `canvas_side` pixels, ≥ 1; unused by
/// the 3-D layout) from `player`, which must be open, and paints them into one canvas. The 3-D
/// view alone is its picture as rendered with `wanted` (the canvas is that picture, pixel for
/// pixel); in the other layouts the 3-D pane is rendered at the pane's size and each slice is
/// scaled up to fill its pane. Leaves player.options().render at `wanted`.
std::shared_ptr<ComposedFrame> compose(Player& player, Layout layout, int canvas_side,
                               const RenderSettings& wanted);

}  // namespace fovea::client
