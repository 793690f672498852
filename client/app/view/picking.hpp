#pragma once
// Picking for the window: what a click on the canvas means, pane by pane. In a slice pane the
// voxel its pixel shows (the slice's own index stays); in the 3-D pane the picture pixel, whose
// voxel the render thread then finds along that pixel's ray (client/render/picking.hpp over
// whichever octree the store holds). Pure lookups on a finished ComposedFrame: no window, no thread.

#include <optional>
#include <utility>

#include "client/app/composition.hpp"
#include "client/render/transfer_function.hpp"
#include "client/render/view.hpp"
#include "client/store/coefficient_store.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/wavelet/wavelet_layout.hpp"

namespace fovea::client::view::detail {

/// What a canvas pixel of a ComposedFrame picks.
struct CanvasPick {
    enum class Kind {
        nothing,      ///< off the canvas, or on no pane's picture
        slice,        ///< in a slice pane: `slice`, and `voxel` where its picture is
        volume_pixel  ///< on the 3-D picture: `pixel` is that picture's pixel
    } kind = Kind::nothing;
    const SlicePane* slice = nullptr;  ///< the slice pane (kind slice), in the ComposedFrame
    /// The slice picture's pixel and the voxel it shows; nullopt in the pane's margin around
    /// the slice (a press there still begins a slice gesture).
    std::optional<std::pair<int, int>> slice_pixel;
    std::optional<common::Position3> voxel;
    std::pair<int, int> pixel{0, 0};  ///< kind volume_pixel: (column, row) of frame.image
};

/// The slice pane of `frame` holding canvas pixel (cx, cy), or null.
const SlicePane* slice_pane_at(const ComposedFrame& frame, int cx, int cy);

/// What canvas pixel (cx, cy) of `frame` picks: slice panes first (they never overlap the 3-D
/// pane), then the 3-D picture. Any integers; outside the canvas it is nothing.
CanvasPick pick_at(const ComposedFrame& frame, int cx, int cy);

/// client::pick_voxel on the store's octree (the store must be open): the voxel picture pixel
/// (px, py) of a 3-D picture rendered with `settings` picks along its ray.
std::optional<common::Position3> pick_voxel(const CoefficientStore& store,
                                            const BakedTransferFunction& tf,
                                            const RenderSettings& settings,
                                            const common::FoveaPoint<3>& fovea, int px, int py);

}  // namespace fovea::client::view::detail
