// Map payloads: topology and tile blocks round trip; bad blocks are refused with a reason.

#include <gtest/gtest.h>

#include "proto/map_codec.hpp"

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

}  // namespace
}  // namespace fovea::proto
