#include "proto/map_codec.hpp"

#include <algorithm>

#include "proto/byte_io.hpp"
#include "proto/node_codec.hpp"
#include "proto/payload_reader.hpp"

namespace fovea::proto {

using common::geo::ArcRef;
using common::geo::Feature;
using common::geo::GridPoint;

namespace {

std::uint64_t zigzag64(std::int64_t v) { return (std::uint64_t(v) << 1) ^ std::uint64_t(v >> 63); }

// Moves a coordinate in [0, extent) by a zigzag-coded step; false when the result would leave
// the grid. The step is judged against the room on each side, so no sum can overflow.
bool step_in_grid(std::uint64_t from, std::uint64_t zigzag, std::uint64_t extent,
                  std::uint64_t& to) {
    const std::uint64_t magnitude = (zigzag >> 1) + (zigzag & 1);  // |step|, no overflow
    if (zigzag & 1) {
        if (magnitude > from) return false;
        to = from - magnitude;
    } else {
        if (magnitude >= extent - from) return false;
        to = from + magnitude;
    }
    return true;
}

void put_text(std::vector<std::uint8_t>& out, const std::string& s) {
    append_varint(out, s.size());
    out.insert(out.end(), s.begin(), s.end());
}

void put_refs(std::vector<std::uint8_t>& out, const std::vector<ArcRef>& refs) {
    append_varint(out, refs.size());
    for (const auto& r : refs) append_varint(out, (std::uint64_t(r.arc) << 1) | (r.reversed ? 1 : 0));
}

// A block's reader: the shared field reader plus a budget of parts (properties, polygons,
// rings, lines, arc references) shared by the whole block, so that many small counts cannot
// add up to more than the limit either.
class BlockReader : public FieldReader {
  public:
    BlockReader(std::span<const std::uint8_t> bytes, const char* block, std::string* why)
        : FieldReader(bytes, block, why, Naming::part_and_byte) {}

    // A count of parts, charged to the block's budget before anything is sized by it.
    bool parts(std::uint64_t& n, const char* field, std::uint64_t min_bytes = 1) {
        if (!count(field, n, min_bytes)) return false;
        if (n > max_map_parts - m_parts) {
            return fail(field, std::to_string(n) + " more parts after " +
                                   std::to_string(m_parts) + " is over the limit of " +
                                   std::to_string(max_map_parts));
        }
        m_parts += n;
        return true;
    }
    bool text(std::string& s, const char* field, std::uint64_t limit = max_map_text_bytes) {
        std::uint64_t n = 0;
        std::span<const std::uint8_t> b;
        if (!count(field, n, 1, limit) || !take(field, static_cast<std::size_t>(n), b)) {
            return false;
        }
        s.assign(b.begin(), b.end());
        return true;
    }
    bool refs(std::vector<ArcRef>& out, std::size_t arcs, const char* field) {
        std::uint64_t n = 0;
        if (!parts(n, field)) return false;
        out.resize(static_cast<std::size_t>(n));
        for (auto& r : out) {
            std::uint64_t v = 0;
            if (!varint(field, v)) return false;
            if ((v >> 1) >= arcs) {
                return fail(field, "arc " + std::to_string(v >> 1) + " out of range (" +
                                       std::to_string(arcs) + " arcs)");
            }
            r = {static_cast<std::uint32_t>(v >> 1), (v & 1) != 0};
        }
        return true;
    }

