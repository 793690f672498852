#pragma once
// Views in any direction (issue 9, DESIGN.md §4 "Oblique views"), over the held super-voxels.
//
//   exact     one ray per pixel through the octree leaves — a DDA over the level-0 cells and,
//             inside each, a parametric octree walk (each node entered once, its children in
//             the order the ray meets them) — each chord cut exactly at the leaf's faces, so
//             emission–absorption is exact for the piecewise-constant volume. A subtree whose
//             leaves are all transparent, or all shaded by one transfer-function entry, is
//             walked as one leaf (the same picture: chords add up). The ground truth for every
//             direction.
//   adaptive  the default for oblique views. The exact ray is traced on a lattice of image
//             points whose spacing follows the super-voxels the rays meet: a tile of w×w pixels
//             is filled by bilinear interpolation of its four traced corners when w is at most
//             the projected side of the finest super-voxel those corners crossed and either
//             the corners agree, or one more ray through the tile's centre lands within
//             RenderSettings::oblique_tolerance of the bilinear patch (an eighth of it near
//             the fovea's projection: the picture is foveated too); otherwise the tile splits
//             into four and the new points are traced. Rays are thus spaced like thick rays
//             are wide — coarse where the super-voxels are coarse, one per pixel near the
//             fovea — so the work follows the held set, not n³. Rays stop once less than
//             1/1024 of the light gets through.
//
// Why not shear-warp over super-voxels (the thesis's choice): once sheared, a super-voxel's
// chord varies across a thick ray, so shear-warp is an approximation everywhere, and its
// intermediate image at voxel resolution costs n² whatever was received. With parallel rays
// the exact picture of a piecewise-constant volume is continuous in the image plane
// (every chord varies continuously, and vanishes at a super-voxel's silhouette), so a lattice
// of exact rays that refines where colours differ is exact at every traced pixel and smooth
// between them; the 2-D warp disappears because the lattice is the final image's own.
//
// The straightforward oblique reference (full inverse transform, then a voxel-by-voxel DDA)
// uses the same face-cutting walker over unit cells.

#include <algorithm>
#include <cmath>
#include <limits>
#include <type_traits>

#include "client/render/transfer_function.hpp"
#include "client/render/view.hpp"
#include "client/render/world_view.hpp"
#include "client/store/super_voxel_octree.hpp"
#include "common/wavelet/node_set.hpp"

namespace fovea::client {

/// The exact per-pixel leaf caster for any world view. `fovea` in grid coordinates (γ).
template <common::Coefficient C>
Image render_exact(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                   const RenderSettings& settings, const Camera& camera,
                   const common::FoveaPoint<3>& fovea, RenderStats* stats = nullptr);

/// The adaptive lattice of exact rays (see above), the default for oblique views. `reuse`,
/// when given, lends its buffer to the picture (a frame loop's spare picture).
template <common::Coefficient C>
Image render_adaptive(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                      const RenderSettings& settings, const Camera& camera,
                      const common::FoveaPoint<3>& fovea, RenderStats* stats = nullptr,
                      Image* reuse = nullptr);

/// The straightforward method for any world view: reconstruct the full grid from what was
/// received, then one voxel-by-voxel DDA ray per pixel (emphasis weights per super-voxel,
/// painted from `octree`).
template <common::Coefficient C>
Image render_straightforward_world(const common::WaveletHeader& header,
                                   std::span<const C> approximation,
                                   const common::NodeSet<C>& nodes,
                                   const SuperVoxelOctree<C>& octree,
                                   const BakedTransferFunction& tf, const RenderSettings& settings,
                                   const Camera& camera, const common::FoveaPoint<3>& fovea,
                                   RenderStats* stats = nullptr);

/// One ray's result: premultiplied colour, transmittance, the finest cell side it met
/// (voxels) and its steps.
struct RaySample {
    double r = 0, g = 0, b = 0, t = 1;
    std::int64_t finest = std::numeric_limits<std::int64_t>::max();
    std::uint32_t steps = 0;
};

/// Clips the ray g0 + t·e (t in [0, t_max]) to the box [0, dims]; false when it misses.
bool clip_ray_to_box(const common::Vec3& g0, const common::Vec3& e, double t_max,
                     const common::Dims3& dims, double& t_enter, double& t_exit);

/// Walks the ray g0 + t·e, t in [t_enter, t_exit], through axis-aligned cubic cells: `cell(p)`
/// returns {origin, side} of the cell holding grid cell index p, and `shade(origin, side,
/// chord_mm)` composites one segment and may return false to end the walk (or return void).
/// Each chord is cut at the cell's faces. Used by every world-view renderer (leaves and voxels
/// alike).
template <class CellAt, class Shade>
void walk_cells(const common::Vec3& g0, const common::Vec3& e, double t_enter, double t_exit,
                const common::Dims3& dims, CellAt&& cell_at, Shade&& shade) {
    common::Position3 p{};
    for (int k = 0; k < 3; ++k) {
        const double x = g0[k] + t_enter * e[k];
        auto i = static_cast<std::int64_t>(e[k] >= 0 ? std::floor(x) : std::ceil(x) - 1);
        p[k] = std::clamp<std::int64_t>(i, 0, dims[k] - 1);
    }
    const common::Vec3 inv{e[0] != 0 ? 1 / e[0] : 0, e[1] != 0 ? 1 / e[1] : 0,
                           e[2] != 0 ? 1 / e[2] : 0};
    double t = t_enter;
    while (true) {
        const auto [origin, side] = cell_at(p);
        double t_next = t_exit;
        int exit_axis = -1;
        for (int k = 0; k < 3; ++k) {
            if (e[k] == 0) continue;
            const double face = double(e[k] > 0 ? origin[k] + side : origin[k]);
            const double tk = (face - g0[k]) * inv[k];
            if (tk < t_next) {
                t_next = tk;
                exit_axis = k;
            }
        }
        using Result = decltype(shade(origin, side, 0.0));
        if constexpr (std::is_same_v<Result, bool>) {
            if (!shade(origin, side, std::max(0.0, t_next - t))) break;
        } else {
            shade(origin, side, std::max(0.0, t_next - t));
        }
        if (exit_axis < 0) break;
        common::Position3 q{};
        for (int k = 0; k < 3; ++k) {
            if (k == exit_axis) {
                q[k] = e[k] > 0 ? origin[k] + side : origin[k] - 1;
            } else {
                const double x = g0[k] + t_next * e[k];
                auto i = static_cast<std::int64_t>(e[k] >= 0 ? std::floor(x) : std::ceil(x) - 1);
                i = std::clamp<std::int64_t>(i, origin[k], origin[k] + side - 1);
                q[k] = std::clamp<std::int64_t>(i, 0, dims[k] - 1);
            }
        }
        if (q[exit_axis] < 0 || q[exit_axis] >= dims[exit_axis]) break;
        p = q;
        t = std::max(t, t_next);  // rounding can put t_next a hair before t
    }
}

}  // namespace fovea::client
