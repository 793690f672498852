#include "client/app/view/volume_app.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <thread>

#include "common/util/bandwidth.hpp"

namespace fovea::client::view::detail {

using namespace fovea::common;

std::string view_text(const WorldView& v) {
    char text[512];
    std::snprintf(text, sizeof text,
                  "az=%.6g,el=%.6g,roll=%.6g zoom=%.17g pan=%.17g,%.17g direction=%.17g,%.17g,"
                  "%.17g up=%.17g,%.17g,%.17g name=%s",
                  v.az_deg, v.el_deg, v.roll_deg, v.zoom, v.pan_right_mm, v.pan_up_mm,
                  v.direction[0], v.direction[1], v.direction[2], v.up[0], v.up[1], v.up[2],
                  v.name.c_str());
    return text;
}

App::App(const ViewArgs& args, Window& window, Shared& sh, Log& log, std::ostream& err,
         Clock::time_point t0, const proto::Opened& opened)
    : m_args(args),
      m_window(window),
      m_sh(sh),
      m_log(log),
      m_err(err),
      m_t0(t0),
      m_opened(opened),
      m_affine{opened.affine},
      m_start_view(parse_world_view(args.view)) {
    if (!args.script.empty()) m_script = read_script(args.script);
}

void App::run() {
    auto next = Clock::now();
    const auto started = next;
    std::uint64_t frames = 0;
    while (!m_quit && !m_window.should_close()) {
        ++frames;
        if (m_gesture.dragging()) ++m_drag.ui_frames;
        m_window.poll();
        for (const InputEvent& e : m_window.take_events()) handle(e, false);
        take_screenshot_when_ready();
        run_script();
        if (m_quit) break;
        {
            std::lock_guard lock(m_sh.mutex);
            if (m_sh.broken) break;
        }
        pull_frame();
        draw(nullptr);
        next += ui_period;
        const auto now = Clock::now();
        if (next < now) next = now;  // a slow frame does not make the next ones hurry
        std::this_thread::sleep_until(next);
    }
    const double seconds = std::chrono::duration<double>(Clock::now() - started).count();
    char line[96];
    std::snprintf(line, sizeof line, "ui: %llu frames in %.1f s (%.1f Hz)",
                  static_cast<unsigned long long>(frames), seconds,
                  seconds > 0 ? double(frames) / seconds : 0.0);
    m_log.line(line);
}

std::int64_t App::ms_now() const {
    return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - m_t0).count();
}

void App::log_action(const std::string& what) {
    char stamp[32];
    std::snprintf(stamp, sizeof stamp, "[%6lld ms] ", static_cast<long long>(ms_now()));
    m_log.line(stamp + what);
}

// The stream is complete or stopped (Done applied), or can no longer come.
bool App::stream_done() {
    std::lock_guard lock(m_sh.mutex);
    return m_sh.figures.done || m_sh.ended;
}

void App::change(const std::function<void(Settings&)>& f) {
    {
        std::lock_guard lock(m_sh.mutex);
        f(m_sh.desired);
        ++m_sh.desired_generation;
    }
    m_sh.cv.notify_all();
}

// Changes the view the render thread is asked for (the newest request wins; the UI never
// waits for it) and logs the new view.
void App::change_view(const std::function<void(WorldView&)>& f) {
    WorldView v;
    change([&](Settings& s) {
        f(s.render.view);
        v = s.render.view;
    });
    m_log.line("view " + view_text(v));
}

// The camera of `view` at the size the 3-D pane is drawn.
Camera App::camera_of(const WorldView& view) const {
    return Camera(m_opened.dims, m_affine, view, m_frame ? m_frame->render.size : m_args.size);
}

// +/− and B change the running stream: the server applies them to what is still unsent.
void App::send_limits() {
    const std::uint64_t asked =
        m_bandwidth_on ? 100'000'000
                       : (m_args.bandwidth.empty() ? 0 : parse_bandwidth_bps(m_args.bandwidth));
    std::lock_guard lock(m_sh.mutex);
    m_sh.to_send.push_back(proto::SetLimits{asked, double(m_stop_rate)});
    m_log.line("limits stop_rate=" + std::to_string(m_stop_rate) +
               " bandwidth_bps=" + std::to_string(asked));
}

// Shows the newest finished picture. The image area is a square fixed by the first
// picture (the --size side, or the first picture's longer side), so turning the view does
// not resize the window; each picture is drawn centred in it.
void App::pull_frame() {
    std::shared_ptr<const ComposedFrame> frame;
    {
        std::lock_guard lock(m_sh.mutex);
        if (m_sh.frame_serial == m_shown_serial) return;
        m_shown_serial = m_sh.frame_serial;
        frame = m_sh.frame;
    }
    m_frame = frame;
    if (!frame || frame->canvas.width == 0) return;
    if (!m_area_fixed) {
        const int side =
            m_args.size > 0 ? m_args.size : std::max(frame->canvas.width, frame->canvas.height);
        m_window.set_image_size(side, side);
        m_area_fixed = true;
        // The other layouts share that square too.
        if (m_args.size <= 0) change([&](Settings& s) { s.canvas_side = side; });
    }
    if (m_gesture.dragging()) ++m_drag.pictures;
    m_window.set_picture(frame->canvas.width, frame->canvas.height, frame->canvas.rgb);
}

}  // namespace fovea::client::view::detail
