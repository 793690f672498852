#include "client/render/thick_ray_renderer.hpp"

#include <atomic>
#include <chrono>
#include <cmath>

#include "common/util/errors.hpp"
#include "common/util/parallel.hpp"

namespace fovea::client {

using namespace fovea::common;

namespace {

struct ThickRay {
    std::int64_t right = 0, up = 0;  // first column of the bundle (volume index order)
    std::int64_t width = 0;
    std::int64_t depth = 0;  // voxels from the front face along the view
    double r = 0, g = 0, b = 0, t = 1;
    std::int64_t finest = std::numeric_limits<std::int64_t>::max();
};

template <Coefficient C>
class Tracer {
  public:
    /// Writes near and far columns into `out`, or, with `composite`, the composited colour
    /// only (then `out` gives the column grid's size and is not written).
    Tracer(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
           const RenderSettings& settings, const FoveaPoint<3>& fovea, ColumnImage& out,
           float* composite = nullptr)
        : m_octree(octree),
          m_tf(tf),
          m_settings(settings),
          m_fovea(fovea),
          m_frame(view_frame(settings.index_view)),
          m_dims(octree.header().layout.dims()),
          m_spacing(octree.header().spacing),
          m_out(out),
          m_composite(composite) {}

    // Traces both halves of the bundle that starts at level-0 cell column (right, up).
    void trace_start(std::int64_t right, std::int64_t up, std::int64_t width) {
        if (m_composite) {
            // Near is traced first and waits here for the far half to be laid behind it.
            m_tile_right = right;
            m_tile_up = up;
            m_tile_width = width;
            m_tile.assign(static_cast<std::size_t>(width * width), ColumnImage::Column{});
        }
        trace<true>({right, up, width, 0});
        trace<false>({right, up, width, m_dims[m_frame.axis]});
    }

    std::uint64_t visits = 0, rays = 0, splits = 0;

  private:
    // Near: front to back from depth 0 until the first far super-voxel. Far: back to front
    // from the back face until the first near one.
    template <bool Near>
    void trace(ThickRay start) {
        const int a = m_frame.axis;
        const std::int64_t n_a = m_dims[a];
        m_stack.clear();
        m_stack.push_back(start);
        while (!m_stack.empty()) {
            ThickRay ray = m_stack.back();
            m_stack.pop_back();
            ++rays;
            while (true) {
                if (Near ? ray.depth >= n_a : ray.depth <= 0) break;
                // The voxel just ahead of the ray along its direction of travel.
                const std::int64_t step_depth = Near ? ray.depth : ray.depth - 1;
                Position3 p{};
                p[a] = m_frame.sign > 0 ? step_depth : n_a - 1 - step_depth;
                p[m_frame.right_axis] = ray.right;
                p[m_frame.up_axis] = ray.up;
                const auto found = m_octree.find(p[0], p[1], p[2], ray.width);
                if (found.split) {
                    split(ray);
                    goto next_ray;
                }
                {
                    const std::int64_t side = m_octree.header().layout.block_side(found.level);
                    if (is_near(m_frame, m_fovea, found.origin, side) != Near) break;
                    const std::int64_t o = found.origin[a];
                    const std::int64_t chord = std::min(o + side, n_a) - o;
                    const TfSample& s = m_tf.lookup(double(m_octree.cell(found.cell).value), side);
                    const double sigma =
                        s.sigma * emphasis_weight(m_settings.emphasis, m_frame, m_spacing, m_fovea,
                                                  found.origin, side);
                    const double alpha = 1.0 - std::exp(-sigma * double(chord) * m_spacing[a]);
                    if constexpr (Near) {
                        ray.r += ray.t * s.r * alpha;
                        ray.g += ray.t * s.g * alpha;
                        ray.b += ray.t * s.b * alpha;
                    } else {
                        ray.r = s.r * alpha + (1.0 - alpha) * ray.r;
                        ray.g = s.g * alpha + (1.0 - alpha) * ray.g;
                        ray.b = s.b * alpha + (1.0 - alpha) * ray.b;
                    }
                    ray.t *= 1.0 - alpha;
                    ray.depth += Near ? chord : -chord;
                    ray.finest = std::min(ray.finest, side);
                    ++visits;
                }
            }
            write<Near>(ray);
        next_ray:;
        }
    }

