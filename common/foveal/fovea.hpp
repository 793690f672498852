#pragma once
// Naming a fovea (DESIGN.md §3): a user names a voxel (i, j, k) and γ is its centre
// (i+½, j+½, k+½), so ρ never lands exactly on a shell bound; or a world position in mm,
// mapped through the volume's affine to the nearest voxel. A fovea outside the volume is
// refused. Also the LevelGrid a volume's nodes are scheduled on.

#include <string_view>

#include "common/foveal/foveal_scheduler.hpp"
#include "common/volume/volume.hpp"
#include "common/wavelet/wavelet_layout.hpp"

namespace fovea::common {

/// Parses "x,y,z" (three comma-separated numbers); throws UsageError naming `what` (e.g.
/// "--fovea") and the text.
Vec3 parse_vec3(std::string_view text, std::string_view what);
/// Parses "i,j,k" (three comma-separated integers).
Position3 parse_voxel(std::string_view text, std::string_view what);

/// The voxel, checked to lie inside `dims`; throws UsageError otherwise.
Position3 checked_voxel(const Position3& voxel, const Dims3& dims, std::string_view what);
/// The nearest voxel to world position `world_mm` under `affine`, checked to lie inside.
Position3 voxel_from_world(const Vec3& world_mm, const Affine& affine, const Dims3& dims,
                           std::string_view what);

/// γ: the centre of a voxel, in the continuous coordinates of the full grid.
inline FoveaPoint<3> fovea_from_voxel(const Position3& v) {
    return {static_cast<double>(v[0]) + 0.5, static_cast<double>(v[1]) + 0.5,
            static_cast<double>(v[2]) + 0.5};
}

/// The grids a volume's detail nodes are scheduled on: level ℓ ∈ [0, L) with the nodes whose
/// block meets the original volume (visible_nodes) and block side 2^(L−ℓ) voxels.
LevelGrid<3> volume_level_grid(const WaveletLayout& layout);

}  // namespace fovea::common
