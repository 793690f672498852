#pragma once
// The thick-ray renderer (thesis §2.2.2, DESIGN.md §4): renders the foveated volume straight
// from the super-voxel octree, in work proportional to ray × super-voxel visits.
//
// A thick ray is a w×w bundle of voxel columns on a grid aligned to w. Starting one per
// level-0 cell, it stays one ray while the super-voxels it crosses are at least w wide —
// such a super-voxel covers the whole bundle, and its chord is its full side, so one
// emission–absorption step serves all w² columns. On meeting a smaller super-voxel it splits
// into four rays of width w/2. Rays never merge, so the near half (super-voxels whose centre
// lies before the fovea) is traced front to back toward the fovea and the far half back to
// front toward it; super-voxels shrink toward the fovea, so rays only ever split. Each column
// is then C_near + T_near · (C_far + T_far · background).

#include "client/render/transfer_function.hpp"
#include "client/render/view.hpp"
#include "client/store/super_voxel_octree.hpp"

namespace fovea::client {

/// Renders an axis view of the held volume with thick rays. `fovea` in voxel coordinates
/// (γ). Uses settings.threads threads; `stats` (optional) receives the visit counts.
template <common::Coefficient C>
Image render_thick_rays(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                        const RenderSettings& settings, const common::FoveaPoint<3>& fovea,
                        RenderStats* stats = nullptr);

/// The same, stopping at the column image (for tests and the post filter).
template <common::Coefficient C>
ColumnImage trace_thick_rays(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                             const RenderSettings& settings, const common::FoveaPoint<3>& fovea,
                             RenderStats* stats = nullptr);
/// The same into `out`, reusing its buffers (a frame loop keeps one ColumnImage).
template <common::Coefficient C>
void trace_thick_rays(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                      const RenderSettings& settings, const common::FoveaPoint<3>& fovea,
                      RenderStats* stats, ColumnImage& out);

/// The same composited straight into `composite` (3 floats a column, index ir + right · iu,
/// near over far over the background, the same floats composite_columns makes from the
/// column image), so a frame loop never holds the column image: each thread keeps the near
/// columns of one starting bundle until its far half is traced (a 1024² view holds 12 MiB
/// instead of 68 MiB of columns and 12 MiB of composite). `right` and `up` receive the
/// column grid's size. Not for settings.post_filter, which needs every column's finest side.
template <common::Coefficient C>
void composite_thick_rays(const SuperVoxelOctree<C>& octree, const BakedTransferFunction& tf,
                          const RenderSettings& settings, const common::FoveaPoint<3>& fovea,
                          RenderStats* stats, std::int64_t& right, std::int64_t& up,
                          common::LargeVector<float>& composite);

}  // namespace fovea::client
