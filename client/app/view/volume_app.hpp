#pragma once
// The volume view's UI thread: the App — the window's main loop, its input (volume_input.cpp:
// clicks, gestures, wheel, keys), the --script player (volume_script.cpp), screenshots
// (volume_screenshot.cpp) and the panel and overlays (volume_draw.cpp). It only writes the
// wanted settings into Shared and shows whatever ComposedFrame finished last: a drag never waits for a
// render. Internal to fovea-view (see volume_view.hpp).

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <utility>
#include <vector>

#include "client/app/composition.hpp"
#include "client/app/view/gesture.hpp"
#include "client/app/view/screenshot_wait.hpp"
#include "client/app/view/script.hpp"
#include "client/app/view/shared.hpp"
#include "client/app/view/view_common.hpp"
#include "client/app/view/volume_view.hpp"
#include "client/app/view/window.hpp"
#include "client/render/world_view.hpp"

namespace fovea::client::view::detail {

/// The panel's width beside the image area, in window pixels.
inline constexpr int panel_width_px = 320;

/// A view as the log writes it: the angles for people, then exactly what the camera uses
/// (%.17g, so a reader rebuilds the same Camera).
std::string view_text(const WorldView& v);

/// The UI: the window, its input, the script, the panel. Thread safety: the main thread's.
class App {
  public:
    App(const ViewArgs& args, Window& window, Shared& sh, Log& log, std::ostream& err,
        Clock::time_point t0, const proto::Opened& opened);

    /// Runs until Esc, quit or the window closes.
    void run();

  private:
    // What a drag's log line reports: from leaving the slop to the release.
    struct DragFigures {
        Clock::time_point moved_at;
        std::uint64_t ui_frames = 0, pictures = 0;
    };
    // A scripted drag being played, one mouse move a UI frame.
    struct ScriptDrag {
        bool active = false;
        Action act;
        Clock::time_point start;
    };

    // volume_app.cpp: the loop, settings, the stream's limits, the picture shown.
    std::int64_t ms_now() const;
    void log_action(const std::string& what);
    bool stream_done();
    void change(const std::function<void(Settings&)>& f);
    void change_view(const std::function<void(WorldView&)>& f);
    Camera camera_of(const WorldView& view) const;
    void send_limits();
    void pull_frame();

    // volume_input.cpp: input events, whoever made them.
    void handle(const InputEvent& e, bool scripted);
    void apply(const GestureStep& step);
    std::optional<std::pair<int, int>> canvas_pixel(double wx, double wy) const;
    const SlicePane* slice_pane_at(double wx, double wy) const;
    void move_fovea(const common::Position3& voxel);
    std::optional<common::Position3> fovea_heading();
    bool slice_pick(double wx, double wy);
    void slice_step(const SlicePane& sp, double notches);
    void pick(double wx, double wy);
    void key(Key k);

    // volume_script.cpp: the --script player.
    InputEvent mouse(InputEvent::Kind kind, double x, double y, bool shift = false) const;
    bool play_drag();
    void run_script();

    // volume_screenshot.cpp
    void screenshot(const std::string& file);
    void take_screenshot_when_ready();
    void write_screenshot(const std::string& file);

    // volume_draw.cpp: the panel and the overlays over the picture.
    void draw(Capture* capture);
    void overlays();
    void volume_overlay(const Placement& p, const std::optional<common::Position3>& fovea);
    void slice_overlay(const Placement& p, const SlicePane& sp);
    void panel();

    const ViewArgs& m_args;
    Window& m_window;
    Shared& m_sh;
    Log& m_log;
    std::ostream& m_err;
    Clock::time_point m_t0;
    proto::Opened m_opened;
    std::vector<Action> m_script;
    std::size_t m_next_action = 0;
    Clock::time_point m_resume = Clock::now();
    std::shared_ptr<const ComposedFrame> m_frame;
    std::uint64_t m_shown_serial = 0;
    common::Affine m_affine;
    WorldView m_start_view;  // the --view, for key 0
    Gesture m_gesture;
    DragFigures m_drag;
    ScriptDrag m_script_drag;
    ScreenshotWait m_shot;
    std::optional<Clock::time_point> m_waiting_done;  // a `wait done` and its deadline
    bool m_area_fixed = false, m_crosshair = false;
    bool m_quit = false, m_help = false, m_bandwidth_on = false;
    int m_stop_rate = 0, m_shots = 0;
    double m_rate_t = 0, m_rate_bps = 0;
    std::uint64_t m_rate_bytes = 0;
};

}  // namespace fovea::client::view::detail
