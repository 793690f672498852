// Annotations over a finished picture; see annotations.hpp. Cairo draws the text onto a
// transparent 8-bit overlay that is then laid over the float image; the bars and the
// crosshair are written into the image directly, so their colours are exact.

#include "client/render/annotations.hpp"

#include <cairo.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <vector>

#include "common/util/errors.hpp"

namespace fovea::client {

namespace {

struct SurfaceDeleter {
    void operator()(cairo_surface_t* s) const { cairo_surface_destroy(s); }
};
struct ContextDeleter {
    void operator()(cairo_t* cr) const { cairo_destroy(cr); }
};

constexpr std::array<float, 3> white{1, 1, 1}, black{0, 0, 0};
constexpr double letter_scale = 1.4;
constexpr double letter_rgb[3] = {1.0, 0.92, 0.47}, label_rgb[3] = {1, 1, 1};

void put(Image& image, int x, int y, const std::array<float, 3>& c) {
    if (x < 0 || y < 0 || x >= image.width || y >= image.height) return;
    float* p = image.pixel(x, y);
    p[0] = c[0];
    p[1] = c[1];
    p[2] = c[2];
}

void fill(Image& image, const PixelRect& r, const std::array<float, 3>& c) {
    for (int y = r.y; y < r.y + r.height; ++y)
        for (int x = r.x; x < r.x + r.width; ++x) put(image, x, y, c);
}

std::string format_value(double v) {
    char text[32];
    std::snprintf(text, sizeof text, "%.4g", v);
    return text;
}

std::string format_bytes(std::uint64_t b) {
    char text[32];
    if (b < 1000) {
        std::snprintf(text, sizeof text, "%llu B", static_cast<unsigned long long>(b));
    } else {
        static constexpr const char* units[] = {"kB", "MB", "GB", "TB"};
        double v = double(b) / 1000;
        int u = 0;
        while (v >= 1000 && u < 3) {
            v /= 1000;
            ++u;
        }
        std::snprintf(text, sizeof text, "%.3g %s", v, units[u]);
    }
    return text;
}

// Text through Cairo's toy API (fontconfig's sans face): enough for short labels, and no
// other font library to carry.
class TextOverlay {
  public:
    TextOverlay(int width, int height, int font_px)
        : m_surface(cairo_image_surface_create(CAIRO_FORMAT_ARGB32, width, height)),
          m_cr(cairo_create(m_surface.get())) {
        if (cairo_surface_status(m_surface.get()) != CAIRO_STATUS_SUCCESS ||
            cairo_status(m_cr.get()) != CAIRO_STATUS_SUCCESS) {
            throw std::runtime_error("annotations: Cairo cannot make a " + std::to_string(width) +
                                     " x " + std::to_string(height) + " overlay");
        }
        cairo_select_font_face(m_cr.get(), "sans-serif", CAIRO_FONT_SLANT_NORMAL,
                               CAIRO_FONT_WEIGHT_BOLD);
        cairo_set_font_size(m_cr.get(), font_px);
    }

    /// Width and height of `text` as drawn.
    std::array<double, 2> extent(const std::string& text) const {
        cairo_text_extents_t e;
        cairo_text_extents(m_cr.get(), text.c_str(), &e);
        return {e.x_advance, e.height};
    }

    /// `text` with its box's top left at (x, y), outlined in black so that it reads on any
    /// background.
    void outlined(const std::string& text, double x, double y, const double rgb[3]) {
        cairo_t* cr = m_cr.get();
        cairo_font_extents_t fe;
        cairo_font_extents(cr, &fe);
        cairo_new_path(cr);
        cairo_move_to(cr, std::round(x), std::round(y + fe.ascent));
        cairo_text_path(cr, text.c_str());
        cairo_set_source_rgba(cr, 0, 0, 0, 0.9);
        cairo_set_line_width(cr, std::max(2.0, fe.height / 6));
        cairo_set_line_join(cr, CAIRO_LINE_JOIN_ROUND);
        cairo_stroke_preserve(cr);
        cairo_set_source_rgb(cr, rgb[0], rgb[1], rgb[2]);
        cairo_fill(cr);
    }

