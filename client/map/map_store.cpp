#include "client/map/map_store.hpp"

#include <algorithm>

#include "common/util/errors.hpp"

namespace fovea::client::map {

using namespace fovea::common;

void MapStore::open(const proto::MapOpened& opened) {
    // The decoder checks these too; a MapOpened built in memory (a test, a replay tool) must
    // not reach the shift below with them out of range either.
    if (opened.zooms < 1 || opened.zooms > 16) {
        throw FormatError("MapOpened.zooms: " + std::to_string(opened.zooms) + " is not in 1..16");
    }
    if (opened.units_per_tile < 16 || opened.units_per_tile > (1u << 20)) {
        throw FormatError("MapOpened.units_per_tile: " + std::to_string(opened.units_per_tile) +
                          " is not in 16..2^20");
    }
    std::string why;
    proto::MapTopology topology;
    if (proto::decode_map_topology(opened.topology, topology, &why) != proto::DecodeStatus::ok) {
        throw FormatError(why);
    }
    m_topology = std::move(topology);
    m_opened = opened;
    m_opened.topology.clear();
    m_extent_units = std::int64_t(opened.units_per_tile) << (opened.zooms - 1);
    m_arcs.clear();
    m_arcs.resize(m_topology.arc_points.size());
    m_tiles = 0;
    m_vertices = 0;
    m_complete_rate = 0;
    m_open = true;
}

std::size_t MapStore::apply(const proto::TileBatch& batch) {
    if (!m_open) throw FormatError("TileBatch before MapOpened");
    // No tile is ever sent twice (PROTOCOL.md §3.13), so a stream may not outgrow its count:
    // a server that keeps sending is refused, not followed. Both terms are below 2^32, so the
    // sum in 64 bits cannot wrap.
    if (std::uint64_t{m_tiles} + batch.tile_count > m_opened.total_tiles) {
        throw FormatError("TileBatch.tile_count: " + std::to_string(batch.tile_count) +
                          " more tiles after " + std::to_string(m_tiles) +
                          " is more than MapOpened.total_tiles " +
                          std::to_string(m_opened.total_tiles));
    }
    std::vector<proto::TileContent> tiles;
    std::string why;
    if (proto::decode_tiles(batch.payload, batch.tile_count, m_topology, m_opened.zooms,
                            m_extent_units, tiles, &why) != proto::DecodeStatus::ok) {
        throw FormatError(why);
    }
    for (const auto& tile : tiles) {
        for (const auto& run : tile.runs) {
            // decode_tiles guarantees both; checked again because a write out of range here
            // is the one thing a hostile stream must never get.
            FOVEA_CHECK(run.arc < m_arcs.size());
            auto& arc = m_arcs[run.arc];
            const std::uint32_t points = m_topology.arc_points[run.arc];
            if (arc.empty()) arc.assign(points, geo::GridPoint{-1, -1});
            for (std::size_t i = 0; i < run.vertices.size(); ++i) {
                const std::uint32_t v = run.vertices[i];
                FOVEA_CHECK(v < points);
                geo::GridPoint& slot = arc[v];
                if (slot.x >= 0) {
                    throw FormatError("TileBatch.payload: vertex " + std::to_string(v) +
                                      " of arc " + std::to_string(run.arc) + " received twice");
                }
                slot = run.points[i];
                ++m_vertices;
            }
        }
    }
    m_tiles += tiles.size();
    m_complete_rate = std::max(m_complete_rate, batch.complete_rate);
    return tiles.size();
}

geo::MapData MapStore::assemble() const {
    geo::MapData map;
    map.layers = m_topology.layers;
    map.features = m_topology.features;
    const double d = m_opened.side_deg / double(m_extent_units);
    map.arcs.resize(m_arcs.size());
    for (std::size_t a = 0; a < m_arcs.size(); ++a) {
        std::vector<geo::LonLat> points;
        for (const auto& v : m_arcs[a]) {
            if (v.x < 0) continue;
            points.push_back({m_opened.west + (double(v.x) + 0.5) * d,
                              m_opened.south + (double(v.y) + 0.5) * d});
        }
        if (points.size() >= 2) map.arcs[a] = std::move(points);
    }
    return map;
}

}  // namespace fovea::client::map
