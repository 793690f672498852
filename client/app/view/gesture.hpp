#pragma once
// The volume view's mouse gestures (issue 9) as a state machine fed input events, and the
// arithmetic each gesture does to the view: no window, no clock, so a test drives it with
// synthetic events. A press begins a gesture; within click_slop_px of the press nothing
// happens yet (a release there is a click, which the window reports by itself); past it the
// gesture is a drag: a turn (left button) or a pan (right button, or Shift), step by step
// from where the last step left off. A press in a slice pane is a slice gesture instead: every
// move and the release move the fovea to the voxel under the pointer, with no slop.

#include <cstdint>

#include "client/render/world_view.hpp"
#include "common/foveal/fovea.hpp"

namespace fovea::client::view::detail {

/// Degrees of turn per window pixel dragged.
inline constexpr double degrees_per_pixel = 0.5;
/// Zoom factor per wheel notch, and the bounds the zoom stays within.
inline constexpr double zoom_per_notch = 1.1;
inline constexpr double zoom_min = 0.25, zoom_max = 64;

/// What one event of a gesture asks of the view.
struct GestureStep {
    enum class Kind {
        none,
        slice_pick,  ///< move the fovea to the voxel under window point (x, y)
        turn,        ///< turn the view by a drag of (dx, dy) window pixels (turned_by_drag)
        pan,         ///< pan the view by (dx, dy) window pixels (panned_by_drag)
    } kind = Kind::none;
    double x = 0, y = 0;      ///< slice_pick: the window point
    double dx = 0, dy = 0;    ///< turn, pan: window pixels since the last step
    bool drag_began = false;  ///< this move left the click slop: the gesture is now a drag
    bool drag_ended = false;  ///< this release ended a drag (a turn or a pan, not a click)
};

/// A mouse gesture from the press to the release. Thread safety: none (the UI thread's).
class Gesture {
  public:
    /// A press at window point (x, y): `button` 0 left, 1 right; `shift` held; `in_slice`: it
    /// landed in a slice pane (the caller has already moved the fovea there).
    void press(double x, double y, int button, bool shift, bool in_slice);
    /// The pointer moved to (x, y) with the button held; nothing without a press.
    GestureStep move(double x, double y);
    /// The button came up at (x, y): the last step; the gesture is over.
    GestureStep release(double x, double y);

    bool active() const { return m_active; }
    /// Past the click slop (a drag), until the release.
    bool dragging() const { return m_moved; }
    /// A pan rather than a turn (right button or Shift at the press).
    bool panning() const { return m_pan; }
    /// Began in a slice pane.
    bool in_slice() const { return m_slice; }

  private:
    GestureStep drag_to(double x, double y);

    bool m_active = false, m_pan = false;
    bool m_slice = false;  // began in a slice: it moves the fovea, not the view
    bool m_moved = false;  // left the click slop: a drag, not a click
    double m_start_x = 0, m_start_y = 0, m_last_x = 0, m_last_y = 0;
};

/// The trackball: a drag of (dx, dy) window pixels turns the view about the volume centre —
/// horizontally about the current up axis, vertically about the current right axis, by
/// degrees_per_pixel — so the near side of the volume follows the mouse. Zoom and pan stay.
WorldView turned_by_drag(const WorldView& view, double dx, double dy);

/// A pan by a drag of (dx, dy) window pixels, the picture shown at `scale` window pixels a
/// picture pixel (> 0), of a camera whose picture pixels are `pixel_mm_x` × `pixel_mm_y` mm:
/// the picture follows the mouse (moving it right moves the window centre left).
WorldView panned_by_drag(const WorldView& view, double dx, double dy, double scale,
                         double pixel_mm_x, double pixel_mm_y);

/// The zoom after `notches` wheel notches (> 0 in): × zoom_per_notch each, in
/// [zoom_min, zoom_max].
double zoomed_by_wheel(double zoom, double notches);

/// The wheel over a slice: `voxel` one step along `normal_axis` (0..2), up for notches > 0 and
/// down otherwise, kept inside a volume of `dims`.
common::Position3 stepped_through_slice(const common::Position3& voxel, int normal_axis,
                                        double notches, const common::Dims3& dims);

}  // namespace fovea::client::view::detail
