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
