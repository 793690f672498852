#include "client/app/composition.hpp"

#include <algorithm>
#include <cmath>

namespace fovea::client {

namespace {

// 8-bit as the pictures are: round(clamp(v, 0, 1) · 255), no gamma.
std::uint8_t to_8bit(float v) {
    return static_cast<std::uint8_t>(std::lround(std::clamp(v, 0.f, 1.f) * 255.f));
}

}  // namespace

std::shared_ptr<ComposedFrame> compose(Player& player, Layout layout, int canvas_side,
                               const RenderSettings& wanted) {
    auto frame = std::make_shared<ComposedFrame>();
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
            frame->volume_fit = fit_in(pane.rect, frame->image.width, frame->image.height, false);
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

}  // namespace fovea::client
