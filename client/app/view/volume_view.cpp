#include "client/app/view/volume_view.hpp"

#include <imgui.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <numbers>
#include <optional>
#include <ostream>
#include <thread>

#include "client/app/player.hpp"
#include "client/app/view/layout.hpp"
#include "client/app/view/picking.hpp"
#include "client/app/view/script.hpp"
#include "client/app/view/view_common.hpp"
#include "client/app/view/window.hpp"
#include "client/io/image_io.hpp"
#include "client/net/connection.hpp"
#include "client/render/orientation.hpp"
#include "client/render/world_view.hpp"
#include "common/foveal/fovea.hpp"
#include "common/util/bandwidth.hpp"
#include "common/util/errors.hpp"

namespace fovea::client::view::detail {

using namespace fovea::common;
using namespace std::chrono_literals;

namespace {

constexpr int panel_width_px = 320;

std::uint64_t micros_since(Clock::time_point t0) {
    return static_cast<std::uint64_t>(
        std::chrono::duration_cast<std::chrono::microseconds>(Clock::now() - t0).count());
}

proto::FoveaSpec voxel_spec(const Position3& v) {
    return {proto::FoveaKind::voxel, {double(v[0]), double(v[1]), double(v[2])}};
}

// Mouse gestures (issue 9): degrees of turn per pixel dragged, zoom per wheel notch and its
// bounds.
constexpr double degrees_per_pixel = 0.5;
constexpr double zoom_per_notch = 1.1;
constexpr double zoom_min = 0.25, zoom_max = 64;

// A view as the log writes it: the angles for people, then exactly what the camera uses
// (%.17g, so a reader rebuilds the same Camera).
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

// The trackball: a drag of (dx, dy) window pixels turns the view about the volume centre —
// horizontally about the current up axis, vertically about the current right axis — so the
// near side of the volume follows the mouse. Zoom and pan stay.
WorldView rotated(const WorldView& v, double dx, double dy) {
    return turned(v, dx * degrees_per_pixel * std::numbers::pi / 180,
                  dy * degrees_per_pixel * std::numbers::pi / 180);
}

// What a render depends on besides the data: changed by the UI, applied by the render thread.
struct Settings {
    RenderSettings render;
    RendererKind renderer = RendererKind::thick;
    bool reference_kept = false;  ///< the node set is kept: R can reach straightforward
    std::string tf = "mri-brain";
    std::optional<TfRange> tf_range;  // --window/--level or --tf-range; none: tf_default
    TfDefaultRange tf_default = TfDefaultRange::automatic;
    Layout layout = Layout::volume;
    int canvas_side = 512;  // the square the panes share (every layout but the 3-D one)
    SliceConvention convention = SliceConvention::radiological;
};

// A slice pane of a finished picture: where its slice sits on the canvas and what each of its
// pixels samples, for clicks and the crosshair.
struct SlicePane {
    Pane pane;
    Fit fit;
    SliceSampling sampling;
};

// One finished picture and what made it.
struct Frame {
    Image image;                     // the 3-D picture (empty in a slice-only layout)
    Canvas canvas;                   // what the window shows: the panes painted in
    Layout layout = Layout::volume;
    std::optional<Pane> volume_pane;  // where the 3-D picture is, and its fit
    Fit volume_fit;
    std::vector<SlicePane> slices;
    Position3 fovea{};               // the fovea the slices were cut through
    // The colour bar: the TF's colours at colour_bar_samples values evenly over its range.
    std::vector<std::array<std::uint8_t, 3>> bar;
    TfRange tf_range;
    std::string tf_name;
    RenderSettings render;           // the view and size it was rendered with (for picking)
    RenderStats stats;
};

// Live figures for the panel.
struct Figures {
    std::uint64_t bytes = 0;
    std::size_t nodes = 0;
    std::uint64_t total_nodes = 0;
    std::uint32_t rate = 0;
    bool done = false;
    std::optional<Position3> fovea;
    std::string tf_range;  // "LO..HI (where from)", once open
};

// What the three threads share; every field under `mutex`.
struct Shared {
    std::mutex mutex;
    std::condition_variable cv;
    // receiver → render thread
    std::deque<Arrival> arrivals;
    bool ended = false;
    std::string failure;  // why the stream ended ("" for a normal close)
    // UI / render thread → receiver (which owns the socket)
    std::deque<proto::Message> to_send;
    // The voxel of the newest SetFovea that left to_send: where the fovea is going, known
    // before the render thread applies it.
    std::optional<Position3> sent_fovea;
    // UI → render thread
    Settings desired;
    std::uint64_t desired_generation = 0;
    std::optional<std::pair<int, int>> pick;  // image pixel of a click
    bool picking = false;                     // the render thread holds a pick not yet sent
    RenderSettings pick_render;               // the view of the picture clicked
    bool quit = false;
    // The data could not be applied (a malformed message from the server): nothing after it
    // can be trusted, so the stream stops, the window closes and fovea-view exits non-zero.
    bool broken = false;
    // render thread → UI
    std::shared_ptr<const Frame> frame;
    std::uint64_t frame_serial = 0;
    std::uint64_t rendered_generation = 0;
    bool busy = false;
    Figures figures;
    std::string render_error;
    // Messages queued as arrivals so far, and how many of them the render thread has applied
    // in rounds that have finished (their picture, if they changed it, published): a
    // screenshot waits for what had arrived when it was asked for, not for a quiet moment,
    // which a slow link never gives.
    std::uint64_t arrived = 0;
    std::uint64_t applied = 0;
};

// Receives frames until the connection breaks or the window quits, sending queued messages
// between 50 ms receives. Unlike fovea-client it stays after Done: a click may move the fovea
// and the server then streams on.
void receive_loop(Connection& connection, Shared& sh, Clock::time_point t0) {
    std::vector<std::uint8_t> raw;
    try {
        while (true) {
            std::deque<proto::Message> sends;
            {
                std::lock_guard lock(sh.mutex);
                if (sh.quit) break;
                sends.swap(sh.to_send);
                // Queued as arrivals at once, so a screenshot's count never misses one in between.
                for (const auto& m : sends) {
                    sh.arrivals.push_back({micros_since(t0), true, m, 0});
                    if (const auto* f = std::get_if<proto::SetFovea>(&m)) {
                        const auto& v = f->fovea.value;
                        sh.sent_fovea =
                            Position3{std::int64_t(v[0]), std::int64_t(v[1]), std::int64_t(v[2])};
                    }
                }
                sh.arrived += sends.size();
            }
            if (!sends.empty()) sh.cv.notify_all();
            for (const auto& m : sends) connection.send(m);
            proto::Message message;
            try {
                message = connection.receive(50ms, &raw);
            } catch (const NetError& e) {
                if (e.timed_out()) continue;
                throw;
            }
            const auto* error = std::get_if<proto::Error>(&message);
            const std::string failure =
                error ? "the server ended the stream: " + error->sentence : "";
            {
                std::lock_guard lock(sh.mutex);
                sh.arrivals.push_back({micros_since(t0), false, std::move(message), raw.size()});
                ++sh.arrived;
                if (error) {
                    sh.ended = true;
                    sh.failure = failure;
                }
            }
            sh.cv.notify_all();
            if (error) return;
        }
        connection.send(proto::Close{});
        connection.close();
    } catch (const std::exception& e) {
        std::lock_guard lock(sh.mutex);
        sh.ended = true;
        sh.failure = e.what();
    }
    sh.cv.notify_all();
}

// Feeds what arrived to the player in order, noting the moves the UI made (the click-to-
// refined-picture figure). Throws what the player throws: the stream is then unusable.
void feed_all(Player& player, const std::deque<Arrival>& due, Log& log,
              const std::optional<Clock::time_point>& click_time, bool& moved, bool& refined_data) {
    for (const auto& a : due) {
        player.feed(a);
        if (!a.sent && moved && std::holds_alternative<proto::NodeBatch>(a.message)) {
            refined_data = true;
        }
        if (a.sent) {
            if (const auto* s = std::get_if<proto::SetFovea>(&a.message)) {
                moved = click_time.has_value();
                const auto& v = s->fovea.value;
                log.line("fovea " + std::to_string(std::int64_t(v[0])) + "," +
                         std::to_string(std::int64_t(v[1])) + "," +
                         std::to_string(std::int64_t(v[2])));
            }
        }
    }
}

constexpr int colour_bar_samples = 256;

// 8-bit as the pictures are: round(clamp(v, 0, 1) · 255), no gamma.
std::uint8_t to_8bit(float v) {
    return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.f, 1.f) * 255.f));
}

