// Drawing a PlanarMap with Cairo (issue 5). See map_drawing.hpp.

#include "client/map/map_drawing.hpp"

#include <cairo-svg.h>
#include <cairo.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>
#include <string_view>

#include "common/util/errors.hpp"

namespace fovea::client::map {
namespace {

using common::FormatError;
using common::UsageError;

// Cairo refuses image surfaces wider than this (its pixman limit).
constexpr int max_canvas_px = 32767;

struct SurfaceDeleter {
    void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
    void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};
using Surface = std::unique_ptr<cairo_surface_t, SurfaceDeleter>;
using Context = std::unique_ptr<cairo_t, ContextDeleter>;

void check_style(const DrawStyle& style) {
    if (style.size_px < 1 || style.size_px > max_canvas_px)
        throw UsageError("map drawing: size " + std::to_string(style.size_px) +
                         " px is outside [1, " + std::to_string(max_canvas_px) + "]");
    auto check_width = [](double w, const std::string& what) {
        if (!(w > 0) || !std::isfinite(w))
            throw UsageError("map drawing: line width of " + what + " must be > 0, got " +
                             std::to_string(w));
    };
    check_width(style.line_width_px, "the default style");
    if (!(style.label_font_px > 0) || !std::isfinite(style.label_font_px))
        throw UsageError("map drawing: label font size must be > 0, got " +
                         std::to_string(style.label_font_px));
    for (const auto& [layer, w] : style.layer_width) check_width(w, "layer '" + layer + "'");
}

const Polyline& referenced_line(const PlanarMap& map, const LineRef& ref) {
    FOVEA_CHECK(ref.line < map.lines.size());
    return map.lines[ref.line];
}

// Layers may be left empty by code that has no layers; otherwise they must stay parallel.
const std::string& layer_of(const PlanarMap& map, std::size_t line) {
    static const std::string no_layer;
    return map.line_layers.empty() ? no_layer : map.line_layers[line];
}

void set_rgb(cairo_t* cr, const std::array<double, 3>& c) {
    cairo_set_source_rgb(cr, c[0], c[1], c[2]);
}

void append_region_path(cairo_t* cr, const PlanarMap& map, const Region& region) {
    bool first = true;
    for (const LineRef& ref : region.boundary) {
        const Polyline& line = referenced_line(map, ref);
        for (std::size_t k = 0; k < line.size(); ++k) {
            const Point2& p = line[ref.reversed ? line.size() - 1 - k : k];
            if (first)
                cairo_move_to(cr, p.x, p.y);
            else
                cairo_line_to(cr, p.x, p.y);
            first = false;
        }
    }
    if (!first) cairo_close_path(cr);
}

void select_label_font(cairo_t* cr, double font_px) {
    cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_BOLD);
    cairo_set_font_size(cr, font_px);
}

// Text centred on (cx, cy), `fill` over an outline of `outline`, so it reads on any fill.
void centred_text(cairo_t* cr, const std::string& text, double cx, double cy,
                  const std::array<double, 3>& fill, const std::array<double, 3>& outline) {
    cairo_text_extents_t e;
    cairo_text_extents(cr, text.c_str(), &e);
    cairo_new_path(cr);
    cairo_move_to(cr, cx - 0.5 * e.width - e.x_bearing, cy - 0.5 * e.height - e.y_bearing);
    cairo_text_path(cr, text.c_str());
    set_rgb(cr, outline);
    cairo_set_line_width(cr, 2.5);
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_stroke_preserve(cr);
    set_rgb(cr, fill);
    cairo_fill(cr);
}

double marker_arm(const DrawStyle& style) { return std::max(8.0, style.label_font_px); }

LabelBox legend_box(const DrawStyle& style) {
    const double margin = std::max(4.0, style.label_font_px / 2), pad = 3;
    const double line = 1.3 * style.label_font_px;
    double width = style.legend->bar_px;
    for (const auto& t : style.legend->lines)
        width = std::max(width, label_extent(t, style.label_font_px)[0]);
    const double height = line * double(style.legend->lines.size()) + 6;
    const double bottom = style.size_px - margin;
    return {margin, bottom - height - 2 * pad, margin + width + 2 * pad, bottom};
}

// Names, the fovea marker and the legend, over the map.
void draw_context(cairo_t* cr, const DrawStyle& style) {
    constexpr std::array<double, 3> dark{0.05, 0.05, 0.05}, light{1, 1, 1};
    select_label_font(cr, style.label_font_px);
    for (const MapLabel& l : style.labels)
        centred_text(cr, l.text, l.anchor.x, l.anchor.y, dark, light);
    if (style.fovea_marker) {
        const double x = style.fovea_marker->x, y = style.fovea_marker->y;
        const double gap = 3, arm = marker_arm(style);
        cairo_new_path(cr);
        for (const double s : {-1.0, 1.0}) {
            cairo_move_to(cr, x + s * gap, y);
            cairo_line_to(cr, x + s * arm, y);
            cairo_move_to(cr, x, y + s * gap);
            cairo_line_to(cr, x, y + s * arm);
        }
        set_rgb(cr, light);
        cairo_set_line_width(cr, 4);
        cairo_stroke_preserve(cr);
        cairo_set_source_rgb(cr, 0.85, 0.1, 0.1);
        cairo_set_line_width(cr, 2);
        cairo_stroke(cr);
    }
    if (style.legend) {
        const LabelBox box = legend_box(style);
        cairo_rectangle(cr, box.x0, box.y0, box.x1 - box.x0, box.y1 - box.y0);
        cairo_set_source_rgba(cr, 1, 1, 1, 0.8);
        cairo_fill(cr);
        const double pad = 3, line = 1.3 * style.label_font_px;
        const double bar_y = box.y1 - pad - 3;
        cairo_rectangle(cr, box.x0 + pad, bar_y, style.legend->bar_px, 3);
        set_rgb(cr, dark);
        cairo_fill(cr);
        const std::size_t n = style.legend->lines.size();
        for (std::size_t i = 0; i < n; ++i) {
            cairo_move_to(cr, box.x0 + pad, bar_y - 0.4 * line - line * double(n - i - 1));
            cairo_show_text(cr, style.legend->lines[i].c_str());
        }
    }
}

// One drawing for every surface kind, so the PNG, the SVG and the window show the same map.
void draw(cairo_t* cr, const PlanarMap& map, const DrawStyle& style) {
    FOVEA_CHECK(map.line_layers.empty() || map.line_layers.size() == map.lines.size());
    cairo_set_antialias(cr, CAIRO_ANTIALIAS_GOOD);

    set_rgb(cr, style.background);
    cairo_paint(cr);

    if (!style.region_colors.empty()) {
        FOVEA_CHECK(style.region_colors.size() == map.regions.size());
        cairo_set_fill_rule(cr, CAIRO_FILL_RULE_EVEN_ODD);
        // Largest first: a state drawn with its counties lies under them, not over.
        std::vector<std::pair<double, std::size_t>> order;
        for (std::size_t i = 0; i < map.regions.size(); ++i)
            order.push_back({-std::abs(region_area(map, map.regions[i])), i});
        std::sort(order.begin(), order.end());
        for (const auto& [area, i] : order) {
            if (!style.region_colors[i]) continue;
            append_region_path(cr, map, map.regions[i]);
            set_rgb(cr, *style.region_colors[i]);
            cairo_fill(cr);
        }
    } else if (style.fill_regions) {
        // Even-odd, so a boundary that winds twice round a spot still reads as one region.
        cairo_set_fill_rule(cr, CAIRO_FILL_RULE_EVEN_ODD);
        for (std::size_t i = 0; i < map.regions.size(); ++i) {
            append_region_path(cr, map, map.regions[i]);
            set_rgb(cr, region_fill_color(i));
            cairo_fill(cr);
        }
    }

    if (style.draw_circle) {
        // Half-way between line and background: a frame, not a border of the data. The
        // radius is pulled in by half a stroke so the circle is not cut where it meets the
        // canvas edges.
        std::array<double, 3> frame;
        for (int c = 0; c < 3; ++c) frame[c] = 0.5 * (style.line_color[c] + style.background[c]);
        const double half = 0.5 * style.size_px;
        cairo_new_path(cr);
        cairo_arc(cr, half, half, std::max(0.0, half - 0.5 * style.line_width_px), 0,
                  2 * std::numbers::pi);
        set_rgb(cr, frame);
        cairo_set_line_width(cr, style.line_width_px);
        cairo_stroke(cr);
    }

    // One path per layer, in order of first appearance: where lines of a layer meet, their
    // anti-aliased edges are covered once instead of darkening the joint twice.
    cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
    cairo_set_line_cap(cr, CAIRO_LINE_CAP_ROUND);
    std::vector<bool> drawn(map.lines.size(), false);
    for (std::size_t first = 0; first < map.lines.size(); ++first) {
        if (drawn[first]) continue;
        const std::string& layer = layer_of(map, first);
        cairo_new_path(cr);
        for (std::size_t i = first; i < map.lines.size(); ++i) {
            if (drawn[i] || layer_of(map, i) != layer) continue;
            drawn[i] = true;
            const Polyline& line = map.lines[i];
            for (std::size_t k = 0; k < line.size(); ++k) {
                if (k == 0)
                    cairo_move_to(cr, line[k].x, line[k].y);
                else
                    cairo_line_to(cr, line[k].x, line[k].y);
            }
        }
        const auto width = style.layer_width.find(layer);
        const auto color = style.layer_color.find(layer);
        cairo_set_line_width(
            cr, width != style.layer_width.end() ? width->second : style.line_width_px);
        set_rgb(cr, color != style.layer_color.end() ? color->second : style.line_color);
        cairo_stroke(cr);
    }
    draw_context(cr, style);
}

// The picture on an image surface; Cairo failures here are resource failures (memory).
Surface render_image(const PlanarMap& map, const DrawStyle& style) {
    check_style(style);
    Surface surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, style.size_px, style.size_px));
    if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS)
        throw std::runtime_error(std::string("map drawing: cannot create the canvas: ") +
                                 cairo_status_to_string(cairo_surface_status(surface.get())));
    Context cr(cairo_create(surface.get()));
    draw(cr.get(), map, style);
    if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS)
        throw std::runtime_error(std::string("map drawing: ") +
                                 cairo_status_to_string(cairo_status(cr.get())));
    cairo_surface_flush(surface.get());
    return surface;
}

