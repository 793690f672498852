// The thesis's map pipeline on real borders (issue 5): us-atlas Connecticut and all US
// counties, fovea in Hartford, d = 3, γ = 0.01 — no new crossing and every region within γ,
// judged by GEOS; and `fovea-client map` against a real server, writing every output.

#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "client/map/line_smoothing.hpp"
#include "client/map/map_view.hpp"
#include "common/util/errors.hpp"
#include "tests/support/geos_judge.hpp"
#include "tests/support/server_process.hpp"
#include "tests/support/test_support.hpp"

namespace fovea::test {
namespace {

namespace fs = std::filesystem;
using namespace client::map;

constexpr double hartford_lon = -72.6851, hartford_lat = 41.7637;

const common::geo::MapData& counties() {
    static const common::geo::MapData m =
        common::geo::read_map(require_dataset("counties-10m.json"));
    return m;
}

void expect_topology_kept(const std::string& where, double extent_km) {
    const Fisheye fisheye({hartford_lon, hartford_lat}, 3, extent_km, 512);
    const PlanarMap before =
        fisheye_view(counties(), FeatureFilter::parse("counties,states", where), fisheye);
    ASSERT_GT(before.regions.size(), 0u);
    SmoothingParams params;
    params.gamma = 0.01;
    SmoothingReport report;
    const PlanarMap after = smooth_lines(before, params, &report);
    ASSERT_EQ(after.lines.size(), before.lines.size());
    EXPECT_EQ(judge(after), judge(before)) << "no new crossing, existing ones kept";
    // Regions below a square pixel are skipped by the judge: a relative change is meaningless.
    EXPECT_LE(worst_area_change_by_geos(before, after, 1.0), params.gamma * (1 + 1e-9));
    ASSERT_GE(report.energy.size(), 2u);
    EXPECT_LT(report.energy.back(), report.energy.front());
    EXPECT_GT(report.accepted, 0u);
}

TEST(MapPipeline, ConnecticutKeepsItsTopologyAndAreas) { expect_topology_kept("id^=09", 80); }

TEST(MapPipeline, AllUsCountiesKeepTheirTopologyAndAreas) { expect_topology_kept("", 5000); }

TEST(MapPipeline, TheFilterKeepsConnecticutsEightCountiesAndItsState) {
    const auto f = FeatureFilter::parse("counties,states", "id^=09");
    std::size_t kept = 0;
    for (const auto& feature : counties().features) kept += f.keeps(feature);
    EXPECT_EQ(kept, 9u);
    EXPECT_THROW(FeatureFilter::parse("", "nonsense"), common::UsageError);
}

TEST(MapPipeline, FoveaClientMapWritesEveryOutput) {
    TempDir data, out;
    fs::create_symlink(require_dataset("counties-10m.json"), data / "counties-10m.json");
    ServerProcess server(FOVEA_SERVER_PATH, {"--data", data.path().string()});
    const std::string cmd = std::string(FOVEA_CLIENT_PATH) +
                            " map --server 127.0.0.1:" + std::to_string(server.port()) +
                            " --dataset counties-10m --fovea -72.6851,41.7637 --d 3 --gamma 0.01 "
                            "--layers counties,states --where id^=09 --extent-km 80 --size 400 "
                            "--out " +
                            out.path().string() + " > " + (out / "log").string() + " 2>&1";
    ASSERT_EQ(std::system(cmd.c_str()), 0) << slurp(out / "log");
    for (const char* f : {"before.png", "after.png", "before.svg", "after.svg", "before.geojson",
                          "after.geojson", "map.json"}) {
        EXPECT_TRUE(fs::exists(out / f)) << f;
    }
    const auto j = nlohmann::json::parse(slurp(out / "map.json"));
    EXPECT_EQ(j["features"], 9);
    EXPECT_EQ(j["crossings_after"], j["crossings_before"]);
    EXPECT_LE(j["worst_area_change"].get<double>(), 0.01);
    EXPECT_GT(j["energy"].size(), 1u);
    const auto lines = nlohmann::json::parse(slurp(out / "after.geojson"));
    EXPECT_EQ(lines["type"], "FeatureCollection");
    EXPECT_EQ(lines["features"].size(), j["lines"].get<std::size_t>()) << "each border once";

    // `list` describes a map in a map's terms, not as a 64x64x1 u8 volume.
    const std::string list = std::string(FOVEA_CLIENT_PATH) + " list --server 127.0.0.1:" +
                             std::to_string(server.port()) + " > " + (out / "list").string() +
                             " 2>&1";
    ASSERT_EQ(std::system(list.c_str()), 0) << slurp(out / "list");
    const std::string listed = slurp(out / "list");
    EXPECT_NE(listed.find("counties-10m  map  "), std::string::npos) << listed;
    EXPECT_NE(listed.find(" features, 7 zooms, finest tiles "), std::string::npos) << listed;
    EXPECT_EQ(listed.find("x1  u8"), std::string::npos) << listed;

    // The same map asked for as a volume: the refusal says which command opens maps.
    const std::string as_volume = std::string(FOVEA_CLIENT_PATH) + " --server 127.0.0.1:" +
                                  std::to_string(server.port()) +
                                  " --dataset counties-10m --fovea 1,1,1 --out " +
                                  (out / "volume").string() + " > " + (out / "log2").string() +
                                  " 2>&1";
    EXPECT_NE(std::system(as_volume.c_str()), 0);
    EXPECT_NE(slurp(out / "log2").find("this data set is a map"), std::string::npos)
        << slurp(out / "log2");
    EXPECT_NE(slurp(out / "log2").find("fovea-client map"), std::string::npos);

    // A filter that keeps nothing is a mistake to name, not an empty map with exit 0.
    const std::string roads = std::string(FOVEA_CLIENT_PATH) + " map --server 127.0.0.1:" +
                              std::to_string(server.port()) +
                              " --dataset counties-10m --fovea -72.6851,41.7637 --layers roads"
                              " --out " + (out / "roads").string() + " > " +
                              (out / "log3").string() + " 2>&1";
    const int code = std::system(roads.c_str());
    EXPECT_TRUE(WIFEXITED(code) && WEXITSTATUS(code) == 2) << slurp(out / "log3");
    const std::string log3 = slurp(out / "log3");
    EXPECT_NE(log3.find("keeps no feature of counties-10m (layers: counties, states, nation; "
                        "properties: id, name)"),
              std::string::npos)
        << log3;
}

TEST(MapPipeline, BadMapFilesGetAnErrorNamingTheFile) {
    TempDir data;
    std::ofstream(data / "broken.json")
        << R"({"type": "Topology", "objects": {}, "arcs": [[[0,0]]]})";
    EXPECT_THROW(
        {
            try {
                common::geo::read_map(data / "broken.json");
            } catch (const common::FormatError& e) {
                EXPECT_NE(std::string(e.what()).find("broken.json"), std::string::npos);
                throw;
            }
        },
        common::FormatError);
}

}  // namespace
}  // namespace fovea::test