  private:
    std::uint64_t m_parts = 0;
};

}  // namespace

std::vector<std::uint8_t> encode_map_topology(const MapTopology& t, int zstd_level) {
    std::vector<std::uint8_t> raw;
    append_varint(raw, t.layers.size());
    for (const auto& l : t.layers) put_text(raw, l);
    append_varint(raw, t.arc_points.size());
    for (auto n : t.arc_points) append_varint(raw, n);
    append_varint(raw, t.features.size());
    for (const Feature& f : t.features) {
        const auto layer = std::find(t.layers.begin(), t.layers.end(), f.layer) - t.layers.begin();
        append_varint(raw, static_cast<std::uint64_t>(layer));
        put_text(raw, f.id);
        append_varint(raw, f.properties.size());
        for (const auto& [k, v] : f.properties) {
            put_text(raw, k);
            put_text(raw, v);
        }
        append_varint(raw, f.polygons.size());
        for (const auto& p : f.polygons) {
            append_varint(raw, p.rings.size());
            for (const auto& r : p.rings) put_refs(raw, r.arcs);
        }
        append_varint(raw, f.lines.size());
        for (const auto& l : f.lines) put_refs(raw, l);
    }
    return zstd_compress(raw, zstd_level);
}

DecodeStatus decode_map_topology(std::span<const std::uint8_t> payload, MapTopology& out,
                                 std::string* why) {
    std::vector<std::uint8_t> raw;
    std::string zwhy;
    const DecodeStatus z = zstd_decompress(payload, max_map_block_bytes, raw, &zwhy);
    if (z != DecodeStatus::ok) {
        if (why) *why = "MapOpened.topology: " + zwhy;
        return z;
    }
    BlockReader r(raw, "MapOpened.topology", why);
    MapTopology t;
    auto fail = [] { return DecodeStatus::malformed; };
    std::uint64_t n = 0;
    if (!r.count("layers", n, 1, max_map_layers)) return fail();
    t.layers.resize(static_cast<std::size_t>(n));
    for (auto& l : t.layers)
        if (!r.text(l, "layer name", max_layer_name_bytes)) return fail();
    // Each arc has at least 2 points, so the point limit bounds the arc count before the
    // counts are stored; their sum is checked as it grows, with no add that could wrap.
    if (!r.count("arcs", n, 1, max_map_points / 2)) return fail();
    t.arc_points.resize(static_cast<std::size_t>(n));
    std::uint64_t points = 0;
    for (auto& a : t.arc_points) {
        std::uint64_t v = 0;
        if (!r.varint("arc points", v)) return fail();
        if (v < 2 || v > max_arc_points) {
            r.fail("arc points", std::to_string(v) + " is not in 2..2^30");
            return fail();
        }
        if (v > max_map_points - points) {
            r.fail("arc points", std::to_string(v) + " more after " + std::to_string(points) +
                   " is over the map's limit of " + std::to_string(max_map_points) + " points");
            return fail();
        }
        points += v;
        a = static_cast<std::uint32_t>(v);
    }
    if (!r.count("features", n, 5, max_map_features)) return fail();
    t.features.resize(static_cast<std::size_t>(n));
    for (auto& f : t.features) {
        std::uint64_t layer = 0;
        if (!r.varint("feature layer", layer)) return fail();
        if (layer >= t.layers.size()) {
            r.fail("", "feature layer " + std::to_string(layer) + " out of range");
            return fail();
        }
        f.layer = t.layers[static_cast<std::size_t>(layer)];
        if (!r.text(f.id, "feature id")) return fail();
        std::uint64_t props = 0;
        if (!r.parts(props, "properties", 2)) return fail();
        for (std::uint64_t i = 0; i < props; ++i) {
            std::string k, v;
            if (!r.text(k, "property key") || !r.text(v, "property value")) return fail();
            f.properties[k] = v;
        }
        std::uint64_t polygons = 0;
        if (!r.parts(polygons, "polygons")) return fail();
        f.polygons.resize(static_cast<std::size_t>(polygons));
        for (auto& p : f.polygons) {
            std::uint64_t rings = 0;
            if (!r.parts(rings, "rings")) return fail();
            p.rings.resize(static_cast<std::size_t>(rings));
            for (auto& ring : p.rings)
                if (!r.refs(ring.arcs, t.arc_points.size(), "ring")) return fail();
        }
        std::uint64_t lines = 0;
        if (!r.parts(lines, "lines")) return fail();
        f.lines.resize(static_cast<std::size_t>(lines));
        for (auto& l : f.lines)
            if (!r.refs(l, t.arc_points.size(), "line")) return fail();
    }
    if (!r.finish()) return fail();
    out = std::move(t);
    return DecodeStatus::ok;
}

std::vector<std::uint8_t> encode_tiles(std::span<const TileContent> tiles, int zstd_level) {
    std::vector<std::uint8_t> raw;
    for (const auto& tile : tiles) {
        raw.push_back(static_cast<std::uint8_t>(tile.key.zoom));
        append_varint(raw, static_cast<std::uint64_t>(tile.key.x));
        append_varint(raw, static_cast<std::uint64_t>(tile.key.y));
        append_varint(raw, tile.runs.size());
        for (const auto& run : tile.runs) {
            append_varint(raw, run.arc);
            append_varint(raw, run.vertices.size());
            std::int64_t index = -1, x = 0, y = 0;
            for (std::size_t i = 0; i < run.vertices.size(); ++i) {
                append_varint(raw, static_cast<std::uint64_t>(run.vertices[i] - index));
                append_varint(raw, zigzag64(run.points[i].x - x));
                append_varint(raw, zigzag64(run.points[i].y - y));
                index = run.vertices[i];
                x = run.points[i].x;
                y = run.points[i].y;
            }
        }
    }
    return zstd_compress(raw, zstd_level);
}

DecodeStatus decode_tiles(std::span<const std::uint8_t> payload, std::uint32_t expected_count,
                          const MapTopology& topology, int zooms, std::int64_t extent_units,
                          std::vector<TileContent>& out, std::string* why) {
    if (expected_count > max_batch_tiles) {
        if (why) {
            *why = "TileBatch.tile_count: " + std::to_string(expected_count) + " is over the " +
                   std::to_string(max_batch_tiles) + " limit";
        }
        return DecodeStatus::too_large;
    }
    if (zooms < 1 || zooms > 16 || extent_units < 1) {
        if (why)
            *why = "TileBatch: the map's frame is not set (zooms " + std::to_string(zooms) + ")";
        return DecodeStatus::malformed;
    }
    std::vector<std::uint8_t> raw;
    std::string zwhy;
    const DecodeStatus z = zstd_decompress(payload, max_tile_block_bytes, raw, &zwhy);
    if (z != DecodeStatus::ok) {
        if (why) *why = "TileBatch.payload: " + zwhy;
        return z;
    }
    BlockReader r(raw, "TileBatch.payload", why);
    auto fail = [] { return DecodeStatus::malformed; };
    // A tile takes at least 4 bytes (zoom, x, y, run count): refuse a count the block cannot
    // hold before the tiles are allocated.
    if (std::uint64_t{expected_count} > raw.size() / 4) {
        r.fail("", "tile_count " + std::to_string(expected_count) + " tiles cannot fit in " +
               std::to_string(raw.size()) + " bytes");
        return fail();
    }
    const auto extent = static_cast<std::uint64_t>(extent_units);
    std::vector<TileContent> tiles(expected_count);
    for (auto& tile : tiles) {
        std::uint64_t zoom = 0, x = 0, y = 0, runs = 0;
        // The zoom is one byte: read it as a varint below 128, which is the same byte.
        if (!r.varint("tile zoom", zoom) || !r.varint("tile x", x) || !r.varint("tile y", y)) {
            return fail();
        }
        if (zoom >= std::uint64_t(zooms) || x >= (1ull << zoom) || y >= (1ull << zoom)) {
            r.fail("", "tile (" + std::to_string(zoom) + "; " + std::to_string(x) + "," +
                   std::to_string(y) + ") is outside the pyramid");
            return fail();
        }
        tile.key = {int(zoom), std::int64_t(x), std::int64_t(y)};
        // A run takes at least 5 bytes: arc, count and one vertex's three varints.
        if (!r.count("runs", runs, 5)) return fail();
        tile.runs.resize(static_cast<std::size_t>(runs));
        for (auto& run : tile.runs) {
            std::uint64_t arc = 0, n = 0;
            if (!r.varint("run arc", arc)) return fail();
            if (arc >= topology.arc_points.size()) {
                r.fail("", "run arc " + std::to_string(arc) + " out of range");
                return fail();
            }
            run.arc = static_cast<std::uint32_t>(arc);
            const std::uint64_t points = topology.arc_points[run.arc];
            if (!r.count("run vertices", n, 3, points)) return fail();
            if (n == 0) {
                r.fail("", "run vertices of arc " + std::to_string(arc) + ": an empty run");
                return fail();
            }
            run.vertices.resize(static_cast<std::size_t>(n));
            run.points.resize(static_cast<std::size_t>(n));
            // `next` is the lowest index the next vertex may have (the first delta counts
            // from −1); everything is unsigned and compared before it is added, so a delta
            // near 2^64 cannot wrap round to an index inside the arc.
            std::uint64_t next = 0, px = 0, py = 0;
            for (std::size_t i = 0; i < n; ++i) {
                std::uint64_t di = 0, dx = 0, dy = 0;
                if (!r.varint("vertex", di) || !r.varint("vertex x", dx) ||
                    !r.varint("vertex y", dy)) {
                    return fail();
                }
                if (di == 0 || di - 1 >= points - next) {
                    r.fail("", "vertex index delta " + std::to_string(di) + " of arc " +
                           std::to_string(arc) + " is out of order or range (the arc has " +
                           std::to_string(points) + " points)");
                    return fail();
                }
                const std::uint64_t index = next + (di - 1);
                next = index + 1;
                if (!step_in_grid(px, dx, extent, px) || !step_in_grid(py, dy, extent, py)) {
                    r.fail("", "vertex " + std::to_string(index) + " of arc " + std::to_string(arc) +
                           " is outside the grid");
                    return fail();
                }
                run.vertices[i] = static_cast<std::uint32_t>(index);
                run.points[i] = {static_cast<std::int64_t>(px), static_cast<std::int64_t>(py)};
            }
        }
    }
    if (!r.finish()) return fail();
    out = std::move(tiles);
    return DecodeStatus::ok;
}

}  // namespace fovea::proto
