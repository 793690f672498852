#pragma once
// Picking (issues 6 and 9): the voxel a click on a picture means — found along the clicked
// pixel's ray, in any world view, through the super-voxel octree with the renderers' own
// emission–absorption.

#include <optional>

#include "client/render/transfer_function.hpp"
#include "client/render/view.hpp"
#include "client/store/super_voxel_octree.hpp"

namespace fovea::client {

/// The voxel a click at image pixel (px, py) picks in a picture rendered with `settings` and
/// `tf` (emphasis about `fovea`, grid coordinates): front to back along the pixel's centre ray
/// through the octree's leaves, the voxel where the accumulated opacity first passes one half;
/// if it never does, the voxel at the middle of the ray's chord through the leaf that
/// contributed most. Either lies on the ray. nullopt for a pixel outside the picture or a ray
/// that shows nothing.
template <common::Coefficient C>
std::optional<common::Position3> pick_voxel(const SuperVoxelOctree<C>& octree,
                                            const BakedTransferFunction& tf,
                                            const RenderSettings& settings,
                                            const common::FoveaPoint<3>& fovea, int px, int py);

}  // namespace fovea::client
