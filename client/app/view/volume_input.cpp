// The App's input, whoever made it (the window, the keyboard, a script): a click picks
// (picking.hpp), a press, moves and the release are a Gesture (gesture.hpp) whose steps turn
// or pan the view or move the fovea in a slice, the wheel zooms or steps through a slice, and
// the keys change the settings, the stream's limits or the layout.

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>

#include "client/app/view/picking.hpp"
#include "client/app/view/volume_app.hpp"

namespace fovea::client::view::detail {

using namespace fovea::common;

void App::handle(const InputEvent& e, bool scripted) {
    switch (e.kind) {
        case InputEvent::Kind::click:
            if (!scripted)
                log_action("click " + std::to_string(int(e.x)) + " " + std::to_string(int(e.y)));
            pick(e.x, e.y);
            return;
        case InputEvent::Kind::resize: {
            // The window was resized: the pictures take the new area.
            const int side = std::max(16, int(std::min(e.x, e.y)));
            change([&](Settings& s) {
                s.canvas_side = side;
                s.render.size = side;
            });
            return;
        }
        case InputEvent::Kind::press: {
            m_drag = DragFigures{};
            const bool in_slice = slice_pick(e.x, e.y);
            m_gesture.press(e.x, e.y, e.button, e.shift, in_slice);
            return;
        }
        case InputEvent::Kind::move: {
            const GestureStep step = m_gesture.move(e.x, e.y);
            if (step.drag_began) m_drag.moved_at = Clock::now();
            apply(step);
            return;
        }
        case InputEvent::Kind::release: {
            const GestureStep step = m_gesture.release(e.x, e.y);
            apply(step);
            if (step.drag_ended) {
                const double seconds =
                    std::chrono::duration<double>(Clock::now() - m_drag.moved_at).count();
                char line[160];
                std::snprintf(line, sizeof line,
                              "ui_fps_while_dragging %.1f (%llu UI frames, %llu pictures "
                              "shown in %.2f s)",
                              seconds > 0 ? double(m_drag.ui_frames) / seconds : 0.0,
                              static_cast<unsigned long long>(m_drag.ui_frames),
                              static_cast<unsigned long long>(m_drag.pictures), seconds);
                m_log.line(line);
            }
            m_drag = DragFigures{};
            return;
        }
        case InputEvent::Kind::scroll:
            if (const SlicePane* sp = slice_pane_at(e.x, e.y)) {
                slice_step(*sp, e.wheel);
                return;
            }
            change_view([&](WorldView& v) { v.zoom = zoomed_by_wheel(v.zoom, e.wheel); });
            return;
        case InputEvent::Kind::key:
            break;
    }
    if (!scripted) log_action("key " + to_string(e.key));
    key(e.key);
}

// One step of a gesture.
void App::apply(const GestureStep& step) {
    switch (step.kind) {
        case GestureStep::Kind::none:
            return;
        case GestureStep::Kind::slice_pick:
            slice_pick(step.x, step.y);
            return;
        case GestureStep::Kind::turn:
            change_view([&](WorldView& v) { v = turned_by_drag(v, step.dx, step.dy); });
            return;
        case GestureStep::Kind::pan: {
            const double scale = m_window.placement().scale;
            change_view([&](WorldView& v) {
                const Camera camera = camera_of(v);
                v = panned_by_drag(v, step.dx, step.dy, scale, camera.pixel_mm_x(),
                                   camera.pixel_mm_y());
            });
            return;
        }
    }
}

// The canvas pixel under window point (wx, wy); nullopt off the canvas.
std::optional<std::pair<int, int>> App::canvas_pixel(double wx, double wy) const {
    if (!m_frame || m_frame->canvas.width == 0) return std::nullopt;
    const auto [fx, fy] = m_window.placement().to_picture(wx, wy);
    const int x = int(std::floor(fx)), y = int(std::floor(fy));
    if (x < 0 || y < 0 || x >= m_frame->canvas.width || y >= m_frame->canvas.height)
        return std::nullopt;
    return std::pair{x, y};
}

// The slice pane under window point (wx, wy), if any.
const SlicePane* App::slice_pane_at(double wx, double wy) const {
    const auto c = canvas_pixel(wx, wy);
    if (!c) return nullptr;
    return detail::slice_pane_at(*m_frame, c->first, c->second);
}

// Moves the fovea to `voxel` (a slice click, drag or wheel). One SetFovea waits at most:
// a drag replaces the one not yet sent instead of queueing every voxel it crossed.
void App::move_fovea(const Position3& voxel) {
    if (fovea_heading() == voxel) return;
    std::lock_guard lock(m_sh.mutex);
    const proto::Message m = proto::SetFovea{voxel_spec(voxel)};
    auto pending = std::find_if(m_sh.to_send.begin(), m_sh.to_send.end(), [](const auto& x) {
        return std::holds_alternative<proto::SetFovea>(x);
    });
    if (pending != m_sh.to_send.end()) {
        *pending = m;
    } else {
        m_sh.to_send.push_back(m);
    }
}

// Where the fovea is going: the newest SetFovea still waiting to be sent, else the newest
// sent, else where the stream opened.
std::optional<Position3> App::fovea_heading() {
    std::lock_guard lock(m_sh.mutex);
    const auto voxel_of = [](const proto::SetFovea& f) {
        const auto& v = f.fovea.value;
        return Position3{std::int64_t(v[0]), std::int64_t(v[1]), std::int64_t(v[2])};
    };
    for (auto it = m_sh.to_send.rbegin(); it != m_sh.to_send.rend(); ++it)
        if (const auto* f = std::get_if<proto::SetFovea>(&*it)) return voxel_of(*f);
    if (m_sh.sent_fovea) return m_sh.sent_fovea;
    return m_sh.figures.fovea;
}

// A click or drag in a slice: the fovea goes to the voxel that pixel shows. False outside
// every slice pane (true in a pane's margin, where nothing is picked).
bool App::slice_pick(double wx, double wy) {
    const auto c = canvas_pixel(wx, wy);
    if (!c) return false;
    const CanvasPick p = pick_at(*m_frame, c->first, c->second);
    if (p.kind != CanvasPick::Kind::slice) return false;
    if (!p.voxel) return true;  // the pane's margin: nothing there
    const Position3 v = *p.voxel;
    if (fovea_heading() != v)
        m_log.line("slice " + to_string(p.slice->pane.plane) +
                   " pixel=" + std::to_string(p.slice_pixel->first) + "," +
                   std::to_string(p.slice_pixel->second) + " voxel=" + std::to_string(v[0]) + "," +
                   std::to_string(v[1]) + "," + std::to_string(v[2]));
    move_fovea(v);
    return true;
}

// The wheel over a slice steps the fovea one voxel through it, as in a slice viewer.
void App::slice_step(const SlicePane& sp, double notches) {
    move_fovea(stepped_through_slice(fovea_heading().value_or(m_frame->fovea),
                                     sp.sampling.axes.normal_axis, notches, m_opened.dims));
}

// A click on the 3-D picture: the render thread picks along that pixel's ray, in the view
// the picture the user sees was rendered with.
void App::pick(double wx, double wy) {
    if (slice_pick(wx, wy)) return;
    const auto c = canvas_pixel(wx, wy);
    if (!c) return;
    const CanvasPick p = pick_at(*m_frame, c->first, c->second);
    if (p.kind != CanvasPick::Kind::volume_pixel) return;
    const auto [x, y] = p.pixel;
    m_log.line("pick pixel=" + std::to_string(x) + "," + std::to_string(y) + " size=" +
               std::to_string(m_frame->render.size) + " view " + view_text(m_frame->render.view));
    std::lock_guard lock(m_sh.mutex);
    m_sh.pick = std::pair{x, y};
    m_sh.pick_render = m_frame->render;
    m_sh.cv.notify_all();
}

void App::key(Key k) {
    static const char* const views[] = {"left",      "right",    "anterior",
                                        "posterior", "superior", "inferior"};
    switch (k) {
        case Key::view1:
        case Key::view2:
        case Key::view3:
        case Key::view4:
        case Key::view5:
        case Key::view6:
            // A snap keeps the zoom and the pan.
            change_view([&](WorldView& v) {
                WorldView snapped = parse_world_view(views[int(k) - int(Key::view1)]);
                snapped.zoom = v.zoom;
                snapped.pan_right_mm = v.pan_right_mm;
                snapped.pan_up_mm = v.pan_up_mm;
                v = snapped;
            });
            break;
        case Key::reset_view:
            change_view([&](WorldView& v) { v = m_start_view; });
            break;
        case Key::crosshair:
            m_crosshair = !m_crosshair;
            break;
        case Key::layout:
            change([](Settings& s) { s.layout = next_layout(s.layout); });
            break;
        case Key::tf:
            change([](Settings& s) {
                const auto names = TransferFunction::preset_names();
                auto it = std::find(names.begin(), names.end(), s.tf);
                s.tf = it == names.end() || it + 1 == names.end() ? names.front() : *(it + 1);
            });
            break;
        case Key::emphasis:
            change([](Settings& s) {
                // Off, or what --emphasis on means.
                s.render.emphasis = s.render.emphasis.any() ? Emphasis{} : default_emphasis();
            });
            break;
        case Key::filter:
            change([](Settings& s) { s.render.post_filter = !s.render.post_filter; });
            break;
        case Key::renderer:
            // The straightforward reference needs the node set, which the player keeps
            // only when the window was started with it (it doubles the memory).
            change([](Settings& s) {
                s.renderer =
                    s.renderer == RendererKind::thick
                        ? (s.reference_kept ? RendererKind::straightforward : RendererKind::leaves)
                    : s.renderer == RendererKind::straightforward ? RendererKind::leaves
                                                                  : RendererKind::thick;
            });
            break;
        case Key::plus: {
            // From "no limit", + stops one rate above what is complete now, not at rate 1,
            // which would stop a stream that is already past it.
            std::uint32_t complete = 0;
            {
                std::lock_guard lock(m_sh.mutex);
                complete = m_sh.figures.rate;
            }
            m_stop_rate = m_stop_rate == 0 ? static_cast<int>(complete) + 1 : m_stop_rate + 1;
            send_limits();
            break;
        }
        case Key::minus:
            m_stop_rate = std::max(0, m_stop_rate - 1);
            send_limits();
            break;
        case Key::bandwidth:
            m_bandwidth_on = !m_bandwidth_on;
            send_limits();
            break;
        case Key::screenshot: {
            char name[40];
            do {
                std::snprintf(name, sizeof name, "fovea-view-%04d.png", ++m_shots);
            } while (std::filesystem::exists(name));
            screenshot(name);
            break;
        }
        case Key::help:
            m_help = !m_help;
            break;
        case Key::escape:
            m_quit = true;
            break;
    }
}

}  // namespace fovea::client::view::detail
