#include "common/wavelet/super_voxel_leaves.hpp"

#include <algorithm>
#include <unordered_set>

#include "common/util/errors.hpp"

namespace fovea::common {
namespace {

template <Coefficient C>
struct Builder {
    const WaveletHeader& header;
    const NodeSet<C>& nodes;
    const std::unordered_set<std::uint64_t>& split;
    std::vector<SuperVoxel<C>>& leaves;

    bool visible(int level, const Position3& cell) const {
        const std::int64_t side = header.layout.block_side(level);
        const Dims3& d = header.layout.dims();
        return cell[0] * side < d[0] && cell[1] * side < d[1] && cell[2] * side < d[2];
    }

    void visit(int level, const Position3& cell, C value) {
        if (!visible(level, cell)) return;
        const NodeKey key{level, cell};
        if (level == header.layout.levels() || !split.contains(pack_node_key(key))) {
            leaves.push_back({level, cell, value});
            return;
        }
        // A split cell whose own node is absent has zero details: 8 copies of its value.
        const auto* details = nodes.find(key);
        const std::array<C, 8> children =
            inverse_node<C>(value, details ? *details : std::array<C, 7>{});
        for (int o = 0; o < 8; ++o) {
            visit(
                level + 1,
                {2 * cell[0] + (o & 1), 2 * cell[1] + ((o >> 1) & 1), 2 * cell[2] + ((o >> 2) & 1)},
                children[o]);
        }
    }
};

}  // namespace

template <Coefficient C>
SuperVoxelLeaves<C> SuperVoxelLeaves<C>::build(const WaveletHeader& header,
                                           std::span<const C> approximation,
                                           const NodeSet<C>& nodes) {
    const WaveletLayout& layout = header.layout;
    const Dims3 n0 = layout.approximation_dims();
    FOVEA_CHECK(static_cast<std::int64_t>(approximation.size()) == voxel_count(n0));

    // Every node and all its ancestors mark their cells as split.
    std::unordered_set<std::uint64_t> split;
    split.reserve(nodes.size() * 2);
    nodes.for_each([&](const NodeKey& key, const auto&) {
        FOVEA_CHECK(key.level >= 0 && key.level < layout.levels());
        const Dims3 n = layout.nodes(key.level);
        for (int i = 0; i < 3; ++i) FOVEA_CHECK(key.position[i] >= 0 && key.position[i] < n[i]);
        NodeKey k = key;
        while (split.insert(pack_node_key(k)).second && k.level > 0) {
            k.level -= 1;
            for (auto& c : k.position) c /= 2;
        }
    });

    SuperVoxelLeaves octree;
    octree.m_header = header;
    Builder<C> builder{header, nodes, split, octree.m_leaves};
    for (std::int64_t z = 0; z < n0[2]; ++z) {
        for (std::int64_t y = 0; y < n0[1]; ++y) {
            for (std::int64_t x = 0; x < n0[0]; ++x) {
                builder.visit(0, {x, y, z}, approximation[x + n0[0] * (y + n0[1] * z)]);
            }
        }
    }
    return octree;
}

template <Coefficient C>
Volume SuperVoxelLeaves<C>::rasterize() const {
    const Dims3& d = m_header.layout.dims();
    Volume out(d, m_header.type, m_header.spacing);
    out.set_affine(m_header.affine);
    visit_samples(out, [&](auto& samples) {
        using T = typename std::decay_t<decltype(samples)>::value_type;
        for (const auto& leaf : m_leaves) {
            const std::int64_t s = side(leaf);
            paint_cube<T>(samples, d, {leaf.cell[0] * s, leaf.cell[1] * s, leaf.cell[2] * s}, s,
                          sample_from_coefficient<T>(leaf.value));
        }
    });
    return out;
}

template class SuperVoxelLeaves<std::int32_t>;
template class SuperVoxelLeaves<float>;

}  // namespace fovea::common
