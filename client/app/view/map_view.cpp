#include "client/app/view/map_view.hpp"

#include <CLI/CLI.hpp>
#include <imgui.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <ostream>
#include <thread>

#include "client/app/access_options.hpp"
#include "client/app/map_options.hpp"
#include "client/app/view/script.hpp"
#include "client/app/view/view_common.hpp"
#include "client/app/view/window.hpp"
#include "client/io/image_io.hpp"
#include "client/map/line_smoothing.hpp"
#include "client/map/map_drawing.hpp"
#include "client/map/map_store.hpp"
#include "client/map/map_view.hpp"
#include "client/net/connection.hpp"
#include "common/foveal/fovea.hpp"
#include "common/util/command_line.hpp"
#include "common/util/errors.hpp"

namespace fovea::client::view::detail {

using namespace fovea::common;
using namespace std::chrono_literals;

namespace {

struct MapWindowArgs : MapViewArgs {
    std::string server, dataset, fovea, script;
    int size = 512;
    bool no_panel = false;
    AccessArgs access;
};

constexpr int map_panel_width_px = 320;

class MapView {
  public:
    MapView(const MapWindowArgs& args, Window& window, Connection& connection, Log& log,
            std::ostream& err, geo::LonLat fovea)
        : m_args(args),
          m_window(window),
          m_connection(connection),
          m_log(log),
          m_err(err),
          m_fovea(fovea),
          m_filter(map::FeatureFilter::parse(args.layers, args.where)),
          m_t0(Clock::now()) {
        if (!args.script.empty()) m_script = read_script(args.script);
    }

    void open(const proto::MapOpened& opened) {
        m_store.open(opened);
        m_dirty = true;
    }

    void run() {
        auto next = Clock::now();
        while (!m_quit && !m_window.should_close()) {
            receive_some();
            m_window.poll();
            for (const InputEvent& e : m_window.take_events()) handle(e);
            run_script();
            if (m_dirty) redraw();
            m_window.begin_frame();
            fovea_marker();
            if (!m_args.no_panel) panel();
            m_window.end_frame(nullptr);
            next += ui_period;
            const auto now = Clock::now();
            if (next < now) next = now;
            std::this_thread::sleep_until(next);
        }
    }

  private:
    // Takes what arrived without blocking the window for long.
    void receive_some() {
        if (m_lost) return;
        try {
            for (int i = 0; i < 16; ++i) {
                const proto::Message m = m_connection.receive(2ms);
                if (const auto* b = std::get_if<proto::TileBatch>(&m)) {
                    m_done = false;
                    if (m_store.apply(*b) > 0) m_dirty = true;
                } else if (std::holds_alternative<proto::Done>(m)) {
                    m_done = true;
                } else if (const auto* e = std::get_if<proto::Error>(&m)) {
                    m_lost = true;
                    m_err << "fovea-view: the server ended the stream: " << e->sentence << "\n";
                    return;
                }
            }
        } catch (const NetError& e) {
            if (!e.timed_out()) {
                m_lost = true;
                m_err << "fovea-view: " << e.what() << " (the last picture stays)\n";
            }
        }
    }

    map::Fisheye fisheye() const {
        return map::Fisheye(m_fovea, m_args.distortion, m_args.extent_km, m_args.size);
    }

    void redraw() {
        m_dirty = false;
        if (!m_store.is_open()) return;
        map::SmoothingParams params;
        params.gamma = m_args.gamma;
        const map::PlanarMap view =
            map::smooth_lines(map::fisheye_view(m_store.assemble(), m_filter, fisheye()), params);
        map::DrawStyle style;
        style.size_px = m_args.size;
        style.layer_width["states"] = 1.6;
        const std::vector<std::uint8_t> rgba = map::render_rgba(view, style);
        m_rgb.resize(rgba.size() / 4 * 3);
        for (std::size_t i = 0, j = 0; i < rgba.size(); i += 4, j += 3) {
            m_rgb[j] = rgba[i];
            m_rgb[j + 1] = rgba[i + 1];
            m_rgb[j + 2] = rgba[i + 2];
        }
        m_window.set_picture(m_args.size, m_args.size, m_rgb);
    }

    // What the window shows: with no panel the map itself (no marker), with one the window
    // read back, as the volume view does.
    void screenshot(const std::string& file) {
        if (m_dirty) redraw();
        try {
            if (m_args.no_panel) {
                // Before the first picture: the blank canvas.
                write_image(m_rgb.empty() ? client::Image(m_args.size, m_args.size)
                                          : client::from_rgb8(m_args.size, m_args.size, m_rgb),
                            file);
                return;
            }
            Capture capture;
            m_window.begin_frame();
            fovea_marker();
            panel();
            m_window.end_frame(&capture);
            write_image(client::from_rgb8(capture.width, capture.height, capture.rgb), file);
        } catch (const std::exception& e) {
            m_err << "fovea-view: screenshot " << file << ": " << e.what() << "\n";
        }
    }