    /// `text` in white on a dark box whose top left is (x, y).
    void boxed(const std::string& text, double x, double y, double pad) {
        cairo_t* cr = m_cr.get();
        cairo_font_extents_t fe;
        cairo_font_extents(cr, &fe);
        const double w = extent(text)[0];
        cairo_rectangle(cr, x, y, w + 2 * pad, fe.height + 2 * pad);
        cairo_set_source_rgba(cr, 0, 0, 0, 0.7);
        cairo_fill(cr);
        cairo_move_to(cr, std::round(x + pad), std::round(y + pad + fe.ascent));
        cairo_set_source_rgb(cr, 1, 1, 1);
        cairo_show_text(cr, text.c_str());
    }

    void font_size(double px) { cairo_set_font_size(m_cr.get(), px); }

    double line_height() const {
        cairo_font_extents_t fe;
        cairo_font_extents(m_cr.get(), &fe);
        return fe.height;
    }

    /// Lays the overlay over the image: premultiplied 8-bit over linear float.
    void composite(Image& image) {
        cairo_surface_flush(m_surface.get());
        const unsigned char* data = cairo_image_surface_get_data(m_surface.get());
        const int stride = cairo_image_surface_get_stride(m_surface.get());
        for (int y = 0; y < image.height; ++y) {
            const auto* row =
                reinterpret_cast<const std::uint32_t*>(data + std::size_t(y) * stride);
            for (int x = 0; x < image.width; ++x) {
                const std::uint32_t v = row[x];
                const float a = float(v >> 24) / 255.f;
                if (a == 0) continue;
                float* p = image.pixel(x, y);
                p[0] = float((v >> 16) & 255) / 255.f + (1 - a) * p[0];
                p[1] = float((v >> 8) & 255) / 255.f + (1 - a) * p[1];
                p[2] = float(v & 255) / 255.f + (1 - a) * p[2];
            }
        }
    }

