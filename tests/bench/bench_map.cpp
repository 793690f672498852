// Map figures (issue 5), printed as Markdown tables: pyramid build time, tile bytes per zoom,
// loopback stream times, and the client pipeline (filter, fisheye, smoothing) on Connecticut and
// on all US counties, fovea in Hartford, d = 3, γ = 0.01.
//
//   bench_map [--out DIR]   (DIR receives the before/after pictures; default out/bench-map)

#include <chrono>
#include <cstdio>
#include <cstring>
#include <nlohmann/json.hpp>
#include <thread>

#include "client/app/map_command.hpp"
#include "client/map/map_store.hpp"
#include "client/net/connection.hpp"
#include "common/geo/tile_pyramid.hpp"
#include "proto/map_codec.hpp"
#include "server/server.hpp"

namespace {

using namespace fovea;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

double ms_since(Clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr double hartford_lon = -72.6851, hartford_lat = 41.7637;

}  // namespace

int main(int argc, char** argv) {
    std::filesystem::path out = "out/bench-map";
    for (int i = 1; i + 1 < argc; ++i)
        if (std::strcmp(argv[i], "--out") == 0) out = argv[i + 1];
    try {
        const std::string file = std::string(FOVEA_DATASETS_DIR) + "/counties-10m.json";
        auto t0 = Clock::now();
        const auto data = common::geo::read_map(file);
        const double read_ms = ms_since(t0);
        t0 = Clock::now();
        const auto pyramid = common::geo::TilePyramid::build(data);
        const double build_ms = ms_since(t0);
        std::printf("## Tile pyramid of us-atlas counties-10m (%zu arcs, %d zooms)\n\n",
                    pyramid.arcs().size(), pyramid.zooms());
        std::printf("read %.0f ms, pyramid build %.0f ms\n\n", read_ms, build_ms);
        std::printf("| zoom | tiles | vertices | bytes (zstd) |\n|---|---|---|---|\n");
        for (int z = 0; z < pyramid.zooms(); ++z) {
            std::vector<proto::TileContent> tiles;
            std::size_t vertices = 0;
            for (const auto& [key, runs] : pyramid.tiles()) {
                if (key.zoom != z) continue;
                proto::TileContent t{key, {}};
                for (const auto& r : runs) {
                    proto::TileContent::Run run{r.arc, r.vertices, {}};
                    for (auto v : r.vertices) run.points.push_back(pyramid.arcs()[r.arc][v]);
                    vertices += r.vertices.size();
                    t.runs.push_back(std::move(run));
                }
                tiles.push_back(std::move(t));
            }
            std::printf("| %d | %zu | %zu | %zu |\n", z, tiles.size(), vertices,
                        proto::encode_tiles(tiles).size());
        }

        // Loopback stream times, the server in process.
        auto context = std::make_shared<server::ServerContext>();
        context->config.port = 0;
        context->log = [](const std::string&) {};
        context->catalog = server::Catalog::scan(FOVEA_DATASETS_DIR);
        context->maps["counties-10m"] = server::ServedMap::build(file);
        server::Server srv(context);
        srv.listen();
        std::thread runner([&] { srv.run(false); });
        std::vector<double> first, done;
        for (int rep = 0; rep < 5; ++rep) {
            const auto t1 = Clock::now();
            auto c = client::Connection::connect("127.0.0.1", srv.port(), 5s);
            c->send(proto::Hello{1, 1, "bench", ""});
            (void)c->receive(10s);
            proto::Open open;
            open.dataset = "counties-10m";
            open.fovea = {proto::FoveaKind::lon_lat, {hartford_lon, hartford_lat, 0}};
            c->send(open);
            client::map::MapStore store;
            store.open(std::get<proto::MapOpened>(c->receive(10s)));
            double first_ms = -1;
            while (true) {
                proto::Message m = c->receive(30s);
                if (std::holds_alternative<proto::Done>(m)) break;
                store.apply(std::get<proto::TileBatch>(m));
                if (first_ms < 0) first_ms = ms_since(t1);
            }
            done.push_back(ms_since(t1));
            first.push_back(first_ms);
        }
        srv.stop();
        runner.join();
        std::sort(first.begin(), first.end());
        std::sort(done.begin(), done.end());
        std::printf("\n## Streaming counties-10m on loopback, fovea in Hartford (median of 5)\n\n");
        std::printf(
            "| from connect to | ms |\n|---|---|\n| first tile batch | %.1f |\n"
            "| every tile (full detail) | %.1f |\n",
            first[2], done[2]);

        std::printf("\n## Client pipeline, fovea in Hartford, d = 3, γ = 0.01, 512 px\n\n");
        std::printf(
            "| map | features | regions | vertices before → after | crossings before → "
            "after | worst ΔA/A | iterations | energy before → after | fisheye ms | "
            "smoothing ms | pipeline ms |\n|---|---|---|---|---|---|---|---|---|---|---|\n");
        struct Case {
            const char* name;
            const char* layers;
            const char* where;
            double extent_km;
        };
        for (const Case& k : {Case{"Connecticut", "counties,states", "id^=09", 80},
                              Case{"all US counties", "counties,states", "", 5000}}) {
            client::MapCommandOptions o;
            o.dataset = "counties-10m";
            o.lon = hartford_lon;
            o.lat = hartford_lat;
            o.extent_km = k.extent_km;
            o.layers = k.layers;
            o.where = k.where;
            o.out_dir = out / (std::string(k.name) == "Connecticut" ? "connecticut" : "us");
            const auto j = nlohmann::json::parse(client::draw_map(data, o, 0, 0, 0));
            const auto& e = j["energy"];
            std::printf(
                "| %s | %d | %d | %d → %d | %d → %d | %.4f | %d | %.3g → %.3g | %.0f | %.0f | "
                "%.0f |\n",
                k.name, j["features"].get<int>(), j["regions"].get<int>(),
                j["vertices_before"].get<int>(), j["vertices_after"].get<int>(),
                j["crossings_before"].get<int>(), j["crossings_after"].get<int>(),
                j["worst_area_change"].get<double>(), j["iterations"].get<int>(),
                e.empty() ? 0.0 : e.front().get<double>(), e.empty() ? 0.0 : e.back().get<double>(),
                j["times_ms"]["filter_fisheye"].get<double>(),
                j["times_ms"]["smoothing"].get<double>(), j["times_ms"]["pipeline"].get<double>());
        }
        std::printf("\npictures in %s\n", out.string().c_str());
        return 0;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "bench_map: %s\n", e.what());
        return 1;
    }
}
