#include "client/render/picking.hpp"

#include <algorithm>
#include <cmath>

#include "client/render/oblique_renderer.hpp"
#include "client/render/world_view.hpp"

namespace fovea::client {

using namespace fovea::common;

template <Coefficient C>
std::optional<Position3> pick_voxel(const SuperVoxelOctree<C>& octree,
                                    const BakedTransferFunction& tf, const RenderSettings& settings,
                                    const FoveaPoint<3>& fovea, int px, int py) {
    const WaveletHeader& header = octree.header();
    const Dims3& d = header.layout.dims();
    const Camera camera(d, header.affine, settings.view, settings.size);
    if (px < 0 || py < 0 || px >= camera.width() || py >= camera.height()) return std::nullopt;
    const Vec3 g0 = camera.ray_origin(px + 0.5 + pixel_tie_nudge, py + 0.5 + pixel_tie_nudge);
    const Vec3& e = camera.ray_direction();
    double t0 = 0, t1 = 0;
    if (!clip_ray_to_box(g0, e, camera.depth_mm(), d, t0, t1)) return std::nullopt;
    const EmphasisField field{settings.emphasis, camera.linear(), camera.ray_world_direction(),
                              fovea};
    // The voxel holding ray point t, kept inside the leaf (origin, side) and the volume.
    const auto voxel_at = [&](double t, const Position3& origin, std::int64_t side) {
        Position3 v{};
        for (int k = 0; k < 3; ++k) {
            const auto i = static_cast<std::int64_t>(std::floor(g0[k] + t * e[k]));
            v[k] = std::clamp<std::int64_t>(
                std::clamp<std::int64_t>(i, origin[k], origin[k] + side - 1), 0, d[k] - 1);
        }
        return v;
    };
    double transmittance = 1, best_contribution = 0, t = t0;
    std::optional<Position3> best, found;
    std::uint32_t cell = 0;
    typename SuperVoxelOctree<C>::LeafCursor cursor(octree);
    walk_cells(
        g0, e, t0, t1, d,
        [&](const Position3& p) {
            const auto leaf = cursor.find(p[0], p[1], p[2]);
            cell = leaf.cell;
            return std::pair<Position3, std::int64_t>{leaf.origin,
                                                      header.layout.block_side(leaf.level)};
        },
        [&](const Position3& origin, std::int64_t side, double chord_mm) {
            const double t_in = t;
            t += chord_mm;
            if (found) return;
            const double sigma =
                tf.lookup(double(octree.cell(cell).value), side).sigma * field.weight(origin, side);
            const double after = transmittance * std::exp(-sigma * chord_mm);
            if (after < 0.5 && sigma > 0) {
                // Where inside the leaf T falls to one half: T · exp(−σ s) = ½.
                const double s = std::log(2 * transmittance) / sigma;
                found = voxel_at(t_in + std::clamp(s, 0.0, chord_mm), origin, side);
                return;
            }
            const double contribution = transmittance - after;
            if (contribution > best_contribution) {
                best_contribution = contribution;
                best = voxel_at(t_in + 0.5 * chord_mm, origin, side);
            }
            transmittance = after;
        });
    return found ? found : best;
}

template std::optional<Position3> pick_voxel(const SuperVoxelOctree<std::int32_t>&,
                                             const BakedTransferFunction&, const RenderSettings&,
                                             const FoveaPoint<3>&, int, int);
template std::optional<Position3> pick_voxel(const SuperVoxelOctree<float>&,
                                             const BakedTransferFunction&, const RenderSettings&,
                                             const FoveaPoint<3>&, int, int);

}  // namespace fovea::client
