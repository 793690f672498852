#include "common/wavelet/node_set.hpp"

#include "common/util/errors.hpp"

namespace fovea::common {

std::uint64_t pack_node_key(const NodeKey& key) {
    constexpr std::int64_t limit = std::int64_t{1} << 20;
    FOVEA_CHECK(key.level >= 0 && key.level < 16);
    for (std::int64_t c : key.position) FOVEA_CHECK(c >= 0 && c < limit);
    return std::uint64_t(key.level) << 60 | std::uint64_t(key.position[0]) << 40 |
           std::uint64_t(key.position[1]) << 20 | std::uint64_t(key.position[2]);
}

NodeKey unpack_node_key(std::uint64_t packed) {
    constexpr std::uint64_t mask = (std::uint64_t{1} << 20) - 1;
    return NodeKey{static_cast<int>(packed >> 60),
                   {static_cast<std::int64_t>((packed >> 40) & mask),
                    static_cast<std::int64_t>((packed >> 20) & mask),
                    static_cast<std::int64_t>(packed & mask)}};
}

}  // namespace fovea::common
