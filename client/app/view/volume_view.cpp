#include "client/app/view/volume_view.hpp"

#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <functional>
#include <memory>
#include <mutex>
#include <ostream>
#include <thread>

#include "client/app/player.hpp"
#include "client/app/view/picking.hpp"
#include "client/app/view/script.hpp"
#include "client/app/view/view_common.hpp"
#include "client/app/view/window.hpp"
#include "client/io/image_io.hpp"
#include "client/net/connection.hpp"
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

// What a render depends on besides the data: changed by the UI, applied by the render thread.
struct Settings {
    RenderSettings render;
    RendererKind renderer = RendererKind::thick;
    std::string tf = "mri-brain";
};

// One finished picture and what made it.
struct Frame {
    Image image;
    std::vector<std::uint8_t> rgb8;  // what the window shows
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
    // UI → render thread
    Settings desired;
    std::uint64_t desired_generation = 0;
    std::optional<std::pair<int, int>> pick;  // image pixel of a click
    RenderSettings pick_render;               // the view of the picture clicked
    bool quit = false;
    // render thread → UI
    std::shared_ptr<const Frame> frame;
    std::uint64_t frame_serial = 0;
    std::uint64_t rendered_generation = 0;
    bool busy = false;
    Figures figures;
    std::string render_error;

