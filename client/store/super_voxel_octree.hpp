#pragma once
// SuperVoxelOctree: the client's piecewise-constant volume, updated node by node as a stream
// arrives (DESIGN.md §2, issue 4). Memory is O(m) for m nodes; applying a node costs O(L).
//
// Memory layout: one array of groups, each the 8 cells a node splits into (40 bytes a node,
// one copy of each held coefficient — the node's details are the group's values less its
// parent's):
//
//   groups[0 … ⌈n0/8⌉)   the level-0 cells (padded / 2^L per axis, x fastest), 8 to a group
//   groups[g]            the children of one split cell, by offset o = ox | oy<<1 | oz<<2 (as
//                        inverse_node returns them), and the value of the cell they split
//
// A cell is addressed as 8·group + slot. A slot holds a leaf's value or, with its split bit
// set, the index of its child group; a split cell's own value (the approximation of its
// block, which the coarse lookups read) lives in the child group. A leaf is a super-voxel of
// side 2^(L−ℓ) voxels. The groups sit in a ReservedArray, so they never move or double, and
// a child group always comes after its parent's.
// A node splits its cell with inverse_node; the protocol sends parents first, so the cell of
// an arriving node always exists.

#include <cstdint>
#include <span>
#include <vector>

#include <bit>

#include "common/util/reserved_array.hpp"
#include "common/wavelet/node_set.hpp"
#include "common/wavelet/wavelet_volume.hpp"

namespace fovea::client {

template <common::Coefficient C>
class SuperVoxelOctree {
  public:
    /// What a cell holds, as the lookups report it.
    struct Cell {
        C value{};                   ///< the approximation of its block
        std::uint32_t children = 0;  ///< index of the first of its 8 children; 0 = leaf
    };

    /// Where a lookup ended: the cell, its level and the voxel index of its first corner.
    struct Found {
        std::uint32_t cell = 0;
        int level = 0;
        common::Position3 origin{0, 0, 0};
        /// True when the cell is split further (the lookup stopped at its side limit).
        bool split = false;
    };

    SuperVoxelOctree() = default;
    /// The level-0 cells from the approximation (padded / 2^L cells, x fastest).
    SuperVoxelOctree(const common::WaveletHeader& header, std::span<const C> approximation);

    /// Splits the cell of node `key` with its details. Throws common::FormatError when the
    /// node lies outside the grids, when its parent has not been applied, or when it was
    /// applied already.
    void apply(const common::NodeKey& key, const std::array<C, 7>& details);

    /// The cell containing voxel (x, y, z) of the padded grid, descending while the cell is
    /// split and its side is larger than `min_side` (1: down to the leaf).
    Found find(std::int64_t x, std::int64_t y, std::int64_t z, std::int64_t min_side = 1) const {
        const int L = m_header.layout.levels();
        std::uint32_t c = static_cast<std::uint32_t>(
            (x >> L) + m_level0[0] * ((y >> L) + m_level0[1] * (z >> L)));
        int level = 0;
        while (is_split(c) && (std::int64_t{1} << (L - level)) > min_side) {
            const int shift = L - level - 1;
            const int o =
                int((x >> shift) & 1) | int((y >> shift) & 1) << 1 | int((z >> shift) & 1) << 2;
            c = children(c) + static_cast<std::uint32_t>(o);
            ++level;
        }
        const int side_shift = L - level;
        return {c,
                level,
                {(x >> side_shift) << side_shift, (y >> side_shift) << side_shift,
                 (z >> side_shift) << side_shift},
                is_split(c)};
    }

    /// Successive leaf lookups along a path (a ray's DDA): each lookup climbs from the last
    /// leaf only as far as the first ancestor that holds the new point, then descends, so a
    /// step to a neighbour costs O(1) levels on average instead of O(L). Same answers as
    /// find(x, y, z). One cursor per thread; the octree must not change while it is used.
    class LeafCursor {
      public:
        explicit LeafCursor(const SuperVoxelOctree& octree) : m_octree(octree) {}
        Found find(std::int64_t x, std::int64_t y, std::int64_t z) {
            const int L = m_octree.m_header.layout.levels();
            while (m_depth >= 0) {
                const Entry& e = m_path[m_depth];
                const int shift = L - m_depth;
                if ((x >> shift) == (e.origin[0] >> shift) &&
                    (y >> shift) == (e.origin[1] >> shift) &&
                    (z >> shift) == (e.origin[2] >> shift)) {
                    break;
                }
                --m_depth;
            }
            if (m_depth < 0) {
                const auto& n0 = m_octree.m_level0;
                const auto c =
                    static_cast<std::uint32_t>((x >> L) + n0[0] * ((y >> L) + n0[1] * (z >> L)));
                m_path[0] = {c, {(x >> L) << L, (y >> L) << L, (z >> L) << L}};
                m_depth = 0;
            }
            while (m_octree.is_split(m_path[m_depth].cell)) {
                const Entry& e = m_path[m_depth];
                const int shift = L - m_depth - 1;
                const int o =
                    int((x >> shift) & 1) | int((y >> shift) & 1) << 1 | int((z >> shift) & 1) << 2;
                m_path[m_depth + 1] = {
                    m_octree.children(e.cell) + std::uint32_t(o),
                    {(x >> shift) << shift, (y >> shift) << shift, (z >> shift) << shift}};
                ++m_depth;
            }
            const Entry& leaf = m_path[m_depth];
            return {leaf.cell, m_depth, leaf.origin, false};
        }