    void split(const ThickRay& ray) {
        ++splits;
        const std::int64_t h = ray.width / 2;
        for (int k = 3; k >= 0; --k) {
            ThickRay child = ray;
            child.width = h;
            child.right += (k & 1) * h;
            child.up += (k >> 1) * h;
            // Bundles wholly in the padding show nothing.
            if (child.right >= m_dims[m_frame.right_axis] || child.up >= m_dims[m_frame.up_axis]) {
                continue;
            }
            m_stack.push_back(child);
        }
    }

    template <bool Near>
    void write(const ThickRay& ray) {
        const std::int64_t r1 = std::min(ray.right + ray.width, m_out.right);
        const std::int64_t u1 = std::min(ray.up + ray.width, m_out.up);
        const auto finest = static_cast<std::int32_t>(std::min(ray.finest, ray.width));
        if (m_composite) {
            write_composite<Near>(ray, r1, u1);
            return;
        }
        for (std::int64_t u = ray.up; u < u1; ++u) {
            for (std::int64_t r = ray.right; r < r1; ++r) {
                const std::size_t i = m_out.index(r, u);
                (Near ? m_out.near : m_out.far)[i] = {ray.r, ray.g, ray.b, ray.t};
                if (Near) {
                    m_out.finest[i] = finest;
                } else {
                    m_out.finest[i] = std::min(m_out.finest[i], finest);
                }
            }
        }
    }

    // The same arithmetic as composite_columns, so both paths give the same floats.
    template <bool Near>
    void write_composite(const ThickRay& ray, std::int64_t r1, std::int64_t u1) {
        const auto& bg = m_settings.background;
        for (std::int64_t u = ray.up; u < u1; ++u) {
            for (std::int64_t r = ray.right; r < r1; ++r) {
                ColumnImage::Column& n = m_tile[static_cast<std::size_t>(
                    (r - m_tile_right) + m_tile_width * (u - m_tile_up))];
                if constexpr (Near) {
                    n = {ray.r, ray.g, ray.b, ray.t};
                } else {
                    float* dst = m_composite + 3 * m_out.index(r, u);
                    dst[0] = float(n.r + n.t * (ray.r + ray.t * bg[0]));
                    dst[1] = float(n.g + n.t * (ray.g + ray.t * bg[1]));
                    dst[2] = float(n.b + n.t * (ray.b + ray.t * bg[2]));
                }
            }
        }
    }

