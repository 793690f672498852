#include "server/served_map.hpp"

#include <chrono>

#include "common/geo/map_data.hpp"

namespace fovea::server {

using namespace fovea::common;

std::shared_ptr<const ServedMap> ServedMap::build(const std::filesystem::path& path,
                                                  const geo::PyramidOptions& options) {
    const auto t0 = std::chrono::steady_clock::now();
    auto served = std::make_shared<ServedMap>();
    const geo::MapData map = geo::read_map(path);
    served->m_pyramid = geo::TilePyramid::build(map, options);
    proto::MapTopology& t = served->m_topology;
    t.layers = map.layers;
    for (const auto& arc : map.arcs) t.arc_points.push_back(static_cast<std::uint32_t>(arc.size()));
    t.features = map.features;
    const auto& p = served->m_pyramid;
    for (const auto& [key, runs] : p.tiles()) {
        proto::TileContent content;
        content.key = key;
        for (const auto& run : runs) {
            proto::TileContent::Run r;
            r.arc = run.arc;
            r.vertices = run.vertices;
            for (auto v : run.vertices) r.points.push_back(p.arcs()[run.arc][v]);
            content.runs.push_back(std::move(r));
        }
        served->m_tiles.emplace(key, std::move(content));
    }
    served->m_opened = proto::MapOpened{p.west(),
                                        p.south(),
                                        p.side_deg(),
                                        static_cast<std::uint8_t>(p.zooms()),
                                        static_cast<std::uint32_t>(p.units_per_tile()),
                                        static_cast<std::uint32_t>(served->m_tiles.size()),
                                        proto::encode_map_topology(t)};
    served->m_build_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return served;
}

const proto::TileContent* ServedMap::tile(const geo::TileKey& key) const {
    const auto it = m_tiles.find(key);
    return it == m_tiles.end() ? nullptr : &it->second;
}

}  // namespace fovea::server
