#include "client/app/view/picking.hpp"

#include "client/render/picking.hpp"

namespace fovea::client::view::detail {

using namespace fovea::common;

const SlicePane* slice_pane_at(const ComposedFrame& frame, int cx, int cy) {
    if (cx < 0 || cy < 0 || cx >= frame.canvas.width || cy >= frame.canvas.height) return nullptr;
    for (const SlicePane& sp : frame.slices)
        if (sp.pane.rect.contains(cx, cy)) return &sp;
    return nullptr;
}

CanvasPick pick_at(const ComposedFrame& frame, int cx, int cy) {
    CanvasPick p;
    if (cx < 0 || cy < 0 || cx >= frame.canvas.width || cy >= frame.canvas.height) return p;
    if (const SlicePane* sp = slice_pane_at(frame, cx, cy)) {
        p.kind = CanvasPick::Kind::slice;
        p.slice = sp;
        p.slice_pixel = sp->fit.source(cx, cy);
        if (p.slice_pixel)
            p.voxel = sp->sampling.voxel(p.slice_pixel->first, p.slice_pixel->second);
        return p;
    }
    if (!frame.volume_pane || frame.image.width == 0) return p;
    const auto src = frame.volume_fit.source(cx, cy);
    if (!src) return p;
    p.kind = CanvasPick::Kind::volume_pixel;
    p.pixel = *src;
    return p;
}

std::optional<Position3> pick_voxel(const CoefficientStore& store, const BakedTransferFunction& tf,
                                    const RenderSettings& settings, const FoveaPoint<3>& fovea,
                                    int px, int py) {
    return store.visit([&](auto, const auto&, const auto& octree) {
        return client::pick_voxel(octree, tf, settings, fovea, px, py);
    });
}

}  // namespace fovea::client::view::detail
