// A hostile server (issue 10): a real TCP listener in the test speaks the handshake of
// PROTOCOL.md §3 with bytes written by hand, then sends what the encoders never would. The real
// fovea-client must exit non-zero with a message that names the field, never by a signal.
// Beside it, whole-world and antimeridian-crossing maps from a real fovea-server stream and draw.

#include <gtest/gtest.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>

#include "proto/node_codec.hpp"
#include "tests/support/fake_server.hpp"
#include "tests/support/hand_bytes.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

namespace fs = std::filesystem;

/// MapOpened (§3.12) around a hand-written raw topology.
std::vector<std::uint8_t> map_opened(const HandBytes& raw_topology, double side_deg = 10) {
    const auto topology = proto::zstd_compress(raw_topology.data(), 1);
    HandBytes m;
    m.f64(-5).f64(-5).f64(side_deg).u8(4).u32(256).u32(16);
    m.u32(static_cast<std::uint32_t>(topology.size())).bytes(topology);
    return hand_frame(14, m.data());
}

/// One layer, one 5-point arc, one feature with that arc as its line.
HandBytes small_topology() {
    HandBytes t;
    t.varint(1).text("l").varint(1).varint(5);
    t.varint(1).varint(0).text("f").varint(0).varint(0).varint(1).varint(1).varint(0);
    return t;
}

/// TileBatch (§3.13) of one tile (0; 0, 0) with one run on arc 0.
std::vector<std::uint8_t> tile_batch(const std::vector<std::array<std::uint64_t, 3>>& triples) {
    HandBytes raw;
    raw.u8(0).varint(0).varint(0).varint(1).varint(0).varint(triples.size());
    for (const auto& [d, x, y] : triples) raw.varint(d).varint(x).varint(y);
    const auto block = proto::zstd_compress(raw.data(), 1);
    HandBytes m;
    m.u32(1).u32(1).u32(1).u32(static_cast<std::uint32_t>(block.size())).bytes(block);
    return hand_frame(15, m.data());
}

struct ClientRun {
    int status = 0;
    std::string output;
};

ClientRun run_map_client(std::uint16_t port, const fs::path& out, const std::string& dataset,
                         const std::string& fovea) {
    const std::string cmd = std::string(FOVEA_CLIENT_PATH) +
                            " map --server 127.0.0.1:" + std::to_string(port) + " --dataset " +
                            dataset + " --fovea " + fovea + " --size 200 --out " + out.string() +
                            " > " + (out / "log").string() + " 2>&1";
    fs::create_directories(out);
    ClientRun r;
    r.status = std::system(cmd.c_str());
    r.output = slurp(out / "log");
    return r;
}

/// The client refused the stream the way issue 10 asks: an exit code, not a signal, non-zero,
/// with every one of `words` in its message.
void expect_refused(const ClientRun& r, const std::vector<std::string>& words) {
    ASSERT_TRUE(WIFEXITED(r.status)) << "killed by a signal: " << r.output;
    EXPECT_NE(WEXITSTATUS(r.status), 0) << r.output;
    for (const auto& w : words) EXPECT_NE(r.output.find(w), std::string::npos) << w << r.output;
}

TEST(HostileServer, AMapOpenedOfTwoToThe30PointsEndsTheClientWithTheField) {
    HandBytes bomb;
    bomb.varint(0).varint(1).varint(std::uint64_t{1} << 30).varint(0);
    FakeServer server({map_opened(bomb)});
    TempDir out;
    expect_refused(run_map_client(server.port(), out.path(), "bomb", "0,0"),
                   {"MapOpened.topology", "arc points", "1073741824"});
}

TEST(HostileServer, AVertexDeltaOfTwoToThe64MinusOneEndsTheClientWithTheField) {
    FakeServer server({map_opened(small_topology()),
                       tile_batch({{1, 0, 0}, {std::numeric_limits<std::uint64_t>::max(), 0, 0}})});
    TempDir out;
    expect_refused(run_map_client(server.port(), out.path(), "delta", "0,0"),
                   {"TileBatch.payload", "vertex index delta 18446744073709551615"});
}

TEST(HostileServer, ADeltaThatWouldWrapOntoAChosenIndexEndsTheClient) {
    const std::uint64_t wrap = 5 - (std::uint64_t{1} << 32) + 1;  // M − 2^32 + 1, M = 5
    FakeServer server({map_opened(small_topology()), tile_batch({{1, 0, 0}, {wrap, 0, 0}})});
    TempDir out;
    expect_refused(run_map_client(server.port(), out.path(), "wrap", "0,0"),
                   {"TileBatch.payload", "out of order or range"});
}

