#pragma once
// CoefficientStore: what a client holds of a stream — the Opened header, the level-0
// approximation and the super-voxel octree the nodes received so far define, updated node by
// node (memory O(m), never O(n³)). The octree alone determines every held coefficient, so that
// is the one copy; the node set beside it is kept only for the straightforward reference
// renderer, which reconstructs from the nodes themselves. Fed from Opened and NodeBatch
// messages; a node received twice, before its parent, or outside the volume's grids is an
// error.

#include <cstdint>
#include <span>
#include <variant>

#include "client/store/super_voxel_octree.hpp"
#include "common/wavelet/node_set.hpp"
#include "common/wavelet/wavelet_volume.hpp"
#include "proto/node_stream_codec.hpp"
#include "proto/wire.hpp"

namespace fovea::client {

class CoefficientStore {
  public:
    /// `keep_node_set`: also keep every node in a NodeSet (for the straightforward renderer;
    /// about twice the memory).
    explicit CoefficientStore(bool keep_node_set = false) : m_keep_node_set(keep_node_set) {}
    bool keeps_node_set() const { return m_keep_node_set; }

    /// Starts a stream from its Opened message. Throws common::FormatError naming the field
    /// when the header is inconsistent (dims, padding, levels, approximation size).
    void open(const proto::Opened& opened);
    bool is_open() const { return m_open; }

    /// Decodes and inserts a batch; returns the number of nodes added. Throws
    /// common::FormatError on a malformed payload or a node already held.
    std::size_t apply(const proto::NodeBatch& batch);

    const common::WaveletHeader& header() const { return m_header; }
    proto::CoefficientType coefficient_type() const { return m_coefficients; }
    const proto::Opened& opened() const { return m_opened; }
    std::size_t node_count() const;
    /// Bytes the octree's cells take (the held coefficients' one copy).
    std::size_t octree_bytes() const;
    /// The highest shell the server reported complete.
    std::uint32_t complete_rate() const { return m_complete_rate; }

    /// Calls f(approximation span, node set, octree) with the stream's coefficient type; the
    /// node set is empty unless the store keeps it.
    template <class F>
    decltype(auto) visit(F&& f) const {
        return std::visit(
            [&](const auto& held) -> decltype(auto) {
                return f(std::span(held.approximation), held.nodes, held.octree);
            },
            m_held);
    }

    /// The foveated volume the held coefficients define, through the super-voxel octree.
    common::Volume foveated_volume() const;

  private:
    template <common::Coefficient C>
    struct Held {
        std::vector<C> approximation;
        common::NodeSet<C> nodes;
        SuperVoxelOctree<C> octree;
    };

    bool m_keep_node_set = false;
    bool m_open = false;
    proto::Opened m_opened;
    common::WaveletHeader m_header;
    proto::CoefficientType m_coefficients = proto::CoefficientType::i32;
    std::variant<Held<std::int32_t>, Held<float>> m_held;
    std::uint32_t m_complete_rate = 0;
    proto::NodeStreamDecoder m_stream;  // the modelled encoding's state, one stream per Opened
};

}  // namespace fovea::client