// Files go through our own stream rather than Cairo's file name functions, so that a failure
// to open names the file with the system's reason, and a short write is caught.
std::ofstream open_for_writing(const std::filesystem::path& file) {
    errno = 0;
    std::ofstream out(file, std::ios::binary | std::ios::trunc);
    if (!out)
        throw FormatError(file.string() + ": cannot open for writing" +
                          (errno != 0 ? std::string(" (") + std::strerror(errno) + ")" : ""));
    return out;
}

void finish_writing(std::ofstream& out, const std::filesystem::path& file) {
    out.close();
    if (!out) throw FormatError(file.string() + ": write failed");
}

cairo_status_t write_to_stream(void* closure, const unsigned char* data, unsigned int length) {
    auto& out = *static_cast<std::ofstream*>(closure);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(length));
    return out ? CAIRO_STATUS_SUCCESS : CAIRO_STATUS_WRITE_ERROR;
}

[[noreturn]] void throw_cairo(const std::filesystem::path& file, cairo_status_t status) {
    throw FormatError(file.string() + ": cannot write the map (" + cairo_status_to_string(status) +
                      ")");
}

// Shortest decimal text of the double nearest k / 1000 has at most 3 decimals, which is what
// nlohmann_json prints; +0.0 keeps "-0.0" out of the file.
double round_3_decimals(double v) {
    FOVEA_CHECK(std::isfinite(v));
    const double r = std::round(v * 1000.0) / 1000.0;
    return r == 0 ? 0.0 : r;
}

}  // namespace

