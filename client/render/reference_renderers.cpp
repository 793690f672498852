#include "client/render/reference_renderers.hpp"

#include <atomic>
#include <chrono>
#include <cmath>

#include "common/util/parallel.hpp"
#include "common/wavelet/wavelet_volume.hpp"

namespace fovea::client {

using namespace fovea::common;

namespace {

double elapsed_ms(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Front-to-back compositing of one homogeneous segment.
inline void composite(ColumnImage::Column& c, const TfSample& s, double sigma, double length) {
    const double alpha = 1.0 - std::exp(-sigma * length);
    c.r += c.t * s.r * alpha;
    c.g += c.t * s.g * alpha;
    c.b += c.t * s.b * alpha;
    c.t *= 1.0 - alpha;
}

// Index of the voxel at `depth` along the view in column (right, up).
inline Position3 voxel_at(const ViewFrame& f, const Dims3& d, std::int64_t depth,
                          std::int64_t right, std::int64_t up) {
    Position3 p{};
    p[f.axis] = f.sign > 0 ? depth : d[f.axis] - 1 - depth;
    p[f.right_axis] = right;
    p[f.up_axis] = up;
    return p;
}

}  // namespace

template <Coefficient C>
ColumnImage trace_straightforward(const WaveletHeader& header, std::span<const C> approximation,
                                  const NodeSet<C>& nodes, const SuperVoxelOctree<C>& octree,
                                  const BakedTransferFunction& tf, const RenderSettings& settings,
                                  const FoveaPoint<3>& fovea, RenderStats* stats) {
    const auto t0 = std::chrono::steady_clock::now();
    const Volume full = reconstruct_volume<C>(header, approximation, nodes, settings.threads);
    const ViewFrame f = view_frame(settings.index_view);
    const Dims3& d = header.layout.dims();
    // The emphasis weight belongs to a super-voxel: paint each leaf's weight into its voxels,
    // in double, so the reference keeps the renderers' precision (8 bytes a voxel, only with
    // emphasis on).
    std::vector<double> weight;
    if (settings.emphasis.any()) {
        weight.assign(static_cast<std::size_t>(full.voxel_count()), 1.0);
        octree.for_each_leaf([&](int, const Position3& o, std::int64_t s, C) {
            const double w = emphasis_weight(settings.emphasis, f, header.spacing, fovea, o, s);
            for (std::int64_t z = o[2]; z < std::min(o[2] + s, d[2]); ++z)
                for (std::int64_t y = o[1]; y < std::min(o[1] + s, d[1]); ++y)
                    for (std::int64_t x = o[0]; x < std::min(o[0] + s, d[0]); ++x)
                        weight[full.index(x, y, z)] = w;
        });
    }
    const std::vector<std::uint8_t> coarse = coarse_voxels(octree, tf, d);
    ColumnImage out(d[f.right_axis], d[f.up_axis]);
    const double step = header.spacing[f.axis];
    parallel_for(
        0, out.up,
        [&](std::int64_t u0, std::int64_t u1) {
            visit_samples(full, [&](const auto& samples) {
                for (std::int64_t u = u0; u < u1; ++u) {
                    for (std::int64_t r = 0; r < out.right; ++r) {
                        ColumnImage::Column c;
                        for (std::int64_t depth = 0; depth < d[f.axis]; ++depth) {
                            const Position3 p = voxel_at(f, d, depth, r, u);
                            const std::size_t i =
                                static_cast<std::size_t>(full.index(p[0], p[1], p[2]));
                            const TfSample& s =
                                tf.lookup(double(samples[i]), !coarse.empty() && coarse[i] ? 2 : 1);
                            const double sigma =
                                s.sigma * (weight.empty() ? 1.0 : weight[i]);
                            composite(c, s, sigma, step);
                        }
                        out.near[out.index(r, u)] = c;
                    }
                }
            });
        },
        settings.threads);
    if (stats) {
        stats->visits = static_cast<std::uint64_t>(full.voxel_count());
        stats->rays = static_cast<std::uint64_t>(out.right * out.up);
        stats->render_ms = elapsed_ms(t0);
    }
    return out;
}

template <Coefficient C>
ColumnImage trace_leaves(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                         const RenderSettings& settings, const FoveaPoint<3>& fovea,
                         RenderStats* stats) {
    const auto t0 = std::chrono::steady_clock::now();
    const ViewFrame f = view_frame(settings.index_view);
    const WaveletHeader& header = octree.header();
    const Dims3& d = header.layout.dims();
    const std::int64_t n_a = d[f.axis];
    ColumnImage out(d[f.right_axis], d[f.up_axis]);
    std::atomic<std::uint64_t> visits{0};
    parallel_for(
        0, out.up,
        [&](std::int64_t u0, std::int64_t u1) {
            std::uint64_t local = 0;
            for (std::int64_t u = u0; u < u1; ++u) {
                for (std::int64_t r = 0; r < out.right; ++r) {
                    ColumnImage::Column c;
                    std::int64_t finest = std::numeric_limits<std::int64_t>::max();
                    for (std::int64_t depth = 0; depth < n_a;) {
                        const Position3 p = voxel_at(f, d, depth, r, u);
                        const auto leaf = octree.find(p[0], p[1], p[2]);
                        const std::int64_t side = header.layout.block_side(leaf.level);
                        const std::int64_t o = leaf.origin[f.axis];
                        const std::int64_t chord = std::min(o + side, n_a) - o;
                        const TfSample& s = tf.lookup(double(octree.cell(leaf.cell).value), side);
                        const double sigma =
                            s.sigma * emphasis_weight(settings.emphasis, f, header.spacing, fovea,
                                                      leaf.origin, side);
                        composite(c, s, sigma, double(chord) * header.spacing[f.axis]);
                        depth += chord;
                        finest = std::min(finest, side);
                        ++local;
                    }
                    out.near[out.index(r, u)] = c;
                    out.finest[out.index(r, u)] = static_cast<std::int32_t>(finest);
                }
            }
            visits += local;
        },
        settings.threads);
    if (stats) {
        stats->visits = visits;
        stats->rays = static_cast<std::uint64_t>(out.right * out.up);
        stats->render_ms = elapsed_ms(t0);
    }
    return out;
}

template ColumnImage trace_straightforward(const WaveletHeader&, std::span<const std::int32_t>,
                                           const NodeSet<std::int32_t>&,
                                           const SuperVoxelOctree<std::int32_t>&,
                                           const BakedTransferFunction&, const RenderSettings&,
                                           const FoveaPoint<3>&, RenderStats*);
template ColumnImage trace_straightforward(const WaveletHeader&, std::span<const float>,
                                           const NodeSet<float>&, const SuperVoxelOctree<float>&,
                                           const BakedTransferFunction&, const RenderSettings&,
                                           const FoveaPoint<3>&, RenderStats*);
template ColumnImage trace_leaves(const SuperVoxelOctree<std::int32_t>&,
                                  const BakedTransferFunction&, const RenderSettings&,
                                  const FoveaPoint<3>&, RenderStats*);
template ColumnImage trace_leaves(const SuperVoxelOctree<float>&, const BakedTransferFunction&,
                                  const RenderSettings&, const FoveaPoint<3>&, RenderStats*);

}  // namespace fovea::client