  private:
    std::unique_ptr<cairo_surface_t, SurfaceDeleter> m_surface;
    std::unique_ptr<cairo_t, ContextDeleter> m_cr;
};

}  // namespace

AnnotationLayout annotation_layout(int width, int height) {
    AnnotationLayout l;
    const int side = std::min(width, height);
    l.font_px = std::clamp(int(std::lround(side / 40.0)), 9, 32);
    l.margin = std::max(3, l.font_px / 2);
    // The colour bar: bottom right, below the right edge's letter, leaving the bottom row to
    // the bottom letter's height.
    const int bar_w = std::max(6, l.font_px);
    const int top = height / 2 + 2 * l.font_px;
    const int bottom = height - l.margin - l.font_px;
    l.colour_bar = {width - l.margin - bar_w, top, bar_w, std::max(1, bottom - top)};
    // The scale bar: bottom left, at most 30 % of the width, so it stays clear of the bottom
    // letter in the middle.
    const int thickness = std::max(3, l.font_px / 3);
    l.scale_bar = {l.margin + 1, height - l.margin - thickness - 1, std::max(1, width * 3 / 10),
                   thickness};
    return l;
}

double colour_bar_value(const PixelRect& bar, int row, const TfRange& range) {
    return range.hi - (row + 0.5) / double(bar.height) * (range.hi - range.lo);
}

ScaleBar scale_bar(double pixel_mm, int max_px) {
    if (!(pixel_mm > 0) || !std::isfinite(pixel_mm) || max_px < 1) {
        throw common::UsageError("scale bar: a pixel of " + std::to_string(pixel_mm) +
                                 " mm and at most " + std::to_string(max_px) +
                                 " pixels cannot make a bar");
    }
    const double longest = max_px * pixel_mm;
    double decade = std::pow(10.0, std::floor(std::log10(longest)));
    double mm = decade;
    for (const double m : {5.0, 2.0, 1.0}) {
        if (m * decade <= longest * (1 + 1e-12)) {
            mm = m * decade;
            break;
        }
    }
    const int px = std::max(1, int(std::lround(mm / pixel_mm)));
    return {mm, std::min(px, max_px)};
}

int crosshair_arm(const AnnotationLayout& layout) { return std::max(8, layout.font_px); }

void annotate(Image& image, const Annotations& a) {
    if (image.width < 1 || image.height < 1) return;
    const AnnotationLayout l = annotation_layout(image.width, image.height);
    TextOverlay text(image.width, image.height, l.font_px);
    const double line = text.line_height();
    const double pad = std::max(2, l.font_px / 4);

    double top_clear = l.margin;  // where the top letter may start
    if (!a.text.empty()) {
        text.boxed(a.text, l.margin, l.margin, pad);
        top_clear = l.margin + line + 2 * pad + 2;
    }
    if (a.letters) {
        // Larger than the labels: the letters are what a reader looks for first.
        text.font_size(letter_scale * l.font_px);
        const double letter_line = text.line_height();
        const auto put_letter = [&](char c, double cx, double cy) {
            const std::string s(1, c);
            const auto [w, h] = text.extent(s);
            text.outlined(s, cx - 0.5 * w, cy - 0.5 * letter_line, letter_rgb);
        };
        const double w = image.width, h = image.height;
        const double half = 0.5 * letter_line + l.margin;
        put_letter(a.letters->right, w - half, 0.5 * h);
        put_letter(a.letters->left, half, 0.5 * h);
        put_letter(a.letters->top, 0.5 * w, top_clear + 0.5 * letter_line);
        put_letter(a.letters->bottom, 0.5 * w, h - half);
        text.font_size(l.font_px);
    }
    std::optional<ScaleBar> bar;
    if (a.pixel_mm > 0) {
        bar = scale_bar(a.pixel_mm, l.scale_bar.width);
        const std::string label = format_value(bar->mm) + " mm";
        text.outlined(label, l.scale_bar.x, l.scale_bar.y - line - 2, label_rgb);
    }
    if (a.colour_bar) {
        const PixelRect& r = l.colour_bar;
        const auto right_aligned = [&](const std::string& s, double y) {
            text.outlined(s, r.x - 4 - text.extent(s)[0], y, label_rgb);
        };
        right_aligned(format_value(a.colour_bar->range.hi), r.y - 0.5 * line);
        right_aligned(format_value(a.colour_bar->range.lo), r.y + r.height - 0.5 * line);
        if (a.colour_bar->window && a.colour_bar->level) {
            right_aligned("W " + format_value(*a.colour_bar->window) + " L " +
                              format_value(*a.colour_bar->level),
                          r.y - 1.7 * line);
        }
    }
    text.composite(image);

    // Exact pixels over the text.
    if (bar) {
        const PixelRect& s = l.scale_bar;
        fill(image, {s.x - 1, s.y - 1, bar->px + 2, s.height + 2}, black);
        fill(image, {s.x, s.y, bar->px, s.height}, white);
    }
    if (a.colour_bar && a.colour_bar->tf) {
        const PixelRect& r = l.colour_bar;
        fill(image, {r.x - 1, r.y - 1, r.width + 2, r.height + 2}, black);
        for (int row = 0; row < r.height; ++row) {
            const TfSample& t =
                a.colour_bar->tf->lookup(colour_bar_value(r, row, a.colour_bar->range));
            fill(image, {r.x, r.y + row, r.width, 1}, {t.r, t.g, t.b});
        }
    }
    if (a.crosshair) {
        const double fx = (*a.crosshair)[0], fy = (*a.crosshair)[1];
        if (std::isfinite(fx) && std::isfinite(fy) && fx >= 0 && fy >= 0 && fx < image.width &&
            fy < image.height) {
            const int cx = int(std::floor(fx)), cy = int(std::floor(fy));
            const int arm = crosshair_arm(l);
            // Black outline first, then the arms: readable on white and on black.
            for (const auto& [colour, grow] :
                 {std::pair{black, 1}, std::pair{crosshair_colour, 0}}) {
                for (int d = crosshair_gap - grow; d <= arm + grow; ++d) {
                    for (int w = -grow; w <= grow; ++w) {
                        put(image, cx + d, cy + w, colour);
                        put(image, cx - d, cy + w, colour);
                        put(image, cx + w, cy + d, colour);
                        put(image, cx + w, cy - d, colour);
                    }
                }
            }
        }
    }
}

std::string stream_figures_text(std::uint32_t complete_rate, std::uint64_t nodes,
                                std::uint64_t total_nodes, std::uint64_t received_bytes,
                                std::uint64_t held_bytes, bool done) {
    char text[192];
    std::snprintf(text, sizeof text,
                  "rate %u%s \xc2\xb7 %llu / %llu nodes \xc2\xb7 %s received "
                  "\xc2\xb7 %s held",
                  complete_rate, done && nodes >= total_nodes ? " (complete)" : "",
                  static_cast<unsigned long long>(nodes),
                  static_cast<unsigned long long>(total_nodes),
                  format_bytes(received_bytes).c_str(), format_bytes(held_bytes).c_str());
    return text;
}

}  // namespace fovea::client
