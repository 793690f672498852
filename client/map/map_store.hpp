#pragma once
// MapStore: what a client holds of a map stream (issue 5) — the topology from MapOpened and,
// per arc, the vertices the tiles received so far brought. An arc is drawn through the
// vertices held, in arc order: fine where fine tiles arrived, coarse elsewhere, and without
// seams, since a coarse zoom's vertices are a subset of every finer zoom's.
//
// Memory: an arc's slots (16 bytes a vertex) are allocated when its first vertex arrives, and
// MapOpened's arcs hold at most proto::max_map_points vertices in all, so a hostile MapOpened
// cannot make the store ask for more than 16 bytes × that limit (256 MiB), and an honest
// stream costs what it sends.

#include <cstdint>
#include <vector>

#include "common/geo/map_data.hpp"
#include "proto/map_codec.hpp"

namespace fovea::client::map {

class MapStore {
  public:
    /// Starts from MapOpened; throws common::FormatError naming the message, the field and the
    /// bad value when it is bad (limits of PROTOCOL.md §7.1 included), before allocating.
    void open(const proto::MapOpened& opened);
    bool is_open() const { return m_open; }
    /// Decodes and applies a batch; returns the tiles added. A malformed batch, a vertex
    /// received twice or more tiles than MapOpened.total_tiles is a common::FormatError.
    std::size_t apply(const proto::TileBatch& batch);

    const proto::MapOpened& opened() const { return m_opened; }
    const proto::MapTopology& topology() const { return m_topology; }
    std::size_t tiles() const { return m_tiles; }
    std::size_t vertices_held() const { return m_vertices; }
    std::uint32_t complete_rate() const { return m_complete_rate; }

    /// The map as held: arcs through the vertices received (an arc with fewer than two held
    /// vertices is left empty), features from the topology.
    common::geo::MapData assemble() const;

  private:
    bool m_open = false;
    proto::MapOpened m_opened;
    proto::MapTopology m_topology;
    std::int64_t m_extent_units = 0;
    /// Per arc, a slot per vertex once the arc's first vertex came; x < 0 marks a slot empty.
    std::vector<std::vector<common::geo::GridPoint>> m_arcs;
    std::size_t m_tiles = 0;
    std::size_t m_vertices = 0;
    std::uint32_t m_complete_rate = 0;
};

}  // namespace fovea::client::map
