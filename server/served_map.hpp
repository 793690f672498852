#pragma once
// ServedMap: a map as the server streams it — the MapOpened message that opens every session
// of it and its non-empty tiles (issue 5). Built once from the map file's tile pyramid and
// cached like volumes (served_volume.hpp): a cache file `<name>.<key>.fvm`, keyed by the file's
// content and the pyramid parameters, holds the MapOpened frame and every tile as encoded on
// the wire, so later starts skip the pyramid build.
//
//   offset  size  field
//   0       8     magic "FVMAP\0\0\0"
//   8       4     format version (map_cache_format_version)
//   12      4     tile count T
//   16      …     the MapOpened frame (PROTOCOL.md §2, §3.12)
//   …       …     T times: u32 n, then n bytes: one tile block of one tile (PROTOCOL.md §4.5)

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <string>

#include "common/foveal/foveal_scheduler.hpp"
#include "common/geo/tile_pyramid.hpp"
#include "proto/map_codec.hpp"

namespace fovea::server {

constexpr std::uint32_t map_cache_format_version = 1;

class ServedMap {
  public:
    using Log = std::function<void(const std::string&)>;
    /// Reads a GeoJSON/TopoJSON file and builds its pyramid. Throws common::FormatError.
    static std::shared_ptr<const ServedMap> build(const std::filesystem::path& path,
                                                  const common::geo::PyramidOptions& options = {});
    /// The same through the cache folder (empty: no cache): maps a matching cache file, or
    /// builds and writes one (temporary name, then rename). `name` names the cache file.
    static std::shared_ptr<const ServedMap> load(const std::string& name,
                                                 const std::filesystem::path& path,
                                                 const std::filesystem::path& cache_folder,
                                                 const Log& log,
                                                 const common::geo::PyramidOptions& options = {});

    const proto::MapTopology& topology() const { return m_topology; }
    /// The MapOpened message every session of this map starts with.
    const proto::MapOpened& opened() const { return m_opened; }
    /// A tile's content, or nullptr for a tile with no vertices.
    const proto::TileContent* tile(const common::geo::TileKey& key) const;
    double build_seconds() const { return m_build_seconds; }
    bool from_cache() const { return m_from_cache; }

    int zooms() const { return m_opened.zooms; }
    /// The scheduler's grids: zoom z has 2^z × 2^z tiles of 2^(zooms−1−z) finest tiles.
    common::LevelGrid<2> level_grid() const;
    /// A lon/lat fovea in the scheduler's base units (finest-zoom tiles).
    common::FoveaPoint<2> fovea_point(const common::geo::LonLat& p) const;

  private:
    static std::shared_ptr<ServedMap> from_pyramid(const common::geo::TilePyramid& pyramid);
    std::vector<std::uint8_t> cache_bytes() const;
    static std::shared_ptr<ServedMap> from_cache_bytes(const std::vector<std::uint8_t>& bytes,
                                                       std::string* why);

    proto::MapTopology m_topology;
    proto::MapOpened m_opened;
    std::map<common::geo::TileKey, proto::TileContent> m_tiles;
    double m_build_seconds = 0;
    bool m_from_cache = false;
};

}  // namespace fovea::server
