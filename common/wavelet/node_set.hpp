#pragma once
// NodeSet: any set of wavelet nodes (ℓ, p) with their 7 details, stored sparsely.
//
// This is what a client holds while a stream refines: memory grows with the number of nodes
// m, never with the volume's n³. Layout: one hash map from a packed key to a slot, and the
// slots' keys and details in two flat arrays, in insertion order.
//
//     key = level << 60 | x << 40 | y << 20 | z        (20 bits a coordinate)

#include <array>
#include <cstdint>
#include <unordered_map>
#include <vector>

#include "common/wavelet/s_transform.hpp"
#include "common/wavelet/wavelet_layout.hpp"

namespace fovea::common {

/// A node's identity: its detail level and position in that level's node grid.
struct NodeKey {
    int level = 0;
    Position3 position{0, 0, 0};
    bool operator==(const NodeKey&) const = default;
};

/// Packs a key into 64 bits; level < 16 and each coordinate < 2^20 (checked).
std::uint64_t pack_node_key(const NodeKey& key);
NodeKey unpack_node_key(std::uint64_t packed);

/// A sparse set of nodes with details. Thread safety: none; one writer, or readers only.
template <Coefficient C>
class NodeSet {
  public:
    using Details = std::array<C, details_per_node>;

    /// Adds a node; returns false (and changes nothing) when it is already present.
    bool insert(const NodeKey& key, const Details& details) {
        const std::uint64_t packed = pack_node_key(key);
        const auto [it, inserted] =
            m_slots.try_emplace(packed, static_cast<std::uint32_t>(m_keys.size()));
        if (!inserted) return false;
        m_keys.push_back(packed);
        m_details.push_back(details);
        return true;
    }
    /// The node's details, or nullptr when absent.
    const Details* find(const NodeKey& key) const {
        const auto it = m_slots.find(pack_node_key(key));
        return it == m_slots.end() ? nullptr : &m_details[it->second];
    }
    bool contains(const NodeKey& key) const { return find(key) != nullptr; }
    std::size_t size() const { return m_keys.size(); }
    bool empty() const { return m_keys.empty(); }
    void reserve(std::size_t n) {
        m_slots.reserve(n);
        m_keys.reserve(n);
        m_details.reserve(n);
    }
    /// Calls f(const NodeKey&, const Details&) for every node, in insertion order.
    template <class F>
    void for_each(F&& f) const {
        for (std::size_t i = 0; i < m_keys.size(); ++i) f(unpack_node_key(m_keys[i]), m_details[i]);
    }

  private:
    std::unordered_map<std::uint64_t, std::uint32_t> m_slots;
    std::vector<std::uint64_t> m_keys;
    std::vector<Details> m_details;
};

}  // namespace fovea::common
