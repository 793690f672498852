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
/// Most vertices a map may have, all arcs together (PROTOCOL.md §7.1): a client sizes its
/// vertex store by the arcs' counts, so their sum is what a hostile MapOpened would inflate.
constexpr std::uint64_t max_map_points = std::uint64_t{1} << 24;
/// Most vertices one arc may have (PROTOCOL.md §4.4).
constexpr std::uint64_t max_arc_points = std::uint64_t{1} << 30;
/// Most layers of a map, and most bytes of a layer's name: every feature holds a copy of its
/// layer's name, so a long one would be multiplied by the feature count.
constexpr std::uint64_t max_map_layers = 256;
constexpr std::uint64_t max_layer_name_bytes = 256;
/// Most bytes of any other text of a topology (feature ids, property keys and values).
constexpr std::uint64_t max_map_text_bytes = 4096;
/// Most features a map may have (PROTOCOL.md §7.1).
constexpr std::uint64_t max_map_features = std::uint64_t{1} << 18;
/// Most properties, polygons, rings, lines and arc references of all features together
/// (PROTOCOL.md §7.1): each costs a container or a node in memory, many times the one or two
/// bytes it takes encoded.
constexpr std::uint64_t max_map_parts = std::uint64_t{1} << 22;
/// Most bytes a decoded tile block may hold: one TileBatch is at most one frame of 16 MiB, and
/// its tiles' runs and vertices are sized by what this many bytes can name.
constexpr std::size_t max_tile_block_bytes = std::size_t{16} << 20;

std::vector<std::uint8_t> encode_map_topology(const MapTopology& topology, int zstd_level = 3);
/// Decodes and checks a topology: every arc reference in range, counts bounded by the bytes
/// and by the limits above (Σ arc_points <= max_map_points) before anything is sized by them.
DecodeStatus decode_map_topology(std::span<const std::uint8_t> payload, MapTopology& out,
                                 std::string* why = nullptr);

std::vector<std::uint8_t> encode_tiles(std::span<const TileContent> tiles, int zstd_level = 3);
/// Decodes exactly `expected_count` tiles and checks each against the pyramid's frame: zoom
/// below `zooms`, tile inside its zoom, arcs and vertex indices inside the topology, indices
/// ascending, points inside the grid. All index arithmetic is unsigned and checked, so no
/// delta (2^64 − 1 included) can wrap an index back into range.
DecodeStatus decode_tiles(std::span<const std::uint8_t> payload, std::uint32_t expected_count,
                          const MapTopology& topology, int zooms, std::int64_t extent_units,
                          std::vector<TileContent>& out, std::string* why = nullptr);

}  // namespace fovea::proto
