#include "client/app/map_command.hpp"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <ostream>
#include <set>

#include "client/map/map_drawing.hpp"
#include "client/map/map_store.hpp"
#include "client/net/connection.hpp"
#include "common/geo/tile_pyramid.hpp"
#include "common/util/errors.hpp"

namespace fovea::client {

using namespace fovea::common;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

namespace {

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Proper crossings among the lines, on a 1e-4-pixel integer grid with the exact integer test
// of the tile pyramid (the tests judge with GEOS independently).
std::size_t crossings(const map::PlanarMap& m) {
    std::vector<std::vector<geo::GridPoint>> lines;
    for (const auto& l : m.lines) {
        std::vector<geo::GridPoint> g;
        for (const auto& p : l) {
            g.push_back({static_cast<std::int64_t>(std::llround((p.x + 1000) * 1e4)),
                         static_cast<std::int64_t>(std::llround((p.y + 1000) * 1e4))});
        }
        lines.push_back(std::move(g));
    }
    return geo::count_crossings(lines);
}

std::size_t vertex_count(const map::PlanarMap& m) {
    std::size_t n = 0;
    for (const auto& l : m.lines) n += l.size();
    return n;
}

// The value of `key` for a feature: its id, its layer or a property (none: it lacks it).
std::optional<std::string> feature_value(const geo::Feature& f, const std::string& key) {
    if (key == "id") return f.id;
    if (key == "layer") return f.layer;
    const auto it = f.properties.find(key);
    if (it == f.properties.end()) return std::nullopt;
    return it->second;
}

// Refuses a property no kept feature has, naming those there are.
void check_property(const geo::MapData& data, const map::FeatureFilter& filter,
                    const std::string& key, const std::string& option) {
    std::set<std::string> keys = {"id", "layer"};
    for (const auto& f : data.features) {
        if (!filter.keeps(f)) continue;
        if (feature_value(f, key)) return;
        for (const auto& [k, v] : f.properties) keys.insert(k);
    }
    std::string known;
    for (const auto& k : keys) known += (known.empty() ? "" : ", ") + k;
    throw UsageError(option + " '" + key + "': no feature kept has it (properties: " + known +
                     (option == "--fill" ? "; or region" : "") + ")");
}

std::string km_text(double km) {
    char text[32];
    std::snprintf(text, sizeof text, "%.3g km", km);
    return text;
}

}  // namespace

std::string draw_map(const geo::MapData& data, const MapCommandOptions& o, double stream_ms_first,
                     double stream_ms_done, std::size_t tiles) {
    std::filesystem::create_directories(o.out_dir);
    const auto t0 = Clock::now();
    const auto filter = map::FeatureFilter::parse(o.layers, o.where);
    if (!data.features.empty() &&
        std::none_of(data.features.begin(), data.features.end(),
                     [&](const geo::Feature& f) { return filter.keeps(f); })) {
        // An empty map with exit 0 would hide the typo: name what there is to choose from.
        std::set<std::string> keys = {"id"};
        for (const auto& f : data.features) {
            for (const auto& [key, value] : f.properties) keys.insert(key);
        }
        std::string layers, properties;
        for (const auto& l : data.layers) layers += (layers.empty() ? "" : ", ") + l;
        for (const auto& k : keys) properties += (properties.empty() ? "" : ", ") + k;
        throw UsageError("--layers '" + o.layers + "' --where '" + o.where +
                         "' keeps no feature of " + o.dataset + " (layers: " + layers +
                         "; properties: " + properties + ")");
    }
    const map::Fisheye fisheye({o.lon, o.lat}, o.distortion, o.extent_km, o.size_px);
    map::ViewFigures figures;
    const map::PlanarMap before = map::fisheye_view(data, filter, fisheye, 1.0, &figures);
    const double view_ms = ms_since(t0);
    const auto t1 = Clock::now();
    map::SmoothingReport report;
    const map::PlanarMap after = map::smooth_lines(before, o.smoothing, &report);
    const double smooth_ms = ms_since(t1);

    map::DrawStyle style;
    style.size_px = o.size_px;
    style.layer_width["states"] = 1.6;
    style.layer_width["nation"] = 2.0;
    style.label_font_px = std::clamp(o.size_px / 45.0, 9.0, 20.0);
    if (!o.fill.empty() && o.fill != "region") check_property(data, filter, o.fill, "--fill");
    if (!o.names.empty()) check_property(data, filter, o.names, "--names");
    if (o.annotate) {
        // The fisheye magnifies the centre d + 1 times and shrinks the rim as much: one bar,
        // and the ground it covers at the fovea, half way out and at the edge.
        // (A tiny picture's bar is at most its radius, so every tick starts inside the circle.)
        const double r = fisheye.radius_px();
        const double bar = std::min(r, std::max(10.0, std::round(o.size_px / 10.0)));
        const auto ticks = map::fisheye_scale(fisheye, bar, {0, 0.5 * (r - bar), r - bar});
        style.legend = map::DrawStyle::Legend{
            bar,
            {"bar = " + km_text(ticks[0].km) + " at the fovea",
             km_text(ticks[1].km) + " half way out, " + km_text(ticks[2].km) + " at the edge"}};
        style.fovea_marker = fisheye.centre_px();
    }
    nlohmann::json labels_json = nlohmann::json::array();
    for (const auto& [name, m] : {std::pair{"before", &before}, std::pair{"after", &after}}) {
        map::DrawStyle s = style;
        if (o.fill == "region") {
            s.fill_regions = true;
        } else if (!o.fill.empty()) {
            std::vector<std::optional<std::string>> values;
            for (const auto& region : m->regions)
                values.push_back(feature_value(data.features.at(region.feature), o.fill));
            s.region_colors = map::fills_by_value(*m, values);
        }
        if (!o.names.empty()) {
            std::vector<std::string> texts;
            for (const auto& region : m->regions)
                texts.push_back(
                    feature_value(data.features.at(region.feature), o.names).value_or(""));
            const double font = s.label_font_px;
            s.labels = map::place_labels(
                *m, texts, [&](const std::string& t) { return map::label_extent(t, font); },
                o.size_px, map::context_boxes(s));
            if (std::string(name) == "after") {
                for (const auto& l : s.labels) {
                    labels_json.push_back({{"text", l.text},
                                           {"region", l.region},
                                           {"anchor", {l.anchor.x, l.anchor.y}},
                                           {"box", {l.box.x0, l.box.y0, l.box.x1, l.box.y1}}});
                }
            }
        }
        map::write_png(*m, s, o.out_dir / (std::string(name) + ".png"));
        map::write_svg(*m, s, o.out_dir / (std::string(name) + ".svg"));
        map::write_lines_geojson(*m, o.out_dir / (std::string(name) + ".geojson"));
    }
    nlohmann::json j = {{"dataset", o.dataset},
                        {"fovea", {o.lon, o.lat}},
                        {"distortion", o.distortion},
                        {"extent_km", o.extent_km},
                        {"gamma", o.smoothing.gamma},
                        {"features", figures.features},
                        {"arcs", figures.arcs},
                        {"lines", before.lines.size()},
                        {"regions", figures.regions},
                        {"tiles", tiles},
                        {"vertices_before", vertex_count(before)},
                        {"vertices_after", vertex_count(after)},
                        {"crossings_before", crossings(before)},
                        {"crossings_after", crossings(after)},
                        {"worst_area_change", report.worst_area_change},
                        {"energy", report.energy},
                        {"iterations", report.iterations},
                        {"replacements_tried", report.attempted},
                        {"replacements_kept", report.accepted},
                        {"labels", labels_json},
                        {"times_ms",
                         {{"first_batch", stream_ms_first},
                          {"stream_done", stream_ms_done},
                          {"filter_fisheye", view_ms},
                          {"smoothing", smooth_ms},
                          {"pipeline", view_ms + smooth_ms}}}};
    const std::string text = j.dump(2);
    std::ofstream(o.out_dir / "map.json") << text << "\n";
    return text;
}

int run_map_command(const MapCommandOptions& o, std::ostream& out) {
    const auto [host, port] = parse_host_port(o.server);
    const auto t0 = Clock::now();
    auto c = Connection::connect(host, port, 5s, o.access.tls);
    say_hello(*c, "fovea-client", o.access.token);
    proto::Open open;
    open.dataset = o.dataset;
    open.fovea = {proto::FoveaKind::lon_lat, {o.lon, o.lat, 0}};
    c->send(open);
    map::MapStore store;
    proto::Message first = c->receive(30s);
    if (const auto* e = std::get_if<proto::Error>(&first)) throw NetError(e->sentence, e->code);
    if (!std::holds_alternative<proto::MapOpened>(first)) {
        throw UsageError("data set '" + o.dataset +
                         "' is a volume: use fovea-client without 'map'");
    }
    store.open(std::get<proto::MapOpened>(first));
    double first_ms = -1;
    while (true) {
        proto::Message m = c->receive(60s);
        if (std::holds_alternative<proto::Done>(m)) break;
        if (const auto* e = std::get_if<proto::Error>(&m)) throw NetError(e->sentence, e->code);
        const auto* batch = std::get_if<proto::TileBatch>(&m);
        if (!batch) {
            // A map stream holds TileBatch and Done only; anything else is the server's error.
            throw FormatError(std::string("unexpected ") +
                              proto::message_type_name(proto::message_type(m)) +
                              " in a map stream (TileBatch or Done expected)");
        }
        store.apply(*batch);
        if (first_ms < 0) first_ms = ms_since(t0);
    }
    const double done_ms = ms_since(t0);
    c->send(proto::Close{});
    c->close();
    const std::string report = draw_map(store.assemble(), o, first_ms, done_ms, store.tiles());
    const auto j = nlohmann::json::parse(report);
    out << "map " << o.dataset << ": " << j["features"] << " features, " << j["regions"]
        << " regions, " << j["vertices_before"] << " → " << j["vertices_after"]
        << " vertices, crossings " << j["crossings_before"] << " → " << j["crossings_after"]
        << ", worst area change " << j["worst_area_change"] << ", written to " << o.out_dir.string()
        << "\n";
    return 0;
}

}  // namespace fovea::client