std::vector<LabelBox> context_boxes(const DrawStyle& style) {
    std::vector<LabelBox> out;
    if (style.legend) out.push_back(legend_box(style));
    if (style.fovea_marker) {
        const double arm = marker_arm(style) + 2;
        out.push_back({style.fovea_marker->x - arm, style.fovea_marker->y - arm,
                       style.fovea_marker->x + arm, style.fovea_marker->y + arm});
    }
    return out;
}

std::array<double, 2> label_extent(const std::string& text, double font_px) {
    const Surface surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, 1, 1));
    const Context cr(cairo_create(surface.get()));
    select_label_font(cr.get(), font_px);
    cairo_text_extents_t e;
    cairo_text_extents(cr.get(), text.c_str(), &e);
    return {e.width, e.height};
}

std::array<double, 3> region_fill_color(std::size_t index) {
    // Hues stepped by the golden ratio never repeat and keep consecutive regions far apart;
    // low saturation and high value keep every fill pale.
    const double hue = std::fmod(static_cast<double>(index) * 0.6180339887498949, 1.0) * 6.0;
    const double value = 0.96;
    const double saturation = 0.22;
    const double chroma = value * saturation;
    const double x = chroma * (1 - std::fabs(std::fmod(hue, 2.0) - 1));
    const double m = value - chroma;
    std::array<double, 3> rgb{};
    switch (static_cast<int>(hue)) {
        case 0:
            rgb = {chroma, x, 0};
            break;
        case 1:
            rgb = {x, chroma, 0};
            break;
        case 2:
            rgb = {0, chroma, x};
            break;
        case 3:
            rgb = {0, x, chroma};
            break;
        case 4:
            rgb = {x, 0, chroma};
            break;
        default:
            rgb = {chroma, 0, x};
            break;
    }
    for (double& c : rgb) c += m;
    return rgb;
}

