#pragma once
// ServedMap: a map as the server streams it — its tile pyramid and the encoded topology that
// opens every map session (issue 5). Built at start-up from the map file; immutable after.

#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "common/geo/tile_pyramid.hpp"
#include "proto/map_codec.hpp"

namespace fovea::server {

class ServedMap {
  public:
    /// Reads a GeoJSON/TopoJSON file and builds its pyramid. Throws common::FormatError.
    static std::shared_ptr<const ServedMap> build(const std::filesystem::path& path,
                                                  const common::geo::PyramidOptions& options = {});

    const common::geo::TilePyramid& pyramid() const { return m_pyramid; }
    const proto::MapTopology& topology() const { return m_topology; }
    /// The MapOpened message every session of this map starts with.
    const proto::MapOpened& opened() const { return m_opened; }
    /// A tile's content, or nullptr for a tile with no vertices.
    const proto::TileContent* tile(const common::geo::TileKey& key) const;
    double build_seconds() const { return m_build_seconds; }

  private:
    common::geo::TilePyramid m_pyramid;
    proto::MapTopology m_topology;
    proto::MapOpened m_opened;
    std::map<common::geo::TileKey, proto::TileContent> m_tiles;
    double m_build_seconds = 0;
};

}  // namespace fovea::server
