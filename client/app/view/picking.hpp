#pragma once
// Picking for the window: client/render/picking.hpp over whichever octree the store holds.

#include <optional>

#include "client/render/transfer_function.hpp"
#include "client/render/view.hpp"
#include "client/store/coefficient_store.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/wavelet/wavelet_layout.hpp"

namespace fovea::client::view::detail {

/// client::pick_voxel on the store's octree (the store must be open).
std::optional<common::Position3> pick_voxel(const CoefficientStore& store,
                                            const BakedTransferFunction& tf,
                                            const RenderSettings& settings,
                                            const common::FoveaPoint<3>& fovea, int px, int py);

}  // namespace fovea::client::view::detail
