#include "common/wavelet/wavelet_layout.hpp"

#include <algorithm>
#include <string>

#include "common/util/errors.hpp"

namespace fovea::common {

WaveletLayout::WaveletLayout(const Dims3& dims, int levels) : m_dims(dims), m_levels(levels) {
    check_dims(dims, "wavelet layout");
    if (levels < 0 || levels > max_levels) {
        throw UsageError("levels = " + std::to_string(levels) + " is outside [0, " +
                         std::to_string(max_levels) + "]");
    }
    const std::int64_t unit = std::int64_t{1} << levels;
    for (int i = 0; i < 3; ++i) m_padded[i] = (dims[i] + unit - 1) / unit * unit;
    if (voxel_count(m_padded) > 2 * volume_limits::max_voxels) {
        throw UsageError("levels = " + std::to_string(levels) +
                         " pads the volume beyond the voxel limit; choose fewer levels");
    }
}

int WaveletLayout::default_levels(const Dims3& dims) {
    const std::int64_t longest = std::max({dims[0], dims[1], dims[2]});
    int levels = 0;
    while (((longest + (std::int64_t{1} << levels) - 1) >> levels) > 16) ++levels;
    return levels;
}

Dims3 WaveletLayout::nodes(int level) const {
    FOVEA_CHECK(level >= 0 && level <= m_levels);
    const int shift = m_levels - level;
    return {m_padded[0] >> shift, m_padded[1] >> shift, m_padded[2] >> shift};
}

Dims3 WaveletLayout::visible_nodes(int level) const {
    FOVEA_CHECK(level >= 0 && level <= m_levels);
    const std::int64_t b = block_side(level);
    return {(m_dims[0] + b - 1) / b, (m_dims[1] + b - 1) / b, (m_dims[2] + b - 1) / b};
}

}  // namespace fovea::common