      private:
        struct Entry {
            std::uint32_t cell = 0;
            common::Position3 origin{0, 0, 0};
        };
        const SuperVoxelOctree& m_octree;
        std::array<Entry, 64> m_path{};
        int m_depth = -1;
    };

    bool is_split(std::uint32_t index) const {
        return (m_groups[index >> 3].split >> (index & 7)) & 1;
    }
    /// The index of the first of a split cell's 8 children (0 for a leaf).
    std::uint32_t children(std::uint32_t index) const {
        const Group& g = m_groups[index >> 3];
        return (g.split >> (index & 7)) & 1 ? g.slot[index & 7] << 3 : 0;
    }
    /// A leaf's value (the cell must be a leaf).
    C leaf_value(std::uint32_t index) const {
        return std::bit_cast<C>(m_groups[index >> 3].slot[index & 7]);
    }
    Cell cell(std::uint32_t index) const {
        const Group& g = m_groups[index >> 3];
        const std::uint32_t slot = g.slot[index & 7];
        if ((g.split >> (index & 7)) & 1) return {m_groups[slot].parent, slot << 3};
        return {std::bit_cast<C>(slot), 0};
    }
    /// Cells in all (8 per group, the last level-0 group's spare slots included): children
    /// always come after their parent, so walking the indices downwards meets every cell after
    /// all of its descendants.
    std::size_t cell_count() const { return 8 * m_groups.size(); }
    const common::WaveletHeader& header() const { return m_header; }
    std::size_t node_count() const { return m_nodes; }
    /// Leaves: level-0 cells plus 7 per node.
    std::size_t leaf_count() const { return m_level0_count + 7 * m_nodes; }
    /// Bytes of memory behind the cells.
    std::size_t memory_bytes() const { return m_groups.memory_bytes(); }

    /// Calls f(level, origin, side, value) for every leaf that meets the original volume.
    template <class F>
    void for_each_leaf(F&& f) const {
        const common::Dims3 n0 = m_level0;
        for (std::int64_t z = 0; z < n0[2]; ++z)
            for (std::int64_t y = 0; y < n0[1]; ++y)
                for (std::int64_t x = 0; x < n0[0]; ++x)
                    visit(static_cast<std::uint32_t>(x + n0[0] * (y + n0[1] * z)), 0,
                          {x << m_header.layout.levels(), y << m_header.layout.levels(),
                           z << m_header.layout.levels()},
                          f);
    }

    /// The foveated volume, voxel for voxel (original dims, the source type).
    common::Volume rasterize() const;

  private:
    template <class F>
    void visit(std::uint32_t c, int level, const common::Position3& origin, F& f) const {
        const std::int64_t side = m_header.layout.block_side(level);
        const auto& d = m_header.layout.dims();
        if (origin[0] >= d[0] || origin[1] >= d[1] || origin[2] >= d[2]) return;
        if (!is_split(c)) {
            f(level, origin, side, leaf_value(c));
            return;
        }
        const std::uint32_t first = children(c);
        const std::int64_t h = side / 2;
        for (int o = 0; o < 8; ++o) {
            visit(first + o, level + 1,
                  {origin[0] + (o & 1) * h, origin[1] + ((o >> 1) & 1) * h,
                   origin[2] + ((o >> 2) & 1) * h},
                  f);
        }
    }

    struct Group {
        std::uint32_t slot[8]{};  ///< a leaf's value (its bits), or a split cell's child group
        C parent{};               ///< the value of the cell this group splits (level 0: none)
        std::uint8_t split = 0;   ///< bit o: slot o is split
    };

    common::WaveletHeader m_header;
    common::Dims3 m_level0{0, 0, 0};
    std::size_t m_level0_count = 0;
    common::ReservedArray<Group> m_groups;
    std::size_t m_nodes = 0;
};

}  // namespace fovea::client
