// Maps over loopback (issue 5): a real fovea-server streams us-atlas tiles in foveal order; the
// client holds exactly what the pyramid has, without repeats, across a fovea move.

#include <gtest/gtest.h>

#include "client/map/map_store.hpp"
#include "common/geo/tile_pyramid.hpp"
#include "tests/integration/stream_helpers.hpp"
#include "tests/support/server_process.hpp"

namespace fovea::test {
namespace {

namespace fs = std::filesystem;

proto::Open open_map(const std::string& name, double lon, double lat) {
    proto::Open o;
    o.dataset = name;
    o.fovea = {proto::FoveaKind::lon_lat, {lon, lat, 0}};
    return o;
}

TEST(MapStreaming, TheStreamHoldsExactlyThePyramidAndAFoveaMoveRepeatsNothing) {
    TempDir data;
    fs::create_symlink(require_dataset("counties-10m.json"), data / "counties-10m.json");
    ServerProcess server(FOVEA_SERVER_PATH, {"--data", data.path().string()});
    const auto pyramid = common::geo::TilePyramid::build(
        common::geo::read_map(require_dataset("counties-10m.json")));

    auto c = connect_and_hello(server.port());
    expect_message<proto::Welcome>(*c);
    c->send(proto::ListDatasets{});
    const auto list = expect_message<proto::DatasetList>(*c);
    ASSERT_EQ(list.datasets.size(), 1u);
    EXPECT_EQ(list.datasets[0].kind, proto::DatasetKind::map);
    EXPECT_EQ(list.datasets[0].map.features, 3231u + 56 + 1) << "its features";

    c->send(open_map("counties-10m", -72.6851, 41.7637));  // Hartford, Connecticut
    client::map::MapStore store;
    store.open(expect_message<proto::MapOpened>(*c));
    EXPECT_EQ(store.topology().features.size(), 3288u);
    std::size_t batches = 0;
    std::uint32_t first_zoom = 99;
    while (true) {
        proto::Message m = c->receive(30s);
        if (std::holds_alternative<proto::Done>(m)) break;
        const auto& batch = std::get<proto::TileBatch>(m);
        if (batches == 0) {
            std::vector<proto::TileContent> tiles;
            ASSERT_EQ(proto::decode_tiles(batch.payload, batch.tile_count, store.topology(),
                                          pyramid.zooms(), pyramid.extent_units(), tiles),
                      proto::DecodeStatus::ok);
            first_zoom = tiles.front().key.zoom;
        }
        store.apply(batch);  // throws on a vertex received twice
        if (++batches == 2) {
            c->send(proto::SetFovea{{proto::FoveaKind::lon_lat, {-122.4, 37.8, 0}}});
        }
    }
    EXPECT_EQ(first_zoom, 0u) << "coarse zooms first";
    EXPECT_EQ(store.tiles(), pyramid.tiles().size());
    std::size_t vertices = 0;
    for (const auto& a : pyramid.arcs()) vertices += a.size();
    EXPECT_EQ(store.vertices_held(), vertices);
    // The assembled arcs are the pyramid's own, point for point.
    const auto held = store.assemble();
    ASSERT_EQ(held.arcs.size(), pyramid.arcs().size());
    for (std::size_t a = 0; a < held.arcs.size(); ++a) {
        ASSERT_EQ(held.arcs[a].size(), pyramid.arcs()[a].size()) << a;
        for (std::size_t v = 0; v < held.arcs[a].size(); ++v) {
            ASSERT_EQ(pyramid.quantise(held.arcs[a][v]), pyramid.arcs()[a][v]) << a << "/" << v;
        }
    }
}

TEST(MapStreaming, AVolumeFoveaOnAMapIsRefused) {
    TempDir data;
    fs::create_symlink(require_dataset("states-10m.json"), data / "states-10m.json");
    ServerProcess server(FOVEA_SERVER_PATH, {"--data", data.path().string()});
    auto c = connect_and_hello(server.port());
    expect_message<proto::Welcome>(*c);
    c->send(open_request("states-10m", {1, 2, 3}));
    const proto::Message m = c->receive(10s);
    ASSERT_TRUE(std::holds_alternative<proto::Error>(m));
    EXPECT_EQ(std::get<proto::Error>(m).code, proto::ErrorCode::bad_fovea);
}

}  // namespace
}  // namespace fovea::test