TEST(HostileServer, AMapOpenedSideOverAWholeTurnNamesTheExactValue) {
    FakeServer server({map_opened(small_topology(), 360.0000001)});
    TempDir out;
    expect_refused(run_map_client(server.port(), out.path(), "side", "0,0"),
                   {"MapOpened.side_deg", "360.0000001"});
}

// ---------------------------------------------------------------------------------------------
// Whole-world and antimeridian maps from the real server.

/// fovea-client streaming a volume from the fake server.
ClientRun run_volume_client(std::uint16_t port, const fs::path& out) {
    const std::string cmd = std::string(FOVEA_CLIENT_PATH) +
                            " --server 127.0.0.1:" + std::to_string(port) +
                            " --dataset x --fovea 1,1,1 --size 32 --out " + out.string() + " > " +
                            (out / "log").string() + " 2>&1";
    fs::create_directories(out);
    ClientRun r;
    r.status = std::system(cmd.c_str());
    r.output = slurp(out / "log");
    return r;
}

TEST(HostileServer, AWelcomeInAVersionTheClientNeverOfferedEndsIt) {
    // Read in a layout it does not know, every later message would be misread: the client
    // stops at the Welcome and says why.
    for (const std::uint16_t version : {std::uint16_t(proto::protocol_version + 1),
                                        std::uint16_t(0xffff)}) {
        TempDir tmp;
        FakeServer server({small_volume_opened()}, version);
        expect_refused(run_volume_client(server.port(), tmp / "out"),
                       {"the server chose protocol version " + std::to_string(version),
                        "it speaks 1–" + std::to_string(proto::protocol_version)});
    }
}

TEST(HostileServer, ANodeWhoseParentNeverCameEndsTheVolumeClient) {
    TempDir tmp;
    // Level 1 before its level-0 parent: the encoder allows the block, the order is the attack.
    FakeServer server({small_volume_opened(), one_node_batch({1, {0, 0, 0}})});
    expect_refused(run_volume_client(server.port(), tmp / "out"), {"NodeBatch", "parent"});
}

TEST(HostileServer, DetailsFarOutsideTheSourceRangeEndTheVolumeClient) {
    TempDir tmp;
    FakeServer server({small_volume_opened(), one_node_batch({0, {0, 0, 0}}, 1 << 30)});
    expect_refused(run_volume_client(server.port(), tmp / "out"), {"NodeBatch"});
}

/// Runs fovea-client map against a real server serving `geojson` as <name>.geojson.
void expect_streams_and_draws(const std::string& name, const std::string& geojson,
                              const std::string& fovea) {
    TempDir data, out;
    std::ofstream(data / (name + ".geojson")) << geojson;
    ServerProcess server(FOVEA_SERVER_PATH, {"--data", data.path().string()});
    const ClientRun r = run_map_client(server.port(), out.path(), name, fovea);
    ASSERT_TRUE(WIFEXITED(r.status)) << r.output;
    ASSERT_EQ(WEXITSTATUS(r.status), 0) << r.output;
    EXPECT_TRUE(fs::exists(out / "after.png"));
    const std::string report = slurp(out / "map.json");
    EXPECT_NE(report.find("\"features\""), std::string::npos) << report;
    EXPECT_EQ(report.find("\"tiles\": 0"), std::string::npos) << report;
}

TEST(HostileServer, AWholeWorldMapStreamsAndDraws) {
    // An equator from −180 to 180 and a polygon round the globe: every longitude.
    expect_streams_and_draws("world", R"({"type": "FeatureCollection", "features": [
      {"type": "Feature", "id": "equator", "properties": {},
       "geometry": {"type": "LineString", "coordinates": [[-180, 0], [-90, 0], [0, 0], [90, 0],
                                                          [180, 0]]}},
      {"type": "Feature", "id": "band", "properties": {},
       "geometry": {"type": "Polygon", "coordinates": [[[-180, -10], [0, -10], [180, -10],
                                                        [180, 10], [0, 10], [-180, 10],
                                                        [-180, -10]]]}}]})",
                             "0,0");
}

TEST(HostileServer, AnAntimeridianCrossingMapStreamsAndDraws) {
    // Fiji-like: islands either side of 180°, drawn about a fovea on the antimeridian.
    expect_streams_and_draws("fiji", R"({"type": "FeatureCollection", "features": [
      {"type": "Feature", "id": "east", "properties": {},
       "geometry": {"type": "Polygon", "coordinates": [[[178, -18], [179.9, -18], [179.9, -16],
                                                        [178, -16], [178, -18]]]}},
      {"type": "Feature", "id": "west", "properties": {},
       "geometry": {"type": "Polygon", "coordinates": [[[-179.9, -17], [-178, -17],
                                                        [-178, -15], [-179.9, -15],
                                                        [-179.9, -17]]]}}]})",
                             "180,-17");
}

}  // namespace
}  // namespace fovea::test