    const SuperVoxelOctree<C>& m_octree;
    const BakedTransferFunction& m_tf;
    const RenderSettings& m_settings;
    FoveaPoint<3> m_fovea;
    ViewFrame m_frame;
    Dims3 m_dims;
    Vec3 m_spacing;
    ColumnImage& m_out;
    float* m_composite = nullptr;
    // The near columns of the starting bundle being traced (composite mode).
    std::vector<ColumnImage::Column> m_tile;
    std::int64_t m_tile_right = 0, m_tile_up = 0, m_tile_width = 0;
    std::vector<ThickRay> m_stack;
};

// Traces every starting bundle into `out` (or, with `composite`, into the composite only).
template <Coefficient C>
void trace_all(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
               const RenderSettings& settings, const FoveaPoint<3>& fovea, RenderStats* stats,
               ColumnImage& out, float* composite) {
    const auto t0 = std::chrono::steady_clock::now();
    const ViewFrame frame = view_frame(settings.index_view);
    const Dims3& dims = octree.header().layout.dims();
    const std::int64_t w0 = octree.header().layout.block_side(0);
    const std::int64_t starts_right = (dims[frame.right_axis] + w0 - 1) / w0;
    const std::int64_t starts_up = (dims[frame.up_axis] + w0 - 1) / w0;
    std::atomic<std::uint64_t> visits{0}, rays{0}, splits{0};
    // Rows of starting bundles cover disjoint columns, so threads never write the same pixel.
    parallel_for(
        0, starts_up,
        [&](std::int64_t u0, std::int64_t u1) {
            Tracer<C> tracer(octree, tf, settings, fovea, out, composite);
            for (std::int64_t u = u0; u < u1; ++u) {
                for (std::int64_t r = 0; r < starts_right; ++r)
                    tracer.trace_start(r * w0, u * w0, w0);
            }
            visits += tracer.visits;
            rays += tracer.rays;
            splits += tracer.splits;
        },
        settings.threads);
    if (stats) {
        stats->visits = visits;
        stats->rays = rays;
        stats->splits = splits;
        stats->render_ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
    }
}

}  // namespace

template <Coefficient C>
ColumnImage trace_thick_rays(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                             const RenderSettings& settings, const FoveaPoint<3>& fovea,
                             RenderStats* stats) {
    ColumnImage out;
    trace_thick_rays(octree, tf, settings, fovea, stats, out);
    return out;
}

template <Coefficient C>
void trace_thick_rays(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                      const RenderSettings& settings, const FoveaPoint<3>& fovea,
                      RenderStats* stats, ColumnImage& out) {
    const ViewFrame frame = view_frame(settings.index_view);
    const Dims3& dims = octree.header().layout.dims();
    out.reset(dims[frame.right_axis], dims[frame.up_axis]);
    trace_all(octree, tf, settings, fovea, stats, out, nullptr);
}

template <Coefficient C>
void composite_thick_rays(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                          const RenderSettings& settings, const FoveaPoint<3>& fovea,
                          RenderStats* stats, std::int64_t& right, std::int64_t& up,
                          LargeVector<float>& composite) {
    FOVEA_CHECK(!settings.post_filter);
    const ViewFrame frame = view_frame(settings.index_view);
    const Dims3& dims = octree.header().layout.dims();
    // A column grid with no columns: the tracer takes only its size and index().
    ColumnImage grid;
    grid.right = right = dims[frame.right_axis];
    grid.up = up = dims[frame.up_axis];
    // Every column is written (each lies in one starting bundle), so no clearing is needed.
    composite.resize(static_cast<std::size_t>(3 * right * up));
    trace_all(octree, tf, settings, fovea, stats, grid, composite.data());
}

template <Coefficient C>
Image render_thick_rays(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                        const RenderSettings& settings, const FoveaPoint<3>& fovea,
                        RenderStats* stats) {
    const auto t0 = std::chrono::steady_clock::now();
    const ViewGeometry geometry(octree.header().layout.dims(), octree.header().spacing,
                                settings.index_view, settings.size);
    Image image;
    if (settings.post_filter) {
        image =
            finish_image(trace_thick_rays(octree, tf, settings, fovea, stats), geometry, settings);
    } else {
        // Only the post filter needs the column image; without it the rays composite directly.
        LargeVector<float> composite;
        std::int64_t right = 0, up = 0;
        composite_thick_rays(octree, tf, settings, fovea, stats, right, up, composite);
        image = sample_composite(composite, right, geometry);
    }
    if (stats) {
        stats->render_ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0)
                .count();
    }
    return image;
}

template void trace_thick_rays(const SuperVoxelOctree<std::int32_t>&, const BakedTransferFunction&,
                               const RenderSettings&, const FoveaPoint<3>&, RenderStats*,
                               ColumnImage&);
template void trace_thick_rays(const SuperVoxelOctree<float>&, const BakedTransferFunction&,
                               const RenderSettings&, const FoveaPoint<3>&, RenderStats*,
                               ColumnImage&);
template ColumnImage trace_thick_rays(const SuperVoxelOctree<std::int32_t>&,
                                      const BakedTransferFunction&, const RenderSettings&,
                                      const FoveaPoint<3>&, RenderStats*);
template ColumnImage trace_thick_rays(const SuperVoxelOctree<float>&, const BakedTransferFunction&,
                                      const RenderSettings&, const FoveaPoint<3>&, RenderStats*);
template void composite_thick_rays(const SuperVoxelOctree<std::int32_t>&,
                                   const BakedTransferFunction&, const RenderSettings&,
                                   const FoveaPoint<3>&, RenderStats*, std::int64_t&, std::int64_t&,
                                   LargeVector<float>&);
template void composite_thick_rays(const SuperVoxelOctree<float>&, const BakedTransferFunction&,
                                   const RenderSettings&, const FoveaPoint<3>&, RenderStats*,
                                   std::int64_t&, std::int64_t&, LargeVector<float>&);
template Image render_thick_rays(const SuperVoxelOctree<std::int32_t>&,
                                 const BakedTransferFunction&, const RenderSettings&,
                                 const FoveaPoint<3>&, RenderStats*);
template Image render_thick_rays(const SuperVoxelOctree<float>&, const BakedTransferFunction&,
                                 const RenderSettings&, const FoveaPoint<3>&, RenderStats*);

}  // namespace fovea::client