// Renders the panes of `layout` and paints them into one canvas. The 3-D view alone is its
// picture as rendered (the canvas is that picture, pixel for pixel); in the other layouts the
// 3-D pane is rendered at the pane's size and each slice is scaled up to fill its pane.
std::shared_ptr<Frame> compose(Player& player, Layout layout, int canvas_side,
                               const RenderSettings& wanted) {
    auto frame = std::make_shared<Frame>();
    frame->layout = layout;
    const auto& g = player.fovea();
    frame->fovea = {std::int64_t(std::floor(g[0])), std::int64_t(std::floor(g[1])),
                    std::int64_t(std::floor(g[2]))};
    player.options().render = wanted;
    if (const BakedTransferFunction* tf = player.baked_tf()) {
        frame->tf_range = player.tf_range_in_use();
        frame->tf_name = player.options().tf;
        const double lo = frame->tf_range.lo, hi = frame->tf_range.hi;
        for (int i = 0; i < colour_bar_samples; ++i) {
            const TfSample& t = tf->lookup(lo + (i + 0.5) / colour_bar_samples * (hi - lo));
            frame->bar.push_back({to_8bit(t.r), to_8bit(t.g), to_8bit(t.b)});
        }
    }
    if (layout == Layout::volume) {
        frame->image = player.render_now(&frame->stats);
        frame->render = player.options().render;
        const int w = frame->image.width, h = frame->image.height;
        frame->canvas.width = w;
        frame->canvas.height = h;
        frame->canvas.rgb = to_rgb8(frame->image);
        if (w > 0 && h > 0) {
            frame->volume_pane = Pane{true, SlicePlane::axial, {0, 0, w, h}};
            frame->volume_fit = fit_in(frame->volume_pane->rect, w, h, false);
        }
        return frame;
    }
    frame->canvas = Canvas(canvas_side, canvas_side);
    for (const Pane& pane : layout_panes(layout, canvas_side)) {
        if (pane.volume) {
            player.options().render.size = std::min(pane.rect.w, pane.rect.h);
            frame->image = player.render_now(&frame->stats);
            frame->render = player.options().render;
            if (frame->image.width == 0) continue;
            frame->volume_pane = pane;
            frame->volume_fit =
                fit_in(pane.rect, frame->image.width, frame->image.height, false);
            paint(frame->canvas, frame->volume_fit, to_rgb8(frame->image));
        } else {
            HeldSlice held = player.slice_now(pane.plane);
            const Fit fit = fit_in(pane.rect, held.image.width, held.image.height, true);
            paint(frame->canvas, fit, held.image);
            frame->slices.push_back({pane, fit, held.sampling});
        }
    }
    player.options().render = wanted;
    return frame;
}

// The render thread: owns the Player; feeds what arrived, applies settings and picks, renders
// when the picture changed and hands it to the UI.
void render_loop(Shared& sh, Log& log, std::ostream& err, Settings initial) {
    PlayerOptions options;
    options.out_dir = ".";  // the Player writes nothing here: only render_now is used
    options.write_frames = false;
    options.render = initial.render;
    options.renderer = initial.renderer;
    options.tf = initial.tf;
    options.tf_range = initial.tf_range;
    options.tf_default = initial.tf_default;
    options.slice_convention = initial.convention;
    Player player(options);
    Layout layout = initial.layout;
    int canvas_side = initial.canvas_side;
    RenderSettings wanted_render = initial.render;
    std::optional<Position3> drawn_fovea;  // the slices' fovea in the last picture
    std::uint64_t fed = 0;                 // arrivals applied
    std::uint64_t applied_generation = 0;
    // Click-to-refined-picture figure: from the click to the first frame showing nodes that
    // arrived after the SetFovea went out.
    std::optional<Clock::time_point> click_time;
    bool moved = false, refined_data = false;
    while (true) {
        std::deque<Arrival> due;
        Settings settings;
        std::uint64_t generation = 0;
        std::optional<std::pair<int, int>> pick;
        RenderSettings pick_render;
        {
            std::unique_lock lock(sh.mutex);
            sh.cv.wait(lock, [&] {
                return sh.quit || !sh.arrivals.empty() || sh.pick ||
                       sh.desired_generation != applied_generation;
            });
            if (sh.quit) return;
            due.swap(sh.arrivals);
            settings = sh.desired;
            generation = sh.desired_generation;
            pick = std::exchange(sh.pick, std::nullopt);
            sh.picking = pick.has_value();
            pick_render = sh.pick_render;
            sh.busy = true;
        }
        std::string error;
        try {
            feed_all(player, due, log, click_time, moved, refined_data);
            fed += due.size();
            // At once, not after the render: the UI steps slices from where the fovea is.
            const auto& g = player.fovea();
            std::lock_guard lock(sh.mutex);
            sh.figures.fovea = Position3{std::int64_t(std::floor(g[0])),
                                         std::int64_t(std::floor(g[1])),
                                         std::int64_t(std::floor(g[2]))};
        } catch (const std::exception& e) {
            {
                std::lock_guard lock(sh.mutex);
                sh.broken = sh.ended = sh.quit = true;
                sh.failure = std::string("the stream cannot be applied: ") + e.what();
            }
            sh.cv.notify_all();
            return;
        }
        try {
            bool redraw = false;
            if (generation != applied_generation) {
                PlayerOptions& o = player.options();
                redraw = true;
                o.render = settings.render;
                o.renderer = settings.renderer;
                wanted_render = settings.render;
                layout = settings.layout;
                canvas_side = settings.canvas_side;
                if (settings.tf != o.tf) player.set_tf(settings.tf);
                applied_generation = generation;
            }
            std::optional<Position3> picked;
            if (pick && player.is_open() && player.baked_tf()) {
                picked = pick_voxel(player.store(), *player.baked_tf(), pick_render, player.fovea(),
                                    pick->first, pick->second);
                if (!picked) err << "fovea-view: nothing visible under the click\n";
                if (picked) {
                    click_time = Clock::now();
                    moved = refined_data = false;
                }
            }
            std::shared_ptr<Frame> frame;
            const auto& g = player.fovea();
            const Position3 fovea_voxel{std::int64_t(std::floor(g[0])),
                                        std::int64_t(std::floor(g[1])),
                                        std::int64_t(std::floor(g[2]))};
            const bool slices_moved = layout != Layout::volume && drawn_fovea != fovea_voxel;
            if (player.is_open() && (player.changed() || redraw || slices_moved)) {
                frame = compose(player, layout, canvas_side, wanted_render);
                drawn_fovea = fovea_voxel;
                if (click_time && refined_data) {
                    log.line("refined picture " +
                             std::to_string(std::chrono::duration_cast<std::chrono::milliseconds>(
                                                Clock::now() - *click_time)
                                                .count()) +
                             " ms after the click");
                    click_time.reset();
                    moved = refined_data = false;
                }
            }
            std::lock_guard lock(sh.mutex);
            if (picked) sh.to_send.push_back(proto::SetFovea{voxel_spec(*picked)});
            sh.picking = false;
            if (frame) {
                sh.frame = std::move(frame);
                ++sh.frame_serial;
            }
            const CoefficientStore& store = player.store();
            sh.figures.bytes = player.wire_bytes();
            sh.figures.nodes = store.is_open() ? store.node_count() : 0;
            sh.figures.total_nodes = store.is_open() ? store.opened().total_nodes : 0;
            sh.figures.rate = store.complete_rate();
            sh.figures.done = player.done();
            if (store.is_open()) sh.figures.tf_range = tf_range_text(player);
            sh.figures.fovea = fovea_voxel;
        } catch (const std::exception& e) {
            error = e.what();
        }
        {
            std::lock_guard lock(sh.mutex);
            sh.rendered_generation = applied_generation;
            sh.applied = fed;
            sh.picking = false;
            sh.busy = false;
            if (!error.empty()) {
                sh.render_error = error;
                // A settings change that failed (a bad TF file) must not leave the UI waiting.
                sh.rendered_generation = sh.desired_generation = applied_generation = generation;
            }
        }
        sh.cv.notify_all();
        if (!error.empty()) err << "fovea-view: " << error << "\n";
    }
}

