#pragma once
// The geometry of an L-level 3-D S-transform (DESIGN.md §2): padded dims, levels, and the
// node grid of each detail level.
//
//   level ℓ ∈ [0, L): a node (ℓ, p) owns the 7 detail coefficients at position p of that
//   level's seven high-pass subbands; it refines the block of side b_ℓ = 2^(L−ℓ) voxels at
//   p·b_ℓ into 8 children of side b_ℓ / 2. Level 0 is the coarsest; forward step j = L − ℓ.
//   The level-0 approximation grid has padded / 2^L cells, one per level-0 node.
//
// Padding replicates edges up to a multiple of 2^L per axis; the original dims are kept and
// nodes whose block lies wholly in the padding are never sent (see visible_nodes).

#include <array>
#include <cstdint>

#include "common/volume/volume.hpp"

namespace fovea::common {

/// Largest number of levels a layout accepts (b_0 = 2^L must stay well inside int64 and the
/// node keys of node_set.hpp).
constexpr int max_levels = 14;

/// The 7 detail subbands of a node, indexed 0..6 by code − 1 where code = bx | by<<1 | bz<<2 and
/// a bit is 1 for the high-pass (d) filter on that axis: index 0 is "dss" (x high), 6 is "ddd".
constexpr int details_per_node = 7;

/// Position of a node (or a cell) in its level's grid.
using Position3 = std::array<std::int64_t, 3>;

/// Levels, padded dims and node grids of one transformed volume.
class WaveletLayout {
  public:
    WaveletLayout() = default;
    /// `levels` in [0, max_levels]; throws UsageError outside it. dims must pass check_dims.
    WaveletLayout(const Dims3& dims, int levels);

    /// The default L: the smallest L >= 0 with ⌈max dim / 2^L⌉ <= 16 (DESIGN.md §2).
    static int default_levels(const Dims3& dims);

    const Dims3& dims() const { return m_dims; }
    const Dims3& padded() const { return m_padded; }
    int levels() const { return m_levels; }

    /// Side in voxels of the block a level-ℓ node refines: 2^(L−ℓ). ℓ = L gives 1 (a voxel).
    std::int64_t block_side(int level) const { return std::int64_t{1} << (m_levels - level); }
    /// Node grid of detail level ℓ ∈ [0, L) in the padded volume: padded / 2^(L−ℓ). For
    /// ℓ = L it is the padded voxel grid; ℓ = 0 is also the approximation grid.
    Dims3 nodes(int level) const;
    /// Nodes of level ℓ whose block meets the original volume: ⌈dims / 2^(L−ℓ)⌉ per axis.
    Dims3 visible_nodes(int level) const;
    /// Cells of the level-0 approximation grid.
    Dims3 approximation_dims() const { return nodes(0); }

    /// Flat index of p in a level's padded node grid, x fastest.
    std::int64_t node_index(int level, const Position3& p) const {
        const Dims3 n = nodes(level);
        return p[0] + n[0] * (p[1] + n[1] * p[2]);
    }

    bool operator==(const WaveletLayout&) const = default;

  private:
    Dims3 m_dims{0, 0, 0};
    Dims3 m_padded{0, 0, 0};
    int m_levels = 0;
};

}  // namespace fovea::common
