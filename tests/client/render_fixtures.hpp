#pragma once
// Fixtures for renderer tests: a volume's rate-r set as the client would hold it (nodes
// applied to the octree in stream order), and column-image comparisons.

#include <gtest/gtest.h>

#include <cmath>

#include "client/render/reference_renderers.hpp"
#include "client/render/thick_ray_renderer.hpp"
#include "client/store/super_voxel_octree.hpp"
#include "common/foveal/fovea.hpp"
#include "common/foveal/foveal_scheduler.hpp"
#include "common/wavelet/wavelet_volume.hpp"

namespace fovea::test {

/// What a client holds after streaming a volume's rate-r set around `voxel`.
template <common::Coefficient C>
struct Held {
    common::WaveletHeader header;
    std::vector<C> approximation;
    common::NodeSet<C> nodes;
    client::SuperVoxelOctree<C> octree;
};

template <common::Coefficient C>
Held<C> hold_rate_set(const common::WaveletVolume<C>& wv, const common::Position3& voxel,
                      double rate) {
    Held<C> h;
    h.header = wv.header();
    h.approximation.assign(wv.approximation().begin(), wv.approximation().end());
    h.octree = client::SuperVoxelOctree<C>(h.header, h.approximation);
    common::FovealScheduler<3> s(common::volume_level_grid(wv.layout()),
                                 common::fovea_from_voxel(voxel), rate);
    std::vector<common::ScheduledNode<3>> order;
    while (s.next(order, 1 << 16) > 0) {
    }
    for (const auto& n : order) {
        const auto d = wv.node({n.level, n.position});
        h.octree.apply({n.level, n.position}, d);
        h.nodes.insert({n.level, n.position}, d);
    }
    return h;
}

/// Largest channel difference between two column images after compositing over `bg`.
inline double max_column_error(const client::ColumnImage& a, const client::ColumnImage& b,
                               std::array<float, 3> bg = {0, 0, 0}) {
    double worst = 0;
    for (std::size_t i = 0; i < a.near.size(); ++i) {
        const auto pa =
            std::array<double, 3>{a.near[i].r + a.near[i].t * (a.far[i].r + a.far[i].t * bg[0]),
                                  a.near[i].g + a.near[i].t * (a.far[i].g + a.far[i].t * bg[1]),
                                  a.near[i].b + a.near[i].t * (a.far[i].b + a.far[i].t * bg[2])};
        const auto pb =
            std::array<double, 3>{b.near[i].r + b.near[i].t * (b.far[i].r + b.far[i].t * bg[0]),
                                  b.near[i].g + b.near[i].t * (b.far[i].g + b.far[i].t * bg[1]),
                                  b.near[i].b + b.near[i].t * (b.far[i].b + b.far[i].t * bg[2])};
        for (int c = 0; c < 3; ++c) worst = std::max(worst, std::abs(pa[c] - pb[c]));
    }
    return worst;
}

/// The largest composited channel value (to check an image is not blank).
inline double max_column_value(const client::ColumnImage& a) {
    double best = 0;
    for (const auto& c : a.near) best = std::max({best, c.r, c.g, c.b});
    for (const auto& c : a.far) best = std::max({best, c.r, c.g, c.b});
    return best;
}

}  // namespace fovea::test