std::vector<std::uint8_t> render_rgba(const PlanarMap& map, const DrawStyle& style) {
    const Surface surface = render_image(map, style);
    const unsigned char* data = cairo_image_surface_get_data(surface.get());
    const int stride = cairo_image_surface_get_stride(surface.get());
    const auto n = static_cast<std::size_t>(style.size_px);
    std::vector<std::uint8_t> rgba(n * n * 4);
    for (std::size_t y = 0; y < n; ++y) {
        // ARGB32 is one native-endian 32-bit word per pixel, colour premultiplied by alpha.
        const auto* row = reinterpret_cast<const std::uint32_t*>(data + y * stride);
        for (std::size_t x = 0; x < n; ++x) {
            const std::uint32_t p = row[x];
            const std::uint32_t a = p >> 24;
            std::uint8_t* out = &rgba[(y * n + x) * 4];
            for (int c = 0; c < 3; ++c) {
                const std::uint32_t v = (p >> (16 - 8 * c)) & 0xffu;
                out[c] = a == 0 ? 0 : static_cast<std::uint8_t>((v * 255 + a / 2) / a);
            }
            out[3] = static_cast<std::uint8_t>(a);
        }
    }
    return rgba;
}

void write_png(const PlanarMap& map, const DrawStyle& style, const std::filesystem::path& file) {
    const Surface surface = render_image(map, style);
    std::ofstream out = open_for_writing(file);
    const cairo_status_t status =
        cairo_surface_write_to_png_stream(surface.get(), write_to_stream, &out);
    if (status != CAIRO_STATUS_SUCCESS) throw_cairo(file, status);
    finish_writing(out, file);
}

void write_svg(const PlanarMap& map, const DrawStyle& style, const std::filesystem::path& file) {
    check_style(style);
    std::ofstream out = open_for_writing(file);
    Surface surface(
        cairo_svg_surface_create_for_stream(write_to_stream, &out, style.size_px, style.size_px));
    if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS)
        throw_cairo(file, cairo_surface_status(surface.get()));
    // Pixels, not Cairo's default points, so the SVG matches the PNG's size in a browser.
    cairo_svg_surface_set_document_unit(surface.get(), CAIRO_SVG_UNIT_PX);
    {
        Context cr(cairo_create(surface.get()));
        draw(cr.get(), map, style);
        if (cairo_status(cr.get()) != CAIRO_STATUS_SUCCESS)
            throw_cairo(file, cairo_status(cr.get()));
    }
    // Finishing is what writes the document; its errors show on the surface.
    cairo_surface_finish(surface.get());
    if (cairo_surface_status(surface.get()) != CAIRO_STATUS_SUCCESS)
        throw_cairo(file, cairo_surface_status(surface.get()));
    surface.reset();
    finish_writing(out, file);
}

void write_lines_geojson(const PlanarMap& map, const std::filesystem::path& file) {
    FOVEA_CHECK(map.line_layers.empty() || map.line_layers.size() == map.lines.size());
    // Regions using each line, each region once, in region order.
    std::vector<std::vector<std::size_t>> users(map.lines.size());
    for (std::size_t r = 0; r < map.regions.size(); ++r) {
        for (const LineRef& ref : map.regions[r].boundary) {
            FOVEA_CHECK(ref.line < map.lines.size());
            auto& u = users[ref.line];
            if (u.empty() || u.back() != r) u.push_back(r);
        }
    }

    nlohmann::json features = nlohmann::json::array();
    for (std::size_t i = 0; i < map.lines.size(); ++i) {
        nlohmann::json coordinates = nlohmann::json::array();
        for (const Point2& p : map.lines[i])
            coordinates.push_back({round_3_decimals(p.x), round_3_decimals(p.y)});
        nlohmann::json regions = nlohmann::json::array();
        for (std::size_t r : users[i]) regions.push_back(map.regions[r].name);
        features.push_back({
            {"type", "Feature"},
            {"geometry", {{"type", "LineString"}, {"coordinates", std::move(coordinates)}}},
            {"properties",
             {{"line", i}, {"layer", layer_of(map, i)}, {"regions", std::move(regions)}}},
        });
    }
    const nlohmann::json collection = {{"type", "FeatureCollection"},
                                       {"features", std::move(features)}};

    std::ofstream out = open_for_writing(file);
    // Compact: the all-counties map has hundreds of thousands of vertices.
    out << collection.dump() << '\n';
    finish_writing(out, file);
}

}  // namespace fovea::client::map
