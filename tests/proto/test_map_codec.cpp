// Map payloads: topology and tile blocks round trip; bad blocks are refused with a reason.

#include <gtest/gtest.h>

#include <array>
#include <limits>

#include "proto/map_codec.hpp"
#include "proto/node_codec.hpp"
#include "tests/support/hand_bytes.hpp"

namespace fovea::proto {
namespace {

MapTopology sample_topology() {
    MapTopology t;
    t.layers = {"counties", "states"};
    t.arc_points = {5, 2, 3};
    common::geo::Feature f;
    f.layer = "counties";
    f.id = "09003";
    f.properties = {{"name", "Hartford"}};
    f.polygons = {{{{{{0, false}, {1, true}}}}}};
    common::geo::Feature g;
    g.layer = "states";
    g.id = "09";
    g.lines = {{{2, false}}};
    t.features = {f, g};
    return t;
}

TEST(MapCodec, TopologyRoundTrips) {
    const MapTopology t = sample_topology();
    MapTopology back;
    std::string why;
    ASSERT_EQ(decode_map_topology(encode_map_topology(t), back, &why), DecodeStatus::ok) << why;
    EXPECT_EQ(back.layers, t.layers);
    EXPECT_EQ(back.arc_points, t.arc_points);
    ASSERT_EQ(back.features.size(), 2u);
    EXPECT_EQ(back.features[0].id, "09003");
    EXPECT_EQ(back.features[0].properties.at("name"), "Hartford");
    EXPECT_EQ(back.features[0].polygons[0].rings[0].arcs[1].arc, 1u);
    EXPECT_TRUE(back.features[0].polygons[0].rings[0].arcs[1].reversed);
    EXPECT_EQ(back.features[1].lines[0][0].arc, 2u);
}

TEST(MapCodec, TilesRoundTrip) {
    const MapTopology t = sample_topology();
    TileContent a{{2, 1, 3}, {{0, {0, 3, 4}, {{10, 20}, {11, 19}, {400, 5}}}}};
    TileContent b{{0, 0, 0}, {{2, {1}, {{7, 7}}}, {1, {0, 1}, {{0, 0}, {1023, 1023}}}}};
    const std::vector<TileContent> tiles{a, b};
    std::vector<TileContent> back;
    std::string why;
    ASSERT_EQ(decode_tiles(encode_tiles(tiles), 2, t, 4, 1024, back, &why), DecodeStatus::ok)
        << why;
    ASSERT_EQ(back.size(), 2u);
    EXPECT_EQ(back[0].key, a.key);
    EXPECT_EQ(back[0].runs[0].vertices, a.runs[0].vertices);
    EXPECT_EQ(back[0].runs[0].points, a.runs[0].points);
    EXPECT_EQ(back[1].runs[1].points, b.runs[1].points);
}

TEST(MapCodec, RefusesBadTilesWithAReason) {
    const MapTopology t = sample_topology();
    auto refuse = [&](const TileContent& tile, int zooms, std::int64_t extent,
                      const std::string& expected) {
        std::vector<TileContent> back;
        std::string why;
        EXPECT_EQ(decode_tiles(encode_tiles(std::vector{tile}), 1, t, zooms, extent, back, &why),
                  DecodeStatus::malformed);
        EXPECT_NE(why.find(expected), std::string::npos) << why;
    };
    refuse({{5, 0, 0}, {}}, 4, 1024, "outside the pyramid");
    refuse({{1, 2, 0}, {}}, 4, 1024, "outside the pyramid");
    refuse({{1, 0, 0}, {{7, {0}, {{1, 1}}}}}, 4, 1024, "run arc 7 out of range");
    refuse({{1, 0, 0}, {{1, {2}, {{1, 1}}}}}, 4, 1024, "out of order or range");
    refuse({{1, 0, 0}, {{0, {1}, {{5000, 1}}}}}, 4, 1024, "outside the grid");
    std::vector<TileContent> back;
    std::string why;
    EXPECT_EQ(decode_tiles(encode_tiles(std::vector<TileContent>{}), 1, t, 4, 1024, back, &why),
              DecodeStatus::malformed)
        << "a count larger than the block";
    const std::vector<std::uint8_t> garbage{1, 2, 3, 4, 5};
    EXPECT_NE(decode_tiles(garbage, 1, t, 4, 1024, back, &why), DecodeStatus::ok);
}

TEST(MapCodec, RefusesATopologyWithAnArcOutOfRange) {
    MapTopology t = sample_topology();
    t.features[0].polygons[0].rings[0].arcs[0].arc = 9;
    MapTopology back;
    std::string why;
    EXPECT_EQ(decode_map_topology(encode_map_topology(t), back, &why), DecodeStatus::malformed);
    EXPECT_NE(why.find("arc 9 out of range"), std::string::npos) << why;
}

// ---------------------------------------------------------------------------------------------
// Hostile blocks, written by hand from PROTOCOL.md §4.4–4.5 (only the zstd container comes from
// the library), so they can hold what encode_tiles never writes.

using test::HandBytes;
using test::zigzag;

constexpr std::uint64_t u64_max = std::numeric_limits<std::uint64_t>::max();

/// One arc of `points` vertices, no layers, no features.
MapTopology one_arc(std::uint32_t points) {
    MapTopology t;
    t.arc_points = {points};
    return t;
}

/// A tile block of one tile (0; 0, 0) with one run on arc 0 of the given (delta, Δx, Δy).
std::vector<std::uint8_t> one_run(const std::vector<std::array<std::uint64_t, 3>>& triples,
                                  std::uint64_t count_override = 0) {
    HandBytes b;
    b.u8(0).varint(0).varint(0).varint(1);  // zoom 0, x 0, y 0, one run
    b.varint(0).varint(count_override ? count_override : triples.size());
    for (const auto& [d, x, y] : triples) b.varint(d).varint(x).varint(y);
    return zstd_compress(b.data(), 1);
}

std::string refuse_tiles(const std::vector<std::uint8_t>& block, const MapTopology& t,
                         std::uint32_t count = 1, std::int64_t extent = 1024) {
    std::vector<TileContent> back;
    std::string why;
    EXPECT_NE(decode_tiles(block, count, t, 4, extent, back, &why), DecodeStatus::ok);
    EXPECT_TRUE(back.empty()) << "nothing handed out on a failure";
    return why;
}

TEST(MapCodecHostile, RefusesAVertexDeltaOfTwoToThe64MinusOne) {
    // Signed, −1 + (2^64 − 1) was −2 and passed "below the arc's count"; the store then wrote
    // at index 2^32 − 2.
    const std::string why = refuse_tiles(one_run({{1, 0, 0}, {u64_max, 0, 0}}), one_arc(5));
    EXPECT_NE(why.find("TileBatch.payload"), std::string::npos) << why;
    EXPECT_NE(why.find("vertex index delta 18446744073709551615"), std::string::npos) << why;
}

TEST(MapCodecHostile, RefusesADeltaChosenToWrapOntoAnIndexOfTheAttackersChoice) {
    // M − 2^32 + 1 (mod 2^64) made a 32-bit index of M, one past the arc, or any T for
    // T − 2^32 + 1: each must be refused as past the arc, from the first vertex on.
    const std::uint64_t m = 5;
    for (std::uint64_t target : {m, m + 1000, std::uint64_t{0xfffffff0}}) {
        const std::uint64_t delta = target - (std::uint64_t{1} << 32) + 1;
        EXPECT_NE(refuse_tiles(one_run({{delta, 0, 0}}), one_arc(m)).find("out of order or range"),
                  std::string::npos);
        EXPECT_NE(refuse_tiles(one_run({{1, 0, 0}, {delta, 0, 0}}), one_arc(m))
                      .find("out of order or range"),
                  std::string::npos);
    }
    // The last index is in range; one more is not.
    std::vector<TileContent> back;
    EXPECT_EQ(decode_tiles(one_run({{5, 0, 0}}), 1, one_arc(5), 4, 1024, back), DecodeStatus::ok);
    EXPECT_EQ(back[0].runs[0].vertices[0], 4u);
    refuse_tiles(one_run({{6, 0, 0}}), one_arc(5));
    refuse_tiles(one_run({{0, 0, 0}}), one_arc(5));  // the first delta counts from −1
}

TEST(MapCodecHostile, RefusesStepsThatWouldOverflowOrLeaveTheGrid) {
    for (std::uint64_t step : {u64_max, u64_max - 1, zigzag(1024), zigzag(-1)}) {
        const std::string why = refuse_tiles(one_run({{1, step, 0}}), one_arc(5));
        EXPECT_NE(why.find("outside the grid"), std::string::npos) << step << ": " << why;
        refuse_tiles(one_run({{1, 0, step}}), one_arc(5));
    }
    // Out and back again is still out: every vertex is judged, not just the last.
    refuse_tiles(one_run({{1, zigzag(1023), 0}, {1, zigzag(1), 0}}), one_arc(5));
    std::vector<TileContent> back;
    EXPECT_EQ(decode_tiles(one_run({{1, zigzag(1023), zigzag(1023)}, {1, zigzag(-1023), 0}}), 1,
                           one_arc(5), 4, 1024, back),
              DecodeStatus::ok);
    EXPECT_EQ(back[0].runs[0].points[1], (common::geo::GridPoint{0, 1023}));
}

TEST(MapCodecHostile, RefusesHugeCountsBeforeSizingAnything) {
    // A run claiming more vertices than its arc has, or than the block could hold.
    EXPECT_NE(refuse_tiles(one_run({{1, 0, 0}}, std::uint64_t{1} << 40), one_arc(5))
                  .find("run vertices: 1099511627776 is over the limit of 5"),
              std::string::npos);
    EXPECT_NE(refuse_tiles(one_run({{1, 0, 0}}, 4), one_arc(1u << 30)).find("more than the rest"),
              std::string::npos);
    HandBytes empty;  // an empty run, then a real one
    empty.u8(0).varint(0).varint(0).varint(2).varint(0).varint(0);
    empty.varint(0).varint(2).varint(1).varint(0).varint(0).varint(1).varint(0).varint(0);
    EXPECT_NE(refuse_tiles(zstd_compress(empty.data(), 1), one_arc(5)).find("an empty run"),
              std::string::npos);
    // A tile claiming 2^62 runs.
    HandBytes runs;
    runs.u8(0).varint(0).varint(0).varint(std::uint64_t{1} << 62);
    EXPECT_NE(refuse_tiles(zstd_compress(runs.data(), 1), one_arc(5)).find("runs:"),
              std::string::npos);
    // A tile count the block cannot hold, and one over the batch limit.
    EXPECT_NE(refuse_tiles(one_run({{1, 0, 0}}), one_arc(5), 4000).find("cannot fit"),
              std::string::npos);
    std::vector<TileContent> back;
    std::string why;
    EXPECT_EQ(decode_tiles(one_run({{1, 0, 0}}), 0xffffffffu, one_arc(5), 4, 1024, back, &why),
              DecodeStatus::too_large);
    EXPECT_NE(why.find("tile_count: 4294967295"), std::string::npos) << why;
}

TEST(MapCodecHostile, RefusesTruncatedBlocks) {
    HandBytes b;
    b.u8(0).varint(0).varint(0).varint(1).varint(0).varint(2).varint(1).varint(0).varint(0);
    b.varint(1).varint(0).u8(0x80);  // the last varint cut off
    EXPECT_NE(refuse_tiles(zstd_compress(b.data(), 1), one_arc(5)).find("truncated varint"),
              std::string::npos);
    const auto whole = one_run({{1, 0, 0}});
    refuse_tiles(std::vector<std::uint8_t>(whole.begin(), whole.end() - 1), one_arc(5));
}

std::string refuse_topology(const HandBytes& raw) {
    MapTopology back;
    std::string why;
    EXPECT_EQ(decode_map_topology(zstd_compress(raw.data(), 1), back, &why),
              DecodeStatus::malformed);
    EXPECT_NE(why.find("MapOpened.topology"), std::string::npos) << why;
    return why;
}

TEST(MapCodecHostile, RefusesATopologyOverTheMapPointLimit) {
    // The 2^30-point arc that made a client ask for 24 GiB: allowed for one arc by §4.4, but
    // over the map's total of §7.1.
    HandBytes one;
    one.varint(0).varint(1).varint(std::uint64_t{1} << 30).varint(0);
    EXPECT_NE(refuse_topology(one).find("arc points: 1073741824 more after 0 is over the map's "
                                        "limit of 16777216 points"),
              std::string::npos);
    // Counts that pass one by one but whose sum is over: refused at the arc that crosses.
    HandBytes sum;
    sum.varint(0).varint(2).varint(max_map_points - 1).varint(2).varint(0);
    EXPECT_NE(refuse_topology(sum).find("2 more after 16777215"), std::string::npos);
    // Exactly at the limit is fine.
    HandBytes at;
    at.varint(0).varint(2).varint(max_map_points - 2).varint(2).varint(0);
    MapTopology back;
    EXPECT_EQ(decode_map_topology(zstd_compress(at.data(), 1), back), DecodeStatus::ok);
    // Per arc: 2..2^30.
    HandBytes big;
    big.varint(0).varint(1).varint(u64_max).varint(0);
    EXPECT_NE(refuse_topology(big).find("18446744073709551615 is not in 2..2^30"),
              std::string::npos);
}

TEST(MapCodecHostile, RefusesTopologyCountsOverTheirLimits) {
    HandBytes arcs;
    arcs.varint(0).varint(std::uint64_t{1} << 40);
    EXPECT_NE(refuse_topology(arcs).find("arcs: 1099511627776 is over the limit"),
              std::string::npos);
    HandBytes layers;
    layers.varint(max_map_layers + 1);
    EXPECT_NE(refuse_topology(layers).find("layers: 257"), std::string::npos);
    HandBytes name;
    name.varint(1).text(std::string(max_layer_name_bytes + 1, 'x'));
    EXPECT_NE(refuse_topology(name).find("layer name: 257"), std::string::npos);
    HandBytes features;
    features.varint(0).varint(0).varint(max_map_features + 1);
    EXPECT_NE(refuse_topology(features).find("features: 262145 is over the limit"),
              std::string::npos);
    // Parts: a feature whose polygon count alone exceeds the budget (zstd makes 2^22 + 1 empty
    // polygons a few bytes on the wire; decoded they would be 2^22 vectors).
    HandBytes parts;
    parts.varint(1).text("l").varint(2).varint(2).varint(2);  // layer, arcs
    parts.varint(1).varint(0).text("id").varint(0);           // feature, no properties
    parts.varint(max_map_parts + 1);
    for (std::uint64_t i = 0; i <= max_map_parts; ++i) parts.u8(0);
    parts.varint(0);
    EXPECT_NE(refuse_topology(parts).find("polygons: 4194305 more parts after 0 is over the limit"),
              std::string::npos);
}

}  // namespace
}  // namespace fovea::proto