// The UI: the window, its input, the script, the panel.
class App {
  public:
    App(const ViewArgs& args, Window& window, Shared& sh, Log& log, std::ostream& err,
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

    // Runs until Esc, quit or the window closes.
    void run() {
        auto next = Clock::now();
        const auto started = next;
        std::uint64_t frames = 0;
        while (!m_quit && !m_window.should_close()) {
            ++frames;
            if (m_drag.moved) ++m_drag.ui_frames;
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

  private:
    // A mouse gesture in progress: from the press to the release.
    struct Drag {
        bool active = false, pan = false;
        bool slice = false;  // began in a slice: it moves the fovea, not the view
        bool moved = false;  // left the click slop: a drag, not a click
        double start_x = 0, start_y = 0, last_x = 0, last_y = 0;
        Clock::time_point moved_at;
        std::uint64_t ui_frames = 0, pictures = 0;
    };
    // A screenshot waiting for its picture: everything that had arrived when it was asked for
    // (`target`, fixed once a pending click and its SetFovea are through).
    struct PendingShot {
        std::string file;
        std::optional<std::uint64_t> target;
        std::uint64_t generation = 0;
        Clock::time_point asked;
        std::uint64_t ui_frames = 0;  // drawn while it waited
    };
    // A scripted drag being played, one mouse move a UI frame.
    struct ScriptDrag {
        bool active = false;
        Action act;
        Clock::time_point start;
    };

    std::int64_t ms_now() const {
        return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - m_t0).count();
    }

    void log_action(const std::string& what) {
        char stamp[32];
        std::snprintf(stamp, sizeof stamp, "[%6lld ms] ", static_cast<long long>(ms_now()));
        m_log.line(stamp + what);
    }

    InputEvent mouse(InputEvent::Kind kind, double x, double y, bool shift = false) const {
        InputEvent e;
        e.kind = kind;
        e.x = x;
        e.y = y;
        e.shift = shift;
        return e;
    }

    // Plays the scripted drag on: one move a frame, the release (and, within the slop, the
    // click) at the end. False while it still runs.
    bool play_drag() {
        if (!m_script_drag.active) return true;
        const Action& a = m_script_drag.act;
        const double elapsed_ms =
            std::chrono::duration<double, std::milli>(Clock::now() - m_script_drag.start).count();
        const double f = a.ms > 0 ? std::min(1.0, elapsed_ms / a.ms) : 1.0;
        const double x = a.a + f * (a.c - a.a), y = a.b + f * (a.d - a.b);
        handle(mouse(InputEvent::Kind::move, x, y, a.shift), true);
        if (f < 1) return false;
        handle(mouse(InputEvent::Kind::release, x, y, a.shift), true);
        if (std::hypot(a.c - a.a, a.d - a.b) < click_slop_px)
            handle(mouse(InputEvent::Kind::click, a.a, a.b), true);
        m_script_drag.active = false;
        return true;
    }

    // The stream is complete or stopped (Done applied), or can no longer come.
    bool stream_done() {
        std::lock_guard lock(m_sh.mutex);
        return m_sh.figures.done || m_sh.ended;
    }

    void run_script() {
        if (m_shot) return;  // the screenshot asked for comes first
        if (m_waiting_done) {
            if (!stream_done() && Clock::now() < *m_waiting_done) return;
            m_waiting_done.reset();
        }
        if (!play_drag()) return;
        while (m_next_action < m_script.size() && Clock::now() >= m_resume) {
            const Action& act = m_script[m_next_action++];
            switch (act.kind) {
                case Action::Kind::wait:
                    log_action(act.text);
                    m_resume = Clock::now() + std::chrono::microseconds(std::llround(act.a * 1e3));
                    break;
                case Action::Kind::wait_done:
                    log_action(act.text);
                    m_waiting_done = Clock::now() + std::chrono::microseconds(std::llround(act.a * 1e3));
                    if (!stream_done()) return;
                    m_waiting_done.reset();
                    break;
                case Action::Kind::click:
                    log_action(act.text);
                    handle(mouse(InputEvent::Kind::click, act.a, act.b), true);
                    break;
                case Action::Kind::drag:
                    log_action(act.text);
                    handle(mouse(InputEvent::Kind::press, act.a, act.b, act.shift), true);
                    m_script_drag = {true, act, Clock::now()};
                    if (!play_drag()) return;
                    break;
                case Action::Kind::wheel: {
                    log_action(act.text);
                    InputEvent e = mouse(InputEvent::Kind::scroll, 0.5 * m_window.image_width(),
                                         0.5 * m_window.image_height());
                    e.wheel = act.a;
                    handle(e, true);
                    break;
                }
                case Action::Kind::key:
                    log_action(act.text);
                    handle({InputEvent::Kind::key, act.key, 0, 0}, true);
                    break;
                case Action::Kind::screenshot:
                    log_action("screenshot " + act.text);
                    screenshot(act.text);
                    if (m_shot) return;
                    break;
                case Action::Kind::quit:
                    log_action(act.text);
                    m_quit = true;
                    return;
            }
        }
    }

    void change(const std::function<void(Settings&)>& f) {
        {
            std::lock_guard lock(m_sh.mutex);
            f(m_sh.desired);
            ++m_sh.desired_generation;
        }
        m_sh.cv.notify_all();
    }

    // Changes the view the render thread is asked for (the newest request wins; the UI never
    // waits for it) and logs the new view.
    void change_view(const std::function<void(WorldView&)>& f) {
        WorldView v;
        change([&](Settings& s) {
            f(s.render.view);
            v = s.render.view;
        });
        m_log.line("view " + view_text(v));
    }

    // The camera of `view` at the size the 3-D pane is drawn.
    Camera camera_of(const WorldView& view) const {
        return Camera(m_opened.dims, m_affine, view, m_frame ? m_frame->render.size : m_args.size);
    }

    void drag_to(double x, double y) {
        const double dx = x - m_drag.last_x, dy = y - m_drag.last_y;
        m_drag.last_x = x;
        m_drag.last_y = y;
        if (dx == 0 && dy == 0) return;
        if (!m_drag.pan) {
            change_view([&](WorldView& v) { v = rotated(v, dx, dy); });
            return;
        }
        // The picture follows the mouse: a window pixel is 1/scale picture pixels, each of the
        // camera's pixel size; moving the picture right moves the window centre left.
        const double scale = m_window.placement().scale;
        change_view([&](WorldView& v) {
            const Camera camera = camera_of(v);
            v.pan_right_mm -= dx / scale * camera.pixel_mm_x();
            v.pan_up_mm += dy / scale * camera.pixel_mm_y();
        });
    }

    // The canvas pixel under window point (wx, wy); nullopt off the canvas.
    std::optional<std::pair<int, int>> canvas_pixel(double wx, double wy) const {
        if (!m_frame || m_frame->canvas.width == 0) return std::nullopt;
        const auto [fx, fy] = m_window.placement().to_picture(wx, wy);
        const int x = int(std::floor(fx)), y = int(std::floor(fy));
        if (x < 0 || y < 0 || x >= m_frame->canvas.width || y >= m_frame->canvas.height)
            return std::nullopt;
        return std::pair{x, y};
    }

    // The slice pane under window point (wx, wy), if any.
    const SlicePane* slice_pane_at(double wx, double wy) const {
        const auto c = canvas_pixel(wx, wy);
        if (!c) return nullptr;
        for (const SlicePane& sp : m_frame->slices)
            if (sp.pane.rect.contains(c->first, c->second)) return &sp;
        return nullptr;
    }

    // Moves the fovea to `voxel` (a slice click, drag or wheel). One SetFovea waits at most:
    // a drag replaces the one not yet sent instead of queueing every voxel it crossed.
    void move_fovea(const Position3& voxel) {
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
    std::optional<Position3> fovea_heading() {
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

    // A click or drag in a slice: the fovea goes to the voxel that pixel shows.
    bool slice_pick(double wx, double wy) {
        const SlicePane* sp = slice_pane_at(wx, wy);
        if (!sp) return false;
        const auto c = canvas_pixel(wx, wy);
        const auto src = sp->fit.source(c->first, c->second);
        if (!src) return true;  // the pane's margin: nothing there
        const Position3 v = sp->sampling.voxel(src->first, src->second);
        if (fovea_heading() != v)
            m_log.line("slice " + to_string(sp->pane.plane) + " pixel=" +
                       std::to_string(src->first) + "," + std::to_string(src->second) +
                       " voxel=" + std::to_string(v[0]) + "," + std::to_string(v[1]) + "," +
                       std::to_string(v[2]));
        move_fovea(v);
        return true;
    }

    // The wheel over a slice steps the fovea one voxel through it, as in a slice viewer.
    void slice_step(const SlicePane& sp, double notches) {
        const int axis = sp.sampling.axes.normal_axis;
        Position3 v = fovea_heading().value_or(m_frame->fovea);
        const std::int64_t step = notches > 0 ? 1 : -1;
        v[axis] = std::clamp<std::int64_t>(v[axis] + step, 0, m_opened.dims[axis] - 1);
        move_fovea(v);
    }

    void pick(double wx, double wy) {
        // The picture the user sees, and the view it was rendered with.
        if (slice_pick(wx, wy)) return;
        const auto c = canvas_pixel(wx, wy);
        if (!c || !m_frame->volume_pane || m_frame->image.width == 0) return;
        const auto src = m_frame->volume_fit.source(c->first, c->second);
        if (!src) return;
        const int x = src->first, y = src->second;
        m_log.line("pick pixel=" + std::to_string(x) + "," + std::to_string(y) +
                   " size=" + std::to_string(m_frame->render.size) + " view " +
                   view_text(m_frame->render.view));
        std::lock_guard lock(m_sh.mutex);
        m_sh.pick = std::pair{x, y};
        m_sh.pick_render = m_frame->render;
        m_sh.cv.notify_all();
    }

    void handle(const InputEvent& e, bool scripted) {
        switch (e.kind) {
            case InputEvent::Kind::click:
                if (!scripted)
                    log_action("click " + std::to_string(int(e.x)) + " " +
                               std::to_string(int(e.y)));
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
            case InputEvent::Kind::press:
                m_drag = Drag{};
                m_drag.active = true;
                m_drag.slice = slice_pick(e.x, e.y);
                m_drag.pan = e.button == 1 || e.shift;
                m_drag.start_x = m_drag.last_x = e.x;
                m_drag.start_y = m_drag.last_y = e.y;
                return;
            case InputEvent::Kind::move:
                if (!m_drag.active) return;
                if (m_drag.slice) {
                    slice_pick(e.x, e.y);
                    return;
                }
                if (!m_drag.moved) {
                    if (std::hypot(e.x - m_drag.start_x, e.y - m_drag.start_y) < click_slop_px)
                        return;
                    m_drag.moved = true;
                    m_drag.moved_at = Clock::now();
                }
                drag_to(e.x, e.y);
                return;
            case InputEvent::Kind::release:
                if (m_drag.active && m_drag.slice) {
                    slice_pick(e.x, e.y);
                } else if (m_drag.active && m_drag.moved) {
                    drag_to(e.x, e.y);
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
                m_drag = Drag{};
                return;
            case InputEvent::Kind::scroll:
                if (const SlicePane* sp = slice_pane_at(e.x, e.y)) {
                    slice_step(*sp, e.wheel);
                    return;
                }
                change_view([&](WorldView& v) {
                    v.zoom =
                        std::clamp(v.zoom * std::pow(zoom_per_notch, e.wheel), zoom_min, zoom_max);
                });
                return;
            case InputEvent::Kind::key:
                break;
        }
        if (!scripted) log_action("key " + to_string(e.key));
        static const char* const views[] = {"left",      "right",    "anterior",
                                            "posterior", "superior", "inferior"};
        switch (e.key) {
            case Key::view1:
            case Key::view2:
            case Key::view3:
            case Key::view4:
            case Key::view5:
            case Key::view6:
                // A snap keeps the zoom and the pan.
                change_view([&](WorldView& v) {
                    WorldView snapped = parse_world_view(views[int(e.key) - int(Key::view1)]);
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
                    s.renderer = s.renderer == RendererKind::thick
                                     ? (s.reference_kept ? RendererKind::straightforward
                                                         : RendererKind::leaves)
                                 : s.renderer == RendererKind::straightforward
                                     ? RendererKind::leaves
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

    // +/− and B change the running stream: the server applies them to what is still unsent.
    void send_limits() {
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
    void pull_frame() {
        std::shared_ptr<const Frame> frame;
        {
            std::lock_guard lock(m_sh.mutex);
            if (m_sh.frame_serial == m_shown_serial) return;
            m_shown_serial = m_sh.frame_serial;
            frame = m_sh.frame;
        }
        m_frame = frame;
        if (!frame || frame->canvas.width == 0) return;
        if (!m_area_fixed) {
            const int side = m_args.size > 0
                                 ? m_args.size
                                 : std::max(frame->canvas.width, frame->canvas.height);
            m_window.set_image_size(side, side);
            m_area_fixed = true;
            // The other layouts share that square too.
            if (m_args.size <= 0) change([&](Settings& s) { s.canvas_side = side; });
        }
        if (m_drag.moved) ++m_drag.pictures;
        m_window.set_picture(frame->canvas.width, frame->canvas.height, frame->canvas.rgb);
    }

    // Asks for a screenshot: it is written once the picture shows everything that had arrived
    // by then, with the settings asked for — the window keeps running meanwhile, and a script
    // waits for it before its next action.
    void screenshot(const std::string& file) {
        m_shot = PendingShot{file, std::nullopt, 0, Clock::now(), 0};
        take_screenshot_when_ready();
    }

    // Writes the pending screenshot if its picture is ready. A click or a message still to be
    // sent first joins what it waits for (the picture after the click); after 60 s it is taken
    // as it is.
    void take_screenshot_when_ready() {
        if (!m_shot) return;
        bool ready = false;
        {
            std::lock_guard lock(m_sh.mutex);
            if (!m_shot->target && !m_sh.pick && !m_sh.picking && m_sh.to_send.empty()) {
                m_shot->target = m_sh.arrived;
                m_shot->generation = m_sh.desired_generation;
            }
            ready = m_sh.quit || (m_sh.ended && m_sh.applied >= m_sh.arrived) ||
                    (m_shot->target && m_sh.applied >= *m_shot->target &&
                     m_sh.rendered_generation >= m_shot->generation && !m_sh.pick);
            if (ready && m_shot->target)
                m_log.line("screenshot " + m_shot->file + " after " +
                           std::to_string(m_shot->ui_frames) + " UI frames, showing " +
                           std::to_string(*m_shot->target) + " messages");
        }
        if (!ready && Clock::now() - m_shot->asked < 60s) {
            ++m_shot->ui_frames;
            return;
        }
        const std::string file = std::exchange(m_shot, std::nullopt)->file;
        pull_frame();
        write_screenshot(file);
    }

    // Writes what the window shows: with no panel that is the picture itself (no overlays);
    // with one, the window read back.
    void write_screenshot(const std::string& file) {
        try {
            if (m_args.no_panel) {
                if (!m_frame) throw FormatError("no picture yet");
                if (m_frame->layout == Layout::volume) {
                    write_image(m_frame->image, file);  // the exact floats
                } else {
                    const Canvas& c = m_frame->canvas;
                    write_image(from_rgb8(c.width, c.height, c.rgb), file);
                }
            } else {
                Capture capture;
                draw(&capture);
                write_image(from_rgb8(capture.width, capture.height, capture.rgb), file);
            }
        } catch (const std::exception& e) {
            m_err << "fovea-view: screenshot " << file << ": " << e.what() << "\n";
        }
    }

    void draw(Capture* capture) {
        m_window.begin_frame();
        overlays();
        if (!m_args.no_panel) panel();
        m_window.end_frame(capture);
    }

    // Over the picture: for the 3-D pane, in the view it was rendered with, the anatomical
    // letter of the world axis nearest each edge's direction, a world-axis triad, and (C) the
    // fovea crosshair; for each slice pane its name and index, its letters and the crosshair.
    void overlays() {
        if (!m_frame || m_frame->canvas.width == 0) return;
        std::optional<Position3> fovea;
        {
            std::lock_guard lock(m_sh.mutex);
            fovea = m_sh.figures.fovea;
        }
        const Placement p = m_window.placement();
        if (m_frame->volume_pane && m_frame->image.width > 0) volume_overlay(p, fovea);
        for (const SlicePane& sp : m_frame->slices) slice_overlay(p, sp);
    }

    // Text with a shadow, centred on (cx, cy) (left-aligned at cx when `left`).
    static void label(ImDrawList* dl, float cx, float cy, const char* text, ImU32 colour,
                      bool left = false) {
        const ImVec2 size = ImGui::CalcTextSize(text);
        const ImVec2 at(std::round(left ? cx : cx - 0.5f * size.x), std::round(cy - 0.5f * size.y));
        dl->AddText(ImVec2(at.x + 1, at.y + 1), IM_COL32(0, 0, 0, 200), text);
        dl->AddText(at, colour, text);
    }

    // Letters at the edges of a picture occupying window rectangle [x0, x1] × [y0, y1].
    // `top_inset` leaves room for a pane's title above the top letter.
    static void edge_letters(ImDrawList* dl, float x0, float y0, float x1, float y1,
                             const Vec3& right, const Vec3& up, float top_inset = 10) {
        const ImU32 text_colour = IM_COL32(255, 235, 120, 255);
        const Vec3 minus_right{-right[0], -right[1], -right[2]};
        const Vec3 minus_up{-up[0], -up[1], -up[2]};
        const char letters[4][2] = {{axis_letter(right), 0},
                                    {axis_letter(minus_right), 0},
                                    {axis_letter(up), 0},
                                    {axis_letter(minus_up), 0}};
        const float inset = 10;
        label(dl, x1 - inset, 0.5f * (y0 + y1), letters[0], text_colour);
        label(dl, x0 + inset, 0.5f * (y0 + y1), letters[1], text_colour);
        label(dl, 0.5f * (x0 + x1), y0 + top_inset, letters[2], text_colour);
        label(dl, 0.5f * (x0 + x1), y1 - inset, letters[3], text_colour);
    }

    static void crosshair(ImDrawList* dl, float cx, float cy, float gap, float reach, ImU32 c) {
        for (const float sgn : {-1.f, 1.f}) {
            dl->AddLine(ImVec2(cx + sgn * gap, cy), ImVec2(cx + sgn * reach, cy), c, 1.5f);
            dl->AddLine(ImVec2(cx, cy + sgn * gap), ImVec2(cx, cy + sgn * reach), c, 1.5f);
        }
    }

    void volume_overlay(const Placement& p, const std::optional<Position3>& fovea) {
        const WorldView& v = m_frame->render.view;
        const Vec3 right = v.right();
        const Fit& fit = m_frame->volume_fit;
        const auto [x0d, y0d] = p.to_window(fit.x, fit.y);
        const auto [x1d, y1d] = p.to_window(fit.x + fit.shown_width, fit.y + fit.shown_height);
        const float x0 = float(x0d), y0 = float(y0d), x1 = float(x1d), y1 = float(y1d);
        ImDrawList* dl = m_window.overlay_draw_list();
        edge_letters(dl, x0, y0, x1, y1, right, v.up);

        // The triad: world x, y, z projected on (right, up), bottom left.
        const float length = 22;
        const ImVec2 o(x0 + 34, y1 - 34);
        static constexpr ImU32 colours[3] = {IM_COL32(235, 60, 60, 255), IM_COL32(60, 210, 60, 255),
                                             IM_COL32(80, 120, 255, 255)};
        static constexpr const char* names[3] = {"x", "y", "z"};
        // Far axes first, so the near ones draw over them.
        int order[3] = {0, 1, 2};
        std::sort(order, order + 3, [&](int a, int b) { return v.direction[a] > v.direction[b]; });
        for (const int k : order) {
            const ImVec2 tip(o.x + length * float(right[k]), o.y - length * float(v.up[k]));
            dl->AddLine(o, tip, colours[k], 2);
            const float dx = tip.x - o.x, dy = tip.y - o.y;
            const float n = std::sqrt(dx * dx + dy * dy);
            if (n > 3) label(dl, tip.x + 7 * dx / n, tip.y + 7 * dy / n, names[k], colours[k]);
        }

        colour_bar(dl, x0, y0, x1, y1);
        try {
            const Camera camera(m_opened.dims, m_affine, v, m_frame->render.size);
            scale_bar(dl, x0 + 10, y0 + 14, x1 - x0, camera.pixel_mm_x() / (p.scale * fit.scale));
        } catch (const std::exception&) {
            // A singular affine: no picture either.
        }

        if (m_crosshair && fovea) {
            try {
                const Vec3 g{double((*fovea)[0]) + 0.5, double((*fovea)[1]) + 0.5,
                             double((*fovea)[2]) + 0.5};
                const Vec3 at = Camera(m_opened.dims, m_affine, v, m_frame->render.size).project(g);
                const auto [cx, cy] = fit.to_canvas(at[0], at[1]);
                const auto [wx, wy] = p.to_window(cx, cy);
                crosshair(dl, float(wx), float(wy), 3, 12, IM_COL32(80, 255, 255, 230));
            } catch (const std::exception&) {
                // A singular affine: no picture either.
            }
        }
    }

    // The transfer function's colours over its range along the bottom right of a picture in
    // window rectangle [x0, x1] × [y0, y1], one window pixel a column, its ends labelled.
    void colour_bar(ImDrawList* dl, float x0, float, float x1, float y1) {
        if (m_frame->bar.empty()) return;
        const int bx0 = int(std::lround(x0 + 0.55f * (x1 - x0)));
        const int bx1 = int(std::lround(x0 + 0.95f * (x1 - x0)));
        const int by1 = int(std::lround(y1)) - 22, by0 = by1 - 8;
        const int width = bx1 - bx0;
        if (width < 8) return;
        dl->AddRect(ImVec2(float(bx0 - 1), float(by0 - 1)), ImVec2(float(bx1 + 1), float(by1 + 1)),
                    IM_COL32(200, 200, 200, 255));
        for (int x = 0; x < width; ++x) {
            const int i = std::min(colour_bar_samples - 1,
                                   int((x + 0.5) / width * colour_bar_samples));
            const auto& c = m_frame->bar[std::size_t(i)];
            dl->AddRectFilled(ImVec2(float(bx0 + x), float(by0)), ImVec2(float(bx0 + x + 1), float(by1)),
                              IM_COL32(c[0], c[1], c[2], 255));
        }
        char lo[32], hi[32];
        std::snprintf(lo, sizeof lo, "%g", m_frame->tf_range.lo);
        std::snprintf(hi, sizeof hi, "%g", m_frame->tf_range.hi);
        const ImU32 text = IM_COL32(230, 230, 230, 255);
        label(dl, float(bx0), float(by1 + 9), lo, text, true);
        label(dl, float(bx1) - ImGui::CalcTextSize(hi).x, float(by1 + 9), hi, text, true);
    }

    // A scale bar from (x, y) to the right: the longest 1-2-5 length in mm that fits in a
    // third of `room` window pixels, at `mm_per_pixel` window pixels.
    void scale_bar(ImDrawList* dl, float x, float y, float room, double mm_per_pixel) {
        if (!(mm_per_pixel > 0) || !std::isfinite(mm_per_pixel) || room < 30) return;
        const double mm = nice_length(room / 3 * mm_per_pixel);
        const float length = float(mm / mm_per_pixel);
        const ImU32 white = IM_COL32(240, 240, 240, 255), shadow = IM_COL32(0, 0, 0, 200);
        for (const auto& [c, d] : {std::pair{shadow, 1.f}, std::pair{white, 0.f}}) {
            dl->AddLine(ImVec2(x + d, y + d), ImVec2(x + length + d, y + d), c, 2);
            dl->AddLine(ImVec2(x + d, y - 4 + d), ImVec2(x + d, y + 4 + d), c, 1);
            dl->AddLine(ImVec2(x + length + d, y - 4 + d), ImVec2(x + length + d, y + 4 + d), c, 1);
        }
        char text[32];
        std::snprintf(text, sizeof text, "%g mm", mm);
        label(dl, x, y + (y > 40 ? -11 : 11), text, white, true);
    }

    // A slice pane: Slicer's colour for the plane on its border, the plane and its index, the
    // letters of the world directions its right and up run along, and the fovea it was cut
    // through.
    void slice_overlay(const Placement& p, const SlicePane& sp) {
        ImDrawList* dl = m_window.overlay_draw_list();
        const ImU32 colour = sp.pane.plane == SlicePlane::axial     ? IM_COL32(240, 80, 80, 255)
                             : sp.pane.plane == SlicePlane::coronal ? IM_COL32(110, 200, 90, 255)
                                                                    : IM_COL32(240, 210, 70, 255);
        const Rect& r = sp.pane.rect;
        const auto [px0, py0] = p.to_window(r.x, r.y);
        const auto [px1, py1] = p.to_window(r.x + r.w, r.y + r.h);
        if (m_frame->slices.size() > 1 || m_frame->volume_pane)
            dl->AddRect(ImVec2(float(px0) + 0.5f, float(py0) + 0.5f),
                        ImVec2(float(px1) - 0.5f, float(py1) - 0.5f), colour);
        const SliceAxes& axes = sp.sampling.axes;
        const auto column = [&](int axis, bool reversed) {
            const double sign = reversed ? -1 : 1;
            return Vec3{sign * m_affine.m[axis], sign * m_affine.m[4 + axis],
                        sign * m_affine.m[8 + axis]};
        };
        const Fit& fit = sp.fit;
        const auto [x0, y0] = p.to_window(fit.x, fit.y);
        const auto [x1, y1] = p.to_window(fit.x + fit.shown_width, fit.y + fit.shown_height);
        edge_letters(dl, float(x0), float(y0), float(x1), float(y1),
                     column(axes.right_axis, axes.right_reversed),
                     column(axes.up_axis, axes.up_reversed),
                     float(std::max(10.0, py0 + 26 - y0)));
        const int n = axes.normal_axis;
        Vec3 centre{double(m_frame->fovea[0]), double(m_frame->fovea[1]), double(m_frame->fovea[2])};
        const Vec3 mm = m_affine.apply(centre);
        char title[96];
        std::snprintf(title, sizeof title, "%s  %c=%lld  (%.1f mm)", to_string(sp.pane.plane).c_str(),
                      "ijk"[n], static_cast<long long>(sp.sampling.through),
                      sp.pane.plane == SlicePlane::axial     ? mm[2]
                      : sp.pane.plane == SlicePlane::coronal ? mm[1]
                                                             : mm[0]);
        label(dl, float(px0) + 6, float(py0) + 10, title, colour, true);
        // Slice pixels are square, the finer in-plane spacing on a side.
        const double pixel_mm = std::min(m_opened.spacing[axes.right_axis],
                                         m_opened.spacing[axes.up_axis]);
        scale_bar(dl, float(px0) + 10, float(py1) - 14, float(px1 - px0),
                  pixel_mm / (fit.scale * p.scale));
        const auto at = sp.sampling.pixel_of(m_frame->fovea);
        const auto [cx, cy] = fit.to_canvas(at[0], at[1]);
        const auto [wx, wy] = p.to_window(cx, cy);
        crosshair(dl, float(wx), float(wy), 4, 16, IM_COL32(80, 255, 255, 230));
    }

    void panel() {
        Figures fig;
        Settings s;
        bool ended = false;
        std::string failure, render_error;
        {
            std::lock_guard lock(m_sh.mutex);
            fig = m_sh.figures;
            s = m_sh.desired;
            ended = m_sh.ended;
            failure = m_sh.failure;
            render_error = m_sh.render_error;
        }
        // Rate: bytes over the last second or so, sampled once a frame.
        const double t = double(micros_since(m_t0)) * 1e-6;
        if (t - m_rate_t >= 1.0) {
            m_rate_bps = 8.0 * double(fig.bytes - m_rate_bytes) / (t - m_rate_t);
            m_rate_t = t;
            m_rate_bytes = fig.bytes;
        }
        ImGui::SetNextWindowPos(ImVec2(float(m_window.image_width()), 0));
        ImGui::SetNextWindowSize(ImVec2(float(panel_width_px), 0));
        ImGui::Begin("fovea-view", nullptr,
                     ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                         ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_AlwaysAutoResize);
        ImGui::Text("%s  %s", m_args.dataset.c_str(), m_args.server.c_str());
        if (ended) {
            ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "server lost");
            if (!failure.empty()) ImGui::TextWrapped("%s", failure.c_str());
        } else {
            if (fig.done && m_stop_rate > 0 && fig.nodes < fig.total_nodes) {
                ImGui::Text("stopped at rate %d (+ for more)", m_stop_rate);
            } else {
                ImGui::Text("%s", fig.done ? "stream complete" : "streaming");
            }
        }
        ImGui::Separator();
        ImGui::Text("bytes      %.2f MB", double(fig.bytes) / 1e6);
        ImGui::Text("nodes      %zu / %llu", fig.nodes,
                    static_cast<unsigned long long>(fig.total_nodes));
        ImGui::Text("rate       %u (complete shells)", fig.rate);
        ImGui::Text("throughput %.1f Mbit/s", m_rate_bps / 1e6);
        if (m_frame) {
            ImGui::Text("render     %.1f ms", m_frame->stats.render_ms);
            ImGui::Text("visits     %llu", static_cast<unsigned long long>(m_frame->stats.visits));
        }
        if (fig.fovea) {
            const Position3& v = *fig.fovea;
            const Vec3 mm =
                Affine{m_opened.affine}.apply({double(v[0]), double(v[1]), double(v[2])});
            ImGui::Text("fovea      %lld,%lld,%lld", static_cast<long long>(v[0]),
                        static_cast<long long>(v[1]), static_cast<long long>(v[2]));
            ImGui::Text("           %.1f, %.1f, %.1f mm", mm[0], mm[1], mm[2]);
        }
        ImGui::Separator();
        ImGui::Text("layout     %s (L)", to_string(s.layout).c_str());
        if (s.layout != Layout::volume)
            ImGui::Text("slices     %s", s.convention == SliceConvention::radiological
                                             ? "radiological (R on the left)"
                                             : "neurological (R on the right)");
        ImGui::Text("view       %s", s.render.view.name.c_str());
        ImGui::Text("zoom       %.3g  pan %.1f, %.1f mm", s.render.view.zoom,
                    s.render.view.pan_right_mm, s.render.view.pan_up_mm);
        ImGui::Text("TF         %s", s.tf.c_str());
        ImGui::Text("TF range   %s", fig.tf_range.c_str());
        if (s.tf.rfind(labels_spec_prefix, 0) == 0)
            ImGui::TextWrapped("labels: %s", labels_coarse_note);
        if (s.render.emphasis.any()) {
            ImGui::Text("emphasis   gain %g, radius %g mm%s%s", s.render.emphasis.gain,
                        s.render.emphasis.radius_mm, s.render.emphasis.translucent ? ", translucent" : "",
                        s.render.emphasis.cutaway ? ", cut-away" : "");
        } else {
            ImGui::Text("emphasis   off");
        }
        ImGui::Text("filter     %s", s.render.post_filter ? "on" : "off");
        ImGui::Text("renderer   %s", to_string(s.renderer).c_str());
        if (m_stop_rate > 0)
            ImGui::Text("stop rate  %d", m_stop_rate);
        else
            ImGui::Text("stop rate  none");
        ImGui::Text("bandwidth  %s", m_bandwidth_on ? "100 Mbit/s asked (B)"
                                     : m_args.bandwidth.empty()
                                         ? "no cap asked"
                                         : (m_args.bandwidth + " asked").c_str());
        if (!render_error.empty()) ImGui::TextWrapped("error: %s", render_error.c_str());
        if (m_help) {
            ImGui::Separator();
            ImGui::TextUnformatted(
                "click  move the fovea\n"
                "drag   turn the view\n"
                "right-drag, shift-drag  pan\n"
                "wheel  zoom\n"
                "1-6    left right anterior posterior\n"
                "       superior inferior\n"
                "0      the --view again, zoom 1\n"
                "C      fovea crosshair\n"
                "L      layout: 3d, four-up, axial,\n"
                "       coronal, sagittal\n"
                "click, drag in a slice  move the fovea\n"
                "wheel in a slice  the next slice\n"
                "T      next TF preset\n"
                "E      fovea emphasis\n"
                "F      low-pass filter\n"
                "R      renderer\n"
                "+ -    stop rate\n"
                "B      toggle a 100 Mbit/s cap\n"
                "S      screenshot\n"
                "H      this help\n"
                "Esc    quit");
        } else {
            ImGui::TextDisabled("H: help");
        }
        ImGui::End();
    }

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
    std::shared_ptr<const Frame> m_frame;
    std::uint64_t m_shown_serial = 0;
    Affine m_affine;
    WorldView m_start_view;  // the --view, for key 0
    Drag m_drag;
    ScriptDrag m_script_drag;
    std::optional<PendingShot> m_shot;
    std::optional<Clock::time_point> m_waiting_done;  // a `wait done` and its deadline
    bool m_area_fixed = false, m_crosshair = false;
    bool m_quit = false, m_help = false, m_bandwidth_on = false;
    int m_stop_rate = 0, m_shots = 0;
    double m_rate_t = 0, m_rate_bps = 0;
    std::uint64_t m_rate_bytes = 0;
};

// Hello, the data set's facts (for the default fovea), Open, Opened: done before the threads
// start, so an unknown data set is one clear error. With --fovea-mm the stream opens at the
// centre voxel and `moved_to` is the voxel the world position falls in, known once Opened
// gives the affine (the caller sends it as a SetFovea).
proto::Opened open_stream(Connection& c, const ViewArgs& args, const std::string& token,
                          std::uint64_t bandwidth_bps, Position3& fovea_out,
                          std::optional<Position3>& moved_to) {
    say_hello(c, "fovea-view", token);
    Position3 fovea{};
    if (args.fovea.empty()) {
        c.send(proto::ListDatasets{});
        const auto list = expect_message<proto::DatasetList>(c, 10s);
        bool found = false;
        for (const auto& d : list.datasets) {
            if (d.name != args.dataset) continue;
            fovea = {d.dims[0] / 2, d.dims[1] / 2, d.dims[2] / 2};
            found = true;
        }
        if (!found) throw UsageError("the server has no data set '" + args.dataset + "'");
    } else {
        fovea = parse_voxel(args.fovea, "--fovea");
    }
    proto::Open open;
    open.dataset = args.dataset;
    open.fovea = voxel_spec(fovea);
    open.bandwidth_bps = bandwidth_bps;
    c.send(open);
    const proto::Opened opened = expect_message<proto::Opened>(c, 30s);
    fovea_out = fovea;
    if (!args.fovea_mm.empty()) {
        moved_to = voxel_from_world(parse_vec3(args.fovea_mm, "--fovea-mm"), Affine{opened.affine},
                                    opened.dims, "--fovea-mm");
    }
    return opened;
}

}  // namespace

int stream_view(const ViewArgs& args, std::ostream& out, std::ostream& err) {
    Settings settings;
    settings.render.view = parse_world_view(args.view);
    settings.render.size = args.size;
    args.picture.apply(settings.render);
    settings.renderer = parse_renderer(args.renderer);
    settings.reference_kept = settings.renderer == RendererKind::straightforward;
    settings.tf = args.tf_range.tf_spec(args.tf);  // --labels
    if (const auto layout = parse_layout(args.layout)) {
        settings.layout = *layout;
    } else {
        throw UsageError("--layout '" + args.layout +
                         "': expected 3d, four-up, axial, coronal or sagittal");
    }
    settings.convention =
        args.neurological ? SliceConvention::neurological : SliceConvention::radiological;
    if (args.size > 0) settings.canvas_side = args.size;
    if (settings.layout != Layout::volume && args.size > 0 && args.size < 16)
        throw UsageError("--layout " + args.layout + " needs --size 16 or more (its panes share it)");
    if (args.size < 0 || args.size > 16384)
        throw UsageError("--size must be 0..16384 (0: one pixel per smallest voxel spacing)");
    const std::uint64_t bps = args.bandwidth.empty() ? 0 : parse_bandwidth_bps(args.bandwidth);
    if (!args.script.empty()) read_script(args.script);  // a bad script fails before connecting
    if (!args.fovea.empty() && !args.fovea_mm.empty())
        throw UsageError("--fovea and --fovea-mm: give one of them");
    if (!args.fovea_mm.empty()) parse_vec3(args.fovea_mm, "--fovea-mm");  // fails early too
    check_transfer_function_spec(settings.tf);  // a preset name, or a ParaView file that loads
    settings.tf_range = args.tf_range.resolve();
    settings.tf_default = args.tf_range.default_range();
    const Access access = args.access.resolve();

    // The display first: without one there is nothing to do, whatever the server says.
    std::unique_ptr<Window> window;
    try {
        window = std::make_unique<Window>(
            args.size > 0 ? args.size : 256, args.size > 0 ? args.size : 256,
            args.no_panel ? 0 : panel_width_px, "fovea-view " + args.dataset);
    } catch (const NoDisplay&) {
        err << no_display_message << "\n";
        return 1;
    }

    const auto t0 = Clock::now();
    const auto [host, port] = parse_host_port(args.server);
    auto connection = Connection::connect(host, port, 5s, access.tls);
    Position3 fovea{};
    std::optional<Position3> moved_to;
    const proto::Opened opened = open_stream(*connection, args, access.token, bps, fovea, moved_to);

    Log log(out);
    Shared sh;
    sh.desired = settings;
    // The player learns the stream and the fovea as fovea-client's does: Open sent, Opened.
    proto::Open open;
    open.dataset = args.dataset;
    open.fovea = voxel_spec(fovea);
    sh.arrivals.push_back({0, true, open, 0});
    sh.arrivals.push_back({micros_since(t0), false, opened, 0});
    sh.arrived = 2;
    log.line("fovea " + std::to_string(fovea[0]) + "," + std::to_string(fovea[1]) + "," +
             std::to_string(fovea[2]));
    if (moved_to) {
        // The receiver sends it first; the render thread logs it as `fovea i,j,k` then.
        const Position3& v = *moved_to;
        log.line("fovea-mm " + args.fovea_mm + " is voxel " + std::to_string(v[0]) + "," +
                 std::to_string(v[1]) + "," + std::to_string(v[2]));
        sh.to_send.push_back(proto::SetFovea{voxel_spec(v)});
    }
    log.line("view " + view_text(settings.render.view));

    std::thread receiver(receive_loop, std::ref(*connection), std::ref(sh), t0);
    std::thread renderer(render_loop, std::ref(sh), std::ref(log), std::ref(err), settings);
    {
        App app(args, *window, sh, log, err, t0, opened);
        app.run();
    }
    {
        std::lock_guard lock(sh.mutex);
        sh.quit = true;
    }
    sh.cv.notify_all();
    renderer.join();
    receiver.join();
    std::lock_guard lock(sh.mutex);
    if (!sh.failure.empty()) err << "fovea-view: " << sh.failure << "\n";
    return sh.broken ? 1 : 0;
}

}  // namespace fovea::client::view::detail
