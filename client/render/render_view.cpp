#include "client/render/render_view.hpp"

#include <chrono>
#include <cmath>

#include "common/util/errors.hpp"

namespace fovea::client {

using namespace fovea::common;

RendererKind parse_renderer(const std::string& text) {
    if (text == "thick") return RendererKind::thick;
    if (text == "straightforward") return RendererKind::straightforward;
    if (text == "leaves") return RendererKind::leaves;
    if (text == "exact") return RendererKind::exact;
    throw UsageError("--renderer '" + text + "': expected thick, straightforward, leaves or exact");
}

std::string to_string(RendererKind kind) {
    switch (kind) {
        case RendererKind::thick:
            return "thick";
        case RendererKind::straightforward:
            return "straightforward";
        case RendererKind::leaves:
            return "leaves";
        case RendererKind::exact:
            return "exact";
    }
    return "?";
}

Camera make_camera(const WaveletHeader& header, const RenderSettings& settings) {
    return Camera(header.layout.dims(), header.affine, settings.view, settings.size);
}

ViewAxis view_axis(const IndexAxis& a) {
    static constexpr ViewAxis pos[] = {ViewAxis::pos_x, ViewAxis::pos_y, ViewAxis::pos_z};
    static constexpr ViewAxis neg[] = {ViewAxis::neg_x, ViewAxis::neg_y, ViewAxis::neg_z};
    return a.sign > 0 ? pos[a.axis] : neg[a.axis];
}

Image place_columns(const ColumnImage& columns, const Camera& camera, ViewAxis axis,
                    const RenderSettings& settings) {
    Image image;
    LargeVector<float> composite;
    place_columns(columns, camera, axis, settings, composite, image);
    return image;
}

void place_columns(const ColumnImage& columns, const Camera& camera, ViewAxis axis,
                   const RenderSettings& settings, LargeVector<float>& composite, Image& image) {
    composite_columns(columns, settings, composite);
    place_composite(composite, columns.right, columns.up, camera, axis, settings, image);
}

void place_composite(const LargeVector<float>& composite, std::int64_t right, std::int64_t up,
                     const Camera& camera, ViewAxis axis, const RenderSettings& settings,
                     Image& image) {
    const ViewFrame f = view_frame(axis);
    image.reset(camera.width(), camera.height());
    // The ray origin is affine in the pixel: per row, its start and its step along x.
    const Vec3 start = camera.ray_origin(0.5 + pixel_tie_nudge, 0.5 + pixel_tie_nudge);
    const Vec3 after_x = camera.ray_origin(1.5 + pixel_tie_nudge, 0.5 + pixel_tie_nudge);
    const Vec3 after_y = camera.ray_origin(0.5 + pixel_tie_nudge, 1.5 + pixel_tie_nudge);
    const double rx = after_x[f.right_axis] - start[f.right_axis];
    const double ux = after_x[f.up_axis] - start[f.up_axis];
    const double ry = after_y[f.right_axis] - start[f.right_axis];
    const double uy = after_y[f.up_axis] - start[f.up_axis];
    for (int y = 0; y < image.height; ++y) {
        const double r0 = start[f.right_axis] + y * ry, u0 = start[f.up_axis] + y * uy;
        for (int x = 0; x < image.width; ++x) {
            const double gr = std::floor(r0 + x * rx), gu = std::floor(u0 + x * ux);
            float* dst = image.pixel(x, y);
            if (gr >= 0 && gr < double(right) && gu >= 0 && gu < double(up)) {
                const float* src =
                    composite.data() + 3 * (std::int64_t(gr) + right * std::int64_t(gu));
                dst[0] = src[0];
                dst[1] = src[1];
                dst[2] = src[2];
            } else {
                dst[0] = settings.background[0];
                dst[1] = settings.background[1];
                dst[2] = settings.background[2];
            }
        }
    }
}

template <Coefficient C>
Image render_view(const WaveletHeader& header, std::span<const C> approximation,
                  const NodeSet<C>& nodes, const SuperVoxelOctree<C>& octree,
                  const BakedTransferFunction& tf, const RenderSettings& settings,
                  RendererKind kind, const FoveaPoint<3>& fovea, RenderStats* stats,
                  FrameBuffers* buffers) {
    const auto t0 = std::chrono::steady_clock::now();
    if (kind == RendererKind::straightforward && nodes.size() != octree.node_count()) {
        throw UsageError("the straightforward renderer reconstructs from the node set, and " +
                         std::to_string(nodes.size()) + " of the " +
                         std::to_string(octree.node_count()) +
                         " held nodes are in it (the store keeps it only when opened for "
                         "that renderer)");
    }
    const Camera camera = make_camera(header, settings);
    RenderStats local;
    Image image;
    if (const auto axis = camera.index_axis(); axis && kind != RendererKind::exact) {
        RenderSettings s = settings;
        s.index_view = view_axis(*axis);
        if (kind == RendererKind::thick && buffers != nullptr && !s.post_filter) {
            std::int64_t right = 0, up = 0;
            composite_thick_rays(octree, tf, s, fovea, &local, right, up, buffers->composite);
            image = std::move(buffers->spare);
            place_composite(buffers->composite, right, up, camera, s.index_view, s, image);
        } else if (kind == RendererKind::thick && buffers != nullptr) {
            trace_thick_rays(octree, tf, s, fovea, &local, buffers->columns);
            image = std::move(buffers->spare);
            place_columns(buffers->columns, camera, s.index_view, s, buffers->composite, image);
        } else {
            const ColumnImage columns = kind == RendererKind::straightforward
                                            ? trace_straightforward<C>(header, approximation, nodes,
                                                                       octree, tf, s, fovea, &local)
                                        : kind == RendererKind::leaves
                                            ? trace_leaves(octree, tf, s, fovea, &local)
                                            : trace_thick_rays(octree, tf, s, fovea, &local);
            image = place_columns(columns, camera, s.index_view, s);
        }
    } else if (kind == RendererKind::straightforward) {
        image = render_straightforward_world<C>(header, approximation, nodes, octree, tf, settings,
                                                camera, fovea, &local);
    } else if (kind == RendererKind::thick) {
        image = render_adaptive(octree, tf, settings, camera, fovea, &local,
                                buffers != nullptr ? &buffers->spare : nullptr);
    } else {
        image = render_exact(octree, tf, settings, camera, fovea, &local);
    }
    local.oblique = !camera.index_axis();
    local.render_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    if (stats) *stats = local;
    return image;
}

template Image render_view(const WaveletHeader&, std::span<const std::int32_t>,
                           const NodeSet<std::int32_t>&, const SuperVoxelOctree<std::int32_t>&,
                           const BakedTransferFunction&, const RenderSettings&, RendererKind,
                           const FoveaPoint<3>&, RenderStats*, FrameBuffers*);
template Image render_view(const WaveletHeader&, std::span<const float>, const NodeSet<float>&,
                           const SuperVoxelOctree<float>&, const BakedTransferFunction&,
                           const RenderSettings&, RendererKind, const FoveaPoint<3>&, RenderStats*,
                           FrameBuffers*);

}  // namespace fovea::client
