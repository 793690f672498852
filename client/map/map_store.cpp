#include "client/map/map_store.hpp"

#include "common/util/errors.hpp"

namespace fovea::client::map {

using namespace fovea::common;

void MapStore::open(const proto::MapOpened& opened) {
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
    for (auto n : m_topology.arc_points) m_arcs.emplace_back(n);
    m_open = true;
}

std::size_t MapStore::apply(const proto::TileBatch& batch) {
    if (!m_open) throw FormatError("TileBatch before MapOpened");
    std::vector<proto::TileContent> tiles;
    std::string why;
    if (proto::decode_tiles(batch.payload, batch.tile_count, m_topology, m_opened.zooms,
                            m_extent_units, tiles, &why) != proto::DecodeStatus::ok) {
        throw FormatError(why);
    }
    for (const auto& tile : tiles) {
        for (const auto& run : tile.runs) {
            for (std::size_t i = 0; i < run.vertices.size(); ++i) {
                auto& slot = m_arcs[run.arc][run.vertices[i]];
                if (slot) {
                    throw FormatError("TileBatch: vertex " + std::to_string(run.vertices[i]) +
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
            if (!v) continue;
            points.push_back({m_opened.west + (double(v->x) + 0.5) * d,
                              m_opened.south + (double(v->y) + 0.5) * d});
        }
        if (points.size() >= 2) map.arcs[a] = std::move(points);
    }
    return map;
}

}  // namespace fovea::client::map
