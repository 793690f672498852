#include "client/store/super_voxel_octree.hpp"

#include <algorithm>
#include <bit>

#include "common/util/errors.hpp"
#include "common/wavelet/super_voxel_leaves.hpp"

namespace fovea::client {

using namespace fovea::common;

namespace {
std::string node_text(const NodeKey& k) {
    return "node (" + std::to_string(k.level) + "; " + std::to_string(k.position[0]) + "," +
           std::to_string(k.position[1]) + "," + std::to_string(k.position[2]) + ")";
}
}  // namespace

namespace {
/// Groups that can ever be needed: the level-0 ones and one per node of every level, capped at
/// what a uint32 cell index (8 · group + slot) can address.
std::size_t most_groups(const WaveletLayout& layout, std::size_t level0_groups) {
    std::size_t groups = level0_groups;
    for (int level = 0; level < layout.levels(); ++level) {
        groups += static_cast<std::size_t>(voxel_count(layout.nodes(level)));
    }
    return std::min(groups, std::size_t{1} << 29);
}
}  // namespace

template <Coefficient C>
SuperVoxelOctree<C>::SuperVoxelOctree(const WaveletHeader& header, std::span<const C> approximation)
    : m_header(header), m_level0(header.layout.approximation_dims()) {
    static_assert(sizeof(C) == sizeof(std::uint32_t), "a slot holds a value or a group index");
    m_level0_count = static_cast<std::size_t>(voxel_count(m_level0));
    FOVEA_CHECK(approximation.size() == m_level0_count);
    const std::size_t level0_groups = (m_level0_count + 7) / 8;
    m_groups = ReservedArray<Group>(most_groups(header.layout, level0_groups));
    for (std::size_t g = 0; g < level0_groups; ++g) m_groups.emplace_back();
    for (std::size_t i = 0; i < m_level0_count; ++i) {
        m_groups[i >> 3].slot[i & 7] = std::bit_cast<std::uint32_t>(approximation[i]);
    }
}

template <Coefficient C>
void SuperVoxelOctree<C>::apply(const NodeKey& key, const std::array<C, 7>& details) {
    const WaveletLayout& layout = m_header.layout;
    if (key.level < 0 || key.level >= layout.levels()) {
        throw FormatError(node_text(key) + ": level outside [0, " +
                          std::to_string(layout.levels()) + ")");
    }
    const Dims3 n = layout.nodes(key.level);
    for (int i = 0; i < 3; ++i) {
        if (key.position[i] < 0 || key.position[i] >= n[i]) {
            throw FormatError(node_text(key) + ": outside the level's node grid");
        }
    }
    const std::int64_t side = layout.block_side(key.level);
    const Found found =
        find(key.position[0] * side, key.position[1] * side, key.position[2] * side, side);
    if (found.level != key.level)
        throw FormatError(node_text(key) + ": its parent has not arrived");
    if (found.split) throw FormatError(node_text(key) + ": received twice");
    if (m_groups.size() == m_groups.max_size()) {
        throw FormatError(node_text(key) + ": the octree is full");
    }
    const C value = leaf_value(found.cell);
    const auto values = inverse_node<C>(value, details);
    const auto index = static_cast<std::uint32_t>(m_groups.size());
    Group& child = m_groups.emplace_back();  // the array never moves: `home` below stays valid
    child.parent = value;
    for (int o = 0; o < 8; ++o) child.slot[o] = std::bit_cast<std::uint32_t>(values[o]);
    Group& home = m_groups[found.cell >> 3];
    home.slot[found.cell & 7] = index;
    home.split = static_cast<std::uint8_t>(home.split | 1u << (found.cell & 7));
    ++m_nodes;
}

template <Coefficient C>
Volume SuperVoxelOctree<C>::rasterize() const {
    const Dims3& d = m_header.layout.dims();
    Volume out(d, m_header.type, m_header.spacing);
    out.set_affine(m_header.affine);
    visit_samples(out, [&](auto& samples) {
        using T = typename std::decay_t<decltype(samples)>::value_type;
        for_each_leaf([&](int, const Position3& o, std::int64_t s, C value) {
            paint_cube<T>(samples, d, o, s, sample_from_coefficient<T>(value));
        });
    });
    return out;
}

template class SuperVoxelOctree<std::int32_t>;
template class SuperVoxelOctree<float>;

}  // namespace fovea::client
