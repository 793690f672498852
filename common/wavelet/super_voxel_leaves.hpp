#pragma once
// SuperVoxelLeaves: the piecewise-constant volume that a set of nodes defines (DESIGN.md §2),
// as the flat list of its super-voxels, built at once from a whole node set. It is the
// straightforward form: fovea-tool rasterises with it, and the client's incremental
// SuperVoxelOctree (client/store/, built node by node as a stream arrives) is checked against it.
//
// With all 7 details of a node zero, inverse lifting gives 8 children equal to their parent,
// so the approximation plus any node set is exactly an octree whose leaves — the
// super-voxels — are cubes of one value. A cell of level ℓ has side 2^(L−ℓ) voxels: level 0
// cells are the approximation grid's, level L cells are single voxels. A cell is split when its
// node, or any node below it, is in the set; each split applies inverse_node once.
//
// Leaves wholly inside the padding are dropped: padding is never shown.

#include <algorithm>
#include <span>
#include <vector>

#include "common/wavelet/node_set.hpp"
#include "common/wavelet/wavelet_volume.hpp"

namespace fovea::common {

/// One leaf: the cell `cell` of level `level` (side 2^(L−level) voxels, its first voxel at
/// cell · side) holding one value.
template <Coefficient C>
struct SuperVoxel {
    int level = 0;
    Position3 cell{0, 0, 0};
    C value{};
    bool operator==(const SuperVoxel&) const = default;
};

/// Fills the cube of side `side` at voxel `origin`, clipped to `dims`, with `value` in a
/// flat x-fastest sample array: how a super-voxel is painted into a volume.
template <class T>
void paint_cube(std::span<T> samples, const Dims3& dims, const Position3& origin, std::int64_t side,
                T value) {
    const std::int64_t x1 = std::min(origin[0] + side, dims[0]);
    for (std::int64_t z = origin[2]; z < std::min(origin[2] + side, dims[2]); ++z) {
        for (std::int64_t y = origin[1]; y < std::min(origin[1] + side, dims[1]); ++y) {
            T* row = samples.data() + dims[0] * (y + dims[1] * z);
            std::fill(row + origin[0], row + x1, value);
        }
    }
}

template <Coefficient C>
class SuperVoxelLeaves {
  public:
    /// Builds the leaves from the level-0 approximation and any node set, in O(m · L) for m
    /// nodes (plus the approximation cells). Nodes outside the layout's node grids are an
    /// InvariantError.
    static SuperVoxelLeaves build(const WaveletHeader& header, std::span<const C> approximation,
                                const NodeSet<C>& nodes);

    const WaveletHeader& header() const { return m_header; }
    /// The super-voxels, depth first: level-0 cells in x-fastest order, children by offset.
    const std::vector<SuperVoxel<C>>& leaves() const { return m_leaves; }
    /// Side in voxels of a leaf.
    std::int64_t side(const SuperVoxel<C>& leaf) const {
        return m_header.layout.block_side(leaf.level);
    }

    /// Paints every leaf into a volume of the original dims and the source type: the
    /// foveated volume, voxel for voxel.
    Volume rasterize() const;

  private:
    WaveletHeader m_header;
    std::vector<SuperVoxel<C>> m_leaves;
};

}  // namespace fovea::common
