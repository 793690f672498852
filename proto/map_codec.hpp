#pragma once
// Map payloads (PROTOCOL.md §4.4–4.5): the topology a MapOpened carries and the vertex runs
// of a TileBatch, varint-coded and then zstd-compressed. Bytes only, no I/O.

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "common/geo/map_data.hpp"
#include "common/geo/tile_pyramid.hpp"
#include "proto/wire.hpp"

namespace fovea::proto {

/// What a client must know of a map before its tiles: layers, how many vertices each arc has,
/// and the features (with rings and lines as arc references; no coordinates).
struct MapTopology {
    std::vector<std::string> layers;
    std::vector<std::uint32_t> arc_points;
    std::vector<common::geo::Feature> features;
};

/// One tile's content: for some arcs, the vertices it adds (indices ascending) and where they are.
struct TileContent {
    common::geo::TileKey key;
    struct Run {
        std::uint32_t arc = 0;
        std::vector<std::uint32_t> vertices;
        std::vector<common::geo::GridPoint> points;
    };
    std::vector<Run> runs;
};

/// Most bytes a decoded topology or tile block may hold (checked before allocating).
constexpr std::size_t max_map_block_bytes = std::size_t{64} << 20;

std::vector<std::uint8_t> encode_map_topology(const MapTopology& topology, int zstd_level = 3);
/// Decodes and checks a topology: every arc reference in range, counts bounded by the bytes.
DecodeStatus decode_map_topology(std::span<const std::uint8_t> payload, MapTopology& out,
                                 std::string* why = nullptr);

std::vector<std::uint8_t> encode_tiles(std::span<const TileContent> tiles, int zstd_level = 3);
/// Decodes exactly `expected_count` tiles and checks each against the pyramid's frame: zoom
/// below `zooms`, tile inside its zoom, arcs and vertex indices inside the topology, indices
/// ascending, points inside the grid.
DecodeStatus decode_tiles(std::span<const std::uint8_t> payload, std::uint32_t expected_count,
                          const MapTopology& topology, int zooms, std::int64_t extent_units,
                          std::vector<TileContent>& out, std::string* why = nullptr);

}  // namespace fovea::proto
