#include "client/store/super_voxel_octree.hpp"

#include <limits>

#include "common/util/errors.hpp"
#include "common/wavelet/foveated_octree.hpp"

namespace fovea::client {

using namespace fovea::common;

namespace {
std::string node_text(const NodeKey& k) {
    return "node (" + std::to_string(k.level) + "; " + std::to_string(k.position[0]) + "," +
           std::to_string(k.position[1]) + "," + std::to_string(k.position[2]) + ")";
}
}  // namespace

template <Coefficient C>
SuperVoxelOctree<C>::SuperVoxelOctree(const WaveletHeader& header, std::span<const C> approximation)
    : m_header(header), m_level0(header.layout.approximation_dims()) {
    m_level0_count = static_cast<std::size_t>(voxel_count(m_level0));
    FOVEA_CHECK(approximation.size() == m_level0_count);
    m_cells.reserve(m_level0_count);
    for (C v : approximation) m_cells.push_back({v, 0});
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
    if (m_cells.size() + 8 > std::numeric_limits<std::uint32_t>::max()) {
        throw FormatError(node_text(key) + ": the octree is full");
    }
    const auto children = inverse_node<C>(m_cells[found.cell].value, details);
    const auto first = static_cast<std::uint32_t>(m_cells.size());
    for (C v : children) m_cells.push_back({v, 0});
    m_cells[found.cell].children = first;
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