    // Everything received so far is in the last picture, with the settings asked for.
    bool settled() const {
        return arrivals.empty() && to_send.empty() && !busy && !pick &&
               rendered_generation == desired_generation;
    }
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
                // Queued as arrivals at once, so settled() never sees a message in between.
                for (const auto& m : sends) sh.arrivals.push_back({micros_since(t0), true, m, 0});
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

// The render thread: owns the Player; feeds what arrived, applies settings and picks, renders
// when the picture changed and hands it to the UI.
void render_loop(Shared& sh, Log& log, std::ostream& err, Settings initial) {
    PlayerOptions options;
    options.out_dir = ".";  // the Player writes nothing here: only render_now is used
    options.write_frames = false;
    options.render = initial.render;
    options.renderer = initial.renderer;
    options.tf = initial.tf;
    Player player(options);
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
            pick_render = sh.pick_render;
            sh.busy = true;
        }
        std::string error;
        try {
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
            bool redraw = false;
            if (generation != applied_generation) {
                PlayerOptions& o = player.options();
                redraw = true;
                o.render = settings.render;
                o.renderer = settings.renderer;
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
            if (player.is_open() && (player.changed() || redraw)) {
                frame = std::make_shared<Frame>();
                frame->image = player.render_now(&frame->stats);
                frame->rgb8 = to_rgb8(frame->image);
                frame->render = player.options().render;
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
            const auto& g = player.fovea();
            sh.figures.fovea =
                Position3{std::int64_t(std::floor(g[0])), std::int64_t(std::floor(g[1])),
                          std::int64_t(std::floor(g[2]))};
        } catch (const std::exception& e) {
            error = e.what();
        }
        {
            std::lock_guard lock(sh.mutex);
            sh.rendered_generation = applied_generation;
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
          m_opened(opened) {
        if (!args.script.empty()) m_script = read_script(args.script);
    }

    // Runs until Esc, quit or the window closes.
    void run() {
        auto next = Clock::now();
        const auto started = next;
        std::uint64_t frames = 0;
        while (!m_quit && !m_window.should_close()) {
            ++frames;
            m_window.poll();
            for (const InputEvent& e : m_window.take_events()) handle(e, false);
            run_script();
            if (m_quit) break;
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
    std::int64_t ms_now() const {
        return std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - m_t0).count();
    }

    void log_action(const std::string& what) {
        char stamp[32];
        std::snprintf(stamp, sizeof stamp, "[%6lld ms] ", static_cast<long long>(ms_now()));
        m_log.line(stamp + what);
    }

    void run_script() {
        while (m_next_action < m_script.size() && Clock::now() >= m_resume) {
            const Action& act = m_script[m_next_action++];
            switch (act.kind) {
                case Action::Kind::wait:
                    log_action(act.text);
                    m_resume = Clock::now() + std::chrono::microseconds(std::llround(act.a * 1e3));
                    break;
                case Action::Kind::click:
                    log_action(act.text);
                    handle({InputEvent::Kind::click, Key::escape, act.a, act.b}, true);
                    break;
                case Action::Kind::key:
                    log_action(act.text);
                    handle({InputEvent::Kind::key, act.key, 0, 0}, true);
                    break;
                case Action::Kind::screenshot:
                    log_action("screenshot " + act.text);
                    screenshot(act.text);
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

    void handle(const InputEvent& e, bool scripted) {
        if (e.kind == InputEvent::Kind::click) {
            if (!scripted)
                log_action("click " + std::to_string(int(e.x)) + " " + std::to_string(int(e.y)));
            std::lock_guard lock(m_sh.mutex);
            if (!m_sh.frame) return;
            // The picture sits at the window's top left, one window pixel per image pixel.
            const int x = int(std::floor(e.x)), y = int(std::floor(e.y));
            if (x < 0 || y < 0 || x >= m_sh.frame->image.width || y >= m_sh.frame->image.height)
                return;
            m_sh.pick = std::pair{x, y};
            m_sh.pick_render = m_sh.frame->render;
            m_sh.cv.notify_all();
            return;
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
            case Key::view6: {
                const WorldView v = parse_world_view(views[int(e.key) - int(Key::view1)]);
                change([&](Settings& s) { s.render.view = v; });
                break;
            }
            case Key::tf:
                change([](Settings& s) {
                    const auto names = TransferFunction::preset_names();
                    auto it = std::find(names.begin(), names.end(), s.tf);
                    s.tf = it == names.end() || it + 1 == names.end() ? names.front() : *(it + 1);
                });
                break;
            case Key::emphasis:
                change([](Settings& s) {
                    if (s.render.emphasis.any()) {
                        s.render.emphasis = Emphasis{};
                    } else {
                        s.render.emphasis.enabled = true;
                        s.render.emphasis.gain = 3;
                        s.render.emphasis.radius_mm = 20;
                    }
                });
                break;
            case Key::filter:
                change([](Settings& s) { s.render.post_filter = !s.render.post_filter; });
                break;
            case Key::renderer:
                change([](Settings& s) {
                    s.renderer = s.renderer == RendererKind::thick ? RendererKind::straightforward
                                 : s.renderer == RendererKind::straightforward
                                     ? RendererKind::leaves
                                     : RendererKind::thick;
                });
                break;
            case Key::plus:
                ++m_stop_rate;
                send_limits();
                break;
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

    // Shows the newest finished picture, resizing the window to it.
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

    void pull_frame() {
        std::shared_ptr<const Frame> frame;
        {
            std::lock_guard lock(m_sh.mutex);
            if (m_sh.frame_serial == m_shown_serial) return;
            m_shown_serial = m_sh.frame_serial;
            frame = m_sh.frame;
        }
        m_frame = frame;
        if (!frame || frame->image.width == 0) return;
        m_window.set_image_size(frame->image.width, frame->image.height);
        m_window.set_picture(frame->image.width, frame->image.height, frame->rgb8);
    }

    // Waits until the render thread holds everything received, then writes what the window
    // shows: with no panel that is the picture itself; with one, the window read back.
    void screenshot(const std::string& file) {
        {
            std::unique_lock lock(m_sh.mutex);
            m_sh.cv.wait_for(lock, 60s, [&] { return m_sh.settled() || m_sh.quit; });
        }
        pull_frame();
        try {
            if (m_args.no_panel) {
                if (!m_frame) throw FormatError("no picture yet");
                write_image(m_frame->image, file);
            } else {
                Capture capture;
                draw(&capture);
                Image image(capture.width, capture.height);
                for (std::size_t i = 0; i < capture.rgb.size(); ++i)
                    image.rgb[i] = float(capture.rgb[i]) / 255.f;
                write_image(image, file);
            }
        } catch (const std::exception& e) {
            m_err << "fovea-view: screenshot " << file << ": " << e.what() << "\n";
        }
    }

    void draw(Capture* capture) {
        m_window.begin_frame();
        if (!m_args.no_panel) panel();
        m_window.end_frame(capture);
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
            ImGui::Text("%s", fig.done ? "stream complete" : "streaming");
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
        ImGui::Text("view       %s", s.render.view.name.c_str());
        ImGui::Text("TF         %s", s.tf.c_str());
        ImGui::Text("emphasis   %s", s.render.emphasis.any() ? "gain 3, radius 20 mm" : "off");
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
                "1-6    views +x -x +y -y +z -z\n"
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
    bool m_quit = false, m_help = false, m_bandwidth_on = false;
    int m_stop_rate = 0, m_shots = 0;
    double m_rate_t = 0, m_rate_bps = 0;
    std::uint64_t m_rate_bytes = 0;
};

// Hello, the data set's facts (for the default fovea), Open, Opened: done before the threads
// start, so an unknown data set is one clear error.
proto::Opened open_stream(Connection& c, const ViewArgs& args, std::uint64_t bandwidth_bps,
                          Position3& fovea_out) {
    say_hello(c, "fovea-view");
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
    return opened;
}

}  // namespace

int stream_view(const ViewArgs& args, std::ostream& out, std::ostream& err) {
    Settings settings;
    settings.render.view = parse_world_view(args.view);
    settings.render.size = args.size;
    settings.renderer = parse_renderer(args.renderer);
    settings.tf = args.tf;
    if (args.size < 0 || args.size > 16384) throw UsageError("--size must be 1..16384");
    const std::uint64_t bps = args.bandwidth.empty() ? 0 : parse_bandwidth_bps(args.bandwidth);
    if (!args.script.empty()) read_script(args.script);  // a bad script fails before connecting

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
    auto connection = Connection::connect(host, port, 5s);
    Position3 fovea{};
    const proto::Opened opened = open_stream(*connection, args, bps, fovea);

    Log log(out);
    Shared sh;
    sh.desired = settings;
    // The player learns the stream and the fovea as fovea-client's does: Open sent, Opened.
    proto::Open open;
    open.dataset = args.dataset;
    open.fovea = voxel_spec(fovea);
    sh.arrivals.push_back({0, true, open, 0});
    sh.arrivals.push_back({micros_since(t0), false, opened, 0});
    log.line("fovea " + std::to_string(fovea[0]) + "," + std::to_string(fovea[1]) + "," +
             std::to_string(fovea[2]));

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
    return 0;
}

}  // namespace fovea::client::view::detail
