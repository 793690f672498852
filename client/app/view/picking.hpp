#pragma once
// Picking (issue 6): the voxel a click on the volume picture means, found along the clicked
// pixel's column through the super-voxel octree with the renderers' emission–absorption.

#include <optional>

#include "client/render/transfer_function.hpp"
#include "client/render/view.hpp"
#include "client/store/coefficient_store.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/wavelet/wavelet_layout.hpp"

namespace fovea::client::view::detail {

/// The voxel a click at image pixel (px, py) picks in a picture rendered with `settings`, `tf`
/// and `fovea` (for the emphasis) from `store` (which must be open): front to back through
/// the octree's leaves, the voxel where the accumulated opacity first passes one half; if it
/// never does, the centre of the leaf that contributed most. nullopt for a pixel outside the
/// picture or a column that shows nothing.
std::optional<common::Position3> pick_voxel(const CoefficientStore& store,
                                            const BakedTransferFunction& tf,
                                            const RenderSettings& settings,
                                            const common::FoveaPoint<3>& fovea, int px, int py);

}  // namespace fovea::client::view::detail
