#pragma once
// The two references of DESIGN.md §4, kept beside the thick-ray renderer so that every fast
// path has its plain version and a test holding them equal:
//
//   (a) straightforward: inverse-transform the received coefficients to the full grid, then
//       cast one ray per voxel column, voxel by voxel — cost O(n³) whatever was received;
//   (b) leaf caster: one ray per voxel column walking the octree's leaves, one step per
//       super-voxel it crosses.
//
// Both accumulate in double and use the same baked transfer function and the same per-
// super-voxel emphasis weight as the thick rays.

#include "client/render/transfer_function.hpp"
#include "client/render/view.hpp"
#include "client/store/super_voxel_octree.hpp"
#include "common/wavelet/node_set.hpp"

namespace fovea::client {

/// For a label function (tf.draws_coarse_apart()): a byte a voxel (x fastest), 1 where the
/// leaf holding it is coarser than a voxel, so the references that invert the transform draw
/// coarse super-voxels as the octree renderers do (BakedTransferFunction::index(value, side)).
/// Empty for any other function.
template <common::Coefficient C>
std::vector<std::uint8_t> coarse_voxels(const SuperVoxelOctree<C>& octree,
                                        const BakedTransferFunction& tf, const common::Dims3& d) {
    std::vector<std::uint8_t> coarse;
    if (!tf.draws_coarse_apart()) return coarse;
    coarse.assign(static_cast<std::size_t>(d[0] * d[1] * d[2]), 0);
    octree.for_each_leaf([&](int, const common::Position3& o, std::int64_t s, C) {
        if (s == 1) return;
        for (std::int64_t z = o[2]; z < std::min(o[2] + s, d[2]); ++z)
            for (std::int64_t y = o[1]; y < std::min(o[1] + s, d[1]); ++y)
                for (std::int64_t x = o[0]; x < std::min(o[0] + s, d[0]); ++x)
                    coarse[static_cast<std::size_t>(x + d[0] * (y + d[1] * z))] = 1;
    });
    return coarse;
}

/// (a) The straightforward method. `octree` supplies the super-voxel of each voxel for the
/// emphasis weights (unused without emphasis); `nodes` and `approximation` are what was
/// received. Visits count voxel steps.
template <common::Coefficient C>
ColumnImage trace_straightforward(const common::WaveletHeader& header,
                                  std::span<const C> approximation, const common::NodeSet<C>& nodes,
                                  const SuperVoxelOctree<C>& octree,
                                  const BakedTransferFunction& tf, const RenderSettings& settings,
                                  const common::FoveaPoint<3>& fovea, RenderStats* stats = nullptr);

/// (b) The leaf caster. Visits count ray × super-voxel steps.
template <common::Coefficient C>
ColumnImage trace_leaves(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                         const RenderSettings& settings, const common::FoveaPoint<3>& fovea,
                         RenderStats* stats = nullptr);

}  // namespace fovea::client