    // The map fovea sits at the fisheye's centre: a crosshair there, over the picture.
    void fovea_marker() {
        const Placement p = m_window.placement();
        if (p.width == 0) return;
        const auto [cx, cy] = p.to_window(0.5 * p.width, 0.5 * p.height);
        ImDrawList* dl = m_window.overlay_draw_list();
        const ImU32 c = IM_COL32(220, 30, 30, 230);
        const ImVec2 at{float(cx), float(cy)};
        for (const float sgn : {-1.f, 1.f}) {
            dl->AddLine(ImVec2(at.x + sgn * 4, at.y), ImVec2(at.x + sgn * 12, at.y), c, 2);
            dl->AddLine(ImVec2(at.x, at.y + sgn * 4), ImVec2(at.x, at.y + sgn * 12), c, 2);
        }
    }

    // The panel beside the map, as the volume view's: the stream, the fisheye, the keys.
    void panel() {
        m_bytes = m_connection.bytes_received();
        const double t = std::chrono::duration<double>(Clock::now() - m_t0).count();
        if (t - m_rate_t >= 1.0) {
            m_rate_bps = 8.0 * double(m_bytes - m_rate_bytes) / (t - m_rate_t);
            m_rate_t = t;
            m_rate_bytes = m_bytes;
        }
        ImGui::SetNextWindowPos(ImVec2(float(m_window.image_width()), 0));
        ImGui::SetNextWindowSize(ImVec2(float(map_panel_width_px), 0));
        ImGui::Begin("fovea-view map", nullptr,
                     ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize |
                         ImGuiWindowFlags_NoCollapse | ImGuiWindowFlags_AlwaysAutoResize);
        ImGui::Text("%s  %s", m_args.dataset.c_str(), m_args.server.c_str());
        if (m_lost) {
            ImGui::TextColored(ImVec4(1, 0.4f, 0.3f, 1), "server lost (the last picture stays)");
        } else {
            ImGui::Text("%s", m_done ? "stream complete" : "streaming");
        }
        ImGui::Separator();
        ImGui::Text("bytes      %.2f MB", double(m_bytes) / 1e6);
        if (m_store.is_open()) {
            ImGui::Text("tiles      %zu", m_store.tiles());
            ImGui::Text("vertices   %zu", m_store.vertices_held());
            ImGui::Text("rate       %u (complete shells)", m_store.complete_rate());
        }
        ImGui::Text("throughput %.1f Mbit/s", m_rate_bps / 1e6);
        ImGui::Text("fovea      %.4f, %.4f", m_fovea.lon, m_fovea.lat);
        ImGui::Separator();
        ImGui::Text("fisheye    d = %.1f, %.0f km radius", m_args.distortion, m_args.extent_km);
        ImGui::Text("smoothing  gamma = %g", m_args.gamma);
        ImGui::Text("layers     %s", m_args.layers.empty() ? "all" : m_args.layers.c_str());
        if (!m_args.where.empty()) ImGui::Text("where      %s", m_args.where.c_str());
        if (m_help) {
            ImGui::Separator();
            ImGui::TextUnformatted(
                "click  move the map fovea\n"
                "+ -    fisheye distortion\n"
                "S      screenshot\n"
                "H      this help\n"
                "Esc    quit");
        } else {
            ImGui::TextDisabled("H: help");
        }
        ImGui::End();
    }

    void log_action(const std::string& what) {
        char stamp[32];
        const auto ms = std::chrono::duration_cast<std::chrono::milliseconds>(Clock::now() - m_t0);
        std::snprintf(stamp, sizeof stamp, "[%6lld ms] ", static_cast<long long>(ms.count()));
        m_log.line(stamp + what);
    }

    void handle(const InputEvent& e) {
        if (e.kind == InputEvent::Kind::click) {
            m_fovea = fisheye().unmap({e.x, e.y});
            char text[96];
            std::snprintf(text, sizeof text, "fovea %.5f,%.5f", m_fovea.lon, m_fovea.lat);
            m_log.line(text);
            if (!m_lost) {
                m_connection.send(
                    proto::SetFovea{{proto::FoveaKind::lon_lat, {m_fovea.lon, m_fovea.lat, 0}}});
            }
            m_dirty = true;
            return;
        }
        if (e.kind != InputEvent::Kind::key) return;  // no drag or zoom on the map
        switch (e.key) {
            case Key::plus:
                m_args.distortion += 0.5;
                m_dirty = true;
                break;
            case Key::minus:
                m_args.distortion = std::max(0.0, m_args.distortion - 0.5);
                m_dirty = true;
                break;
            case Key::screenshot:
                screenshot("fovea-view-map.png");
                m_log.line("screenshot fovea-view-map.png");
                break;
            case Key::help:
                m_help = !m_help;
                break;
            case Key::escape:
                m_quit = true;
                break;
            default:
                break;
        }
    }

