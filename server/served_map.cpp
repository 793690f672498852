#include "server/served_map.hpp"

#include <unistd.h>

#include <chrono>
#include <cstring>
#include <fstream>
#include <random>

#include "common/geo/map_data.hpp"
#include "common/util/errors.hpp"
#include "server/served_volume.hpp"

namespace fovea::server {

using namespace fovea::common;
namespace fs = std::filesystem;

namespace {

constexpr char map_cache_magic[8] = {'F', 'V', 'M', 'A', 'P', 0, 0, 0};

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}

bool get_u32(const std::vector<std::uint8_t>& in, std::size_t& at, std::uint32_t& v) {
    if (in.size() < at + 4) return false;
    v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t(in[at + i]) << (8 * i);
    at += 4;
    return true;
}

}  // namespace

std::shared_ptr<ServedMap> ServedMap::from_pyramid(const geo::TilePyramid& p) {
    auto served = std::make_shared<ServedMap>();
    const geo::MapData& map = p.map();
    proto::MapTopology& t = served->m_topology;
    t.layers = map.layers;
    for (const auto& arc : map.arcs) t.arc_points.push_back(static_cast<std::uint32_t>(arc.size()));
    t.features = map.features;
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
    return served;
}

std::shared_ptr<const ServedMap> ServedMap::build(const fs::path& path,
                                                  const geo::PyramidOptions& options) {
    const auto t0 = std::chrono::steady_clock::now();
    auto served = from_pyramid(geo::TilePyramid::build(geo::read_map(path), options));
    served->m_build_seconds =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    return served;
}

std::vector<std::uint8_t> ServedMap::cache_bytes() const {
    std::vector<std::uint8_t> out(map_cache_magic, map_cache_magic + 8);
    put_u32(out, map_cache_format_version);
    put_u32(out, static_cast<std::uint32_t>(m_tiles.size()));
    proto::append_message(out, m_opened);
    for (const auto& [key, tile] : m_tiles) {
        const auto block = proto::encode_tiles(std::span(&tile, 1));
        put_u32(out, static_cast<std::uint32_t>(block.size()));
        out.insert(out.end(), block.begin(), block.end());
    }
    return out;
}

std::shared_ptr<ServedMap> ServedMap::from_cache_bytes(const std::vector<std::uint8_t>& bytes,
                                                       std::string* why) {
    // The cache is read with the wire decoders: a damaged file is refused like a bad frame.
    if (bytes.size() < 16 || std::memcmp(bytes.data(), map_cache_magic, 8) != 0) {
        *why = "not a fovea map cache (bad magic)";
        return nullptr;
    }
    std::size_t at = 8;
    std::uint32_t version = 0, count = 0;
    get_u32(bytes, at, version);
    get_u32(bytes, at, count);
    if (version != map_cache_format_version) {
        *why = "map cache format version " + std::to_string(version);
        return nullptr;
    }
    proto::Frame frame;
    std::size_t used = 0;
    if (proto::decode_frame(std::span(bytes).subspan(at), proto::max_payload_bytes, frame, used) !=
        proto::DecodeStatus::ok) {
        *why = "damaged MapOpened frame";
        return nullptr;
    }
    at += used;
    proto::Message message;
    if (proto::decode_message(frame, message, why) != proto::DecodeStatus::ok ||
        !std::holds_alternative<proto::MapOpened>(message)) {
        return nullptr;
    }
    auto served = std::make_shared<ServedMap>();
    served->m_opened = std::get<proto::MapOpened>(message);
    if (proto::decode_map_topology(served->m_opened.topology, served->m_topology, why) !=
        proto::DecodeStatus::ok) {
        return nullptr;
    }
    const std::int64_t extent = std::int64_t(served->m_opened.units_per_tile)
                                << (served->m_opened.zooms - 1);
    for (std::uint32_t i = 0; i < count; ++i) {
        std::uint32_t n = 0;
        if (!get_u32(bytes, at, n) || bytes.size() < at + n) {
            *why = "truncated at tile " + std::to_string(i);
            return nullptr;
        }
        std::vector<proto::TileContent> tiles;
        if (proto::decode_tiles(std::span(bytes).subspan(at, n), 1, served->m_topology,
                                served->m_opened.zooms, extent, tiles,
                                why) != proto::DecodeStatus::ok) {
            return nullptr;
        }
        at += n;
        served->m_tiles.emplace(tiles[0].key, std::move(tiles[0]));
    }
    if (at != bytes.size()) {
        *why = "bytes left after the last tile";
        return nullptr;
    }
    served->m_from_cache = true;
    return served;
}

std::shared_ptr<const ServedMap> ServedMap::load(const std::string& name, const fs::path& path,
                                                 const fs::path& folder, const Log& log,
                                                 const geo::PyramidOptions& options) {
    if (folder.empty()) return build(path, options);
    const std::string params = "map/zooms=" + std::to_string(options.zooms) +
                               "/units=" + std::to_string(options.units_per_tile) +
                               "/px=" + std::to_string(options.pixels_per_tile) +
                               "/v=" + std::to_string(map_cache_format_version);
    const CacheKey key = TransformCache::key_for(path.string(), params);
    const fs::path file = folder / (name + "." + key.hex() + ".fvm");
    std::error_code ec;
    if (fs::exists(file, ec)) {
        std::vector<std::uint8_t> bytes(fs::file_size(file, ec));
        std::ifstream in(file, std::ios::binary);
        in.read(reinterpret_cast<char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
        std::string why;
        if (in) {
            if (auto served = from_cache_bytes(bytes, &why)) {
                log("cache: map " + name + " read from " + file.string());
                return served;
            }
        }
        log("cache: " + file.string() + ": " + why + "; rebuilding");
    }
    auto built = build(path, options);
    fs::create_directories(folder, ec);
    std::random_device rd;
    const fs::path tmp =
        file.string() + ".tmp." + std::to_string(::getpid()) + "." + std::to_string(rd());
    const auto bytes = static_cast<const ServedMap&>(*built).cache_bytes();
    {
        std::ofstream out(tmp, std::ios::binary);
        out.write(reinterpret_cast<const char*>(bytes.data()),
                  static_cast<std::streamsize>(bytes.size()));
        if (!out) {
            log("cache: cannot write " + tmp.string() + "; map " + name + " served from memory");
            fs::remove(tmp, ec);
            return built;
        }
    }
    fs::rename(tmp, file, ec);
    if (ec) fs::remove(tmp, ec);
    return built;
}

const proto::TileContent* ServedMap::tile(const geo::TileKey& key) const {
    const auto it = m_tiles.find(key);
    return it == m_tiles.end() ? nullptr : &it->second;
}

LevelGrid<2> ServedMap::level_grid() const {
    LevelGrid<2> grid;
    for (int z = 0; z < zooms(); ++z) {
        grid.counts.push_back({std::int64_t{1} << z, std::int64_t{1} << z});
        grid.block_side.push_back(double(std::int64_t{1} << (zooms() - 1 - z)));
    }
    return grid;
}

FoveaPoint<2> ServedMap::fovea_point(const geo::LonLat& q) const {
    const double tiles = double(std::int64_t{1} << (zooms() - 1));
    return {(q.lon - m_opened.west) / m_opened.side_deg * tiles,
            (q.lat - m_opened.south) / m_opened.side_deg * tiles};
}

}  // namespace fovea::server
