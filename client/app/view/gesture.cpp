#include "client/app/view/gesture.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "client/app/view/window.hpp"

namespace fovea::client::view::detail {

void Gesture::press(double x, double y, int button, bool shift, bool in_slice) {
    *this = Gesture{};
    m_active = true;
    m_slice = in_slice;
    m_pan = button == 1 || shift;
    m_start_x = m_last_x = x;
    m_start_y = m_last_y = y;
}

GestureStep Gesture::move(double x, double y) {
    if (!m_active) return {};
    if (m_slice) return {GestureStep::Kind::slice_pick, x, y};
    bool began = false;
    if (!m_moved) {
        if (std::hypot(x - m_start_x, y - m_start_y) < click_slop_px) return {};
        m_moved = began = true;
    }
    GestureStep step = drag_to(x, y);
    step.drag_began = began;
    return step;
}

GestureStep Gesture::release(double x, double y) {
    GestureStep step;
    if (m_active && m_slice) {
        step = {GestureStep::Kind::slice_pick, x, y};
    } else if (m_active && m_moved) {
        step = drag_to(x, y);
        step.drag_ended = true;
    }
    *this = Gesture{};
    return step;
}

GestureStep Gesture::drag_to(double x, double y) {
    const double dx = x - m_last_x, dy = y - m_last_y;
    m_last_x = x;
    m_last_y = y;
    if (dx == 0 && dy == 0) return {};
    GestureStep step;
    step.kind = m_pan ? GestureStep::Kind::pan : GestureStep::Kind::turn;
    step.dx = dx;
    step.dy = dy;
    return step;
}

WorldView turned_by_drag(const WorldView& view, double dx, double dy) {
    return turned(view, dx * degrees_per_pixel * std::numbers::pi / 180,
                  dy * degrees_per_pixel * std::numbers::pi / 180);
}

WorldView panned_by_drag(const WorldView& view, double dx, double dy, double scale,
                         double pixel_mm_x, double pixel_mm_y) {
    WorldView v = view;
    v.pan_right_mm -= dx / scale * pixel_mm_x;
    v.pan_up_mm += dy / scale * pixel_mm_y;
    return v;
}

double zoomed_by_wheel(double zoom, double notches) {
    return std::clamp(zoom * std::pow(zoom_per_notch, notches), zoom_min, zoom_max);
}

common::Position3 stepped_through_slice(const common::Position3& voxel, int normal_axis,
                                        double notches, const common::Dims3& dims) {
    common::Position3 v = voxel;
    const std::int64_t step = notches > 0 ? 1 : -1;
    v[normal_axis] = std::clamp<std::int64_t>(v[normal_axis] + step, 0, dims[normal_axis] - 1);
    return v;
}

}  // namespace fovea::client::view::detail
