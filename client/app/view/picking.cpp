#include "client/app/view/picking.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace fovea::client::view::detail {

using namespace fovea::common;

namespace {

// The voxel a click picks along its column (issue 6): front to back through the octree's
// leaves with the renderers' emission–absorption (alpha = 1 − exp(−σ · chord · spacing)), the
// voxel where the accumulated opacity first passes one half; if it never does, the voxel at
// the centre of the leaf that contributed most. nullopt for a column that shows nothing.
template <class Octree>
std::optional<Position3> pick_in_octree(const Octree& octree, const BakedTransferFunction& tf,
                                        const RenderSettings& settings, const FoveaPoint<3>& fovea,
                                        int px, int py) {
    const WaveletHeader& header = octree.header();
    const Dims3& d = header.layout.dims();
    const ViewGeometry geometry(d, header.spacing, settings.view, settings.size);
    if (px < 0 || py < 0 || px >= geometry.width() || py >= geometry.height()) return std::nullopt;
    const ViewFrame& f = geometry.frame();
    const auto [right, up] = geometry.column_of_pixel(px, py);
    const std::int64_t n = d[f.axis];
    const double step_mm = header.spacing[f.axis];
    double transmittance = 1, best_contribution = 0;
    std::optional<Position3> best;
    for (std::int64_t depth = 0; depth < n;) {
        Position3 p{};
        p[f.axis] = f.sign > 0 ? depth : n - 1 - depth;
        p[f.right_axis] = right;
        p[f.up_axis] = up;
        const auto leaf = octree.find(p[0], p[1], p[2]);
        const std::int64_t side = header.layout.block_side(leaf.level);
        const std::int64_t lo = leaf.origin[f.axis], hi = std::min(lo + side, n);
        // Voxels of this leaf still ahead along the ray, p included.
        const std::int64_t chord = f.sign > 0 ? hi - p[f.axis] : p[f.axis] - lo + 1;
        const double sigma =
            tf.lookup(double(octree.cell(leaf.cell).value)).sigma *
            emphasis_weight(settings.emphasis, f, header.spacing, fovea, leaf.origin, side);
        const double after = transmittance * std::exp(-sigma * double(chord) * step_mm);
        if (after < 0.5 && sigma > 0) {
            // Where inside the leaf T falls to one half: T · exp(−σ s step) = ½.
            const double s = std::log(2 * transmittance) / (sigma * step_mm);
            const auto into = std::clamp<std::int64_t>(std::int64_t(s), 0, chord - 1);
            Position3 v = p;
            v[f.axis] += f.sign > 0 ? into : -into;
            return v;
        }
        const double contribution = transmittance - after;
        if (contribution > best_contribution) {
            best_contribution = contribution;
            Position3 v = p;
            v[f.axis] = (lo + hi - 1) / 2;
            best = v;
        }
        transmittance = after;
        depth += chord;
    }
    return best;
}

}  // namespace

std::optional<Position3> pick_voxel(const CoefficientStore& store, const BakedTransferFunction& tf,
                                    const RenderSettings& settings, const FoveaPoint<3>& fovea,
                                    int px, int py) {
    return store.visit([&](auto, const auto&, const auto& octree) {
        return pick_in_octree(octree, tf, settings, fovea, px, py);
    });
}

}  // namespace fovea::client::view::detail
