#include "client/app/layout.hpp"

#include <algorithm>
#include <cmath>

#include "common/util/errors.hpp"

namespace fovea::client {

namespace {

struct Named {
    Layout layout;
    const char* name;
};
constexpr Named names[] = {{Layout::volume, "3d"},
                           {Layout::four_up, "four-up"},
                           {Layout::axial, "axial"},
                           {Layout::coronal, "coronal"},
                           {Layout::sagittal, "sagittal"}};

}  // namespace

std::optional<Layout> parse_layout(std::string_view name) {
    for (const auto& n : names)
        if (name == n.name) return n.layout;
    return std::nullopt;
}

Layout parse_layout_option(const std::string& name) {
    if (const auto layout = parse_layout(name)) return *layout;
    throw common::UsageError("--layout '" + name +
                             "': expected 3d, four-up, axial, coronal or sagittal");
}

std::string to_string(Layout layout) {
    for (const auto& n : names)
        if (n.layout == layout) return n.name;
    return "?";
}

Layout next_layout(Layout layout) {
    constexpr int count = sizeof names / sizeof names[0];
    for (int i = 0; i < count; ++i)
        if (names[i].layout == layout) return names[(i + 1) % count].layout;
    return Layout::volume;
}

std::vector<Pane> layout_panes(Layout layout, int side) {
    FOVEA_CHECK(side >= 1);
    const Rect whole{0, 0, side, side};
    switch (layout) {
        case Layout::volume:
            return {{true, SlicePlane::axial, whole}};
        case Layout::axial:
            return {{false, SlicePlane::axial, whole}};
        case Layout::coronal:
            return {{false, SlicePlane::coronal, whole}};
        case Layout::sagittal:
            return {{false, SlicePlane::sagittal, whole}};
        case Layout::four_up: {
            // Slicer's four-up: red (axial) and 3-D on top, yellow (sagittal) and green
            // (coronal) below.
            const int a = side / 2, b = side - a;
            return {{true, SlicePlane::axial, {a, 0, b, a}},
                    {false, SlicePlane::axial, {0, 0, a, a}},
                    {false, SlicePlane::sagittal, {0, a, a, b}},
                    {false, SlicePlane::coronal, {a, a, b, b}}};
        }
    }
    return {};
}

std::optional<std::pair<int, int>> Fit::source(int cx, int cy) const {
    if (cx < x || cy < y || cx >= x + shown_width || cy >= y + shown_height) return std::nullopt;
    // The canvas pixel's centre, back in the picture; clamped against rounding at the far edge.
    const int px = std::min(width - 1, static_cast<int>((cx - x + 0.5) / scale));
    const int py = std::min(height - 1, static_cast<int>((cy - y + 0.5) / scale));
    return std::pair{px, py};
}

Fit fit_in(const Rect& pane, int width, int height, bool upscale) {
    FOVEA_CHECK(width >= 1 && height >= 1 && pane.w >= 1 && pane.h >= 1);
    Fit f;
    f.width = width;
    f.height = height;
    f.scale = std::min(double(pane.w) / width, double(pane.h) / height);
    if (!upscale) f.scale = std::min(1.0, f.scale);
    // Rounded up, so the picture's last row and column show, if only in part.
    f.shown_width = std::clamp(static_cast<int>(std::ceil(width * f.scale - 1e-9)), 1, pane.w);
    f.shown_height = std::clamp(static_cast<int>(std::ceil(height * f.scale - 1e-9)), 1, pane.h);
    f.x = pane.x + (pane.w - f.shown_width) / 2;
    f.y = pane.y + (pane.h - f.shown_height) / 2;
    return f;
}

double nice_length(double longest) {
    FOVEA_CHECK(longest > 0 && std::isfinite(longest));
    double unit = std::pow(10.0, std::floor(std::log10(longest)));
    // log10 may land a hair off for exact powers of ten.
    if (unit > longest) unit /= 10;
    if (unit * 10 <= longest) unit *= 10;
    for (const double m : {5.0, 2.0, 1.0})
        if (m * unit <= longest) return m * unit;
    return unit;
}

namespace {

template <class Copy>
void paint_with(Canvas& canvas, const Fit& fit, Copy&& copy) {
    for (int cy = std::max(0, fit.y); cy < std::min(canvas.height, fit.y + fit.shown_height);
         ++cy) {
        for (int cx = std::max(0, fit.x); cx < std::min(canvas.width, fit.x + fit.shown_width);
             ++cx) {
            const auto s = fit.source(cx, cy);
            if (!s) continue;
            copy(canvas.rgb.data() + 3 * (std::size_t(cy) * canvas.width + cx), s->first,
                 s->second);
        }
    }
}

}  // namespace

void paint(Canvas& canvas, const Fit& fit, const std::vector<std::uint8_t>& rgb) {
    FOVEA_CHECK(rgb.size() == std::size_t(3) * fit.width * fit.height);
    paint_with(canvas, fit, [&](std::uint8_t* to, int px, int py) {
        const std::uint8_t* from = rgb.data() + 3 * (std::size_t(py) * fit.width + px);
        to[0] = from[0];
        to[1] = from[1];
        to[2] = from[2];
    });
}

void paint(Canvas& canvas, const Fit& fit, const SliceImage& slice) {
    FOVEA_CHECK(slice.width == fit.width && slice.height == fit.height);
    paint_with(canvas, fit, [&](std::uint8_t* to, int px, int py) {
        to[0] = to[1] = to[2] = slice.gray[std::size_t(py) * slice.width + px];
    });
}

}  // namespace fovea::client
