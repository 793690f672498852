#pragma once
// render_view: the one entry point that turns the held volume and a world view into a
// picture (issue 9). It builds the Camera for the view and picks the path:
//
//   the view runs along an index axis   the column renderers (thick rays by default, exact
//                                       for piecewise-constant data), their column image
//                                       placed on the world image plane pixel by pixel —
//                                       so a file and its flipped-storage twin agree;
//   any other direction                 the adaptive lattice of exact rays by default, or
//                                       the exact leaf caster / the straightforward method.

#include <string>

#include "client/render/oblique_renderer.hpp"
#include "client/render/reference_renderers.hpp"
#include "client/render/thick_ray_renderer.hpp"
#include "client/render/world_view.hpp"
#include "common/wavelet/node_set.hpp"

namespace fovea::client {

/// Which renderer draws a frame. `thick`, the default, means thick rays on index-axis views
/// and the adaptive lattice elsewhere; `exact` the per-pixel leaf caster on every view;
/// `leaves` the per-column leaf caster on index-axis views (exact elsewhere);
/// `straightforward` the full inverse transform and a voxel-by-voxel ray per pixel.
enum class RendererKind { thick, straightforward, leaves, exact };
/// Parses "thick", "straightforward", "leaves", "exact"; throws common::UsageError.
RendererKind parse_renderer(const std::string& text);
std::string to_string(RendererKind kind);

/// The camera of settings.view over this volume (original dims, affine).
Camera make_camera(const common::WaveletHeader& header, const RenderSettings& settings);

/// The index-axis view of an index axis.
ViewAxis view_axis(const IndexAxis& axis);

/// What a frame loop keeps from one frame to the next so that only the first frame pays for
/// fresh memory (page faults cost ~3 µs a page on the VMs fovea runs on; a 512² view's
/// composite is 3 MiB). Thick rays composite straight into `composite`; `columns` is only
/// filled for the post filter, which needs every column's finest side.
struct FrameBuffers {
    ColumnImage columns;
    common::LargeVector<float> composite;
    /// The picture before last, whose buffer the next frame draws into (hand it back here).
    Image spare;
};

/// Renders the held volume for settings.view. `fovea` in grid coordinates (γ). `buffers`,
/// when given, are reused (one frame at a time).
template <common::Coefficient C>
Image render_view(const common::WaveletHeader& header, std::span<const C> approximation,
                  const common::NodeSet<C>& nodes, const SuperVoxelOctree<C>& octree,
                  const BakedTransferFunction& tf, const RenderSettings& settings,
                  RendererKind kind, const common::FoveaPoint<3>& fovea,
                  RenderStats* stats = nullptr, FrameBuffers* buffers = nullptr);

/// Places a column image (traced along camera.index_axis()) on the camera's image: each pixel
/// takes the column its centre ray runs down, or the background where the ray misses the box.
Image place_columns(const ColumnImage& columns, const Camera& camera, ViewAxis axis,
                    const RenderSettings& settings);
/// The same into `image`, with `composite` as scratch, reusing both buffers.
void place_columns(const ColumnImage& columns, const Camera& camera, ViewAxis axis,
                   const RenderSettings& settings, common::LargeVector<float>& composite,
                   Image& image);

/// Places a composite (3 floats a column, index ir + right · iu, for a column image traced
/// along camera.index_axis()) on the camera's image, as place_columns does.
void place_composite(const common::LargeVector<float>& composite, std::int64_t right,
                     std::int64_t up, const Camera& camera, ViewAxis axis,
                     const RenderSettings& settings, Image& image);

}  // namespace fovea::client
