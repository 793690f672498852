// The App's drawing, with Dear ImGui over the picture and beside it — never in the picture, so
// the headless renderers and the --no-panel screenshots are untouched: the overlays (for the
// 3-D pane the orientation letters, the world-axis triad, the colour bar, the scale bar and
// the fovea crosshair; for each slice pane its plane, index, letters, scale bar and
// crosshair) and the panel (the stream's figures, the settings, the keys).

#include <imgui.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "client/app/view/volume_app.hpp"
#include "client/render/orientation.hpp"

namespace fovea::client::view::detail {

using namespace fovea::common;

namespace {

// Text with a shadow, centred on (cx, cy) (left-aligned at cx when `left`).
void label(ImDrawList* dl, float cx, float cy, const char* text, ImU32 colour, bool left = false) {
    const ImVec2 size = ImGui::CalcTextSize(text);
    const ImVec2 at(std::round(left ? cx : cx - 0.5f * size.x), std::round(cy - 0.5f * size.y));
    dl->AddText(ImVec2(at.x + 1, at.y + 1), IM_COL32(0, 0, 0, 200), text);
    dl->AddText(at, colour, text);
}

// Letters at the edges of a picture occupying window rectangle [x0, x1] × [y0, y1].
// `top_inset` leaves room for a pane's title above the top letter.
void edge_letters(ImDrawList* dl, float x0, float y0, float x1, float y1, const Vec3& right,
                  const Vec3& up, float top_inset = 10) {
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

void crosshair(ImDrawList* dl, float cx, float cy, float gap, float reach, ImU32 c) {
    for (const float sgn : {-1.f, 1.f}) {
        dl->AddLine(ImVec2(cx + sgn * gap, cy), ImVec2(cx + sgn * reach, cy), c, 1.5f);
        dl->AddLine(ImVec2(cx, cy + sgn * gap), ImVec2(cx, cy + sgn * reach), c, 1.5f);
    }
}

// The transfer function's colours over its range along the bottom right of a picture in
// window rectangle [x0, x1] × [y0, y1], one window pixel a column, its ends labelled.
void colour_bar(ImDrawList* dl, const ComposedFrame& frame, float x0, float, float x1, float y1) {
    if (frame.bar.empty()) return;
    const int bx0 = int(std::lround(x0 + 0.55f * (x1 - x0)));
    const int bx1 = int(std::lround(x0 + 0.95f * (x1 - x0)));
    const int by1 = int(std::lround(y1)) - 22, by0 = by1 - 8;
    const int width = bx1 - bx0;
    if (width < 8) return;
    dl->AddRect(ImVec2(float(bx0 - 1), float(by0 - 1)), ImVec2(float(bx1 + 1), float(by1 + 1)),
                IM_COL32(200, 200, 200, 255));
    for (int x = 0; x < width; ++x) {
        const int i = std::min(colour_bar_samples - 1, int((x + 0.5) / width * colour_bar_samples));
        const auto& c = frame.bar[std::size_t(i)];
        dl->AddRectFilled(ImVec2(float(bx0 + x), float(by0)),
                          ImVec2(float(bx0 + x + 1), float(by1)), IM_COL32(c[0], c[1], c[2], 255));
    }
    char lo[32], hi[32];
    std::snprintf(lo, sizeof lo, "%g", frame.tf_range.lo);
    std::snprintf(hi, sizeof hi, "%g", frame.tf_range.hi);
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

}  // namespace

void App::draw(Capture* capture) {
    m_window.begin_frame();
    overlays();
    if (!m_args.no_panel) panel();
    m_window.end_frame(capture);
}

// Over the picture: for the 3-D pane, in the view it was rendered with, the anatomical
// letter of the world axis nearest each edge's direction, a world-axis triad, and (C) the
// fovea crosshair; for each slice pane its name and index, its letters and the crosshair.
void App::overlays() {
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

void App::volume_overlay(const Placement& p, const std::optional<Position3>& fovea) {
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

    colour_bar(dl, *m_frame, x0, y0, x1, y1);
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

// A slice pane: Slicer's colour for the plane on its border, the plane and its index, the
// letters of the world directions its right and up run along, and the fovea it was cut
// through.
void App::slice_overlay(const Placement& p, const SlicePane& sp) {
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
                 column(axes.up_axis, axes.up_reversed), float(std::max(10.0, py0 + 26 - y0)));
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
    const double pixel_mm =
        std::min(m_opened.spacing[axes.right_axis], m_opened.spacing[axes.up_axis]);
    scale_bar(dl, float(px0) + 10, float(py1) - 14, float(px1 - px0),
              pixel_mm / (fit.scale * p.scale));
    const auto at = sp.sampling.pixel_of(m_frame->fovea);
    const auto [cx, cy] = fit.to_canvas(at[0], at[1]);
    const auto [wx, wy] = p.to_window(cx, cy);
    crosshair(dl, float(wx), float(wy), 4, 16, IM_COL32(80, 255, 255, 230));
}

void App::panel() {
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
                 ImGuiWindowFlags_NoMove | ImGuiWindowFlags_NoResize | ImGuiWindowFlags_NoCollapse |
                     ImGuiWindowFlags_AlwaysAutoResize);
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
        const Vec3 mm = Affine{m_opened.affine}.apply({double(v[0]), double(v[1]), double(v[2])});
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
                    s.render.emphasis.radius_mm,
                    s.render.emphasis.translucent ? ", translucent" : "",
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

}  // namespace fovea::client::view::detail