    void run_script() {
        while (m_next < m_script.size() && Clock::now() >= m_resume) {
            const Action& act = m_script[m_next++];
            log_action(act.kind == Action::Kind::screenshot ? "screenshot " + act.text : act.text);
            switch (act.kind) {
                case Action::Kind::wait:
                case Action::Kind::wait_done:  // a map has no stream end to wait for: the time
                    m_resume = Clock::now() + std::chrono::milliseconds(std::int64_t(act.a));
                    return;
                case Action::Kind::click:
                    handle({InputEvent::Kind::click, Key::escape, act.a, act.b});
                    break;
                case Action::Kind::key:
                    handle({InputEvent::Kind::key, act.key, 0, 0});
                    break;
                case Action::Kind::drag:
                case Action::Kind::wheel:
                    break;  // the map has no drag or zoom

                case Action::Kind::screenshot:
                    screenshot(act.text);
                    break;
                case Action::Kind::quit:
                    m_quit = true;
                    return;
            }
        }
    }

    MapWindowArgs m_args;
    Window& m_window;
    Connection& m_connection;
    Log& m_log;
    std::ostream& m_err;
    geo::LonLat m_fovea;
    map::FeatureFilter m_filter;
    map::MapStore m_store;
    std::vector<std::uint8_t> m_rgb;
    std::vector<Action> m_script;
    std::size_t m_next = 0;
    Clock::time_point m_t0, m_resume = Clock::now();
    bool m_dirty = false, m_quit = false, m_lost = false, m_done = false, m_help = false;
    std::uint64_t m_bytes = 0, m_rate_bytes = 0;  // received on the wire
    double m_rate_t = 0, m_rate_bps = 0;
};

}  // namespace

int run_map_view(int argc, const char* const* argv, std::ostream& out, std::ostream& err) {
    CLI::App app{"fovea-view map: a fisheye map from fovea-server in a window"};
    MapWindowArgs a;
    app.add_option("--server", a.server, "HOST:PORT of fovea-server")->required();
    add_access_options(app, a.access);
    app.add_option("--dataset", a.dataset, "map data set name")->required();
    app.add_option("--fovea", a.fovea, "map fovea LON,LAT in degrees")->required();
    add_map_options(app, a);  // the same flags and ranges as fovea-client map
    app.add_option("--size", a.size, "window side in pixels (default 512)")
        ->check(CLI::Range(64, 4096));
    app.add_option("--script", a.script, "play timed input from FILE");
    app.add_flag("--no-panel", a.no_panel, "no panel: the window is the map");
    if (const auto code = common::cli::parse(app, "fovea-view map", argc, argv, out, err)) return *code;
    try {
        const Vec3 ll = parse_vec3(a.fovea + ",0", "--fovea");
        if (ll[0] < -180 || ll[0] > 180 || ll[1] < -90 || ll[1] > 90) {
            throw UsageError("--fovea '" + a.fovea + "': expected LON,LAT in degrees");
        }
        if (!a.script.empty()) read_script(a.script);
        const Access access = a.access.resolve();  // a bad flag fails before the window opens
        std::unique_ptr<Window> window;
        try {
            window = std::make_unique<Window>(a.size, a.size, a.no_panel ? 0 : map_panel_width_px,
                                              "fovea-view map " + a.dataset);
        } catch (const NoDisplay&) {
            err << no_display_message << "\n";
            return 1;
        }
        const auto [host, port] = parse_host_port(a.server);
        auto connection = Connection::connect(host, port, 5s, access.tls);
        say_hello(*connection, "fovea-view", access.token);
        proto::Open open;
        open.dataset = a.dataset;
        open.fovea = {proto::FoveaKind::lon_lat, {ll[0], ll[1], 0}};
        connection->send(open);
        const proto::Message opened = connection->receive(10s);
        if (const auto* e = std::get_if<proto::Error>(&opened)) throw NetError(e->sentence);
        if (!std::holds_alternative<proto::MapOpened>(opened)) {
            throw UsageError("data set '" + a.dataset +
                             "' is a volume: use fovea-view without map");
        }
        Log log(out);
        MapView view(a, *window, *connection, log, err, {ll[0], ll[1]});
        view.open(std::get<proto::MapOpened>(opened));
        view.run();
        connection->close();
        return 0;
    } catch (const UsageError& e) {
        err << "fovea-view: " << e.what() << "\n";
        return 2;
    } catch (const NetError& e) {
        err << "fovea-view: " << e.what() << "\n";
        return refused_as_usage(e) ? 2 : 1;
    } catch (const std::exception& e) {
        err << "fovea-view: " << e.what() << "\n";
        return 1;
    }
}

}  // namespace fovea::client::view::detail
