#include "client/app/view/picking.hpp"

#include "client/render/picking.hpp"

namespace fovea::client::view::detail {

using namespace fovea::common;

std::optional<Position3> pick_voxel(const CoefficientStore& store, const BakedTransferFunction& tf,
                                    const RenderSettings& settings, const FoveaPoint<3>& fovea,
                                    int px, int py) {
    return store.visit([&](auto, const auto&, const auto& octree) {
        return client::pick_voxel(octree, tf, settings, fovea, px, py);
    });
}

}  // namespace fovea::client::view::detail
